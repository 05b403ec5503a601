//! Narrow phase, exact: a sphere against an oriented box (Ericson, Real-Time Collision
//! Detection, §5.1.3 and §5.2.5) and against an oriented circular cylinder (side, caps and rims).
//!
//! The sphere centre is expressed in the solid's frame and clamped to the solid (a box per axis;
//! a cylinder radially and axially); outside, the clamped point is the closest surface point,
//! inside, the nearest face (box), or the nearer of side and cap (cylinder), pushes it out. The
//! signed gap is the distance from the sphere surface to the solid (negative when they overlap).

use crate::math::{Transform, Vec3};
use crate::target::Solid;

/// Geometry of one sphere-box proximity, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Signed gap between the sphere surface and the box \[m\] (negative: penetration).
    pub gap: f64,
    /// Closest point on the box surface, world frame \[m\] (the contact point).
    pub point: Vec3,
    /// Unit normal of the box surface at `point`, pointing from the box to the sphere, world.
    pub normal: Vec3,
}

/// Closest-point query of a sphere (centre `center_world`, radius `radius`) against a box of
/// half-extents `half` with pose `world_from_box`.
pub fn sphere_box(center_world: &Vec3, radius: f64, world_from_box: &Transform, half: &Vec3) -> Proximity {
    box_local(&world_from_box.act_inv_point(center_world), radius, half).to_world(world_from_box)
}

/// [`sphere_box`] in the box's frame: the sphere centre `p` \[m\] and the result in box
/// coordinates.
#[inline]
pub fn box_local(p: &Vec3, radius: f64, half: &Vec3) -> Proximity {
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
        let mut q = *p;
        q[k] = s * half[k];
        let mut n = Vec3::zeros();
        n[k] = s;
        (q, n, -depth[k])
    };
    Proximity { gap: signed - radius, point: q, normal: n_box }
}

impl Proximity {
    /// This proximity, given in a solid's frame, in the frame of `world_from_solid`.
    #[inline]
    pub fn to_world(self, world_from_solid: &Transform) -> Proximity {
        Proximity {
            gap: self.gap,
            point: world_from_solid.act_point(&self.point),
            normal: world_from_solid.rot * self.normal,
        }
    }
}

/// Closest-point query of a sphere (centre `center_world`, radius `radius`) against a circular
/// cylinder of radius `cyl_radius` and half-length `half_length` along its z axis, pose
/// `world_from_cyl`. Outside: the centre clamped radially to `cyl_radius` and axially to
/// `half_length` is the closest point (side, cap or rim). Inside: the nearer of the side (radial
/// depth) and the cap (axial depth); on the axis itself the side is left through +x.
pub fn sphere_cylinder(
    center_world: &Vec3,
    radius: f64,
    world_from_cyl: &Transform,
    cyl_radius: f64,
    half_length: f64,
) -> Proximity {
    cylinder_local(&world_from_cyl.act_inv_point(center_world), radius, cyl_radius, half_length)
        .to_world(world_from_cyl)
}

/// [`sphere_cylinder`] in the cylinder's frame: the sphere centre `p` \[m\] and the result in
/// cylinder coordinates.
#[inline]
pub fn cylinder_local(p: &Vec3, radius: f64, cyl_radius: f64, half_length: f64) -> Proximity {
    let p = *p;
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    // unit radial direction (+x on the axis)
    let (ux, uy) = if rho > 0.0 { (p.x / rho, p.y / rho) } else { (1.0, 0.0) };
    // radially clamped (within the radius the point itself, exactly: a rescaled copy would
    // differ by rounding and an inside point would pass for outside)
    let (qx, qy) = if rho <= cyl_radius { (p.x, p.y) } else { (ux * cyl_radius, uy * cyl_radius) };
    let q = Vec3::new(qx, qy, p.z.clamp(-half_length, half_length));
    let d = p - q;
    let dist = d.norm();
    let (q, n_cyl, signed) = if dist > 0.0 {
        (q, d / dist, dist)
    } else {
        let side = cyl_radius - rho;
        let cap = half_length - p.z.abs();
        if side <= cap {
            (Vec3::new(ux * cyl_radius, uy * cyl_radius, p.z), Vec3::new(ux, uy, 0.0), -side)
        } else {
            let s = if p.z >= 0.0 { 1.0 } else { -1.0 };
            (Vec3::new(p.x, p.y, s * half_length), Vec3::new(0.0, 0.0, s), -cap)
        }
    };
    Proximity { gap: signed - radius, point: q, normal: n_cyl }
}

/// Closest-point query of a sphere against any [`Solid`] with pose `world_from_solid`.
#[inline]
pub fn sphere_solid(center_world: &Vec3, radius: f64, world_from_solid: &Transform, solid: &Solid) -> Proximity {
    solid_local(&world_from_solid.act_inv_point(center_world), radius, solid).to_world(world_from_solid)
}

/// [`sphere_solid`] in the solid's frame: the sphere centre `p` \[m\] and the result in the
/// solid's coordinates.
#[inline]
pub fn solid_local(p: &Vec3, radius: f64, solid: &Solid) -> Proximity {
    match *solid {
        Solid::Box { half } => box_local(p, radius, &half),
        Solid::Cylinder { radius: r, half_length } => cylinder_local(p, radius, r, half_length),
    }
}
