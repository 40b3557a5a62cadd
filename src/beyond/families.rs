//! The verification families beyond the paper, one chain at a time: the exact decorated chain
//! against the paper's reduction (row-sum masses) and the full-matrix reduction, and the exact
//! arrival times against the BCA's.
//!
//! Every chain has [`FAMILY_LARGE`] large granules (radius 1, n = 5/2, the `error` scene's
//! settings: rtol = atol = [`RTOL`], the tolerance of the validity map). The exact run stops at
//! the end of the step in which the pulse reaches large granule [`FAMILY_TARGET`] (its
//! `arrival_time`, DESIGN.md section 3), and both effective runs end at that time, so that the
//! chain's far end never enters. (Each effective run stopped at its own arrival instead, as
//! first written in beyond.toml, stops some full-matrix runs several granules before their
//! pulse arrives: the inverse mass matrix moves the granules ahead of the pulse at once, and
//! where the small masses are large that motion crosses the arrival's guard; the measure then
//! counts the unfinished peaks of the last granules. beyond.toml records the first
//! measurement.)
//! Measured per chain:
//! - the measure of Fig. 9 (`error`) over the large granules $k = 1..44$ the pulse has passed,
//!   the mean of $100|v^{peak}_{exact} - v^{peak}_{eff}|/v^{peak}_{exact}$, for both reductions
//!   (paper start: velocity 1 on the first large granule);
//! - the full-matrix run again at rtol / 10 with half the step cap, and the exact and row-sum
//!   runs again at rtol / 10: the moves of the measures are their numerical uncertainties, and
//!   a verdict is `unstable` when its measure moves by more than
//!   [`crate::prec::STABILITY_FRACTION`] of its distance to the nearest threshold;
//! - the BCA (`binary-1`, `reducedmass`, `compress-time`, `totaltime` on the row-sum effective
//!   chain's masses and stiffnesses, [`bca::predict`]) against the exact arrival at granule 45,
//!   and the mean percent difference of the residence times $T_k$, $k = 1..44$.
//!
//! The families: M = 1, 2, 3 small granules per gap of one radius r = 0.05, 0.10, ..., 0.50
//! (pattern L,S); one small granule per gap of random radius from [0.1, 0.4] (seeds 1..5); the
//! pattern L,L,S with r = 0.3. Chains run in parallel; results are collected in a fixed order,
//! so they do not depend on the number of threads.

use super::full_mass_dynamics::{run_full_mass, MAX_STEP};
use super::to_arrival::run_to_arrival;
use super::BeyondError;
use crate::bca;
use crate::claims::chain::{
    large_peaks, mean, percent_differences, run, scene_with, tighter_rtol, ChainClaimError, RTOL,
};
use crate::effective::{EffectiveChain, EffectiveStart, FullMassChain};
use crate::observe::Granule;
use crate::prec::{stability, Verdict, BEYOND_ARRIVAL, BEYOND_CLOSER_FACTOR, BEYOND_VALIDITY};
use crate::scene::{KindName, Quantity, Scene, SceneFile, StartName, UntilName};
use rayon::prelude::*;
use serde::Serialize;

/// Large granules of every chain of the families.
pub const FAMILY_LARGE: usize = 50;
/// The large granule whose arrival ends every run; the measure covers the granules before it.
pub const FAMILY_TARGET: usize = 45;
/// The scene whose settings the families use (that of Fig. 9 and the validity map).
pub const FAMILY_SCENE: &str = "error";
/// Small granules per gap of the sweeps.
pub const SWEEP_SMALLS: [usize; 3] = [1, 2, 3];
/// Number of radii of a sweep: r = 0.05, 0.10, ..., 0.50.
pub const SWEEP_POINTS: usize = 10;
/// The range of the random small radii.
pub const RANDOM_RANGE: [f64; 2] = [0.1, 0.4];
/// The seeds of the random chains.
pub const RANDOM_SEEDS: [u64; 5] = [1, 2, 3, 4, 5];
/// The small radius of the L,L,S chain.
pub const PATTERN_RADIUS: f64 = 0.3;

