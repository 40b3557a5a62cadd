//! An exact or row-sum effective run, stopped when the pulse reaches a given large granule.
//!
//! The scene's own recorder observes (peaks and arrival times by the project's definitions,
//! DESIGN.md section 3); an observer around it ends the run at the end of the first step after
//! which the target large granule moves faster than the one before it, above the arrival guard:
//! the step in which the target's `arrival_time` falls. The peaks of the granules the pulse has
//! passed are then complete.

use super::BeyondError;
use crate::chain::Kind;
use crate::integrate::{integrate, Flow, Observer, Run, Segment};
use crate::observe::{Granule, Recorder, ARRIVAL_GUARD};
use crate::scene::{Scene, SceneError};

/// The scene's recorder, and the stop at the target's arrival.
struct UntilArrival<'a> {
    recorder: &'a mut Recorder,
    /// Chain indices of the large granule before the target and of the target.
    previous: usize,
    target: usize,
}

impl Observer for UntilArrival<'_> {
    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        // The recorder's own stop (none here: the scene observes peaks) is not needed.
        let _ = self.recorder.observe(segment);
        let arrived = segment.covers(self.target)
            && segment.covers(self.previous)
            && segment.velocity(self.target, 1.0) > segment.velocity(self.previous, 1.0)
            && segment.velocity(self.target, 1.0) > ARRIVAL_GUARD;
        if arrived {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
    fn reads_interior(&mut self, segment: &Segment<'_>) -> bool {
        self.recorder.reads_interior(segment)
    }
    fn coupled_from(&self) -> usize {
        self.recorder.coupled_from().min(self.previous)
    }
}

/// The run of `scene` to the pulse's arrival at large granule `target` (counted from 1), and
/// what its recorder saw.
///
/// # Errors
/// [`BeyondError::Target`] for a target outside the chain, [`BeyondError::NotArrived`] when
/// the run ends otherwise (a failure, or the pulse leaving the chain first).
pub fn run_to_arrival(scene: &Scene, target: usize) -> Result<(Run, Vec<Granule>), BeyondError> {
    let large: Vec<usize> = (0..scene.kinds().len())
        .filter(|&i| scene.kinds()[i] == Kind::Large)
        .collect();
    if !(2..=large.len()).contains(&target) {
        return Err(BeyondError::Target {
            target,
            large: large.len(),
        });
    }
    let mut recorder =
        Recorder::new(scene.kinds(), scene.observe_spec()).map_err(SceneError::from)?;
    recorder.bound_rises(scene.system(), scene.initial());
    let run = {
        let mut until = UntilArrival {
            recorder: &mut recorder,
            previous: large[target - 2],
            target: large[target - 1],
        };
        integrate(scene.system(), scene.initial(), &scene.settings, &mut until)
            .map_err(SceneError::from)?
    };
    if run.stop != crate::integrate::StopReason::ObservableKnown {
        return Err(BeyondError::NotArrived {
            what: format!(
                "{}{}",
                scene.name,
                if scene.effective.is_some() {
                    " (effective)"
                } else {
                    ""
                }
            ),
            stop: run.stop.name(),
            t: run.state.t,
            target,
        });
    }
    let granules = recorder.granules(&run.state);
    Ok((run, granules))
}
