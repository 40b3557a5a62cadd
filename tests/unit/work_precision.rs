use decochain::work_precision::*;

#[test]
fn the_reference_has_one_velocity_per_granule() {
    let (system, _) = canonical_system().unwrap();
    let reference = canonical_reference().unwrap();
    assert_eq!(reference.len(), system.len());
    assert!(reference.iter().all(|v| v.is_finite()));
}

#[test]
fn tighter_tolerance_is_more_accurate_and_costs_more() {
    let loose = measure(Variant::Dop853, 1e-7, &mut ()).unwrap();
    let tight = measure(Variant::Dop853, 1e-11, &mut ()).unwrap();
    assert!(
        tight.error < loose.error / 100.0,
        "{} vs {}",
        tight.error,
        loose.error
    );
    assert!(tight.counters.rhs_evals > loose.counters.rhs_evals);
    assert!(tight.error < 1e-9);
}

#[test]
fn the_energy_trace_ends_at_the_runs_energy_error() {
    let mut trace = EnergyTrace::default();
    let p = measure(Variant::Dop853, 1e-10, &mut trace).unwrap();
    let &(t, last) = trace.points.last().unwrap();
    assert_eq!(t, CANONICAL_T_END);
    assert!(
        (last - p.energy_error).abs() <= 1e-15,
        "{last} vs {}",
        p.energy_error
    );
}
