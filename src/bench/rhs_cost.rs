//! The right-hand side against the cost of the contact forces, and the stage arithmetic against
//! the right-hand side (the goal "the right-hand side within 2x of the cost of computing
//! each active contact force once; the stage arithmetic no more costly than the right-hand
//! side").
//!
//! On the canonical scene's state at [`STATE_TIME`] (mid-pulse), with every grain the pulse has
//! reached integrated (`m` grains, `2m+1` components), this times, in nanoseconds per call:
//! - the integrator's own right-hand side (`rk::rhs` through [`RhsProbe::rhs`]);
//! - the floor: a plain loop computing each of the `m-1` active contact forces once
//!   ([`System::contact_force`]) and summing them into the `m` accelerations ([`floor`]);
//! - one stage combination (`rk::combine` through [`RhsProbe::combine`]) with the widest DOP853
//!   row, and the 12 combinations of one step attempt.
//!
//! Each is a median (min, max) of [`REPETITIONS`] repetitions of a batch of calls lasting about
//! [`BATCH_SECONDS`]; the four batches alternate within each repetition, so that a change of
//! the machine's speed hits all of them alike. Inputs and outputs pass `std::hint::black_box`.

use super::{BenchError, Row, Timing};
use crate::chain::Chain;
use crate::integrate::{integrate, RhsProbe, Settings, State, System, Until};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

/// The time of the canonical state that is probed (the pulse is mid-chain, the wake active).
pub const STATE_TIME: f64 = 50.0;
/// Tolerance of the run to [`STATE_TIME`].
pub const STATE_RTOL: f64 = 1e-10;
/// Repetitions of every cost.
pub const REPETITIONS: usize = 9;
/// Repetitions with `--quick`.
pub const QUICK_REPETITIONS: usize = 5;
/// Target wall time of one batch of calls (s).
pub const BATCH_SECONDS: f64 = 0.02;
/// Target wall time of one batch with `--quick` (s).
pub const QUICK_BATCH_SECONDS: f64 = 0.01;
/// Goal: right-hand side / floor at most this.
pub const RHS_GOAL: f64 = 2.0;
/// Goal: stage arithmetic / right-hand side at most this.
pub const STAGE_GOAL: f64 = 1.0;
/// The step size of the attempt whose stage derivatives the combinations read.
const PROBE_STEP: f64 = 1e-2;
/// The scene key of the JSON rows.
pub const SCENE: &str = "canonical-rhs-cost";

/// What was measured (times in ns per call).
#[derive(Debug, Clone, PartialEq)]
pub struct RhsCost {
    /// Grains of the chain.
    pub grains: usize,
    /// Integrated grains `m` (every grain the pulse has reached).
    pub integrated: usize,
    /// Grains the active window integrates at the same state (for comparison).
    pub window: usize,
    /// Active contacts of the floor (between integrated grains), `m - 1`.
    pub contacts: usize,
    /// Components `2m + 1`.
    pub components: usize,
    /// The widest stage row and its number of terms.
    pub widest_row: (usize, usize),
    /// Stage combinations of one attempt and their terms in all.
    pub step_combinations: (usize, usize),
    /// Right-hand-side evaluations of one attempt, as the stepper does and counts them.
    pub rhs_per_attempt: usize,
    /// Calls per batch: right-hand side, floor, widest combination, the attempt's combinations.
    pub calls: [u64; 4],
    /// One right-hand side.
    pub rhs: Timing,
    /// The floor.
    pub floor: Timing,
    /// One combination with the widest row.
    pub combine: Timing,
    /// The combinations of one attempt (all stage rows).
    pub step_combine: Timing,
}

/// `a / b`, `None` unless both are finite and `b > 0`.
pub fn ratio(a: f64, b: f64) -> Option<f64> {
    (a.is_finite() && b.is_finite() && b > 0.0).then(|| a / b)
}

/// "met" when `r <= goal`, "NOT met" otherwise or without a ratio.
pub fn verdict(r: Option<f64>, goal: f64) -> &'static str {
    match r {
        Some(r) if r <= goal => "met",
        _ => "NOT met",
    }
}

