//! `performance.md` and its figures, rendered from what the bench measured: the prose is the
//! template `performance.md` beside this file, its `{{name}}` placeholders filled by [`render`]
//! from plain functions of one table or one list each. Lines that vary between runs (anything
//! holding a wall time, the machine) carry `<!-- volatile -->`.

use super::peers::{GSL_INITIAL_STEP, GSL_RK8PD_KEY, GSL_RKF45_KEY};
use super::precision::{
    at_error_table, cheapest_at, methods, variant_key, SceneResult, ERROR_LEVELS,
    RUN_CANONICAL_KEY, RUN_CANONICAL_NAME,
};
use super::scaling::{ScalingResult, MEMORY_BUDGET, OURS, SCALING_RTOL, SCALING_SMALL_RADIUS};
use super::{BenchOptions, Measured, Row, Timing};
use crate::report::plot::{Figure, Panel, Series, Style};
use crate::work_precision::{Variant, ORDER_RTOLS};
use std::fmt::Write as _;

/// The marker of a line that varies between runs.
pub const VOLATILE: &str = "<!-- volatile -->";
/// The prose of `performance.md`, with `{{name}}` placeholders.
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

fn int(x: Option<u64>) -> String {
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

/// `template` with every `{{name}}` of `values` replaced by its value.
pub fn fill(template: &str, values: &[(&str, String)]) -> String {
    values
        .iter()
        .fold(template.to_string(), |text, (name, value)| {
            text.replace(&format!("{{{{{name}}}}}"), value)
        })
}

/// The budgets table: each section's budget and wall time, and the total.
pub fn budgets_table(m: &Measured) -> String {
    let mut out =
        String::from("| section | budget | wall time | within budget |\n|---|---|---|---|\n");
    let mut budget = 0.0;
    for s in &m.sections {
        budget += s.budget_seconds;
        let _ = writeln!(
            out,
            "| {} | {:.0} s | {:.1} s | {} {VOLATILE} |",
            s.section,
            s.budget_seconds,
            s.wall_seconds,
            if s.wall_seconds <= s.budget_seconds {
                "yes"
            } else {
                "NO"
            }
        );
    }
    let _ = writeln!(
        out,
        "| total (with the writing) | {budget:.0} s | {:.1} s | {} {VOLATILE} |",
        m.wall_seconds,
        if m.wall_seconds <= budget {
            "yes"
        } else {
            "NO"
        }
    );
    out
}

/// The table of every ladder point of a scene.
pub fn precision_table(s: &SceneResult) -> String {
    let mut out = String::from(
        "| method | setting | error | energy error | wall (median) | min | max | reps | steps | RHS evals | note |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &s.rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} {VOLATILE} |",
            r.extra.method_name,
            r.setting,
            sci(r.error),
            sci(r.energy_error),
            secs(r.wall_seconds),
            secs(r.wall_seconds_min),
            secs(r.wall_seconds_max),
            r.repetitions,
            int(r.steps),
            int(r.rhs_evals),
            r.extra.stopped.as_deref().unwrap_or("")
        );
    }
    out
}

