//! The peers: general-purpose ODE solvers from crates.io (and GSL with the feature `gsl`)
//! integrating the same right-hand side as ours ([`derivatives`]) on the full state
//! `y = (x, v)`, every grain every step. How each is configured, and why (`ode_solvers`'
//! `Sparse` output, `differential-equations` without events), is stated in performance.md.
//! `Sparse` output stores the state after every accepted step: that is the crate's behaviour,
//! and it is what the peak memory of a long chain measures.

#[cfg(feature = "gsl")]
use super::gsl::{run as gsl_run, Stepper};
use crate::budget::Watchdog;
use crate::integrate::{State, System};
use std::cell::RefCell;

/// `dy = (v, a)` of `y = (x, v)`, `a` by [`System::accelerations`] (the integrators' force
/// kernel).
pub fn derivatives(system: &System, y: &[f64], dy: &mut [f64]) {
    let n = system.len();
    let (x, v) = y.split_at(n);
    let (dx, dv) = dy.split_at_mut(n);
    dx.copy_from_slice(v);
    system.accelerations(x, dv);
}

/// The right-hand side as the peers see it; `ode_solvers` checks the budget in its `solout`.
#[derive(Debug, Clone, Copy)]
pub struct PeerRhs<'a> {
    pub system: &'a System,
    budget: Option<&'a RefCell<Watchdog>>,
}

impl<'a> PeerRhs<'a> {
    /// The adapter of `system` with no budget.
    pub fn new(system: &'a System) -> Self {
        PeerRhs {
            system,
            budget: None,
        }
    }
}

impl ode_solvers::System<f64, ode_solvers::DVector<f64>> for PeerRhs<'_> {
    fn system(&self, _t: f64, y: &ode_solvers::DVector<f64>, dy: &mut ode_solvers::DVector<f64>) {
        derivatives(self.system, y.as_slice(), dy.as_mut_slice());
    }
    fn solout(
        &mut self,
        _t: f64,
        _y: &ode_solvers::DVector<f64>,
        _dy: &ode_solvers::DVector<f64>,
    ) -> bool {
        self.budget.is_some_and(|b| b.borrow_mut().exceeded())
    }
}

impl differential_equations::ode::ODE<f64, Vec<f64>> for PeerRhs<'_> {
    fn diff(&self, _t: f64, y: &Vec<f64>, dy: &mut Vec<f64>) {
        derivatives(self.system, y, dy);
    }
}

/// The method key of GSL's `rkf45` ([`Peer::key`] when built with the feature `gsl`); the
/// report looks its rows up by it whether or not this build has GSL.
pub const GSL_RKF45_KEY: &str = "gsl-rkf45";
/// The method key of GSL's `rk8pd`, as [`GSL_RKF45_KEY`].
pub const GSL_RK8PD_KEY: &str = "gsl-rk8pd";
/// The first trial step of the GSL peers. GSL picks none itself; its controller grows the step
/// at most fivefold per step, so starting small costs a few steps out of thousands. Fixed, not
/// tuned: the report states it.
pub const GSL_INITIAL_STEP: f64 = 1e-6;

/// A peer method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Peer {
    /// `ode_solvers::Dop853`, Sparse output.
    OdeSolversDop853,
    /// `ode_solvers::Dopri5`, Sparse output.
    OdeSolversDopri5,
    /// `differential_equations` `ExplicitRungeKutta::dop853()`, no events.
    DiffEqDop853,
    /// GSL odeiv2 `rkf45` (feature `gsl`).
    #[cfg(feature = "gsl")]
    GslRkf45,
    /// GSL odeiv2 `rk8pd` (feature `gsl`).
    #[cfg(feature = "gsl")]
    GslRk8pd,
}

/// How many peers this build has: the GSL pair counts only with the feature `gsl`.
const PEER_COUNT: usize = 3 + if cfg!(feature = "gsl") { 2 } else { 0 };

