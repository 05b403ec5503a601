//! Collision geometry of the robot beyond the finger tips (the scenario's `[collision]`): finger
//! shafts, arm links, palms, drive wheels and the base, against every target part.
//!
//! Every robot shape is a convex *core* (a segment, a flat disc or a box) swept by a sphere of
//! radius `r`: a capsule (segment), a rounded disc (the palm, the wheel) or a box (`r = 0`, the
//! base). Its signed gap to a convex target solid `S` is `min over the core of sdf_S(p) - r`;
//! `sdf_S` is convex (the signed distance of a convex set), so the minimization is convex:
//!
//! * **segment** (closed form at an end, else bisection): with `d = b - a`, a subgradient `g` of
//!   `sdf_S` (the outward normal of the closest point, [`super::detect::sphere_solid`]) at `b`
//!   with `g.d <= 0` proves the minimum at `b` (`sdf(p) >= sdf(b) + g.(p - b) >= sdf(b)` on the
//!   segment), and `g.d >= 0` at `a` the minimum at `a`; otherwise the derivative's sign is
//!   bisected until the bracket is [`TOLERANCE`] long. `sdf_S` is 1-Lipschitz, so the gap is
//!   then within `TOLERANCE / 2` of the exact one.
//! * **disc** (centre `c`, in-plane axes `u`, `w`, radius `rho`): the minimum over the chord
//!   `c + s u + t w`, `|t| <= sqrt(rho^2 - s^2)` (a segment, above) is convex in `s` (partial
//!   minimization of a convex function over a convex set), found by golden-section search over
//!   `s` to [`TOLERANCE`].
//! * **box**: golden section over `x`, inside it over `y`, the segment along `z` innermost.
//!
//! The contact point is the closest point on the target's surface to the core's minimizer, the
//! normal the target's outward normal there (target to robot), as for the tips. Where the shape
//! penetrates, the gap is minus the depth of the core's deepest point in the target minus `r`:
//! for a shaft, link or rim pressing a target face or edge this is the penetration depth; for a
//! target edge or corner pressing into a flat face of a shape (the base box, a disc's face) it
//! is the depth of the shape's deepest point inside the target, which is smaller than the
//! translational penetration depth (same order), as a separating-axis test would give it.
//!
//! **Broad phase** ([`broad_phase`]): a bounding sphere per shape against a bounding sphere per
//! target part, then the supporting-plane lower bound `sdf(c) - max over the core of
//! g.(p - c) - r` at the shape's bounding-sphere centre `c` (valid for every convex `sdf`), both
//! in the target's frame with one point query ([`sdf_local`]): a pair goes to the narrow phase
//! only if both allow contact.

use super::detect::{sphere_solid, Proximity};
use crate::error::{num, Error, Result};
use crate::math::{Mat3, Transform, Vec3};
use crate::target::Solid;
use serde::{Deserialize, Serialize};

/// Length of the final bracket of every 1-D search \[m\]: the gaps of the narrow phase are exact
/// to half of it (the signed distance is 1-Lipschitz).
pub const TOLERANCE: f64 = 1e-9;

/// Collision geometry (the scenario file's `[collision]` table). Lengths \[m\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionParams {
    /// `true` (default): the shafts, links, palms, wheels and base collide with the target;
    /// `false`: only the tip spheres do (the former model).
    pub enabled: bool,
    /// Radius of each finger shaft's capsule, hinge to tip centre \[m\] (default 0.015; must be
    /// smaller than `robot.hand.tip_radius`, so a tip pressing a face touches before its shaft).
    pub finger_radius: f64,
    /// Radius of each arm link's capsule, joint to joint \[m\] (default 0.05: a 0.1 m boom).
    pub link_radius: f64,
    /// Radius of the palm, a rounded disc normal to the hand axis at the finger hinges \[m\]
    /// (default 0.1, the disc of `robot.hand.palm_inertia`).
    pub palm_radius: f64,
    /// Thickness of the palm disc along the hand axis \[m\] (default 0.05; at most
    /// `2 palm_radius`).
    pub palm_thickness: f64,
    /// Thickness of the drive wheel, a rounded disc of radius `robot.hand.r0` normal to the hand
    /// axis at `x_c` \[m\] (default 0.04; at most `2 r0`).
    pub wheel_thickness: f64,
}

