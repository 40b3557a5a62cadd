//! The right-hand side over the integrated grains, and the stage combination.

use super::Mode;
use crate::integrate::dense::NO_SLOT;
use crate::integrate::System;

/// Borrowed view of what the right-hand side needs.
#[derive(Clone, Copy)]
pub(super) struct Ctx<'a> {
    pub sys: &'a System,
    pub act: &'a [usize],
    pub slot: &'a [u32],
    pub x_ref: &'a [f64],
    pub t_ref: &'a [f64],
    pub v: &'a [f64],
    pub mode: Mode,
}

/// `ys = y0 + hs sum_j a_j k_j` over the sparse row `row`.
#[inline]
pub(super) fn combine(
    y0: &[f64],
    hs: f64,
    row: &[(usize, f64)],
    k: &[f64],
    nc: usize,
    ys: &mut [f64],
) {
    ys.copy_from_slice(y0);
    for &(j, a) in row {
        let w = hs * a;
        let kj = &k[j * nc..(j + 1) * nc];
        for (y, kv) in ys.iter_mut().zip(kj) {
            *y += w * kv;
        }
    }
}

/// `dy/ds` in the step's independent variable `s`, over the integrated grains.
///
/// `y = [x.., v.., t]` over the integrated grains (slots); grains in free flight enter through
/// their exact position `x_ref + v (t - t_ref)`. The force law is the one of
/// [`System::contact_force`], except for the contact of a change of variable: in `Gap` mode its
/// force is zero (the overlap is the variable, negative), in `Root` mode it is
/// `c sigma^{2(n-1)}` computed from the variable `sigma = s`. The derivatives are scaled by
/// `w = dt/ds` (1, `1/d'` or `2 sigma / d'`), and `dt/ds = w` is the last component.
pub(super) fn rhs(c: Ctx<'_>, s: f64, y: &[f64], dy: &mut [f64]) {
    let m = c.act.len();
    let t = y[2 * m];
    let n = c.sys.len();
    let special = c.mode.special_contact();
    let force = |j: usize, d: f64| -> f64 {
        if Some(j) == special {
            match c.mode {
                Mode::Root { .. } => c.sys.stiffnesses()[j] * c.sys.pow_sigma(s),
                _ => 0.0,
            }
        } else {
            c.sys.contact_force(j, d)
        }
    };
    let pos = |g: usize| -> f64 {
        let sl = c.slot[g];
        if sl == NO_SLOT {
            c.x_ref[g] + c.v[g] * (t - c.t_ref[g])
        } else {
            y[sl as usize]
        }
    };
    let inv = c.sys.inv_masses();
    let mut carry: Option<(usize, f64)> = None;
    for (sidx, &g) in c.act.iter().enumerate() {
        let xg = y[sidx];
        let left = match (g, carry) {
            (0, _) => 0.0,
            (_, Some((j, f))) if j + 1 == g => f,
            _ => force(g - 1, pos(g - 1) - xg),
        };
        let right = if g + 1 < n {
            let f = force(g, xg - pos(g + 1));
            carry = Some((g, f));
            f
        } else {
            0.0
        };
        dy[sidx] = y[m + sidx];
        dy[m + sidx] = (left - right) * inv[g];
    }
    let rel = |j: usize| y[m + c.slot[j] as usize] - y[m + c.slot[j + 1] as usize];
    let w = match c.mode {
        Mode::Time => 1.0,
        Mode::Gap(j) => 1.0 / rel(j),
        Mode::Root { contact, .. } => 2.0 * s / rel(contact),
    };
    if w != 1.0 {
        for d in dy[..2 * m].iter_mut() {
            *d *= w;
        }
    }
    dy[2 * m] = w;
}
