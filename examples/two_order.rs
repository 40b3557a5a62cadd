use decochain::integrate::*;
fn main() {
    let (m1, m2, n) = (1.0, 0.3, 2.5);
    let exact = [(m1 - m2) / (m1 + m2), 2.0 * m1 / (m1 + m2)];
    for cfg in 0..3u8 {
        for e in 7..=12 {
            let tol = 10f64.powi(-e);
            let sys = System::new(vec![m1, m2], vec![1.0], n).unwrap();
            let mut s = Settings::dop853(tol, Until::Time(4.0));
            s.events = cfg >= 1;
            s.onset_treatment = cfg >= 2;
            let run = integrate(&sys, &State::impact(2, 1.0), &s, &mut ()).unwrap();
            let err = (run.state.v[0] - exact[0])
                .abs()
                .max((run.state.v[1] - exact[1]).abs());
            println!(
                "cfg {cfg} tol 1e-{e}: err {err:.2e} evals {} steps {} rej {}",
                run.counters.rhs_evals, run.counters.steps, run.counters.rejected_steps
            );
        }
    }
}
