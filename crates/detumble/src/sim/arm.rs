//! Per-arm control state: the joint controller, the impedance loop and force filter, the
//! references and held commands, and the set-up constants of the reference generator.

use super::scenario::{BetaEstimate, Scenario};
use crate::control::impedance::Impedance;
use crate::control::reference::WristFollowing;
use crate::control::JointController;
use crate::dynamics::{point_jacobian, Data};
use crate::error::{Error, Result};
use crate::math::{Mat3, Transform, Vec3};
use crate::model::Joint;
use crate::robot::dual_arm::ArmIndices;
use crate::robot::Robot;
use crate::target::Target;

/// Per-arm control state (the 8 controlled coordinates: joints 1-7 [rad], the drive `x_c` [m]).
pub(crate) struct ArmControl {
    /// The joint controller of the arm's 8 coordinates.
    pub(crate) controller: Box<dyn JointController + Send>,
    /// The impedance loop on the effector's normal force (adjustment `dx` [m]).
    pub(crate) impedance: Impedance,
    /// Filtered total normal force of the effector [N].
    pub(crate) force_filtered: f64,
    /// Rate of the force filter at the last continuous evaluation [N/s].
    pub(crate) force_rate: f64,
    /// Wrist following (hand orientation references).
    pub(crate) wrist: WristFollowing,
    /// Joint positions held at the pre-contact pose [rad; m].
    pub(crate) hold: [f64; 8],
    /// Joint-1..4 change per metre of axial adjustment (undeformable effector) [rad/m].
    pub(crate) arm_per_metre: [f64; 4],
    /// Signs (+1, -1, or 0) of joints 1-4's torques per newton of palm force along the hand
    /// axis, `J^T X_h`, at the start: which way each joint presses the hand onto the face [-].
    pub(crate) press_sign: [f64; 4],
    /// Held commands (7 joints, x_c) [N m, N].
    pub(crate) command: [f64; 8],
    /// Current references `(x, x_dot, x_ddot)` [rad, rad/s, rad/s^2; m, m/s, m/s^2].
    pub(crate) reference: [(f64, f64, f64); 8],
    /// Errors `e = x_r - x` at the last control update [rad; m].
    pub(crate) error: [f64; 8],
    /// Slope `dQ/de` of the last continuous update (diagonal) [N m/rad; N/m].
    pub(crate) slope_e: [f64; 8],
    /// Slope `dQ/de_dot` of the last continuous update (diagonal) [N m s/rad; N s/m].
    pub(crate) slope_edot: [f64; 8],
    /// Full pose following: current joint references [rad].
    pub(crate) full_ref: [f64; 7],
    /// Full pose following: palm origin at t = 0, world [m].
    pub(crate) p_h0: Vec3,
    /// Full pose following: face centre at t = 0, world [m].
    pub(crate) c0: Vec3,
    /// The model estimates the controller started from (`beta_bar`, `beta_hat(0)`) [kg m^2; kg].
    pub(crate) beta: [f64; 8],
}

impl ArmControl {
    /// Number of internal states: impedance `(dx, dx_dot)`, the force filter, the controller's.
    pub(crate) fn internal_len(&self) -> usize {
        3 + self.controller.internal_len()
    }

    /// Writes the internal states into `x` (`internal_len` values).
    pub(crate) fn internal_state(&self, x: &mut [f64]) {
        x[0] = self.impedance.dx;
        x[1] = self.impedance.dx_dot;
        x[2] = self.force_filtered;
        self.controller.internal_state(&mut x[3..self.internal_len()]);
    }

    /// Rates at the last continuous evaluation (`control_rates`) into `r` (`internal_len` values).
    pub(crate) fn internal_rate(&self, r: &mut [f64]) {
        r[0] = self.impedance.dx_dot;
        r[1] = self.impedance.dx_ddot;
        r[2] = self.force_rate;
        self.controller.internal_rate(&mut r[3..self.internal_len()]);
    }

    /// Sets the internal states from `x` (`internal_len` values).
    pub(crate) fn set_internal_state(&mut self, x: &[f64]) {
        self.impedance.set_state(x[0], x[1]);
        self.force_filtered = x[2];
        let n = self.internal_len();
        self.controller.set_internal_state(&x[3..n]);
    }
}

