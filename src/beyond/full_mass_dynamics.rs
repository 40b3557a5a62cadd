//! The dynamics of the full-mass effective chain, $\mathsf M\ddot x = F(x)$
//! ([`FullMassChain`]), run to a given time.
//!
//! # The choice of integrator, and why
//! This project's integrator assumes a diagonal mass (each grain's acceleration is its net
//! force over its own mass), and it stays so: the full matrix couples every acceleration to
//! every force. The right-hand side here is the same force kernel ([`System::accelerations`]
//! of a chain of unit masses gives the forces $F_k$), followed by one Thomas solve of the
//! tridiagonal $\mathsf M$ (factorized once). It is integrated by the `ode_solvers` crate's
//! Dop853 (Hairer's DOP853, the same method family as ours), with rtol = atol as the exact
//! runs, its defaults otherwise, `Sparse` output (the state after every accepted step; its
//! `Dense` output gives a wrong final state on this problem, as performance.md records) and the
//! stiffness test off (the effective chain has no fast mode to be stiff).
//!
//! The crate neither locates contact events nor ends steps there, so across an onset (where
//! the force is only $C^1$) it loses order and pays with smaller steps; its steps are capped at
//! [`MAX_STEP`] for the interpolant the observables are read on. Its error is measured instead
//! of assumed: every run is repeated at rtol / 10 with half the step cap, and the difference of
//! the measured numbers is reported as their numerical uncertainty.
//!
//! # Observables
//! They follow DESIGN.md section 3, evaluated on the cubic Hermite interpolant of each accepted
//! step's end values and slopes ($v$, and $a$ from the right-hand side):
//! - the peak velocity of a large granule is the maximum of the interpolant over the run
//!   (interior maxima at the roots of its derivative, a quadratic);
//! - the arrival time at large granule $k \ge 2$ is the first crossing of $v_k - v_{k-1}$ from
//!   $\le 0$ to $> 0$ with $v_k >$ [`ARRIVAL_GUARD`], bracketed on eight samples per step and
//!   refined by [`crate::numerics::sign_change`] as the project's own arrivals are (the same
//!   search, `observe::first_guarded_rise`), with the granule's velocity
//!   there ([`FullMassRun::arrival_velocities`]).
//!
//! The arrival of this dynamics need not be the pulse's: $\mathsf M^{-1}$ is a full matrix (its
//! entries fall off geometrically away from the diagonal, with alternating signs), so a force
//! on one granule moves every granule ahead of it at once, and where the small masses are large
//! that motion crosses the arrival's guard several granules ahead of the pulse. The families
//! therefore run this chain to the exact run's arrival time rather than to its own.

use super::BeyondError;
use crate::claims::chain::ChainClaimError;
use crate::effective::FullMassChain;
use crate::integrate::System;
use crate::numerics::time_tolerance;
use crate::observe::{first_guarded_rise, ARRIVAL_GUARD};
use ode_solvers::{DVector, Dop853, OutputType};

/// The largest step of a run. The observables are read on the cubic Hermite interpolant of each
/// step, whose error is of order $h^4 |v^{(4)}|/384$; a pulse takes a few time units to pass a
/// granule ($|v^{(4)}| \lesssim 10^2$), so steps of at most 0.01 keep it near $10^{-9}$, below
/// what the tolerance itself moves. Without a cap the crate takes steps of about 0.3 and the
/// interpolant's error dominates: measured on M = 1, r = 0.3, the measure of Fig. 9 moved by
/// 4e-3 percentage points from rtol 1e-10 to 1e-11 uncapped, by 7e-9 with the cap (and half of
/// it at the tighter tolerance).
pub const MAX_STEP: f64 = 0.01;

/// The measured observables of one full-matrix run.
#[derive(Debug, Clone, PartialEq)]
pub struct FullMassRun {
    /// Integrator tolerance (rtol = atol).
    pub rtol: f64,
    /// The largest step allowed.
    pub max_step: f64,
    /// Peak velocity of each large granule k = 1..N.
    pub peaks: Vec<f64>,
    /// Arrival time at each large granule (`None` for k = 1 and where nothing has arrived).
    pub arrivals: Vec<Option<f64>>,
    /// The granule's velocity at its arrival time.
    pub arrival_velocities: Vec<Option<f64>>,
    /// The time the run stopped.
    pub t_stop: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// $|E(t_{stop}) - E(0)| / E(0)$, $E = \tfrac12\dot x^{\mathsf T}\mathsf M\dot x + V$.
    pub energy_error: f64,
}

