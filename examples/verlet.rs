use decochain::chain::Chain;
use decochain::integrate::*;
fn main() {
    let dt: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let chain = Chain::decorated(50, 0.3, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(sys.len(), 1.0);
    let s = Settings::verlet(dt, Until::Time(100.0));
    let t0 = std::time::Instant::now();
    let run = integrate(&sys, &init, &s, &mut ()).unwrap();
    let reference: Vec<f64> =
        std::fs::read_to_string("tests/data/canonical-decorated-N50-r0.3-t100-velocities.txt")
            .unwrap()
            .lines()
            .map(|l| l.trim().parse().unwrap())
            .collect();
    let err = run
        .state
        .v
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "dt {dt}: err {err:.3e} E {:.3e} {:.0}ms {:?}",
        run.energy_error,
        t0.elapsed().as_secs_f64() * 1e3,
        run.counters
    );
}
