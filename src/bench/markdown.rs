//! `performance.md` and its figures, rendered from what the bench measured: the prose is the
//! template `performance.md` beside this file, filled by [`fill`]; each table is a list of
//! columns for [`table`]. Lines that vary between runs (anything holding a wall time, the
//! machine) carry `<!-- volatile -->`.

use super::duel::{PAIRS, QUICK_PAIRS};
use super::peers::{GSL_INITIAL_STEP, GSL_RK8PD_KEY, GSL_RKF45_KEY};
use super::precision::{
    at_error_table, cheapest_at, methods, variant_key, AtError, SceneResult, ERROR_LEVELS,
    RUN_CANONICAL_KEY, RUN_CANONICAL_NAME, RUN_CANONICAL_ONE_STEP_KEY, RUN_CANONICAL_ONE_STEP_NAME,
};
use super::scaling::{
    PhaseSeconds, ScalePoint, ScalingResult, GOAL_LARGE, GOAL_ROUNDS, LONG_CHAIN_GOALS,
    LOOSE_GSL_RTOL, MEMORY_BUDGET, OURS, SCALING_RTOL, SCALING_SMALL_RADIUS,
};
use super::{BenchOptions, Measured, Row, SectionTime, Timing};
use crate::report::plot::{Figure, Panel, Series, Style};
use crate::work_precision::{Variant, ORDER_RTOLS};
use std::fmt::Write as _;

/// The marker of a line that varies between runs.
pub const VOLATILE: &str = "<!-- volatile -->";
/// The prose of `performance.md`, with `{{name}}` placeholders and `{{?flag}}` blocks.
pub const TEMPLATE: &str = include_str!("performance.md");

/// The machine the bench ran on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Machine {
    /// `std::thread::available_parallelism`.
    pub cores: Option<usize>,
    /// The first `model name` of `/proc/cpuinfo`.
    pub model: Option<String>,
}

impl Machine {
    /// This machine.
    pub fn this() -> Machine {
        let model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, m)| m.trim().to_string())
        });
        Machine {
            cores: std::thread::available_parallelism().ok().map(|n| n.get()),
            model,
        }
    }
}

/// A number in scientific notation with 3 digits, `-` for none, `not finite` for the rest.
pub fn sci(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.2e}"),
        Some(_) => "not finite".into(),
        None => "-".into(),
    }
}

/// Seconds as milliseconds (3 decimals) below 1 s, seconds above.
pub fn secs(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() && v >= 10.0 => format!("{v:.1} s"),
        Some(v) if v.is_finite() && v >= 1.0 => format!("{v:.3} s"),
        Some(v) if v.is_finite() => format!("{:.3} ms", v * 1e3),
        _ => "-".into(),
    }
}

/// A count, `-` for none.
pub fn int(x: Option<u64>) -> String {
    x.map_or("-".into(), |v| v.to_string())
}

fn name_of(rows: &[Row], key: &str) -> String {
    rows.iter()
        .find(|r| r.method == key)
        .map_or(key.to_string(), |r| r.extra.method_name.clone())
}

fn median(p: &[f64]) -> Option<f64> {
    Timing::of(p).map(|t| t.median)
}

/// The spread of a goal's ratios over its interleaved pairs or rounds, in words.
fn spread((lo, hi): (f64, f64)) -> String {
    format!("range {lo:.2} to {hi:.2}")
}

/// `met` or `NOT met`.
pub fn met(ok: bool) -> &'static str {
    if ok {
        "met"
    } else {
        "NOT met"
    }
}

/// `" <!-- volatile -->"` where `volatile` holds, nothing otherwise.
pub fn mark(volatile: bool) -> String {
    if volatile {
        format!(" {VOLATILE}")
    } else {
        String::new()
    }
}

/// `template` with each `{{?flag}}...{{/flag}}` block of `flags` kept (its markers dropped)
/// where the flag holds and dropped where it does not (`{{!flag}}...{{/flag}}`: the other way
/// round), then every `{{name}}` of `values` replaced by its value.
pub fn fill(template: &str, flags: &[(&str, bool)], values: &[(&str, String)]) -> String {
    let mut text = template.to_string();
    for &(flag, on) in flags {
        let close = format!("{{{{/{flag}}}}}");
        for (sign, keep) in [('?', on), ('!', !on)] {
            let open = format!("{{{{{sign}{flag}}}}}");
            while let Some(start) = text.find(&open) {
                let Some(len) = text[start..].find(&close) else {
                    break;
                };
                let inner = text[start + open.len()..start + len].to_string();
                let kept = if keep { inner } else { String::new() };
                text.replace_range(start..start + len + close.len(), &kept);
            }
        }
    }
    values.iter().fold(text, |text, (name, value)| {
        text.replace(&format!("{{{{{name}}}}}"), value)
    })
}

