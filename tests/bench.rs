//! `decochain bench`, piece by piece (the whole bench is too slow for a test): the peers'
//! right-hand side against ours, the timing statistics, the "at error <= E" selection, the JSON
//! row contract, the markdown renderer on fake rows, and bad input on the command line. No
//! timing is asserted anywhere.

use decochain::bench::duel::Duel;
use decochain::bench::hard::TimedCase;
use decochain::bench::markdown::{self, Machine};
use decochain::bench::order::{effective_order, effective_orders, goal_line, table};
use decochain::bench::peers::{derivatives, PeerRhs};
use decochain::bench::precision::{at_error_table, cheapest_at, ReferenceCheck, SceneResult};
use decochain::bench::scaling::{
    row_of, PhaseSeconds, ScalePoint, ScalingResult, LOOSE_GSL_KEY, LOOSE_GSL_NAME, OURS,
    SCALING_RTOL,
};
use decochain::bench::{timed_within, BenchOptions, Measured, Row, SectionTime, Timing};
use decochain::hard_cases::{CappedRun, EventCheck, HardCase, LONG_CHAIN};
use decochain::integrate::Counters;
use decochain::work_precision::canonical_system;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::process::Command;

/// The rows as `bench --json` writes them: `{ "rows": [...] }`.
fn json_text(rows: &[Row]) -> serde_json::Result<String> {
    serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))
}

/// A random compressed-and-moving state of the canonical chain: overlaps of both signs.
fn random_state(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(20_261_215);
    let mut y: Vec<f64> = (0..n)
        .map(|i| -1e-3 * i as f64 + rng.random_range(-2e-3..2e-3))
        .collect();
    y.extend((0..n).map(|_| rng.random_range(-1.0..1.0)));
    y
}

#[test]
fn the_peers_see_exactly_our_right_hand_side() {
    let (system, _) = canonical_system().unwrap();
    let n = system.len();
    let y = random_state(n);
    let (x, v) = y.split_at(n);
    // Ours: velocities and the integrator's force law, grain by grain.
    let ours: Vec<f64> = v
        .iter()
        .copied()
        .chain((0..n).map(|i| system.acceleration(x, i)))
        .collect();
    // The same from the contact forces, written out: m_i a_i = F_{i-1} - F_i.
    let forces: Vec<f64> = (0..n - 1)
        .map(|j| system.contact_force(j, x[j] - x[j + 1]))
        .collect();
    let mut closed = 0;
    for i in 0..n {
        let left = if i > 0 { forces[i - 1] } else { 0.0 };
        let right = if i + 1 < n { forces[i] } else { 0.0 };
        let a = (left - right) / system.masses()[i];
        let rel = (a - ours[n + i]).abs() / a.abs().max(f64::MIN_POSITIVE);
        assert!(
            rel <= 1e-15 || a == ours[n + i],
            "grain {i}: {a} vs {}",
            ours[n + i]
        );
        closed += usize::from(i + 1 < n && forces[i] > 0.0);
    }
    assert!(
        closed > 10 && closed < n - 10,
        "{closed} closed contacts: not a mixed state"
    );

    let mut plain = vec![0.0; 2 * n];
    derivatives(&system, &y, &mut plain);
    assert_eq!(plain, ours);

    let rhs = PeerRhs::new(&system);
    let yv = ode_solvers::DVector::from_vec(y.clone());
    let mut dy = ode_solvers::DVector::zeros(2 * n);
    ode_solvers::System::system(&rhs, 0.0, &yv, &mut dy);
    assert_eq!(dy.as_slice(), ours.as_slice(), "ode_solvers adapter");

    let mut dy = vec![0.0; 2 * n];
    differential_equations::ode::ODE::diff(&rhs, 0.0, &y, &mut dy);
    assert_eq!(dy, ours, "differential-equations adapter");
}

#[test]
fn timing_is_median_min_max() {
    let t = Timing::of(&[0.5, 0.1, 0.3, 0.2, 0.4]).unwrap();
    assert_eq!((t.median, t.min, t.max, t.repetitions), (0.3, 0.1, 0.5, 5));
    assert_eq!(Timing::of(&[2.0, 1.0]).unwrap().median, 1.5);
    assert!(Timing::of(&[]).is_none());
}

fn fake_row(scene: &str, method: &str, setting: &str, error: f64, wall: f64) -> Row {
    let t = Timing::of(&[wall * 0.9, wall, wall * 1.2, wall, wall]).unwrap();
    let mut r = Row::timed(scene, method, setting.to_string(), 99, t);
    r.error = Some(error);
    r.energy_error = Some(error * 1e-3);
    // Costs that grow with the wall time (the effective-order fit needs distinct ones).
    r.rhs_evals = Some((wall * 1e5).round() as u64);
    r.steps = Some(80);
    r.extra.method_name = format!("{method} (name)");
    r.extra.parameter = setting.split_once('=').and_then(|(_, p)| p.parse().ok());
    r
}

