//! "Model only what a scene needs": how much of the wake a proof can leave out. Run with
//! `cargo run --release --example wake_leave_out [-- --quick]`; it prints its findings as
//! markdown. Measured: the proof leaves out almost nothing (well under 1% of the work), which
//! is why no scene of the library does it.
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

mod leave_out;

use decochain::chain::Chain;
use decochain::integrate::{integrate, Settings, State, System, Until};
use decochain::observe::{TrajectoryRow, TrajectorySampler};
use serde::Serialize;

/// Any failure of the measurement (an example program reports and exits).
type Error = Box<dyn std::error::Error>;

const VOLATILE: &str = "<!-- volatile -->";

fn sci(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.2e}"))
}

fn secs(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{:.3} ms", v * 1e3))
}

fn main() -> Result<(), Error> {
    let quick = std::env::args().any(|a| a == "--quick");
    let m = measure(quick, 3)?;
    let mut out = String::new();
    section(&mut out, &m);
    print!("{out}");
    Ok(())
}

/// Sampling interval of grain `j + 1`'s trajectory.
const SAMPLE_DT: f64 = 0.05;
/// Small radius and exponent of the measured scene (the canonical chain, longer).
const R: f64 = 0.3;
const EXPONENT: f64 = 2.5;
/// Tolerance of the measured run.
const RTOL: f64 = 1e-10;

/// The isolated-block bound at one time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct BlockBound {
    /// Last grain of the block `0..=j`.
    j: usize,
    /// `P / M`.
    centre_velocity: f64,
    /// `E_int = E - P^2 / (2 M)`.
    internal_energy: f64,
    /// `s`: the bound on the speed of grain `j` while the block is isolated.
    speed: f64,
}

/// The largest speed relative to the centre of mass that a grain of mass `m_i` can have in an
/// isolated block of mass `mass` and internal energy `internal`:
/// `sqrt(2 E_int (M - m_i) / (m_i M))` (module doc).
fn relative_speed_cap(internal: f64, mass: f64, m_i: f64) -> f64 {
    (2.0 * internal * (mass - m_i) / (m_i * mass)).sqrt()
}

/// The bound of the block `0..=j` in the state `x`, `v` (module doc); `None` unless contact
/// `j` is open.
fn block_bound(sys: &System, x: &[f64], v: &[f64], j: usize) -> Option<BlockBound> {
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
struct WakeRow {
    /// The time `T`.
    t: f64,
    /// Grains that have moved by `T` (the pulse and its wake).
    moving: usize,
    /// The longest block that passes the criterion to the scene's end (`None`: none does).
    block: Option<BlockBound>,
}

impl WakeRow {
    /// Grains the block would leave out.
    fn left_out(&self) -> usize {
        self.block.map_or(0, |b| b.j + 1)
    }
}

/// The measurement on one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct WakeMeasurement {
    /// Large granules of the decorated chain.
    large: usize,
    /// Small radius.
    r: f64,
    /// End of the scene.
    t_end: f64,
    /// One row per checked time.
    rows: Vec<WakeRow>,
    /// The leaving-out at [`WakeMeasurement::best_cut`], run and compared with the full run
    /// ([`leave_out`]); `None` when no block passes at any checked time.
    leave_out: Option<leave_out::LeaveOut>,
}

