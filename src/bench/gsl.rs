//! GSL odeiv2 (the GNU Scientific Library's ODE solvers, in C) as a bench peer: `rkf45`
//! (Runge-Kutta-Fehlberg 4(5)) and `rk8pd` (Prince-Dormand 8(7)) on the same right-hand side as
//! the other peers ([`derivatives`], full state `y = (x, v)`, no events, no active window).
//!
//! GSL is licensed GPL-3.0 and this crate MIT OR Apache-2.0, so this module exists only with
//! the cargo feature `gsl`, off by default: the default build neither compiles it nor links
//! `libgsl`. Enabling it (`apt-get install libgsl-dev`, then
//! `cargo run --release --features gsl -- bench`) links `-lgsl -lgslcblas` into the binary,
//! which is then covered by the GPL.
//!
//! The C interface is declared here directly (a handful of functions of `gsl_odeiv2.h`, every
//! GSL object opaque except the system struct the caller fills in), so no C compiler, build
//! script or wrapper crate is involved. The integration is GSL's low-level loop: one
//! `gsl_odeiv2_evolve_apply` per accepted step (it retries a rejected step itself), with the
//! standard control `gsl_odeiv2_control_y_new(tol, tol)` (the error of each component held to
//! `tol + tol |y_i|`), up to `t_end` exactly (GSL shortens the last step). Driving the loop
//! from Rust rather than through `gsl_odeiv2_driver_apply` lets the [`Watchdog`] be checked
//! after every accepted step, as for the other peers. Right-hand-side evaluations are counted
//! in the callback, so they include every evaluation GSL makes (rejected attempts too): one to
//! start, then 6 per attempt for rkf45 and 13 for rk8pd (the derivative at the end of a step,
//! which GSL computes, is the first stage of the next).
//!
//! GSL chooses no first step; [`GSL_INITIAL_STEP`] is fixed, not tuned. On the canonical scene
//! the error at a given tolerance depends on it by up to about 7x (first steps 1e-9 to 0.1:
//! rkf45 at 1e-10 gives 6.7e-9 to 4.6e-8) while the work changes by under 5 %: without event
//! location the steps that straddle a contact change fall differently. Read the peers' error
//! columns with that scatter in mind.

use super::peers::{derivatives, RawRun, GSL_INITIAL_STEP};
use crate::budget::Watchdog;
use crate::integrate::System;
use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_void, CStr};

/// A GSL stepper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stepper {
    /// `gsl_odeiv2_step_rkf45`: embedded Runge-Kutta-Fehlberg 4(5).
    Rkf45,
    /// `gsl_odeiv2_step_rk8pd`: embedded Runge-Kutta Prince-Dormand 8(7).
    Rk8pd,
}

/// `gsl_odeiv2_system` of `gsl_odeiv2.h`: the one GSL struct this side fills in.
#[repr(C)]
struct OdeSystem {
    function: Option<unsafe extern "C" fn(f64, *const f64, *mut f64, *mut c_void) -> c_int>,
    jacobian:
        Option<unsafe extern "C" fn(f64, *const f64, *mut f64, *mut f64, *mut c_void) -> c_int>,
    dimension: usize,
    params: *mut c_void,
}

/// An opaque GSL object, only ever behind a pointer.
macro_rules! opaque {
    ($($name:ident),*) => {$(
        #[repr(C)]
        struct $name {
            _private: [u8; 0],
        }
    )*};
}
opaque!(StepType, Step, Control, Evolve);

/// `GSL_SUCCESS`.
const SUCCESS: c_int = 0;

#[link(name = "gsl")]
#[link(name = "gslcblas")]
extern "C" {
    static gsl_odeiv2_step_rkf45: *const StepType;
    static gsl_odeiv2_step_rk8pd: *const StepType;
    fn gsl_odeiv2_step_alloc(step_type: *const StepType, dim: usize) -> *mut Step;
    fn gsl_odeiv2_step_free(step: *mut Step);
    fn gsl_odeiv2_control_y_new(eps_abs: f64, eps_rel: f64) -> *mut Control;
    fn gsl_odeiv2_control_free(control: *mut Control);
    fn gsl_odeiv2_evolve_alloc(dim: usize) -> *mut Evolve;
    fn gsl_odeiv2_evolve_free(evolve: *mut Evolve);
    fn gsl_odeiv2_evolve_apply(
        evolve: *mut Evolve,
        control: *mut Control,
        step: *mut Step,
        system: *const OdeSystem,
        t: *mut f64,
        t1: f64,
        h: *mut f64,
        y: *mut f64,
    ) -> c_int;
    fn gsl_set_error_handler_off() -> *mut c_void;
    fn gsl_strerror(status: c_int) -> *const c_char;
}