/// The "at error <= E" table and the list of where ours is slower.
pub fn at_error(s: &SceneResult) -> String {
    let table = at_error_table(&s.rows, variant_key(Variant::Dop853), &ERROR_LEVELS);
    let mut out = String::from(
        "\"At error <= E\": the cheapest ladder point (least median wall time) of each method \
         whose max velocity error is at most E; ratio = its time / our default's time at the \
         same E (> 1: ours is faster).\n\n\
         | E | method | cheapest setting | error | wall (median) | ratio to ours |\n\
         |---|---|---|---|---|---|\n",
    );
    let mut slower = Vec::new();
    for cell in &table {
        let name = name_of(&s.rows, &cell.method);
        let Some(r) = cell.row else {
            let _ = writeln!(
                out,
                "| {:.0e} | {name} | not reached | - | - | - |",
                cell.level
            );
            continue;
        };
        let ratio = cell.ratio.map_or("-".into(), |x| format!("{x:.2}"));
        let _ = writeln!(
            out,
            "| {:.0e} | {name} | {} | {} | {} | {ratio} {VOLATILE} |",
            cell.level,
            r.setting,
            sci(r.error),
            secs(r.wall_seconds),
        );
        if let Some(ratio) = cell.ratio.filter(|&x| x < 1.0) {
            slower.push(format!(
                "- at E = {:.0e}, {name} ({}) takes {} where ours takes {}: ours is {:.2}x slower. {VOLATILE}",
                cell.level,
                r.setting,
                secs(r.wall_seconds),
                secs(r.wall_seconds.map(|t| t / ratio)),
                1.0 / ratio
            ));
        }
    }
    out.push('\n');
    out + &slower_list(&slower, "at no level of this table, in this run")
}

/// A speed goal: at error <= `level`, ours at least `factor` times faster than `peer`.
#[derive(Debug, Clone, Copy)]
pub struct SpeedGoal {
    /// The peer's method key.
    pub peer: &'static str,
    /// Its name in the goal line.
    pub label: &'static str,
    /// The error level.
    pub level: f64,
    /// The speed-up asked.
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

/// Ours as the goal lines name it: the method key and its name.
pub const OURS_IN_GOALS: [(&str, &str); 2] = [
    ("ours-dop853", "ours (bare integrator)"),
    (RUN_CANONICAL_KEY, RUN_CANONICAL_NAME),
];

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

    /// The goal as measured in `rows` for ours `(key, name)`, and whether the line holds a
    /// wall time (a volatile line). The rows carry no GSL method when the bench was built
    /// without the feature `gsl`.
    pub fn line(&self, rows: &[Row], (ours, name): (&str, &str)) -> (String, bool) {
        let what = format!(
            "error <= {:.0e}, {name} >= {}x faster than {}",
            self.level, self.factor, self.label
        );
        if !rows.iter().any(|r| r.method == self.peer) {
            let why = if self.peer.starts_with("gsl") {
                "GSL not built (feature `gsl` off)"
            } else {
                "the peer did not run"
            };
            return (format!("{what}: {why}"), false);
        }
        let o = cheapest_at(rows, ours, self.level).and_then(|r| r.wall_seconds);
        let p = cheapest_at(rows, self.peer, self.level);
        let setting = p.map_or("", |r| r.setting.as_str());
        match (o, p.and_then(|r| r.wall_seconds)) {
            (Some(o), Some(t)) => (
                format!(
                    "{what}: ours {} vs {} ({setting}), ratio {:.2}: {}",
                    secs(Some(o)),
                    secs(Some(t)),
                    t / o,
                    if t / o >= self.factor {
                        "met"
                    } else {
                        "NOT met"
                    }
                ),
                true,
            ),
            (Some(o), None) => (
                format!(
                    "{what}: ours {}, {} never reached {:.0e}: met",
                    secs(Some(o)),
                    self.label,
                    self.level
                ),
                true,
            ),
            (None, _) => (
                format!("{what}: ours never reached {:.0e}: NOT met", self.level),
                false,
            ),
        }
    }
}

fn best_error(rows: &[Row], method: &str) -> Option<f64> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(|r| r.error)
        .filter(|e| e.is_finite())
        .min_by(f64::total_cmp)
}

fn met(ok: bool) -> &'static str {
    if ok {
        "met"
    } else {
        "NOT met"
    }
}