/// A column of a [`table`]: its header and the cell of a row.
pub type Column<'a, T> = (&'a str, &'a dyn Fn(&T) -> String);

/// The markdown table of `rows` in `columns`, the rows for which `volatile` holds marked.
pub fn table<T>(
    rows: impl IntoIterator<Item = T>,
    columns: &[Column<'_, T>],
    volatile: impl Fn(&T) -> bool,
) -> String {
    let headers: Vec<&str> = columns.iter().map(|c| c.0).collect();
    let rule = "---|".repeat(columns.len());
    let mut out = format!("| {} |\n|{rule}\n", headers.join(" | "));
    for row in rows {
        let cells: Vec<String> = columns.iter().map(|(_, cell)| cell(&row)).collect();
        let _ = writeln!(out, "| {}{} |", cells.join(" | "), mark(volatile(&row)));
    }
    out
}

/// The budgets table: each section's budget and wall time, and the total.
pub fn budgets_table(m: &Measured) -> String {
    let total = SectionTime {
        section: "total (with the writing)".into(),
        budget_seconds: m.sections.iter().fold(0.0, |b, s| b + s.budget_seconds),
        wall_seconds: m.wall_seconds,
    };
    let within = |s: &&SectionTime| s.wall_seconds <= s.budget_seconds;
    table(
        m.sections.iter().chain([&total]),
        &[
            ("section", &|s| s.section.clone()),
            ("budget", &|s| format!("{:.0} s", s.budget_seconds)),
            ("wall time", &|s| format!("{:.1} s", s.wall_seconds)),
            ("within budget", &|s| {
                (if within(s) { "yes" } else { "NO" }).into()
            }),
        ],
        |_| true,
    )
}

/// The table of every ladder point of a scene.
pub fn precision_table(s: &SceneResult) -> String {
    table(
        &s.rows,
        &[
            ("method", &|r| r.extra.method_name.clone()),
            ("setting", &|r| r.setting.clone()),
            ("error", &|r| sci(r.error)),
            ("energy error", &|r| sci(r.energy_error)),
            ("wall (median)", &|r| secs(r.wall_seconds)),
            ("min", &|r| secs(r.wall_seconds_min)),
            ("max", &|r| secs(r.wall_seconds_max)),
            ("reps", &|r| r.repetitions.to_string()),
            ("steps", &|r| int(r.steps)),
            ("RHS evals", &|r| int(r.rhs_evals)),
            ("note", &|r| r.extra.stopped.clone().unwrap_or_default()),
        ],
        |_| true,
    )
}

/// The "at error <= E" table and the list of where ours is slower.
pub fn at_error(s: &SceneResult) -> String {
    let cells = at_error_table(&s.rows, variant_key(Variant::Dop853), &ERROR_LEVELS);
    let name = |c: &AtError| name_of(&s.rows, &c.method);
    let of_row = |c: &AtError, f: fn(&Row) -> String| c.row.map_or("-".into(), f);
    let text = table(
        &cells,
        &[
            ("E", &|c| format!("{:.0e}", c.level)),
            ("method", &|c| name(c)),
            ("cheapest setting", &|c| {
                c.row.map_or("not reached".into(), |r| r.setting.clone())
            }),
            ("error", &|c| of_row(c, |r| sci(r.error))),
            ("wall (median)", &|c| of_row(c, |r| secs(r.wall_seconds))),
            ("ratio to ours", &|c| {
                c.ratio.map_or("-".into(), |x| format!("{x:.2}"))
            }),
        ],
        |c| c.row.is_some(),
    );
    let slower: Vec<String> = cells
        .iter()
        .filter_map(|c| {
            let (r, ratio) = (c.row?, c.ratio.filter(|&x| x < 1.0)?);
            Some(format!(
                "- at E = {:.0e}, {} ({}) takes {} where ours takes {}: ours is {:.2}x slower. \
                 {VOLATILE}",
                c.level,
                name(c),
                r.setting,
                secs(r.wall_seconds),
                secs(r.wall_seconds.map(|t| t / ratio)),
                1.0 / ratio
            ))
        })
        .collect();
    let none = "at no level of this table, in this run";
    format!("{text}\n{}", slower_list(&slower, none))
}

/// A speed goal: at error <= `level`, ours at least `factor` times faster than `peer`.
#[derive(Debug, Clone, Copy)]
pub struct SpeedGoal {
    pub peer: &'static str,
    pub label: &'static str,
    pub level: f64,
    pub factor: f64,
}

/// The speed goals on the canonical scene, each checked for the bare integrator and for
/// `run canonical` with its default observers: 10x ode_solvers Dop853 at 1e-8 (the first goal
/// of this bench), and the goals of the integrator's speed work (5x ode_solvers Dop853 and 3x
/// GSL rkf45 at 1e-8, 3x GSL rk8pd at 1e-11).
pub const SPEED_GOALS: [SpeedGoal; 4] = [
    SpeedGoal::new("ode_solvers-dop853", "ode_solvers Dop853", 1e-8, 10.0),
    SpeedGoal::new("ode_solvers-dop853", "ode_solvers Dop853", 1e-8, 5.0),
    SpeedGoal::new(GSL_RKF45_KEY, "GSL rkf45", 1e-8, 3.0),
    SpeedGoal::new(GSL_RK8PD_KEY, "GSL rk8pd", 1e-11, 3.0),
];

/// `run canonical` as the default runs it (with clusters) no slower than with one step for
/// the whole chain, at the errors of the goals above.
pub const CLUSTERS_GOALS: [SpeedGoal; 2] = [
    SpeedGoal::new(
        RUN_CANONICAL_ONE_STEP_KEY,
        RUN_CANONICAL_ONE_STEP_NAME,
        1e-8,
        1.0,
    ),
    SpeedGoal::new(
        RUN_CANONICAL_ONE_STEP_KEY,
        RUN_CANONICAL_ONE_STEP_NAME,
        1e-11,
        1.0,
    ),
];

/// Ours as the goal lines name it: the method key and its name.
pub const OURS_IN_GOALS: [(&str, &str); 2] = [
    ("ours-dop853", "ours (bare integrator)"),
    (RUN_CANONICAL_KEY, RUN_CANONICAL_NAME),
];

/// Every goal line of the canonical scene, in order: each speed goal for both of ours, then the
/// clusters goals for `run canonical`.
pub fn goal_pairs() -> Vec<(SpeedGoal, (&'static str, &'static str))> {
    let mut out: Vec<_> = SPEED_GOALS
        .iter()
        .flat_map(|g| OURS_IN_GOALS.map(|ours| (*g, ours)))
        .collect();
    out.extend(CLUSTERS_GOALS.iter().map(|g| (*g, OURS_IN_GOALS[1])));
    out
}

impl SpeedGoal {
    /// The goal of `factor` times `peer`'s speed at error <= `level`.
    pub const fn new(peer: &'static str, label: &'static str, level: f64, factor: f64) -> Self {
        SpeedGoal {
            peer,
            label,
            level,
            factor,
        }
    }

    /// The goal as measured in `s` for ours `(key, name)`, and whether the line holds a wall
    /// time (a volatile line). The ratio is the one of the interleaved pairs
    /// ([`super::duel::Duel`]) where they were timed, else the one of the ladder's medians. The
    /// rows carry no GSL method when the bench was built without the feature `gsl`.
    pub fn line(&self, s: &SceneResult, (ours, name): (&str, &str)) -> (String, bool) {
        let (rows, level, label) = (&s.rows, self.level, self.label);
        let what = format!(
            "error <= {level:.0e}, {name} >= {}x faster than {label}",
            self.factor
        );
        if !rows.iter().any(|r| r.method == self.peer) {
            let why = if self.peer.starts_with("gsl") {
                "GSL not built (feature `gsl` off)"
            } else {
                "the peer did not run"
            };
            return (format!("{what}: {why}"), false);
        }
        let Some(o) = cheapest_at(rows, ours, level).filter(|r| r.wall_seconds.is_some()) else {
            return (
                format!("{what}: ours never reached {level:.0e}: NOT met"),
                false,
            );
        };
        let Some(p) = cheapest_at(rows, self.peer, level) else {
            let t = secs(o.wall_seconds);
            return (
                format!("{what}: ours {t}, {label} never reached {level:.0e}: met"),
                true,
            );
        };
        let duel = s.duels.iter().find(|d| d.compares(o, p));
        let (to, tp, ratio, how) = match duel {
            Some(d) => (
                d.ours_seconds,
                d.peer_seconds,
                d.ratio,
                format!(
                    "median of {} interleaved pairs, {}",
                    d.pairs,
                    spread(d.ratio_range)
                ),
            ),
            None => {
                let (to, tp) = (
                    o.wall_seconds.unwrap_or(f64::NAN),
                    p.wall_seconds.unwrap_or(f64::NAN),
                );
                (to, tp, tp / to, "ladder medians".to_string())
            }
        };
        let text = format!(
            "{what}: ours {} vs {} ({}), ratio {ratio:.2} ({how}): {}",
            secs(Some(to)),
            secs(Some(tp)),
            p.setting,
            met(ratio >= self.factor)
        );
        (text, true)
    }
}

fn best_error(rows: &[Row], method: &str) -> Option<f64> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(|r| r.error)
        .filter(|e| e.is_finite())
        .min_by(f64::total_cmp)
}

