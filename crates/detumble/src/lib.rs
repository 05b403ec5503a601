//! # detumble
//!
//! Simulation of contact detumbling of tumbling space debris by a free-floating dual-arm
//! space robot with deformable three-finger end-effectors.
//!
//! This crate is the library: spatial algebra, multibody models (with exactly coupled
//! coordinates such as the effector's `theta = atan(R0 / x_c)`), and the dynamics algorithms
//! (RNEA, CRBA, ABA, sparse `L^T D L` forward dynamics, Jacobians, momentum), all with a
//! preallocated [`dynamics::Data`] workspace and caller-owned state.
//!
//! Modules are declared in pipeline order; a module only uses modules above it.
//! Conventions (frames, ordering, units) are in `docs/conventions.md`.

pub mod error;
pub mod files;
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

pub use error::{Error, Result};
pub use model::{Model, ModelBuilder};
/// Re-export of the linear-algebra crate used in the public API.
pub use nalgebra;
