//! The hard cases of [`crate::hard_cases`], timed: each scene of `verification/scenes/hard/` at
//! rtol = atol = [`HARD_RTOL`], its no-missed-event check made on the last timed run; the long
//! chain N = 10^5 under a wall-time limit. This module times and tables; the check itself is
//! the library's.

use super::markdown::{mark, sci, secs, table, VOLATILE};
use super::precision::variant_key;
use super::{timed, BenchError, BenchOptions, Row, Timing};
use crate::hard_cases::{self, HardCase, HARD_RTOL, HARD_SCENES, LONG_CHAIN};
use crate::work_precision::Variant;
use serde::Serialize;
use std::fmt::Write as _;
use std::time::Duration;

/// The long chain's wall-time limit per run (s), for the run and for its capped run each.
pub const LONG_BUDGET_SECONDS: f64 = 60.0;
/// The same with `--quick`.
pub const QUICK_LONG_BUDGET_SECONDS: f64 = 8.0;
/// Goal: relative energy error at rtol 1e-12 on every hard case but N = 10^5.
pub const ENERGY_GOAL: f64 = 1e-10;
/// Goal: momentum error on every hard case.
pub const MOMENTUM_GOAL: f64 = 1e-12;

/// A hard case and the wall time of its runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimedCase {
    /// The case as run and checked.
    #[serde(flatten)]
    pub case: HardCase,
    pub timing: Timing,
}

impl TimedCase {
    /// The `bench --json` row of this case (scene `hard-<name>`, method `ours-dop853`).
    pub fn row(&self) -> Row {
        let c = &self.case;
        let key = c.scene.strip_prefix("hard/").unwrap_or(&c.scene);
        let v = Variant::Dop853;
        let scene = format!("hard-{key}");
        let row = Row::rung(
            &scene,
            (variant_key(v), v.name()),
            c.rtol,
            c.grains,
            self.timing,
        );
        let mut row = row.counted(&c.counters);
        row.energy_error = Some(c.energy_error);
        row.extra.stopped = c.stopped.clone();
        row
    }
}

/// The long chain's limit per run.
pub fn long_budget(quick: bool) -> f64 {
    super::pick(quick, LONG_BUDGET_SECONDS, QUICK_LONG_BUDGET_SECONDS)
}

/// Every hard case of [`HARD_SCENES`], timed (repetitions as [`timed`]), the long chain under
/// its limit; the last run of each is checked for missed events.
///
/// # Errors
/// [`BenchError`] as [`hard_cases::measure_case`].
pub fn measure(options: &BenchOptions) -> Result<Vec<TimedCase>, BenchError> {
    let mut out = Vec::new();
    for name in HARD_SCENES {
        let limit =
            (name == LONG_CHAIN).then(|| Duration::from_secs_f64(long_budget(options.quick)));
        let (scene, settings) = hard_cases::prepare(name, None)?;
        let (timing, last) = timed(options, || {
            hard_cases::run_watched(&scene, &settings, hard_cases::watchdog(limit))
        });
        let (run, watch) = last?;
        let case = hard_cases::assess(name, &scene, &settings, (&run, &watch), limit)?;
        eprintln!(
            "  {name}: t = {:.1}, {}, {} steps, {:.3} s; no missed event: {}",
            case.t_reached,
            case.stopped.as_deref().unwrap_or(&case.stop),
            case.counters.steps,
            timing.median,
            verdict(&case)
        );
        out.push(TimedCase { case, timing });
    }
    Ok(out)
}

fn verdict(c: &HardCase) -> String {
    c.events
        .verdict()
        .map_or_else(|e| format!("FAILED: {e}"), |()| "passed".into())
}

/// `x <= goal` (false for an error that is not a number: it meets no goal).
fn within(x: f64, goal: f64) -> bool {
    x <= goal
}

/// The goals for the hard cases that this run did not meet, each with its number.
pub fn unmet_goals(cases: &[HardCase]) -> Vec<String> {
    let mut out = Vec::new();
    for c in cases {
        if c.scene != LONG_CHAIN && !within(c.energy_error, ENERGY_GOAL) {
            let energy = sci(Some(c.energy_error));
            out.push(format!(
                "{}: energy error {energy} > {ENERGY_GOAL:e}",
                c.scene
            ));
        }
        if !within(c.momentum_error, MOMENTUM_GOAL) {
            let momentum = sci(Some(c.momentum_error));
            out.push(format!(
                "{}: momentum error {momentum} > {MOMENTUM_GOAL:e}",
                c.scene
            ));
        }
        if let Err(e) = c.events.verdict() {
            out.push(format!("{}: no-missed-event check failed: {e}", c.scene));
        }
        if !c.completed() {
            out.push(format!(
                "{}: did not complete: {} at t = {:.1} ({}/{} large granules set moving)",
                c.scene,
                c.stopped.as_deref().unwrap_or(&c.stop),
                c.t_reached,
                c.front,
                c.large
            ));
        }
    }
    out
}