/// The goal lines of the canonical scene.
pub fn goals(s: &SceneResult) -> String {
    let mut out = String::new();
    for (goal, ours) in goal_pairs() {
        let (text, volatile) = goal.line(s, ours);
        let _ = writeln!(out, "- {text}{}", mark(volatile));
    }
    let ours = variant_key(Variant::Dop853);
    let _ = match cheapest_at(&s.rows, ours, 1e-11).and_then(|r| r.wall_seconds) {
        Some(o) => writeln!(
            out,
            "- error <= 1e-11 in <= 30 ms: {}: {} {VOLATILE}",
            secs(Some(o)),
            met(o <= 0.030)
        ),
        None => writeln!(
            out,
            "- error <= 1e-11 in <= 30 ms: 1e-11 not reached: NOT met"
        ),
    };
    for rtol in [1e-8, 1e-12] {
        let _ = writeln!(out, "- {}", update_cost(&s.rows, ours, rtol));
    }
    let best = best_error(&s.rows, ours);
    let _ = writeln!(
        out,
        "- error <= 1e-12 reached: best error {}: {}; stretch 1e-13: {}",
        sci(best),
        met(best.is_some_and(|b| b <= 1e-12)),
        met(best.is_some_and(|b| b <= 1e-13)).to_lowercase()
    );
    out
}

