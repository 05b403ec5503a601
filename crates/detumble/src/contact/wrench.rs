//! Contact forces to spatial wrenches: equal and opposite, applied at one point.

use crate::math::{Force, Vec3};

/// The pair of world-frame wrenches (about the world origin) of a force `f` applied to body A
/// at world point `p`, and `-f` applied to body B at the same point: they sum to zero about
/// every point (Newton's third law, moments included).
#[inline]
pub fn action_reaction(p: &Vec3, f: &Vec3) -> (Force, Force) {
    let on_a = Force::from_point_force(p, f);
    (on_a, -on_a)
}
