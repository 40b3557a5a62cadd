//! A timing probe for `decochain bench`, which measures the right-hand side against the cost
//! of each active contact force: the stepper's own right-hand side ([`rk::rhs`](super::rk)) and stage
//! combination ([`rk::combine`](super::rk)) at a given state, without taking a step.
//!
//! The probe builds the integrated set exactly as [`Stepper::new`] does from that state (the
//! active window, or with `all_reached` every grain the pulse has reached), gathers `y0 =
//! [x.., v.., t]` over it, and fills the stage derivatives `k` by one genuine DOP853 attempt of
//! size `h`, so that the combinations work on real data. Nothing here is used by the
//! integrator.

use super::rk::{combine, rhs, stage_stride, stages, Ctx, SlotPairs};
use super::{tab, Buffers, Mode, Stepper};
use crate::integrate::{Settings, State, System, Until};

/// The stepper's right-hand side and stage combination at one state (see the module docs).
#[doc(hidden)]
#[derive(Debug, Clone)]
pub struct RhsProbe<'a> {
    sys: &'a System,
    grains: Grains,
    t: f64,
    h: f64,
    y0: Vec<f64>,
    ys: Vec<f64>,
    dy: Vec<f64>,
    k: Vec<f64>,
}

/// The integrated set and the free-flight data the right-hand side reads.
#[derive(Debug, Clone)]
struct Grains {
    act: Vec<usize>,
    slot: Vec<u32>,
    pairs: SlotPairs,
    x_ref: Vec<f64>,
    front: usize,
}

impl Grains {
    /// The right-hand side's view, in time.
    fn ctx<'b>(&'b self, sys: &'b System) -> Ctx<'b> {
        Ctx::new(
            sys,
            &self.act,
            &self.slot,
            &self.pairs,
            &self.x_ref,
            Mode::Time,
            self.front,
        )
    }
}

impl<'a> RhsProbe<'a> {
    /// The probe at `state`; `all_reached` integrates every grain the pulse has reached (the
    /// debug switch `Switches::active_window = false`), otherwise the active window's grains.
    /// `h` is the step size of the attempt that fills the stage derivatives.
    pub fn new(system: &'a System, state: &State, all_reached: bool, h: f64) -> RhsProbe<'a> {
        let mut settings = Settings::dop853(1e-10, Until::Time(state.t + 1.0));
        settings.switches.active_window = !all_reached;
        let mut st = Stepper::new_in(system, state, &settings, Buffers::default());
        st.mode = Mode::Time;
        st.gather();
        let m = st.act.len();
        let ns = stage_stride(2 * m + 1);
        let mut probe = RhsProbe {
            sys: system,
            grains: Grains {
                act: st.act.clone(),
                slot: st.slot.clone(),
                pairs: st.pairs.clone(),
                x_ref: st.x_ref.clone(),
                front: st.front,
            },
            t: st.t,
            h,
            y0: st.y0[..ns].to_vec(),
            ys: vec![0.0; ns],
            dy: vec![0.0; ns],
            k: vec![0.0; (tab::STAGES + 1) * ns],
        };
        probe.fill_stages();
        probe
    }

    /// The stage derivatives of one attempt of size `h`, as `Stepper::attempt` computes them.
    fn fill_stages(&mut self) {
        let ns = self.y0.len();
        let (t, h) = (self.t, self.h);
        let ctx = self.grains.ctx(self.sys);
        // Whether a dormant contact met a force does not matter for timing.
        let _ = rhs(ctx, t, &self.y0, &mut self.k[..ns]);
        let _ = stages(
            ctx,
            t,
            h,
            &self.y0,
            &mut self.ys,
            &mut self.k,
            ns,
            Self::stage_rows(),
        );
    }

    /// The integrated grains, in chain order.
    pub fn grains(&self) -> &[usize] {
        &self.grains.act
    }

    /// Components of the integrated state, `2 m + 1`.
    pub fn components(&self) -> usize {
        2 * self.grains.act.len() + 1
    }

    /// The gathered state `y0 = [x.., v.., t]`.
    pub fn state(&self) -> &[f64] {
        &self.y0[..self.components()]
    }

    /// One right-hand-side evaluation at the gathered state (in time); returns the derivatives.
    #[inline(never)]
    pub fn rhs(&mut self) -> &[f64] {
        let _ = rhs(self.grains.ctx(self.sys), self.t, &self.y0, &mut self.dy);
        &self.dy[..self.components()]
    }

    /// The stage rows of one attempt, `1..=STAGES` (row `STAGES` is the 8th-order solution).
    pub fn stage_rows() -> std::ops::Range<usize> {
        1..tab::STAGES + 1
    }

    /// Right-hand-side evaluations of one attempt, as `Stepper::attempt` does and counts them
    /// (the first stage is evaluated anew in every attempt).
    pub fn rhs_per_attempt() -> usize {
        tab::STAGES + 1
    }

    /// The number of terms of stage row `row`.
    pub fn row_len(row: usize) -> usize {
        tab::A[row].len()
    }

    /// The widest stage row of one attempt (the first of the most terms).
    pub fn widest_row() -> usize {
        Self::stage_rows()
            .max_by_key(|&r| (tab::A[r].len(), std::cmp::Reverse(r)))
            .unwrap_or(1)
    }

    /// One stage combination `ys = y0 + h sum_j a_rj k_j` of row `row`; returns `ys`.
    #[inline(never)]
    pub fn combine(&mut self, row: usize) -> &[f64] {
        let ns = self.y0.len();
        combine(&self.y0, self.h, tab::A[row], &self.k, ns, &mut self.ys);
        &self.ys[..self.components()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Chain;
    use crate::integrate::integrate;

    #[test]
    fn the_probe_reproduces_the_acceleration_and_the_tableau() {
        let chain = Chain::decorated(10, 0.3, 2.5).unwrap();
        let sys = System::of_chain(&chain).unwrap();
        let s0 = State::impact(sys.len(), 1.0);
        let mid = integrate(
            &sys,
            &s0,
            &Settings::dop853(1e-10, Until::Time(3.0)),
            &mut (),
        )
        .unwrap()
        .state;
        let mut p = RhsProbe::new(&sys, &mid, true, 1e-3);
        let m = p.grains().len();
        assert_eq!(p.grains(), (0..m).collect::<Vec<_>>().as_slice());
        assert!(m > 2 && m < sys.len(), "the pulse is mid-chain: m = {m}");
        let dy = p.rhs().to_vec();
        for (s, &g) in p.grains().to_vec().iter().enumerate() {
            assert_eq!(dy[s], mid.v[g]);
            let a = sys.acceleration(&mid.x, g);
            assert!((dy[m + s] - a).abs() <= 1e-14 * a.abs().max(1e-300), "{g}");
        }
        assert_eq!(dy[2 * m], 1.0);
        assert_eq!(RhsProbe::widest_row(), 11);
        assert_eq!(RhsProbe::row_len(11), 9);
        // Row 1: y0 + h a_10 k_0.
        let y0 = p.state().to_vec();
        let ys = p.combine(1).to_vec();
        let a10 = tab::A[1][0].1;
        for i in 0..p.components() {
            assert_eq!(ys[i], y0[i] + 1e-3 * a10 * dy[i]);
        }
    }
}