/// The goal line of our wall time per grain-stage update (the integrated grains summed over the
/// right-hand sides) at `rtol`: at most 6 ns.
fn update_cost(rows: &[Row], ours: &str, rtol: f64) -> String {
    let row = rows.iter().find(|r| {
        r.method == ours
            && r.extra
                .parameter
                .is_some_and(|p| (p / rtol - 1.0).abs() < 1e-9)
    });
    let cost = row.and_then(|r| Some(r.wall_seconds? / r.extra.grain_stage_updates? as f64));
    match (row, cost) {
        (Some(r), Some(c)) => format!(
            "rtol {rtol:.0e}: {:.1} ns per grain-stage update ({} updates), goal <= 6 ns: {} \
             {VOLATILE}",
            c * 1e9,
            r.extra.grain_stage_updates.unwrap_or(0),
            met(c * 1e9 <= 6.0)
        ),
        _ => format!("rtol {rtol:.0e}: not on this ladder (ns per grain-stage update)"),
    }
}

/// The scaling table.
pub fn scaling_table(s: &ScalingResult) -> String {
    type Point<'a> = (&'a Row, &'a ScalePoint);
    let n = |p: &ScalePoint| p.large as f64;
    // A stopped run's time is its budget: nothing per granule (the pulse did not cross the
    // chain); per event it is the cost of the events it did, up to the time it reached.
    let per_granule = |(r, p): &Point| {
        let done = r.wall_seconds.filter(|_| p.stopped.is_none());
        secs(done.map(|w| w / n(p)))
    };
    let per_event = |(r, p): &Point| {
        let events = p.events.filter(|&e| e > 0);
        secs(r.wall_seconds.zip(events).map(|(w, e)| w / e as f64))
    };
    let active = |p: &ScalePoint| match (p.grain_stage_updates, p.rhs_evals) {
        (Some(g), e) if e > 0 => format!("{:.1}", g as f64 / e as f64),
        _ => "-".into(),
    };
    let memory = |b: u64| format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64);
    // Per contact event and per attempt (ours: the peers count no events or rejections).
    let attempts = |p: &ScalePoint| p.rejected_steps.map(|r| p.steps + r);
    let per_event_of = |p: &ScalePoint, x: Option<u64>| match (x, p.events) {
        (Some(x), Some(e)) if e > 0 => format!("{:.1}", x as f64 / e as f64),
        _ => "-".into(),
    };
    let rejected_share = |p: &ScalePoint| match (p.rejected_steps, attempts(p)) {
        (Some(r), Some(a)) if a > 0 => format!("{:.1}%", 100.0 * r as f64 / a as f64),
        _ => "-".into(),
    };
    table(
        s.rows.iter().zip(&s.points),
        &[
            ("N", &|(_, p)| p.large.to_string()),
            ("method", &|(r, _)| r.extra.method_name.clone()),
            ("status", &|(_, p)| {
                p.stopped.clone().unwrap_or("completed".into())
            }),
            ("t reached", &|(_, p)| format!("{:.1}", p.t_reached)),
            ("front", &|(_, p)| p.front.to_string()),
            ("wall (median)", &|(r, _)| secs(r.wall_seconds)),
            ("min", &|(r, _)| secs(r.wall_seconds_min)),
            ("max", &|(r, _)| secs(r.wall_seconds_max)),
            ("reps", &|(r, _)| r.repetitions.to_string()),
            ("wall / large granule", &per_granule),
            ("events / large granule", &|(_, p)| {
                p.events
                    .map_or("-".into(), |e| format!("{:.1}", e as f64 / n(p)))
            }),
            ("wall / event", &per_event),
            ("mean active grains", &|(_, p)| active(p)),
            ("steps", &|(_, p)| p.steps.to_string()),
            ("rejected", &|(_, p)| int(p.rejected_steps)),
            ("rejected share", &|(_, p)| rejected_share(p)),
            ("attempts / event", &|(_, p)| per_event_of(p, attempts(p))),
            ("RHS evals", &|(_, p)| p.rhs_evals.to_string()),
            ("RHS / event", &|(_, p)| per_event_of(p, Some(p.rhs_evals))),
            ("energy error", &|(_, p)| sci(Some(p.energy_error))),
            ("peak memory", &|(_, p)| {
                p.peak_rss_bytes.map_or("-".into(), memory)
            }),
        ],
        |_| true,
    ) + "\n"
}