/// Nanoseconds with four significant digits at most (`123.4`, `12.35`, `1.235`, `12345`).
pub fn ns(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    let a = x.abs();
    if a >= 1000.0 {
        format!("{x:.0}")
    } else if a >= 100.0 {
        format!("{x:.1}")
    } else if a >= 10.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

fn fmt_ratio(r: Option<f64>) -> String {
    r.map_or("-".into(), |r| format!("{r:.2}"))
}

impl RhsCost {
    /// Right-hand side / floor.
    pub fn rhs_over_floor(&self) -> Option<f64> {
        ratio(self.rhs.median, self.floor.median)
    }
    /// One combination with the widest row / one right-hand side.
    pub fn combine_over_rhs(&self) -> Option<f64> {
        ratio(self.combine.median, self.rhs.median)
    }
    /// The right-hand sides of one attempt (ns).
    pub fn step_rhs(&self) -> f64 {
        self.rhs_per_attempt as f64 * self.rhs.median
    }
    /// The stage combinations of one attempt / its right-hand sides.
    pub fn step_combine_over_rhs(&self) -> Option<f64> {
        ratio(self.step_combine.median, self.step_rhs())
    }

    /// The JSON rows: `wall_seconds` is the time of one call (s), `grains` the chain's.
    pub fn rows(&self) -> Vec<Row> {
        let m = self.integrated;
        let per_call = |t: &Timing| Timing {
            median: t.median * 1e-9,
            min: t.min * 1e-9,
            max: t.max * 1e-9,
            repetitions: t.repetitions,
        };
        let setting = |what: &str| format!("t={STATE_TIME}, m={m}, {what}, seconds per call");
        let mut rows = vec![
            Row::timed(
                SCENE,
                "ours-rhs",
                setting("one right-hand side"),
                self.grains,
                per_call(&self.rhs),
            ),
            Row::timed(
                SCENE,
                "contact-force-floor",
                setting(&format!("{} contact forces once", self.contacts)),
                self.grains,
                per_call(&self.floor),
            ),
            Row::timed(
                SCENE,
                "ours-stage-combination",
                setting(&format!(
                    "row {} ({} terms) over {} components",
                    self.widest_row.0, self.widest_row.1, self.components
                )),
                self.grains,
                per_call(&self.combine),
            ),
            Row::timed(
                SCENE,
                "ours-stage-combinations-attempt",
                setting(&format!(
                    "{} combinations ({} terms) of one attempt",
                    self.step_combinations.0, self.step_combinations.1
                )),
                self.grains,
                per_call(&self.step_combine),
            ),
        ];
        for r in &mut rows {
            r.extra.method_name = r.method.clone();
        }
        rows
    }
}

/// The floor: each of the `x.len() - 1` contact forces between consecutive grains
/// `first, first + 1, ..` computed once and summed into the accelerations `acc`.
#[inline(never)]
pub fn floor(sys: &System, first: usize, x: &[f64], inv: &[f64], acc: &mut [f64]) {
    let m = x.len();
    if m == 0 {
        return;
    }
    let mut left = 0.0;
    for i in 0..m - 1 {
        let f = sys.contact_force(first + i, x[i] - x[i + 1]);
        acc[i] = (left - f) * inv[i];
        left = f;
    }
    acc[m - 1] = left * inv[m - 1];
}

/// The four timed things.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Rhs,
    Floor,
    Combine,
    StepCombine,
}

const KINDS: [Kind; 4] = [Kind::Rhs, Kind::Floor, Kind::Combine, Kind::StepCombine];

struct Bench<'a> {
    sys: &'a System,
    probe: RhsProbe<'a>,
    first: usize,
    x: Vec<f64>,
    inv: Vec<f64>,
    acc: Vec<f64>,
    widest: usize,
}

