//! The right-hand side over the integrated grains, and the stage combination.

use super::tab;
use super::Mode;
use crate::integrate::dense::NO_SLOT;
use crate::integrate::System;

/// Borrowed view of what the right-hand side needs.
#[derive(Clone, Copy)]
pub(super) struct Ctx<'a> {
    pub sys: &'a System,
    pub act: &'a [usize],
    pub slot: &'a [u32],
    pub pairs: &'a SlotPairs,
    pub x_ref: &'a [f64],
    pub mode: Mode,
    /// The first dormant contact (contacts from here on are touching at rest, ahead of the
    /// pulse).
    pub front: usize,
}

/// The integrated grains by slot, as the force kernel ([`System::row_accelerations`]) takes
/// them: `c[s]` the stiffness of the contact between slots `s` and `s + 1` where those are
/// neighbours in the chain, zero elsewhere (a contact with a grain outside the integration
/// carries no force, see [`rhs`]), and `inv_m[s]` the inverse mass of slot `s`.
#[derive(Debug, Clone, Default)]
pub(super) struct SlotPairs {
    c: Vec<f64>,
    inv_m: Vec<f64>,
}

impl SlotPairs {
    pub fn with_capacity(n: usize) -> Self {
        SlotPairs {
            c: Vec::with_capacity(n),
            inv_m: Vec::with_capacity(n),
        }
    }

    /// Follows a change of the integrated set `act` at slot `at` (the slot before it changes
    /// too: its neighbour does).
    pub fn update(&mut self, sys: &System, act: &[usize], at: usize) {
        let from = at.saturating_sub(1).min(self.c.len());
        self.c.truncate(from);
        self.inv_m.truncate(from);
        for (s, &g) in act.iter().enumerate().skip(from) {
            let neighbours = act.get(s + 1) == Some(&(g + 1));
            self.c.push(if neighbours {
                sys.stiffnesses()[g]
            } else {
                0.0
            });
            self.inv_m.push(sys.inv_masses()[g]);
        }
    }
}

/// `ys = y0 + hs sum_j a_j k_j` over the sparse row `row` ([`add_terms`]).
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
    add_terms(hs, row, k, nc, ys);
}

/// `ys += hs sum_j a_j k_j` over the sparse row `row` of stages `k` (`nc` components each),
/// each component summed in the row's order; the terms are added four per pass over the
/// contiguous components, which the compiler vectorizes. The stage combinations, the dense
/// output's rows and the error estimate are all such passes.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+avx2", "x86_64+avx2"))]
pub(super) fn add_terms(hs: f64, row: &[(usize, f64)], k: &[f64], nc: usize, ys: &mut [f64]) {
    let stage = |j: usize| &k[j * nc..(j + 1) * nc];
    let mut terms = row.chunks_exact(4);
    for q in terms.by_ref() {
        let (w0, w1, w2, w3) = (hs * q[0].1, hs * q[1].1, hs * q[2].1, hs * q[3].1);
        let (k0, k1, k2, k3) = (stage(q[0].0), stage(q[1].0), stage(q[2].0), stage(q[3].0));
        for ((((y, a), b), c), d) in ys.iter_mut().zip(k0).zip(k1).zip(k2).zip(k3) {
            let mut v = *y;
            v += w0 * a;
            v += w1 * b;
            v += w2 * c;
            v += w3 * d;
            *y = v;
        }
    }
    for &(j, a) in terms.remainder() {
        let w = hs * a;
        for (y, kv) in ys.iter_mut().zip(stage(j)) {
            *y += w * kv;
        }
    }
}

/// Stages `rows` of one attempt of size `hs` from `y0` at `s0`: for each stage `s`,
/// `ys = y0 + hs sum_j a_sj k_j`, then `k_s = dy/ds (ys)`. Returns whether any of them met a
/// force across the first dormant contact (see [`rhs`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn stages(
    c: Ctx<'_>,
    s0: f64,
    hs: f64,
    y0: &[f64],
    ys: &mut [f64],
    k: &mut [f64],
    nc: usize,
    rows: std::ops::Range<usize>,
) -> bool {
    let mut dormant_force = false;
    for s in rows {
        let (done, rest) = k.split_at_mut(s * nc);
        combine(y0, hs, tab::A[s], done, nc, ys);
        dormant_force |= rhs(c, s0 + tab::C[s] * hs, ys, &mut rest[..nc]);
    }
    dormant_force
}

/// `dy/ds` in the step's independent variable `s`, over the integrated grains.
///
/// `y = [x.., v.., t]` over the integrated grains (slots); contacts with grains outside the
/// integration carry no force (see the loop). The force law is the one of
/// [`System::contact_force`], except for the contact of a change of variable: in `Gap` mode its
/// force is zero (the overlap is the variable, negative), in `Root` mode it is
/// `c sigma^{2(n-1)}` computed from the variable `sigma = s`. The derivatives are scaled by
/// `w = dt/ds` (1, `1/d'` or `2 sigma / d'`), and `dt/ds = w` is the last component.
///
/// Returns whether the first dormant contact would carry a non-zero force: the grain ahead, at
/// rest and outside the integration, must then join it, and the attempt is redone.
#[must_use]
pub(super) fn rhs(c: Ctx<'_>, s: f64, y: &[f64], dy: &mut [f64]) -> bool {
    let m = c.act.len();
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
    let (x, v) = y[..2 * m].split_at(m);
    let (dx, a) = dy[..2 * m].split_at_mut(m);
    dx.copy_from_slice(v);
    // The force kernel over every integrated grain at once: a contact with a grain outside the
    // integration carries no force on either side (its stiffness in `pairs` is zero). That
    // grain is in free flight (the contact is open: a closing gap is an event that ends the
    // step) or dormant ahead of the pulse (a non-zero force there wakes it and the attempt is
    // redone). Applied to one side only, round-off overlaps would break the conservation of
    // momentum, visibly so for n < 2, where the force d^{n-1} has an infinite slope at d = 0.
    let patch = special.and_then(|j| {
        let slot = c.slot[j];
        (slot != NO_SLOT && c.slot[j + 1] == slot + 1).then(|| (slot as usize, force(j, 0.0)))
    });
    let pairs = c.pairs;
    c.sys.row_accelerations(
        &pairs.c[..m.saturating_sub(1)],
        &pairs.inv_m[..m],
        x,
        a,
        patch,
    );
    // The ends of runs of integrated grains at or past the front, before a dormant contact.
    let mut dormant_force = false;
    let from = c.act.partition_point(|&g| g < c.front);
    for (s, (&g, &xs)) in c.act.iter().zip(x).enumerate().skip(from) {
        let run_end = c.act.get(s + 1) != Some(&(g + 1));
        if run_end && g + 1 < n {
            dormant_force |= force(g, xs - c.x_ref[g + 1]) != 0.0;
        }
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
    dormant_force
}