impl Default for CollisionParams {
    fn default() -> Self {
        CollisionParams {
            enabled: true,
            finger_radius: 0.015,
            link_radius: 0.05,
            palm_radius: 0.1,
            palm_thickness: 0.05,
            wheel_thickness: 0.04,
        }
    }
}

impl CollisionParams {
    /// Checks every field (finite and positive; the shaft thinner than the tip of radius
    /// `tip_radius` \[m\]; the discs no thicker than their diameters, the wheel's radius `r0`
    /// \[m\]); the error names `collision.FIELD`.
    pub fn validate(&self, tip_radius: f64, r0: f64) -> Result<()> {
        let bad = |f: &str, reason: String| Error::InvalidParameter { field: format!("collision.{f}"), reason };
        for (f, x) in [
            ("finger_radius", self.finger_radius),
            ("link_radius", self.link_radius),
            ("palm_radius", self.palm_radius),
            ("palm_thickness", self.palm_thickness),
            ("wheel_thickness", self.wheel_thickness),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(bad(f, format!("must be > 0 and finite, got {}", num(x))));
            }
        }
        if self.finger_radius >= tip_radius {
            return Err(bad(
                "finger_radius",
                format!(
                    "must be less than robot.hand.tip_radius = {} m (a tip touches before its shaft), got {} m",
                    num(tip_radius),
                    num(self.finger_radius)
                ),
            ));
        }
        if self.palm_thickness > 2.0 * self.palm_radius {
            return Err(bad(
                "palm_thickness",
                format!(
                    "must be at most 2 palm_radius = {} m, got {} m",
                    num(2.0 * self.palm_radius),
                    num(self.palm_thickness)
                ),
            ));
        }
        if self.wheel_thickness > 2.0 * r0 {
            return Err(bad(
                "wheel_thickness",
                format!("must be at most 2 robot.hand.r0 = {} m, got {} m", num(2.0 * r0), num(self.wheel_thickness)),
            ));
        }
        Ok(())
    }
}

/// What a robot shape is, for messages and the run summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeId {
    /// The base box.
    Base,
    /// Link `link` (1 to 4) of arm `arm` (1 or 2).
    Link {
        /// Arm (1 or 2).
        arm: u8,
        /// Link (1 to 4).
        link: u8,
    },
    /// The palm of arm `arm` (1 or 2).
    Palm {
        /// Arm (1 or 2).
        arm: u8,
    },
    /// The drive wheel of arm `arm` (1 or 2).
    Wheel {
        /// Arm (1 or 2).
        arm: u8,
    },
    /// The shaft of finger `finger` (0 to 2, as the body `armA_fingerF`) of arm `arm` (1 or 2).
    FingerShaft {
        /// Arm (1 or 2).
        arm: u8,
        /// Finger (0 to 2).
        finger: u8,
    },
}

impl ShapeId {
    /// Its name, e.g. `arm1_finger2_shaft`, `arm2_link3`, `arm1_palm`, `arm1_wheel`, `base`.
    pub fn name(&self) -> String {
        match *self {
            ShapeId::Base => "base".into(),
            ShapeId::Link { arm, link } => format!("arm{arm}_link{link}"),
            ShapeId::Palm { arm } => format!("arm{arm}_palm"),
            ShapeId::Wheel { arm } => format!("arm{arm}_wheel"),
            ShapeId::FingerShaft { arm, finger } => format!("arm{arm}_finger{finger}_shaft"),
        }
    }
}

impl Serialize for ShapeId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

/// The convex core of a robot shape, body frame \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Core {
    /// The segment from `a` to `b` (a capsule once swept).
    Segment {
        /// One end, body frame \[m\].
        a: Vec3,
        /// The other end, body frame \[m\].
        b: Vec3,
    },
    /// A flat disc (a rounded disc once swept).
    Disc {
        /// Centre, body frame \[m\].
        center: Vec3,
        /// First in-plane unit axis, body frame.
        u: Vec3,
        /// Second in-plane unit axis (normal to `u`), body frame.
        w: Vec3,
        /// Radius \[m\].
        radius: f64,
    },
    /// A box along the body axes.
    Cuboid {
        /// Centre, body frame \[m\].
        center: Vec3,
        /// Half-extents along body x, y, z \[m\].
        half: Vec3,
    },
}

