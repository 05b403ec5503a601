//! The detumbling simulation (paper Sec. 4, Fig. 9): references and impedance, the arm
//! controllers at their own rate with a zero-order hold, the robot's reduced dynamics and the
//! target's with frictional tip contact, a fixed-step integrator, finite-value guards, records.
//!
//! One plant step reads like MuJoCo's `mj_step`:
//! [`Simulation::step`] = guards -> (control update when due) -> integrator stages, each stage
//! = kinematics -> contact -> base hold -> dynamics -> rates.

pub mod scenario;
pub mod parse;
pub mod record;
pub mod metrics;
pub mod builtin;
pub mod output;
pub mod replay;
pub mod state;
pub mod external;

pub use external::{ExternalController, Observation};
pub use scenario::{ControllerKind, IntegratorKind, Scenario};
pub use state::{ArmState, SimState};

use crate::contact::{ContactMemory, ContactModel, ContactRecord, TargetBox, Tip};
use crate::control::impedance::{drive_reference, Impedance};
use crate::control::reference::{Following, PoseGoal, Quintic, WristFollowing};
use crate::control::{JointController, Ppasmc, Smc};
use crate::dynamics::{
    aba, forward_kinematics, point_jacobian, reduced_dynamics, reduced_dynamics_on_kinematics,
    reduced_forward_dynamics, Data,
};
use crate::error::{Error, Result};
use crate::math::so3::{matrix_to_quat, quat_log, quat_to_matrix};
use crate::math::{Force, Mat3, Vec3};
use crate::model::Joint;
use crate::robot::ik::{solve_dls, IkGoal};
use crate::robot::Robot;
use crate::target::Target;
use record::Recorder;

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A state or force became NaN or infinite.
    #[error("simulation diverged at t = {t:.4} s: {quantity}[{index}] = {value}")]
    NonFinite {
        /// Which quantity (`robot.q`, `robot.v`, `target.q`, `target.v`, `robot.command`).
        quantity: &'static str,
        /// Index of the first bad entry.
        index: usize,
        /// Simulated time [s].
        t: f64,
        /// The bad value.
        value: f64,
    },
    /// The dynamics failed (singular mass matrix).
    #[error("dynamics failed at t = {t:.4} s: {source}")]
    Dynamics {
        /// Simulated time [s].
        t: f64,
        /// The underlying error.
        source: Error,
    },
    /// An external controller (see [`Simulation::set_external_controller`]) failed.
    #[error("external controller failed at t = {t:.4} s: {message}")]
    Controller {
        /// Simulated time [s].
        t: f64,
        /// Its message.
        message: String,
    },
}

/// Largest number of per-arm internal states a multi-stage integrator carries (impedance 2,
/// force filter 1, controller up to 2 x 8).
const MAX_INTERNAL: usize = 24;

/// Per-arm control state.
struct ArmControl {
    controller: Box<dyn JointController + Send>,
    impedance: Impedance,
    force_filtered: f64,
    /// rate of the force filter at the last continuous evaluation [N/s]
    force_rate: f64,
    /// multi-stage integrators: internal states at the step start and their stage-1 rates
    /// (`[dx, dx_dot, force_filtered, controller states...]`)
    x_start: [f64; MAX_INTERNAL],
    rate1: [f64; MAX_INTERNAL],
    rate2: [f64; MAX_INTERNAL],
    /// BDF2 history: internal states at the previous step and at the current one
    x_prev: [f64; MAX_INTERNAL],
    x_now: [f64; MAX_INTERNAL],
    wrist: WristFollowing,
    hold: [f64; 8],
    /// joint-1..4 change per metre of axial adjustment (undeformable effector)
    arm_per_metre: [f64; 4],
    /// held commands (7 joints, x_c) [N m, N]
    command: [f64; 8],
    /// current references (x, x_dot, x_ddot)
    reference: [(f64, f64, f64); 8],
    /// errors and rates at the last control update
    error: [f64; 8],
    /// slopes dQ/de and dQ/de_dot of the last continuous update
    slope_e: [f64; 8],
    slope_edot: [f64; 8],
    /// full pose following: current joint references, palm origin and face centre at t = 0
    full_ref: [f64; 7],
    p_h0: Vec3,
    c0: Vec3,
    face_sign: f64,
    /// the model estimates the controller started from (`beta_bar`, `beta_hat(0)`) [kg m^2; kg]
    beta: [f64; 8],
}

impl ArmControl {
    /// Number of internal states: impedance `(dx, dx_dot)`, the force filter, the controller's.
    fn internal_len(&self) -> usize {
        3 + self.controller.internal_len()
    }

    fn internal_state(&self, x: &mut [f64]) {
        x[0] = self.impedance.dx;
        x[1] = self.impedance.dx_dot;
        x[2] = self.force_filtered;
        self.controller.internal_state(&mut x[3..self.internal_len()]);
    }

    /// Rates at the last continuous evaluation (`control_rates`).
    fn internal_rate(&self, r: &mut [f64]) {
        r[0] = self.impedance.dx_dot;
        r[1] = self.impedance.dx_ddot;
        r[2] = self.force_rate;
        self.controller.internal_rate(&mut r[3..self.internal_len()]);
    }

    fn set_internal_state(&mut self, x: &[f64]) {
        self.impedance.set_state(x[0], x[1]);
        self.force_filtered = x[2];
        let n = self.internal_len();
        self.controller.set_internal_state(&x[3..n]);
    }
}

/// A running simulation: immutable models, caller-visible state, preallocated workspaces.
pub struct Simulation {
    /// The scenario it runs.
    pub scenario: Scenario,
    /// The robot.
    pub robot: Robot,
    /// The target.
    pub target: Target,
    /// Contact model (tips and target boxes).
    pub contact: ContactModel,
    /// Simulated time [s].
    pub t: f64,
    /// Robot reduced configuration.
    pub q: Vec<f64>,
    /// Robot reduced velocity.
    pub v: Vec<f64>,
    /// Target configuration `[x y z qw qx qy qz]`.
    pub qt: [f64; 7],
    /// Target velocity `[omega_body; v_body]`.
    pub vt: [f64; 6],
    /// Contact history.
    pub memory: ContactMemory,
    /// Contact records of the state at the start of the current step.
    pub records: Vec<ContactRecord>,
    /// Contact wrench on the target at the start of the current step (world, about origin).
    pub target_wrench: Force,
    /// Plant steps taken.
    pub steps: u64,
    arms: Vec<ArmControl>,
    base_hold: (Vec3, Mat3),
    /// target centre of mass at t = 0 (world) [m]
    target_p0: Vec3,
    rdata: Data,
    tdata: Data,
    ref_data: Data,
    ref_q: Vec<f64>,
    ref_q_tree: Vec<f64>,
    ref_v_tree: Vec<f64>,
    jac_p: nalgebra::DMatrix<f64>,
    jac_b: nalgebra::DMatrix<f64>,
    zeros_nv: Vec<f64>,
    q_tree: Vec<f64>,
    v_tree: Vec<f64>,
    tau: Vec<f64>,
    f_robot: Vec<Force>,
    stage_records: Vec<ContactRecord>,
    // integrator stage storage: (q, v, qt, vt) and their rates
    xq: Vec<f64>,
    xv: Vec<f64>,
    xqt: [f64; 7],
    xvt: [f64; 6],
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    kqt: [[f64; 7]; 4],
    kvt: [[f64; 6]; 4],
    control_every: u64,
    record_every: u64,
    xc_schedule: Quintic,
    // Rosenbrock workspace: mass matrix and W factor of stage 1, controller slope diagonals
    m_start: nalgebra::DMatrix<f64>,
    w_factor: nalgebra::DMatrix<f64>,
    slope_k: Vec<f64>,
    slope_d: Vec<f64>,
    /// integral-state slopes `dz_dot/dq`, `dz_dot/dv` per DOF and the state's internal index
    slope_za: Vec<f64>,
    slope_zb: Vec<f64>,
    z_index: Vec<Option<(usize, usize)>>,
    /// per DOF: the integral state's right-hand side, then its stage increment
    z_rhs: Vec<f64>,
    scratch_nv: Vec<f64>,
    // BDF2 history: the last step's configuration increment (tangent at the current state) and
    // the previous velocities, robot and target; whether they are valid
    dq_prev: Vec<f64>,
    v_prev: Vec<f64>,
    dqt_prev: [f64; 6],
    vt_prev: [f64; 6],
    history: bool,
    /// which tips touched at the last step (bit k: tip k)
    contact_mask: u64,
    /// a user's controller in place of the built-in one (`external.rs`), and what it sees
    external: Option<Box<dyn ExternalController>>,
    observation: Observation,
}

