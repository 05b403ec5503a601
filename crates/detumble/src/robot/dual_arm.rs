//! The paper's dual-arm space robot (Sec. 2.3, Table 2, Fig. 7): a free-flying base and two
//! arms of four revolute links, a 3-DOF wrist and the deformable effector: 8 DOF per arm, 22
//! with the base once the three finger hinges follow the drive slider exactly.
//!
//! Tree per arm (`arm1_*`, `arm2_*`): `link1..link4` (revolute), `wrist1`, `wrist2` (massless,
//! revolute), `palm` (revolute; the hand frame `f_h`, X along the hand axis), `wheel`
//! (prismatic along `X_h`, coordinate `x_c`), `finger0..2` (revolute on the palm, coupled to
//! `x_c` by `theta = atan(R0 / x_c)`). Everything the paper leaves open has a documented
//! default in [`RobotParams`] (see `docs/paper-models.md`).

use super::effector::EffectorGeometry;
use crate::error::{Error, Result};
use crate::math::{Mat3, SpatialInertia, Transform, Vec3};
use crate::model::{CouplingFn, Joint, Model, ModelBuilder};
use serde::{Deserialize, Serialize};

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { field: field.into(), reason: reason.into() }
}

/// The servicer's base body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseParams {
    /// Mass \[kg\] (not in the paper; default 2000).
    pub mass: f64,
    /// Box edge lengths along base x, y, z \[m\] (default 2 x 4 x 2: the shoulders sit ~2 m apart
    /// in y).
    pub size: [f64; 3],
    /// Principal moments about the centre of mass [kg m^2]; `None`: solid box
    /// (default diag(3333, 1333, 3333)).
    pub inertia: Option<[f64; 3]>,
}

impl Default for BaseParams {
    fn default() -> Self {
        BaseParams { mass: 2000.0, size: [2.0, 4.0, 2.0], inertia: None }
    }
}

/// One arm's links and joints (arm 2 is the mirror image of arm 1 in the base x-z plane).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmParams {
    /// Linear density of links 1-4 [kg/m] (Table 2: 5).
    pub link_density: f64,
    /// Lengths of links 1-4 \[m\] (Table 2: 0.8, 2.5, 2.0, 1.0).
    pub link_lengths: [f64; 4],
    /// Axial moments of links 1-4 [kg m^2] (Table 2: 0.0012, 0.0038, 0.0031, 0.0015); the
    /// transverse moments about the centre of mass are `m l^2 / 12` (Table 2 lists `m l^2 / 3`
    /// about the joint).
    pub link_axial_inertia: [f64; 4],
    /// Joint axes of joints 1-4 in the link frames (default all +z: a planar yaw arm).
    pub joint_axes: [[f64; 3]; 4],
    /// Axes of the three wrist revolutes (default x, y, z: perpendicular, intersecting).
    pub wrist_axes: [[f64; 3]; 3],
    /// Distance from the end of link 4 to the wrist centre / palm origin along link 4's x \[m\]
    /// (default 0: the wrist is "three short joints").
    pub wrist_offset: f64,
    /// Shoulder (joint 1) position of arm 1 in the base frame \[m\] (default (0.142, 1.993, 0), a
    /// fit to Table 3); arm 2 is mirrored to (x, -y, z).
    pub shoulder: [f64; 3],
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            link_density: 5.0,
            link_lengths: [0.8, 2.5, 2.0, 1.0],
            link_axial_inertia: [0.0012, 0.0038, 0.0031, 0.0015],
            joint_axes: [[0.0, 0.0, 1.0]; 4],
            wrist_axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            wrist_offset: 0.0,
            shoulder: [0.142, 1.993, 0.0],
        }
    }
}

