//! The tumbling target: a free rigid body, a box (the paper's, Sec. 2.1, Table 4) or a circular
//! cylinder (a spent rocket body), optionally with box-shaped appendages (solar panels),
//! torque-free unless the contact pushes it; and the contact patch each hand presses on.
//!
//! The target is its own one-body [`Model`] with a free joint, so the same kinematics and ABA
//! serve it; its body frame is at the centre of the main body, axes along a box's edges or, for a
//! cylinder, `z` along its axis. The contact geometry is a list of [`Part`]s (main body first,
//! then the panels) that `contact::detect` queries; the patch of arm `a` and its first two time
//! derivatives come from [`Target::patch`] (see `docs/contact.md`, "Contact patches").

use crate::error::{Error, Result};
use crate::math::so3::quat_to_matrix;
use crate::math::{Mat3, SpatialInertia, Transform, Vec3};
use crate::model::{Joint, Model, ModelBuilder};
use serde::{Deserialize, Serialize};

/// A box-shaped appendage rigidly attached to the target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Panel {
    /// Mass \[kg\].
    pub mass: f64,
    /// Edge lengths along the target body axes \[m\].
    pub size: [f64; 3],
    /// Centre of the panel in the target body frame \[m\].
    pub center: [f64; 3],
}

/// Shape of the target's main body (the scenario's `target.shape`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TargetShape {
    /// A box with edges `size` along body x, y, z \[m\] (default; with `panels`: box with panels).
    #[default]
    Box,
    /// A solid circular cylinder along body z: diameter `size[0] = size[1]`, length `size[2]` \[m\].
    Cylinder,
}

/// The named contact face or patch of arm 1 (the scenario's `target.contact_face`); arm 2
/// presses the opposite one (`"-y"` for `"+y"`, the opposite side for `"side"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ContactFace {
    /// The box face of outward normal +x, centre `(size[0]/2, 0, 0)` body.
    #[serde(rename = "+x")]
    PlusX,
    /// The box face of outward normal -x.
    #[serde(rename = "-x")]
    MinusX,
    /// The box face of outward normal +y (default: the paper's contact face).
    #[default]
    #[serde(rename = "+y")]
    PlusY,
    /// The box face of outward normal -y.
    #[serde(rename = "-y")]
    MinusY,
    /// The box face, or cylinder cap, of outward normal +z.
    #[serde(rename = "+z")]
    PlusZ,
    /// The box face, or cylinder cap, of outward normal -z.
    #[serde(rename = "-z")]
    MinusZ,
    /// A cylinder's curved side: the side point facing the hand, `n = normalize(d - (d.a) a)`
    /// with `a` the axis (world) and `d` the arm's approach direction (body +y at t = 0 for
    /// arm 1, -y for arm 2, fixed in world), so the patch follows the axis' coning, not the spin.
    #[serde(rename = "side")]
    Side,
}

impl ContactFace {
    /// The name written in a scenario (`"+y"`, `"side"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ContactFace::PlusX => "+x",
            ContactFace::MinusX => "-x",
            ContactFace::PlusY => "+y",
            ContactFace::MinusY => "-y",
            ContactFace::PlusZ => "+z",
            ContactFace::MinusZ => "-z",
            ContactFace::Side => "side",
        }
    }

    /// The flat face's body axis (0, 1, 2) and outward sign (+1, -1); `None` for the side.
    pub fn axis_sign(self) -> Option<(usize, f64)> {
        match self {
            ContactFace::PlusX => Some((0, 1.0)),
            ContactFace::MinusX => Some((0, -1.0)),
            ContactFace::PlusY => Some((1, 1.0)),
            ContactFace::MinusY => Some((1, -1.0)),
            ContactFace::PlusZ => Some((2, 1.0)),
            ContactFace::MinusZ => Some((2, -1.0)),
            ContactFace::Side => None,
        }
    }
}

