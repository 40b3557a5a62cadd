//! Work against precision on the canonical scene (decorated chain, N = 50, r = 0.3, n = 5/2,
//! to t = 100): each integrator setting of a ladder, its max absolute velocity error against
//! the independent reference solution, its relative energy error and its work counters.
//!
//! The reference is `tests/data/canonical-decorated-N50-r0.3-t100-velocities.txt` (made by
//! independent code, exact to about 1e-14; see `tests/data/PROVENANCE.md`), embedded in the
//! binary so that `report` and `bench` need no checkout beside them. Its values are read from
//! the file, never typed into code.
//!
//! RHS evaluations are deterministic, so the report's work-precision figure uses them; wall
//! times belong to `decochain bench`, which times the same settings.

use crate::chain::Chain;
use crate::integrate::{
    integrate, Counters, IntegrateError, Observer, Settings, State, Switches, System, SystemError,
    Until,
};
use rayon::prelude::*;
use serde::Serialize;

/// The reference file, verbatim.
pub const CANONICAL_REFERENCE_FILE: &str =
    include_str!("../tests/data/canonical-decorated-N50-r0.3-t100-velocities.txt");

/// End time of the canonical scene.
pub const CANONICAL_T_END: f64 = 100.0;

/// Errors of a work-precision measurement.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorkPrecisionError {
    /// The reference file does not parse.
    #[error("reference data: line {line}: {text:?} is not a number")]
    Reference { line: usize, text: String },
    /// The reference has the wrong number of values.
    #[error("reference data: {found} values, allowed: one per granule ({grains})")]
    ReferenceLength { found: usize, grains: usize },
    /// The chain could not be built.
    #[error(transparent)]
    Chain(#[from] crate::chain::ChainError),
    /// The system could not be built.
    #[error(transparent)]
    System(#[from] SystemError),
    /// The integrator rejected its settings.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
}

/// The reference velocities at t = 100, in chain order.
///
/// # Errors
/// [`WorkPrecisionError::Reference`] for a line that is not a number.
pub fn canonical_reference() -> Result<Vec<f64>, WorkPrecisionError> {
    CANONICAL_REFERENCE_FILE
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            l.trim().parse().map_err(|_| WorkPrecisionError::Reference {
                line: i + 1,
                text: l.to_string(),
            })
        })
        .collect()
}

/// The canonical chain's system and its initial state (v = 1 on granule 1).
///
/// # Errors
/// Never for the built-in parameters; the `Result` keeps the builders' contract.
pub fn canonical_system() -> Result<(System, State), WorkPrecisionError> {
    let chain = Chain::decorated(50, 0.3, 2.5)?;
    let system = System::of_chain(&chain)?;
    let state = State::impact(system.len(), 1.0);
    Ok((system, state))
}

/// One integrator configuration of the ladder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// DOP853 with event location and the onset/release treatment (the default).
    Dop853,
    /// DOP853 with event location, without the treatment.
    Dop853EventsOnly,
    /// DOP853 without event location (steps straddle contact changes).
    Dop853NoEvents,
    /// Velocity Verlet with a fixed step.
    Verlet,
}

impl Variant {
    /// Every configuration, the default first.
    pub const ALL: [Variant; 4] = [
        Variant::Dop853,
        Variant::Dop853EventsOnly,
        Variant::Dop853NoEvents,
        Variant::Verlet,
    ];

    /// A short name for tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Dop853 => "DOP853, events + onset/release treatment",
            Variant::Dop853EventsOnly => "DOP853, events only",
            Variant::Dop853NoEvents => "DOP853, no event location",
            Variant::Verlet => "velocity Verlet",
        }
    }

    /// The integrator settings at ladder parameter `p` (rtol for DOP853, dt for Verlet).
    pub fn settings(self, p: f64) -> Settings {
        let until = Until::Time(CANONICAL_T_END);
        match self {
            Variant::Verlet => Settings::verlet(p, until),
            Variant::Dop853 => Settings::dop853(p, until),
            Variant::Dop853EventsOnly => Settings {
                switches: Switches {
                    onset_treatment: false,
                    ..Switches::default()
                },
                ..Settings::dop853(p, until)
            },
            Variant::Dop853NoEvents => Settings {
                switches: Switches {
                    events: false,
                    onset_treatment: false,
                    ..Switches::default()
                },
                ..Settings::dop853(p, until)
            },
        }
    }
}

/// One measured point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// The configuration.
    pub variant: Variant,
    /// rtol (DOP853) or dt (Verlet).
    pub parameter: f64,
    /// Max absolute velocity error at t = 100 against the reference.
    pub error: f64,
    /// Relative energy error at t = 100.
    pub energy_error: f64,
    /// The work counters.
    pub counters: Counters,
}

/// The ladder of the report: rtol 1e-6..1e-13 for the three DOP853 variants, dt 4e-4, 2e-4,
/// 1e-4 for Verlet. `quick` keeps every other rung.
pub fn ladder(quick: bool) -> Vec<(Variant, f64)> {
    let rtols: Vec<f64> = (6..=13).map(|e| 10f64.powi(-e)).collect();
    let dts = [4e-4, 2e-4, 1e-4];
    let step = if quick { 2 } else { 1 };
    let mut rungs = Vec::new();
    for v in [
        Variant::Dop853,
        Variant::Dop853EventsOnly,
        Variant::Dop853NoEvents,
    ] {
        rungs.extend(rtols.iter().step_by(step).map(|&r| (v, r)));
    }
    rungs.extend(dts.iter().step_by(step).map(|&dt| (Variant::Verlet, dt)));
    rungs
}