/// What a run observes, step by step.
struct Watch {
    /// The time, velocities and accelerations at the end of the last accepted step.
    t: f64,
    v: Vec<f64>,
    a: Vec<f64>,
    peaks: Vec<f64>,
    arrivals: Vec<Option<f64>>,
    arrival_velocities: Vec<Option<f64>>,
}

impl Watch {
    /// Takes the accepted step from `self.t` to `t` (end velocities `v`, accelerations `a`)
    /// into account.
    fn step(&mut self, t: f64, v: &[f64], a: &[f64]) {
        let h = t - self.t;
        let tol = time_tolerance(t) / h.max(f64::MIN_POSITIVE);
        for k in 0..self.v.len() {
            let cubic = Hermite::new(self.v[k], v[k], self.a[k] * h, a[k] * h);
            self.peaks[k] = self.peaks[k].max(cubic.maximum());
            if k > 0 && self.arrivals[k].is_none() {
                let g = Hermite::new(
                    self.v[k] - self.v[k - 1],
                    v[k] - v[k - 1],
                    (self.a[k] - self.a[k - 1]) * h,
                    (a[k] - a[k - 1]) * h,
                );
                if let Some(s) = first_arrival(&g, &cubic, tol) {
                    self.arrivals[k] = Some(self.t + s * h);
                    self.arrival_velocities[k] = Some(cubic.at(s));
                }
            }
        }
        self.t = t;
        self.v.copy_from_slice(v);
        self.a.copy_from_slice(a);
    }
}

/// The right-hand side and the observer of one run (`ode_solvers` hands both to one value).
struct Constrained<'a> {
    chain: &'a FullMassChain,
    /// The contacts of the effective chain on unit masses: its accelerations are the forces.
    forces: &'a System,
    watch: &'a mut Watch,
}

/// `dy = (v, M^{-1} F(x))` of `y = (x, v)`.
fn derivatives(chain: &FullMassChain, forces: &System, y: &[f64], dy: &mut [f64]) {
    let n = chain.len();
    let (x, v) = y.split_at(n);
    let (dx, dv) = dy.split_at_mut(n);
    dx.copy_from_slice(v);
    forces.accelerations(x, dv);
    chain.solve(dv);
}

/// $\tfrac12\dot x^{\mathsf T}\mathsf M\dot x + V(x)$ of `y = (x, v)`.
fn energy(chain: &FullMassChain, forces: &System, y: &[f64]) -> f64 {
    let n = chain.len();
    chain.kinetic_energy(&y[n..]) + forces.potential(&y[..n])
}

impl ode_solvers::System<f64, DVector<f64>> for Constrained<'_> {
    fn system(&self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        derivatives(self.chain, self.forces, y.as_slice(), dy.as_mut_slice());
    }
    fn solout(&mut self, t: f64, y: &DVector<f64>, dy: &DVector<f64>) -> bool {
        let n = self.chain.len();
        let (v, a) = (&y.as_slice()[n..], &dy.as_slice()[n..]);
        self.watch.step(t, v, a);
        false
    }
}

/// The cubic Hermite interpolant on $s \in [0, 1]$ of end values `p0`, `p1` and end slopes
/// (per unit of $s$) `d0`, `d1`, as $c_0 + c_1 s + c_2 s^2 + c_3 s^3$.
#[derive(Debug, Clone, Copy)]
struct Hermite {
    c: [f64; 4],
}