/// Target parameters (the scenario file's `[target]` table). Degrees only here, at the edge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetParams {
    /// Shape of the main body (default `"box"`).
    pub shape: TargetShape,
    /// Mass of the main body \[kg\] (paper Table 4: 500).
    pub mass: f64,
    /// Box: edge lengths along body x, y, z \[m\] (paper: 1 x 1 x 1); cylinder: its bounding box,
    /// diameter, diameter, length \[m\].
    pub size: [f64; 3],
    /// Principal moments of the main body about its centre [kg m^2]; `None`: a solid
    /// homogeneous box, `m (b^2 + c^2) / 12` etc., or cylinder, `m (3 r^2 + L^2) / 12` (x, y)
    /// and `m r^2 / 2` (z).
    pub inertia: Option<[f64; 3]>,
    /// The contact face of arm 1 (default `"+y"`; arm 2 presses the opposite one): `"+x"`,
    /// `"-x"`, `"+y"`, `"-y"`, `"+z"`, `"-z"` for a box, `"side"`, `"+z"`, `"-z"` (caps) for a
    /// cylinder.
    pub contact_face: ContactFace,
    /// Initial position of the body origin (main box centre), world frame \[m\] (paper: [6, 0, 0]).
    pub position: [f64; 3],
    /// Initial attitude as roll, pitch, yaw (URDF convention) \[deg\].
    pub attitude_rpy_deg: [f64; 3],
    /// Initial velocity of the body origin, world frame [m/s].
    pub velocity: [f64; 3],
    /// Initial angular velocity, body frame [deg/s] (paper: [1, 20, -1]; equal to the world
    /// frame at t = 0 for the identity attitude).
    pub omega_deg: [f64; 3],
    /// Appendages (default none).
    pub panels: Vec<Panel>,
}

impl Default for TargetParams {
    fn default() -> Self {
        TargetParams {
            shape: TargetShape::Box,
            contact_face: ContactFace::PlusY,
            mass: 500.0,
            size: [1.0, 1.0, 1.0],
            inertia: None,
            position: [6.0, 0.0, 0.0],
            attitude_rpy_deg: [0.0; 3],
            velocity: [0.0; 3],
            omega_deg: [1.0, 20.0, -1.0],
            panels: Vec::new(),
        }
    }
}

/// Solid box inertia about its centre: `m/12 (b^2 + c^2, a^2 + c^2, a^2 + b^2)` [kg m^2].
pub fn box_inertia(mass: f64, size: &[f64; 3]) -> [f64; 3] {
    let [a, b, c] = *size;
    [mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0, mass * (a * a + b * b) / 12.0]
}

/// Solid circular cylinder inertia about its centre, axis along z: `m (3 r^2 + L^2) / 12`
/// (x, y) and `m r^2 / 2` (z) [kg m^2], for radius `r` \[m\] and length `L` \[m\].
pub fn cylinder_inertia(mass: f64, radius: f64, length: f64) -> [f64; 3] {
    let t = mass * (3.0 * radius * radius + length * length) / 12.0;
    [t, t, 0.5 * mass * radius * radius]
}

/// A convex solid in its own frame (centred at its origin, axes along the target body axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// A box of half-extents `half` \[m\].
    Box {
        /// Half-extents along x, y, z \[m\].
        half: Vec3,
    },
    /// A circular cylinder along z.
    Cylinder {
        /// Radius \[m\].
        radius: f64,
        /// Half of its length \[m\].
        half_length: f64,
    },
}

/// A solid fixed on the target body: the main body or a panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    /// Centre of the solid in the target body frame \[m\].
    pub center: Vec3,
    /// Its shape.
    pub solid: Solid,
}

impl Part {
    /// A box part of half-extents `half` \[m\] centred at `center` (body frame) \[m\].
    pub fn cuboid(center: Vec3, half: Vec3) -> Self {
        Part { center, solid: Solid::Box { half } }
    }
}