fn finite(quantity: &'static str, x: &[f64], t: f64) -> std::result::Result<(), SimError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SimError::NonFinite { quantity, index, t, value: x[index] }),
        None => Ok(()),
    }
}

impl Simulation {
    /// Builds everything from a scenario: validates it, builds the models, places the arms at
    /// the pre-contact pose by IK from Table 3's configuration, and sets up the controllers with
    /// the model's mass-matrix diagonal as the initial estimates.
    pub fn new(scenario: Scenario) -> Result<Self> {
        scenario.validate()?;
        let robot = scenario.robot.build()?;
        let target = scenario.target.build()?;
        let eff = robot.effector.clone();
        let model = &robot.model;
        let red = model.reduction();
        let mut rdata = Data::new(model);
        let tdata = Data::new(&target.model);

        // contact model: three tips per arm against the target's boxes
        let mut tips = Vec::new();
        for arm in &robot.arms {
            for &f in &arm.fingers {
                tips.push(Tip { body: f, center_body: Vec3::new(eff.finger_length, 0.0, 0.0), radius: eff.tip_radius });
            }
        }
        let mut boxes = vec![TargetBox { center: Vec3::zeros(), half: target.half_size }];
        boxes.extend(target.panel_boxes.iter().map(|&(c, h)| TargetBox { center: c, half: h }));
        let contact = ContactModel::new(scenario.contact, tips, boxes)?;

        // pre-contact placement: palm on the face normal, hand axis into the face
        let plan = scenario.effector;
        let xc0 = if plan.deformable { plan.xc_initial } else { plan.xc_desired };
        let q0 = crate::robot::adjust::TABLE3_Q0_DEG.map(f64::to_radians);
        let mut q = robot.configuration([q0, q0], [xc0, xc0]);
        let world_from_target0 = {
            let mut d = Data::new(&target.model);
            forward_kinematics(&target.model, &mut d, &target.q0, None, None);
            d.world_from_body[0]
        };
        let mut q_tree = vec![0.0; model.nq()];
        for (a, arm) in robot.arms.iter().enumerate() {
            let s = if a == 0 { 1.0 } else { -1.0 };
            let n_face = world_from_target0.rot * Vec3::new(0.0, s, 0.0);
            let face_center = world_from_target0.act_point(&Vec3::new(0.0, s * target.half_size.y, 0.0));
            // the undeformable effector starts as far from the face as the deformable one (its
            // tips at the reach of x_c = xc_initial) and approaches with the arm
            let approach =
                if plan.deformable { 0.0 } else { eff.axial_reach(plan.xc_desired) - eff.axial_reach(plan.xc_initial) };
            let reach = eff.axial_reach(plan.xc_desired) + eff.tip_radius + plan.standoff + approach;
            red.expand_q(&q, &mut q_tree);
            forward_kinematics(model, &mut rdata, &q_tree, None, None);
            let r_now = data_rot(&rdata, arm.palm);
            let x_now: Vec3 = r_now.column(0).into_owned();
            let goal_rot = rotation_between(&x_now, &(-n_face)) * r_now;
            let goal = IkGoal {
                body: arm.palm,
                point_body: Vec3::zeros(),
                position: face_center + n_face * reach,
                rotation: Some(goal_rot),
                rotation_weight: 1.0,
            };
            let rep = solve_dls(model, &mut rdata, &mut q, &arm.coords[..7], &arm.dofs[..7], &goal, 1e-3, 1e-10, 500)?;
            if rep.position_error > 1e-6 || rep.rotation_error > 1e-6 {
                return Err(Error::InvalidParameter {
                    field: format!("initial placement of arm {}", a + 1),
                    reason: format!(
                        "unreachable: position error {:.2e} m, orientation error {:.2e} rad",
                        rep.position_error, rep.rotation_error
                    ),
                });
            }
        }
        let v = vec![0.0; red.nv()];

        // model estimates: each DOF's apparent inertia 1/(M_r^-1)_kk (or the diagonal of M_r) at
        // the initial state
        reduced_dynamics(model, &mut rdata, &q, &v, None);
        let m_inv = rdata.mass_matrix_r.clone().try_inverse().ok_or(Error::NotPositiveDefinite {
            what: "initial mass matrix",
            index: 0,
            pivot: 0.0,
        })?;
        red.expand_q(&q, &mut q_tree);
        forward_kinematics(model, &mut rdata, &q_tree, None, None);
        let ctl = &scenario.control;
        let mut arms = Vec::new();
        for (a, arm) in robot.arms.iter().enumerate() {
            let beta: Vec<f64> = match ctl.beta_estimate {
                scenario::BetaEstimate::Apparent => arm.dofs.iter().map(|&k| 1.0 / m_inv[(k, k)]).collect(),
                scenario::BetaEstimate::Diagonal => arm.dofs.iter().map(|&k| rdata.mass_matrix_r[(k, k)]).collect(),
            };
            let beta_arr: [f64; 8] = std::array::from_fn(|k| beta[k]);
            let prefix = format!("control (arm {})", a + 1);
            let controller: Box<dyn JointController + Send> = match ctl.kind {
                ControllerKind::Smc => {
                    let mut g = vec![ctl.smc_arm; 7];
                    g.push(ctl.smc_claw);
                    Box::new(Smc::new(g, beta, &prefix)?)
                }
                ControllerKind::Ppasmc => {
                    let mut g = vec![ctl.ppasmc_arm; 7];
                    g.push(ctl.ppasmc_claw);
                    let mut b = vec![ctl.boundary_arm; 7];
                    b.push(ctl.boundary_claw);
                    let c = Ppasmc::new(g, b, ctl.funnel, beta, &prefix)?;
                    c.check_initial(0.0, &[0.0; 8], &prefix)?;
                    Box::new(c)
                }
            };
            let hold: [f64; 8] = std::array::from_fn(|k| q[arm.coords[k]]);
            let s = if a == 0 { 1.0 } else { -1.0 };
            let wrist = WristFollowing {
                mode: ctl.following,
                world_from_link4: data_rot(&rdata, arm.joint_bodies[3]),
                world_from_hand0: data_rot(&rdata, arm.palm),
                n0: world_from_target0.rot * Vec3::new(0.0, s, 0.0),
                q0: [hold[4], hold[5], hold[6]],
                axis_signs: wrist_axis_signs(model, arm)?,
            };
            // undeformable effector: joints 1-4 move the palm along the hand axis
            let mut jp = nalgebra::DMatrix::zeros(3, model.nv());
            point_jacobian(model, &rdata, arm.palm, &Vec3::zeros(), &mut jp);
            let axis: Vec3 = data_rot(&rdata, arm.palm).column(0).into_owned();
            let cols: Vec<usize> = (0..4).map(|k| model.v_index(arm.joint_bodies[k])).collect();
            let j = nalgebra::Matrix3x4::from_fn(|r, c| jp[(r, cols[c])]);
            let jjt = j * j.transpose() + Mat3::identity() * 1e-9;
            let dq = j.transpose() * jjt.try_inverse().unwrap_or_else(Mat3::zeros) * axis;
            arms.push(ArmControl {
                controller,
                impedance: Impedance::new(scenario.impedance),
                force_filtered: 0.0,
                force_rate: 0.0,
                x_start: [0.0; MAX_INTERNAL],
                rate1: [0.0; MAX_INTERNAL],
                rate2: [0.0; MAX_INTERNAL],
                x_prev: [0.0; MAX_INTERNAL],
                x_now: [0.0; MAX_INTERNAL],
                wrist,
                hold,
                arm_per_metre: [dq[0], dq[1], dq[2], dq[3]],
                command: [0.0; 8],
                reference: hold.map(|x| (x, 0.0, 0.0)),
                error: [0.0; 8],
                slope_e: [0.0; 8],
                slope_edot: [0.0; 8],
                full_ref: std::array::from_fn(|k| hold[k]),
                p_h0: rdata.world_from_body[arm.palm].trans,
                c0: world_from_target0.act_point(&Vec3::new(0.0, s * target.half_size.y, 0.0)),
                face_sign: s,
                beta: beta_arr,
            });
        }
        let base_hold = (Vec3::new(q[0], q[1], q[2]), quat_to_matrix(&q[3..7]));
        let (nq, nv) = (red.nq(), red.nv());
        let n_tips = contact.tips.len();
        // continuous control evaluates the controllers at every plant step
        let control_every = if scenario.integrator.is_continuous() { 1 } else { (ctl.dt / scenario.dt).round() as u64 };
        let record_every = (scenario.record_dt / (control_every as f64 * scenario.dt)).round() as u64;
        let xc_schedule =
            Quintic { t0: plan.schedule[0], t1: plan.schedule[1], x0: plan.xc_initial, x1: plan.xc_desired };
        Ok(Simulation {
            t: 0.0,
            qt: target.q0,
            vt: target.v0,
            memory: ContactMemory::new(n_tips),
            records: vec![ContactRecord::default(); n_tips],
            target_wrench: Force::ZERO,
            steps: 0,
            arms,
            base_hold,
            target_p0: Vec3::new(target.q0[0], target.q0[1], target.q0[2]),
            tdata,
            q_tree,
            v_tree: vec![0.0; model.nv()],
            tau: vec![0.0; nv],
            f_robot: vec![Force::ZERO; model.nb()],
            stage_records: vec![ContactRecord::default(); n_tips],
            xq: vec![0.0; nq],
            xv: vec![0.0; nv],
            xqt: [0.0; 7],
            xvt: [0.0; 6],
            kq: std::array::from_fn(|_| vec![0.0; nq]),
            kv: std::array::from_fn(|_| vec![0.0; nv]),
            kqt: [[0.0; 7]; 4],
            kvt: [[0.0; 6]; 4],
            control_every,
            record_every,
            xc_schedule,
            m_start: nalgebra::DMatrix::zeros(nv, nv),
            w_factor: nalgebra::DMatrix::zeros(nv, nv),
            slope_k: vec![0.0; nv],
            slope_d: vec![0.0; nv],
            slope_za: vec![0.0; nv],
            slope_zb: vec![0.0; nv],
            z_index: vec![None; nv],
            z_rhs: vec![0.0; nv],
            scratch_nv: vec![0.0; nv],
            dq_prev: vec![0.0; nv],
            v_prev: vec![0.0; nv],
            dqt_prev: [0.0; 6],
            vt_prev: [0.0; 6],
            history: false,
            contact_mask: 0,
            external: None,
            observation: Observation::new(n_tips),
            ref_data: Data::new(model),
            ref_q: q.clone(),
            ref_q_tree: vec![0.0; model.nq()],
            ref_v_tree: vec![0.0; model.nv()],
            jac_p: nalgebra::DMatrix::zeros(3, model.nv()),
            jac_b: nalgebra::DMatrix::zeros(6, model.nv()),
            zeros_nv: vec![0.0; model.nv()],
            rdata,
            q,
            v,
            scenario,
            robot,
            target,
            contact,
        })
    }