/// A hard case as the bench would measure it; `capped` gives it a capped run.
fn fake_hard_case(scene: &str, energy: f64, capped: bool, stopped: Option<&str>) -> TimedCase {
    let case = HardCase {
        scene: scene.into(),
        description: None,
        grains: 99,
        rtol: 1e-12,
        atol: 1e-12,
        stop: if stopped.is_some() {
            "observable_known".into()
        } else {
            "last_contact_opened".into()
        },
        stopped: stopped.map(String::from),
        budget_seconds: stopped.map(|_| 10.0),
        t_reached: 123.4,
        front: 40,
        large: 50,
        counters: Counters {
            steps: 1000,
            rejected_steps: 10,
            retakes: 0,
            rhs_evals: 20000,
            events: 321,
            grain_stage_updates: 400_000,
        },
        energy_error: energy,
        momentum_error: 3e-14,
        events: EventCheck {
            max_approach: 1.0,
            shortest_contact: 0.2,
            cap: 0.01,
            longest_step: if capped { 0.5 } else { 0.005 },
            physical_events: 300,
            round_off: 21,
            capped: capped.then(|| CappedRun {
                stop: "last_contact_opened".into(),
                stopped: None,
                t_reached: 123.4,
                steps: 20000,
                longest_step: 0.01,
                physical_events: 301,
                round_off: 3,
                agree_until: Some(77.5),
                matched: 250,
                missed: None,
            }),
            stop: "last_contact_opened".into(),
            budget_stopped: stopped.is_some(),
        },
    };
    TimedCase {
        case,
        timing: Timing::of(&[0.02, 0.021, 0.025]).unwrap(),
    }
}

fn fake_rows() -> Vec<Row> {
    vec![
        fake_row("canonical", "ours-dop853", "rtol=1e-8", 3e-9, 0.010),
        fake_row("canonical", "ours-dop853", "rtol=1e-10", 5e-11, 0.020),
        fake_row("canonical", "ours-dop853", "rtol=1e-12", 8e-13, 0.040),
        // Not monotone in cost: the cheapest point at 1e-8 is the second one.
        fake_row("canonical", "ode_solvers-dop853", "rtol=1e-8", 5e-7, 0.030),
        fake_row("canonical", "ode_solvers-dop853", "rtol=1e-10", 2e-9, 0.025),
        fake_row(
            "canonical",
            "ode_solvers-dop853",
            "rtol=1e-12",
            4e-10,
            0.200,
        ),
        // Faster than ours at 1e-6 and 1e-8.
        fake_row("canonical", "verlet", "dt=1e-4", 6e-9, 0.005),
    ]
}

