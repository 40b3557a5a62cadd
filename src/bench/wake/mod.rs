//! "Model only what a scene needs": how much of the wake a proof can leave out.
//!
//! A scene that observes only front quantities (peak velocities, arrival times) could leave
//! out the wake from the time it provably cannot reach the front any more. The criterion used
//! here is sufficient and rigorous:
//!
//! Let the block `B` = grains `0..=j` be separated from grain `j + 1` by an open gap at time
//! `T`. As long as `B` touches nothing outside itself, its mass `M`, momentum `P` and energy
//! `E` (kinetic energy plus the potentials of its own contacts) are conserved, so its internal
//! energy `E_int = E - P^2 / (2 M)` bounds the kinetic energy relative to its centre of mass:
//! with `u_i = v_i - P / M`, `sum m_i u_i = 0` and `sum m_i u_i^2 / 2 <= E_int` (contact
//! potentials are never negative). The largest `u_j` these allow is
//! `sqrt(2 E_int (M - m_j) / (m_j M))` (the other grains share `-m_j u_j` in proportion to
//! their masses), so
//!
//! `x_j(t) <= x_j(T) + s (t - T)`, with `s = P / M + sqrt(2 E_int (M - m_j) / (m_j M))`,
//!
//! up to the first time `B` touches grain `j + 1`. If grain `j + 1` stays above that line
//! until the scene ends, that time never comes: `B` can be left out from `T` on and nothing
//! of grains `j + 1..` changes. The same bound caps the speed of every grain of `B`, so a
//! recorded peak above it is final.
//!
//! [`measure`] applies the criterion to a front-observing scene at times `T` along the run:
//! at each, the longest block that passes, with grain `j + 1`'s trajectory taken from the full
//! run's dense output sampled every [`SAMPLE_DT`]. Sampling can only let a block pass that a
//! continuous check would refuse, so the block sizes (and the saving) are upper bounds. The
//! bench reports them, then leaves out the block at the best cut ([`leave_out`]: the run that
//! does it certifies itself on its own trajectory) and compares every observable with the full
//! run's. The measured bound leaves almost nothing out (performance.md says how much).

pub mod leave_out;

use super::BenchError;
use crate::chain::Chain;
use crate::integrate::{integrate, Settings, State, System, Until};
use crate::observe::{TrajectoryRow, TrajectorySampler};
use serde::Serialize;

/// Sampling interval of grain `j + 1`'s trajectory.
pub const SAMPLE_DT: f64 = 0.05;
/// Small radius and exponent of the measured scene (the canonical chain, longer).
const R: f64 = 0.3;
const EXPONENT: f64 = 2.5;
/// Tolerance of the measured run.
const RTOL: f64 = 1e-10;

/// The isolated-block bound at one time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlockBound {
    /// Last grain of the block `0..=j`.
    pub j: usize,
    /// `P / M`.
    pub centre_velocity: f64,
    /// `E_int = E - P^2 / (2 M)`.
    pub internal_energy: f64,
    /// `s`: the bound on the speed of grain `j` while the block is isolated.
    pub speed: f64,
}

/// The largest speed relative to the centre of mass that a grain of mass `m_i` can have in an
/// isolated block of mass `mass` and internal energy `internal`:
/// `sqrt(2 E_int (M - m_i) / (m_i M))` (module doc).
pub fn relative_speed_cap(internal: f64, mass: f64, m_i: f64) -> f64 {
    (2.0 * internal * (mass - m_i) / (m_i * mass)).sqrt()
}