    /// Number of control updates between two records.
    pub fn record_every(&self) -> u64 {
        self.record_every
    }

    /// Whether the current step starts a control period.
    pub fn control_due(&self) -> bool {
        self.steps.is_multiple_of(self.control_every)
    }

    /// Kinematics -> contact -> actuation at state `(q, v, qt, vt)` (the current state, or the
    /// integrator's stage state): fills `f_robot`, `tau` and returns the contact wrench on the
    /// target; writes the contact records into `records` when `records_out`.
    fn forces(&mut self, use_stage_state: bool, records_out: bool) -> Force {
        let model = &self.robot.model;
        let red = model.reduction();
        let (q, v, qt, vt) = if use_stage_state {
            (&self.xq, &self.xv, &self.xqt, &self.xvt)
        } else {
            (&self.q, &self.v, &self.qt, &self.vt)
        };
        // kinematics of both bodies
        red.expand_q(q, &mut self.q_tree);
        red.expand_v(q, v, &mut self.v_tree);
        forward_kinematics(model, &mut self.rdata, &self.q_tree, Some(&self.v_tree), None);
        forward_kinematics(&self.target.model, &mut self.tdata, qt, Some(vt), None);
        // contact
        self.f_robot.iter_mut().for_each(|f| *f = Force::ZERO);
        let mut f_target = Force::ZERO;
        let recs = if records_out { &mut self.records } else { &mut self.stage_records };
        self.contact.evaluate(
            &self.rdata.world_from_body,
            &self.rdata.v,
            &self.tdata.world_from_body[0],
            &self.tdata.v[0],
            &self.memory,
            recs,
            &mut self.f_robot,
            &mut f_target,
        );
        if records_out {
            self.target_wrench = f_target;
        }
        // actuation: held arm commands, drive end stops, and the base hold wrench
        self.tau.iter_mut().for_each(|x| *x = 0.0);
        let eff = &self.robot.effector;
        for (arm, idx) in self.arms.iter().zip(&self.robot.arms) {
            for k in 0..8 {
                self.tau[idx.dofs[k]] = arm.command[k];
            }
            let (x, xd) = (q[idx.coords[7]], v[idx.dofs[7]]);
            self.tau[idx.dofs[7]] += end_stop(x, xd, eff.xc_min, eff.xc_max);
        }
        if self.scenario.base.hold {
            let b = &self.scenario.base;
            let base = &model.bodies()[0];
            let (m, i_c) = (base.inertia.mass, base.inertia.inertia_com());
            let r = quat_to_matrix(&q[3..7]);
            let (w2, c) = (b.omega_n * b.omega_n, 2.0 * b.zeta * b.omega_n);
            // position reference: the initial pose, or the initial offset from the target's
            // centre (relative station keeping) with the target's velocity as rate reference
            let (p_ref, v_ref) = if b.track_target {
                let rt = quat_to_matrix(&qt[3..7]);
                let p_t = Vec3::new(qt[0], qt[1], qt[2]);
                (self.base_hold.0 + (p_t - self.target_p0), rt * Vec3::new(vt[3], vt[4], vt[5]))
            } else {
                (self.base_hold.0, Vec3::zeros())
            };
            let e_p = p_ref - Vec3::new(q[0], q[1], q[2]);
            let e_r = quat_log(&matrix_to_quat(&(self.base_hold.1 * r.transpose())));
            let w_body = Vec3::new(v[0], v[1], v[2]);
            let v_body = Vec3::new(v[3], v[4], v[5]);
            // world-frame PD, applied as a body-frame wrench (the free joint's generalized force)
            let f_world = (e_p * w2 + (v_ref - r * v_body) * c) * m;
            let n_body = i_c * (r.transpose() * e_r * w2 - w_body * c);
            let f_body = r.transpose() * f_world;
            self.tau[..3].copy_from_slice(n_body.as_slice());
            self.tau[3..6].copy_from_slice(f_body.as_slice());
        }
        f_target
    }

    /// Evaluates the rates at state `(q, v, qt, vt)` into stage `s`: forces, then dynamics.
    fn rates(&mut self, s: usize, use_stage_state: bool, records_out: bool) -> std::result::Result<(), SimError> {
        let f_target = self.forces(use_stage_state, records_out);
        let model = &self.robot.model;
        let (q, v) = if use_stage_state { (&self.xq, &self.xv) } else { (&self.q, &self.v) };
        let t = self.t;
        let a = reduced_forward_dynamics(model, &mut self.rdata, q, v, &self.tau, Some(&self.f_robot))
            .map_err(|source| SimError::Dynamics { t, source })?;
        self.kv[s].copy_from_slice(a.as_slice());
        self.kvt[s] = self.target_acceleration(use_stage_state, &f_target);
        let (q, v, qt, vt) = if use_stage_state {
            (&self.xq, &self.xv, &self.xqt, &self.xvt)
        } else {
            (&self.q, &self.v, &self.qt, &self.vt)
        };
        // configuration rates: the base is a free joint, every other reduced coordinate 1-DOF
        Joint::Free.configuration_rate(&q[..7], &v[..6], &mut self.kq[s][..7]);
        self.kq[s][7..].copy_from_slice(&v[6..]);
        Joint::Free.configuration_rate(qt, vt, &mut self.kqt[s]);
        Ok(())
    }

    /// Control update at the start of a period: impedance, references, controllers. With
    /// `continuous`, the controllers are linearized (commands and slopes) for the implicit
    /// step instead of advanced, and `dt` is the plant step.
    fn control(&mut self, continuous: bool) {
        let dt = if continuous { self.scenario.dt } else { self.scenario.control.dt };
        let tau_f = self.scenario.control.force_filter;
        for (a, arm) in self.arms.iter_mut().enumerate() {
            // measured total normal force of this effector, filtered
            let fp = effector_normal_force(&self.records, a);
            arm.force_filtered = if tau_f > 0.0 {
                arm.force_filtered + (1.0 - (-dt / tau_f).exp()) * (fp - arm.force_filtered)
            } else {
                fp
            };
            arm.impedance.update(arm.force_filtered, dt);
        }
        self.control_law(false, if continuous { None } else { Some(dt) });
    }

