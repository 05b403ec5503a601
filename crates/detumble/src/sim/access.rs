//! The curated read-only view of a [`Simulation`]: models, state, the last evaluation's
//! contact records and kinematics, and the arms' control quantities.

use super::{Scenario, Simulation};
use crate::contact::{ContactMemory, ContactModel, ContactRecord};
use crate::control::JointController;
use crate::dynamics::Data;
use crate::math::so3::quat_to_matrix;
use crate::math::{Force, Vec3};
use crate::robot::Robot;
use crate::target::Target;

impl Simulation {
    /// The scenario it runs.
    pub fn scenario(&self) -> &Scenario {
        &self.setup.scenario
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.setup.robot
    }

    /// The target.
    pub fn target(&self) -> &Target {
        &self.setup.target
    }

    /// Contact model (tips and target boxes).
    pub fn contact(&self) -> &ContactModel {
        &self.setup.contact
    }

    /// Simulated time \[s\].
    pub fn t(&self) -> f64 {
        self.plant.t
    }

    /// Plant steps taken, in steps of `dt` [-] (a coarse step of `bdf_steady` counts two).
    pub fn steps(&self) -> u64 {
        self.plant.steps
    }

    /// Coarse steps (of `2 dt`, `bdf_steady` only) the run loop has taken so far [-].
    pub fn coarse_steps(&self) -> u64 {
        self.coarse_taken
    }

    /// Robot reduced configuration (free base `[x y z qw qx qy qz]` [m, -], then the joints).
    pub fn q(&self) -> &[f64] {
        &self.plant.q
    }

    /// Robot reduced velocity (base `[omega_body; v_body]` [rad/s, m/s], then the joints).
    pub fn v(&self) -> &[f64] {
        &self.plant.v
    }

    /// Target configuration `[x y z qw qx qy qz]` (world) [m, -].
    pub fn target_q(&self) -> &[f64; 7] {
        &self.plant.qt
    }

    /// Target velocity `[omega_body; v_body]` (body frame) [rad/s, m/s].
    pub fn target_v(&self) -> &[f64; 6] {
        &self.plant.vt
    }

    /// Contact history (per tip, then per non-tip shape).
    pub fn memory(&self) -> &ContactMemory {
        &self.plant.memory
    }

    /// Contact records of the state at the start of the current step (one per tip).
    pub fn records(&self) -> &[ContactRecord] {
        &self.contacts.records[..self.setup.contact.tips.len()]
    }

    /// Contact records of the robot's non-tip collision shapes (one per
    /// `contact().shapes` entry) of the state at the start of the current step; a shape's gap
    /// is exact when it touches, otherwise a positive lower bound \[m\].
    pub fn shape_records(&self) -> &[ContactRecord] {
        &self.contacts.records[self.setup.contact.tips.len()..]
    }

    /// Non-tip contacts so far, one tally per `contact().shapes` entry (first time, steps in
    /// contact, peak normal force and depth).
    pub fn non_tip_contacts(&self) -> &[crate::contact::collision::ShapeTally] {
        &self.non_tip
    }

    /// Contact wrench on the target at the start of the current step (world, about the
    /// origin) [N, N m].
    pub fn target_wrench(&self) -> Force {
        self.contacts.wrench
    }

    /// Number of control updates between two records [-].
    pub fn record_every(&self) -> u64 {
        self.setup.record_every
    }

    /// Whether the current step starts a control period.
    pub fn control_due(&self) -> bool {
        self.plant.steps.is_multiple_of(self.setup.control_every)
    }

    /// Target angular velocity, world frame [rad/s].
    pub fn target_omega_world(&self) -> Vec3 {
        let p = &self.plant;
        quat_to_matrix(&p.qt[3..7]) * Vec3::new(p.vt[0], p.vt[1], p.vt[2])
    }

    /// Base (servicer) velocity, world axes: angular velocity [rad/s] and the linear velocity
    /// of the base frame's origin (the point `q[..3]`) \[m/s\].
    pub fn base_velocity_world(&self) -> (Vec3, Vec3) {
        let p = &self.plant;
        let r = quat_to_matrix(&p.q[3..7]);
        (r * Vec3::new(p.v[0], p.v[1], p.v[2]), r * Vec3::new(p.v[3], p.v[4], p.v[5]))
    }

    /// The base hold's wrench on the base at the current state, world axes: force \[N\] and
    /// torque about the base frame's origin (the point `q[..3]`) \[N m\]; zero when the base
    /// floats. It is the only external wrench on robot + target, so the system's momentum
    /// obeys `dP/dt = F`, `dL_o/dt = p_base x F + tau` (angular momentum about the world origin).
    pub fn base_hold_wrench_world(&self) -> (Vec3, Vec3) {
        let Some(h) = &self.setup.base_hold else { return (Vec3::zeros(), Vec3::zeros()) };
        let p = &self.plant;
        let mut tau = [0.0; 6];
        h.wrench(&p.q[..7], &p.v[..6], &p.qt, &p.vt, &mut tau);
        let r = quat_to_matrix(&p.q[3..7]);
        (r * Vec3::new(tau[3], tau[4], tau[5]), r * Vec3::new(tau[0], tau[1], tau[2]))
    }

    /// Robot kinematics data of the last evaluation.
    pub fn robot_data(&self) -> &Data {
        &self.work.rdata
    }

    /// Target kinematics data of the last evaluation.
    pub fn target_data(&self) -> &Data {
        &self.work.tdata
    }

    /// Per-arm references `(x, x_dot, x_ddot)` of the 8 controlled coordinates
    /// [rad, rad/s, rad/s^2; m, m/s, m/s^2].
    pub fn references(&self, arm: usize) -> &[(f64, f64, f64); 8] {
        &self.ctl.arms[arm].reference
    }

    /// Per-arm held commands (7 joint torques [N m], drive force \[N\]).
    pub fn commands(&self, arm: usize) -> &[f64; 8] {
        &self.ctl.arms[arm].command
    }

    /// Per-arm tracking errors `e = x_r - x` at the last control update [rad; m].
    pub fn errors(&self, arm: usize) -> &[f64; 8] {
        &self.ctl.arms[arm].error
    }

    /// Per-arm impedance adjustment \[m\] and filtered force \[N\].
    pub fn impedance(&self, arm: usize) -> (f64, f64) {
        (self.ctl.arms[arm].impedance.dx, self.ctl.arms[arm].force_filtered)
    }

    /// Per-arm controller name and sliding variables.
    pub fn controller(&self, arm: usize) -> &dyn JointController {
        self.ctl.arms[arm].controller.as_ref()
    }

    /// Arm `arm`'s contact face centre, world frame, at the last evaluation \[m\].
    pub fn face_center(&self, arm: usize) -> Vec3 {
        self.setup.target.patch(arm, &self.work.tdata.world_from_body[0], &self.plant.vt).point
    }
}