/// The bound of the block `0..=j` in the state `x`, `v` (module doc); `None` unless contact
/// `j` is open.
pub fn block_bound(sys: &System, x: &[f64], v: &[f64], j: usize) -> Option<BlockBound> {
    let m = sys.masses();
    if j + 1 >= x.len() || x[j] >= x[j + 1] {
        return None;
    }
    let mass: f64 = m[..=j].iter().sum();
    let p: f64 = (0..=j).map(|i| m[i] * v[i]).sum();
    let kinetic: f64 = (0..=j).map(|i| 0.5 * m[i] * v[i] * v[i]).sum();
    let potential: f64 = (0..j)
        .map(|c| sys.contact_potential(c, x[c] - x[c + 1]))
        .sum();
    let internal = (kinetic + potential - p * p / (2.0 * mass)).max(0.0);
    let relative = relative_speed_cap(internal, mass, m[j]);
    Some(BlockBound {
        j,
        centre_velocity: p / mass,
        internal_energy: internal,
        speed: p / mass + relative,
    })
}

/// One time of the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WakeRow {
    /// The time `T`.
    pub t: f64,
    /// Grains that have moved by `T` (the pulse and its wake).
    pub moving: usize,
    /// The longest block that passes the criterion to the scene's end (`None`: none does).
    pub block: Option<BlockBound>,
}

impl WakeRow {
    /// Grains the block would leave out.
    pub fn left_out(&self) -> usize {
        self.block.map_or(0, |b| b.j + 1)
    }
}

/// The measurement on one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WakeMeasurement {
    /// Large granules of the decorated chain.
    pub large: usize,
    /// Small radius.
    pub r: f64,
    /// End of the scene.
    pub t_end: f64,
    /// One row per checked time.
    pub rows: Vec<WakeRow>,
    /// The leaving-out at [`WakeMeasurement::best_cut`], run and compared with the full run
    /// ([`leave_out`]); `None` when no block passes at any checked time.
    pub leave_out: Option<leave_out::LeaveOut>,
}

impl WakeMeasurement {
    /// The row whose block leaves out the most grain-time, `(j + 1) (t_end - T)`: its `(T, j)`.
    pub fn best_cut(&self) -> Option<(f64, usize)> {
        self.rows
            .iter()
            .filter_map(|r| r.block.map(|b| (r.t, b.j)))
            .max_by(|a, b| {
                let gain = |(t, j): (f64, usize)| (j + 1) as f64 * (self.t_end - t);
                gain(*a).total_cmp(&gain(*b))
            })
    }

    /// The upper bound on the saving: grains left out over grains moving, summed over the
    /// checked times.
    pub fn saving_fraction(&self) -> f64 {
        let left: usize = self.rows.iter().map(WakeRow::left_out).sum();
        let moving: usize = self.rows.iter().map(|r| r.moving).sum();
        left as f64 / moving.max(1) as f64
    }
}

/// Whether the line of `bound` from `rows[from]` stays below grain `j + 1` in every later row.
fn passes(rows: &[TrajectoryRow], from: usize, b: &BlockBound) -> bool {
    let at = &rows[from];
    rows[from..]
        .iter()
        .all(|r| r.x[b.j + 1] > at.x[b.j] + b.speed * (r.t - at.t))
}

/// The longest passing block at `rows[from]`.
fn longest_block(sys: &System, rows: &[TrajectoryRow], from: usize) -> Option<BlockBound> {
    let row = &rows[from];
    (0..row.x.len().saturating_sub(1))
        .rev()
        .filter_map(|j| block_bound(sys, &row.x, &row.v, j))
        .find(|b| passes(rows, from, b))
}

/// The full run's trajectory, sampled every [`SAMPLE_DT`].
pub fn trajectory(sys: &System, t_end: f64) -> Result<Vec<TrajectoryRow>, BenchError> {
    let mut sampler = TrajectorySampler::new(sys.len(), SAMPLE_DT)?;
    let init = State::impact(sys.len(), 1.0);
    let run = integrate(
        sys,
        &init,
        &Settings::dop853(RTOL, Until::Time(t_end)),
        &mut sampler,
    )?;
    if run.stop.is_failure() {
        return Err(BenchError::RunFailed {
            what: "the wake measurement's run".into(),
            stop: run.stop.name(),
        });
    }
    Ok(sampler.into_rows())
}