/// The radii of a sweep (`quick`: every other one, r = 0.1, 0.2, ..., 0.5).
pub fn sweep_radii(quick: bool) -> Vec<f64> {
    (1..=SWEEP_POINTS)
        .filter(|i| !quick || i % 2 == 0)
        .map(|i| i as f64 / 20.0)
        .collect()
}

/// One chain of a family.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Member {
    /// `smalls` small granules of radius `r` per gap, pattern L,S.
    Uniform { smalls: usize, r: f64 },
    /// One small granule per gap, radius uniform in [`RANDOM_RANGE`], drawn with `seed`.
    Random { seed: u64 },
    /// One small granule of radius `r` per gap, pattern L,L,S.
    Pattern { r: f64 },
}

impl Member {
    /// A short name for tables.
    pub fn label(&self) -> String {
        match self {
            Member::Uniform { smalls, r } => format!("M = {smalls}, r = {r}"),
            Member::Random { seed } => format!(
                "r in [{}, {}], seed {seed}",
                RANDOM_RANGE[0], RANDOM_RANGE[1]
            ),
            Member::Pattern { r } => format!("L,L,S, r = {r}"),
        }
    }

    fn edit(&self, f: &mut SceneFile) {
        let c = &mut f.chain;
        c.large = Some(FAMILY_LARGE);
        match *self {
            Member::Uniform { smalls, r } => {
                c.smalls = Some(smalls);
                c.small_radius = Some(r);
            }
            Member::Random { seed } => {
                c.small_radius = None;
                c.small_radius_range = Some(RANDOM_RANGE.to_vec());
                c.seed = Some(seed);
            }
            Member::Pattern { r } => {
                c.small_radius = Some(r);
                c.pattern = Some(vec![KindName::L, KindName::L, KindName::S]);
            }
        }
        f.observe.quantities = Some(vec![
            Quantity::PeakVelocity,
            Quantity::ArrivalTime,
            Quantity::ResidenceTime,
        ]);
    }

    /// The exact scene (`until` = `None`; the run is stopped at the target's arrival) or the
    /// row-sum effective one (paper start) run to the given time, at tolerance `rtol`.
    fn scene(&self, until: Option<f64>, rtol: f64) -> Result<Scene, BeyondError> {
        Ok(scene_with(FAMILY_SCENE, rtol, |f| {
            self.edit(f);
            if let Some(t_end) = until {
                f.chain.effective = Some(true);
                f.chain.effective_start = Some(StartName::Paper);
                f.observe.until = Some(UntilName::Time);
                f.observe.t_end = Some(t_end);
            }
        })?)
    }
}

/// Which reduction is closer to the exact dynamics (rule `beyond-closer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Closer {
    /// The paper's (row-sum masses).
    RowSum,
    /// The full mass matrix.
    FullMatrix,
    /// Within [`BEYOND_CLOSER_FACTOR`] times the numerical uncertainty of each other.
    Tie,
}

impl Closer {
    /// The name used in beyond.toml and the report.
    pub fn name(self) -> &'static str {
        match self {
            Closer::RowSum => "row-sum",
            Closer::FullMatrix => "full-matrix",
            Closer::Tie => "tie",
        }
    }
}

