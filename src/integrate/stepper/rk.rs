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
    /// The first slot whose grain is at or past the first dormant contact (contacts from
    /// there on are touching at rest, ahead of the pulse): the same for every stage of an
    /// attempt, so found once.
    past_front: usize,
}

impl<'a> Ctx<'a> {
    /// The view of the integrated set `act` (by `slot`, with its force kernel's `pairs`) in
    /// the variable of `mode`, with the pulse front at `front`.
    pub fn new(
        sys: &'a System,
        act: &'a [usize],
        slot: &'a [u32],
        pairs: &'a SlotPairs,
        x_ref: &'a [f64],
        mode: Mode,
        front: usize,
    ) -> Self {
        Ctx {
            sys,
            act,
            slot,
            pairs,
            x_ref,
            mode,
            past_front: act.partition_point(|&g| g < front),
        }
    }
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
    /// Empty, with room for `n` slots (the buffers reused).
    pub fn emptied(self, n: usize) -> Self {
        SlotPairs {
            c: super::buffers::emptied(self.c, n),
            inv_m: super::buffers::emptied(self.inv_m, n),
        }
    }

    /// The stiffnesses between the first `m` slots (`m - 1` of them).
    pub fn contacts(&self, m: usize) -> &[f64] {
        &self.c[..m.saturating_sub(1)]
    }