impl Peer {
    /// Every peer of this build.
    pub const ALL: [Peer; PEER_COUNT] = [
        Peer::OdeSolversDop853,
        Peer::OdeSolversDopri5,
        Peer::DiffEqDop853,
        #[cfg(feature = "gsl")]
        Peer::GslRkf45,
        #[cfg(feature = "gsl")]
        Peer::GslRk8pd,
    ];
    /// A short name for tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            Peer::OdeSolversDop853 => "ode_solvers Dop853 (Sparse)",
            Peer::OdeSolversDopri5 => "ode_solvers Dopri5 (Sparse)",
            Peer::DiffEqDop853 => "differential-equations DOP853 (no events)",
            #[cfg(feature = "gsl")]
            Peer::GslRkf45 => "GSL odeiv2 rkf45",
            #[cfg(feature = "gsl")]
            Peer::GslRk8pd => "GSL odeiv2 rk8pd",
        }
    }
    /// The name used on the hidden child command line and in JSON.
    pub fn key(self) -> &'static str {
        match self {
            Peer::OdeSolversDop853 => "ode_solvers-dop853",
            Peer::OdeSolversDopri5 => "ode_solvers-dopri5",
            Peer::DiffEqDop853 => "differential-equations-dop853",
            #[cfg(feature = "gsl")]
            Peer::GslRkf45 => GSL_RKF45_KEY,
            #[cfg(feature = "gsl")]
            Peer::GslRk8pd => GSL_RK8PD_KEY,
        }
    }
    /// The peer of a [`Peer::key`].
    pub fn from_key(key: &str) -> Option<Peer> {
        Peer::ALL.into_iter().find(|p| p.key() == key)
    }
}

/// The result of a peer run.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerRun {
    pub state: State,
    pub steps: u64,
    /// Right-hand-side evaluations as the crate counts them.
    pub rhs_evals: u64,
    /// Relative energy error at the end.
    pub energy_error: f64,
    /// Not `None` when the run did not reach its end: the budget, or the crate's own error.
    pub stopped: Option<String>,
}

/// Runs `peer` on `system` from `initial` to `t_end` at `rtol = atol = tol`, within `budget`.
pub fn run(
    peer: Peer,
    system: &System,
    initial: &State,
    t_end: f64,
    tol: f64,
    budget: Watchdog,
) -> PeerRun {
    let mut y0 = initial.x.clone();
    y0.extend_from_slice(&initial.v);
    let budget = RefCell::new(budget);
    let rhs = PeerRhs {
        system,
        budget: Some(&budget),
    };
    let raw = match peer {
        Peer::OdeSolversDop853 | Peer::OdeSolversDopri5 => {
            ode_solvers_run(peer, rhs, initial.t, t_end, tol, y0)
        }
        Peer::DiffEqDop853 => diffeq_run(rhs, &budget, initial.t, t_end, tol, y0),
        #[cfg(feature = "gsl")]
        Peer::GslRkf45 => gsl_run(Stepper::Rkf45, system, &budget, initial.t, t_end, tol, y0),
        #[cfg(feature = "gsl")]
        Peer::GslRk8pd => gsl_run(Stepper::Rk8pd, system, &budget, initial.t, t_end, tol, y0),
    };
    let n = system.len();
    let state = State {
        t: raw.t,
        x: raw.y[..n].to_vec(),
        v: raw.y[n..].to_vec(),
    };
    let (energy_error, _) = crate::integrate::conservation_errors(system, initial, &state);
    let stopped = budget
        .borrow()
        .stopped
        .map(|c| c.name().to_string())
        .or(raw.error);
    PeerRun {
        state,
        steps: raw.steps,
        rhs_evals: raw.rhs_evals,
        energy_error,
        stopped,
    }
}

/// What a crate returned: time and state reached, counters (0 when the crate returned an
/// error without them), the crate's error.
#[doc(hidden)]
pub struct RawRun {
    pub t: f64,
    pub y: Vec<f64>,
    pub steps: u64,
    pub rhs_evals: u64,
    pub error: Option<String>,
}

impl RawRun {
    /// The run that reached `(t, y)`, with its `(steps, RHS evaluations)` or the crate's error.
    pub fn new(t: f64, y: Vec<f64>, counts: Result<(u64, u64), String>) -> RawRun {
        let ((steps, rhs_evals), error) = match counts {
            Ok(c) => (c, None),
            Err(e) => ((0, 0), Some(e)),
        };
        RawRun {
            t,
            y,
            steps,
            rhs_evals,
            error,
        }
    }
}