impl Hermite {
    fn new(p0: f64, p1: f64, d0: f64, d1: f64) -> Self {
        let delta = p1 - p0;
        Hermite {
            c: [p0, d0, 3.0 * delta - 2.0 * d0 - d1, -2.0 * delta + d0 + d1],
        }
    }
    fn at(&self, s: f64) -> f64 {
        let [c0, c1, c2, c3] = self.c;
        c0 + s * (c1 + s * (c2 + s * c3))
    }
    /// The maximum over $[0, 1]$: the ends and the roots of the derivative
    /// $c_1 + 2c_2 s + 3c_3 s^2$ inside.
    fn maximum(&self) -> f64 {
        let [_, c1, c2, c3] = self.c;
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
        let mut roots = [f64::NAN; 2];
        if qa == 0.0 {
            if qb != 0.0 {
                roots[0] = -qc / qb;
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                // The root without cancellation first, the other from the product of roots.
                let q = -0.5 * (qb + qb.signum() * disc.sqrt());
                roots[0] = q / qa;
                if q != 0.0 {
                    roots[1] = qc / q;
                }
            }
        }
        roots
            .iter()
            .filter(|s| **s > 0.0 && **s < 1.0)
            .map(|&s| self.at(s))
            .fold(self.at(0.0).max(self.at(1.0)), f64::max)
    }
}

/// The first $s$ in $(0, 1]$ where `g` crosses from $\le 0$ to $> 0$ with `v` above the guard,
/// as [`crate::observe`]'s arrivals find it.
fn first_arrival(g: &Hermite, v: &Hermite, tol: f64) -> Option<f64> {
    first_guarded_rise(|s| g.at(s), g.at(0.0), tol, |s| v.at(s) > ARRIVAL_GUARD)
}

/// Runs `chain` (velocity [`FullMassChain::paper`]'s initial velocity on the first large
/// granule, the others at rest, all at x = 0) at tolerance `rtol` from t = 0 to `t_end`, with
/// steps of at most `max_step` (normally [`MAX_STEP`]).
///
/// # Errors
/// [`BeyondError::FullMassRun`] when the crate stops with an error or `t_end` is not finite and
/// > 0.
pub fn run_full_mass(
    chain: &FullMassChain,
    t_end: f64,
    rtol: f64,
    max_step: f64,
) -> Result<FullMassRun, BeyondError> {
    let paper = chain.paper();
    let n = chain.len();
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(BeyondError::FullMassRun {
            reason: format!("t_end = {t_end}, allowed: finite and > 0"),
        });
    }
    let forces = System::new(vec![1.0; n], paper.stiffnesses().to_vec(), paper.exponent())
        .map_err(ChainClaimError::from)?;
    let mut y0 = vec![0.0; 2 * n];
    y0[n] = paper.initial_velocity();
    let mut dy0 = vec![0.0; 2 * n];
    derivatives(chain, &forces, &y0, &mut dy0);
    let mut watch = Watch {
        t: 0.0,
        v: y0[n..].to_vec(),
        a: dy0[n..].to_vec(),
        peaks: y0[n..].to_vec(),
        arrivals: vec![None; n],
        arrival_velocities: vec![None; n],
    };
    let e0 = energy(chain, &forces, &y0);
    let rhs = Constrained {
        chain,
        forces: &forces,
        watch: &mut watch,
    };
    let mut solver = Dop853::from_param(
        rhs,
        0.0,
        t_end,
        0.0,
        DVector::from_vec(y0),
        rtol,
        rtol,
        0.9,
        0.0,
        0.333,
        6.0,
        max_step,
        0.0,
        u32::MAX,
        u32::MAX,
        OutputType::Sparse,
    );
    let stats = solver.integrate().map_err(|e| BeyondError::FullMassRun {
        reason: e.to_string(),
    })?;
    let (ts, ys) = solver.results().get();
    let (Some(&t_stop), Some(y)) = (ts.last(), ys.last()) else {
        return Err(BeyondError::FullMassRun {
            reason: "no accepted step".into(),
        });
    };
    let energy_error = (energy(chain, &forces, y.as_slice()) - e0).abs() / e0;
    drop(solver);
    Ok(FullMassRun {
        rtol,
        max_step,
        peaks: watch.peaks,
        arrivals: watch.arrivals,
        arrival_velocities: watch.arrival_velocities,
        t_stop,
        steps: u64::from(stats.accepted_steps),
        rhs_evals: u64::from(stats.num_eval),
        energy_error,
    })
}