    /// Continuous-time control at the current (or stage) state without advancing anything:
    /// the force filter's and impedance filter's rates from their present states, then the
    /// references and the linearized laws (commands, slopes, internal-state rates).
    fn control_rates(&mut self, use_stage_state: bool) {
        let tau_f = self.scenario.control.force_filter;
        let recs = if use_stage_state { &self.stage_records } else { &self.records };
        for (a, arm) in self.arms.iter_mut().enumerate() {
            let fp = effector_normal_force(recs, a);
            if tau_f > 0.0 {
                arm.force_rate = (fp - arm.force_filtered) / tau_f;
            } else {
                arm.force_filtered = fp;
                arm.force_rate = 0.0;
            }
            arm.impedance.rate(arm.force_filtered);
        }
        self.control_law(use_stage_state, None);
    }

    /// References (impedance-adjusted drive, wrist following, held joints) and the control
    /// laws at the current or stage state: `sampled = Some(dt)` runs a zero-order-hold update
    /// over `dt`, `None` linearizes (commands and slopes) for continuous control.
    fn control_law(&mut self, use_stage_state: bool, sampled: Option<f64>) {
        let t = self.t;
        let eff = &self.robot.effector;
        let plan = self.scenario.effector;
        let measured_arm = self.scenario.control.wrist_on_measured_arm;
        let external = self.external.is_some();
        let (q, v, vt) = if use_stage_state { (&self.xq, &self.xv, &self.xvt) } else { (&self.q, &self.v, &self.vt) };
        let wt = &self.tdata.world_from_body[0];
        let omega_w = wt.rot * Vec3::new(vt[0], vt[1], vt[2]);
        for (arm, idx) in self.arms.iter_mut().zip(&self.robot.arms) {
            let adj = (arm.impedance.dx, arm.impedance.dx_dot, arm.impedance.dx_ddot);
            // references: joints 1-4 held (or, undeformable, moving the palm along the hand
            // axis by the approach L(x_sched(t)) - L(xc_initial) plus the impedance adjustment),
            // wrist following, drive
            let axial = if plan.deformable {
                (0.0, 0.0, 0.0)
            } else {
                let (l0, l1, l2) = eff.axial_reach_jet(self.xc_schedule.eval(t));
                (l0 - eff.axial_reach(plan.xc_initial) + adj.0, l1 + adj.1, l2 + adj.2)
            };
            for k in 0..4 {
                let g = arm.arm_per_metre[k];
                arm.reference[k] = (arm.hold[k] + g * axial.0, g * axial.1, g * axial.2);
            }
            let n = wt.rot * Vec3::new(0.0, arm.face_sign, 0.0);
            let nd = omega_w.cross(&n);
            let ndd = omega_w.cross(&nd);
            if arm.wrist.mode == Following::Full {
                // face centre and its rates (the target's own acceleration neglected)
                let r = wt.rot * Vec3::new(0.0, arm.face_sign * self.target.half_size.y, 0.0);
                let c = wt.trans + r;
                let v_origin = wt.rot * Vec3::new(vt[3], vt[4], vt[5]);
                let cd = v_origin + omega_w.cross(&r);
                let cdd = omega_w.cross(&omega_w.cross(&r));
                let goal = arm.wrist.pose_goal(&n, &nd, &ndd, &c, &cd, &cdd, &arm.p_h0, &arm.c0);
                let refs = full_pose_references(
                    &self.robot,
                    idx,
                    q,
                    &mut arm.full_ref,
                    &goal,
                    &mut FullWork {
                        data: &mut self.ref_data,
                        q: &mut self.ref_q,
                        q_tree: &mut self.ref_q_tree,
                        v_tree: &mut self.ref_v_tree,
                        jp: &mut self.jac_p,
                        jb: &mut self.jac_b,
                        zeros: &self.zeros_nv,
                    },
                );
                arm.reference[..7].copy_from_slice(&refs);
            } else {
                if measured_arm {
                    arm.wrist.world_from_link4 = self.rdata.world_from_body[idx.joint_bodies[3]].rot;
                }
                let w = arm.wrist.eval(&n, &nd, &ndd);
                arm.reference[4..7].copy_from_slice(&w);
            }
            arm.reference[7] = if plan.deformable {
                drive_reference(eff, self.xc_schedule.eval(t), adj).0
            } else {
                (plan.xc_desired, 0.0, 0.0)
            };
            let mut e = [0.0; 8];
            let mut ed = [0.0; 8];
            let mut xrdd = [0.0; 8];
            for k in 0..8 {
                let (r, rd, rdd) = arm.reference[k];
                e[k] = r - q[idx.coords[k]];
                ed[k] = rd - v[idx.dofs[k]];
                xrdd[k] = rdd;
            }
            arm.error = e;
            match sampled {
                None => {
                    arm.controller.linearize(t, &e, &ed, &xrdd, &mut arm.command, &mut arm.slope_e, &mut arm.slope_edot)
                }
                // an external controller writes the commands afterwards (`external_update`)
                Some(_) if external => {}
                Some(dt) => arm.controller.update(t, dt, &e, &ed, &xrdd, &mut arm.command),
            }
        }
    }

    /// One plant step: guards, control update when due, integration, memory update.
    pub fn step(&mut self) -> std::result::Result<(), SimError> {
        self.step_recording(None)
    }

    /// [`Simulation::step`], pushing the state at the start of the step (after its control
    /// update) into `recorder` if one is given.
    pub fn step_recording(&mut self, recorder: Option<&mut Recorder>) -> std::result::Result<(), SimError> {
        let t = self.t;
        finite("robot.q", &self.q, t)?;
        finite("robot.v", &self.v, t)?;
        finite("target.q", &self.qt, t)?;
        finite("target.v", &self.vt, t)?;
        match self.scenario.integrator {
            IntegratorKind::LinearlyImplicit => self.step_implicit(recorder)?,
            IntegratorKind::Rosenbrock2 => self.step_rosenbrock(recorder)?,
            IntegratorKind::Bdf2 => self.step_multistep(recorder)?,
            IntegratorKind::Rk4 | IntegratorKind::SemiImplicitEuler => self.step_sampled(recorder)?,
        }
        let dt = self.scenario.dt;
        normalize4(&mut self.q[3..7]);
        normalize4(&mut self.qt[3..7]);
        self.contact.advance_memory(&self.records, &mut self.memory, dt);
        self.steps += 1;
        self.t = self.steps as f64 * dt;
        Ok(())
    }

    /// One step of a sampled integrator (RK4 or semi-implicit Euler) with the controllers held
    /// over their period (zero-order hold).
    fn step_sampled(&mut self, recorder: Option<&mut Recorder>) -> std::result::Result<(), SimError> {
        let t = self.t;
        let dt = self.scenario.dt;
        // stage 1 at the current state also yields the step's contact records
        self.rates(0, false, true)?;
        if self.control_due() {
            self.control(false);
            self.external_update()?;
            for a in &self.arms {
                finite("robot.command", &a.command, t)?;
            }
            // the new commands change the stage-1 rates
            self.rates(0, false, true)?;
        }
        if let Some(r) = recorder {
            r.push(self);
        }
        if self.scenario.integrator == IntegratorKind::SemiImplicitEuler {
            for k in 0..self.v.len() {
                self.v[k] += dt * self.kv[0][k];
            }
            for k in 0..6 {
                self.vt[k] += dt * self.kvt[0][k];
            }
            Joint::Free.configuration_rate(&self.q[..7], &self.v[..6], &mut self.kq[0][..7]);
            // reduced coordinate k >= 7 is 1-DOF with velocity index k - 1
            for k in 7..self.q.len() {
                self.q[k] += dt * self.v[k - 1];
            }
            for k in 0..7 {
                self.q[k] += dt * self.kq[0][k];
            }
            let mut qtd = [0.0; 7];
            Joint::Free.configuration_rate(&self.qt, &self.vt, &mut qtd);
            for k in 0..7 {
                self.qt[k] += dt * qtd[k];
            }
            return Ok(());
        }
        // RK4
        const C: [f64; 3] = [0.5, 0.5, 1.0];
        for s in 1..4 {
            let h = C[s - 1] * dt;
            for k in 0..self.q.len() {
                self.xq[k] = self.q[k] + h * self.kq[s - 1][k];
            }
            for k in 0..self.v.len() {
                self.xv[k] = self.v[k] + h * self.kv[s - 1][k];
            }
            for k in 0..7 {
                self.xqt[k] = self.qt[k] + h * self.kqt[s - 1][k];
            }
            for k in 0..6 {
                self.xvt[k] = self.vt[k] + h * self.kvt[s - 1][k];
            }
            self.rates(s, true, false)?;
        }
        let w = dt / 6.0;
        for k in 0..self.q.len() {
            self.q[k] += w * (self.kq[0][k] + 2.0 * self.kq[1][k] + 2.0 * self.kq[2][k] + self.kq[3][k]);
        }
        for k in 0..self.v.len() {
            self.v[k] += w * (self.kv[0][k] + 2.0 * self.kv[1][k] + 2.0 * self.kv[2][k] + self.kv[3][k]);
        }
        for k in 0..7 {
            self.qt[k] += w * (self.kqt[0][k] + 2.0 * self.kqt[1][k] + 2.0 * self.kqt[2][k] + self.kqt[3][k]);
        }
        for k in 0..6 {
            self.vt[k] += w * (self.kvt[0][k] + 2.0 * self.kvt[1][k] + 2.0 * self.kvt[2][k] + self.kvt[3][k]);
        }
        Ok(())
    }

