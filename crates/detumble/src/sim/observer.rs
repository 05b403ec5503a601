//! The observer seam: what the simulation calls at each record point (every `record_dt`), so
//! that it does not depend on what is recorded ([`super::record::Recorder`] is one observer).

use super::Simulation;

/// Called by [`Simulation::step_recording`] (and so [`Simulation::run`]) at each record point,
/// with the state at the start of the step after its control update (time `sim.t()` \[s\]).
pub trait Observer {
    /// Observes the current state of `sim` (SI units, world frame as [`Simulation`]'s accessors).
    fn observe(&mut self, sim: &Simulation);
}