/// Mass properties of the effector's parts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandParams {
    /// Wheel radius `R0` \[m\] (paper: 0.2).
    pub r0: f64,
    /// Finger length \[m\] (paper: 0.5).
    pub finger_length: f64,
    /// Open limit of `x_c` \[m\] (Table 1: 0.05).
    pub xc_min: f64,
    /// Closed limit of `x_c` \[m\] (Table 1 corrected, erratum E3: 0.2 sqrt 3 = 0.3464).
    pub xc_max: f64,
    /// Finger azimuths about `X_h` from `Y_h` towards `Z_h` \[deg\] (default 90, 210, 330).
    pub finger_azimuths_deg: [f64; 3],
    /// Extra rotation of arm 2's fingers about its hand axis \[deg\] (default 180: the two hands'
    /// tips are then point-symmetric about the target's spin axis, so the friction forces of the
    /// two hands form a couple instead of adding up to a net force on the target).
    pub arm2_azimuth_offset_deg: f64,
    /// Finger tip sphere radius \[m\] (default 0.025).
    pub tip_radius: f64,
    /// Wheel mass \[kg\] (paper: 0.8).
    pub wheel_mass: f64,
    /// Wheel principal moments along `X_h`, `Y_h`, `Z_h` [kg m^2] (paper prints
    /// diag(0.017, 0.017, 0.033); erratum E4: the polar moment belongs on the wheel axis `X_h`).
    pub wheel_inertia: [f64; 3],
    /// Finger mass \[kg\] (paper: 2.5).
    pub finger_mass: f64,
    /// Finger moments about the hinge in the finger frame [kg m^2] (paper: 7.65e-4, 0.208, 0.208).
    pub finger_inertia_hinge: [f64; 3],
    /// Palm mass \[kg\] (not in the paper; default 2).
    pub palm_mass: f64,
    /// Palm principal moments [kg m^2] (default: a 0.1 m radius, 0.05 m thick disc).
    pub palm_inertia: [f64; 3],
}

impl Default for HandParams {
    fn default() -> Self {
        HandParams {
            r0: 0.2,
            finger_length: 0.5,
            xc_min: 0.05,
            xc_max: 0.2 * 3f64.sqrt(),
            finger_azimuths_deg: [90.0, 210.0, 330.0],
            arm2_azimuth_offset_deg: 180.0,
            tip_radius: 0.025,
            wheel_mass: 0.8,
            wheel_inertia: [0.033, 0.017, 0.017],
            finger_mass: 2.5,
            finger_inertia_hinge: [7.65e-4, 0.208, 0.208],
            palm_mass: 2.0,
            palm_inertia: [0.010, 0.0054, 0.0054],
        }
    }
}

impl HandParams {
    /// The effector's kinematic geometry.
    pub fn geometry(&self) -> EffectorGeometry {
        EffectorGeometry {
            r0: self.r0,
            finger_length: self.finger_length,
            xc_min: self.xc_min,
            xc_max: self.xc_max,
            finger_azimuths: self.finger_azimuths_deg.map(f64::to_radians),
            tip_radius: self.tip_radius,
        }
    }
}

/// All robot parameters (the scenario file's `[robot]` table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// The base.
    pub base: BaseParams,
    /// The arms.
    pub arm: ArmParams,
    /// The effectors.
    pub hand: HandParams,
}

/// Indices of one arm's parts in the robot model.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmIndices {
    /// Bodies of joints 1-7 (links 1-4, wrist1, wrist2, palm).
    pub joint_bodies: [usize; 7],
    /// The palm (hand frame `f_h`) body.
    pub palm: usize,
    /// The wheel body (slider `x_c`).
    pub wheel: usize,
    /// The three finger bodies.
    pub fingers: [usize; 3],
    /// Reduced velocity indices of the arm's 8 DOF (joints 1-7, then `x_c`).
    pub dofs: [usize; 8],
    /// Reduced configuration indices of the same 8 coordinates.
    pub coords: [usize; 8],
}

/// The built robot: model (tree with couplings), per-arm indices, effector geometry.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The multibody tree (29 tree coordinates / 28 DOF; 23 / 22 reduced).
    pub model: Model,
    /// Arm 1 (at +y) and arm 2 (at -y).
    pub arms: [ArmIndices; 2],
    /// Effector geometry (both arms).
    pub effector: EffectorGeometry,
    /// The parameters it was built from.
    pub params: RobotParams,
}

fn unit(field: String, a: &[f64; 3]) -> Result<Vec3> {
    let v = Vec3::from(*a);
    let n = v.norm();
    if !(n.is_finite() && n > 1e-12) {
        return Err(invalid(field, "axis must be a non-zero finite vector"));
    }
    Ok(v / n)
}

fn positive(field: &str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be positive and finite, got {x}")))
    }
}

fn diag(v: &[f64; 3]) -> Mat3 {
    Mat3::from_diagonal(&Vec3::from(*v))
}