/// Where ours spent each scaling run's wall time (its last repetition), phase by phase
/// ([`crate::integrate::clusters::Phases`]): empty when no run of ours reported them.
pub fn scaling_phases(s: &ScalingResult) -> String {
    let ours: Vec<(&ScalePoint, PhaseSeconds)> = (s.points.iter())
        .filter_map(|p| p.phases.map(|ph| (p, ph)))
        .collect();
    if ours.is_empty() {
        return String::new();
    }
    let share = |part: f64, ph: &PhaseSeconds| {
        if ph.total > 0.0 {
            format!("{:.3} s ({:.0}%)", part, 100.0 * part / ph.total)
        } else {
            "-".into()
        }
    };
    let rest = |ph: &PhaseSeconds| (ph.total - ph.sub_runs - ph.checks - ph.replay).max(0.0);
    let head = "Where ours spends its wall time, phase by phase (its last repetition, measured at \
        the phases' boundaries inside the run): the clusters' sub-runs (the stepper on each \
        cluster, with the tape that records its steps, also of sub-runs a merge discards), the \
        checks of the contacts between clusters over the recorded steps (and the merges), the \
        replay of the recorded steps to the run's observer, and the rest (partition, commit, \
        stops).\n\n";
    head.to_string()
        + &table(
            ours.iter(),
            &[
                ("N", &|(p, _)| p.large.to_string()),
                ("sub-runs", &|(_, ph)| share(ph.sub_runs, ph)),
                ("checks", &|(_, ph)| share(ph.checks, ph)),
                ("replay", &|(_, ph)| share(ph.replay, ph)),
                ("rest", &|(_, ph)| share(rest(ph), ph)),
                ("run", &|(_, ph)| format!("{:.3} s", ph.total)),
            ],
            |_| true,
        )
        + "\n"
}

/// The goal lines of the scaling section: the wall time per event, and ours against the peers
/// at N = 10^3.
pub fn scaling_goal(s: &ScalingResult) -> String {
    let mut out = per_event_goal(s);
    for (peer, label, factor) in LONG_CHAIN_GOALS {
        out.push_str(&long_chain_goal(s, peer, label, factor));
    }
    out
}