/// The measured numbers of one chain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MemberOutcome {
    /// The chain.
    pub member: Member,
    /// The measure of Fig. 9, row-sum reduction, percent.
    pub row_sum_percent: f64,
    /// The same with the exact and the row-sum run at rtol / 10.
    pub row_sum_percent_tighter: f64,
    /// Their difference: the numerical uncertainty of the row-sum measure.
    pub row_sum_uncertainty: f64,
    /// The same, full-matrix reduction, at rtol.
    pub full_matrix_percent: f64,
    /// The full-matrix measure at rtol / 10 and half the step cap.
    pub full_matrix_percent_tighter: f64,
    /// Their difference: the numerical uncertainty of the full-matrix measure (the exact run
    /// at rtol in both).
    pub uncertainty: f64,
    /// The row-sum verdict is stable: its measure moves under rtol / 10 by at most
    /// [`crate::prec::STABILITY_FRACTION`] of its distance to the nearest verdict threshold
    /// (DESIGN.md section 5); false marks it `unstable`.
    pub row_sum_stable: bool,
    /// The same for the full-matrix verdict.
    pub full_matrix_stable: bool,
    /// Exact arrival at large granule [`FAMILY_TARGET`].
    pub arrival_exact: f64,
    /// The BCA's.
    pub arrival_bca: f64,
    /// 100 |arrival_bca - arrival_exact| / arrival_exact.
    pub arrival_percent: f64,
    /// Mean over k = 1..44 of 100 |T_k(BCA) - T_k(exact)| / T_k(exact).
    pub residence_percent: f64,
    /// The full-matrix run's own arrival at the target (DESIGN.md section 3), when it comes
    /// before the exact one.
    pub full_matrix_own_arrival: Option<f64>,
    /// The target's velocity there: of the order of the pulse's when its pulse has arrived,
    /// of the order of the arrival's guard when the motion ahead of the pulse crossed it.
    pub full_matrix_own_arrival_velocity: Option<f64>,
    /// Relative energy error of the full-matrix run (1/2 x'^T M x' + V).
    pub full_matrix_energy_error: f64,
    /// Right-hand-side evaluations of the full-matrix run at rtol.
    pub full_matrix_rhs_evals: u64,
    /// `beyond-validity`, row-sum.
    pub validity_row_sum: Verdict,
    /// `beyond-validity`, full matrix.
    pub validity_full_matrix: Verdict,
    /// `beyond-arrival`.
    pub arrival: Verdict,
    /// `beyond-closer`.
    pub closer: Closer,
}

/// What the recorder saw of the large granules: peak velocities and residence times of
/// 1..=`count`, arrival times of 2..=`count`+1.
struct LargeObserved {
    peaks: Vec<f64>,
    residences: Vec<f64>,
    arrivals: Vec<f64>,
}

fn large_observed(
    granules: &[Granule],
    count: usize,
    what: &str,
) -> Result<LargeObserved, BeyondError> {
    let column = |quantity: &'static str,
                  ks: std::ops::RangeInclusive<usize>,
                  field: fn(&Granule) -> Option<f64>| {
        ks.map(|k| {
            granules
                .iter()
                .find(|g| g.large_index == Some(k))
                .and_then(field)
                .ok_or_else(|| {
                    BeyondError::Chain(ChainClaimError::Missing {
                        scene: what.to_string(),
                        quantity,
                        k,
                    })
                })
        })
        .collect::<Result<Vec<_>, _>>()
    };
    let peaks = column("peak_velocity", 1..=count, |g| Some(g.peak_velocity))?;
    let residences = column("residence_time", 1..=count, |g| g.residence_time)?;
    let arrivals = column("arrival_time", 2..=count + 1, |g| g.arrival_time)?;
    Ok(LargeObserved {
        peaks,
        residences,
        arrivals,
    })
}

