//! The report's section "Beyond the paper": the verification families of
//! `verification/beyond.toml` ([`crate::beyond`]), both reductions against the exact dynamics,
//! the BCA's arrival times, the validity map over (r, M) and the expectations beside the
//! measurements.

use super::heatmap::Heatmap;
use super::plot::{Figure, Panel, Series, Style};
use super::ReportError;
use crate::beyond::families::{
    Closer, Family, FamilyKind, Member, ReductionKind, FAMILY_LARGE, FAMILY_TARGET, SWEEP_SMALLS,
};
use crate::beyond::full_mass_dynamics::MAX_STEP;
use crate::beyond::{families, Comparison, Expectations};
use crate::claims::chain::RTOL;
use crate::observe::ARRIVAL_GUARD;
use crate::prec::{BEYOND_ARRIVAL, BEYOND_CLOSER_FACTOR, BEYOND_VALIDITY};
use std::fmt::Write as _;
use std::time::Instant;

/// Everything the section shows.
pub struct BeyondSection {
    /// Quick mode: the sweeps on every other radius, two random seeds.
    pub quick: bool,
    /// The families, measured.
    pub families: Vec<Family>,
    /// Per family, its expectations beside the measurements.
    pub comparisons: Vec<Vec<Comparison>>,
    /// The validity maps over (r, M): row-sum and full-matrix reduction.
    pub maps: [Heatmap; 2],
    /// The sweeps' measures and BCA arrival differences against r.
    pub figure: Figure,
    /// Wall time of the families (s).
    pub wall_seconds: f64,
}

/// The heat map of `reduction`'s measure over the sweeps' (r, M).
fn map(families: &[Family], reduction: ReductionKind) -> Heatmap {
    let sweeps: Vec<&Family> = families
        .iter()
        .filter(|f| matches!(f.kind, FamilyKind::Sweep { .. }))
        .collect();
    let x: Vec<f64> = sweeps
        .first()
        .map(|f| {
            f.members
                .iter()
                .filter_map(|m| match m.member {
                    Member::Uniform { r, .. } => Some(r),
                    _ => None,
                })
                .collect()
        })
        .unwrap_or_default();
    let (label, name) = match reduction {
        ReductionKind::RowSum => ("beyond-validity-row-sum", "row-sum (the paper's)"),
        ReductionKind::FullMatrix => ("beyond-validity-full-matrix", "full-matrix"),
    };
    Heatmap {
        label: label.into(),
        caption: format!(
            "exact vs {name} effective chain over r and M small granules per gap (N = \
             {FAMILY_LARGE}, to the pulse's arrival at granule {FAMILY_TARGET})"
        ),
        x_label: "r (small radius)".into(),
        y_label: "M (small granules per gap)".into(),
        z_label: "average amplitude difference (%)".into(),
        x,
        y: SWEEP_SMALLS.iter().map(|&m| m as f64).collect(),
        z: sweeps
            .iter()
            .map(|f| {
                let measure = f.measure(reduction);
                f.members.iter().map(|m| measure.of(m).0).collect()
            })
            .collect(),
        level: BEYOND_VALIDITY.bound_percent,
    }
}