#[test]
fn at_error_takes_the_cheapest_point_that_reaches_the_level() {
    let rows = fake_rows();
    let r = cheapest_at(&rows, "ode_solvers-dop853", 1e-8).unwrap();
    assert_eq!(r.setting, "rtol=1e-10");
    assert!(cheapest_at(&rows, "ode_solvers-dop853", 1e-11).is_none());
    assert_eq!(
        cheapest_at(&rows, "ours-dop853", 1e-12).unwrap().setting,
        "rtol=1e-12"
    );
    // A level met exactly counts.
    assert_eq!(
        cheapest_at(&rows, "ours-dop853", 3e-9).unwrap().setting,
        "rtol=1e-8"
    );

    let table = at_error_table(&rows, "ours-dop853", &[1e-8, 1e-11]);
    let cell = |level: f64, m: &str| {
        table
            .iter()
            .find(|c| c.level == level && c.method == m)
            .unwrap()
    };
    assert!((cell(1e-8, "ode_solvers-dop853").ratio.unwrap() - 2.5).abs() < 1e-12);
    assert!((cell(1e-8, "verlet").ratio.unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(cell(1e-8, "ours-dop853").ratio, Some(1.0));
    assert!(cell(1e-11, "ode_solvers-dop853").row.is_none());
    assert!(cell(1e-11, "ode_solvers-dop853").ratio.is_none());
}

#[test]
fn json_rows_have_exactly_the_contract_fields() {
    let mut scale = row_of(
        &ScalePoint {
            method: OURS.into(),
            rtol: SCALING_RTOL,
            large: 100,
            grains: 199,
            wall_seconds: vec![1.0, 1.1, 0.9, 1.0, 1.2],
            t_reached: 213.0,
            steps: 10,
            rhs_evals: 100,
            rejected_steps: Some(2),
            events: Some(5),
            grain_stage_updates: Some(1000),
            energy_error: 1e-13,
            stopped: None,
            front: 100,
            event_rate: vec![],
            peak_rss_bytes: Some(4 << 20),
            phases: None,
            rounds: 0,
        },
        "ours",
    );
    scale.error = None;
    let rows = vec![fake_rows().remove(0), scale];
    let text = json_text(&rows).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let mut keys: Vec<&str> = rows[0]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    keys.sort();
    let mut contract = vec![
        "scene",
        "method",
        "setting",
        "error",
        "energy_error",
        "wall_seconds",
        "wall_seconds_min",
        "wall_seconds_max",
        "repetitions",
        "rhs_evals",
        "steps",
        "grains",
        "peak_rss_bytes",
    ];
    contract.sort();
    assert_eq!(keys, contract);
    assert!(rows[0]["peak_rss_bytes"].is_null());
    assert_eq!(rows[0]["wall_seconds"], 0.01);
    assert_eq!(rows[0]["wall_seconds_min"], 0.010 * 0.9);
    assert_eq!(rows[0]["wall_seconds_max"], 0.010 * 1.2);
    assert_eq!(rows[0]["repetitions"], 5);
    assert!(rows[1]["error"].is_null());
    assert_eq!(rows[1]["peak_rss_bytes"], 4 << 20);
    assert_eq!(rows[1]["wall_seconds"], 1.0);
    assert_eq!(rows[1]["scene"], "scaling-N100");
}

fn fake_measured() -> Measured {
    let rows = fake_rows();
    let hard_rows: Vec<Row> = rows
        .iter()
        .cloned()
        .map(|mut r| {
            r.scene = "hard-r0.05".into();
            r
        })
        .collect();
    let point = |method: &str, large: usize, stopped: Option<&str>| ScalePoint {
        method: method.into(),
        rtol: SCALING_RTOL,
        large,
        grains: 2 * large - 1,
        wall_seconds: vec![0.5; 5],
        t_reached: 2.0 * large as f64,
        steps: 100,
        rhs_evals: 1200,
        rejected_steps: (method == OURS).then_some(7),
        events: (method == OURS).then_some(40 * large as u64),
        grain_stage_updates: (method == OURS).then_some(60_000),
        energy_error: 1e-13,
        stopped: stopped.map(String::from),
        front: large,
        event_rate: if method == OURS {
            vec![(0.5, 1.0), (1.5, 3.0)]
        } else {
            vec![]
        },
        peak_rss_bytes: Some(8 << 20),
        phases: (method == OURS).then_some(PhaseSeconds {
            sub_runs: 0.3,
            checks: 0.1,
            replay: 0.05,
            total: 0.5,
        }),
        rounds: 0,
    };
    let points = vec![
        point(OURS, 100, None),
        point(
            "ode_solvers-dop853",
            100,
            Some("stopped (wall-time budget)"),
        ),
    ];
    let orders = effective_orders(&rows);
    Measured {
        canonical: SceneResult {
            scene: "canonical".into(),
            grains: 99,
            reference: None,
            rows,
            duels: vec![],
        },
        hard: SceneResult {
            scene: "hard-r0.05".into(),
            grains: 99,
            reference: Some(ReferenceCheck {
                vs_check_rtol: 3e-13,
                vs_richardson: 2e-9,
                vs_verlet_half: 4e-8,
                dt: 1e-4,
            }),
            rows: hard_rows,
            duels: vec![],
        },
        scaling: ScalingResult {
            rows: points.iter().map(|p| row_of(p, &p.method)).collect(),
            points,
            budgets: (600.0, 300.0, 60.0),
        },
        hard_cases: vec![
            fake_hard_case("hard/r0.02", 2e-10, true, None),
            fake_hard_case("hard/n4.0", 1e-13, false, None),
            fake_hard_case(LONG_CHAIN, 5e-13, true, Some("stopped (wall-time budget)")),
        ],
        orders,
        sections: vec![SectionTime {
            section: "work-precision".into(),
            budget_seconds: 30.0,
            wall_seconds: 4.5,
        }],
        wall_seconds: 12.0,
    }
}

#[test]
fn the_markdown_renders_fake_rows_honestly() {
    let m = fake_measured();
    let options = BenchOptions {
        quick: true,
        out: "reports".into(),
        json: None,
    };
    let machine = Machine {
        cores: Some(2),
        model: Some("Test CPU".into()),
    };
    let figures = markdown::figures(&m);
    let labels: Vec<&str> = figures.iter().map(|f| f.label.as_str()).collect();
    assert_eq!(
        labels,
        ["perf-work-precision", "perf-hard-r0.05", "perf-scaling"]
    );
    for f in &figures {
        assert!(f.svg().unwrap().starts_with("<svg"));
    }
    let md = markdown::render(&m, &options, &machine, &figures);
    assert!(md.starts_with("# Performance"));
    assert!(md.contains("2 cores") && md.contains("Test CPU"));
    assert!(md.contains("3 repetitions instead of 5"));
    assert!(md.contains("![") && md.contains("figures/perf-work-precision.svg"));
    // The peer never reaches 1e-11; Verlet is faster than ours at 1e-8 and the text says so.
    assert!(
        md.contains("| 1e-11 | ode_solvers-dop853 (name) | not reached |"),
        "{md}"
    );
    assert!(md.contains("ours is 2.00x slower"), "{md}");
    assert!(md.contains("agrees with ours at rtol 1e-12 to 3.00e-13"));
    assert!(md.contains("stopped (wall-time budget)"));
    // The hard-case table, its goals and the unmet one with its number.
    assert!(md.contains("## Hard cases\n"), "{md}");
    assert!(md.contains("| hard/r0.02 | last_contact_opened | 123.4 | 40/50 | 1000 | 10 | 321 |"));
    assert!(
        md.contains("hard/r0.02: energy error 2.00e-10 > 1e-10"),
        "{md}"
    );
    assert!(!md.contains("hard/n4.0: energy error"));
    assert!(
        md.contains("| 300 (+21) / 301 (+3) | t = 77.500 | 250 |"),
        "{md}"
    );
    assert!(md.contains("hard/N1e5: did not complete"), "{md}");
    assert!(
        md.contains("| hard/N1e5 | stopped (wall-time budget) | 123.4 |"),
        "{md}"
    );
    // The effective order: three fake rungs of ours in rtol 1e-7..1e-12 (1e-8, 1e-10, 1e-12).
    assert!(md.contains("## Effective order"));
    assert!(
        md.contains("| DOP853, events + onset/release treatment | 1e-8, 1e-10, 1e-12 |"),
        "{md}"
    );
    assert!(md.contains("effective order >= 6 for the default on the canonical scene"));
    // Everything the issue asks is measured: no "not measured" section is left.
    assert!(!md.contains("## Not measured"), "{md}");
    // Every line holding a wall time is marked volatile.
    for line in md
        .lines()
        .filter(|l| l.contains(" ms") && !l.starts_with('!'))
    {
        assert!(line.contains("<!-- volatile -->"), "not marked: {line}");
    }
    // What left the bench is named with the command that measures it, and no number.
    assert!(md.contains("`cargo bench --bench integrator`"), "{md}");
    assert!(
        md.contains("`cargo run --release --example wake_leave_out`"),
        "{md}"
    );
    // Each section's budget beside its wall time, and the total.
    assert!(
        md.contains("| work-precision | 30 s | 4.5 s | yes <!-- volatile --> |"),
        "{md}"
    );
    assert!(
        md.contains("| total (with the writing) | 30 s | 12.0 s | yes <!-- volatile --> |"),
        "{md}"
    );
    // The speed goals, for the bare integrator and for `run canonical` (absent from these rows).
    assert!(
        md.contains(
            "- error <= 1e-8, ours (bare integrator) >= 5x faster than ode_solvers Dop853: ours \
             10.000 ms vs 25.000 ms (rtol=1e-10), ratio 2.50 (ladder medians): NOT met \
             <!-- volatile -->"
        ),
        "{md}"
    );
    assert!(
        md.contains(
            "- error <= 1e-8, ours, `run canonical` with its default observers >= 5x faster \
             than ode_solvers Dop853: ours never reached 1e-8: NOT met\n"
        ),
        "{md}"
    );
    assert!(md.contains(">= 3x faster than GSL rk8pd: GSL not built (feature `gsl` off)"));
    // Every placeholder of the template is filled.
    assert!(!md.contains("{{"), "{md}");
    // Deterministic for the same measurement.
    assert_eq!(md, markdown::render(&m, &options, &machine, &figures));
}

#[test]
fn bench_out_pointing_at_a_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, "x").unwrap();
    let json = dir.path().join("b.json");
    let out = Command::new(env!("CARGO_BIN_EXE_decochain"))
        .args(["bench", "--quick", "--out"])
        .arg(&file)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].contains("out") && lines[0].contains("allowed"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn write_puts_every_file_in_place_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let options = BenchOptions {
        quick: true,
        out: dir.path().join("reports"),
        json: Some(json.clone()),
    };
    let summary = decochain::bench::write(&options, &fake_measured()).unwrap();
    assert_eq!(summary.files.len(), 3 * 2 + 2, "{:?}", summary.files);
    let md = std::fs::read_to_string(options.out.join("performance.md")).unwrap();
    assert!(md.starts_with("# Performance"));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // 7 canonical + 7 hard + 2 scaling rows + 3 hard cases.
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 19);
    assert_eq!(rows[16]["scene"], "hard-r0.02");
    assert_eq!(rows[18]["scene"], "hard-N1e5");
    assert_eq!(rows[16]["repetitions"], 3);
    let hard = doc["hard_cases"].as_array().unwrap();
    assert_eq!(hard.len(), 3);
    assert_eq!(hard[0]["momentum_error"], 3e-14);
    assert_eq!(hard[0]["events"]["capped"]["agree_until"], 77.5);
    assert!(hard[1]["events"]["capped"].is_null());
    let orders = doc["effective_order"].as_array().unwrap();
    assert_eq!(orders.len(), 3);
    assert_eq!(orders[0]["method"], "ours-dop853");
    assert!(orders[0]["order"].as_f64().unwrap().is_finite());
    assert!(orders[2]["order"].is_null());
    assert_eq!(doc["sections"][0]["budget_seconds"], 30.0);
    let mut names: Vec<String> = std::fs::read_dir(options.out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "perf-hard-r0.05.csv",
            "perf-hard-r0.05.svg",
            "perf-scaling.csv",
            "perf-scaling.svg",
            "perf-work-precision.csv",
            "perf-work-precision.svg"
        ]
    );
    let top: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(top.iter().all(|n| !n.ends_with(".tmp")), "{top:?}");
}

