//! The adaptive DOP853 stepper (interface stub: the implementation is being written).
use super::{Observer, Run, Settings, State, System};

/// The adaptive stepper.
pub struct Stepper<'a> {
    system: &'a System,
    initial: State,
    settings: &'a Settings,
}

impl<'a> Stepper<'a> {
    /// Prepares a run.
    pub fn new(system: &'a System, initial: &State, settings: &'a Settings) -> Self {
        Stepper { system, initial: initial.clone(), settings }
    }
    /// Runs to the end.
    pub fn run(self, _observer: &mut dyn Observer) -> Run {
        let _ = (self.system, self.settings);
        todo!("stepper under construction; initial t = {}", self.initial.t)
    }
}
