//! The stepper's buffers, kept from one run to the next of a sequence of sub-chains (the
//! clusters of a long chain, [`crate::integrate::clusters`]): a run set up on them allocates
//! nothing once they have grown to the largest sub-chain.

use super::rk::SlotPairs;
use super::window::Closing;
use super::{Contact, Stepper};
use crate::integrate::{ContactEvent, EventKind};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Every growable buffer of a [`Stepper`], empty or left as the last run left it.
#[derive(Debug, Default)]
pub(crate) struct Buffers {
    pub(super) initial_x: Vec<f64>,
    pub(super) initial_v: Vec<f64>,
    pub(super) x_ref: Vec<f64>,
    pub(super) t_ref: Vec<f64>,
    pub(super) v: Vec<f64>,
    pub(super) contacts: Vec<Contact>,
    pub(super) act: Vec<usize>,
    pub(super) slot: Vec<u32>,
    pub(super) member: Vec<bool>,
    pub(super) pairs: SlotPairs,
    pub(super) gen: Vec<u64>,
    pub(super) closings: BinaryHeap<Reverse<Closing>>,
    pub(super) y0: Vec<f64>,
    pub(super) ys: Vec<f64>,
    pub(super) y1: Vec<f64>,
    pub(super) k: Vec<f64>,
    pub(super) coeffs: Vec<f64>,
    pub(super) searched: Vec<(usize, EventKind)>,
    pub(super) suspects: Vec<usize>,
    pub(super) end_signs: Vec<f64>,
    pub(super) ruled_out: Vec<bool>,
    pub(super) end_acc: Vec<f64>,
    pub(super) events: Vec<ContactEvent>,
}

/// `v` holding `len` copies of `value` (its buffer reused).
pub(super) fn filled<T: Clone>(mut v: Vec<T>, len: usize, value: T) -> Vec<T> {
    v.clear();
    v.resize(len, value);
    v
}

/// `v` holding a copy of `from` (its buffer reused).
pub(super) fn copied<T: Clone>(mut v: Vec<T>, from: &[T]) -> Vec<T> {
    v.clear();
    v.extend_from_slice(from);
    v
}

/// `v` empty, with room for `capacity` elements (its buffer reused): what a step may push
/// without allocating.
pub(super) fn emptied<T>(mut v: Vec<T>, capacity: usize) -> Vec<T> {
    v.clear();
    v.reserve(capacity);
    v
}

impl Stepper<'_> {
    /// Ends the run and gives its buffers back, for the next run's [`Stepper::new_in`].
    pub(crate) fn into_buffers(self) -> Buffers {
        Buffers {
            initial_x: self.initial.x,
            initial_v: self.initial.v,
            x_ref: self.x_ref,
            t_ref: self.t_ref,
            v: self.v,
            contacts: self.contacts,
            act: self.act,
            slot: self.slot,
            member: self.member,
            pairs: self.pairs,
            gen: self.gen,
            closings: self.closings,
            y0: self.y0,
            ys: self.ys,
            y1: self.y1,
            k: self.k,
            coeffs: self.coeffs,
            searched: self.searched,
            suspects: self.suspects,
            end_signs: self.end_signs,
            ruled_out: self.ruled_out,
            end_acc: self.end_acc,
            events: self.events,
        }
    }
}