/// The criterion on the decorated chain of `large` granules (r = 0.3, n = 5/2) to `t_end`,
/// checked every `every` time units (not at `t_end` itself, where every block passes).
pub fn measure_scene(large: usize, t_end: f64, every: f64) -> Result<WakeMeasurement, BenchError> {
    let chain = Chain::decorated(large, R, EXPONENT)?;
    let sys = System::of_chain(&chain)?;
    let rows = trajectory(&sys, t_end)?;
    let stride = ((every / SAMPLE_DT).round() as usize).max(1);
    let checked = (stride..rows.len().saturating_sub(1))
        .step_by(stride)
        .map(|i| WakeRow {
            t: rows[i].t,
            moving: rows[i]
                .v
                .iter()
                .zip(&rows[i].x)
                .filter(|(v, x)| **v != 0.0 || **x != 0.0)
                .count(),
            block: longest_block(&sys, &rows, i),
        })
        .collect();
    Ok(WakeMeasurement {
        large,
        r: R,
        t_end,
        rows: checked,
        leave_out: None,
    })
}

/// The bench's measurement: N = 300 to t = 400 (the pulse reaches the end near t = 380),
/// every 20 time units; `--quick`: N = 100 to t = 150, every 10. Then the leaving-out at the
/// best cut, against the full run, each timed over `repetitions` runs.
pub fn measure(quick: bool, repetitions: usize) -> Result<WakeMeasurement, BenchError> {
    let mut m = if quick {
        measure_scene(100, 150.0, 10.0)?
    } else {
        measure_scene(300, 400.0, 20.0)?
    };
    if let Some((cut, j)) = m.best_cut() {
        let rtol = leave_out::LEAVE_OUT_RTOL;
        m.leave_out = Some(leave_out::compare(
            m.large,
            m.t_end,
            cut,
            j,
            rtol,
            repetitions,
        )?);
    }
    Ok(m)
}

/// The section of performance.md.
pub fn section(out: &mut String, m: &WakeMeasurement) {
    use std::fmt::Write;
    out.push_str("## Model only what a scene needs: leaving out the wake\n\n");
    let _ = writeln!(
        out,
        "Criterion (`bench::wake`, stated in full there): a block of grains `0..=j` behind an \
         open gap is isolated; its momentum P, mass M and energy E are conserved until it \
         touches grain j+1, so grain j cannot move faster than `s = P/M + sqrt(2 E_int (M - \
         m_j) / (m_j M))`, `E_int = E - P^2/(2M)`. If grain j+1 stays above the line `x_j(T) + \
         s (t - T)` until the scene ends, the block can be left out from T on without changing \
         anything ahead of it. Measured on the decorated chain N = {}, r = {}, to t = {}, with \
         grain j+1 sampled every {} on the full run (sampling can only overstate the blocks).\n",
        m.large, m.r, m.t_end, SAMPLE_DT
    );
    out.push_str(
        "| T | grains moving | grains the proof leaves out | P/M of the block | E_int | s |\n",
    );
    out.push_str("|---|---|---|---|---|---|\n");
    for r in &m.rows {
        match r.block {
            Some(b) => {
                let _ = writeln!(
                    out,
                    "| {:.0} | {} | {} | {:.4} | {:.3e} | {:.4} |",
                    r.t,
                    r.moving,
                    b.j + 1,
                    b.centre_velocity,
                    b.internal_energy,
                    b.speed
                );
            }
            None => {
                let _ = writeln!(out, "| {:.0} | {} | 0 | - | - | - |", r.t, r.moving);
            }
        }
    }
    let _ = writeln!(
        out,
        "\nAt most {:.2}% of the moving grains (summed over the checked times) can be left \
         out: the wake's internal energy lets its right end move faster than the grain ahead \
         of it recedes, for every block but the few grains at the left end that fly \
         backwards.\n",
        100.0 * m.saving_fraction()
    );
    match &m.leave_out {
        Some(l) => leave_out::section(out, l),
        None => out.push_str("No block passes at any checked time: nothing was left out.\n\n"),
    }
}
