//! GSL odeiv2 `rkf45` and `rk8pd` as a bench peer, on the peers' right-hand side
//! ([`derivatives`]). GSL is GPL-3.0 and this crate MIT OR Apache-2.0, so this module exists
//! only with the cargo feature `gsl`: the default build neither compiles it nor links `libgsl`.
//!
//! The few functions of `gsl_odeiv2.h` it needs are declared here (every GSL object opaque but
//! the system struct), so no C compiler, build script or wrapper crate is involved. The loop is
//! GSL's low-level one, one `gsl_odeiv2_evolve_apply` per accepted step, rather than
//! `gsl_odeiv2_driver_apply`, so that the [`Watchdog`] is checked after every step as for the
//! other peers. RHS evaluations are counted in the callback, rejected attempts included: one to
//! start, then 6 per attempt for rkf45 and 13 for rk8pd (the derivative at the end of a step is
//! the first stage of the next). GSL picks no first step; [`GSL_INITIAL_STEP`] is fixed, and
//! without event location the error at a tolerance depends on it (`tests/gsl.rs` gives the
//! scatter measured).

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
pub fn run(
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
