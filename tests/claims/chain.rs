//! The long-chain measurements of `decochain::claims::chain`: structural facts and cross-checks
//! between independent routes to the same number. These tests do not judge the paper's claims
//! (the registry's verdicts do); they check that the measurements measure what they say, on the
//! very data the claims report (`details.data` of the shared runs of [`super`]: the full run,
//! and the quick one for the quick validity sweep).
//!
//! Run with `cargo test --release --test claims chain -- --nocapture` to see the headlines.

use super::{full_data, quick_cli};
use decochain::claims::chain;
use decochain::claims::chain::{
    error_decomposition, ArrivalFit, EffectiveChainComparison, ErrorDecomposition, SmallEnergy,
    TaperedAmplitude, TaperedResidence, ValiditySweep,
};
use decochain::scene::Scene;
use serde::de::DeserializeOwned;
use std::sync::OnceLock;

/// The data of a claim as the measurement's own type.
fn typed<T: DeserializeOwned>(id: &str, data: serde_json::Value) -> T {
    serde_json::from_value(data).unwrap_or_else(|e| panic!("{id}: details.data: {e}"))
}

fn quick_sweep() -> ValiditySweep {
    typed("validity-limit", quick_cli().data("validity-limit").clone())
}

fn full_sweep() -> ValiditySweep {
    typed("validity-limit", full_data("validity-limit"))
}

fn decomposition() -> &'static [ErrorDecomposition] {
    static ROWS: OnceLock<Vec<ErrorDecomposition>> = OnceLock::new();
    ROWS.get_or_init(|| error_decomposition().expect("error decomposition"))
}

fn arrivals() -> Vec<ArrivalFit> {
    typed("arrival-linear", full_data("arrival-linear"))
}

fn residence() -> TaperedResidence {
    typed("tapered-residence", full_data("tapered-residence"))
}

fn tapered_amplitude() -> Vec<TaperedAmplitude> {
    typed("tapered-amplitude", full_data("tapered-amplitude"))
}

fn small_energy() -> SmallEnergy {
    typed("small-energy", full_data("small-energy"))
}