#[test]
fn a_scale_point_child_carries_the_pulse_to_the_last_granule() {
    use decochain::bench::scaling::{child, ChildArgs};
    let line = child(&ChildArgs {
        large: 8,
        method: OURS.into(),
        rtol: SCALING_RTOL,
        t_end: None,
        repetitions: 2,
        budget_seconds: 60.0,
        repeat_seconds: 60.0,
    })
    .unwrap();
    let ours: ScalePoint = serde_json::from_str(&line).unwrap();
    assert_eq!(ours.stopped, None);
    assert_eq!((ours.front, ours.grains), (8, 15));
    assert_eq!(ours.wall_seconds.len(), 2);
    assert!(ours.events.unwrap() > 0 && !ours.event_rate.is_empty());
    assert!(ours.peak_rss_bytes.unwrap() > 0);
    // A peer on the same chain to the time ours reached.
    let line = child(&ChildArgs {
        large: 8,
        method: "ode_solvers-dop853".into(),
        rtol: SCALING_RTOL,
        t_end: Some(ours.t_reached),
        repetitions: 1,
        budget_seconds: 60.0,
        repeat_seconds: 60.0,
    })
    .unwrap();
    let peer: ScalePoint = serde_json::from_str(&line).unwrap();
    assert_eq!(peer.stopped, None);
    assert_eq!(peer.t_reached, ours.t_reached);
    assert!(peer.steps > 0 && peer.rhs_evals > peer.steps);
    assert!(child(&ChildArgs {
        large: 8,
        method: "no-such-method".into(),
        rtol: SCALING_RTOL,
        t_end: Some(1.0),
        repetitions: 1,
        budget_seconds: 1.0,
        repeat_seconds: 1.0,
    })
    .is_err());
}

