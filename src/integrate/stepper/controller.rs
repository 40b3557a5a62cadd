//! The step-size controller: how far a step's error norm lets the next step grow or shrink,
//! and the first step of a change of variable.
//!
//! The first step of a change of variable has no step before it in its own variable: its size
//! comes from an error model learned over the steps in that variable ([`SigmaModel`]).
//! Measured and left out: scaling it instead by the ratio the controller ended up accepting
//! for earlier first steps (a running geometric mean per kind) moved the rejections of the
//! steps before a release from the first attempt to the second and added steps (canonical scene
//! at rtol 1e-8: 3082 steps against 2772, 57873 right-hand sides against 52883); the error
//! model took the rejections from 558 to 140 and the right-hand sides from 51592 to 43163, with
//! the time steps resuming after a release (see `Stepper::h_resume`).

/// Safety factor of the step-size controller.
pub(super) const SAFETY: f64 = 0.9;
/// Exponent of the controller: the estimate is of 5th order, so the local error is O(h^6).
pub(super) const CONTROL_EXPONENT: f64 = 1.0 / 6.0;
/// Bounds of one step-size change.
pub(super) const FAC_MIN: f64 = 0.2;
pub(super) const FAC_MAX: f64 = 5.0;

/// The factor by which the step after one of error norm `err` changes.
pub(super) fn factor(err: f64) -> f64 {
    if err == 0.0 {
        FAC_MAX
    } else if err.is_finite() {
        (SAFETY * err.powf(-CONTROL_EXPONENT)).clamp(FAC_MIN, FAC_MAX)
    } else {
        FAC_MIN
    }
}

/// The error of a step in `sigma = sqrt(d)`, learned from the steps taken: the error norm of
/// such a step of size `hs`, from a state where the contact's relative velocity is `dv`, is
/// close to `K (hs^2 / |dv|)^3`, one constant `K` for the whole run (`hs^2 / |dv|` is about the
/// time the step spans from or to `sigma = 0`).
///
/// Measured on the canonical scene: over the steps after onsets and before releases, `ln K`
/// scatters with a standard deviation of 0.4 to 0.6 about one value at each rtol (1e-8 and
/// 1e-12), whether the step starts at `sigma = 0`, ends there or neither, and `K` scales as
/// `1 / rtol`. The first step after an onset (from `sigma = 0`) and the first toward a release
/// have no step of their own before them: the model sizes them to the error norm `SAFETY^6`,
/// where the controller aims the step after a step of error norm 1.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SigmaModel {
    /// Running mean of `ln K` (of the last `SIGMA_MEMORY` steps, once that many were taken).
    log_k: f64,
    /// Steps taken into account, up to `SIGMA_MEMORY`.
    samples: u32,
}

/// How many of the last steps in sigma the model averages over: enough to average out the
/// scatter, few enough to follow a chain whose granules change along it.
const SIGMA_MEMORY: u32 = 16;

impl SigmaModel {
    /// Takes a step in sigma of size `hs` and error norm `err` into account.
    pub fn learn(&mut self, err: f64, hs: f64, dv: f64) {
        let span = hs * hs / dv.abs();
        if !(err.is_finite() && err > 0.0 && span.is_finite() && span > 0.0) {
            return;
        }
        let sample = err.ln() - 3.0 * span.ln();
        self.samples = (self.samples + 1).min(SIGMA_MEMORY);
        self.log_k += (sample - self.log_k) / f64::from(self.samples);
    }

    /// The size of a step in sigma from relative velocity `dv` whose error norm the model puts
    /// at `SAFETY^6`; `None` before any step in sigma.
    pub fn step(&self, dv: f64) -> Option<f64> {
        if self.samples == 0 {
            return None;
        }
        let span = ((6.0 * SAFETY.ln() - self.log_k) / 3.0).exp();
        let hs = (dv.abs() * span).sqrt();
        (hs.is_finite() && hs > 0.0).then_some(hs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps that follow the model exactly teach its constant: the step proposed then has the
    /// error norm `SAFETY^6`, at any relative velocity.
    #[test]
    fn sigma_model_sizes_steps_to_the_controllers_aim() {
        let k = 3.0e4;
        let err_of = |hs: f64, dv: f64| k * (hs * hs / dv.abs()).powi(3);
        let mut model = SigmaModel::default();
        assert_eq!(model.step(0.1), None);
        for (hs, dv) in [(0.01, 0.1), (0.03, -0.5), (0.002, 0.02)] {
            model.learn(err_of(hs, dv), hs, dv);
        }
        model.learn(f64::NAN, 0.01, 0.1);
        model.learn(0.5, 0.0, 0.1);
        for dv in [0.05, -0.7] {
            let hs = model.step(dv).unwrap_or(f64::NAN);
            let aim = SAFETY.powi(6);
            assert!(
                (err_of(hs, dv) / aim - 1.0).abs() < 1e-12,
                "dv {dv}: error norm {} against {aim}",
                err_of(hs, dv)
            );
        }
    }
}