    /// One `bdf2` step: ROS2 at the start and after a contact event, BDF2 otherwise; a recorded
    /// BDF2 step first evaluates the closed loop at the state itself for the record.
    fn step_multistep(&mut self, recorder: Option<&mut Recorder>) -> std::result::Result<(), SimError> {
        if !self.history {
            self.step_rosenbrock(recorder)?;
        } else {
            if let Some(r) = recorder {
                self.observe(r)?;
            }
            self.step_bdf2()?;
        }
        // restart after a contact event (a tip touching or leaving): a multistep method must
        // not extrapolate across the kink
        let mask = self.records.iter().enumerate().fold(0u64, |m, (k, r)| m | (u64::from(r.in_contact) << k));
        if mask != self.contact_mask {
            self.history = false;
            self.contact_mask = mask;
        }
        Ok(())
    }

    /// Runs to the scenario's end (or its stop rule), recording every `record_dt` into
    /// `recorder` and calling `progress(t)` at each record. On divergence the recorder keeps
    /// everything up to the failure and the error is returned.
    pub fn run(
        &mut self,
        recorder: &mut Recorder,
        mut progress: impl FnMut(f64),
    ) -> std::result::Result<StopReason, SimError> {
        let stop = self.run_while(recorder, |t| {
            progress(t);
            true
        })?;
        Ok(stop.unwrap_or(StopReason::Duration))
    }

    /// [`Simulation::run`] that can be stopped: after each record `progress(t)` returns whether
    /// to go on; `Ok(None)` when it stopped the run (e.g. on an interrupt).
    pub fn run_while(
        &mut self,
        recorder: &mut Recorder,
        mut progress: impl FnMut(f64) -> bool,
    ) -> std::result::Result<Option<StopReason>, SimError> {
        let total = (self.scenario.duration / self.scenario.dt).round() as u64;
        let per_record = self.control_every * self.record_every;
        while self.steps < total {
            if self.steps.is_multiple_of(per_record) {
                self.step_recording(Some(recorder))?;
                if !progress(self.t) {
                    return Ok(None);
                }
                if let Some(w) = self.scenario.stop_omega_deg {
                    if self.target_omega_world().norm().to_degrees() < w {
                        return Ok(Some(StopReason::Detumbled));
                    }
                }
            } else {
                self.step()?;
            }
        }
        Ok(Some(StopReason::Duration))
    }

    /// One linearly implicit Euler step with the controllers evaluated continuously:
    /// `(M + dt D + dt^2 K) dv = dt (Q + tau - h - dt K v)`, where `K = dQ/de` and
    /// `D = dQ/de_dot` are the controllers' slopes (the stiff feedback is implicit, contact and
    /// base hold explicit), then `q += dt v_new`; the target steps by semi-implicit Euler.
    fn step_implicit(&mut self, recorder: Option<&mut Recorder>) -> std::result::Result<(), SimError> {
        let t = self.t;
        let dt = self.scenario.dt;
        let f_target = self.forces(false, true);
        self.control(true);
        for a in &self.arms {
            finite("robot.command", &a.command, t)?;
        }
        self.apply_commands(false);
        if let Some(r) = recorder {
            r.push(self);
        }
        let model = &self.robot.model;
        // the kinematics of this state are in rdata already (from `forces`)
        reduced_dynamics_on_kinematics(model, &mut self.rdata, &self.q, &self.v, Some(&self.f_robot));
        // implicit matrix and right-hand side
        self.rdata.chol_r.copy_from(&self.rdata.mass_matrix_r);
        for (k, x) in self.xv.iter_mut().enumerate() {
            *x = dt * (self.tau[k] - self.rdata.bias_r[k]);
        }
        for (arm, idx) in self.arms.iter().zip(&self.robot.arms) {
            for k in 0..8 {
                let d = idx.dofs[k];
                self.rdata.chol_r[(d, d)] += dt * arm.slope_edot[k] + dt * dt * arm.slope_e[k];
                self.xv[d] -= dt * dt * arm.slope_e[k] * self.v[d];
            }
        }
        let tree = model.reduction().dof_tree();
        crate::dynamics::cholesky::ltdl_in_place(&mut self.rdata.chol_r, tree)
            .map_err(|source| SimError::Dynamics { t, source })?;
        crate::dynamics::cholesky::ltdl_solve_in_place(&self.rdata.chol_r, tree, &mut self.xv);
        for k in 0..self.v.len() {
            self.v[k] += self.xv[k];
        }
        // positions with the new velocities: the base on SE(3), the rest additive
        for k in 0..self.v.len() {
            self.scratch_nv[k] = dt * self.v[k];
        }
        integrate_reduced_in_place(&mut self.q, &self.scratch_nv);
        // target: semi-implicit Euler on its own dynamics
        let at = self.target_acceleration(false, &f_target);
        let mut vb = [0.0; 6];
        for k in 0..6 {
            self.vt[k] += dt * at[k];
            vb[k] = self.vt[k] * dt;
        }
        let qt0 = self.qt;
        Joint::Free.integrate(&qt0, &vb, &mut self.qt);
        for a in &mut self.arms {
            a.controller.advance(dt);
        }
        Ok(())
    }

    /// Writes the arms' current commands into `tau` (drive end stops added) at the current or
    /// stage state.
    fn apply_commands(&mut self, use_stage_state: bool) {
        let (q, v) = if use_stage_state { (&self.xq, &self.xv) } else { (&self.q, &self.v) };
        let eff = &self.robot.effector;
        for (arm, idx) in self.arms.iter().zip(&self.robot.arms) {
            for k in 0..8 {
                self.tau[idx.dofs[k]] = arm.command[k];
            }
            let (x, xd) = (q[idx.coords[7]], v[idx.dofs[7]]);
            self.tau[idx.dofs[7]] += end_stop(x, xd, eff.xc_min, eff.xc_max);
        }
    }

    /// The closed loop at the current state (`use_stage_state = false`; its contact records go
    /// to `records`) or at the stage state at time `t + h` (records to `stage_records`):
    /// kinematics, contact, base hold, the continuous control laws, and their commands in
    /// `tau`. Returns the contact wrench on the target.
    fn evaluate_loop(&mut self, use_stage_state: bool, h: f64) -> std::result::Result<Force, SimError> {
        let t = self.t;
        self.t = t + h;
        let f_target = self.forces(use_stage_state, !use_stage_state);
        self.control_rates(use_stage_state);
        self.t = t;
        for a in &self.arms {
            finite("robot.command", &a.command, t + h)?;
        }
        self.apply_commands(use_stage_state);
        Ok(f_target)
    }

    /// The target's body acceleration `[alpha; a]` under the contact wrench `f` (world, about
    /// the origin) at the current or stage state.
    fn target_acceleration(&mut self, use_stage_state: bool, f: &Force) -> [f64; 6] {
        let (qt, vt) = if use_stage_state { (&self.xqt, &self.xvt) } else { (&self.qt, &self.vt) };
        let at = aba(&self.target.model, &mut self.tdata, qt, vt, &[0.0; 6], Some(std::slice::from_ref(f)));
        std::array::from_fn(|k| at[k])
    }