/// A contact patch, world frame: the point and outward unit normal a hand presses on, with
/// their first two time derivatives (the target's own accelerations neglected: constant
/// twist).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    /// Patch point \[m\].
    pub point: Vec3,
    /// Its velocity [m/s].
    pub velocity: Vec3,
    /// Its acceleration [m/s^2].
    pub acceleration: Vec3,
    /// Outward unit normal.
    pub normal: Vec3,
    /// Its rate [1/s].
    pub normal_rate: Vec3,
    /// Its second derivative [1/s^2].
    pub normal_acc: Vec3,
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { field: field.into(), reason: reason.into() }
}

/// The validated target: its one-body model, geometry and initial state.
#[derive(Clone, Debug)]
pub struct Target {
    /// One-body model with a free joint (`nq = 7`, `nv = 6`).
    pub model: Model,
    /// Shape of the main body, centred at the body origin.
    pub shape: Solid,
    /// Half-extents of the main body's bounding box \[m\] (a box's own; for a cylinder
    /// `(r, r, L/2)`), centred at the body origin.
    pub half_size: Vec3,
    /// Arm 1's contact face (arm 2 presses the opposite one).
    pub contact_face: ContactFace,
    /// Arm 1's approach direction for a `"side"` patch: body +y at t = 0, world (unit).
    pub side_direction: Vec3,
    /// Panels: (centre in body frame \[m\], half-extents \[m\]).
    pub panel_boxes: Vec<(Vec3, Vec3)>,
    /// Initial configuration `[x y z qw qx qy qz]`.
    pub q0: [f64; 7],
    /// Initial velocity `[omega_body; v_body]` [rad/s, m/s].
    pub v0: [f64; 6],
    /// The model's Newton-Euler constants (body frame), for its forward dynamics without ABA.
    pub free_body: Option<crate::dynamics::FreeBody>,
}