#[test]
fn a_spent_budget_stops_every_peer_and_says_so() {
    use decochain::bench::peers::{run, Peer};
    use decochain::budget::Watchdog;
    let (system, state) = canonical_system().unwrap();
    for peer in Peer::ALL {
        let r = run(
            peer,
            &system,
            &state,
            100.0,
            1e-8,
            Watchdog::new(std::time::Duration::ZERO, u64::MAX),
        );
        assert_eq!(
            r.stopped.as_deref(),
            Some("stopped (wall-time budget)"),
            "{peer:?}"
        );
        assert!(r.state.t < 100.0, "{peer:?}: {}", r.state.t);
    }
    // Unlimited: each reaches the end.
    for peer in Peer::ALL {
        let r = run(peer, &system, &state, 5.0, 1e-8, Watchdog::unlimited());
        assert_eq!(r.stopped, None, "{peer:?}");
        assert!((r.state.t - 5.0).abs() < 1e-12, "{peer:?}: {}", r.state.t);
    }
}

/// The per-event goal counts runs stopped by their budget with the events they did, and says
/// so; it is met only when N = 10^5 is among them and the spread is within 1.5x.
#[test]
fn the_per_event_goal_counts_stopped_runs_and_says_so() {
    let mut m = fake_measured();
    let point = |large: usize, wall: f64, events: u64, stopped: Option<&str>| ScalePoint {
        method: OURS.into(),
        rtol: SCALING_RTOL,
        large,
        grains: 2 * large - 1,
        wall_seconds: vec![wall],
        t_reached: 2000.0,
        steps: 100,
        rhs_evals: 1200,
        rejected_steps: Some(7),
        events: Some(events),
        grain_stage_updates: Some(60_000),
        energy_error: 1e-13,
        stopped: stopped.map(String::from),
        front: 1000,
        event_rate: vec![],
        peak_rss_bytes: Some(8 << 20),
        phases: None,
        rounds: 0,
    };
    let budget = Some("stopped (wall-time budget)");
    m.scaling.points = vec![
        point(1_000, 200.0, 500_000, None),
        point(10_000, 300.0, 600_000, budget),
        point(100_000, 300.0, 500_000, budget),
    ];
    m.scaling.rows = m.scaling.points.iter().map(|p| row_of(p, "ours")).collect();
    let options = BenchOptions {
        quick: false,
        out: std::path::PathBuf::from("/nonexistent"),
        json: None,
    };
    let machine = Machine {
        cores: Some(2),
        model: None,
    };
    let figures = markdown::figures(&m);
    let md = markdown::render(&m, &options, &machine, &figures);
    // 0.4, 0.5 and 0.6 ms per event: max/min 1.5.
    assert!(
        md.contains(
            "max/min = 1.50 over N = [1000, 10000, 100000] (N = [10000, 100000] stopped at their \
             budget: per event over the time they reached): met on the part each run reached"
        ),
        "{md}"
    );
    m.scaling.points.pop();
    m.scaling.rows.pop();
    let md = markdown::render(&m, &options, &machine, &figures);
    assert!(md.contains("over N = [1000, 10000]"), "{md}");
    assert!(
        md.contains("budget: per event over the time they reached): NOT met"),
        "{md}"
    );
}

