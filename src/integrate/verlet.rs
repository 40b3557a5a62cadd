//! Velocity Verlet with a fixed step: the DEM baseline.
//!
//! `x_{k+1} = x_k + v_k dt + a_k dt^2 / 2`, `v_{k+1} = v_k + (a_k + a_{k+1}) dt / 2`
//! (Swope, Andersen, Berens, Wilson, J. Chem. Phys. 76 (1982) 637). Second order, symplectic;
//! no event location. Grains beyond the last one that moved are exactly at rest and are not
//! updated (they join one step after the grain behind them moves).

use super::dense::{Cover, FreeFlight, Interpolant, Segment, NO_SLOT};
use super::{Counters, Flow, Observer, Run, Settings, State, StopReason};
use super::{System, Until};

/// Runs velocity Verlet with the fixed step `dt` (that of `settings.method`) as `settings` say
/// (both validated by the caller).
pub fn run(
    system: &System,
    initial: &State,
    dt: f64,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Run {
    let n = system.len();
    let t_stop = match settings.until {
        Until::Time(t) => t,
        _ => settings.t_max,
    };
    let (mut x0, mut v0) = (initial.x.clone(), initial.v.clone());
    let mut a0 = vec![0.0; n];
    let (mut x1, mut v1, mut a1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut hi = touched(&x0, &v0).map_or(0, |i| (i + 1).min(n - 1));
    let mut slot: Vec<u32> = (0..n)
        .map(|i| if i <= hi { i as u32 } else { NO_SLOT })
        .collect();
    let rest = vec![0.0; n];
    let grains: Vec<usize> = (0..n).collect();
    accelerations(system, &x0, &mut a0, hi);
    let mut counters = Counters {
        rhs_evals: 1,
        grain_stage_updates: (hi + 1) as u64,
        ..Counters::default()
    };
    let mut t = initial.t;
    let mut was_closed = false;
    let stop = loop {
        if t >= t_stop {
            break StopReason::TimeReached;
        }
        if counters.steps >= settings.max_steps {
            break StopReason::StepBudget;
        }
        if let Some(r) = settings.halt.reached(counters.steps) {
            break r;
        }
        let next = initial.t + (counters.steps + 1) as f64 * dt;
        let h = if next >= t_stop { t_stop - t } else { next - t };
        for i in 0..=hi {
            x1[i] = x0[i] + v0[i] * h + 0.5 * a0[i] * h * h;
        }
        accelerations(system, &x1, &mut a1, hi);
        for i in 0..=hi {
            v1[i] = v0[i] + 0.5 * (a0[i] + a1[i]) * h;
        }
        counters.steps += 1;
        counters.rhs_evals += 1;
        counters.grain_stage_updates += (hi + 1) as u64;
        // Times as multiples of dt from the start: no drift from repeated addition.
        let t1 = if h == t_stop - t {
            t_stop
        } else {
            initial.t + counters.steps as f64 * dt
        };
        let flow = observer.observe(&Segment {
            system,
            t0: t,
            t1,
            time_linear: true,
            interp: Interpolant::Hermite {
                x0: &x0,
                v0: &v0,
                a0: &a0,
                x1: &x1,
                v1: &v1,
                a1: &a1,
            },
            slot: &slot,
            integrated: &grains[..=hi],
            free: FreeFlight {
                x_ref: &rest,
                v: &rest,
                t_ref: &rest,
            },
            events: &[],
            cover: Cover::All,
            interior: true,
        });
        std::mem::swap(&mut x0, &mut x1);
        std::mem::swap(&mut v0, &mut v1);
        std::mem::swap(&mut a0, &mut a1);
        t = t1;
        if hi + 1 < n && (x0[hi] != 0.0 || v0[hi] != 0.0) {
            hi += 1;
            slot[hi] = hi as u32;
            a0[hi] = system.acceleration(&x0, hi);
        }
        if n >= 2 {
            let last = x0[n - 2] - x0[n - 1];
            if last > 0.0 {
                was_closed = true;
            } else if was_closed && settings.until == Until::LastContactOpened {
                break StopReason::LastContactOpened;
            }
        }
        if settings.until == Until::Disintegrated && disintegrated(&x0, &v0) {
            break StopReason::Disintegrated;
        }
        if flow == Flow::Stop {
            break StopReason::ObservableKnown;
        }
    };
    let state = State { t, x: x0, v: v0 };
    Run::reached(system, initial, state, stop, counters)
}

/// The last grain whose position or velocity is not exactly zero.
fn touched(x: &[f64], v: &[f64]) -> Option<usize> {
    (0..x.len()).rev().find(|&i| x[i] != 0.0 || v[i] != 0.0)
}

/// The accelerations of grains `0..=hi` (and of `hi + 1`, from its contact with `hi` alone: a
/// value no step reads, recomputed when that grain joins).
fn accelerations(system: &System, x: &[f64], a: &mut [f64], hi: usize) {
    let end = (hi + 2).min(x.len());
    system.run_accelerations(0, &x[..end], &mut a[..end], None);
}

fn disintegrated(x: &[f64], v: &[f64]) -> bool {
    x.windows(2).all(|w| w[0] <= w[1]) && v.windows(2).all(|w| w[0] <= w[1])
}