/// The goal line of the wall time per event.
fn per_event_goal(s: &ScalingResult) -> String {
    // Goal: wall time per contact event flat within 1.5x from N = 10^3 to 10^5. A run stopped
    // by its budget counts with the events it did up to the time it reached (said in the line).
    let per_event: Vec<(usize, f64, bool)> = s
        .points
        .iter()
        .filter(|p| p.method == OURS && p.large >= 1000)
        .filter_map(|p| {
            let t = median(&p.wall_seconds)?;
            let e = p.events.filter(|&e| e > 0)?;
            Some((p.large, t / e as f64, p.stopped.is_some()))
        })
        .collect();
    let goal = "Goal, wall time per contact event flat within 1.5x from N = 10^3 to 10^5";
    if per_event.len() < 2 {
        return format!(
            "{goal}: NOT measured: fewer than two of our runs with N >= 10^3 and any event.\n"
        );
    }
    let max = per_event.iter().map(|x| x.1).fold(f64::MIN, f64::max);
    let min = per_event.iter().map(|x| x.1).fold(f64::MAX, f64::min);
    let stopped: Vec<usize> = per_event.iter().filter(|x| x.2).map(|x| x.0).collect();
    let flat = max / min <= 1.5 && per_event.iter().any(|x| x.0 >= 100_000);
    let runs = if stopped.is_empty() {
        "every run completed".to_string()
    } else {
        format!("N = {stopped:?} stopped at their budget: per event over the time they reached")
    };
    let verdict = match (flat, stopped.is_empty()) {
        (true, true) => "met",
        (true, false) => "met on the part each run reached",
        _ => "NOT met",
    };
    let lengths: Vec<usize> = per_event.iter().map(|x| x.0).collect();
    format!(
        "{goal}: max/min = {:.2} over N = {lengths:?} ({runs}): {verdict} {VOLATILE}\n",
        max / min
    )
}

/// One goal line at N = 10^3: ours against `peer`, by the median of the interleaved rounds'
/// ratios where both ran in the same rounds, else by median wall times.
fn long_chain_goal(s: &ScalingResult, peer: &str, label: &str, factor: f64) -> String {
    let goal = format!("Goal, N = {GOAL_LARGE}: ours >= {factor}x faster than {label}");
    let at = |method: &str| {
        s.points
            .iter()
            .find(|p| p.method == method && p.large == GOAL_LARGE)
    };
    let (Some(o), Some(p)) = (at(OURS), at(peer)) else {
        return format!("{goal}: NOT measured (no such run in this bench)\n");
    };
    if let Some(why) = &o.stopped {
        return format!("{goal}: NOT measured (ours stopped: {why})\n");
    }
    let (Some(to), Some(tp)) = (median(&o.wall_seconds), median(&p.wall_seconds)) else {
        return format!("{goal}: NOT measured (no wall time)\n");
    };
    let paired = o.rounds >= 2
        && p.rounds == o.rounds
        && o.wall_seconds.len() == o.rounds
        && p.wall_seconds.len() == o.rounds;
    let (ratio, how) = if paired {
        let ratios: Vec<f64> = (p.wall_seconds.iter().zip(&o.wall_seconds))
            .map(|(tp, to)| tp / to)
            .collect();
        let how = format!(
            ", median of {} interleaved rounds, {}",
            o.rounds,
            spread(super::range(&ratios))
        );
        (crate::numerics::median(&ratios), how)
    } else {
        (tp / to, String::new())
    };
    let bound = if p.stopped.is_some() { ">= " } else { "" };
    format!(
        "{goal}: ours {} vs {} ({}), ratio {bound}{ratio:.2}{how}: {} {VOLATILE}\n",
        secs(Some(to)),
        secs(Some(tp)),
        p.stopped.as_deref().unwrap_or("completed"),
        met(ratio >= factor)
    )
}

/// Where a peer completes a chain faster than ours (ours completed too), or integrated the full
/// chain to where ours was stopped by its limit.
pub fn scaling_slower(s: &ScalingResult) -> String {
    let mut slower = Vec::new();
    for p in s.points.iter().filter(|p| p.method == OURS) {
        let peers = s
            .points
            .iter()
            .filter(|q| q.large == p.large && q.method != OURS);
        for q in peers.filter(|q| q.stopped.is_none()) {
            let (t, ours) = (median(&q.wall_seconds), median(&p.wall_seconds));
            let name = name_of(&s.rows, &q.method);
            if p.stopped.is_some() {
                slower.push(format!(
                    "- N = {}: ours was stopped by its budget at t = {:.1}; {name} integrated the \
                     full chain to that t in {}. {VOLATILE}",
                    p.large,
                    p.t_reached,
                    secs(t),
                ));
            } else if let Some((t, ours)) = t.zip(ours).filter(|(t, ours)| t < ours) {
                slower.push(format!(
                    "- N = {}: {name} completes in {} where ours takes {}: ours is {:.2}x slower \
                     (energy error: ours {}, peer {}). {VOLATILE}",
                    p.large,
                    secs(Some(t)),
                    secs(Some(ours)),
                    ours / t,
                    sci(Some(p.energy_error)),
                    sci(Some(q.energy_error))
                ));
            }
        }
    }
    let none = "no peer completed a chain faster than ours in this run";
    slower_list(&slower, none)
}