/// The step, control and evolve objects of one run, freed together.
struct Workspace {
    step: *mut Step,
    control: *mut Control,
    evolve: *mut Evolve,
}

impl Workspace {
    /// The objects for `stepper` on `dim` components at `tol`; `None` if GSL could not
    /// allocate one of them.
    fn new(stepper: Stepper, dim: usize, tol: f64) -> Option<Workspace> {
        // SAFETY: the stepper statics are initialised by GSL at load time and only read; each
        // allocation is checked for null before use, and freed exactly once in `drop`.
        let w = unsafe {
            let step_type = match stepper {
                Stepper::Rkf45 => gsl_odeiv2_step_rkf45,
                Stepper::Rk8pd => gsl_odeiv2_step_rk8pd,
            };
            Workspace {
                step: gsl_odeiv2_step_alloc(step_type, dim),
                control: gsl_odeiv2_control_y_new(tol, tol),
                evolve: gsl_odeiv2_evolve_alloc(dim),
            }
        };
        let complete = !w.step.is_null() && !w.control.is_null() && !w.evolve.is_null();
        complete.then_some(w)
    }
}

impl Drop for Workspace {
    fn drop(&mut self) {
        // SAFETY: each pointer came from its GSL allocator and is freed once; GSL's free
        // functions accept null (a partly failed allocation).
        unsafe {
            gsl_odeiv2_evolve_free(self.evolve);
            gsl_odeiv2_control_free(self.control);
            gsl_odeiv2_step_free(self.step);
        }
    }
}

/// What the callback needs: the physics and the evaluation count.
struct Callback<'a> {
    system: &'a System,
    evals: u64,
}