impl RobotParams {
    /// Validates (naming the field at fault) and builds the robot.
    pub fn build(&self) -> Result<Robot> {
        let (bp, ap, hp) = (&self.base, &self.arm, &self.hand);
        positive("robot.base.mass", bp.mass)?;
        for (k, s) in bp.size.iter().enumerate() {
            positive(&format!("robot.base.size[{k}]"), *s)?;
        }
        positive("robot.arm.link_density", ap.link_density)?;
        for k in 0..4 {
            positive(&format!("robot.arm.link_lengths[{k}]"), ap.link_lengths[k])?;
            positive(&format!("robot.arm.link_axial_inertia[{k}]"), ap.link_axial_inertia[k])?;
        }
        if !(ap.wrist_offset.is_finite() && ap.wrist_offset >= 0.0) {
            return Err(invalid("robot.arm.wrist_offset", format!("must be >= 0, got {}", ap.wrist_offset)));
        }
        if let Some(k) = ap.shoulder.iter().position(|x| !x.is_finite()) {
            return Err(invalid(format!("robot.arm.shoulder[{k}]"), "must be finite"));
        }
        for (name, x) in [
            ("r0", hp.r0),
            ("finger_length", hp.finger_length),
            ("wheel_mass", hp.wheel_mass),
            ("finger_mass", hp.finger_mass),
            ("palm_mass", hp.palm_mass),
        ] {
            positive(&format!("robot.hand.{name}"), x)?;
        }
        let geometry = hp.geometry();
        geometry.validate().map_err(|(f, r)| invalid(format!("robot.hand.{f}"), r))?;

        let base_i = bp.inertia.unwrap_or_else(|| crate::target::box_inertia(bp.mass, &bp.size));
        let base_inertia = SpatialInertia::from_com(bp.mass, Vec3::zeros(), diag(&base_i));
        base_inertia.check_physical().map_err(|r| invalid("robot.base.inertia", r))?;
        let mut b = ModelBuilder::new("detumble_dual_arm");
        let base = b.add_body("base", None, "root_joint", Joint::Free, Transform::IDENTITY, base_inertia);

        let wheel_inertia = SpatialInertia::from_com(hp.wheel_mass, Vec3::zeros(), diag(&hp.wheel_inertia));
        wheel_inertia.check_physical().map_err(|r| invalid("robot.hand.wheel_inertia", r))?;
        let palm_inertia = SpatialInertia::from_com(hp.palm_mass, Vec3::zeros(), diag(&hp.palm_inertia));
        palm_inertia.check_physical().map_err(|r| invalid("robot.hand.palm_inertia", r))?;
        let lf = hp.finger_length;
        let finger_inertia = SpatialInertia {
            mass: hp.finger_mass,
            h: Vec3::new(0.5 * lf * hp.finger_mass, 0.0, 0.0),
            i_o: diag(&hp.finger_inertia_hinge),
        };
        finger_inertia.check_physical().map_err(|r| invalid("robot.hand.finger_inertia_hinge", r))?;

        // mirror in the base x-z plane: M = diag(1, -1, 1); a rotation axis a maps to -M a
        let mirror_axis = |a: Vec3, arm: usize| if arm == 0 { a } else { -Vec3::new(a.x, -a.y, a.z) };
        let mut names: Vec<[String; 7]> = Vec::new();
        for arm in 0..2 {
            let pre = format!("arm{}", arm + 1);
            let s = ap.shoulder;
            let shoulder = if arm == 0 { Vec3::from(s) } else { Vec3::new(s[0], -s[1], s[2]) };
            let mut parent = base;
            let mut placement = Transform::from_translation(shoulder);
            let mut joint_bodies = [0; 7];
            let mut jn: [String; 7] = Default::default();
            for k in 0..4 {
                let l = ap.link_lengths[k];
                let m = ap.link_density * l;
                let axis = mirror_axis(unit(format!("robot.arm.joint_axes[{k}]"), &ap.joint_axes[k])?, arm);
                let inertia = SpatialInertia::from_com(
                    m,
                    Vec3::new(0.5 * l, 0.0, 0.0),
                    diag(&[ap.link_axial_inertia[k], m * l * l / 12.0, m * l * l / 12.0]),
                );
                inertia.check_physical().map_err(|r| invalid(format!("robot.arm.link_axial_inertia[{k}]"), r))?;
                jn[k] = format!("{pre}_j{}", k + 1);
                parent = b.add_body(
                    format!("{pre}_link{}", k + 1),
                    Some(parent),
                    jn[k].clone(),
                    Joint::Revolute { axis },
                    placement,
                    inertia,
                );
                joint_bodies[k] = parent;
                placement = Transform::from_translation(Vec3::new(l, 0.0, 0.0));
            }
            placement = Transform::from_translation(Vec3::new(ap.link_lengths[3] + ap.wrist_offset, 0.0, 0.0));
            for k in 0..3 {
                let axis = mirror_axis(unit(format!("robot.arm.wrist_axes[{k}]"), &ap.wrist_axes[k])?, arm);
                let (name, inertia) = if k < 2 {
                    (format!("{pre}_wrist{}", k + 1), SpatialInertia::ZERO)
                } else {
                    (format!("{pre}_palm"), palm_inertia)
                };
                jn[4 + k] = format!("{pre}_j{}", k + 5);
                parent =
                    b.add_body(name, Some(parent), jn[4 + k].clone(), Joint::Revolute { axis }, placement, inertia);
                joint_bodies[4 + k] = parent;
                placement = Transform::IDENTITY;
            }
            let palm = parent;
            let xc_joint = format!("{pre}_xc");
            let wheel = b.add_body(
                format!("{pre}_wheel"),
                Some(palm),
                xc_joint.clone(),
                Joint::Prismatic { axis: Vec3::x() },
                Transform::IDENTITY,
                wheel_inertia,
            );
            let mut fingers = [0; 3];
            for (p, finger) in fingers.iter_mut().enumerate() {
                let phi =
                    geometry.finger_azimuths[p] + if arm == 1 { hp.arm2_azimuth_offset_deg.to_radians() } else { 0.0 };
                let rot = nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), phi).into_inner();
                // finger frame = Rx(phi): x along the finger at theta = 0, y radially out at
                // azimuth phi, hinge axis z tangential; theta tilts the finger from X_h towards y
                let jname = format!("{pre}_finger{p}");
                *finger = b.add_body(
                    jname.clone(),
                    Some(palm),
                    jname.clone(),
                    Joint::Revolute { axis: Vec3::z() },
                    Transform::from_rotation(rot),
                    finger_inertia,
                );
                b.couple(jname, xc_joint.clone(), CouplingFn::Atan { r0: hp.r0, multiplier: 1.0, offset: 0.0 });
            }
            let _ = (joint_bodies, palm, wheel, fingers);
            names.push(jn);
        }
        let model = b.build()?;
        // indices after the builder's parents-first re-sort
        let red = model.reduction();
        let tree_v_to_red = |t: usize| red.reduced_v_to_tree().iter().position(|&x| x == t).expect("independent DOF");
        let tree_q_to_red =
            |t: usize| red.reduced_q_to_tree().iter().position(|&x| x == t).expect("independent coordinate");
        let mut arms = Vec::new();
        for (arm, jn) in names.iter().enumerate() {
            let pre = format!("arm{}", arm + 1);
            let idx = |n: &str| model.body_index(n).expect("built above");
            let joint_bodies: [usize; 7] = std::array::from_fn(|k| model.joint_index(&jn[k]).expect("built above"));
            let wheel = idx(&format!("{pre}_wheel"));
            let mut dofs = [0; 8];
            let mut coords = [0; 8];
            for k in 0..7 {
                dofs[k] = tree_v_to_red(model.v_index(joint_bodies[k]));
                coords[k] = tree_q_to_red(model.q_index(joint_bodies[k]));
            }
            dofs[7] = tree_v_to_red(model.v_index(wheel));
            coords[7] = tree_q_to_red(model.q_index(wheel));
            arms.push(ArmIndices {
                joint_bodies,
                palm: idx(&format!("{pre}_palm")),
                wheel,
                fingers: std::array::from_fn(|p| idx(&format!("{pre}_finger{p}"))),
                dofs,
                coords,
            });
        }
        let arms: [ArmIndices; 2] = arms.try_into().expect("two arms");
        Ok(Robot { model, arms, effector: geometry, params: self.clone() })
    }
}

impl Robot {
    /// Reduced configuration with the base at the world origin (identity attitude), arm joint
    /// angles `joints[arm]` \[rad\] and drive positions `xc[arm]` \[m\].
    pub fn configuration(&self, joints: [[f64; 7]; 2], xc: [f64; 2]) -> Vec<f64> {
        let red = self.model.reduction();
        let mut q = vec![0.0; red.nq()];
        q[3] = 1.0; // base quaternion w
        for arm in 0..2 {
            for k in 0..7 {
                q[self.arms[arm].coords[k]] = joints[arm][k];
            }
            q[self.arms[arm].coords[7]] = xc[arm];
        }
        q
    }
}