fn effective_chain() -> EffectiveChainComparison {
    typed("effective-chain", full_data("effective-chain"))
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

#[test]
fn validity_difference_vanishes_for_small_r_and_grows() {
    let sweep = &quick_sweep();
    eprintln!(
        "validity: r1 = {:?}, slope ratio = {:?} ({:?} / {:?}), crossings = {:?}, other \
         measures {:?}, stability {:?}",
        sweep.r1,
        sweep.slope_ratio,
        sweep.slope_above,
        sweep.slope_below,
        sweep.crossings.iter().map(|c| c.r).collect::<Vec<_>>(),
        sweep.other_measures,
        sweep.stability
    );
    for p in &sweep.curve {
        eprintln!(
            "  r = {:.3}: mean {:.4}%, median {:.4}%, trimmed {:.4}%, momentum-matched {:.4?}%",
            p.r,
            p.mean_percent,
            p.median_percent,
            p.trimmed_mean_percent,
            p.mean_percent_momentum_matched
        );
    }
    let first = &sweep.curve[0];
    assert_eq!(first.r, 0.05);
    assert_eq!(sweep.curve.iter().filter(|p| p.on_grid).count(), 14);
    assert!(first.mean_percent < 0.05, "{}", first.mean_percent);
    let at = |r: f64| sweep.curve.iter().find(|p| p.r == r).unwrap().mean_percent;
    assert!(at(0.05) < at(0.1) && at(0.1) < at(0.2) && at(0.2) < at(0.3));
    let max = sweep
        .curve
        .iter()
        .map(|p| p.mean_percent)
        .fold(0.0, f64::max);
    assert!(max > 10.0 * at(0.1));
    for p in &sweep.curve {
        assert_eq!(p.per_granule_percent.len(), 50);
        assert!(p.median_percent >= 0.0 && p.trimmed_mean_percent >= 0.0);
    }
}

#[test]
fn validity_crossings_are_bracketed_and_refined() {
    let sweep = &quick_sweep();
    assert!(!sweep.crossings.is_empty());
    assert_eq!(sweep.r1, Some(sweep.crossings[0].r));
    for c in &sweep.crossings {
        eprintln!(
            "  crossing in [{}, {}]: r = {}, D = {}, bracket {:?}, {} evaluations",
            c.grid_lower, c.grid_upper, c.r, c.point.mean_percent, c.bracket, c.evaluations
        );
        assert!(c.grid_lower < c.r && c.r < c.grid_upper, "{c:?}");
        assert!(c.grid_lower <= c.bracket[0] && c.bracket[1] <= c.grid_upper);
        assert!(c.bracket[1] - c.bracket[0] <= 0.002 + 1e-12);
        assert!(c.bracket[0] <= c.r && c.r <= c.bracket[1]);
        assert_eq!(c.point.r, c.r);
        assert!(
            (c.point.mean_percent - 1.0).abs() < 1e-3,
            "{}",
            c.point.mean_percent
        );
    }
    let (above, below) = (sweep.slope_above.unwrap(), sweep.slope_below.unwrap());
    let r1 = sweep.r1.unwrap();
    assert_eq!((above.from, below.from, below.to), (r1, 0.1, r1));
    assert!((above.to - r1 - 0.15).abs() < 1e-15);
    assert_eq!(sweep.slope_ratio, Some(above.slope / below.slope));
    let names: Vec<&str> = sweep
        .stability
        .iter()
        .map(|s| s.quantity.as_str())
        .collect();
    assert_eq!(names, ["r1", "slope_ratio"]);
    assert!(sweep.stability[0].shift.unwrap() < 0.002);
}

#[test]
fn quick_and_full_validity_agree_on_every_verdict_number() {
    let (quick, full) = (&quick_sweep(), &full_sweep());
    assert_eq!(full.curve.len(), 66);
    eprintln!(
        "full curve: brackets {:?}, first curve crossing {:?}",
        full.curve_brackets,
        full.first_curve_crossing
            .as_ref()
            .map(|c| (c.r, c.point.mean_percent))
    );
    // The finer curve sees every crossing of the grid (and possibly more, never fewer).
    assert!(full.curve_brackets.len() >= full.crossings.len());
    let first = full.first_curve_crossing.as_ref().unwrap();
    assert!(first.r <= full.r1.unwrap());
    assert!((first.point.mean_percent - 1.0).abs() < 1e-3);
    assert!(quick.curve_brackets.is_empty() && quick.first_curve_crossing.is_none());
    let on_grid = |c: &[decochain::claims::chain::ValidityPoint]| -> Vec<_> {
        c.iter().filter(|p| p.on_grid).cloned().collect()
    };
    assert_eq!(on_grid(&full.curve), on_grid(&quick.curve));
    assert_eq!(quick.curve.len(), 27, "grid points and their midpoints");
    assert_eq!(quick.r1, full.r1);
    assert_eq!(quick.crossings, full.crossings);
    assert_eq!(quick.slope_ratio, full.slope_ratio);
    assert_eq!(quick.stability, full.stability);
    assert_eq!(quick.other_measures, full.other_measures);
}

#[test]
fn arrival_slopes_are_linear_and_the_bca_line_has_the_specialized_slope() {
    for fit in &arrivals() {
        eprintln!(
            "arrival r = {}: slope {:.6} (max residual {:.2e}), TK printed {:.6} ({:+.2}%), \
             specialized {:.6} ({:+.2}%), BCA slope {:.6}, max |t - t_BCA| {:.4} ({:.2}%)",
            fit.r,
            fit.fit.slope,
            fit.fit.max_residual,
            fit.tk_printed,
            fit.slope_vs_printed_percent,
            fit.tk_specialized,
            fit.slope_vs_specialized_percent,
            fit.fit_bca.slope,
            fit.max_arrival_difference,
            fit.max_arrival_difference_percent
        );
        assert_eq!(fit.k.len(), 49);
        assert_eq!(fit.fit.points, 29);
        assert!(fit.arrival_exact.windows(2).all(|w| w[1] > w[0]));
        // A near-linear arrival line: residuals well below one residence time.
        assert!(fit.fit.max_residual < 0.1 * fit.fit.slope, "{:?}", fit.fit);
        // Interior BCA residence times are all equal to compress-time specialized.
        assert!(relative(fit.fit_bca.slope, fit.tk_specialized) < 1e-12);
        assert!(fit.fit_bca.max_residual < 1e-9 * fit.arrival_bca[48]);
        assert!(fit.stability[0].shift.unwrap() < 1e-4 * fit.fit.slope);
    }
}

#[test]
fn tapered_amplitude_curves_and_slopes() {
    for t in tapered_amplitude() {
        eprintln!(
            "tapered S = {}: dv/dk exact {:.3e} BCA {:.3e} ({:+.1}%), dlnv/dk exact {:.3e} \
             BCA {:.3e} ({:+.1}%), mean |dv| {:.4}",
            t.taper,
            t.slope_exact.slope,
            t.slope_bca.slope,
            t.slope_difference_percent,
            t.log_slope_exact.slope,
            t.log_slope_bca.slope,
            t.log_slope_difference_percent,
            t.mean_abs_difference
        );
        assert_eq!((t.k.len(), t.fit_from, t.fit_to), (50, 10, 49));
        assert_eq!((t.peak_exact[0], t.peak_bca[0]), (1.0, 1.0));
        assert_eq!(t.slope_exact.points, 40);
        // A forward taper speeds the pulse up, in both descriptions.
        assert!(t.slope_exact.slope > 0.0 && t.slope_bca.slope > 0.0);
        for k in 0..50 {
            assert_eq!(t.abs_difference[k], (t.peak_exact[k] - t.peak_bca[k]).abs());
        }
    }
}

#[test]
fn tapered_residence_curves_and_departure() {
    let res = &residence();
    eprintln!(
        "residence: r = 0.3 level {:.3}%, departure k = {:?} (|dev| {:?}%, r/R_k = {:?})",
        res.reference_max_deviation_percent,
        res.departure_k,
        res.departure_deviation_percent,
        res.departure_size_ratio
    );
    for c in &res.curves {
        eprintln!(
            "  r = {}: max |dev| {:.3}%",
            c.r, c.max_abs_deviation_percent
        );
        assert_eq!(c.k.len(), 49);
        assert_eq!(c.size_ratio[0], c.r);
        assert!(c.size_ratio.windows(2).all(|w| w[1] > w[0]));
        // The residence time falls along a forward-tapered chain, exact and BCA.
        assert!(c.t_exact[48] < c.t_exact[10] && c.t_bca[48] < c.t_bca[10]);
    }
    let tested = &res.curves[3];
    eprintln!("  alternatives {:?}", res.alternatives);
    eprintln!("  stability {:?}", res.stability);
    for a in &res.alternatives {
        if let (Some(k), Some(level)) = (a.k, a.level_percent) {
            assert!(tested.deviation_percent[k - 1].abs() > level + 1.0);
        }
    }
    if let Some(k) = res.departure_k {
        let level = res.reference_max_deviation_percent + 1.0;
        assert!(tested.deviation_percent[k - 1].abs() > level);
        assert!(tested.deviation_percent[..k - 1]
            .iter()
            .all(|d| d.abs() <= level));
        assert_eq!(
            res.departure_size_ratio,
            Some(0.4 / (1.0 - 0.01 * (k - 1) as f64))
        );
    }
}

#[test]
fn small_energy_maximum_bounds_the_trajectory_samples() {
    let e = small_energy();
    eprintln!(
        "small energy: max KE/E0 {:.5} at t = {:.2}, with contacts {:.5} at t = {:.2}",
        e.max_kinetic_fraction,
        e.max_kinetic_time,
        e.max_with_contacts_fraction,
        e.max_with_contacts_time
    );
    assert_eq!(e.initial_energy, 0.5);
    assert!(0.0 < e.max_kinetic_fraction && e.max_kinetic_fraction < e.max_with_contacts_fraction);
    assert!(e.max_with_contacts_fraction < 1.0);
    assert!(e.max_kinetic_time <= e.t_end && e.max_with_contacts_time <= e.t_end);
    // The same quantity from the scene's own trajectory (every 0.1): never above the maximum
    // located on the dense output, and close to it.
    let scene = Scene::named("figure3").unwrap();
    let outcome = scene.run().unwrap();
    let sampled = outcome
        .trajectory
        .unwrap()
        .rows()
        .iter()
        .map(|row| {
            (1..scene.kinds().len())
                .step_by(2)
                .map(|i| 0.5 * scene.masses()[i] * row.v[i] * row.v[i])
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
        / e.initial_energy;
    assert!(
        sampled <= e.max_kinetic_fraction * (1.0 + 1e-9),
        "{sampled}"
    );
    assert!(sampled > 0.9 * e.max_kinetic_fraction, "{sampled}");
}

#[test]
fn effective_chain_comparison_is_consistent() {
    let c = effective_chain();
    eprintln!(
        "effective chain: max |dv|/vmax {:.5} (k = {}, t = {:.2}; momentum-matched {:.5}), max \
         peak diff {:.3}%, max peak time diff {:.4}, stability {:?}",
        c.max_difference,
        c.max_difference_k,
        c.max_difference_t,
        c.max_difference_momentum_matched,
        c.max_peak_difference_percent,
        c.max_peak_time_difference,
        c.stability
    );
    assert!(c.max_difference_momentum_matched > 0.0);
    assert!((c.k_from..=c.k_to).contains(&c.max_difference_k));
    assert_eq!(c.granules.len(), 17);
    assert!(0.0 < c.max_difference && c.max_difference < 1.0);
    let per_k = c
        .granules
        .iter()
        .map(|g| g.max_difference)
        .fold(0.0, f64::max);
    assert_eq!(per_k, c.max_difference);
    let peak = c.granules.iter().map(|g| g.peak_exact).fold(0.0, f64::max);
    assert!(c.v_max <= peak && c.v_max > 0.99 * peak);
    assert_eq!(c.curves.exact.len(), 17);
    assert!(c.curves.exact.iter().all(|v| v.len() == c.curves.t.len()));
}

#[test]
fn decomposition_agrees_with_the_other_measurements() {
    let rows = decomposition();
    for d in rows {
        eprintln!(
            "{}: amplitude eff {:.3}% bca-own {:.3}% total {:.3}% (mono {:.3}%); residence eff \
             {:.3}% bca-own {:.3}% total {:.3}% (mono {:.3}%); momentum-matched amplitude eff \
             {:.3}% total {:.3}%, residence eff {:.3}% total {:.3}%",
            d.scene,
            d.amplitude.effective_theory_percent,
            d.amplitude.bca_own_percent,
            d.amplitude.total_percent,
            d.amplitude.monodisperse_baseline_percent,
            d.residence.effective_theory_percent,
            d.residence.bca_own_percent,
            d.residence.total_percent,
            d.residence.monodisperse_baseline_percent,
            d.momentum_matched.amplitude_effective_theory_percent,
            d.momentum_matched.amplitude_total_percent,
            d.momentum_matched.residence_effective_theory_percent,
            d.momentum_matched.residence_total_percent
        );
        assert!(d.momentum_matched.mu_1 > 1.0);
        assert_eq!(
            d.momentum_matched.initial_velocity,
            1.0 / d.momentum_matched.mu_1
        );
        assert_eq!(
            d.amplitude.monodisperse_baseline_percent,
            rows[0].amplitude.monodisperse_baseline_percent
        );
        assert!(d.amplitude.monodisperse_baseline_percent > 0.0);
    }
    // As r -> 0 the effective chain tends to the monodisperse chain, and so does the BCA's own
    // error (r = 0.1: m = 0.001).
    for q in [&rows[0].amplitude, &rows[0].residence] {
        assert!(
            relative(q.bca_own_percent, q.monodisperse_baseline_percent) < 0.01,
            "{q:?}"
        );
        assert!(q.effective_theory_percent < 0.05);
    }
    // The effective theory's error grows with r along Fig. 8's runs.
    assert!(
        rows[..4]
            .windows(2)
            .all(|w| w[0].amplitude.effective_theory_percent
                < w[1].amplitude.effective_theory_percent)
    );
    // The same runs as the validity sweep's grid points: the same numbers, bit for bit.
    let sweep = &quick_sweep();
    for (i, r) in [0.1, 0.2, 0.3, 0.4].into_iter().enumerate() {
        let point = sweep.curve.iter().find(|p| p.r == r).unwrap();
        assert_eq!(rows[i].r, r);
        assert_eq!(
            rows[i].amplitude.effective_theory_percent,
            point.mean_percent
        );
        assert_eq!(
            rows[i].momentum_matched.amplitude_effective_theory_percent,
            point.mean_percent_momentum_matched.unwrap()
        );
    }
    // The same residence times as tapered-residence (runs stopped earlier there).
    for (i, curve) in residence().curves.iter().enumerate() {
        let row = &rows[7 + i];
        let mean_abs = curve.deviation_percent.iter().map(|d| d.abs()).sum::<f64>() / 49.0;
        assert!(relative(row.residence.total_percent, mean_abs) < 1e-12);
    }
    // And the same arrival runs as arrival-linear: BCA residence = arrival differences.
    for (i, fit) in arrivals().iter().enumerate() {
        assert_eq!(rows[i].r, fit.r);
    }
}

/// Why the validity map over n starts at 2, as the report measures it: below 2 the map's run
/// stops when the precursor opens the last contact, long before a pulse could cross the chain,
/// and a run to the time the chain at n = 2 ends gets nowhere near it within a budget.
#[test]
fn below_n_two_the_map_measures_no_pulse() {
    let at = chain::MapPoint {
        r: 0.05,
        taper: 0.0,
        exponent: 1.5,
    };
    let b = chain::below_two(at, chain::RTOL, 10_000).expect("the runs complete or stop");
    assert!(
        b.end_at_two > 100.0,
        "at n = 2 the pulse crosses the chain: {b:?}"
    );
    assert!(b.stop_time < 1e-3 * b.end_at_two, "{b:?}");
    assert!(b.reached < 1e-3 * b.end_at_two, "{b:?}");
    assert!(b.events > 1000, "{b:?}");
}
