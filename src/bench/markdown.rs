//! `performance.md` and its figures, rendered from what the bench measured. Lines that vary
//! between runs (anything holding a wall time, the machine) carry `<!-- volatile -->`.

use super::peers::{Peer, GSL_INITIAL_STEP, GSL_RK8PD_KEY, GSL_RKF45_KEY};
use super::precision::{at_error_table, cheapest_at, methods, SceneResult, ERROR_LEVELS};
use super::scaling::{ScalingResult, MEMORY_BUDGET, OURS, SCALING_RTOL, SCALING_SMALL_RADIUS};
use super::{BenchOptions, Measured, Row};
use crate::report::plot::{Figure, Panel, Series, Style};
use std::fmt::Write as _;

pub(crate) const VOLATILE: &str = "<!-- volatile -->";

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

pub(crate) fn sci(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.2e}"),
        Some(v) => format!("{v}"),
        None => "-".into(),
    }
}

/// Seconds as milliseconds (3 significant digits) or seconds above 10 s.
pub(crate) fn secs(x: Option<f64>) -> String {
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

fn precision_table(out: &mut String, s: &SceneResult) {
    out.push_str(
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
}

/// The "at error <= E" table and the honest comparison lines under it.
fn at_error_section(out: &mut String, s: &SceneResult) {
    let table = at_error_table(
        &s.rows,
        super::precision::variant_key(crate::work_precision::Variant::Dop853),
        &ERROR_LEVELS,
    );
    out.push_str(
        "\"At error <= E\": the cheapest ladder point (least median wall time) of each method \
         whose max velocity error is at most E; ratio = its time / our default's time at the \
         same E (> 1: ours is faster).\n\n\
         | E | method | cheapest setting | error | wall (median) | ratio to ours |\n\
         |---|---|---|---|---|---|\n",
    );
    for cell in &table {
        let name = name_of(&s.rows, &cell.method);
        match cell.row {
            Some(r) => {
                let _ = writeln!(
                    out,
                    "| {:.0e} | {name} | {} | {} | {} | {} {VOLATILE} |",
                    cell.level,
                    r.setting,
                    sci(r.error),
                    secs(r.wall_seconds),
                    cell.ratio.map_or("-".into(), |x| format!("{x:.2}"))
                );
            }
            None => {
                let _ = writeln!(
                    out,
                    "| {:.0e} | {name} | not reached | - | - | - |",
                    cell.level
                );
            }
        }
    }
    out.push('\n');
    let mut slower = Vec::new();
    for cell in &table {
        if let (Some(ratio), Some(r)) = (cell.ratio, cell.row) {
            if ratio < 1.0 {
                slower.push(format!(
                    "- at E = {:.0e}, {} ({}) takes {} where ours takes {}: ours is {:.2}x slower. {VOLATILE}",
                    cell.level,
                    name_of(&s.rows, &cell.method),
                    r.setting,
                    secs(r.wall_seconds),
                    secs(r.wall_seconds.map(|t| t / ratio)),
                    1.0 / ratio
                ));
            }
        }
    }
    slower_list(out, &slower, "at no level of this table, in this run");
}

fn best_error(rows: &[Row], method: &str) -> Option<f64> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(|r| r.error)
        .filter(|e| e.is_finite())
        .min_by(f64::total_cmp)
}

fn goals(out: &mut String, s: &SceneResult, quick: bool) {
    let ours = super::precision::variant_key(crate::work_precision::Variant::Dop853);
    let at = |level: f64, method: &str| super::precision::cheapest_at(&s.rows, method, level);
    out.push_str("Goals on this scene, as measured in this run:\n\n");
    let o8 = at(1e-8, ours).and_then(|r| r.wall_seconds);
    let p8 = at(1e-8, Peer::OdeSolversDop853.key()).and_then(|r| r.wall_seconds);
    let line = match (o8, p8) {
        (Some(o), Some(p)) => format!(
            "- error <= 1e-8, >= 10x faster than ode_solvers Dop853: ours {} vs {}, ratio {:.1}: {} {VOLATILE}",
            secs(Some(o)),
            secs(Some(p)),
            p / o,
            if p / o >= 10.0 { "met" } else { "NOT met" }
        ),
        (None, _) => "- error <= 1e-8, >= 10x faster than ode_solvers Dop853: ours never reached 1e-8: NOT met".into(),
        (Some(o), None) => format!(
            "- error <= 1e-8, >= 10x faster than ode_solvers Dop853: ours {}, the peer never reached 1e-8: met {VOLATILE}",
            secs(Some(o))
        ),
    };
    let _ = writeln!(out, "{line}");
    for c in &GSL_COMPARISONS {
        let (text, volatile) = c.line(&s.rows, ours);
        let _ = if volatile {
            writeln!(out, "- {text} {VOLATILE}")
        } else {
            writeln!(out, "- {text}")
        };
    }
    let line = match at(1e-11, ours).and_then(|r| r.wall_seconds) {
        Some(o) => format!(
            "- error <= 1e-11 in <= 30 ms: {}: {} {VOLATILE}",
            secs(Some(o)),
            if o <= 0.030 { "met" } else { "NOT met" }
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
        if best.is_some_and(|b| b <= 1e-12) {
            "met"
        } else {
            "NOT met"
        },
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
    out.push('\n');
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
            if c * 1e9 <= 6.0 { "met" } else { "NOT met" }
        ),
        _ => format!("rtol {rtol:.0e}: not on this ladder (ns per grain-stage update)"),
    }
}

/// A comparison with one GSL method at the error level where it is the peer to beat: rkf45,
/// the cheapest to moderate accuracy, and rk8pd, the most accurate GSL gets.
struct GslComparison {
    key: &'static str,
    label: &'static str,
    level: f64,
}

const GSL_COMPARISONS: [GslComparison; 2] = [
    GslComparison {
        key: GSL_RKF45_KEY,
        label: "GSL rkf45",
        level: 1e-8,
    },
    GslComparison {
        key: GSL_RK8PD_KEY,
        label: "GSL rk8pd",
        level: 1e-11,
    },
];

impl GslComparison {
    /// The comparison as measured in `rows`, against the method `ours`, and whether it holds a
    /// wall time (a volatile line); the rows carry no GSL method when the bench was built
    /// without the feature `gsl`.
    fn line(&self, rows: &[Row], ours: &str) -> (String, bool) {
        let what = format!("error <= {:.0e}, against {}", self.level, self.label);
        if !rows.iter().any(|r| r.method == self.key) {
            return (format!("{what}: GSL not built (feature `gsl` off)"), false);
        }
        let o = cheapest_at(rows, ours, self.level).and_then(|r| r.wall_seconds);
        let p = cheapest_at(rows, self.key, self.level);
        let pt = p.and_then(|r| r.wall_seconds);
        let setting = p.map_or("", |r| r.setting.as_str());
        let text = match (o, pt) {
            (Some(o), Some(t)) => format!(
                "{what}: ours {} vs {} ({setting}), ratio {:.2} (> 1: ours is faster)",
                secs(Some(o)),
                secs(Some(t)),
                t / o
            ),
            (Some(o), None) => format!(
                "{what}: ours {}, {} never reached {:.0e}",
                secs(Some(o)),
                self.label,
                self.level
            ),
            (None, Some(t)) => format!(
                "{what}: ours never reached {:.0e}, {} {} ({setting})",
                self.level,
                self.label,
                secs(Some(t))
            ),
            (None, None) => return (format!("{what}: neither reached {:.0e}", self.level), false),
        };
        (text, true)
    }
}

/// The GSL line of the peers' description: what ran, or that this build has no GSL.
fn gsl_description(rows: &[Row]) -> String {
    let built = rows
        .iter()
        .any(|r| r.method == GSL_RKF45_KEY || r.method == GSL_RK8PD_KEY);
    if built {
        format!(
            "- GSL odeiv2 (C; the cargo feature `gsl`, off by default because GSL is GPL-3.0): \
             `rkf45` and `rk8pd`, one `gsl_odeiv2_evolve_apply` per accepted step with \
             `gsl_odeiv2_control_y_new(tol, tol)`, first trial step {GSL_INITIAL_STEP:e} (GSL \
             picks none, and without event location the error at a given tolerance depends \
             on it), on the same right-hand side, full state, no events.\n\n"
        )
    } else {
        "- GSL odeiv2: not built (feature `gsl` off; GSL is GPL-3.0, so the default build \
         leaves it out): `apt-get install libgsl-dev`, then `cargo run --release --features \
         gsl -- bench`.\n\n"
            .to_string()
    }
}

fn scaling_section(out: &mut String, s: &ScalingResult, options: &BenchOptions) {
    let _ =
        writeln!(
        out,
        "Decorated chains (r = {SCALING_SMALL_RADIUS}, n = 5/2), N large granules, rtol = atol = \
         {SCALING_RTOL:e}. Ours runs until the last contact opens (the pulse carried to the last \
         granule), with clusters that advance with their own step sizes (`integrate::clusters`: \
         runs of touching grains integrated apart, synchronised every 0.5 time units, merged and \
         redone when a gap between them may close); each peer integrates the full chain (every grain, every step) to the time our \
         run reached. Budgets per run: ours {} s up to N = 10^3 and {} s beyond, peers {} s, and {} GiB of resident memory; a run \
         past its budget is stopped, and the table says how far it got (front: large granules \
         set moving). Each point ran in its own process (peak memory: VmHWM of that process). \
         Repetitions stop early where the next one would take a point's runs past its budget. Mean active grains = \
         grain_stage_updates / rhs_evals (integrated grains averaged over RHS evaluations). \
         The tolerance is the same for all; the accuracy is not (compare the energy errors: the \
         peers step across contact onsets and releases).{}\n",
        s.budgets.0,
        s.budgets.1,
        s.budgets.2,
        MEMORY_BUDGET >> 30,
        if options.quick { " `--quick`: N up to 10^4, 10 s budgets." } else { "" }
    );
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
    // Goal: wall time per contact event flat within 1.5x from N = 10^3 to 10^5. A run stopped
    // by its budget counts with the events it did up to the time it reached (said in the line).
    let per_event: Vec<(usize, f64, bool)> = s
        .points
        .iter()
        .filter(|p| p.method == OURS && p.large >= 1000)
        .filter_map(|p| {
            let t = super::Timing::of(&p.wall_seconds)?.median;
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
    let _ = writeln!(out, "{line}\n");
    // Where a peer completes faster than ours at the same N (ours completed too), say so.
    let mut slower = Vec::new();
    for p in s
        .points
        .iter()
        .filter(|p| p.method == OURS && p.stopped.is_none())
    {
        let Some(ours) = super::Timing::of(&p.wall_seconds).map(|t| t.median) else {
            continue;
        };
        for q in s
            .points
            .iter()
            .filter(|q| q.large == p.large && q.method != OURS && q.stopped.is_none())
        {
            if let Some(t) = super::Timing::of(&q.wall_seconds).map(|t| t.median) {
                if t < ours {
                    slower.push(format!(
                        "- N = {}: {} completes in {} where ours takes {}: ours is {:.2}x \
                         slower (energy error: ours {}, peer {}). {VOLATILE}",
                        p.large,
                        name_of(&s.rows, &q.method),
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
    // Where ours was stopped and a peer completed the same stretch.
    for p in s
        .points
        .iter()
        .filter(|p| p.method == OURS && p.stopped.is_some())
    {
        for q in s
            .points
            .iter()
            .filter(|q| q.large == p.large && q.method != OURS && q.stopped.is_none())
        {
            slower.push(format!(
                "- N = {}: ours was stopped by its budget at t = {:.1}; {} integrated the full \
                 chain to that t in {}. {VOLATILE}",
                p.large,
                p.t_reached,
                name_of(&s.rows, &q.method),
                secs(super::Timing::of(&q.wall_seconds).map(|t| t.median)),
            ));
        }
    }
    slower_list(
        out,
        &slower,
        "no peer completed a chain faster than ours in this run",
    );
}

/// The list "Where ours is slower", or the one line `none` says when it is empty.
fn slower_list(out: &mut String, slower: &[String], none: &str) {
    if slower.is_empty() {
        let _ = writeln!(out, "Where ours is slower: {none}.\n");
        return;
    }
    out.push_str("Where ours is slower (this run):\n\n");
    for l in slower {
        out.push_str(l);
        out.push('\n');
    }
    out.push('\n');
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
    let keys: Vec<String> = {
        let mut k: Vec<String> = Vec::new();
        for p in &s.points {
            if !k.contains(&p.method) {
                k.push(p.method.clone());
            }
        }
        k
    };
    for (i, key) in keys.iter().enumerate() {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| &p.method == key && p.stopped.is_none())
            .filter_map(|p| {
                let t = super::Timing::of(&p.wall_seconds)?.median;
                Some(((p.large as f64).log10(), t.log10()))
            })
            .collect();
        let name = name_of(&s.rows, key);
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

fn figure_link(out: &mut String, figures: &[Figure], label: &str) {
    if let Some(f) = figures.iter().find(|f| f.label == label) {
        let _ = writeln!(
            out,
            "![{}](figures/{label}.svg)\n\n(data: `figures/{label}.csv`)\n",
            f.title()
        );
    }
}

/// The headline numbers for the terminal.
pub fn headline(m: &Measured) -> Vec<String> {
    let ours = super::precision::variant_key(crate::work_precision::Variant::Dop853);
    let mut out = Vec::new();
    for s in [&m.canonical, &m.hard] {
        for level in [1e-8, 1e-11, 1e-12] {
            let o = super::precision::cheapest_at(&s.rows, ours, level);
            let p = super::precision::cheapest_at(&s.rows, Peer::OdeSolversDop853.key(), level);
            out.push(format!(
                "{} at error <= {level:.0e}: ours {} ({}), ode_solvers Dop853 {} ({})",
                s.scene,
                secs(o.and_then(|r| r.wall_seconds)),
                o.map_or("not reached", |r| r.setting.as_str()),
                secs(p.and_then(|r| r.wall_seconds)),
                p.map_or("not reached", |r| r.setting.as_str()),
            ));
        }
        for c in &GSL_COMPARISONS {
            out.push(format!("{} {}", s.scene, c.line(&s.rows, ours).0));
        }
        out.push(format!(
            "{}: best error of ours {}",
            s.scene,
            sci(best_error(&s.rows, ours))
        ));
    }
    for p in m.scaling.points.iter().filter(|p| p.method == OURS) {
        out.push(format!(
            "scaling N = {}: ours {} ({}), t = {:.1}",
            p.large,
            secs(super::Timing::of(&p.wall_seconds).map(|t| t.median)),
            p.stopped.as_deref().unwrap_or("completed"),
            p.t_reached
        ));
    }
    let c = &m.rhs_cost;
    out.push(format!(
        "right-hand side over {} grains: {} ns, floor {} ns (ratio {}), stage combinations per \
         attempt / right-hand sides per attempt {}",
        c.integrated,
        super::rhs_cost::ns(c.rhs.median),
        super::rhs_cost::ns(c.floor.median),
        c.rhs_over_floor().map_or("-".into(), |r| format!("{r:.2}")),
        c.step_combine_over_rhs()
            .map_or("-".into(), |r| format!("{r:.2}")),
    ));
    out
}

/// The text of `performance.md`.
pub fn render(
    m: &Measured,
    options: &BenchOptions,
    machine: &Machine,
    figures: &[Figure],
) -> String {
    let mut out = String::new();
    out.push_str("# Performance\n\n");
    out.push_str(
        "Generated by `decochain bench`: every number below was measured in one run on \
         one machine; nothing is typed by hand. Lines marked `volatile` hold wall times and vary \
         between runs; error, energy and counter columns do not.\n\n",
    );
    let _ = writeln!(
        out,
        "- mode: {}; each time is the median of {} repetitions (min and max beside it){}",
        if options.quick {
            "`--quick` (every other ladder rung, N up to 10^4, 10 s budgets)"
        } else {
            "full"
        },
        options.repetitions(),
        if options.quick {
            "; `--quick` uses 3 repetitions instead of 5"
        } else {
            ""
        }
    );
    let _ = writeln!(
        out,
        "- machine: {} cores (available_parallelism), {} {VOLATILE}",
        machine.cores.map_or("unknown".into(), |c| c.to_string()),
        machine.model.as_deref().unwrap_or("CPU model unknown")
    );
    let _ = writeln!(
        out,
        "- total bench wall time: {:.1} s {VOLATILE}",
        m.wall_seconds
    );
    out.push_str(
        "- error: max over granules of |v - v_ref| at t = 100 (the metric of every ratio); \
         energy error: |E - E0| / E0 at the end; RHS evaluations as each method counts them \
         (ours: over the integrated grains only)\n\
         - peers (on the same right-hand side, `bench::peers::derivatives`, tested equal to ours): \
         `ode_solvers` 0.6.2 Dop853 and Dopri5 with `Sparse` output (its `Dense` output gives a \
         wrong final state here), the crate's defaults otherwise, step limit raised; \
         `differential-equations` 0.7 DOP853 **without events**: its events locate the zero \
         crossings of one scalar g(t, y) for output or termination and neither end a step at a \
         crossing nor restart there, so no faithful use as contact events exists; its output \
         keeps only the last state. Peers integrate the full state (no active window).\n",
    );
    out.push_str(&gsl_description(&m.canonical.rows));

    out.push_str("## Work-precision, canonical scene\n\n");
    out.push_str(
        "Decorated chain, N = 50, r = 0.3, n = 5/2, to t = 100; reference: \
         `tests/data/canonical-decorated-N50-r0.3-t100-velocities.txt` (independent code, exact to \
         about 1e-14). Ours: DOP853 with event location and the onset/release treatment (the \
         default), with events only, without event location; velocity Verlet over a dt ladder.\n\n",
    );
    figure_link(&mut out, figures, "perf-work-precision");
    precision_table(&mut out, &m.canonical);
    out.push('\n');
    at_error_section(&mut out, &m.canonical);
    goals(&mut out, &m.canonical, options.quick);

    out.push_str("## Effective order\n\n");
    super::order::section(&mut out, &m.orders, options.quick);

    out.push_str("## Hard case r = 0.05\n\n");
    if let Some(c) = &m.hard.reference {
        let _ = writeln!(
            out,
            "Decorated chain, N = 50, r = 0.05 (mass ratio 1.25e-4), to t = 100. Reference: ours \
             at rtol = atol = 1e-13. It agrees with ours at rtol 1e-12 to {} (max |dv|) and with \
             Richardson-extrapolated velocity Verlet (4 v(dt/2) - v(dt)) / 3, dt = {:e}, to {} \
             (Verlet at dt/2 alone: {}). Errors below the rtol-1e-12 agreement ({}) are not \
             resolved by this reference.\n",
            sci(Some(c.vs_check_rtol)),
            c.dt,
            sci(Some(c.vs_richardson)),
            sci(Some(c.vs_verlet_half)),
            sci(Some(c.vs_check_rtol))
        );
    }
    figure_link(&mut out, figures, "perf-hard-r0.05");
    precision_table(&mut out, &m.hard);
    out.push('\n');
    at_error_section(&mut out, &m.hard);

    out.push_str("## Hard cases\n\n");
    super::hard::section(&mut out, &m.hard_cases, options.quick);

    out.push_str("## Scaling with chain length\n\n");
    scaling_section(&mut out, &m.scaling, options);
    figure_link(&mut out, figures, "perf-scaling");

    super::rhs_cost::section(&mut out, &m.rhs_cost);

    super::wake::section(&mut out, &m.wake);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_render_as_ms_below_ten_seconds() {
        assert_eq!(secs(Some(0.0123)), "12.300 ms");
        assert_eq!(secs(Some(12.34)), "12.3 s");
        assert_eq!(secs(Some(1.5)), "1.500 s");
        assert_eq!(secs(None), "-");
    }

    fn row(method: &str, setting: &str, error: f64, wall: f64) -> Row {
        let t = super::super::Timing::of(&[wall]).unwrap();
        let mut r = Row::timed("canonical", method, setting.into(), 99, t);
        r.error = Some(error);
        r
    }

    #[test]
    fn the_gsl_comparison_is_measured_or_says_gsl_is_not_built() {
        let ours = "ours-dop853";
        let mut rows = vec![row(ours, "rtol=1e-8", 5e-9, 0.020)];
        let [rkf45, rk8pd] = &GSL_COMPARISONS;
        assert_eq!(
            rkf45.line(&rows, ours),
            (
                "error <= 1e-8, against GSL rkf45: GSL not built (feature `gsl` off)".into(),
                false
            )
        );
        rows.push(row(GSL_RKF45_KEY, "rtol=1e-12", 3e-10, 0.050));
        rows.push(row(GSL_RKF45_KEY, "rtol=1e-11", 2e-9, 0.030));
        rows.push(row(GSL_RK8PD_KEY, "rtol=1e-14", 5e-12, 0.070));
        let (text, volatile) = rkf45.line(&rows, ours);
        assert!(volatile);
        assert_eq!(
            text,
            "error <= 1e-8, against GSL rkf45: ours 20.000 ms vs 30.000 ms (rtol=1e-11), ratio \
             1.50 (> 1: ours is faster)"
        );
        // Ours never reaches 1e-11 in these rows; GSL rk8pd does.
        assert_eq!(
            rk8pd.line(&rows, ours).0,
            "error <= 1e-11, against GSL rk8pd: ours never reached 1e-11, GSL rk8pd 70.000 ms \
             (rtol=1e-14)"
        );
    }
}