/// The goal lines of the canonical scene.
pub fn goals(s: &SceneResult, quick: bool) -> String {
    let mut out = String::from("Goals on this scene, as measured in this run:\n\n");
    for goal in &SPEED_GOALS {
        for ours in OURS_IN_GOALS {
            let (text, volatile) = goal.line(&s.rows, ours);
            let _ = writeln!(
                out,
                "- {text}{}",
                if volatile { " <!-- volatile -->" } else { "" }
            );
        }
    }
    let ours = variant_key(Variant::Dop853);
    let line = match cheapest_at(&s.rows, ours, 1e-11).and_then(|r| r.wall_seconds) {
        Some(o) => format!(
            "- error <= 1e-11 in <= 30 ms: {}: {} {VOLATILE}",
            secs(Some(o)),
            met(o <= 0.030)
        ),
        None => "- error <= 1e-11 in <= 30 ms: 1e-11 not reached: NOT met".into(),
    };
    let _ = writeln!(out, "{line}");
    for rtol in [1e-8, 1e-12] {
        let _ = writeln!(out, "- {}", update_cost(&s.rows, ours, rtol));
    }
    let best = best_error(&s.rows, ours);
    let _ = writeln!(
        out,
        "- error <= 1e-12 reached: best error {}: {}; stretch 1e-13: {}",
        sci(best),
        met(best.is_some_and(|b| b <= 1e-12)),
        if best.is_some_and(|b| b <= 1e-13) {
            "met"
        } else {
            "not met"
        }
    );
    if quick {
        out.push_str(
            "- (`--quick` ladder: rtol 1e-6, 1e-8, 1e-10, 1e-12 only; the full ladder goes to \
             1e-13)\n",
        );
    }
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
            "rtol {rtol:.0e}: {:.1} ns per grain-stage update ({} updates), goal <= 6 ns: {} {VOLATILE}",
            c * 1e9,
            r.extra.grain_stage_updates.unwrap_or(0),
            met(c * 1e9 <= 6.0)
        ),
        _ => format!("rtol {rtol:.0e}: not on this ladder (ns per grain-stage update)"),
    }
}

/// The GSL line of the peers' description: what ran, or that this build has no GSL.
fn gsl_description(rows: &[Row]) -> String {
    if rows
        .iter()
        .any(|r| r.method == GSL_RKF45_KEY || r.method == GSL_RK8PD_KEY)
    {
        format!(
            "- GSL odeiv2 (C; the cargo feature `gsl`, off by default because GSL is GPL-3.0): \
             `rkf45` and `rk8pd`, one `gsl_odeiv2_evolve_apply` per accepted step with \
             `gsl_odeiv2_control_y_new(tol, tol)`, first trial step {GSL_INITIAL_STEP:e} (GSL \
             picks none, and without event location the error at a given tolerance depends \
             on it), on the same right-hand side, full state, no events."
        )
    } else {
        "- GSL odeiv2: not built (feature `gsl` off; GSL is GPL-3.0, so the default build \
         leaves it out): `apt-get install libgsl-dev`, then `cargo run --release --features \
         gsl -- bench`."
            .to_string()
    }
}

/// The scaling table.
pub fn scaling_table(s: &ScalingResult) -> String {
    let mut out = String::new();
    out.push_str(
        "| N | method | status | t reached | front | wall (median) | min | max | reps | wall / large granule | events / large granule | wall / event | mean active grains | steps | rejected | RHS evals | energy error | peak memory |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (r, p) in s.rows.iter().zip(&s.points) {
        let n = p.large as f64;
        let wall = r.wall_seconds;
        // A stopped run's time is its budget: nothing per granule (the pulse did not cross the
        // chain); per event it is the cost of the events it did, up to the time it reached.
        let done = if p.stopped.is_none() { wall } else { None };
        let per_event = match (wall, p.events) {
            (Some(w), Some(e)) if e > 0 => Some(w / e as f64),
            _ => None,
        };
        let active = match (p.grain_stage_updates, p.rhs_evals) {
            (Some(g), e) if e > 0 => format!("{:.1}", g as f64 / e as f64),
            _ => "-".into(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {active} | {} | {} | {} | {} | {} {VOLATILE} |",
            p.large,
            r.extra.method_name,
            p.stopped.as_deref().unwrap_or("completed"),
            p.t_reached,
            p.front,
            secs(wall),
            secs(r.wall_seconds_min),
            secs(r.wall_seconds_max),
            r.repetitions,
            secs(done.map(|w| w / n)),
            p.events.map_or("-".into(), |e| format!("{:.1}", e as f64 / n)),
            secs(per_event),
            p.steps,
            int(p.rejected_steps),
            p.rhs_evals,
            sci(Some(p.energy_error)),
            p.peak_rss_bytes
                .map_or("-".into(), |b| format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64)),
        );
    }
    out.push('\n');
    out
}