impl WakeMeasurement {
    /// The row whose block leaves out the most grain-time, `(j + 1) (t_end - T)`: its `(T, j)`.
    fn best_cut(&self) -> Option<(f64, usize)> {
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
    fn saving_fraction(&self) -> f64 {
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
fn trajectory(sys: &System, t_end: f64) -> Result<Vec<TrajectoryRow>, Error> {
    let mut sampler = TrajectorySampler::new(sys.len(), SAMPLE_DT)?;
    let init = State::impact(sys.len(), 1.0);
    let run = integrate(
        sys,
        &init,
        &Settings::dop853(RTOL, Until::Time(t_end)),
        &mut sampler,
    )?;
    if run.stop.is_failure() {
        return Err(format!("the wake measurement's run failed ({})", run.stop.name()).into());
    }
    Ok(sampler.into_rows())
}

/// The criterion on the decorated chain of `large` granules (r = 0.3, n = 5/2) to `t_end`,
/// checked every `every` time units (not at `t_end` itself, where every block passes).
fn measure_scene(large: usize, t_end: f64, every: f64) -> Result<WakeMeasurement, Error> {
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
fn measure(quick: bool, repetitions: usize) -> Result<WakeMeasurement, Error> {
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
fn section(out: &mut String, m: &WakeMeasurement) {
    use std::fmt::Write;
    out.push_str("## Model only what a scene needs: leaving out the wake\n\n");
    let _ = writeln!(
        out,
        "Criterion (`examples/wake_leave_out/main.rs`, stated in full there): a block of grains `0..=j` behind an \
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

#[cfg(test)]
mod tests {
    use super::*;
    use decochain::chain::Chain;
    use decochain::integrate::System;

    /// The wake criterion on a decorated chain N = 40 to t = 80: its premise holds
    /// on the run itself (while a passing block stays isolated, its last grain never crosses the
    /// line that bounds it, and no grain of it exceeds the speed bound), and the blocks it finds
    /// are few grains at the left end, behind open gaps.
    #[test]
    fn the_wake_criterion_bounds_what_it_leaves_out() {
        let m = measure_scene(40, 80.0, 10.0).unwrap();
        let sys = System::of_chain(&Chain::decorated(40, 0.3, 2.5).unwrap()).unwrap();
        let rows = trajectory(&sys, 80.0).unwrap();
        println!(
            "wake N = 40: left out {:?} of moving {:?}; saving at most {:.2}%",
            m.rows.iter().map(|r| r.left_out()).collect::<Vec<_>>(),
            m.rows.iter().map(|r| r.moving).collect::<Vec<_>>(),
            100.0 * m.saving_fraction()
        );
        assert_eq!(m.rows.len(), 7, "T = 10, 20, ..., 70");
        let mut found = 0;
        for r in &m.rows {
            assert!(r.left_out() <= r.moving, "{r:?}");
            let Some(b) = r.block else { continue };
            found += 1;
            let from = rows.iter().position(|s| s.t == r.t).unwrap();
            let at = &rows[from];
            assert!(at.x[b.j] < at.x[b.j + 1], "contact {} is open at T", b.j);
            let masses = sys.masses();
            let mass: f64 = masses[..=b.j].iter().sum();
            for later in &rows[from..] {
                // The line bounds grain j, and the isolated block keeps its momentum.
                assert!(later.x[b.j] <= at.x[b.j] + b.speed * (later.t - at.t) + 1e-12);
                let p: f64 = (0..=b.j).map(|i| masses[i] * later.v[i]).sum();
                assert!(
                    (p / mass - b.centre_velocity).abs() <= 1e-9,
                    "{r:?} at {}",
                    later.t
                );
                for (m_i, v_i) in masses[..=b.j].iter().zip(&later.v) {
                    let cap = (2.0 * b.internal_energy * (mass - m_i) / (m_i * mass)).sqrt();
                    assert!((v_i - b.centre_velocity).abs() <= cap * (1.0 + 1e-9) + 1e-12);
                }
            }
        }
        assert!(found > 0, "no block passes on this chain");
        assert!(m.saving_fraction() < 0.5);
    }

    /// "Model only what a scene needs": the wake left out at the criterion's best cut on
    /// the decorated chain N = 40 to t = 80 changes no observable of the scene by more than 1e-12
    /// (peak velocities absolute, arrival times relative: `leave_out::UNCHANGED`), with the proof
    /// certified on the left-out run itself, and saves work. A block the criterion does not pass,
    /// forced out at the same cut, fails its certificate.
    #[test]
    fn leaving_out_the_wake_changes_no_front_observable() {
        let m = measure_scene(40, 80.0, 10.0).unwrap();
        let (cut, j) = m.best_cut().unwrap();
        let l = leave_out::compare(40, 80.0, cut, j, 1e-12, 1).unwrap();
        println!("{l:#?}");
        assert!(l.certified, "smallest margin {}", l.closest);
        let (c, r) = (&l.compared, &l.restarted);
        assert_eq!(c.ahead + c.final_in_block + c.open_in_block, 40);
        assert!(
            c.ahead >= 38,
            "large granules ahead of the block: {}",
            c.ahead
        );
        assert!(c.peak <= 1e-12, "peaks: {:e}", c.peak);
        assert!(
            c.arrival_relative <= 1e-12,
            "arrivals: {:e} relative ({:e} absolute)",
            c.arrival_relative,
            c.arrival
        );
        assert_eq!(c.arrival_mismatches, 0);
        assert!(l.unchanged());
        // The control compares every granule, and differs by the step sequence only.
        assert_eq!((r.ahead, r.arrival_mismatches), (40, 0));
        assert!(r.peak <= 1e-12 && r.arrival_relative <= 1e-12, "{r:?}");
        assert!(
            l.left_out.counters.grain_stage_updates < l.full.counters.grain_stage_updates,
            "{:?} vs {:?}",
            l.left_out.counters,
            l.full.counters
        );
        // The longest block behind an open gap at the cut, which the criterion refuses.
        let sys = System::of_chain(&Chain::decorated(40, 0.3, 2.5).unwrap()).unwrap();
        let rows = trajectory(&sys, cut).unwrap();
        let at = rows.last().unwrap();
        assert_eq!(at.t, cut);
        let refused = (j + 1..30)
            .rev()
            .find(|&k| at.x[k] < at.x[k + 1])
            .expect("an open contact in the wake");
        let forced = leave_out::compare(40, 80.0, cut, refused, 1e-12, 1).unwrap();
        println!("forced block 0..={refused}: margin {:e}", forced.closest);
        assert!(!forced.certified);
        assert!(!forced.unchanged());
    }
}
