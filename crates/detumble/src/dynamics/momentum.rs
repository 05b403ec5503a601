//! Centre of mass, spatial momentum and kinetic energy of the tree.

use super::Data;
use crate::math::{Force, Vec3};
use crate::model::Model;

/// Centre of mass of the whole tree, world frame \[m\]; needs placements from kinematics.
pub fn center_of_mass(model: &Model, data: &Data) -> Vec3 {
    let mut mc = Vec3::zeros();
    for (i, b) in model.bodies().iter().enumerate() {
        mc += data.world_from_body[i].act_point(&b.inertia.com()) * b.inertia.mass;
    }
    let m = model.total_mass();
    if m > 0.0 {
        mc / m
    } else {
        mc
    }
}

/// Spatial momentum of the tree in world coordinates about the world origin:
/// `lin` = linear momentum [kg m/s], `ang` = angular momentum about the origin [kg m^2/s].
/// Needs placements and twists from kinematics (with `v`).
pub fn momentum(model: &Model, data: &Data) -> Force {
    let mut h = Force::ZERO;
    for (i, b) in model.bodies().iter().enumerate() {
        h += data.world_from_body[i].act_force(&b.inertia.mul_motion(&data.v[i]));
    }
    h
}

/// Kinetic energy `v^T M v / 2` \[J\]; needs twists from kinematics (with `v`).
pub fn kinetic_energy(model: &Model, data: &Data) -> f64 {
    model.bodies().iter().enumerate().map(|(i, b)| b.inertia.kinetic_energy(&data.v[i])).sum()
}