impl Bench<'_> {
    /// `calls` calls of `kind`; returns the wall time (s).
    fn batch(&mut self, kind: Kind, calls: u64) -> f64 {
        let start = Instant::now();
        match kind {
            Kind::Rhs => {
                for _ in 0..calls {
                    black_box(black_box(&mut self.probe).rhs());
                }
            }
            Kind::Floor => {
                for _ in 0..calls {
                    floor(
                        self.sys,
                        self.first,
                        black_box(&self.x),
                        &self.inv,
                        &mut self.acc,
                    );
                    black_box(&mut self.acc);
                }
            }
            Kind::Combine => {
                for _ in 0..calls {
                    black_box(black_box(&mut self.probe).combine(black_box(self.widest)));
                }
            }
            Kind::StepCombine => {
                for _ in 0..calls {
                    for row in RhsProbe::stage_rows() {
                        black_box(black_box(&mut self.probe).combine(black_box(row)));
                    }
                }
            }
        }
        start.elapsed().as_secs_f64()
    }

    /// Calls per batch of about `seconds`: a doubling warm-up up to a tenth of that, then the
    /// fastest of three batches of that size sets the time per call (a slow first batch, or a
    /// moment of load on the machine, must not shrink the batches).
    fn calibrate(&mut self, kind: Kind, seconds: f64) -> u64 {
        let mut calls = 16u64;
        while calls < 1 << 40 && self.batch(kind, calls) < 0.1 * seconds {
            calls *= 2;
        }
        let per = (0..3)
            .map(|_| self.batch(kind, calls) / calls as f64)
            .fold(f64::INFINITY, f64::min);
        ((seconds / per.max(1e-12)) as u64).clamp(16, 1 << 40)
    }
}

/// The canonical system and its state at [`STATE_TIME`].
fn canonical_state() -> Result<(System, State), BenchError> {
    let chain = Chain::decorated(50, 0.3, 2.5)?;
    let sys = System::of_chain(&chain)?;
    let s0 = State::impact(sys.len(), 1.0);
    let run = integrate(
        &sys,
        &s0,
        &Settings::dop853(STATE_RTOL, Until::Time(STATE_TIME)),
        &mut (),
    )?;
    if run.stop.is_failure() {
        return Err(BenchError::RunFailed {
            what: format!("canonical scene to t = {STATE_TIME}"),
            stop: run.stop.name(),
        });
    }
    Ok((sys, run.state))
}

/// Measures the four costs (see the module docs).
///
/// # Errors
/// [`BenchError`] when the canonical scene cannot be built or run.
pub fn measure(quick: bool) -> Result<RhsCost, BenchError> {
    let (reps, seconds) = if quick {
        (QUICK_REPETITIONS, QUICK_BATCH_SECONDS)
    } else {
        (REPETITIONS, BATCH_SECONDS)
    };
    let (sys, state) = canonical_state()?;
    let window = RhsProbe::new(&sys, &state, false, PROBE_STEP)
        .grains()
        .len();
    let probe = RhsProbe::new(&sys, &state, true, PROBE_STEP);
    let grains = probe.grains().to_vec();
    let m = grains.len();
    let first = grains.first().copied().unwrap_or(0);
    // Every grain the pulse has reached: a contiguous run of grains, m - 1 contacts between.
    debug_assert!(grains.iter().enumerate().all(|(i, &g)| g == first + i));
    let x = probe.state()[..m].to_vec();
    let inv = sys.inv_masses()[first..first + m].to_vec();
    let widest = RhsProbe::widest_row();
    let mut b = Bench {
        sys: &sys,
        probe,
        first,
        x,
        inv,
        acc: vec![0.0; m],
        widest,
    };
    let calls = KINDS.map(|k| b.calibrate(k, seconds));
    let mut samples: [Vec<f64>; 4] = Default::default();
    for _ in 0..reps {
        for (i, &k) in KINDS.iter().enumerate() {
            samples[i].push(b.batch(k, calls[i]) * 1e9 / calls[i] as f64);
        }
    }
    let timing = |i: usize| {
        Timing::of(&samples[i]).unwrap_or(Timing {
            median: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
            repetitions: samples[i].len(),
        })
    };
    let rows: Vec<usize> = RhsProbe::stage_rows().collect();
    Ok(RhsCost {
        grains: sys.len(),
        integrated: m,
        window,
        contacts: m.saturating_sub(1),
        components: 2 * m + 1,
        widest_row: (widest, RhsProbe::row_len(widest)),
        step_combinations: (rows.len(), rows.iter().map(|&r| RhsProbe::row_len(r)).sum()),
        rhs_per_attempt: RhsProbe::rhs_per_attempt(),
        calls,
        rhs: timing(0),
        floor: timing(1),
        combine: timing(2),
        step_combine: timing(3),
    })
}