fn ode_solvers_run(
    peer: Peer,
    rhs: PeerRhs<'_>,
    t0: f64,
    t_end: f64,
    tol: f64,
    y0: Vec<f64>,
) -> RawRun {
    use ode_solvers::dop_shared::{IntegrationError, OutputType, SolverResult, Stats};
    use ode_solvers::{DVector, Dop853, Dopri5};
    let fallback = y0.clone();
    let y0 = DVector::from_vec(y0);
    let h_max = t_end - t0;
    let finish = |result: Result<Stats, IntegrationError>,
                  results: &SolverResult<f64, DVector<f64>>| {
        let (ts, ys) = results.get();
        let t = ts.last().copied().unwrap_or(t0);
        let y = ys.last().map_or(fallback, |v| v.as_slice().to_vec());
        let counts = result.map(|s| (u64::from(s.accepted_steps), u64::from(s.num_eval)));
        RawRun::new(t, y, counts.map_err(|e| format!("failed: {e}")))
    };
    // The crate's defaults (Dop853: safety 0.9, beta 0, fac_min 0.333, fac_max 6; Dopri5: 0.9,
    // 0.04, 0.2, 10; stiffness test every 1000 steps), the step limit raised, Sparse output.
    let (safety, beta, fac_min, fac_max) = match peer {
        Peer::OdeSolversDop853 => (0.9, 0.0, 0.333, 6.0),
        _ => (0.9, 0.04, 0.2, 10.0),
    };
    macro_rules! solve {
        ($solver:ident) => {{
            let mut s = $solver::from_param(
                rhs,
                t0,
                t_end,
                0.0,
                y0,
                tol,
                tol,
                safety,
                beta,
                fac_min,
                fac_max,
                h_max,
                0.0,
                u32::MAX,
                1000,
                OutputType::Sparse,
            );
            let r = s.integrate();
            finish(r, s.results())
        }};
    }
    match peer {
        Peer::OdeSolversDop853 => solve!(Dop853),
        _ => solve!(Dopri5),
    }
}

/// Keeps the last state only; stops when the budget is spent.
struct LastState<'a> {
    budget: &'a RefCell<Watchdog>,
    t: f64,
    y: Vec<f64>,
}

impl differential_equations::solout::Solout<f64, Vec<f64>> for LastState<'_> {
    fn solout<I>(
        &mut self,
        t_curr: f64,
        _t_prev: f64,
        y_curr: &Vec<f64>,
        _y_prev: &Vec<f64>,
        _interpolator: &mut I,
        _solution: &mut differential_equations::solution::Solution<f64, Vec<f64>>,
    ) -> differential_equations::control::ControlFlag<f64, Vec<f64>>
    where
        I: differential_equations::interpolate::Interpolation<f64, Vec<f64>> + ?Sized,
    {
        use differential_equations::control::ControlFlag;
        self.t = t_curr;
        self.y.clone_from(y_curr);
        if self.budget.borrow_mut().exceeded() {
            ControlFlag::Terminate
        } else {
            ControlFlag::Continue
        }
    }
}

fn diffeq_run(
    rhs: PeerRhs<'_>,
    budget: &RefCell<Watchdog>,
    t0: f64,
    t_end: f64,
    tol: f64,
    y0: Vec<f64>,
) -> RawRun {
    use differential_equations::prelude::ExplicitRungeKutta;
    let mut method = ExplicitRungeKutta::dop853()
        .rtol(tol)
        .atol(tol)
        .max_steps(usize::MAX);
    let mut last = LastState {
        budget,
        t: t0,
        y: y0.clone(),
    };
    let result =
        differential_equations::ode::solve_ode(&mut method, &rhs, t0, t_end, &y0, &mut last);
    let counts = result.map(|sol| (sol.steps.accepted as u64, sol.evals.function as u64));
    RawRun::new(last.t, last.y, counts.map_err(|e| format!("failed: {e:?}")))
}