/// A collision shape fixed on a robot body: a core swept by a sphere of `radius`, with its
/// bounding sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// What it is.
    pub id: ShapeId,
    /// Robot body carrying it.
    pub body: usize,
    /// Its core, body frame.
    pub core: Core,
    /// Sweep radius \[m\] (0 for a box).
    pub radius: f64,
    /// Bounding-sphere centre, body frame \[m\].
    pub bound_center: Vec3,
    /// Bounding-sphere radius \[m\].
    pub bound_radius: f64,
}

impl Shape {
    /// A shape with its bounding sphere (the core's centre; half-length, disc radius or
    /// half-diagonal plus `radius`).
    pub fn new(id: ShapeId, body: usize, core: Core, radius: f64) -> Self {
        let (bound_center, extent) = match core {
            Core::Segment { a, b } => ((a + b) * 0.5, (b - a).norm() * 0.5),
            Core::Disc { center, radius: rho, .. } => (center, rho),
            Core::Cuboid { center, half } => (center, half.norm()),
        };
        Shape { id, body, core, radius, bound_center, bound_radius: extent + radius }
    }

    /// A disc of radius `rho` \[m\] at `center` (body) \[m\] normal to `axis` (body, any length).
    pub fn disc_core(center: Vec3, axis: Vec3, rho: f64) -> Core {
        let n = axis.normalize();
        let helper = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        let u = n.cross(&helper).normalize();
        let w = n.cross(&u);
        Core::Disc { center, u, w, radius: rho }
    }
}

/// A core in world coordinates \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WorldCore {
    /// Segment `a`-`b`, world \[m\].
    Segment {
        /// One end \[m\].
        a: Vec3,
        /// The other end \[m\].
        b: Vec3,
    },
    /// Disc: centre \[m\], in-plane unit axes, radius \[m\], world.
    Disc {
        /// Centre \[m\].
        center: Vec3,
        /// First in-plane unit axis.
        u: Vec3,
        /// Second in-plane unit axis.
        w: Vec3,
        /// Radius \[m\].
        radius: f64,
    },
    /// Box: centre \[m\], axes (columns, world), half-extents \[m\].
    Cuboid {
        /// Centre \[m\].
        center: Vec3,
        /// Its axes as the columns, world.
        axes: Mat3,
        /// Half-extents \[m\].
        half: Vec3,
    },
}

impl Core {
    /// This core placed by `world_from_body`.
    #[inline]
    pub fn to_world(&self, x: &Transform) -> WorldCore {
        match *self {
            Core::Segment { a, b } => WorldCore::Segment { a: x.act_point(&a), b: x.act_point(&b) },
            Core::Disc { center, u, w, radius } => {
                WorldCore::Disc { center: x.act_point(&center), u: x.rot * u, w: x.rot * w, radius }
            }
            Core::Cuboid { center, half } => WorldCore::Cuboid { center: x.act_point(&center), axes: x.rot, half },
        }
    }
}

/// The signed distance of the point `p` (world) to `solid` at `world_from_solid`, with the
/// closest surface point and the outward normal there (a subgradient of the signed distance).
#[inline]
pub fn point_sdf(p: &Vec3, world_from_solid: &Transform, solid: &Solid) -> Proximity {
    sphere_solid(p, 0.0, world_from_solid, solid)
}

/// The minimum of the signed distance of `solid` over the segment `a`-`b` (world): the
/// proximity at the minimizer (gap: the signed distance there, exact to `TOLERANCE / 2`) and
/// the minimizer \[m\].
pub fn segment_min(a: &Vec3, b: &Vec3, x: &Transform, solid: &Solid) -> (Proximity, Vec3) {
    let d = b - a;
    let pb = point_sdf(b, x, solid);
    if pb.normal.dot(&d) <= 0.0 {
        return (pb, *b);
    }
    let pa = point_sdf(a, x, solid);
    if pa.normal.dot(&d) >= 0.0 {
        return (pa, *a);
    }
    let len = d.norm();
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while (hi - lo) * len > TOLERANCE {
        let mid = 0.5 * (lo + hi);
        // a segment so long that adjacent floats in [0, 1] are further apart than the
        // tolerance: the bracket cannot shrink further (and would spin forever)
        if mid <= lo || mid >= hi {
            break;
        }
        let g = point_sdf(&(a + d * mid), x, solid).normal.dot(&d);
        if g > 0.0 {
            hi = mid;
        } else if g < 0.0 {
            lo = mid;
        } else {
            lo = mid;
            hi = mid;
        }
    }
    let p = a + d * (0.5 * (lo + hi));
    (point_sdf(&p, x, solid), p)
}

