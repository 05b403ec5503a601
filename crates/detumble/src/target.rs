//! The tumbling target: a free rigid box, optionally with box-shaped appendages (solar panels),
//! torque-free unless the contact pushes it (paper Sec. 2.1, Table 4).
//!
//! The target is its own one-body [`Model`] with a free joint, so the same kinematics and ABA
//! serve it; its body frame is at the centre of the main box, axes along its edges.

use crate::error::{Error, Result};
use crate::math::{Mat3, SpatialInertia, Transform, Vec3};
use crate::model::{Joint, Model, ModelBuilder};
use serde::{Deserialize, Serialize};

/// A box-shaped appendage rigidly attached to the target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Panel {
    /// Mass [kg].
    pub mass: f64,
    /// Edge lengths along the target body axes [m].
    pub size: [f64; 3],
    /// Centre of the panel in the target body frame [m].
    pub center: [f64; 3],
}

/// Target parameters (the scenario file's `[target]` table). Degrees only here, at the edge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetParams {
    /// Mass of the main box [kg] (paper Table 4: 500).
    pub mass: f64,
    /// Edge lengths of the main box along body x, y, z [m] (paper: 1 x 1 x 1).
    pub size: [f64; 3],
    /// Principal moments of the main box about its centre [kg m^2]; `None`: a solid
    /// homogeneous box, `m (b^2 + c^2) / 12` etc.
    pub inertia: Option<[f64; 3]>,
    /// Initial position of the body origin (main box centre), world frame [m] (paper: [6, 0, 0]).
    pub position: [f64; 3],
    /// Initial attitude as roll, pitch, yaw (URDF convention) [deg].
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

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { field: field.into(), reason: reason.into() }
}

/// The validated target: its one-body model, geometry and initial state.
#[derive(Clone, Debug)]
pub struct Target {
    /// One-body model with a free joint (`nq = 7`, `nv = 6`).
    pub model: Model,
    /// Half-extents of the main box [m], centred at the body origin.
    pub half_size: Vec3,
    /// Panels: (centre in body frame [m], half-extents [m]).
    pub panel_boxes: Vec<(Vec3, Vec3)>,
    /// Initial configuration `[x y z qw qx qy qz]`.
    pub q0: [f64; 7],
    /// Initial velocity `[omega_body; v_body]` [rad/s, m/s].
    pub v0: [f64; 6],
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
        finite3("target.position", &self.position)?;
        finite3("target.attitude_rpy_deg", &self.attitude_rpy_deg)?;
        finite3("target.velocity", &self.velocity)?;
        finite3("target.omega_deg", &self.omega_deg)?;
        let ib = match self.inertia {
            Some(i) => i,
            None => box_inertia(self.mass, &self.size),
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
            model,
            half_size: Vec3::from(self.size) * 0.5,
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

    /// Corner points of the main box and of every panel, body frame [m].
    pub fn corners(&self) -> Vec<Vec3> {
        let mut out = Vec::new();
        let mut push_box = |c: Vec3, h: Vec3| {
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        out.push(c + Vec3::new(sx * h.x, sy * h.y, sz * h.z));
                    }
                }
            }
        };
        push_box(Vec3::zeros(), self.half_size);
        for (c, h) in &self.panel_boxes {
            push_box(*c, *h);
        }
        out
    }
}