/// The two arms' control state at the initial configuration `q` (kinematics of `q` in
/// `rdata`, reduced dynamics of `q` at rest in its mass matrix): model estimates, controllers,
/// wrist following, held joints and the undeformable effector's approach direction.
pub(crate) fn build_arms(
    scenario: &Scenario,
    robot: &Robot,
    target: &Target,
    world_from_target0: &Transform,
    q: &[f64],
    rdata: &Data,
    m_inv: &nalgebra::DMatrix<f64>,
) -> Result<Vec<ArmControl>> {
    let model = &robot.model;
    let ctl = &scenario.control;
    let mut arms = Vec::new();
    for (a, arm) in robot.arms.iter().enumerate() {
        let beta: Vec<f64> = match (ctl.beta_blend, ctl.beta_estimate) {
            (Some(b), _) => {
                arm.dofs.iter().map(|&k| (1.0 - b) * rdata.mass_matrix_r[(k, k)] + b / m_inv[(k, k)]).collect()
            }
            (None, BetaEstimate::Apparent) => arm.dofs.iter().map(|&k| 1.0 / m_inv[(k, k)]).collect(),
            (None, BetaEstimate::Diagonal) => arm.dofs.iter().map(|&k| rdata.mass_matrix_r[(k, k)]).collect(),
        };
        let beta_arr: [f64; 8] = std::array::from_fn(|k| beta[k]);
        let prefix = format!("control (arm {})", a + 1);
        let mut controller = crate::control::build(&ctl.law, &beta, &prefix)?;
        controller.set_limits(&ctl.limits.per_dof());
        let hold: [f64; 8] = std::array::from_fn(|k| q[arm.coords[k]]);
        let patch0 = target.patch(a, world_from_target0, &target.v0);
        let wrist = WristFollowing {
            mode: ctl.following,
            world_from_link4: rdata.world_from_body[arm.joint_bodies[3]].rot,
            world_from_hand0: rdata.world_from_body[arm.palm].rot,
            n0: patch0.normal,
            q0: [hold[4], hold[5], hold[6]],
            axis_signs: wrist_axis_signs(model, arm)?,
        };
        // undeformable effector: joints 1-4 move the palm along the hand axis
        let mut jp = nalgebra::DMatrix::zeros(3, model.nv());
        point_jacobian(model, rdata, arm.palm, &Vec3::zeros(), &mut jp);
        let axis: Vec3 = rdata.world_from_body[arm.palm].rot.column(0).into_owned();
        let cols: Vec<usize> = (0..4).map(|k| model.v_index(arm.joint_bodies[k])).collect();
        let j = nalgebra::Matrix3x4::from_fn(|r, c| jp[(r, cols[c])]);
        let jjt = j * j.transpose() + Mat3::identity() * 1e-9;
        let dq = j.transpose() * jjt.try_inverse().unwrap_or_else(Mat3::zeros) * axis;
        let press = j.transpose() * axis;
        arms.push(ArmControl {
            controller,
            impedance: Impedance::new(scenario.impedance),
            force_filtered: 0.0,
            force_rate: 0.0,
            wrist,
            hold,
            arm_per_metre: [dq[0], dq[1], dq[2], dq[3]],
            press_sign: [0, 1, 2, 3].map(|k| sign(press[k])),
            command: [0.0; 8],
            reference: hold.map(|x| (x, 0.0, 0.0)),
            error: [0.0; 8],
            slope_e: [0.0; 8],
            slope_edot: [0.0; 8],
            full_ref: std::array::from_fn(|k| hold[k]),
            p_h0: rdata.world_from_body[arm.palm].trans,
            c0: patch0.point,
            beta: beta_arr,
        });
    }
    Ok(arms)
}

/// Signs of the wrist axes against +x, +y, +z; the wrist must be an X-Y-Z Cardan set.
fn wrist_axis_signs(model: &crate::model::Model, arm: &ArmIndices) -> Result<[f64; 3]> {
    let mut out = [0.0; 3];
    for k in 0..3 {
        let axis = match model.bodies()[arm.joint_bodies[4 + k]].joint {
            Joint::Revolute { axis } => axis,
            _ => Vec3::zeros(),
        };
        let s = axis[k];
        if (s.abs() - 1.0).abs() > 1e-12 {
            return Err(Error::InvalidParameter {
                field: "robot.arm.wrist_axes".into(),
                reason: "wrist following needs wrist axes along x, y, z in that order (signs free)".into(),
            });
        }
        out[k] = s.signum();
    }
    Ok(out)
}

/// +1, -1, or 0 for zero (`f64::signum` gives +1 for 0).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