/// The right-hand side as GSL calls it; `params` is a [`Callback`].
unsafe extern "C" fn rhs(_t: f64, y: *const f64, dydt: *mut f64, params: *mut c_void) -> c_int {
    // SAFETY: `params` is the `Callback` that `run` keeps alive and does not touch while GSL
    // runs; `y` and `dydt` are distinct arrays of the system's dimension, 2 per grain.
    let callback = unsafe { &mut *params.cast::<Callback<'_>>() };
    let dim = 2 * callback.system.len();
    let (y, dydt) = unsafe {
        (
            std::slice::from_raw_parts(y, dim),
            std::slice::from_raw_parts_mut(dydt, dim),
        )
    };
    derivatives(callback.system, y, dydt);
    callback.evals += 1;
    SUCCESS
}

/// GSL's message for `status`.
fn message(status: c_int) -> String {
    // SAFETY: `gsl_strerror` returns a static, nul-terminated string for any status.
    unsafe { CStr::from_ptr(gsl_strerror(status)) }
        .to_string_lossy()
        .into_owned()
}

/// Integrates `y0` (the full state `(x, v)` of `system`) from `t0` to `t_end` with `stepper` at
/// `epsabs = epsrel = tol`, checking `budget` after every accepted step.
pub(super) fn run(
    stepper: Stepper,
    system: &System,
    budget: &RefCell<Watchdog>,
    t0: f64,
    t_end: f64,
    tol: f64,
    y0: Vec<f64>,
) -> RawRun {
    let mut y = y0;
    // The callback reads and writes 2 components per grain: nothing else may reach GSL.
    if y.len() != 2 * system.len() {
        let (n, grains) = (y.len(), system.len());
        let error = format!("failed: a state of {n} components for {grains} grains");
        return RawRun::new(t0, y, Err(error));
    }
    // GSL's default error handler aborts the process; with it off, errors come back as
    // null objects or status codes and end the run with a message instead.
    // SAFETY: sets a process-wide handler pointer; every caller sets the same value.
    unsafe { gsl_set_error_handler_off() };
    let Some(work) = Workspace::new(stepper, y.len(), tol) else {
        let error = "failed: GSL rejected the tolerance or could not allocate";
        return RawRun::new(t0, y, Err(error.into()));
    };
    let mut raw = RawRun::new(t0, Vec::new(), Ok((0, 0)));
    let mut callback = Callback { system, evals: 0 };
    let ode = OdeSystem {
        function: Some(rhs),
        jacobian: None,
        dimension: y.len(),
        params: std::ptr::from_mut(&mut callback).cast(),
    };
    let mut h = GSL_INITIAL_STEP.min(t_end - t0);
    while raw.t < t_end {
        // SAFETY: the workspace was allocated for `y.len()` components, `ode` and `callback`
        // outlive the call, and `t`, `h`, `y` are valid for writes.
        let status = unsafe {
            gsl_odeiv2_evolve_apply(
                work.evolve,
                work.control,
                work.step,
                &ode,
                &mut raw.t,
                t_end,
                &mut h,
                y.as_mut_ptr(),
            )
        };
        if status != SUCCESS {
            raw.error = Some(format!("failed: {} (t = {})", message(status), raw.t));
            break;
        }
        raw.steps += 1;
        if budget.borrow_mut().exceeded() {
            break;
        }
    }
    drop(work);
    raw.rhs_evals = callback.evals;
    raw.y = y;
    raw
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::State;
    use crate::work_precision::canonical_system;
    use std::time::Duration;

    fn impact_state(system: &System) -> Vec<f64> {
        let s = State::impact(system.len(), 1.0);
        s.x.iter().chain(&s.v).copied().collect()
    }

    #[test]
    fn a_spent_budget_stops_after_the_first_step() {
        let (system, _) = canonical_system().unwrap();
        let budget = RefCell::new(Watchdog::new(Duration::ZERO, u64::MAX));
        let y0 = impact_state(&system);
        let r = run(Stepper::Rk8pd, &system, &budget, 0.0, 100.0, 1e-10, y0);
        assert_eq!(r.steps, 1);
        // One evaluation to start, 13 per attempt (a rejected first attempt adds 13).
        assert!(
            r.rhs_evals >= 14 && (r.rhs_evals - 1) % 13 == 0,
            "{}",
            r.rhs_evals
        );
        assert!(r.t > 0.0 && r.t < 100.0 && r.error.is_none());
        assert!(budget.borrow().stopped.is_some());
    }

    #[test]
    fn each_stepper_reaches_the_end_time_exactly() {
        let (system, _) = canonical_system().unwrap();
        for stepper in [Stepper::Rkf45, Stepper::Rk8pd] {
            let budget = RefCell::new(Watchdog::unlimited());
            let y0 = impact_state(&system);
            let r = run(stepper, &system, &budget, 0.0, 2.0, 1e-8, y0);
            assert_eq!((r.t, r.error.as_deref()), (2.0, None), "{stepper:?}");
            assert!(r.steps > 10 && r.rhs_evals >= 6 * r.steps, "{stepper:?}");
            assert_eq!(r.y.len(), 2 * system.len());
        }
    }

    #[test]
    fn a_state_of_the_wrong_length_is_an_error_before_gsl_sees_it() {
        let (system, _) = canonical_system().unwrap();
        let budget = RefCell::new(Watchdog::unlimited());
        let r = run(
            Stepper::Rk8pd,
            &system,
            &budget,
            0.0,
            1.0,
            1e-8,
            vec![0.0; 3],
        );
        assert_eq!((r.steps, r.rhs_evals, r.t), (0, 0, 0.0));
        assert!(r
            .error
            .is_some_and(|e| e.contains("3 components for 99 grains")));
    }

    #[test]
    fn a_tolerance_gsl_rejects_is_an_error_not_an_abort() {
        let (system, _) = canonical_system().unwrap();
        let budget = RefCell::new(Watchdog::unlimited());
        let y0 = impact_state(&system);
        let r = run(Stepper::Rkf45, &system, &budget, 0.0, 1.0, -1.0, y0);
        assert!(r.error.is_some_and(|e| e.starts_with("failed")));
    }
}