/// The list "Where ours is slower", or the one line `none` says when it is empty.
fn slower_list(slower: &[String], none: &str) -> String {
    if slower.is_empty() {
        return format!("Where ours is slower: {none}.\n\n");
    }
    format!(
        "Where ours is slower (this run):\n\n{}\n\n",
        slower.join("\n")
    )
}

/// The two panels of a work-precision figure: wall time and energy error against error.
fn precision_panels(s: &SceneResult) -> Vec<Panel> {
    let x = "log10 max |v - v_ref| at t = 100";
    let mut time = Panel::new("wall time", x, "log10 wall time (s), median");
    let mut energy = Panel::new("energy", x, "log10 |E - E0| / E0");
    for (i, (key, name)) in methods(&s.rows).into_iter().enumerate() {
        let style = match key.as_str() {
            k if k.starts_with("ours") => Style::Solid,
            "verlet" => Style::Points,
            _ => Style::Dashed,
        };
        let pts = |f: fn(&Row) -> Option<f64>| -> Vec<(f64, f64)> {
            let rows = s.rows.iter().filter(|r| r.method == key);
            rows.filter_map(|r| Some((r.error?.log10(), f(r)?.log10())))
                .collect()
        };
        time = time.with(Series::new(name.clone(), style, i, pts(|r| r.wall_seconds)));
        energy = energy.with(Series::new(name, style, i, pts(|r| r.energy_error)));
    }
    vec![time, energy]
}

/// Every figure of `performance.md`.
pub fn figures(m: &Measured) -> Vec<Figure> {
    let s = &m.scaling;
    let mut wall = Panel::new(
        "completed runs",
        "log10 N (large granules)",
        "log10 wall time (s), median",
    );
    // The rows are the points, in the same order: their methods in order of appearance.
    for (i, (key, name)) in methods(&s.rows).into_iter().enumerate() {
        let done = s
            .points
            .iter()
            .filter(|p| p.method == key && p.stopped.is_none());
        let pts = done
            .filter_map(|p| Some(((p.large as f64).log10(), median(&p.wall_seconds)?.log10())))
            .collect();
        wall = wall.with(Series::new(name, Style::Solid, i, pts));
    }
    let mut rate = Panel::new("ours: contact events", "log10 t", "events per unit time");
    for (i, p) in s.points.iter().filter(|p| p.method == OURS).enumerate() {
        let pts = p.event_rate.iter().map(|&(t, r)| (t.log10(), r)).collect();
        let name = format!("N = {}", p.large);
        rate = rate.with(Series::new(name, Style::Solid, i, pts));
    }
    [
        (
            "perf-work-precision",
            "work against precision, canonical scene (decorated N = 50, r = 0.3, t = 100)",
            precision_panels(&m.canonical),
        ),
        (
            "perf-hard-r0.05",
            "work against precision, hard case r = 0.05 (reference: ours at rtol 1e-13)",
            precision_panels(&m.hard),
        ),
        (
            "perf-scaling",
            "scaling with chain length (decorated, r = 0.3, pulse to the last granule)",
            vec![wall, rate],
        ),
    ]
    .into_iter()
    .filter_map(|(label, caption, panels)| figure(label, caption, panels))
    .collect()
}

/// The figure of the panels that have a finite point (none: no figure).
fn figure(label: &str, caption: &str, panels: Vec<Panel>) -> Option<Figure> {
    let panels: Vec<Panel> = panels
        .into_iter()
        .filter(|p| {
            let mut points = p.series.iter().flat_map(|s| &s.points);
            points.any(|(x, y)| x.is_finite() && y.is_finite())
        })
        .collect();
    (!panels.is_empty()).then(|| Figure {
        label: label.into(),
        printed: None,
        caption: caption.into(),
        panels,
    })
}

fn figure_link(figures: &[Figure], label: &str) -> String {
    let figure = figures.iter().find(|f| f.label == label);
    figure.map_or(String::new(), |f| {
        let title = f.title();
        format!("![{title}](figures/{label}.svg)\n\n(data: `figures/{label}.csv`)\n\n")
    })
}