/// The per-event goal line of the scaling section.
pub fn scaling_goal(s: &ScalingResult) -> String {
    // Goal: wall time per contact event flat within 1.5x from N = 10^3 to 10^5. A run stopped
    // by its budget counts with the events it did up to the time it reached (said in the line).
    let per_event: Vec<(usize, f64, bool)> = s
        .points
        .iter()
        .filter(|p| p.method == OURS && p.large >= 1000)
        .filter_map(|p| {
            let t = Timing::of(&p.wall_seconds)?.median;
            p.events
                .filter(|&e| e > 0)
                .map(|e| (p.large, t / e as f64, p.stopped.is_some()))
        })
        .collect();
    let line = if per_event.len() >= 2 {
        let max = per_event.iter().map(|x| x.1).fold(f64::MIN, f64::max);
        let min = per_event.iter().map(|x| x.1).fold(f64::MAX, f64::min);
        let stopped: Vec<usize> = per_event.iter().filter(|x| x.2).map(|x| x.0).collect();
        let flat = max / min <= 1.5 && per_event.iter().any(|x| x.0 >= 100_000);
        format!(
            "Goal, wall time per contact event flat within 1.5x from N = 10^3 to 10^5: max/min = \
             {:.2} over N = {:?} ({}): {} {VOLATILE}",
            max / min,
            per_event.iter().map(|x| x.0).collect::<Vec<_>>(),
            if stopped.is_empty() {
                "every run completed".to_string()
            } else {
                format!(
                    "N = {stopped:?} stopped at their budget: per event over the time they reached"
                )
            },
            match (flat, stopped.is_empty()) {
                (true, true) => "met",
                (true, false) => "met on the part each run reached",
                _ => "NOT met",
            }
        )
    } else {
        "Goal, wall time per contact event flat within 1.5x from N = 10^3 to 10^5: NOT measured: \
         fewer than two of our runs with N >= 10^3 and any event."
            .to_string()
    };
    line + "\n"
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
            } else if let (Some(t), Some(ours)) = (t, ours) {
                if t < ours {
                    slower.push(format!(
                        "- N = {}: {name} completes in {} where ours takes {}: ours is {:.2}x \
                         slower (energy error: ours {}, peer {}). {VOLATILE}",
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
    }
    slower_list(
        &slower,
        "no peer completed a chain faster than ours in this run",
    )
}

/// The list "Where ours is slower", or the one line `none` says when it is empty.
fn slower_list(slower: &[String], none: &str) -> String {
    if slower.is_empty() {
        return format!("Where ours is slower: {none}.\n\n");
    }
    let mut out = String::from("Where ours is slower (this run):\n\n");
    for l in slower {
        out.push_str(l);
        out.push('\n');
    }
    out + "\n"
}

/// Every figure of `performance.md`.
pub fn figures(m: &Measured) -> Vec<Figure> {
    let mut out = Vec::new();
    for (s, label, caption) in [
        (
            &m.canonical,
            "perf-work-precision",
            "work against precision, canonical scene (decorated N = 50, r = 0.3, t = 100)",
        ),
        (
            &m.hard,
            "perf-hard-r0.05",
            "work against precision, hard case r = 0.05 (reference: ours at rtol 1e-13)",
        ),
    ] {
        let mut time = Panel::new(
            "wall time",
            "log10 max |v - v_ref| at t = 100",
            "log10 wall time (s), median",
        );
        let mut energy = Panel::new(
            "energy",
            "log10 max |v - v_ref| at t = 100",
            "log10 |E - E0| / E0",
        );
        for (i, (key, name)) in methods(&s.rows).into_iter().enumerate() {
            let rows: Vec<&Row> = s.rows.iter().filter(|r| r.method == key).collect();
            let style = if key.starts_with("ours") {
                Style::Solid
            } else if key == "verlet" {
                Style::Points
            } else {
                Style::Dashed
            };
            let pts = |f: &dyn Fn(&Row) -> Option<f64>| -> Vec<(f64, f64)> {
                rows.iter()
                    .filter_map(|r| Some((r.error?.log10(), f(r)?.log10())))
                    .collect()
            };
            time = time.with(Series::new(
                name.clone(),
                style,
                i,
                pts(&|r| r.wall_seconds),
            ));
            energy = energy.with(Series::new(name, style, i, pts(&|r| r.energy_error)));
        }
        push_figure(&mut out, label, caption, vec![time, energy]);
    }
    let s = &m.scaling;
    let mut wall = Panel::new(
        "completed runs",
        "log10 N (large granules)",
        "log10 wall time (s), median",
    );
    // The rows are the points, in the same order: their methods in order of appearance.
    for (i, (key, name)) in methods(&s.rows).into_iter().enumerate() {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.method == key && p.stopped.is_none())
            .filter_map(|p| Some(((p.large as f64).log10(), median(&p.wall_seconds)?.log10())))
            .collect();
        wall = wall.with(Series::new(name, Style::Solid, i, pts));
    }
    let mut rate = Panel::new("ours: contact events", "log10 t", "events per unit time");
    for (i, p) in s.points.iter().filter(|p| p.method == OURS).enumerate() {
        let pts = p.event_rate.iter().map(|&(t, r)| (t.log10(), r)).collect();
        rate = rate.with(Series::new(
            format!("N = {}", p.large),
            Style::Solid,
            i,
            pts,
        ));
    }
    push_figure(
        &mut out,
        "perf-scaling",
        "scaling with chain length (decorated, r = 0.3, pulse to the last granule)",
        vec![wall, rate],
    );
    out
}

/// Adds a figure of the panels that have a finite point (none: no figure).
fn push_figure(out: &mut Vec<Figure>, label: &str, caption: &str, panels: Vec<Panel>) {
    let panels: Vec<Panel> = panels
        .into_iter()
        .filter(|p| {
            p.series
                .iter()
                .flat_map(|s| &s.points)
                .any(|(x, y)| x.is_finite() && y.is_finite())
        })
        .collect();
    if !panels.is_empty() {
        out.push(Figure {
            label: label.into(),
            printed: None,
            caption: caption.into(),
            panels,
        });
    }
}

fn figure_link(figures: &[Figure], label: &str) -> String {
    figures
        .iter()
        .find(|f| f.label == label)
        .map_or(String::new(), |f| {
            format!(
                "![{}](figures/{label}.svg)\n\n(data: `figures/{label}.csv`)\n\n",
                f.title()
            )
        })
}

/// The headline numbers for the terminal: the speed goals of both scenes (the bare
/// integrator), the best errors and our scaling runs.
pub fn headline(m: &Measured) -> Vec<String> {
    let ours = OURS_IN_GOALS[0];
    let mut out = Vec::new();
    for s in [&m.canonical, &m.hard] {
        for goal in &SPEED_GOALS[1..] {
            out.push(format!("{}: {}", s.scene, goal.line(&s.rows, ours).0));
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

/// The hard case r = 0.05's reference paragraph.
fn hard_reference(s: &SceneResult) -> String {
    s.reference.as_ref().map_or(String::new(), |c| {
        format!(
            "Decorated chain, N = 50, r = 0.05 (mass ratio 1.25e-4), to t = 100. Reference: ours \
             at rtol = atol = 1e-13. It agrees with ours at rtol 1e-12 to {} (max |dv|) and with \
             Richardson-extrapolated velocity Verlet (4 v(dt/2) - v(dt)) / 3, dt = {:e}, to {} \
             (Verlet at dt/2 alone: {}). Errors below the rtol-1e-12 agreement ({}) are not \
             resolved by this reference.\n\n",
            sci(Some(c.vs_check_rtol)),
            c.dt,
            sci(Some(c.vs_richardson)),
            sci(Some(c.vs_verlet_half)),
            sci(Some(c.vs_check_rtol))
        )
    })
}

/// The text of `performance.md`: [`TEMPLATE`] filled.
pub fn render(
    m: &Measured,
    options: &BenchOptions,
    machine: &Machine,
    figures: &[Figure],
) -> String {
    let quick = options.quick;
    let mode = if quick {
        "`--quick` (every other ladder rung, N up to 10^4, smaller limits); `--quick` uses at \
         most 3 repetitions instead of 5"
    } else {
        "full"
    };
    let machine = format!(
        "{} cores (available_parallelism), {}",
        machine.cores.map_or("unknown".into(), |c| c.to_string()),
        machine.model.as_deref().unwrap_or("CPU model unknown")
    );
    let s = &m.scaling;
    let mut values = vec![
        ("mode", mode.to_string()),
        ("machine", machine),
        ("total", format!("{:.1} s", m.wall_seconds)),
        ("gsl", gsl_description(&m.canonical.rows)),
        ("repetitions", options.repetitions().to_string()),
        ("repeat_seconds", options.repeat_seconds().to_string()),
        ("budgets", budgets_table(m)),
        ("run_canonical", RUN_CANONICAL_NAME.to_string()),
        (
            "canonical_figure",
            figure_link(figures, "perf-work-precision"),
        ),
        ("canonical_table", precision_table(&m.canonical)),
        ("canonical_at_error", at_error(&m.canonical)),
        ("canonical_goals", goals(&m.canonical, quick)),
        (
            "order_rtols",
            format!("{:e}, {:e}", ORDER_RTOLS.0, ORDER_RTOLS.1),
        ),
        (
            "order_quick",
            if quick {
                " (`--quick`: rtol 1e-8, 1e-10, 1e-12 only)"
            } else {
                ""
            }
            .into(),
        ),
        ("order", super::order::table(&m.orders)),
        ("hard_reference", hard_reference(&m.hard)),
        ("hard_figure", figure_link(figures, "perf-hard-r0.05")),
        ("hard_table", precision_table(&m.hard)),
        ("hard_at_error", at_error(&m.hard)),
        ("hard_quick", if quick { " (`--quick`)" } else { "" }.into()),
        ("hard_runs", super::hard::runs_table(&m.hard_cases)),
        ("hard_checks", super::hard::check_table(&m.hard_cases)),
        ("hard_goals", super::hard::goals(&m.hard_cases)),
        ("scaling_r", SCALING_SMALL_RADIUS.to_string()),
        ("scaling_rtol", format!("{SCALING_RTOL:e}")),
        ("ours_budget", s.budgets.0.to_string()),
        ("peer_budget", s.budgets.1.to_string()),
        ("long_scaling_budget", s.budgets.2.to_string()),
        ("memory", (MEMORY_BUDGET >> 30).to_string()),
        (
            "scaling_quick",
            if quick {
                " `--quick`: N up to 10^4, every limit 1.5 s."
            } else {
                ""
            }
            .into(),
        ),
        ("scaling_table", scaling_table(s)),
        ("scaling_goal", scaling_goal(s)),
        ("scaling_slower", scaling_slower(s)),
        ("scaling_figure", figure_link(figures, "perf-scaling")),
    ];
    values.extend(super::hard::constants(quick));
    fill(TEMPLATE, &values)
}