/// The rtol range over which an effective order is fitted (the report's and the bench's).
pub const ORDER_RTOLS: (f64, f64) = (1e-12, 1e-7);
/// Fewest ladder rungs in [`ORDER_RTOLS`] an effective order is fitted through.
pub const ORDER_MIN_POINTS: usize = 3;

/// One rung of a ladder as the order fit sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OrderSample {
    /// The rung's rtol.
    pub rtol: f64,
    /// Its right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Its error (max absolute velocity error).
    pub error: f64,
}

/// Why no effective order could be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrderError {
    /// Too few rungs inside [`ORDER_RTOLS`].
    #[error("effective order: {found} rungs with rtol in [{lo:e}, {hi:e}], allowed: at least {needed}", lo = ORDER_RTOLS.0, hi = ORDER_RTOLS.1)]
    TooFewPoints { found: usize, needed: usize },
    /// A rung whose error or RHS count has no logarithm.
    #[error("effective order: rung rtol {rtol:e} has error {error:e} and {rhs_evals} RHS evaluations, allowed: both finite and > 0")]
    NotPositive {
        rtol: f64,
        error: f64,
        rhs_evals: u64,
    },
    /// Every rung has the same RHS count.
    #[error(
        "effective order: all rungs have the same RHS evaluations, allowed: at least two different"
    )]
    Degenerate,
}

/// The least-squares line of ln(error) against ln(RHS evaluations) over the samples with rtol
/// in [`ORDER_RTOLS`] (at least [`ORDER_MIN_POINTS`] of them); the effective order is minus its
/// slope.
///
/// # Errors
/// [`OrderError`] for too few rungs in the range, a non-positive or non-finite error or RHS
/// count, or rungs that all cost the same.
pub fn fit_order(samples: &[OrderSample]) -> Result<crate::numerics::LineFit, OrderError> {
    let inside: Vec<&OrderSample> = samples
        .iter()
        .filter(|s| s.rtol >= ORDER_RTOLS.0 * 0.999 && s.rtol <= ORDER_RTOLS.1 * 1.001)
        .collect();
    if inside.len() < ORDER_MIN_POINTS {
        return Err(OrderError::TooFewPoints {
            found: inside.len(),
            needed: ORDER_MIN_POINTS,
        });
    }
    let mut x = Vec::with_capacity(inside.len());
    let mut y = Vec::with_capacity(inside.len());
    for s in inside {
        if !(s.error.is_finite() && s.error > 0.0 && s.rhs_evals > 0) {
            return Err(OrderError::NotPositive {
                rtol: s.rtol,
                error: s.error,
                rhs_evals: s.rhs_evals,
            });
        }
        x.push((s.rhs_evals as f64).ln());
        y.push(s.error.ln());
    }
    crate::numerics::line_fit(&x, &y).ok_or(OrderError::Degenerate)
}

/// The metric of every ratio: `max_i |a_i - b_i|` (NaN if any difference is NaN).
pub fn max_abs_error(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, |m: f64, d| {
            if d.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.max(d)
            }
        })
}

/// Runs one rung on the canonical scene and measures it.
///
/// # Errors
/// [`WorkPrecisionError`] for invalid settings or reference data.
pub fn measure(
    variant: Variant,
    parameter: f64,
    observer: &mut dyn Observer,
) -> Result<Point, WorkPrecisionError> {
    let (system, state) = canonical_system()?;
    let reference = canonical_reference()?;
    if reference.len() != system.len() {
        return Err(WorkPrecisionError::ReferenceLength {
            found: reference.len(),
            grains: system.len(),
        });
    }
    let run = integrate(&system, &state, &variant.settings(parameter), observer)?;
    let error = max_abs_error(&run.state.v, &reference);
    Ok(Point {
        variant,
        parameter,
        error,
        energy_error: run.energy_error,
        counters: run.counters,
    })
}

/// Measures every rung (in parallel; the result is in ladder order and independent of the
/// thread count).
///
/// # Errors
/// The first rung's error.
pub fn measure_ladder(rungs: &[(Variant, f64)]) -> Result<Vec<Point>, WorkPrecisionError> {
    rungs
        .par_iter()
        .map(|&(v, p)| measure(v, p, &mut ()))
        .collect()
}

/// The relative energy error `|E(t) - E(0)| / E(0)` at the end of every accepted step.
#[derive(Debug, Clone, Default)]
pub struct EnergyTrace {
    e0: Option<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
    /// `(t, relative energy error)` at each step end.
    pub points: Vec<(f64, f64)>,
}

impl Observer for EnergyTrace {
    fn observe(&mut self, segment: &crate::integrate::Segment<'_>) -> crate::integrate::Flow {
        let n = segment.len();
        self.x.resize(n, 0.0);
        self.v.resize(n, 0.0);
        let at = |x: &mut Vec<f64>, v: &mut Vec<f64>, theta: f64| {
            for i in 0..n {
                x[i] = segment.position(i, theta);
                v[i] = segment.velocity(i, theta);
            }
            segment.system().energy(x, v)
        };
        if self.e0.is_none() {
            self.e0 = Some(at(&mut self.x, &mut self.v, 0.0));
        }
        let e = at(&mut self.x, &mut self.v, 1.0);
        let e0 = self.e0.unwrap_or(e);
        self.points.push((segment.t1(), (e - e0).abs() / e0));
        crate::integrate::Flow::Continue
    }
}
