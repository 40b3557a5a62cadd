//! Criterion benchmarks of the exact integrator: one right-hand side of the canonical chain
//! and the canonical scene (decorated, N = 50, r = 0.3, n = 5/2, to t = 100) at rtol 1e-10.
//! Wall times live here and in `decochain bench`, never in tests.

use criterion::{criterion_group, criterion_main, Criterion};
use decochain::chain::Chain;
use decochain::integrate::{integrate, Settings, State, System, Until};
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
    c.bench_function(
        "rhs canonical chain (99 grains, all contacts closed)",
        |b| {
            b.iter(|| {
                for (i, ai) in a.iter_mut().enumerate() {
                    *ai = system.acceleration(black_box(&x), i);
                }
                black_box(&a);
            })
        },
    );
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

criterion_group!(benches, right_hand_side, canonical_scene);
criterion_main!(benches);