/// The sweeps against r: the measure of both reductions (log scale, the 1% line at 0) and the
/// BCA's arrival difference, one colour per M.
fn sweep_figure(families: &[Family]) -> Figure {
    let sweeps = || {
        families.iter().filter_map(|f| match f.kind {
            FamilyKind::Sweep { smalls } => Some((smalls, f)),
            _ => None,
        })
    };
    let radius = |m: &crate::beyond::MemberOutcome| match m.member {
        Member::Uniform { r, .. } => r,
        _ => f64::NAN,
    };
    let mut amplitude = Panel::new(
        "average amplitude difference",
        "r (small radius)",
        "log10 average amplitude difference (%)",
    );
    let mut arrival = Panel::new(
        "BCA arrival at granule 45",
        "r (small radius)",
        "100 |t_bca - t_exact| / t_exact (%)",
    );
    for (smalls, f) in sweeps() {
        // Measured sweeps, one marker per radius: the reductions told apart by colour (0-2 the
        // row-sum, 3-5 the full-matrix reduction, by M).
        let colour = smalls - 1;
        for (reduction, offset, name) in [
            (ReductionKind::RowSum, 0, "row-sum"),
            (ReductionKind::FullMatrix, SWEEP_SMALLS.len(), "full-matrix"),
        ] {
            let measure = f.measure(reduction);
            let points = f
                .members
                .iter()
                .map(|m| (radius(m), measure.of(m).0.log10()))
                .collect();
            amplitude = amplitude.with(Series::new(
                format!("M = {smalls}, {name}"),
                Style::Points,
                colour + offset,
                points,
            ));
        }
        let points = f
            .members
            .iter()
            .map(|m| (radius(m), m.arrival_percent))
            .collect();
        arrival = arrival.with(Series::new(
            format!("M = {smalls}"),
            Style::Points,
            colour,
            points,
        ));
    }
    let rs: Vec<f64> = sweeps()
        .flat_map(|(_, f)| f.members.iter().map(radius))
        .collect();
    let (lo, hi) = (
        rs.iter().copied().fold(f64::INFINITY, f64::min),
        rs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    amplitude = amplitude.with(Series::new(
        "1% (beyond-validity)",
        Style::Reference,
        6,
        vec![
            (lo, BEYOND_VALIDITY.bound_percent.log10()),
            (hi, BEYOND_VALIDITY.bound_percent.log10()),
        ],
    ));
    arrival = arrival.with(Series::new(
        "5% (beyond-arrival)",
        Style::Reference,
        6,
        vec![
            (lo, BEYOND_ARRIVAL.bound_percent),
            (hi, BEYOND_ARRIVAL.bound_percent),
        ],
    ));
    Figure {
        label: "beyond-sweeps".into(),
        printed: None,
        caption: format!(
            "M = 1, 2, 3 small granules per gap against r (N = {FAMILY_LARGE}, to the pulse's \
             arrival at granule {FAMILY_TARGET}): both reductions against the exact dynamics, and \
             the BCA's arrival time"
        ),
        panels: vec![amplitude, arrival],
    }
}

/// Measures the families and compares them with their expectations.
///
/// # Errors
/// [`ReportError::Beyond`] when a measurement fails or beyond.toml misses a family.
pub fn beyond_section(quick: bool) -> Result<BeyondSection, ReportError> {
    let start = Instant::now();
    let expectations = Expectations::embedded()?;
    let families = families(quick)?;
    let comparisons = families
        .iter()
        .map(|f| expectations.compare(f))
        .collect::<Result<Vec<_>, _>>()?;
    let maps = [
        map(&families, ReductionKind::RowSum),
        map(&families, ReductionKind::FullMatrix),
    ];
    let figure = sweep_figure(&families);
    Ok(BeyondSection {
        quick,
        families,
        comparisons,
        maps,
        figure,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

fn radius_text(r: Option<f64>) -> String {
    r.map_or_else(|| "none".into(), |r| format!("{r}"))
}

impl BeyondSection {
    /// The markdown section.
    pub fn markdown(&self) -> String {
        let mut md = String::from("## Beyond the paper\n\n");
        let _ = writeln!(
            md,
            "Decorations the paper leaves open (several small granules per gap, small granules of \
             varying size, runs of large granules), reduced by the one builder of \
             `effective::Reduction`, and a second reduction: the full (tridiagonal) mass matrix that \
             the constraint x_i = (1 - lambda_i) x_a + lambda_i x_b implies, energy-consistent, where \
             the paper keeps its row sums. These are extensions, not claims of the paper: their rules \
             are in `src/prec.rs`, their expectations in `verification/beyond.toml`, written before \
             they were measured, and `verify` does not run them.\n"
        );
        let _ = writeln!(
            md,
            "Every chain: N = {FAMILY_LARGE} large granules of radius 1, n = 5/2, paper start \
             (velocity 1 on the first large granule). The exact run stops at the end of the step \
             in which the pulse reaches large granule {FAMILY_TARGET} (its `arrival_time`, DESIGN.md \
             section 3, t_45 exact below) and both effective runs end at that time, so the far end \
             never enters. beyond.toml first said that each run stops at its own arrival; measured \
             that way, some full-matrix runs stopped several granules before their pulse got \
             there: its inverse mass matrix is full and moves the granules ahead of the pulse at \
             once, and where the small masses are large that motion crosses the arrival's guard \
             of {ARRIVAL_GUARD:e} (column \"own arrival\": the full-matrix run's own arrival at \
             granule {FAMILY_TARGET} and the granule's velocity there; a velocity near the guard \
             instead of near the pulse amplitude marks these chains), so their measure counted the \
             unfinished peaks of the last granules. The stop was changed after that first \
             measurement, for both effective runs alike; the expectations were not. The measure is that of Fig. 9 over the large granules k = 1..{}: \
             the mean of 100 |vpeak_exact - vpeak_effective| / vpeak_exact. Exact and row-sum runs: \
             this project's integrator at rtol = atol = {RTOL:.0e} (the validity map's settings). \
             Full-matrix runs: M x'' = F(x) with one Thomas solve per right-hand side, integrated by \
             the `ode_solvers` crate's Dop853 at the same tolerance with steps capped at {MAX_STEP} \
             (this project's integrator assumes a diagonal mass; the peaks and arrivals are read on \
             the cubic Hermite interpolant of each step, whose error the cap keeps below the \
             tolerance's own); each \
             full-matrix run is repeated at rtol / 10 with half the cap, and the move of its \
             measure is its numerical uncertainty (column ±, in percentage points); the exact and \
             row-sum runs are repeated at rtol / 10 for the row-sum measure's. A verdict whose \
             measure moves by more than 1% of its distance to the nearest threshold is marked \
             unstable (DESIGN.md section 5). BCA: `binary-1`, `reducedmass`, \
             `compress-time`, `totaltime` on the row-sum effective chain's masses and \
             stiffnesses.\n",
            FAMILY_TARGET - 1
        );
        let _ = writeln!(
            md,
            "Rules: `{}` holds under {}% (the paper's threshold of Fig. 9), approximate under \
             twice it, fails beyond, per chain and reduction; `{}` holds when the BCA's arrival at \
             granule {FAMILY_TARGET} is within {}% of the exact one (the bound of the paper's \
             \"gratifying\" for Fig. 8), approximate within twice it; `beyond-closer`: the \
             reduction with the smaller measure is closer when the two differ by more than {} \
             times the full-matrix uncertainty, else a tie. For a sweep over r, the largest r \
             under 1% is the largest grid r up to which every grid point holds.{}\n",
            BEYOND_VALIDITY.name,
            BEYOND_VALIDITY.bound_percent,
            BEYOND_ARRIVAL.name,
            BEYOND_ARRIVAL.bound_percent,
            BEYOND_CLOSER_FACTOR,
            if self.quick {
                " Quick mode: the sweeps on every other radius and the first two random seeds \
                 only, so the largest r is on a coarser grid than the expectations'."
            } else {
                ""
            }
        );
        self.summary(&mut md);
        let figures = self
            .maps
            .iter()
            .map(|m| (&m.label, &m.caption))
            .chain([(&self.figure.label, &self.figure.caption)]);
        for (label, caption) in figures {
            let _ = writeln!(md, "![{label}: {caption}](figures/{label}.svg)\n");
        }
        for f in &self.families {
            Self::family_table(&mut md, f);
        }
        let _ = writeln!(
            md,
            "- wall time of the families: {:.1} s <!-- volatile -->\n",
            self.wall_seconds
        );
        md
    }

    fn summary(&self, md: &mut String) {
        let _ = writeln!(
            md,
            "| family | largest r under 1%, row-sum | largest r under 1%, full-matrix | closer (row-sum / full-matrix / tie) | full-matrix closer on | worst arrival verdict | expected | as expected |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
        for (f, rows) in self.families.iter().zip(&self.comparisons) {
            let (row, full) = (
                f.measure(ReductionKind::RowSum),
                f.measure(ReductionKind::FullMatrix),
            );
            let (largest_row, largest_full) = match f.kind {
                FamilyKind::Sweep { .. } => {
                    (radius_text(row.largest_r()), radius_text(full.largest_r()))
                }
                _ => (
                    format!("(worst: {})", row.worst().name()),
                    format!("(worst: {})", full.worst().name()),
                ),
            };
            let (r, u, t) = f.closer_counts();
            let full_closer: Vec<String> = f
                .members
                .iter()
                .filter(|m| m.closer == Closer::FullMatrix)
                .map(|m| match m.member {
                    Member::Uniform { r, .. } => format!("r = {r}"),
                    Member::Random { seed } => format!("seed {seed}"),
                    Member::Pattern { .. } => "the chain".into(),
                })
                .collect();
            let expected: Vec<String> = rows
                .iter()
                .map(|c| format!("{} = {}", c.quantity, c.expected))
                .collect();
            let missed: Vec<String> = rows
                .iter()
                .filter(|c| !c.as_expected())
                .map(|c| format!("{} measured {}", c.quantity, c.measured))
                .collect();
            let _ = writeln!(
                md,
                "| `{}` | {largest_row} | {largest_full} | {} ({r} / {u} / {t}) | {} | {} | {} | {} |",
                f.id,
                f.closer(),
                if full_closer.is_empty() {
                    "none".to_string()
                } else {
                    full_closer.join(", ")
                },
                f.arrival().name(),
                expected.join("; "),
                if missed.is_empty() {
                    "yes".to_string()
                } else {
                    format!("**no**: {}", missed.join("; "))
                }
            );
        }
        let _ = writeln!(md);
    }

    fn family_table(md: &mut String, f: &Family) {
        let _ = writeln!(md, "Family `{}`:\n", f.id);
        let _ = writeln!(
            md,
            "| chain | row-sum | ± | full-matrix | ± | closer | t_45 exact | t_45 BCA | arrival | residence T_k (mean) | full-matrix own arrival at 45 (v_45 there) | energy error (full) |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        let verdict = |v: crate::prec::Verdict, stable: bool| {
            format!("{}{}", v.name(), if stable { "" } else { ", unstable" })
        };
        for m in &f.members {
            let _ = writeln!(
                md,
                "| {} | {:.4}% ({}) | {:.1e} | {:.4}% ({}) | {:.1e} | {} | {:.3} | {:.3} | {:.2}% ({}) | {:.2}% | {} | {:.1e} |",
                m.member.label(),
                m.row_sum_percent,
                verdict(m.validity_row_sum, m.row_sum_stable),
                m.row_sum_uncertainty,
                m.full_matrix_percent,
                verdict(m.validity_full_matrix, m.full_matrix_stable),
                m.uncertainty,
                m.closer.name(),
                m.arrival_exact,
                m.arrival_bca,
                m.arrival_percent,
                m.arrival.name(),
                m.residence_percent,
                match (m.full_matrix_own_arrival, m.full_matrix_own_arrival_velocity) {
                    (Some(t), Some(v)) => format!("{t:.3} ({v:.1e})"),
                    _ => "after t_45 exact".into(),
                },
                m.full_matrix_energy_error
            );
        }
        let _ = writeln!(md);
    }
}