/// The goals at N = 10^3 compare ours with GSL rkf45 at the looser tolerance and with
/// ode_solvers Dop853 by median wall time; a peer stopped by its budget gives a lower bound of
/// the ratio, and ours stopped measures nothing.
/// A point at N = 10^3 of `method` with walls `wall` from `rounds` interleaved rounds (0: one
/// child's repetitions).
fn goal_point(method: &str, wall: Vec<f64>, stopped: Option<&str>, rounds: usize) -> ScalePoint {
    ScalePoint {
        method: method.into(),
        rtol: SCALING_RTOL,
        large: 1000,
        grains: 1999,
        wall_seconds: wall,
        t_reached: 2000.0,
        steps: 100,
        rhs_evals: 1200,
        rejected_steps: None,
        events: Some(1000),
        grain_stage_updates: None,
        energy_error: 1e-13,
        stopped: stopped.map(String::from),
        front: 1000,
        event_rate: vec![],
        peak_rss_bytes: None,
        phases: None,
        rounds,
    }
}

#[test]
fn the_long_chain_goals_compare_median_wall_times_at_n_1000() {
    let point = |method: &str, wall: f64, stopped| goal_point(method, vec![wall], stopped, 0);
    let budget = Some("stopped (wall-time budget)");
    let mut s = ScalingResult {
        rows: vec![],
        points: vec![
            point(OURS, 2.0, None),
            point(LOOSE_GSL_KEY, 5.0, None),
            point("ode_solvers-dop853", 6.0, budget),
        ],
        budgets: (1.0, 1.0, 1.0),
    };
    let text = markdown::scaling_goal(&s);
    assert!(
        text.contains(&format!(
            "Goal, N = 1000: ours >= 2x faster than {LOOSE_GSL_NAME}: ours 2.000 s vs 5.000 s \
             (completed), ratio 2.50: met"
        )),
        "{text}"
    );
    assert!(
        text.contains("ratio >= 3.00: NOT met"),
        "a stopped peer bounds the ratio: {text}"
    );
    s.points[0].stopped = budget.map(String::from);
    let text = markdown::scaling_goal(&s);
    assert_eq!(
        text.matches("NOT measured (ours stopped").count(),
        2,
        "{text}"
    );
}

/// Where ours and a peer ran in the same interleaved rounds, the goal's ratio is the median of
/// the rounds' ratios (here 1.0), not the ratio of the medians (1.5); runs not paired round by
/// round fall back to the medians.
#[test]
fn the_long_chain_goals_pair_interleaved_rounds() {
    let point = |method: &str, wall: Vec<f64>, rounds| goal_point(method, wall, None, rounds);
    let mut s = ScalingResult {
        rows: vec![],
        points: vec![
            point(OURS, vec![1.0, 2.0, 4.0], 3),
            point(LOOSE_GSL_KEY, vec![3.0, 2.0, 4.0], 3),
        ],
        budgets: (1.0, 1.0, 1.0),
    };
    let text = markdown::scaling_goal(&s);
    assert!(
        text.contains(
            "ours 2.000 s vs 3.000 s (completed), ratio 1.00, median of 3 interleaved rounds, \
             range 1.00 to 3.00: NOT met"
        ),
        "{text}"
    );
    s.points[1].rounds = 0;
    let text = markdown::scaling_goal(&s);
    assert!(
        text.contains("ours 2.000 s vs 3.000 s (completed), ratio 1.50: NOT met"),
        "{text}"
    );
}

