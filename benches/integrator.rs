//! Criterion benchmarks of the exact integrator: one right-hand side of the canonical chain (by
//! the force kernel, and grain by grain),
//! the stepper's own right-hand side at the canonical state at t = 50 against its floor (each
//! active contact force computed once and summed into the accelerations), one stage
//! combination and the stage combinations of one step attempt there,
//! adaptive steps, the steps of a three-grain cluster (the size of a long chain's wake
//! clusters), and the canonical scene (decorated, N = 50, r = 0.3, n = 5/2, to t = 100) at
//! rtol 1e-10.
//!
//! "One step": [`Stepper::step`] from a stepper that has already taken 64 attempts from the
//! canonical state at t = 50 (mid-pulse, wake active, the step size settled), cloned for every
//! sample so that each call starts from the same state. "Adaptive steps": a run of 64 step
//! attempts (`max_steps = 64`) from the same state, its setup (allocations, first step size,
//! active window) amortized over the 64.
//! Wall times live here and in `decochain bench`, never in tests.

use criterion::BatchSize;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use decochain::chain::Chain;
use decochain::integrate::stepper::Stepper;
use decochain::integrate::{integrate, RhsProbe, Settings, State, System, Until};
use std::hint::black_box;

fn canonical() -> (System, State) {
    let chain = Chain::decorated(50, 0.3, 2.5).expect("canonical chain");
    let system = System::of_chain(&chain).expect("canonical system");
    let state = State::impact(system.len(), 1.0);
    (system, state)
}

/// A compressed state: every contact overlapping, so every force is evaluated.
fn compressed_positions(len: usize) -> Vec<f64> {
    (0..len).map(|i| -1e-3 * i as f64).collect()
}

fn right_hand_side(c: &mut Criterion) {
    let (system, _) = canonical();
    let x = compressed_positions(system.len());
    let mut a = vec![0.0; system.len()];
    let mut group = c.benchmark_group("rhs canonical chain (99 grains, all contacts closed)");
    group.bench_function("force kernel (System::accelerations)", |b| {
        b.iter(|| {
            system.accelerations(black_box(&x), &mut a);
            black_box(&a);
        })
    });
    group.bench_function("grain by grain (System::acceleration)", |b| {
        b.iter(|| {
            for (i, ai) in a.iter_mut().enumerate() {
                *ai = system.acceleration(black_box(&x), i);
            }
            black_box(&a);
        })
    });
    group.finish();
}

/// The canonical state at t = 50 (mid-pulse, wake active).
fn mid_pulse(system: &System, state: &State) -> State {
    let to_mid = Settings::dop853(1e-10, Until::Time(50.0));
    integrate(system, state, &to_mid, &mut ())
        .expect("canonical run to t = 50")
        .state
}

/// The floor of a right-hand side: each of the `x.len() - 1` contact forces between consecutive
/// grains `first, first + 1, ..` computed once and summed into the accelerations `acc`.
#[inline(never)]
fn floor(sys: &System, first: usize, x: &[f64], inv: &[f64], acc: &mut [f64]) {
    let m = x.len();
    let mut left = 0.0;
    for i in 0..m.saturating_sub(1) {
        let f = sys.contact_force(first + i, x[i] - x[i + 1]);
        acc[i] = (left - f) * inv[i];
        left = f;
    }
    if m > 0 {
        acc[m - 1] = left * inv[m - 1];
    }
}

