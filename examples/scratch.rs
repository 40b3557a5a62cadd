use decochain::integrate::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m2: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let n: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(2.5);
    let tol: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(1e-10);
    let treat: bool = args.get(4).map(|s| s == "1").unwrap_or(true);
    let sys = System::new(vec![1.0, m2], vec![1.0], n).unwrap();
    let init = State::impact(2, 1.0);
    let mut s = Settings::dop853(tol, Until::LastContactOpened);
    s.onset_treatment = treat;
    let run = integrate(&sys, &init, &s, &mut ()).unwrap();
    let v1 = (1.0 - m2) / (1.0 + m2);
    let v2 = 2.0 / (1.0 + m2);
    println!(
        "{:?} t={} v=({:e},{:e}) err=({:e},{:e}) {:?} E {:e}",
        run.stop,
        run.state.t,
        run.state.v[0],
        run.state.v[1],
        run.state.v[0] - v1,
        run.state.v[1] - v2,
        run.counters,
        run.energy_error
    );
}
