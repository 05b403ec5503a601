//! The items most programs need, for `use detumble::prelude::*;`: scenarios, the simulation
//! and its state, runs, their records and metrics, sweeps, the multibody model and errors.

pub use crate::control::{ControlLaw, ControllerKind, JointController};
pub use crate::dynamics::Data;
pub use crate::error::{Error, Result};
pub use crate::model::{Model, ModelBuilder};
pub use crate::sim::metrics::{summarize, Summary};
pub use crate::sim::output::{run_to_folder, RunReport};
pub use crate::sim::parse::parse_scenario;
pub use crate::sim::record::Recorder;
pub use crate::sim::{IntegratorKind, Observer, Scenario, SimError, SimState, Simulation, StopReason};
pub use crate::sweep::{Sweep, SweepSpec};
pub use crate::target::{TargetParams, TargetShape};