/// Measures one chain.
///
/// # Errors
/// [`BeyondError`] when a scene, a run or the BCA fails.
pub fn measure(member: Member) -> Result<MemberOutcome, BeyondError> {
    let count = FAMILY_TARGET - 1;
    let label = member.label();
    let exact_scene = member.scene(None, RTOL)?;
    let exact_tight_scene = member.scene(None, tighter_rtol())?;
    let (exact, exact_tight) = rayon::join(
        || run_to_arrival(&exact_scene, FAMILY_TARGET),
        || run_to_arrival(&exact_tight_scene, FAMILY_TARGET),
    );
    let exact = large_observed(&exact?.1, count, &label)?;
    let exact_tight = large_observed(&exact_tight?.1, count, &label)?;
    // The time the pulse reaches the target, in the exact dynamics: every effective run ends
    // there (the full matrix's own arrival runs ahead of its pulse, module documentation of
    // `full_mass_dynamics`).
    let (t_stop, t_stop_tight) = (exact.arrivals[count - 1], exact_tight.arrivals[count - 1]);
    let row_scene = member.scene(Some(t_stop), RTOL)?;
    let row_tight_scene = member.scene(Some(t_stop_tight), tighter_rtol())?;
    let full = FullMassChain::of(&exact_scene.chain, EffectiveStart::Paper)
        .map_err(ChainClaimError::from)?;
    let ((row, row_tight), (full_run, full_tight)) = rayon::join(
        || rayon::join(|| run(&row_scene), || run(&row_tight_scene)),
        || {
            rayon::join(
                || run_full_mass(&full, t_stop, RTOL, MAX_STEP),
                || run_full_mass(&full, t_stop, tighter_rtol(), MAX_STEP / 2.0),
            )
        },
    );
    let vr = large_peaks(&row_scene, &row?)?;
    let vr_tight = large_peaks(&row_tight_scene, &row_tight?)?;
    let (full_run, full_tight) = (full_run?, full_tight?);
    let ve = &exact.peaks;
    let row_sum_percent = mean(&percent_differences(ve, &vr[..count]));
    let row_sum_percent_tighter =
        mean(&percent_differences(&exact_tight.peaks, &vr_tight[..count]));
    let full_matrix_percent = mean(&percent_differences(ve, &full_run.peaks[..count]));
    let full_matrix_percent_tighter = mean(&percent_differences(ve, &full_tight.peaks[..count]));
    let uncertainty = (full_matrix_percent_tighter - full_matrix_percent).abs();
    let effective = EffectiveChain::of(&exact_scene.chain, EffectiveStart::Paper)
        .map_err(ChainClaimError::from)?;
    let prediction = bca::predict(&effective).map_err(ChainClaimError::from)?;
    let arrival_exact = exact.arrivals[count - 1];
    let arrival_bca = prediction.arrival_times[FAMILY_TARGET - 1];
    let arrival_percent = percent_differences(&[arrival_exact], &[arrival_bca])[0];
    let residence_percent = mean(&percent_differences(
        &exact.residences,
        &prediction.residence_times[..count],
    ));
    let validity_thresholds = [
        BEYOND_VALIDITY.bound_percent,
        2.0 * BEYOND_VALIDITY.bound_percent,
    ];
    let stable =
        |value: f64, rerun: f64| !stability(RTOL, value, rerun, &validity_thresholds).unstable;
    let gap = row_sum_percent - full_matrix_percent;
    let closer = if gap.abs() <= BEYOND_CLOSER_FACTOR * uncertainty {
        Closer::Tie
    } else if gap > 0.0 {
        Closer::FullMatrix
    } else {
        Closer::RowSum
    };
    Ok(MemberOutcome {
        member,
        row_sum_percent,
        row_sum_percent_tighter,
        row_sum_uncertainty: (row_sum_percent_tighter - row_sum_percent).abs(),
        full_matrix_percent,
        full_matrix_percent_tighter,
        uncertainty,
        row_sum_stable: stable(row_sum_percent, row_sum_percent_tighter),
        full_matrix_stable: stable(full_matrix_percent, full_matrix_percent_tighter),
        arrival_exact,
        arrival_bca,
        arrival_percent,
        residence_percent,
        full_matrix_own_arrival: full_run.arrivals[count],
        full_matrix_own_arrival_velocity: full_run.arrival_velocities[count],
        full_matrix_energy_error: full_run.energy_error,
        full_matrix_rhs_evals: full_run.rhs_evals,
        validity_row_sum: BEYOND_VALIDITY.verdict(row_sum_percent),
        validity_full_matrix: BEYOND_VALIDITY.verdict(full_matrix_percent),
        arrival: BEYOND_ARRIVAL.verdict(arrival_percent),
        closer,
    })
}

/// What kind of family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum FamilyKind {
    /// M small granules per gap over the radii of [`sweep_radii`].
    Sweep { smalls: usize },
    /// Random radii, one chain per seed of [`RANDOM_SEEDS`].
    Random,
    /// The L,L,S chain.
    Pattern,
}

/// One family's chains and its summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Family {
    /// Its id in beyond.toml.
    pub id: String,
    /// Its kind.
    pub kind: FamilyKind,
    /// Its chains, in order (increasing r, increasing seed).
    pub members: Vec<MemberOutcome>,
}

/// Which reduction a number is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReductionKind {
    /// The paper's (row-sum masses).
    RowSum,
    /// The full mass matrix.
    FullMatrix,
}

/// A family's measure of Fig. 9 for one reduction, chain by chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measure<'a> {
    family: &'a Family,
    reduction: ReductionKind,
}