// The effective order fitted on the ladder rows.

fn order_row(method: &str, rtol: f64, rhs: u64, error: f64) -> Row {
    let t = Timing::of(&[0.01]).unwrap();
    let mut r = Row::timed("canonical", method, format!("rtol={rtol:e}"), 99, t);
    r.rhs_evals = Some(rhs);
    r.error = Some(error);
    r.extra.parameter = Some(rtol);
    r
}

/// Rows of `method` with error = C rhs^-p exactly, at rtol 1e-6..1e-13.
fn synthetic(method: &str, p: f64) -> Vec<Row> {
    (6..=13)
        .map(|e| {
            let rhs = 1000u64 * (1 << (e - 6));
            order_row(method, 10f64.powi(-e), rhs, 3.0 * (rhs as f64).powf(-p))
        })
        .collect()
}

#[test]
fn the_slope_of_a_power_law_is_its_order_over_the_fit_range_only() {
    let mut rows = synthetic("ours-dop853", 8.0);
    rows.extend(synthetic("ours-dop853-events-only", 5.5));
    // Outside the range, points that would spoil the fit: left out.
    rows.push(order_row("ours-dop853", 1e-5, 10, 1.0));
    rows.push(order_row("ours-dop853", 1e-14, 1 << 30, 1.0));
    let orders = effective_orders(&rows);
    assert_eq!(orders.len(), 3);
    let o = &orders[0];
    assert_eq!(o.method, "ours-dop853");
    assert!((o.order.unwrap() - 8.0).abs() < 1e-10, "{o:?}");
    assert!((o.slope.unwrap() + 8.0).abs() < 1e-10);
    assert!(o.max_residual.unwrap() < 1e-9);
    assert_eq!(o.rtols.len(), 6, "rtol 1e-7..1e-12");
    assert!((orders[1].order.unwrap() - 5.5).abs() < 1e-10);
    // No rows: not fitted, with the reason, no panic.
    assert!(orders[2].order.is_none());
    assert!(orders[2].reason.as_deref().unwrap().contains("0 rungs"));
    assert!(goal_line(&orders).ends_with(": met"));
    let text = table(&orders);
    assert!(text.contains("| 8.00 |"), "{text}");
    assert!(text.contains("not fitted"));
}

#[test]
fn bad_rows_give_a_reason_not_a_panic() {
    // A zero error has no logarithm.
    let mut rows = synthetic("ours-dop853", 6.0);
    rows[3].error = Some(0.0);
    let o = effective_order(&rows, "ours-dop853", "ours");
    assert!(o.order.is_none());
    assert!(o.reason.unwrap().contains("allowed: both finite and > 0"));
    // Equal costs: no slope.
    let rows: Vec<Row> = (7..=10)
        .map(|e| order_row("ours-dop853", 10f64.powi(-e), 500, 10f64.powi(-e)))
        .collect();
    let o = effective_order(&rows, "ours-dop853", "ours");
    assert!(o.reason.unwrap().contains("same RHS"));
    // Missing error (a stopped row): left out, too few remain.
    let mut rows = synthetic("ours-dop853", 6.0);
    for r in rows.iter_mut().skip(2) {
        r.error = None;
    }
    let o = effective_order(&rows, "ours-dop853", "ours");
    assert!(o.reason.unwrap().contains("1 rungs"));
    // An order below the goal is NOT met.
    let orders = vec![effective_order(
        &synthetic("ours-dop853", 4.0),
        "ours-dop853",
        "ours",
    )];
    assert!(goal_line(&orders).ends_with("NOT met"));
}

#[test]
fn a_point_round_trips_through_its_json_line() {
    let p = ScalePoint {
        method: OURS.into(),
        rtol: SCALING_RTOL,
        large: 10,
        grains: 19,
        wall_seconds: vec![0.1, 0.2],
        t_reached: 20.0,
        steps: 5,
        rhs_evals: 60,
        rejected_steps: Some(1),
        events: Some(3),
        grain_stage_updates: Some(100),
        energy_error: 1e-14,
        stopped: None,
        front: 10,
        event_rate: vec![(0.5, 1.0)],
        peak_rss_bytes: Some(1 << 20),
        phases: None,
        rounds: 0,
    };
    let line = serde_json::to_string(&p).unwrap();
    let back: ScalePoint = serde_json::from_str(&line).unwrap();
    assert_eq!(back, p);
    let row = row_of(&p, "ours");
    assert_eq!(row.repetitions, 2);
    assert_eq!(row.scene, "scaling-N10");
}