/// The headline numbers for the terminal: the speed goals of both scenes (the bare
/// integrator), the best errors and our scaling runs.
pub fn headline(m: &Measured) -> Vec<String> {
    let ours = OURS_IN_GOALS[0];
    let mut out = Vec::new();
    for s in [&m.canonical, &m.hard] {
        for goal in &SPEED_GOALS[1..] {
            out.push(format!("{}: {}", s.scene, goal.line(s, ours).0));
        }
        let best = sci(best_error(&s.rows, ours.0));
        out.push(format!("{}: best error of ours {best}", s.scene));
    }
    for p in m.scaling.points.iter().filter(|p| p.method == OURS) {
        out.push(format!(
            "scaling N = {}: ours {} ({}), t = {:.1}",
            p.large,
            secs(median(&p.wall_seconds)),
            p.stopped.as_deref().unwrap_or("completed"),
            p.t_reached
        ));
    }
    out
}

/// The text of `performance.md`: [`TEMPLATE`] filled.
pub fn render(
    m: &Measured,
    options: &BenchOptions,
    machine: &Machine,
    figures: &[Figure],
) -> String {
    let machine = format!(
        "{} cores (available_parallelism), {}",
        machine.cores.map_or("unknown".into(), |c| c.to_string()),
        machine.model.as_deref().unwrap_or("CPU model unknown")
    );
    let gsl = |r: &Row| r.method == GSL_RKF45_KEY || r.method == GSL_RK8PD_KEY;
    let check = m.hard.reference.as_ref();
    let check_sci = |f: fn(&super::precision::ReferenceCheck) -> f64| sci(check.map(f));
    let s = &m.scaling;
    let flags = [
        ("quick", options.quick),
        ("gsl", m.canonical.rows.iter().any(gsl)),
        ("hard_reference", check.is_some()),
    ];
    let mut values = vec![
        ("machine", machine),
        ("total", format!("{:.1} s", m.wall_seconds)),
        ("gsl_initial_step", format!("{GSL_INITIAL_STEP:e}")),
        ("repetitions", options.repetitions().to_string()),
        ("repeat_seconds", options.repeat_seconds().to_string()),
        ("budgets", budgets_table(m)),
        ("run_canonical", RUN_CANONICAL_NAME.to_string()),
        (
            "run_canonical_one_step",
            RUN_CANONICAL_ONE_STEP_NAME.to_string(),
        ),
        (
            "canonical_figure",
            figure_link(figures, "perf-work-precision"),
        ),
        ("canonical_table", precision_table(&m.canonical)),
        ("canonical_at_error", at_error(&m.canonical)),
        ("canonical_goals", goals(&m.canonical)),
        (
            "duel_pairs",
            super::pick(options.quick, PAIRS, QUICK_PAIRS).to_string(),
        ),
        (
            "order_rtols",
            format!("{:e}, {:e}", ORDER_RTOLS.0, ORDER_RTOLS.1),
        ),
        ("order", super::order::table(&m.orders)),
        ("vs_check_rtol", check_sci(|c| c.vs_check_rtol)),
        ("vs_richardson", check_sci(|c| c.vs_richardson)),
        ("vs_verlet_half", check_sci(|c| c.vs_verlet_half)),
        (
            "richardson_dt",
            check.map_or(String::new(), |c| format!("{:e}", c.dt)),
        ),
        ("hard_figure", figure_link(figures, "perf-hard-r0.05")),
        ("hard_table", precision_table(&m.hard)),
        ("hard_at_error", at_error(&m.hard)),
        ("hard_runs", super::hard::runs_table(&m.hard_cases)),
        ("hard_checks", super::hard::check_table(&m.hard_cases)),
        ("hard_goals", super::hard::goals(&m.hard_cases)),
        ("scaling_r", SCALING_SMALL_RADIUS.to_string()),
        ("scaling_rtol", format!("{SCALING_RTOL:e}")),
        ("loose_gsl_rtol", format!("{LOOSE_GSL_RTOL:e}")),
        ("goal_large", GOAL_LARGE.to_string()),
        ("goal_rounds", GOAL_ROUNDS.to_string()),
        ("sync", crate::integrate::clusters::SYNC.to_string()),
        ("ours_budget", s.budgets.0.to_string()),
        ("peer_budget", s.budgets.1.to_string()),
        ("long_scaling_budget", s.budgets.2.to_string()),
        ("memory", (MEMORY_BUDGET >> 30).to_string()),
        ("scaling_table", scaling_table(s)),
        ("scaling_phases", scaling_phases(s)),
        ("scaling_goal", scaling_goal(s)),
        ("scaling_slower", scaling_slower(s)),
        ("scaling_figure", figure_link(figures, "perf-scaling")),
    ];
    values.extend(super::hard::constants(options.quick));
    fill(TEMPLATE, &flags, &values)
}