/// The stepper's right-hand side over every grain the pulse has reached at t = 50, against its
/// floor ([`floor`] over the same grains: contiguous, from the first integrated one), and its
/// stage combinations.
fn stepper_rhs_and_stage_combination(c: &mut Criterion) {
    // The floor is a right-hand side: on three grains it gives the integrator's accelerations.
    let three = System::new(vec![1.0, 2.0, 4.0], vec![1.0, 3.0], 2.0).expect("three grains");
    let (x3, inv3) = ([0.5, 0.25, 0.25], [1.0, 0.5, 0.25]);
    let mut a3 = [f64::NAN; 3];
    floor(&three, 0, &x3, &inv3, &mut a3);
    for (i, a) in a3.iter().enumerate() {
        assert_eq!(*a, three.acceleration(&x3, i), "floor, grain {i}");
    }
    let (system, state) = canonical();
    let mid = mid_pulse(&system, &state);
    let mut probe = RhsProbe::new(&system, &mid, true, 1e-2);
    let grains = probe.grains().to_vec();
    let first = grains.first().copied().unwrap_or(0);
    assert!(
        grains.iter().enumerate().all(|(i, &g)| g == first + i),
        "the grains reached are contiguous"
    );
    let x = probe.state()[..grains.len()].to_vec();
    let inv: Vec<f64> = system.masses()[first..first + grains.len()]
        .iter()
        .map(|m| 1.0 / m)
        .collect();
    let mut acc = vec![0.0; grains.len()];
    let m = probe.grains().len();
    let nc = probe.components();
    let widest = RhsProbe::widest_row();
    let terms = RhsProbe::row_len(widest);
    let mut group = c.benchmark_group("stepper at the canonical state t = 50");
    group.bench_function(format!("rhs over the {m} grains reached"), |b| {
        b.iter(|| {
            black_box(black_box(&mut probe).rhs());
        })
    });
    group.bench_function(
        format!(
            "floor: the {} contact forces between them once",
            m.saturating_sub(1)
        ),
        |b| {
            b.iter(|| {
                floor(&system, first, black_box(&x), &inv, &mut acc);
                black_box(&acc);
            })
        },
    );
    group.bench_function(
        format!("stage combination, widest DOP853 row ({widest}, {terms} terms), {nc} components"),
        |b| {
            b.iter(|| {
                black_box(black_box(&mut probe).combine(black_box(widest)));
            })
        },
    );
    group.bench_function(
        format!("the stage combinations of one step attempt, {nc} components"),
        |b| {
            b.iter(|| {
                for row in RhsProbe::stage_rows() {
                    black_box(black_box(&mut probe).combine(black_box(row)));
                }
            })
        },
    );
    group.finish();
}

fn canonical_scene(c: &mut Criterion) {
    let (system, state) = canonical();
    let settings = Settings::dop853(1e-10, Until::Time(100.0));
    let mut group = c.benchmark_group("canonical scene");
    group.sample_size(20);
    group.bench_function("dop853 rtol 1e-10 to t = 100", |b| {
        b.iter(|| integrate(&system, &state, &settings, &mut ()).expect("canonical run"))
    });
    group.finish();
}

fn adaptive_steps(c: &mut Criterion) {
    let (system, state) = canonical();
    let mid = mid_pulse(&system, &state);
    const ATTEMPTS: u64 = 64;
    let settings = Settings {
        max_steps: ATTEMPTS,
        ..Settings::dop853(1e-10, Until::Time(100.0))
    };
    let mut group = c.benchmark_group("adaptive steps");
    group.throughput(Throughput::Elements(ATTEMPTS));
    group.bench_function(
        "64 step attempts from the canonical state at t = 50, rtol 1e-10 (per attempt)",
        |b| b.iter(|| integrate(&system, black_box(&mid), &settings, &mut ()).expect("run")),
    );
    group.finish();
}

/// The steps of a cluster of the size the wake's are (a large, a small and a large granule,
/// r = 0.3, the first large one hitting at velocity 1), to the last contact's release at rtol
/// 1e-10: what one sub-run of a long chain's clusters costs per attempt, setup included.
fn small_cluster(c: &mut Criterion) {
    let chain = Chain::three_grain(0.3, 2.5).expect("three-grain chain");
    let system = System::of_chain(&chain).expect("three-grain system");
    let state = State::impact(system.len(), 1.0);
    let settings = Settings::dop853(1e-10, Until::LastContactOpened);
    let attempts = integrate(&system, &state, &settings, &mut ())
        .expect("three-grain run")
        .counters
        .attempts();
    let mut group = c.benchmark_group("small cluster");
    group.throughput(Throughput::Elements(attempts));
    group.bench_function(
        "three grains (L S L, r = 0.3) to the last release, rtol 1e-10 (per attempt)",
        |b| b.iter(|| integrate(&system, black_box(&state), &settings, &mut ()).expect("run")),
    );
    group.finish();
}

fn one_step(c: &mut Criterion) {
    let (system, state) = canonical();
    let mid = mid_pulse(&system, &state);
    let settings = Settings::dop853(1e-10, Until::Time(100.0));
    let mut settled = Stepper::new(&system, &mid, &settings).expect("canonical settings");
    for _ in 0..64 {
        settled.step(&mut ());
    }
    c.bench_function(
        "one Stepper::step of the canonical scene mid-pulse (t = 50, rtol 1e-10)",
        |b| {
            b.iter_batched_ref(
                || settled.clone(),
                |s| black_box(s.step(&mut ())),
                BatchSize::SmallInput,
            )
        },
    );
}

criterion_group!(
    benches,
    one_step,
    right_hand_side,
    stepper_rhs_and_stage_combination,
    adaptive_steps,
    small_cluster,
    canonical_scene
);
criterion_main!(benches);