#[test]
fn repetitions_stop_at_the_count_or_before_the_time_runs_out() {
    let mut calls = 0;
    let (t, last) = timed_within(5, f64::INFINITY, || {
        calls += 1;
        calls
    });
    assert_eq!((calls, last, t.repetitions), (5, 5, 5));
    assert!(t.min <= t.median && t.median <= t.max);
    // No time for a second run: one, however many are asked.
    let (t, _) = timed_within(5, 0.0, || {
        std::thread::sleep(std::time::Duration::from_millis(1))
    });
    assert_eq!(t.repetitions, 1);
}

/// A goal whose two compared rows were timed again in interleaved pairs takes its ratio from
/// the pairs, not from the ladder's medians, and says so.
#[test]
fn a_goal_takes_its_ratio_from_the_interleaved_pairs() {
    let mut s = fake_measured().canonical;
    let ladder = markdown::goals(&s);
    assert!(
        ladder.contains("ratio 2.50 (ladder medians): NOT met"),
        "{ladder}"
    );
    s.duels.push(Duel {
        ours: "ours-dop853".into(),
        ours_setting: "rtol=1e-8".into(),
        peer: "ode_solvers-dop853".into(),
        peer_setting: "rtol=1e-10".into(),
        pairs: 7,
        ours_seconds: 0.004,
        peer_seconds: 0.024,
        ratio: 6.0,
        ratio_range: (5.25, 6.5),
    });
    let text = markdown::goals(&s);
    assert!(
        text.contains(
            "ours 4.000 ms vs 24.000 ms (rtol=1e-10), ratio 6.00 (median of 7 interleaved \
             pairs, range 5.25 to 6.50): met"
        ),
        "{text}"
    );
    // A duel of other rows leaves the line to the ladder.
    s.duels[0].ours_setting = "rtol=1e-12".into();
    assert_eq!(markdown::goals(&s), ladder);
}

/// Each unmet goal of the hard cases carries its number; a case stopped by its limit is listed
/// as not completed, on a volatile line.
#[test]
fn unmet_goals_carry_their_numbers() {
    use decochain::bench::hard::{goals, runs_table, unmet_goals};
    let case = |scene: &str, energy: f64, momentum: f64| {
        let mut c = fake_hard_case(scene, energy, false, None).case;
        c.momentum_error = momentum;
        c
    };
    assert!(unmet_goals(&[case("hard/r0.7", 1e-11, 1e-13)]).is_empty());
    // N = 10^5 has no energy goal.
    assert!(unmet_goals(&[case(LONG_CHAIN, 1e-9, 1e-13)]).is_empty());
    let u = unmet_goals(&[case("hard/r0.02", 3e-10, 2e-12)]);
    assert_eq!(u.len(), 2);
    assert!(u[0].contains("3.00e-10"), "{u:?}");
    assert!(u[1].contains("2.00e-12"), "{u:?}");
    let mut nan = case("hard/n4.0", f64::NAN, 0.0);
    nan.stopped = Some("stopped (wall-time budget)".into());
    let u = unmet_goals(std::slice::from_ref(&nan));
    assert_eq!(u.len(), 2, "{u:?}");
    let timed = TimedCase {
        case: nan,
        timing: Timing::of(&[1.0]).unwrap(),
    };
    let cases = [timed];
    assert!(runs_table(&cases).contains("| hard/n4.0 |"));
    let text = goals(&cases);
    assert!(text.contains("Unmet (this run)"));
    assert!(
        text.contains("did not complete: stopped (wall-time budget) at t = 123.4")
            && text
                .lines()
                .filter(|l| l.starts_with("- "))
                .all(|l| l.ends_with("<!-- volatile -->")),
        "{text}"
    );
    assert_eq!(cases[0].row().scene, "hard-n4.0");
}

/// The phase table gives each phase of ours' runs in seconds and as a share of the run, the
/// rest as what the phases leave, and nothing when no run reported its phases.
#[test]
fn the_scaling_phases_table_shares_each_run_among_its_phases() {
    let measured = fake_measured();
    let text = markdown::scaling_phases(&measured.scaling);
    assert!(
        text.contains(
            "| 100 | 0.300 s (60%) | 0.100 s (20%) | 0.050 s (10%) | 0.050 s (10%) | 0.500 s"
        ),
        "{text}"
    );
    let mut none = measured.scaling.clone();
    none.points.iter_mut().for_each(|p| p.phases = None);
    assert_eq!(markdown::scaling_phases(&none), "");
}