/// Golden-section minimization of a convex `f` over `[lo, hi]` to a bracket of `TOLERANCE`;
/// returns the final abscissa.
fn golden(mut lo: f64, mut hi: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let mut x1 = hi - INV_PHI * (hi - lo);
    let mut x2 = lo + INV_PHI * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    while hi - lo > TOLERANCE {
        // far from the origin the floats are further apart than the tolerance: stop where the
        // bracket no longer shrinks (else the loop would spin forever)
        if !(x1 > lo && x2 < hi && x1 <= x2) {
            break;
        }
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - INV_PHI * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + INV_PHI * (hi - lo);
            f2 = f(x2);
        }
    }
    0.5 * (lo + hi)
}

/// The minimum of the signed distance of `solid` (pose `x`) over a world core: the proximity at
/// the minimizer (its gap is the signed distance there, not yet minus the sweep radius).
pub fn core_min(core: &WorldCore, x: &Transform, solid: &Solid) -> Proximity {
    match *core {
        WorldCore::Segment { a, b } => segment_min(&a, &b, x, solid).0,
        WorldCore::Disc { center, u, w, radius } => {
            let chord = |s: f64| {
                let h = (radius * radius - s * s).max(0.0).sqrt();
                let m = center + u * s;
                segment_min(&(m - w * h), &(m + w * h), x, solid).0
            };
            let s = golden(-radius, radius, |s| chord(s).gap);
            chord(s)
        }
        WorldCore::Cuboid { center, axes, half } => {
            let (ex, ey, ez) = (axes.column(0).into_owned(), axes.column(1).into_owned(), axes.column(2).into_owned());
            let column = |px: f64, py: f64| {
                let m = center + ex * px + ey * py;
                segment_min(&(m - ez * half.z), &(m + ez * half.z), x, solid).0
            };
            let plane = |px: f64| {
                let py = golden(-half.y, half.y, |py| column(px, py).gap);
                column(px, py)
            };
            let px = golden(-half.x, half.x, |px| plane(px).gap);
            plane(px)
        }
    }
}

/// The exact signed gap of a robot shape's world core swept by `radius` \[m\] against `solid`
/// at `x`: the closest point on the solid's surface, its outward normal, and the gap (to
/// `TOLERANCE / 2`; negative: penetration).
#[inline]
pub fn shape_solid(core: &WorldCore, radius: f64, x: &Transform, solid: &Solid) -> Proximity {
    let p = core_min(core, x, solid);
    Proximity { gap: p.gap - radius, ..p }
}

/// Bounding radius of a target solid about its centre \[m\] (box half-diagonal; cylinder
/// `sqrt(R^2 + H^2)`).
pub fn solid_bound(solid: &Solid) -> f64 {
    match *solid {
        Solid::Box { half } => half.norm(),
        Solid::Cylinder { radius, half_length } => radius.hypot(half_length),
    }
}

/// Signed distance of a point `p` in a solid's own frame \[m\] and a unit subgradient there
/// (the outward normal of the nearest surface point, own frame): the broad phase's cheap point
/// query (no world point), the same regions as [`super::detect::sphere_solid`].
#[inline]
pub fn sdf_local(p: &Vec3, solid: &Solid) -> (f64, Vec3) {
    match *solid {
        Solid::Box { half } => {
            let q = Vec3::new(p.x.clamp(-half.x, half.x), p.y.clamp(-half.y, half.y), p.z.clamp(-half.z, half.z));
            let d = p - q;
            let dist = d.norm();
            if dist > 0.0 {
                return (dist, d / dist);
            }
            let depth = [half.x - p.x.abs(), half.y - p.y.abs(), half.z - p.z.abs()];
            let k = if depth[0] <= depth[1] && depth[0] <= depth[2] {
                0
            } else if depth[1] <= depth[2] {
                1
            } else {
                2
            };
            let mut n = Vec3::zeros();
            n[k] = if p[k] >= 0.0 { 1.0 } else { -1.0 };
            (-depth[k], n)
        }
        Solid::Cylinder { radius, half_length } => {
            let rho = p.x.hypot(p.y);
            let (ux, uy) = if rho > 0.0 { (p.x / rho, p.y / rho) } else { (1.0, 0.0) };
            let (dr, dz) = (rho - radius, p.z.abs() - half_length);
            let sz = if p.z >= 0.0 { 1.0 } else { -1.0 };
            if dr > 0.0 || dz > 0.0 {
                let (a, b) = (dr.max(0.0), dz.max(0.0));
                let dist = a.hypot(b);
                (dist, Vec3::new(ux * a / dist, uy * a / dist, sz * b / dist))
            } else if dr >= dz {
                (dr, Vec3::new(ux, uy, 0.0))
            } else {
                (dz, Vec3::new(0.0, 0.0, sz))
            }
        }
    }
}

