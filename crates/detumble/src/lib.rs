//! # detumble
//!
//! Simulation of contact detumbling of tumbling space debris by a free-floating dual-arm
//! space robot with deformable three-finger end-effectors (sliding-mode and
//! prescribed-performance adaptive sliding-mode control, frictional tip contact).
//!
//! The library is layered like Pinocchio and MuJoCo: an immutable model (the robot tree with
//! exactly coupled coordinates such as the effector's `theta = atan(R0 / x_c)`, the target,
//! the contact parameters), preallocated workspaces ([`dynamics::Data`]) and caller-owned
//! state. Modules are declared in pipeline order and a module only uses modules above it:
//! spatial algebra ([`math`]), models ([`model`]), the dynamics algorithms ([`dynamics`]: RNEA,
//! CRBA, ABA, sparse `L^T D L`, Jacobians, momentum), the target ([`target`]), the robot
//! ([`robot`]), contact ([`contact`]), control ([`control`]), the simulation ([`sim`]: one
//! forward pass in named stages, one file per integrator), the report ([`report`]), the paper's
//! studies ([`paper`]) and sweeps ([`sweep`]). Conventions (frames, ordering, units) are in
//! `docs/conventions.md`.
//!
//! A scenario, a few steps, and the state (`cargo test --doc` runs this):
//!
//! ```
//! use detumble::prelude::*;
//!
//! # fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
//! // the paper's Simulation 2 under PPASMC, 1 s long, the hands closing from t = 0
//! let scenario = Scenario::builtin("sim2_ppasmc", &["duration=1.0", "effector.schedule=[0.0, 0.5]"])?;
//! let mut sim = Simulation::new(scenario)?;
//! while sim.steps() < 1000 {
//!     sim.step()?; // one 1 ms plant step: guards, control, integration
//! }
//! let omega = sim.target_omega_world(); // the target's angular velocity, world [rad/s]
//! println!("t = {:.3} s, |omega| = {:.4} deg/s", sim.t(), omega.norm().to_degrees());
//! // the whole state (robot, target, controllers, contact memory) as a value
//! let state: SimState = sim.state();
//! let mut again = Simulation::new(sim.scenario().clone())?;
//! again.set_state(&state)?;
//! assert_eq!(again.t(), sim.t());
//! assert_eq!(again.q(), sim.q()); // the robot's reduced configuration
//! # Ok(())
//! # }
//! ```
//!
//! The CLI (`detumble`) and the Python package are thin fronts over this crate.

pub mod error;
pub mod files;
pub mod npz;
pub mod math;
pub mod model;
pub mod configuration;
pub mod states;
pub mod dynamics;
pub mod target;
pub mod robot;
pub mod contact;
pub mod control;
pub mod sim;
pub mod report;
pub mod paper;
pub mod sweep;
pub mod prelude;

pub use error::{Error, Result};
pub use model::{Model, ModelBuilder};
/// Re-export of the linear-algebra crate used in the public API.
pub use nalgebra;
