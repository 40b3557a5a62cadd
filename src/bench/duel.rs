//! The speed goals' ratios, timed in interleaved pairs.
//!
//! The ladder times each method's rungs one after the other, so two rows compared by a goal
//! were timed seconds or minutes apart, and this machine's speed drifts by 2-4x over minutes:
//! the same code gave 2.89x and 7.58x against the same peer in two runs. Here the two runs a
//! goal compares (the cheapest of each at the goal's error) are timed again, alternately, one
//! run of ours and one of the peer at a time, and the ratio is the median of the pairs' ratios:
//! a drift slower than one pair cancels in it.

use super::markdown::goal_pairs;
use super::peers::{self, Peer};
use super::precision::{
    cheapest_at, peer_budget, run_canonical, variant_key, RUN_CANONICAL_KEY,
    RUN_CANONICAL_ONE_STEP_KEY,
};
use super::{pick, range, BenchError, BenchOptions, Row};
use crate::integrate::{integrate, State, System};
use crate::numerics::median;
use crate::work_precision::{Variant, CANONICAL_T_END};
use serde::Serialize;
use std::time::Instant;

/// Interleaved pairs per compared point.
pub const PAIRS: usize = 7;
/// The same with `--quick`.
pub const QUICK_PAIRS: usize = 3;

/// Two rows of a goal, timed in interleaved pairs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Duel {
    /// Our method key and setting (as in the rows).
    pub ours: String,
    pub ours_setting: String,
    /// The peer's.
    pub peer: String,
    pub peer_setting: String,
    /// Pairs timed.
    pub pairs: usize,
    /// Median wall times over the pairs (s).
    pub ours_seconds: f64,
    pub peer_seconds: f64,
    /// Median over the pairs of the peer's time over ours.
    pub ratio: f64,
    /// The smallest and the largest of the pairs' ratios: how far one pair strays.
    pub ratio_range: (f64, f64),
}

impl Duel {
    /// Whether this duel compares rows `ours` and `peer`.
    pub fn compares(&self, ours: &Row, peer: &Row) -> bool {
        (self.ours.as_str(), self.ours_setting.as_str()) == (&ours.method, &ours.setting)
            && (self.peer.as_str(), self.peer_setting.as_str()) == (&peer.method, &peer.setting)
    }
}

/// The duels of every goal on the canonical scene's `rows` (`system`, `state`): one per pair of
/// rows that some goal compares.
///
/// # Errors
/// [`BenchError`] when a run cannot be set up (not expected: each ran in the ladder).
pub fn canonical(
    system: &System,
    state: &State,
    rows: &[Row],
    options: &BenchOptions,
) -> Result<Vec<Duel>, BenchError> {
    let mut duels: Vec<Duel> = Vec::new();
    for (goal, (ours_key, _)) in goal_pairs() {
        let (Some(ours), Some(peer)) = (
            cheapest_at(rows, ours_key, goal.level),
            cheapest_at(rows, goal.peer, goal.level),
        ) else {
            continue;
        };
        if duels.iter().any(|d| d.compares(ours, peer)) {
            continue;
        }
        let mut a = runner(system, state, ours)?;
        let mut b = runner(system, state, peer)?;
        let pairs = pick(options.quick, PAIRS, QUICK_PAIRS);
        let (mut ta, mut tb) = (Vec::new(), Vec::new());
        for _ in 0..pairs {
            ta.push(seconds(&mut a));
            tb.push(seconds(&mut b));
        }
        let ratios: Vec<f64> = ta.iter().zip(&tb).map(|(a, b)| b / a).collect();
        let duel = Duel {
            ours: ours.method.clone(),
            ours_setting: ours.setting.clone(),
            peer: peer.method.clone(),
            peer_setting: peer.setting.clone(),
            pairs,
            ours_seconds: median(&ta),
            peer_seconds: median(&tb),
            ratio: median(&ratios),
            ratio_range: range(&ratios),
        };
        eprintln!(
            "  duel {} {} vs {} {}: ratio {:.2}",
            duel.ours, duel.ours_setting, duel.peer, duel.peer_setting, duel.ratio
        );
        duels.push(duel);
    }
    Ok(duels)
}

fn seconds(run: &mut impl FnMut()) -> f64 {
    let start = Instant::now();
    run();
    start.elapsed().as_secs_f64()
}

/// A run of `row` again, as the ladder ran it: our variants, `run canonical` as a user runs
/// it, a peer.
fn runner<'a>(
    system: &'a System,
    state: &'a State,
    row: &Row,
) -> Result<Box<dyn FnMut() + 'a>, BenchError> {
    let p = row.extra.parameter.unwrap_or(f64::NAN);
    if let Some(v) = Variant::ALL
        .into_iter()
        .find(|&v| variant_key(v) == row.method)
    {
        let settings = v.settings(p);
        return Ok(Box::new(move || {
            let _ = integrate(system, state, &settings, &mut ());
        }));
    }
    let clusters = match row.method.as_str() {
        RUN_CANONICAL_KEY => Some(None),
        RUN_CANONICAL_ONE_STEP_KEY => Some(Some(false)),
        _ => None,
    };
    if let Some(clusters) = clusters {
        let user = run_canonical(p, clusters)?;
        return Ok(Box::new(move || {
            let _ = user.run();
        }));
    }
    let peer = Peer::ALL.into_iter().find(|peer| peer.key() == row.method);
    let peer = peer.ok_or_else(|| BenchError::RunFailed {
        what: format!("duel: {}", row.method),
        stop: "no such method",
    })?;
    Ok(Box::new(move || {
        let _ = peers::run(peer, system, state, CANONICAL_T_END, p, peer_budget());
    }))
}
