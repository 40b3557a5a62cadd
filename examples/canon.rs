use decochain::chain::Chain;
use decochain::integrate::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let tol: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(1e-10);
    let cfg: u32 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(2);
    let win: bool = args.get(3).map(|s| s == "1").unwrap_or(true);
    let chain = Chain::decorated(50, 0.3, 2.5).unwrap();
    let sys = System::of_chain(&chain).unwrap();
    let init = State::impact(sys.len(), 1.0);
    let mut s = Settings::dop853(tol, Until::Time(100.0));
    s.events = cfg >= 1;
    s.onset_treatment = cfg >= 2;
    s.active_window = win;
    let t0 = std::time::Instant::now();
    let run = integrate(&sys, &init, &s, &mut ()).unwrap();
    let wall = t0.elapsed().as_secs_f64();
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
        "tol {tol:e} cfg {cfg} win {win}: {:?} err {err:.3e} E {:.3e} P {:.3e} wall {:.1}ms {:?}",
        run.stop,
        run.energy_error,
        run.momentum_error,
        wall * 1e3,
        run.counters
    );
}