impl TargetParams {
    /// Validates the parameters (naming the field at fault) and builds the target.
    pub fn build(&self) -> Result<Target> {
        let finite3 = |name: &str, v: &[f64; 3]| -> Result<()> {
            match v.iter().position(|x| !x.is_finite()) {
                Some(k) => Err(invalid(format!("{name}[{k}]"), "must be finite")),
                None => Ok(()),
            }
        };
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(invalid("target.mass", format!("must be positive, got {} kg", self.mass)));
        }
        for (k, s) in self.size.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(invalid(format!("target.size[{k}]"), format!("must be positive, got {s} m")));
            }
        }
        let half = Vec3::from(self.size) * 0.5;
        let shape = match self.shape {
            TargetShape::Box => Solid::Box { half },
            TargetShape::Cylinder => {
                if self.size[0] != self.size[1] {
                    return Err(invalid(
                        "target.size[1]",
                        format!(
                            "a cylinder's size is [diameter, diameter, length]: size[1] = {} m must equal size[0] = {} m",
                            self.size[1], self.size[0]
                        ),
                    ));
                }
                Solid::Cylinder { radius: half.x, half_length: half.z }
            }
        };
        let face_ok = matches!(
            (self.shape, self.contact_face.axis_sign()),
            (TargetShape::Box, Some(_)) | (TargetShape::Cylinder, None | Some((2, _)))
        );
        if !face_ok {
            let allowed = match self.shape {
                TargetShape::Box => "a box's faces are \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\"",
                TargetShape::Cylinder => "a cylinder's patches are \"side\", \"+z\", \"-z\" (caps)",
            };
            return Err(invalid(
                "target.contact_face",
                format!("\"{}\" is not a face of this shape: {allowed}", self.contact_face.name()),
            ));
        }
        finite3("target.position", &self.position)?;
        finite3("target.attitude_rpy_deg", &self.attitude_rpy_deg)?;
        finite3("target.velocity", &self.velocity)?;
        finite3("target.omega_deg", &self.omega_deg)?;
        let ib = match (self.inertia, self.shape) {
            (Some(i), _) => i,
            (None, TargetShape::Box) => box_inertia(self.mass, &self.size),
            (None, TargetShape::Cylinder) => cylinder_inertia(self.mass, half.x, self.size[2]),
        };
        let main = SpatialInertia::from_com(self.mass, Vec3::zeros(), Mat3::from_diagonal(&Vec3::from(ib)));
        main.check_physical().map_err(|r| invalid("target.inertia", r))?;
        let mut inertia = main;
        let mut panel_boxes = Vec::new();
        for (k, p) in self.panels.iter().enumerate() {
            let f = |x: &str| format!("target.panels[{k}].{x}");
            if !(p.mass.is_finite() && p.mass > 0.0) {
                return Err(invalid(f("mass"), format!("must be positive, got {} kg", p.mass)));
            }
            for (j, s) in p.size.iter().enumerate() {
                if !(s.is_finite() && *s > 0.0) {
                    return Err(invalid(format!("{}[{j}]", f("size")), format!("must be positive, got {s} m")));
                }
            }
            finite3(&f("center"), &p.center)?;
            let c = Vec3::from(p.center);
            let ip = Mat3::from_diagonal(&Vec3::from(box_inertia(p.mass, &p.size)));
            inertia += SpatialInertia::from_com(p.mass, c, ip);
            panel_boxes.push((c, Vec3::from(p.size) * 0.5));
        }
        let mut b = ModelBuilder::new("target");
        b.add_body("target", None, "target_free", Joint::Free, Transform::IDENTITY, inertia);
        let model = b.build()?;
        let rot = crate::model::urdf::rpy_to_matrix(&self.attitude_rpy_deg.map(f64::to_radians));
        let quat = crate::math::so3::matrix_to_quat(&rot);
        let w = Vec3::from(self.omega_deg.map(f64::to_radians));
        // body-frame linear velocity of the body origin
        let vb = rot.transpose() * Vec3::from(self.velocity);
        Ok(Target {
            free_body: crate::dynamics::FreeBody::of(&model),
            model,
            shape,
            half_size: half,
            contact_face: self.contact_face,
            side_direction: quat_to_matrix(&quat) * Vec3::y(),
            panel_boxes,
            q0: [self.position[0], self.position[1], self.position[2], quat[0], quat[1], quat[2], quat[3]],
            v0: [w.x, w.y, w.z, vb.x, vb.y, vb.z],
        })
    }
}

impl Target {
    /// The target's spatial inertia in its body frame.
    pub fn inertia(&self) -> &SpatialInertia {
        &self.model.bodies()[0].inertia
    }

    /// The contact geometry: the main body, then the panels (body frame).
    pub fn parts(&self) -> Vec<Part> {
        let mut out = vec![Part { center: Vec3::zeros(), solid: self.shape }];
        out.extend(self.panel_boxes.iter().map(|&(c, h)| Part::cuboid(c, h)));
        out
    }

    /// The contact patch of arm `arm` (0: [`Target::contact_face`], else the opposite one) and
    /// its first two time derivatives, world frame, at the target pose `world_from_target` and
    /// body twist `vt = [omega_body; v_body]` [rad/s, m/s], the target's accelerations
    /// neglected. A flat face: its centre and normal, fixed on the body. A cylinder's side: the
    /// side point facing the arm's approach direction `d`, fixed in world,
    /// `n = normalize(d - (d.a) a)` and `c = o + r n` with `a` the axis and `o` the centre.
    pub fn patch(&self, arm: usize, world_from_target: &Transform, vt: &[f64; 6]) -> Patch {
        let wt = world_from_target;
        let s = if arm == 0 { 1.0 } else { -1.0 };
        let omega_w = wt.rot * Vec3::new(vt[0], vt[1], vt[2]);
        let v_origin = wt.rot * Vec3::new(vt[3], vt[4], vt[5]);
        let Some((k, sign)) = self.contact_face.axis_sign() else {
            return side_patch(&self.shape, &(self.side_direction * s), wt, &omega_w, &v_origin);
        };
        // a flat face, fixed on the body: every derivative from the rigid motion
        let s = s * sign;
        let mut e = Vec3::zeros();
        e[k] = s;
        let n = wt.rot * e;
        let nd = omega_w.cross(&n);
        let ndd = omega_w.cross(&nd);
        let mut p = Vec3::zeros();
        p[k] = s * self.half_size[k];
        let r = wt.rot * p;
        Patch {
            point: wt.trans + r,
            velocity: v_origin + omega_w.cross(&r),
            acceleration: omega_w.cross(&omega_w.cross(&r)),
            normal: n,
            normal_rate: nd,
            normal_acc: ndd,
        }
    }