impl Shape {
    /// `max over the core of n.(p - c)` for a unit vector `n` in the body frame, `c` the
    /// bounding-sphere centre \[m\].
    #[inline]
    pub fn spread_body(&self, n: &Vec3) -> f64 {
        match self.core {
            Core::Segment { a, b } => 0.5 * n.dot(&(b - a)).abs(),
            Core::Disc { u, w, radius, .. } => radius * n.dot(&u).hypot(n.dot(&w)),
            Core::Cuboid { half, .. } => half.x * n.x.abs() + half.y * n.y.abs() + half.z * n.z.abs(),
        }
    }
}

/// Broad phase of one shape against one target part: `Err(lower bound > 0)` of the gap \[m\]
/// when they cannot touch (the bounding spheres apart, or the supporting-plane bound
/// `sdf(c) - max over the core of g.(p - c) - r` at the shape's bounding-sphere centre `c`
/// positive; valid as `sdf` is convex), else `Ok(lower bound)` \[m\] and the narrow phase
/// decides. `c_target`: `c` in the target body frame \[m\]; `target_rot`, `body_rot`: the
/// target's and the shape's body's world rotations; `part_bound`: the part's [`solid_bound`]
/// \[m\].
#[inline]
pub fn broad_phase(
    shape: &Shape,
    c_target: &Vec3,
    target_rot: &Mat3,
    body_rot: &Mat3,
    part: &crate::target::Part,
    part_bound: f64,
) -> std::result::Result<f64, f64> {
    // the part's frame is the target's, shifted to its centre
    let p = c_target - part.center;
    let apart = p.norm() - shape.bound_radius - part_bound;
    if apart > 0.0 {
        return Err(apart);
    }
    let (sd, n_part) = sdf_local(&p, &part.solid);
    let n_body = body_rot.tr_mul(&(target_rot * n_part));
    let lower = sd - shape.spread_body(&n_body) - shape.radius;
    if lower > 0.0 {
        Err(lower)
    } else {
        Ok(lower)
    }
}

/// What one shape's non-tip contacts amounted to over a run (updated after every plant step,
/// allocation-free).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeTally {
    /// The shape.
    pub id: ShapeId,
    /// Time of the first step that ended with it touching \[s\] (NaN: never).
    pub first: f64,
    /// Plant steps that ended with it touching [-].
    pub steps: u64,
    /// Peak normal force on it \[N\].
    pub peak_normal_force: f64,
    /// Peak penetration depth, `-gap` \[m\].
    pub peak_depth: f64,
    /// Target part of its deepest contact (0: main body, 1..: panels).
    pub target_part: usize,
}

impl ShapeTally {
    /// A tally of no contact for `id`.
    pub fn new(id: ShapeId) -> Self {
        ShapeTally { id, first: f64::NAN, steps: 0, peak_normal_force: 0.0, peak_depth: 0.0, target_part: 0 }
    }

    /// Counts the record `rec` of the step that ended at `t` \[s\], a step of `steps` plant steps.
    #[inline]
    pub fn count(&mut self, rec: &super::ContactRecord, t: f64, steps: u64) {
        if !rec.in_contact {
            return;
        }
        if self.steps == 0 {
            self.first = t;
        }
        self.steps += steps;
        self.peak_normal_force = self.peak_normal_force.max(rec.normal_force);
        if -rec.gap > self.peak_depth {
            self.peak_depth = -rec.gap;
            self.target_part = rec.target_part;
        }
    }
}