/// The section of `performance.md`.
pub fn section(out: &mut String, c: &RhsCost) {
    const VOLATILE: &str = "<!-- volatile -->";
    out.push_str("## Right-hand side against the cost of the contact forces\n\n");
    let _ = writeln!(
        out,
        "State: the canonical scene (decorated, N = 50, r = 0.3, n = 5/2) integrated by ours to \
         t = {STATE_TIME} (rtol {STATE_RTOL:e}), mid-pulse. Integrated: every grain the pulse has \
         reached, m = {} of {} grains, {} components (the active window at this state holds {} \
         grains). Each cost is in ns per call, the median (min, max) of {} repetitions of a batch \
         of calls (batches of the four alternate within a repetition); inputs and outputs pass \
         `std::hint::black_box`. The floor is a plain loop computing each of the m - 1 = {} \
         active contact forces once (`System::contact_force`) and summing them into the m \
         accelerations; the right-hand side (`rk::rhs`, the stepper's own, called through \
         `integrate::RhsProbe`) also writes the m velocity derivatives and dt/ds.\n",
        c.integrated, c.grains, c.components, c.window, c.rhs.repetitions, c.contacts
    );
    out.push_str("| cost | calls per batch | ns per call | min | max |\n|---|---|---|---|---|\n");
    let line = |out: &mut String, what: String, calls: u64, t: &Timing| {
        let _ = writeln!(
            out,
            "| {what} | {calls} | {} | {} | {} | {VOLATILE}",
            ns(t.median),
            ns(t.min),
            ns(t.max)
        );
    };
    line(
        out,
        format!("right-hand side, {} grains", c.integrated),
        c.calls[0],
        &c.rhs,
    );
    line(
        out,
        format!("floor: {} contact forces once", c.contacts),
        c.calls[1],
        &c.floor,
    );
    line(
        out,
        format!(
            "one stage combination, widest DOP853 row ({}, {} terms), {} components",
            c.widest_row.0, c.widest_row.1, c.components
        ),
        c.calls[2],
        &c.combine,
    );
    line(
        out,
        format!(
            "the {} stage combinations of one step attempt ({} terms)",
            c.step_combinations.0, c.step_combinations.1
        ),
        c.calls[3],
        &c.step_combine,
    );
    let _ = writeln!(
        out,
        "\nPer step attempt: {} right-hand sides (the stepper evaluates the first stage anew in \
         every attempt, no first-same-as-last reuse) = {} ns, and {} stage combinations = {} ns \
         {VOLATILE}. An accepted step adds the dense output: 3 right-hand sides and 3 \
         combinations more, not counted here.\n",
        c.rhs_per_attempt,
        ns(c.step_rhs()),
        c.step_combinations.0,
        ns(c.step_combine.median)
    );
    out.push_str("Goals, as measured in this run:\n\n");
    let r = c.rhs_over_floor();
    let _ = writeln!(
        out,
        "- right-hand side within {RHS_GOAL}x of the floor: {} ns / {} ns = {}: {} {VOLATILE}",
        ns(c.rhs.median),
        ns(c.floor.median),
        fmt_ratio(r),
        verdict(r, RHS_GOAL)
    );
    let s = c.step_combine_over_rhs();
    let _ = writeln!(
        out,
        "- stage arithmetic no more costly than the right-hand side, per step attempt ({} \
         combinations against {} right-hand sides): {} ns / {} ns = {}: {} {VOLATILE}",
        c.step_combinations.0,
        c.rhs_per_attempt,
        ns(c.step_combine.median),
        ns(c.step_rhs()),
        fmt_ratio(s),
        verdict(s, STAGE_GOAL)
    );
    let w = c.combine_over_rhs();
    let _ = writeln!(
        out,
        "- the same per call (the widest combination against one right-hand side): {} ns / {} ns \
         = {}: {} {VOLATILE}\n",
        ns(c.combine.median),
        ns(c.rhs.median),
        fmt_ratio(w),
        verdict(w, STAGE_GOAL)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(median: f64) -> Timing {
        Timing {
            median,
            min: 0.9 * median,
            max: 1.2 * median,
            repetitions: 5,
        }
    }

    fn fake() -> RhsCost {
        RhsCost {
            grains: 99,
            integrated: 60,
            window: 20,
            contacts: 59,
            components: 121,
            widest_row: (11, 9),
            step_combinations: (12, 53),
            rhs_per_attempt: 13,
            calls: [1000, 2000, 3000, 400],
            rhs: t(300.0),
            floor: t(100.0),
            combine: t(150.0),
            step_combine: t(2600.0),
        }
    }

    #[test]
    fn ratios_and_verdicts() {
        let c = fake();
        assert_eq!(c.rhs_over_floor(), Some(3.0));
        assert_eq!(c.combine_over_rhs(), Some(0.5));
        assert_eq!(c.step_rhs(), 3900.0);
        assert_eq!(c.step_combine_over_rhs(), Some(2600.0 / 3900.0));
        assert_eq!(ratio(1.0, 0.0), None);
        assert_eq!(ratio(f64::NAN, 1.0), None);
        assert_eq!(verdict(Some(2.0), 2.0), "met");
        assert_eq!(verdict(Some(2.01), 2.0), "NOT met");
        assert_eq!(verdict(None, 2.0), "NOT met");
    }

    #[test]
    fn nanoseconds_keep_four_digits() {
        assert_eq!(ns(12345.6), "12346");
        assert_eq!(ns(123.45), "123.5");
        assert_eq!(ns(12.345), "12.35");
        assert_eq!(ns(1.2345), "1.234");
        assert_eq!(ns(f64::NAN), "-");
    }

    #[test]
    fn the_section_states_floor_ratios_and_verdicts() {
        let mut md = String::new();
        section(&mut md, &fake());
        assert!(md.starts_with("## Right-hand side against the cost of the contact forces"));
        assert!(md.contains("| floor: 59 contact forces once | 2000 | 100.0 | 90.00 | 120.0 |"));
        assert!(md.contains("within 2x of the floor: 300.0 ns / 100.0 ns = 3.00: NOT met"));
        assert!(
            md.contains("13 right-hand sides") && md.contains("= 3900 ns, and 12 stage"),
            "{md}"
        );
        assert!(md.contains("2600 ns / 3900 ns = 0.67: met"), "{md}");
        assert!(md.contains("150.0 ns / 300.0 ns = 0.50: met"), "{md}");
        assert!(md.contains("m = 60 of 99 grains, 121 components"));
        // Every line holding a measured time or ratio is marked volatile.
        let timed = |l: &str| {
            (l.starts_with("| ") && !l.starts_with("| cost"))
                || l.starts_with("- ")
                || l.starts_with("Per step")
        };
        assert_eq!(md.lines().filter(|l| timed(l)).count(), 8);
        for l in md.lines().filter(|l| timed(l)) {
            assert!(l.contains("<!-- volatile -->"), "not marked: {l}");
        }
    }

    #[test]
    fn rows_give_seconds_per_call() {
        let rows = fake().rows();
        assert_eq!(rows.len(), 4);
        assert!(rows.iter().all(|r| r.scene == SCENE && r.grains == 99));
        assert_eq!(rows[0].method, "ours-rhs");
        assert!((rows[0].wall_seconds.unwrap() - 300e-9).abs() < 1e-20);
        assert_eq!(rows[1].repetitions, 5);
        assert!(rows[2]
            .setting
            .contains("row 11 (9 terms) over 121 components"));
    }

    #[test]
    fn the_floor_sums_each_force_into_both_grains() {
        let sys = System::new(vec![1.0, 2.0, 4.0], vec![1.0, 3.0], 2.0).unwrap();
        let x = [0.5, 0.25, 0.25];
        let inv = [1.0, 0.5, 0.25];
        let mut acc = [f64::NAN; 3];
        floor(&sys, 0, &x, &inv, &mut acc);
        for (i, a) in acc.iter().enumerate() {
            assert_eq!(*a, sys.acceleration(&x, i));
        }
    }
}