    /// One stage of the W-methods' linear system, with coefficient `c` and `W` in `w_factor`.
    /// On entry `kv[iv]` holds `M r_v`, `kv[iq]` holds `r_q` and `z_rhs` the integral states'
    /// `r_z` (0 for DOFs without one); on exit they hold `k_v` from
    /// `W k_v = M r_v - c (K + c a_z) r_q - c r_z`, `k_q = r_q + c k_v` and
    /// `k_z = r_z + c (a_z k_q + b_z k_v)`.
    fn solve_w(&mut self, c: f64, iv: usize, iq: usize) {
        let nv = self.v.len();
        for d in 0..nv {
            self.kv[iv][d] =
                self.kv[iv][d] - c * (self.slope_k[d] + c * self.slope_za[d]) * self.kv[iq][d] - c * self.z_rhs[d];
        }
        let tree = self.robot.model.reduction().dof_tree();
        crate::dynamics::cholesky::ltdl_solve_in_place(&self.w_factor, tree, &mut self.kv[iv]);
        for d in 0..nv {
            self.kv[iq][d] += c * self.kv[iv][d];
            self.z_rhs[d] += c * (self.slope_za[d] * self.kv[iq][d] + self.slope_zb[d] * self.kv[iv][d]);
        }
    }

    /// After a continuous control evaluation: the controllers' slope diagonals `K`, `D` and
    /// integral slopes per DOF, and per arm the internal states (into `x_start`) and their
    /// rates (into `rate1`).
    fn gather_slopes(&mut self) {
        self.slope_k.iter_mut().for_each(|x| *x = 0.0);
        self.slope_d.iter_mut().for_each(|x| *x = 0.0);
        self.slope_za.iter_mut().for_each(|x| *x = 0.0);
        self.slope_zb.iter_mut().for_each(|x| *x = 0.0);
        self.z_index.iter_mut().for_each(|x| *x = None);
        for (a, (arm, idx)) in self.arms.iter_mut().zip(&self.robot.arms).enumerate() {
            for k in 0..8 {
                let d = idx.dofs[k];
                self.slope_k[d] = arm.slope_e[k];
                self.slope_d[d] = arm.slope_edot[k];
                // e = x_r - x: dz_dot/dq = -dz_dot/de
                if let Some((iz, ze, zed)) = arm.controller.integral_feedback(k) {
                    self.slope_za[d] = -ze;
                    self.slope_zb[d] = -zed;
                    self.z_index[d] = Some((a, 3 + iz));
                }
            }
            let n = arm.internal_len();
            let mut x = [0.0; MAX_INTERNAL];
            arm.internal_state(&mut x[..n]);
            arm.x_start = x;
            let mut r = [0.0; MAX_INTERNAL];
            arm.internal_rate(&mut r[..n]);
            arm.rate1 = r;
        }
    }

    /// Factors `W = M + c D + c^2 (K + b_z + c a_z)`, with `M` the reduced mass matrix of the
    /// last dynamics evaluation, into `w_factor`.
    fn factor_w(&mut self, c: f64, t: f64) -> std::result::Result<(), SimError> {
        self.w_factor.copy_from(&self.rdata.mass_matrix_r);
        for d in 0..self.v.len() {
            let (za, zb) = (self.slope_za[d], self.slope_zb[d]);
            self.w_factor[(d, d)] += c * self.slope_d[d] + c * c * (self.slope_k[d] + zb + c * za);
        }
        let tree = self.robot.model.reduction().dof_tree();
        crate::dynamics::cholesky::ltdl_in_place(&mut self.w_factor, tree)
            .map_err(|source| SimError::Dynamics { t, source })
    }

    /// Kinematics, contact and the continuous control laws at the current state, pushed into
    /// `recorder`; changes no state (the clamp counters are restored), so the step that follows
    /// is unaffected.
    fn observe(&mut self, recorder: &mut Recorder) -> std::result::Result<(), SimError> {
        let clamp_counts: [u64; 2] = std::array::from_fn(|a| self.arms[a].controller.clamp_events());
        self.evaluate_loop(false, 0.0)?;
        recorder.push(self);
        for (a, arm) in self.arms.iter_mut().enumerate() {
            arm.controller.set_clamp_events(clamp_counts[a]);
        }
        Ok(())
    }

    /// One step of the linearly implicit two-step BDF2 (a W-method: the stage is evaluated at
    /// the extrapolated state `y^ = 2 y_n - y_n-1`, `y_n+1 = y^ + D` with
    /// `(I - 2/3 h J) D = -2/3 (y_n - y_n-1) + 2/3 h f(y^)`, `J` the controllers' feedback as in
    /// [`Simulation::step_rosenbrock`]): second order whatever `J`, one evaluation per step.
    /// Configurations are differenced in the tangent space at `y_n` (free joints on SE(3)).
    /// The explicit parts (target, filters, adaptive estimates) follow the extrapolated BDF2.
    fn step_bdf2(&mut self) -> std::result::Result<(), SimError> {
        let t = self.t;
        let h = self.scenario.dt;
        let c = 2.0 / 3.0 * h;
        let nv = self.v.len();
        // ---- the extrapolated state y^ at t + h
        integrate_reduced(&self.q, &self.dq_prev, &mut self.xq);
        for d in 0..nv {
            self.xv[d] = 2.0 * self.v[d] - self.v_prev[d];
        }
        Joint::Free.integrate(&self.qt, &self.dqt_prev, &mut self.xqt);
        for k in 0..6 {
            self.xvt[k] = 2.0 * self.vt[k] - self.vt_prev[k];
        }
        for arm in self.arms.iter_mut() {
            let n = arm.internal_len();
            let mut x = [0.0; MAX_INTERNAL];
            arm.internal_state(&mut x[..n]);
            let mut xe = [0.0; MAX_INTERNAL];
            for k in 0..n {
                xe[k] = 2.0 * x[k] - arm.x_prev[k];
            }
            arm.x_now = x;
            arm.set_internal_state(&xe[..n]);
        }
        let f_target = self.evaluate_loop(true, h)?;
        // the step's contact records (for the contact memory and event detection) are those of y^
        self.records.copy_from_slice(&self.stage_records);
        self.target_wrench = f_target;
        // slopes and the rates at y^ (x_start: the extrapolated internal states)
        self.gather_slopes();
        let model = &self.robot.model;
        reduced_dynamics_on_kinematics(model, &mut self.rdata, &self.xq, &self.xv, Some(&self.f_robot));
        self.factor_w(c, t + h)?;
        // D = y_n+1 - y^: r_q = -2/3 (u_n - u_n-1) + c v^ (tangent at y_n: u_n = 0,
        // u_n-1 = -dq_prev) in kv[1], M r_v = -2/3 M (v_n - v_n-1) + c (tau - h) in kv[0],
        // r_z = -2/3 (z_n - z_n-1) + c z_dot^
        for d in 0..nv {
            self.kv[1][d] = -2.0 / 3.0 * self.dq_prev[d] + c * self.xv[d];
            self.scratch_nv[d] = self.v[d] - self.v_prev[d];
        }
        for i in 0..nv {
            let mut m_dv = 0.0;
            for j in 0..nv {
                m_dv += self.rdata.mass_matrix_r[(i, j)] * self.scratch_nv[j];
            }
            self.kv[0][i] = -2.0 / 3.0 * m_dv + c * (self.tau[i] - self.rdata.bias_r[i]);
            self.z_rhs[i] = self.z_index[i].map_or(0.0, |(a, k)| {
                let arm = &self.arms[a];
                -2.0 / 3.0 * (arm.x_now[k] - arm.x_prev[k]) + c * arm.rate1[k]
            });
        }
        self.solve_w(c, 0, 1);
        // ---- the new state
        for d in 0..nv {
            self.v_prev[d] = self.v[d];
            self.v[d] = self.xv[d] + self.kv[0][d];
            self.dq_prev[d] += self.kv[1][d];
        }
        integrate_reduced_in_place(&mut self.q, &self.dq_prev);
        let at = self.target_acceleration(true, &f_target);
        for k in 0..6 {
            let vt_new = 4.0 / 3.0 * self.vt[k] - 1.0 / 3.0 * self.vt_prev[k] + c * at[k];
            self.dqt_prev[k] = self.dqt_prev[k] / 3.0 + c * self.xvt[k];
            self.vt_prev[k] = self.vt[k];
            self.vt[k] = vt_new;
        }
        let qt0 = self.qt;
        Joint::Free.integrate(&qt0, &self.dqt_prev, &mut self.qt);
        // internal states: explicit BDF2, except the integral states z in the implicit part,
        // z_n+1 = z^ + D_z
        let mut implicit = [[false; MAX_INTERNAL]; 2];
        for d in 0..nv {
            if let Some((a, k)) = self.z_index[d] {
                let arm = &mut self.arms[a];
                arm.rate2[k] = 2.0 * arm.x_now[k] - arm.x_prev[k] + self.z_rhs[d];
                implicit[a][k] = true;
            }
        }
        for (a, arm) in self.arms.iter_mut().enumerate() {
            let n = arm.internal_len();
            let mut x = [0.0; MAX_INTERNAL];
            for k in 0..n {
                x[k] = if implicit[a][k] {
                    arm.rate2[k]
                } else {
                    4.0 / 3.0 * arm.x_now[k] - 1.0 / 3.0 * arm.x_prev[k] + c * arm.rate1[k]
                };
            }
            arm.x_prev = arm.x_now;
            arm.set_internal_state(&x[..n]);
        }
        Ok(())
    }