    /// The inverse masses of the first `m` slots.
    pub fn inverse_masses(&self, m: usize) -> &[f64] {
        &self.inv_m[..m]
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

/// `ys = y0 + hs sum_j a_j k_j` over the sparse row `row` ([`row_sum`]).
#[inline]
pub(super) fn combine(
    y0: &[f64],
    hs: f64,
    row: &[(usize, f64)],
    k: &[f64],
    stride: usize,
    ys: &mut [f64],
) {
    row_sum(Some(y0), hs, row, k, stride, ys);
}

/// The distance between consecutive stages in the stage workspace for `nc` components: `nc`
/// rounded up to whole blocks of [`LANES`], so that [`row_sum`] over a stage has no scalar
/// tail (the padding lanes carry values nobody reads).
pub(super) fn stage_stride(nc: usize) -> usize {
    nc.next_multiple_of(LANES)
}

/// Doubles per block of [`row_sum`]: one AVX2 register (two blocks fill an AVX-512 one); small,
/// so that the stage workspace of a cluster of a few grains is padded by at most three
/// components.
const LANES: usize = 4;

/// Blocks of [`LANES`] that [`row_sum`] sums at once: independent chains of additions that
/// keep the adder busy while each waits for its previous sum.
const GROUP: usize = 8;

/// `G` blocks of [`row_sum`] from component `c` on: `out = base + sum_t (hs a_t) k_t[..]`, stage
/// `j` of the row at `j * stride` in `k`. Each term's weight and offset are formed where the
/// term is added: a small cluster's pass is one call of this, and filling arrays of them first
/// cost it more than its sums (3% of a wake's run).
#[inline(always)]
fn blocks<const G: usize>(
    base: Option<&[f64]>,
    hs: f64,
    row: &[(usize, f64)],
    k: &[f64],
    stride: usize,
    c: usize,
    out: &mut [f64],
) {
    let span = c..c + G * LANES;
    let mut acc = [[0.0; LANES]; G];
    if let Some(b) = base {
        for (g, a) in acc.iter_mut().enumerate() {
            a.copy_from_slice(&b[c + g * LANES..c + (g + 1) * LANES]);
        }
    }
    for &(j, a) in row {
        let (wt, at) = (hs * a, j * stride);
        let kb = &k[at + span.start..at + span.end];
        for (g, acc) in acc.iter_mut().enumerate() {
            for l in 0..LANES {
                acc[l] += wt * kb[g * LANES + l];
            }
        }
    }
    for (o, a) in out[span].chunks_exact_mut(LANES).zip(&acc) {
        o.copy_from_slice(a);
    }
}

/// `out = base + hs sum_j a_j k_j` over the sparse row `row` of stages `k` (stage `j` starts at
/// `j * stride`; `out.len()` components each), `base` zero where it is `None`. Each component
/// is summed in the row's order, `((base + w_0 k_0) + w_1 k_1) + ...` with `w_j = hs a_j`, so
/// that the values do not depend on how the pass is cut. The pass runs over blocks of
/// [`LANES`] contiguous components, all terms of the row added to blocks held in registers,
/// [`GROUP`] blocks at a time ([`blocks`]). The stage combinations, the dense output's rows
/// and the error estimate are all such passes.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+avx2", "x86_64+avx2"))]
pub(super) fn row_sum(
    base: Option<&[f64]>,
    hs: f64,
    row: &[(usize, f64)],
    k: &[f64],
    stride: usize,
    out: &mut [f64],
) {
    let len = out.len();
    let whole = len / LANES * LANES;
    let mut c = 0;
    while c + GROUP * LANES <= whole {
        blocks::<GROUP>(base, hs, row, k, stride, c, out);
        c += GROUP * LANES;
    }
    // The blocks left over, all in one pass as well.
    match (whole - c) / LANES {
        7 => blocks::<7>(base, hs, row, k, stride, c, out),
        6 => blocks::<6>(base, hs, row, k, stride, c, out),
        5 => blocks::<5>(base, hs, row, k, stride, c, out),
        4 => blocks::<4>(base, hs, row, k, stride, c, out),
        3 => blocks::<3>(base, hs, row, k, stride, c, out),
        2 => blocks::<2>(base, hs, row, k, stride, c, out),
        1 => blocks::<1>(base, hs, row, k, stride, c, out),
        _ => {}
    }
    for i in whole..len {
        let mut v = base.map_or(0.0, |b| b[i]);
        for &(j, a) in row {
            v += hs * a * k[j * stride + i];
        }
        out[i] = v;
    }
}

/// Stages `rows` of one attempt of size `hs` from `y0` at `s0`: for each stage `s`,
/// `ys = y0 + hs sum_j a_sj k_j`, then `k_s = dy/ds (ys)`; stage `s` starts at `s * stride` in
/// `k`, and `y0`, `ys` span `stride` components (those past the state's are padding). Returns
/// whether any of them met a force across the first dormant contact (see [`rhs`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn stages(
    c: Ctx<'_>,
    s0: f64,
    hs: f64,
    y0: &[f64],
    ys: &mut [f64],
    k: &mut [f64],
    stride: usize,
    rows: std::ops::Range<usize>,
) -> bool {
    let mut dormant_force = false;
    for s in rows {
        let (done, rest) = k.split_at_mut(s * stride);
        combine(y0, hs, tab::A[s], done, stride, ys);
        dormant_force |= rhs(c, s0 + tab::C[s] * hs, ys, &mut rest[..stride]);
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
    let rel = |j: usize| y[m + c.slot[j] as usize] - y[m + c.slot[j + 1] as usize];
    let w = match c.mode {
        Mode::Time => 1.0,
        Mode::Gap(j) => 1.0 / rel(j),
        Mode::Root { contact, .. } => 2.0 * s / rel(contact),
    };
    let (x, v) = y[..2 * m].split_at(m);
    let (dx, a) = dy[..2 * m].split_at_mut(m);
    // `v w` also where w = 1 (exactly `v` then): a loop of products, not a call of memcpy,
    // which costs more than the copy for the few grains of a small cluster.
    for (d, &vs) in dx.iter_mut().zip(v) {
        *d = vs * w;
    }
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
    c.sys
        .row_accelerations(pairs.contacts(m), pairs.inverse_masses(m), x, a, patch);
    // The ends of runs of integrated grains at or past the front, before a dormant contact.
    let mut dormant_force = false;
    let front = c.past_front;
    for (k, (&g, &xs)) in c.act[front..].iter().zip(&x[front..]).enumerate() {
        let run_end = c.act.get(front + k + 1) != Some(&(g + 1));
        if run_end && g + 1 < n {
            dormant_force |= force(g, xs - c.x_ref[g + 1]) != 0.0;
        }
    }
    if w != 1.0 {
        for d in dy[m..2 * m].iter_mut() {
            *d *= w;
        }
    }
    dy[2 * m] = w;
    dormant_force
}