    /// Points whose hull bounds the target, body frame \[m\]: the corners of the main box (or
    /// 32 points on the rims of a cylinder, the circumscribed 16-gon at each end) and of every
    /// panel.
    pub fn corners(&self) -> Vec<Vec3> {
        let mut out = Vec::new();
        let push_box = |out: &mut Vec<Vec3>, c: Vec3, h: Vec3| {
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        out.push(c + Vec3::new(sx * h.x, sy * h.y, sz * h.z));
                    }
                }
            }
        };
        match self.shape {
            Solid::Box { half } => push_box(&mut out, Vec3::zeros(), half),
            Solid::Cylinder { radius, half_length } => {
                // vertices of the circumscribed 16-gon: its hull contains the cylinder
                let rv = radius / (std::f64::consts::PI / 16.0).cos();
                for z in [-half_length, half_length] {
                    for j in 0..16 {
                        let phi = std::f64::consts::TAU * j as f64 / 16.0;
                        out.push(Vec3::new(rv * phi.cos(), rv * phi.sin(), z));
                    }
                }
            }
        }
        for (c, h) in &self.panel_boxes {
            push_box(&mut out, *c, *h);
        }
        out
    }
}

/// The side patch of a cylinder (or, for a box, the same construction about its z axis) for
/// the approach direction `d` (world, unit): `u = d - (d.a) a`, `n = u / |u|`, `c = o + r n`,
/// with `a_dot = omega x a`, `a_ddot = omega x a_dot`, `o_dot = v`, `o_ddot = 0`. Where `d` is
/// (nearly) along the axis the patch is undefined; then `n` is the axis' nearest perpendicular
/// to `d` held still (zero rates).
fn side_patch(shape: &Solid, d: &Vec3, wt: &Transform, omega: &Vec3, v: &Vec3) -> Patch {
    let radius = match *shape {
        Solid::Cylinder { radius, .. } => radius,
        Solid::Box { half } => half.x,
    };
    let a = wt.rot * Vec3::z();
    let ad = omega.cross(&a);
    let add = omega.cross(&ad);
    let (da, dad, dadd) = (d.dot(&a), d.dot(&ad), d.dot(&add));
    let u = d - a * da;
    let ud = -(a * dad + ad * da);
    let udd = -(a * dadd + ad * (2.0 * dad) + add * da);
    let s = u.norm();
    let (n, nd, ndd) = if s > 1e-9 {
        // u = s n: u' = s' n + s n', u'' = s'' n + 2 s' n' + s n''
        let n = u / s;
        let sd = n.dot(&ud);
        let nd = (ud - n * sd) / s;
        let sdd = nd.dot(&ud) + n.dot(&udd);
        (n, nd, (udd - n * sdd - nd * (2.0 * sd)) / s)
    } else {
        let k = (0..3).min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).unwrap_or(0);
        let e = Vec3::ith(k, 1.0);
        ((e - a * e.dot(&a)).normalize(), Vec3::zeros(), Vec3::zeros())
    };
    Patch {
        point: wt.trans + n * radius,
        velocity: v + nd * radius,
        acceleration: ndd * radius,
        normal: n,
        normal_rate: nd,
        normal_acc: ndd,
    }
}
