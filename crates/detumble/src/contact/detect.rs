//! Narrow phase: a sphere against an oriented box, exact (Ericson, Real-Time Collision
//! Detection, §5.1.3 and §5.2.5).
//!
//! The sphere centre is expressed in the box frame and clamped to the box; outside the box the
//! clamped point is the closest surface point, inside it the nearest face is used. The signed
//! gap is the distance from the sphere surface to the box (negative when they overlap).

use crate::math::{Transform, Vec3};

/// Geometry of one sphere-box proximity, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Signed gap between the sphere surface and the box [m] (negative: penetration).
    pub gap: f64,
    /// Closest point on the box surface, world frame [m] (the contact point).
    pub point: Vec3,
    /// Unit normal of the box surface at `point`, pointing from the box to the sphere, world.
    pub normal: Vec3,
}

/// Closest-point query of a sphere (centre `center_world`, radius `radius`) against a box of
/// half-extents `half` with pose `world_from_box`.
pub fn sphere_box(center_world: &Vec3, radius: f64, world_from_box: &Transform, half: &Vec3) -> Proximity {
    let p = world_from_box.act_inv_point(center_world);
    let q = Vec3::new(p.x.clamp(-half.x, half.x), p.y.clamp(-half.y, half.y), p.z.clamp(-half.z, half.z));
    let d = p - q;
    let dist = d.norm();
    let (q, n_box, signed) = if dist > 0.0 {
        // outside: the clamped point is the closest surface point
        (q, d / dist, dist)
    } else {
        // inside (or on the surface): push out through the nearest face
        let depth = [half.x - p.x.abs(), half.y - p.y.abs(), half.z - p.z.abs()];
        let k = if depth[0] <= depth[1] && depth[0] <= depth[2] {
            0
        } else if depth[1] <= depth[2] {
            1
        } else {
            2
        };
        let s = if p[k] >= 0.0 { 1.0 } else { -1.0 };
        let mut q = p;
        q[k] = s * half[k];
        let mut n = Vec3::zeros();
        n[k] = s;
        (q, n, -depth[k])
    };
    Proximity { gap: signed - radius, point: world_from_box.act_point(&q), normal: world_from_box.rot * n_box }
}