    /// One step of the two-stage Rosenbrock-W method ROS2 (Verwer, Spee, Blom and Hundsdorfer,
    /// SIAM J. Sci. Comput. 20, 1999), gamma = 1 + 1/sqrt(2): second order whatever the
    /// approximate Jacobian, L-stable in the part it holds. The Jacobian kept is the
    /// controllers' feedback, `dQ/dq = -K`, `dQ/dv = -D` (diagonal), so with
    /// `W = M + gamma h D + (gamma h)^2 K` (factored once per step):
    /// `W k_v = M f_v - gamma h K f_q`, `k_q = f_q + gamma h k_v`, where stage 1 has
    /// `f = (v, M^-1 (tau - h))` at `y_n` and stage 2 `f(y_n + h k1) - 2 k1`;
    /// `y_n+1 = y_n + h (3/2 k1 + 1/2 k2)` (configurations on the free joints' SE(3)). The
    /// target, the impedance and force filters and the adaptive estimates are outside the
    /// Jacobian, where the method reduces to Heun's.
    fn step_rosenbrock(&mut self, recorder: Option<&mut Recorder>) -> std::result::Result<(), SimError> {
        const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;
        let t = self.t;
        let h = self.scenario.dt;
        let gh = GAMMA * h;
        let nv = self.v.len();
        // ---- stage 1 at y_n
        let f_target = self.evaluate_loop(false, 0.0)?;
        if let Some(r) = recorder {
            r.push(self);
        }
        let clamp_counts: [u64; 2] = std::array::from_fn(|a| self.arms[a].controller.clamp_events());
        self.gather_slopes();
        let model = &self.robot.model;
        reduced_dynamics_on_kinematics(model, &mut self.rdata, &self.q, &self.v, Some(&self.f_robot));
        // M_n is needed again at stage 2, after the stage's dynamics overwrote it
        self.m_start.copy_from(&self.rdata.mass_matrix_r);
        self.factor_w(gh, t)?;
        // k1: kv[0] (velocity part), kv[1] (configuration part, tangent), z in z_rhs:
        // M r_v = tau - h, r_q = v, r_z = z_dot
        for d in 0..nv {
            self.kv[0][d] = self.tau[d] - self.rdata.bias_r[d];
            self.kv[1][d] = self.v[d];
            self.z_rhs[d] = self.z_index[d].map_or(0.0, |(a, i)| self.arms[a].rate1[i]);
        }
        self.solve_w(gh, 0, 1);
        for d in 0..nv {
            if let Some((a, i)) = self.z_index[d] {
                self.arms[a].rate1[i] = self.z_rhs[d];
            }
        }
        self.kvt[0] = self.target_acceleration(false, &f_target);
        // ---- stage state y_n + h k1
        for d in 0..nv {
            self.scratch_nv[d] = h * self.kv[1][d];
        }
        integrate_reduced(&self.q, &self.scratch_nv, &mut self.xq);
        let mut step = [0.0; 6];
        for d in 0..nv {
            self.xv[d] = self.v[d] + h * self.kv[0][d];
        }
        for k in 0..6 {
            step[k] = h * self.vt[k];
            self.xvt[k] = self.vt[k] + h * self.kvt[0][k];
        }
        Joint::Free.integrate(&self.qt, &step, &mut self.xqt);
        for arm in self.arms.iter_mut() {
            let n = arm.internal_len();
            let mut x = [0.0; MAX_INTERNAL];
            for k in 0..n {
                x[k] = arm.x_start[k] + h * arm.rate1[k];
            }
            arm.set_internal_state(&x[..n]);
        }
        // ---- stage 2 at t + h
        let f_target2 = self.evaluate_loop(true, h)?;
        let model = &self.robot.model;
        let tree = model.reduction().dof_tree();
        reduced_dynamics_on_kinematics(model, &mut self.rdata, &self.xq, &self.xv, Some(&self.f_robot));
        self.rdata.chol_r.copy_from(&self.rdata.mass_matrix_r);
        crate::dynamics::cholesky::ltdl_in_place(&mut self.rdata.chol_r, tree)
            .map_err(|source| SimError::Dynamics { t: t + h, source })?;
        for d in 0..nv {
            self.scratch_nv[d] = self.tau[d] - self.rdata.bias_r[d];
        }
        crate::dynamics::cholesky::ltdl_solve_in_place(&self.rdata.chol_r, tree, &mut self.scratch_nv);
        // f2 = f(y_s) - 2 k1: velocity part into scratch, configuration part into kv[3]
        for d in 0..nv {
            self.scratch_nv[d] -= 2.0 * self.kv[0][d];
            self.kv[3][d] = self.xv[d] - 2.0 * self.kv[1][d];
        }
        // internal states: k2 = f(y_s) - 2 k1 (plus the implicit correction of z below)
        for arm in self.arms.iter_mut() {
            let n = arm.internal_len();
            let mut r2 = [0.0; MAX_INTERNAL];
            arm.internal_rate(&mut r2[..n]);
            for k in 0..n {
                arm.rate2[k] = r2[k] - 2.0 * arm.rate1[k];
            }
        }
        // k2 with M r_v = M_n f2_v, r_q = f2_q, r_z = f2_z
        for i in 0..nv {
            let mut s = 0.0;
            for j in 0..nv {
                s += self.m_start[(i, j)] * self.scratch_nv[j];
            }
            self.kv[2][i] = s;
            self.z_rhs[i] = self.z_index[i].map_or(0.0, |(a, k)| self.arms[a].rate2[k]);
        }
        self.solve_w(gh, 2, 3);
        for d in 0..nv {
            if let Some((a, i)) = self.z_index[d] {
                self.arms[a].rate2[i] = self.z_rhs[d];
            }
        }
        self.kvt[1] = self.target_acceleration(true, &f_target2);
        // ---- combine: y_n+1 = y_n + h (3/2 k1 + 1/2 k2); Heun's for the explicit parts
        for d in 0..nv {
            self.scratch_nv[d] = h * (1.5 * self.kv[1][d] + 0.5 * self.kv[3][d]);
            self.v_prev[d] = self.v[d];
            self.v[d] += h * (1.5 * self.kv[0][d] + 0.5 * self.kv[2][d]);
        }
        integrate_reduced_in_place(&mut self.q, &self.scratch_nv);
        for k in 0..6 {
            step[k] = 0.5 * h * (self.vt[k] + self.xvt[k]);
            self.vt_prev[k] = self.vt[k];
            self.vt[k] += 0.5 * h * (self.kvt[0][k] + self.kvt[1][k]);
        }
        let qt0 = self.qt;
        Joint::Free.integrate(&qt0, &step, &mut self.qt);
        // history for a following BDF2 step
        self.dq_prev.copy_from_slice(&self.scratch_nv);
        self.dqt_prev = step;
        self.history = true;
        for (a, arm) in self.arms.iter_mut().enumerate() {
            let n = arm.internal_len();
            let mut x = [0.0; MAX_INTERNAL];
            arm.x_prev = arm.x_start;
            for k in 0..n {
                x[k] = arm.x_start[k] + h * (1.5 * arm.rate1[k] + 0.5 * arm.rate2[k]);
            }
            arm.set_internal_state(&x[..n]);
            arm.controller.set_clamp_events(clamp_counts[a]);
        }
        Ok(())
    }

    /// Target angular velocity, world frame [rad/s].
    pub fn target_omega_world(&self) -> Vec3 {
        quat_to_matrix(&self.qt[3..7]) * Vec3::new(self.vt[0], self.vt[1], self.vt[2])
    }