/// The table of the runs.
pub fn runs_table(cases: &[TimedCase]) -> String {
    table(
        cases,
        &[
            ("scene", &|t| t.case.scene.clone()),
            ("stop reason", &|t| {
                t.case.stopped.clone().unwrap_or(t.case.stop.clone())
            }),
            ("t reached", &|t| format!("{:.1}", t.case.t_reached)),
            ("large granules moving", &|t| {
                format!("{}/{}", t.case.front, t.case.large)
            }),
            ("steps", &|t| t.case.counters.steps.to_string()),
            ("rejected", &|t| t.case.counters.rejected_steps.to_string()),
            ("events", &|t| t.case.counters.events.to_string()),
            ("wall (median)", &|t| secs(Some(t.timing.median))),
            ("min", &|t| secs(Some(t.timing.min))),
            ("max", &|t| secs(Some(t.timing.max))),
            ("reps", &|t| t.timing.repetitions.to_string()),
            ("energy error", &|t| sci(Some(t.case.energy_error))),
            ("momentum error", &|t| sci(Some(t.case.momentum_error))),
            ("no missed event", &|t| verdict(&t.case)),
        ],
        |_| true,
    )
}

/// The table of the no-missed-event checks.
pub fn check_table(cases: &[TimedCase]) -> String {
    let checks = cases
        .iter()
        .map(|t| (&t.case, t.case.events.capped.as_ref()));
    let events = |c: &HardCase| format!("{} (+{})", c.events.physical_events, c.events.round_off);
    table(
        checks,
        &[
            ("scene", &|(c, _)| c.scene.clone()),
            ("shortest contact", &|(c, _)| {
                sci(Some(c.events.shortest_contact))
            }),
            ("cap (max step)", &|(c, _)| sci(Some(c.events.cap))),
            ("longest step", &|(c, _)| sci(Some(c.events.longest_step))),
            ("capped run: stop, t reached, steps", &|(_, k)| {
                k.map_or("not needed (every step <= cap)".into(), |k| {
                    let stop = k.stopped.as_deref().unwrap_or(&k.stop);
                    format!("{stop}, {:.1}, {}", k.t_reached, k.steps)
                })
            }),
            ("events: run / capped run", &|(c, k)| {
                k.map_or(events(c), |k| {
                    format!("{} / {} (+{})", events(c), k.physical_events, k.round_off)
                })
            }),
            ("one to one until", &|(_, k)| {
                k.map_or("whole run".into(), |k| {
                    k.agree_until
                        .map_or("whole runs".into(), |t| format!("t = {t:.3}"))
                })
            }),
            ("events matched", &|(c, k)| {
                k.map_or(c.events.physical_events, |k| k.matched)
                    .to_string()
            }),
        ],
        // A run stopped by its limit has counts that depend on the machine's speed.
        |(c, _)| c.events.budget_stopped,
    )
}

/// The long chain's energy line and the unmet goals.
pub fn goals(cases: &[TimedCase]) -> String {
    let mut out = String::new();
    if let Some(long) = cases
        .iter()
        .map(|t| &t.case)
        .find(|c| c.scene == LONG_CHAIN)
    {
        let _ = writeln!(
            out,
            "N = 10^5: energy error {} after {} steps (to t = {:.1}, {}/{} large granules set \
             moving). {VOLATILE}\n",
            sci(Some(long.energy_error)),
            long.counters.steps,
            long.t_reached,
            long.front,
            long.large,
        );
    }
    // A case stopped by its limit fails its goals by how far the machine got: volatile.
    let unmet: Vec<String> = cases
        .iter()
        .flat_map(|t| {
            let vol = mark(t.case.stopped.is_some());
            let unmet = unmet_goals(std::slice::from_ref(&t.case));
            unmet.into_iter().map(move |u| format!("- {u}{vol}\n"))
        })
        .collect();
    if unmet.is_empty() {
        out + "Unmet: none, in this run.\n"
    } else {
        out + "Unmet (this run):\n\n" + &unmet.concat()
    }
}

/// The values of the section's template: the tolerance, the cap and the limits.
pub fn constants(quick: bool) -> Vec<(&'static str, String)> {
    vec![
        ("hard_rtol", format!("{HARD_RTOL:e}")),
        (
            "cap_divisor",
            format!("{}", hard_cases::no_missed_event::CAP_DIVISOR),
        ),
        ("long_chain", LONG_CHAIN.to_string()),
        ("long_budget", format!("{}", long_budget(quick))),
    ]
}
