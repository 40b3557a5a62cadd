//! The hard cases of [`crate::hard_cases`], timed: each scene of `verification/scenes/hard/` at
//! rtol = atol = [`HARD_RTOL`], its no-missed-event check made on the last timed run; the long
//! chain N = 10^5 under a wall-time limit. This module times and tables; the check itself is
//! the library's.

use super::markdown::{sci, secs, VOLATILE};
use super::{timed, BenchError, BenchOptions, Row, Timing};
use crate::hard_cases::{self, HardCase, HARD_RTOL, HARD_SCENES, LONG_CHAIN};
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
    /// Wall time of the repetitions.
    pub timing: Timing,
}

impl TimedCase {
    /// The `bench --json` row of this case (scene `hard-<name>`, method `ours-dop853`).
    pub fn row(&self) -> Row {
        let c = &self.case;
        let key = c.scene.strip_prefix("hard/").unwrap_or(&c.scene);
        let variant = crate::work_precision::Variant::Dop853;
        let mut row = Row::timed(
            &format!("hard-{key}"),
            super::precision::variant_key(variant),
            format!("rtol={:e}", c.rtol),
            c.grains,
            self.timing,
        );
        row.energy_error = Some(c.energy_error);
        row.rhs_evals = Some(c.counters.rhs_evals);
        row.steps = Some(c.counters.steps);
        row.extra.method_name = variant.name().to_string();
        row.extra.parameter = Some(c.rtol);
        row.extra.events = Some(c.counters.events);
        row.extra.grain_stage_updates = Some(c.counters.grain_stage_updates);
        row.extra.t_reached = Some(c.t_reached);
        row.extra.stopped = c.stopped.clone();
        row
    }
}

/// The long chain's limit per run.
pub fn long_budget(quick: bool) -> f64 {
    if quick {
        QUICK_LONG_BUDGET_SECONDS
    } else {
        LONG_BUDGET_SECONDS
    }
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
            out.push(format!(
                "{}: energy error {} > {ENERGY_GOAL:e}",
                c.scene,
                sci(Some(c.energy_error))
            ));
        }
        if !within(c.momentum_error, MOMENTUM_GOAL) {
            out.push(format!(
                "{}: momentum error {} > {MOMENTUM_GOAL:e}",
                c.scene,
                sci(Some(c.momentum_error))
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
    let mut out = String::from(
        "| scene | stop reason | t reached | large granules moving | steps | rejected | events | wall (median) | min | max | reps | energy error | momentum error | no missed event |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for TimedCase { case: c, timing: t } in cases {
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} {VOLATILE} |",
            c.scene,
            c.stopped.as_deref().unwrap_or(&c.stop),
            c.t_reached,
            c.front,
            c.large,
            c.counters.steps,
            c.counters.rejected_steps,
            c.counters.events,
            secs(Some(t.median)),
            secs(Some(t.min)),
            secs(Some(t.max)),
            t.repetitions,
            sci(Some(c.energy_error)),
            sci(Some(c.momentum_error)),
            verdict(c),
        );
    }
    out
}

/// The table of the no-missed-event checks.
pub fn check_table(cases: &[TimedCase]) -> String {
    let mut out = String::from(
        "| scene | shortest contact | cap (max step) | longest step | capped run: stop, t reached, steps | events: run / capped run | one to one until | events matched |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for c in cases.iter().map(|t| &t.case) {
        let e = &c.events;
        let (capped, counts, until, matched) = match &e.capped {
            None => (
                "not needed (every step <= cap)".to_string(),
                format!("{} (+{})", e.physical_events, e.round_off),
                "whole run".to_string(),
                e.physical_events,
            ),
            Some(k) => (
                format!(
                    "{}, {:.1}, {}",
                    k.stopped.as_deref().unwrap_or(&k.stop),
                    k.t_reached,
                    k.steps
                ),
                format!(
                    "{} (+{}) / {} (+{})",
                    e.physical_events, e.round_off, k.physical_events, k.round_off
                ),
                k.agree_until
                    .map_or("whole runs".to_string(), |t| format!("t = {t:.3}")),
                k.matched,
            ),
        };
        // A run stopped by its limit has counts that depend on the machine's speed.
        let vol = if e.budget_stopped { VOLATILE } else { "" };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {capped} | {counts} | {until} | {matched} {vol}|",
            c.scene,
            sci(Some(e.shortest_contact)),
            sci(Some(e.cap)),
            sci(Some(e.longest_step)),
        );
    }
    out
}

/// The long chain's energy line and the unmet goals.
pub fn goals(cases: &[TimedCase]) -> String {
    let cases: Vec<HardCase> = cases.iter().map(|t| t.case.clone()).collect();
    let mut out = String::new();
    if let Some(long) = cases.iter().find(|c| c.scene == LONG_CHAIN) {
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
        .flat_map(|c| {
            let vol = if c.stopped.is_some() {
                " <!-- volatile -->"
            } else {
                ""
            };
            unmet_goals(std::slice::from_ref(c))
                .into_iter()
                .map(move |u| format!("- {u}{vol}"))
        })
        .collect();
    if unmet.is_empty() {
        out.push_str("Unmet: none, in this run.\n");
    } else {
        out.push_str("Unmet (this run):\n\n");
        for u in unmet {
            let _ = writeln!(out, "{u}");
        }
    }
    out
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