    /// Robot kinematics data of the last evaluation.
    pub fn robot_data(&self) -> &Data {
        &self.rdata
    }

    /// Target kinematics data of the last evaluation.
    pub fn target_data(&self) -> &Data {
        &self.tdata
    }

    /// Per-arm references `(x, x_dot, x_ddot)` of the 8 controlled coordinates.
    pub fn references(&self, arm: usize) -> &[(f64, f64, f64); 8] {
        &self.arms[arm].reference
    }

    /// Per-arm held commands (7 joint torques [N m], drive force [N]).
    pub fn commands(&self, arm: usize) -> &[f64; 8] {
        &self.arms[arm].command
    }

    /// Per-arm tracking errors at the last control update.
    pub fn errors(&self, arm: usize) -> &[f64; 8] {
        &self.arms[arm].error
    }

    /// Per-arm impedance adjustment [m] and filtered force [N].
    pub fn impedance(&self, arm: usize) -> (f64, f64) {
        (self.arms[arm].impedance.dx, self.arms[arm].force_filtered)
    }

    /// Per-arm controller name and sliding variables.
    pub fn controller(&self, arm: usize) -> &dyn JointController {
        self.arms[arm].controller.as_ref()
    }
}

/// Why a run ended normally.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The scenario's duration elapsed.
    Duration,
    /// The target's |omega| fell below the stop threshold.
    Detumbled,
}

/// Preallocated workspace for the full-pose-following references.
struct FullWork<'a> {
    data: &'a mut Data,
    q: &'a mut Vec<f64>,
    q_tree: &'a mut Vec<f64>,
    v_tree: &'a mut Vec<f64>,
    jp: &'a mut nalgebra::DMatrix<f64>,
    jb: &'a mut nalgebra::DMatrix<f64>,
    zeros: &'a [f64],
}

/// Resolved-rate references of the seven arm joints for a palm pose goal: a few damped
/// Gauss-Newton iterations refine the previous references `q_ref` (warm start), then
/// `q_dot = A^-1 J^T W x_dot` and `q_ddot = A^-1 J^T W (x_ddot - Jdot q_dot)` with
/// `A = J^T W J + lambda^2 1`, `W = diag(1, 1, 1, w^2, w^2, w^2)` (position first; the planar
/// default arm cannot meet every 6-D goal exactly).
fn full_pose_references(
    robot: &Robot,
    idx: &crate::robot::dual_arm::ArmIndices,
    q: &[f64],
    q_ref: &mut [f64; 7],
    goal: &PoseGoal,
    w: &mut FullWork,
) -> [(f64, f64, f64); 7] {
    use nalgebra::{SMatrix, SVector};
    const LAMBDA2: f64 = 1e-8;
    const W2: f64 = 1.0;
    let model = &robot.model;
    let red = model.reduction();
    let cols: [usize; 7] = std::array::from_fn(|k| model.v_index(idx.joint_bodies[k]));
    w.q.copy_from_slice(q);
    let mut a = SMatrix::<f64, 7, 7>::zeros();
    let build = |w: &mut FullWork, a: &mut SMatrix<f64, 7, 7>| {
        point_jacobian(model, w.data, idx.palm, &Vec3::zeros(), w.jp);
        crate::dynamics::body_jacobian(model, w.data, idx.palm, crate::dynamics::Frame::World, w.jb);
        for i in 0..7 {
            for j in 0..7 {
                let (ci, cj) = (cols[i], cols[j]);
                let mut s = 0.0;
                for r in 0..3 {
                    s += w.jp[(r, ci)] * w.jp[(r, cj)] + W2 * w.jb[(r, ci)] * w.jb[(r, cj)];
                }
                a[(i, j)] = s + if i == j { LAMBDA2 } else { 0.0 };
            }
        }
    };
    let rhs = |w: &FullWork, lin: &Vec3, ang: &Vec3| -> SVector<f64, 7> {
        SVector::<f64, 7>::from_fn(|i, _| {
            let c = cols[i];
            (0..3).map(|r| w.jp[(r, c)] * lin[r] + W2 * w.jb[(r, c)] * ang[r]).sum()
        })
    };
    for _ in 0..3 {
        for k in 0..7 {
            w.q[idx.coords[k]] = q_ref[k];
        }
        red.expand_q(w.q, w.q_tree);
        forward_kinematics(model, w.data, w.q_tree, None, None);
        let pose = w.data.world_from_body[idx.palm];
        let e_p = goal.position - pose.trans;
        let e_r = quat_log(&matrix_to_quat(&(goal.rotation * pose.rot.transpose())));
        build(w, &mut a);
        let Some(ch) = a.cholesky() else { break };
        let dq = ch.solve(&rhs(w, &e_p, &e_r));
        for k in 0..7 {
            q_ref[k] += dq[k];
        }
        if dq.amax() < 1e-12 {
            break;
        }
    }
    // rates at the refined references
    for k in 0..7 {
        w.q[idx.coords[k]] = q_ref[k];
    }
    red.expand_q(w.q, w.q_tree);
    forward_kinematics(model, w.data, w.q_tree, None, None);
    build(w, &mut a);
    let Some(ch) = a.cholesky() else { return std::array::from_fn(|k| (q_ref[k], 0.0, 0.0)) };
    let qd = ch.solve(&rhs(w, &goal.velocity, &goal.omega));
    // Jdot qdot: the palm's acceleration at zero joint accelerations
    w.v_tree.iter_mut().for_each(|x| *x = 0.0);
    for k in 0..7 {
        w.v_tree[cols[k]] = qd[k];
    }
    forward_kinematics(model, w.data, w.q_tree, Some(w.v_tree), Some(w.zeros));
    let x = w.data.world_from_body[idx.palm];
    let (vb, ab) = (w.data.v[idx.palm], w.data.a[idx.palm]);
    let bias_ang = x.rot * ab.ang;
    let bias_lin = x.rot * (ab.lin + vb.ang.cross(&vb.lin));
    let qdd = ch.solve(&rhs(w, &(goal.acceleration - bias_lin), &(goal.alpha - bias_ang)));
    std::array::from_fn(|k| (q_ref[k], qd[k], qdd[k]))
}

/// Signs of the wrist axes against +x, +y, +z; the wrist must be an X-Y-Z Cardan set.
fn wrist_axis_signs(model: &crate::model::Model, arm: &crate::robot::dual_arm::ArmIndices) -> Result<[f64; 3]> {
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

/// Drive end stops: a stiff unilateral spring-damper (1e5 N/m, 500 N s/m) beyond the drive's
/// range, pushing back only [N].
fn end_stop(x: f64, xd: f64, lo: f64, hi: f64) -> f64 {
    const K: f64 = 1e5;
    const C: f64 = 500.0;
    if x < lo {
        (K * (lo - x) - C * xd).max(0.0)
    } else if x > hi {
        (-K * (x - hi) - C * xd).min(0.0)
    } else {
        0.0
    }
}

/// Total normal force of arm `a`'s three tips [N].
fn effector_normal_force(records: &[ContactRecord], a: usize) -> f64 {
    records[3 * a..3 * a + 3].iter().map(|r| r.normal_force).sum()
}

/// `out = q (+) dq` on the reduced coordinates: the base (coordinates 0-6) by the free joint's
/// SE(3) exponential of `dq[0..6]`, every other coordinate (1-DOF, velocity index k - 1)
/// additively.
fn integrate_reduced(q: &[f64], dq: &[f64], out: &mut [f64]) {
    Joint::Free.integrate(&q[..7], &dq[..6], &mut out[..7]);
    for k in 7..q.len() {
        out[k] = q[k] + dq[k - 1];
    }
}

/// [`integrate_reduced`] in place.
fn integrate_reduced_in_place(q: &mut [f64], dq: &[f64]) {
    let qb: [f64; 7] = std::array::from_fn(|k| q[k]);
    Joint::Free.integrate(&qb, &dq[..6], &mut q[..7]);
    for k in 7..q.len() {
        q[k] += dq[k - 1];
    }
}

fn data_rot(d: &Data, body: usize) -> Mat3 {
    d.world_from_body[body].rot
}

fn normalize4(q: &mut [f64]) {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    q.iter_mut().for_each(|x| *x /= n);
}

/// The minimal rotation taking unit vector `a` to unit vector `b`.
fn rotation_between(a: &Vec3, b: &Vec3) -> Mat3 {
    let v = a.cross(b);
    let c = a.dot(b);
    let vx = crate::math::skew(&v);
    Mat3::identity() + vx + vx * vx / (1.0 + c)
}