impl Measure<'_> {
    /// The measure of chain `m`.
    pub fn of(&self, m: &MemberOutcome) -> (f64, Verdict) {
        match self.reduction {
            ReductionKind::RowSum => (m.row_sum_percent, m.validity_row_sum),
            ReductionKind::FullMatrix => (m.full_matrix_percent, m.validity_full_matrix),
        }
    }
    /// For a sweep: the largest r up to which every chain holds under `beyond-validity`
    /// (`None` when the first does not; `None` also for other families).
    pub fn largest_r(&self) -> Option<f64> {
        let mut largest = None;
        for m in &self.family.members {
            let Member::Uniform { r, .. } = m.member else {
                return None;
            };
            if self.of(m).1 != Verdict::Holds {
                break;
            }
            largest = Some(r);
        }
        largest
    }
    /// The worst `beyond-validity` verdict over the family's chains.
    pub fn worst(&self) -> Verdict {
        worst(self.family.members.iter().map(|m| self.of(m).1))
    }
}

/// Holds < approximate < fails (an erratum cannot occur here and counts as failing).
fn rank(v: Verdict) -> u8 {
    match v {
        Verdict::Holds => 0,
        Verdict::Approximate => 1,
        Verdict::Fails | Verdict::Erratum => 2,
    }
}

fn worst(verdicts: impl Iterator<Item = Verdict>) -> Verdict {
    verdicts.max_by_key(|&v| rank(v)).unwrap_or(Verdict::Fails)
}

impl Family {
    /// The measure of Fig. 9 of `reduction` over the family.
    pub fn measure(&self, reduction: ReductionKind) -> Measure<'_> {
        Measure {
            family: self,
            reduction,
        }
    }
    /// The worst `beyond-arrival` verdict over the family's chains.
    pub fn arrival(&self) -> Verdict {
        worst(self.members.iter().map(|m| m.arrival))
    }
    /// How many chains each reduction is closer on: (row-sum, full-matrix, ties).
    pub fn closer_counts(&self) -> (usize, usize, usize) {
        let count = |c| self.members.iter().filter(|m| m.closer == c).count();
        (
            count(Closer::RowSum),
            count(Closer::FullMatrix),
            count(Closer::Tie),
        )
    }
    /// The reduction closer on more chains (`mixed` on a draw, ties left out).
    pub fn closer(&self) -> &'static str {
        let (row, full, _) = self.closer_counts();
        match row.cmp(&full) {
            std::cmp::Ordering::Greater => Closer::RowSum.name(),
            std::cmp::Ordering::Less => Closer::FullMatrix.name(),
            std::cmp::Ordering::Equal => "mixed",
        }
    }
}

/// The families' ids, kinds and chains, before measuring (`quick`: the sweeps on every other
/// radius, the random family on its first two seeds).
pub fn plan(quick: bool) -> Vec<(String, FamilyKind, Vec<Member>)> {
    let radii = sweep_radii(quick);
    let seeds = if quick {
        &RANDOM_SEEDS[..2]
    } else {
        &RANDOM_SEEDS[..]
    };
    let mut plan: Vec<(String, FamilyKind, Vec<Member>)> = SWEEP_SMALLS
        .iter()
        .map(|&smalls| {
            (
                format!("smalls-{smalls}"),
                FamilyKind::Sweep { smalls },
                radii
                    .iter()
                    .map(|&r| Member::Uniform { smalls, r })
                    .collect(),
            )
        })
        .collect();
    plan.push((
        "random".into(),
        FamilyKind::Random,
        seeds.iter().map(|&seed| Member::Random { seed }).collect(),
    ));
    plan.push((
        "pattern-LLS".into(),
        FamilyKind::Pattern,
        vec![Member::Pattern { r: PATTERN_RADIUS }],
    ));
    plan
}

/// Every family of [`plan`], measured.
///
/// # Errors
/// [`BeyondError`] when a chain's measurement fails.
pub fn families(quick: bool) -> Result<Vec<Family>, BeyondError> {
    let plan = plan(quick);
    let all: Vec<Member> = plan.iter().flat_map(|p| p.2.iter().copied()).collect();
    let mut measured = all
        .into_par_iter()
        .map(measure)
        .collect::<Result<Vec<_>, _>>()?
        .into_iter();
    Ok(plan
        .into_iter()
        .map(|(id, kind, members)| Family {
            id,
            kind,
            members: measured.by_ref().take(members.len()).collect(),
        })
        .collect())
}
