//! Velocity Verlet (interface stub).
use super::{Observer, Run, Settings, State, System};

/// Runs velocity Verlet.
pub fn run(_system: &System, _initial: &State, _settings: &Settings, _observer: &mut dyn Observer) -> Run {
    todo!("verlet under construction")
}
