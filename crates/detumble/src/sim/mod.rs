//! The detumbling simulation (paper Sec. 4, Fig. 9): references and impedance, the arm
//! controllers at their own rate with a zero-order hold, the robot's reduced dynamics and the
//! target's with frictional tip contact, a fixed-step integrator, finite-value guards, records.
//!
//! One plant step reads like MuJoCo's `mj_step`:
//! [`Simulation::step`] = guards -> integrator (its stages each call the one forward pass of
//! `forward.rs`: kinematics -> contact -> actuation -> base hold -> control -> dynamics) ->
//! quaternion renormalization and contact memory. The integrators are in `integrator/`, one
//! file each; the initial placement in `placement.rs`; the arms' control state in `arm.rs`.

pub mod scenario;
pub mod parse;
mod placement;
mod arm;
mod forward;
pub mod observer;
pub mod audit;
pub mod record;
pub mod metrics;
pub mod builtin;
pub mod output;
pub mod replay;
pub mod external;
mod integrator;
pub mod state;
mod access;
mod arm_dynamics;
mod shapes;
pub mod supervisor;
mod run;
mod pipeline;

pub use external::{ExternalController, Observation};
pub use observer::Observer;
pub use run::COARSE_CLEARANCE;
pub use scenario::{ControllerKind, IntegratorKind, Scenario};
pub use state::{ArmState, SimState};
pub use supervisor::{SupervisorParams, Trigger};

use crate::contact::collision::ShapeTally;
use crate::contact::{ContactMemory, ContactModel, ContactRecord};
use crate::control::base_hold::BaseHold;
use crate::control::reference::Quintic;
use crate::dynamics::{forward_kinematics, reduced_dynamics, Data};
use crate::error::{Error, Result};
use crate::math::so3::quat_to_matrix;
use crate::math::{Force, Vec3};
use crate::robot::ik::PoseWork;
use crate::robot::Robot;
use crate::target::Target;
use arm::ArmControl;
use forward::{Forward, Stage};
use integrator::{Integrator, Parts};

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
        /// Simulated time \[s\].
        t: f64,
        /// The bad value.
        value: f64,
    },
    /// The dynamics failed (singular mass matrix).
    #[error("dynamics failed at t = {t:.4} s: {source}")]
    Dynamics {
        /// Simulated time \[s\].
        t: f64,
        /// The underlying error.
        source: Error,
    },
    /// An external controller (see [`Simulation::set_external_controller`]) failed.
    #[error("external controller failed at t = {t:.4} s: {message}")]
    Controller {
        /// Simulated time \[s\].
        t: f64,
        /// Its message.
        message: String,
    },
}

/// Why a run ended normally.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The scenario's duration elapsed.
    Duration,
    /// The target's |omega| fell below the stop threshold.
    Detumbled,
    /// The supervisor released the target (`supervisor.rs`).
    Released {
        /// Why.
        reason: Trigger,
        /// When the trigger fired \[s\].
        t: f64,
        /// Whether the tips separated before `supervisor.max_release_time` ran out.
        separated: bool,
    },
}

/// What a run fixes at set-up: the scenario, the models and the schedules.
pub(crate) struct Setup {
    pub(crate) scenario: Scenario,
    pub(crate) robot: Robot,
    pub(crate) target: Target,
    pub(crate) contact: ContactModel,
    /// Plant steps per control update [-].
    pub(crate) control_every: u64,
    /// Control updates per record [-].
    pub(crate) record_every: u64,
    /// The drive schedule `x_c(t)` [m].
    pub(crate) xc_schedule: Quintic,
    /// The base's station keeping, when the scenario holds the base.
    pub(crate) base_hold: Option<BaseHold>,
}

impl Setup {
    /// Plant steps from one record to the next [-].
    pub(crate) fn per_record(&self) -> u64 {
        self.control_every * self.record_every
    }

    /// Plant steps of the whole run [-].
    pub(crate) fn total_steps(&self) -> u64 {
        (self.scenario.duration / self.scenario.dt).round() as u64
    }
}

/// The state carried from one plant step to the next (the arms' control state aside).
pub(crate) struct Plant {
    /// Simulated time [s].
    pub(crate) t: f64,
    /// Plant steps taken [-].
    pub(crate) steps: u64,
    /// Robot reduced configuration.
    pub(crate) q: Vec<f64>,
    /// Robot reduced velocity.
    pub(crate) v: Vec<f64>,
    /// Target configuration `[x y z qw qx qy qz]` [m, -].
    pub(crate) qt: [f64; 7],
    /// Target velocity `[omega_body; v_body]` [rad/s, m/s].
    pub(crate) vt: [f64; 6],
    /// Contact history.
    pub(crate) memory: ContactMemory,
    /// Which tips touched at the last step (bit k: tip k).
    pub(crate) contact_mask: u64,
}

impl Plant {
    /// The current state as a state to evaluate.
    pub(crate) fn stage(&self) -> Stage<'_> {
        Stage { q: &self.q, v: &self.v, qt: &self.qt, vt: &self.vt }
    }
}

/// Contact records of one evaluation and the contact wrench on the target (world, about the
/// origin) [N, N m].
pub(crate) struct Contacts {
    pub(crate) records: Vec<ContactRecord>,
    pub(crate) wrench: Force,
}

/// Kinematics and dynamics workspaces and the joint forces of the last evaluation.
pub(crate) struct Work {
    pub(crate) rdata: Data,
    pub(crate) tdata: Data,
    pub(crate) q_tree: Vec<f64>,
    pub(crate) v_tree: Vec<f64>,
    /// Reduced generalized forces (commands, end stops, base hold) [N m; N].
    pub(crate) tau: Vec<f64>,
    /// Contact wrenches on the robot's bodies (world, about the origin).
    pub(crate) f_robot: Vec<Force>,
    /// The full-pose references' IK workspace.
    pub(crate) pose: PoseWork,
}

/// The arms' controllers, or a user's controller in their place (`external.rs`) with what it sees.
pub(crate) struct Control {
    pub(crate) arms: Vec<ArmControl>,
    pub(crate) external: Option<Box<dyn ExternalController>>,
    pub(crate) observation: Observation,
    /// the dynamics handed to controllers that ask for them (none for SMC and PPASMC)
    pub(crate) dynamics: Option<arm_dynamics::DynamicsProbe>,
    /// the supervisor's release motion, once it has fired
    pub(crate) release: Option<supervisor::ReleasePlan>,
}

/// A running simulation: immutable models, caller-visible state, preallocated workspaces.
pub struct Simulation {
    setup: Setup,
    plant: Plant,
    /// contact records of the state at the start of the current step
    contacts: Contacts,
    /// contact records of the last integrator stage
    stage_contacts: Contacts,
    work: Work,
    ctl: Control,
    integrator: Integrator,
    supervisor: supervisor::Supervisor,
    /// non-tip contacts so far, one per `setup.contact.shapes` entry
    non_tip: Vec<ShapeTally>,
    /// the plant step count and the contact records' gaps [m] at the last
    /// [`Simulation::coarse_span`] (`u64::MAX`: none since the start or `set_state`)
    gaps_seen: (u64, Vec<f64>),
    /// steps of `2 dt` taken by the run loop so far
    coarse_taken: u64,
    /// the controllers' funnel-clamp events at the last [`Simulation::coarse_span`]
    clamps_seen: u64,
}

pub(crate) fn finite(quantity: &'static str, x: &[f64], t: f64) -> std::result::Result<(), SimError> {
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
        let model = &robot.model;
        let red = model.reduction();
        let mut rdata = Data::new(model);
        let tdata = Data::new(&target.model);
        let contact = shapes::contact_model(&scenario, &robot, &target)?;
        let world_from_target0 = placement::target_pose0(&target);
        let q = placement::initial_configuration(&scenario, &robot, &target, &world_from_target0, &mut rdata)?;
        let v = vec![0.0; red.nv()];
        // model estimates: each DOF's apparent inertia 1/(M_r^-1)_kk (or the diagonal of M_r) at
        // the initial state
        reduced_dynamics(model, &mut rdata, &q, &v, None);
        let m_inv = rdata.mass_matrix_r.clone().try_inverse().ok_or(Error::NotPositiveDefinite {
            what: "initial mass matrix",
            index: 0,
            pivot: 0.0,
        })?;
        let mut q_tree = vec![0.0; model.nq()];
        red.expand_q(&q, &mut q_tree);
        forward_kinematics(model, &mut rdata, &q_tree, None, None);
        let arms = arm::build_arms(&scenario, &robot, &target, &world_from_target0, &q, &rdata, &m_inv)?;
        let dynamics =
            arm_dynamics::DynamicsProbe::for_controllers(model, 8, arms.iter().map(|a| a.controller.as_ref()));
        let base = &model.bodies()[0];
        let b = scenario.base;
        let base_hold = b.hold.then(|| BaseHold {
            omega_n: b.omega_n,
            zeta: b.zeta,
            track_target: b.track_target,
            mass: base.inertia.mass,
            inertia_com: base.inertia.inertia_com(),
            position: Vec3::new(q[0], q[1], q[2]),
            attitude: quat_to_matrix(&q[3..7]),
            target_p0: Vec3::new(target.q0[0], target.q0[1], target.q0[2]),
        });
        let (nq, nv) = (red.nq(), red.nv());
        let n_tips = contact.tips.len();
        let n_records = contact.n_records();
        let non_tip = contact.shapes.iter().map(|s| ShapeTally::new(s.id)).collect();
        let ctl = &scenario.control;
        // continuous control evaluates the controllers at every plant step
        let control_every = if scenario.integrator.is_continuous() { 1 } else { (ctl.dt / scenario.dt).round() as u64 };
        let record_every = (scenario.record_dt / (control_every as f64 * scenario.dt)).round() as u64;
        let plan = scenario.effector;
        let xc_schedule =
            Quintic { t0: plan.schedule[0], t1: plan.schedule[1], x0: plan.xc_initial, x1: plan.xc_desired };
        // coarse steps (`bdf_steady`) need records every even number of steps (a coarse step
        // must not cross one) and no stick-slip friction (its explicit deflection would lose
        // half its stability margin at `2 dt`)
        let stick_slip = matches!(contact.params.friction, crate::contact::friction::FrictionLaw::StickSlip { .. });
        let coarse = (control_every * record_every).is_multiple_of(2) && !stick_slip;
        let integrator =
            Integrator::new(scenario.integrator, coarse, nq, nv, &arms, scenario.mass_matrix_refresh as usize);
        let contacts = || Contacts { records: vec![ContactRecord::default(); n_records], wrench: Force::ZERO };
        let supervisor = supervisor::Supervisor::new(
            scenario.supervisor,
            scenario.impedance.force_ref,
            scenario.impedance.limits,
            [robot.effector.xc_min, robot.effector.xc_max],
        );
        Ok(Simulation {
            plant: Plant {
                t: 0.0,
                steps: 0,
                qt: target.q0,
                vt: target.v0,
                memory: ContactMemory::new(n_records),
                contact_mask: 0,
                q,
                v,
            },
            contacts: contacts(),
            stage_contacts: contacts(),
            work: Work {
                pose: PoseWork::new(model),
                tdata,
                q_tree,
                v_tree: vec![0.0; model.nv()],
                tau: vec![0.0; nv],
                f_robot: vec![Force::ZERO; model.nb()],
                rdata,
            },
            ctl: Control { arms, external: None, observation: Observation::new(n_tips), dynamics, release: None },
            integrator,
            supervisor,
            non_tip,
            gaps_seen: (u64::MAX, vec![f64::NAN; n_records]),
            coarse_taken: 0,
            clamps_seen: 0,
            setup: Setup { scenario, robot, target, contact, control_every, record_every, xc_schedule, base_hold },
        })
    }

    /// The parts an integrator works on, and the integrator.
    fn parts(&mut self) -> (Parts<'_>, &mut Integrator) {
        let fwd = Forward { setup: &self.setup, work: &mut self.work, ctl: &mut self.ctl };
        let parts = Parts { fwd, plant: &mut self.plant, step: &mut self.contacts, stage: &mut self.stage_contacts };
        (parts, &mut self.integrator)
    }

    /// One plant step: guards, control update when due, integration, memory update.
    pub fn step(&mut self) -> std::result::Result<(), SimError> {
        self.step_recording(None)
    }

    /// [`Simulation::step`], showing the state at the start of the step (after its control
    /// update) to `observer` if one is given.
    pub fn step_recording(&mut self, observer: Option<&mut dyn Observer>) -> std::result::Result<(), SimError> {
        self.step_spanning(observer, 1)
    }

    /// One step over `span` steps of `dt`.
    pub(super) fn step_spanning(
        &mut self,
        observer: Option<&mut dyn Observer>,
        span: usize,
    ) -> std::result::Result<(), SimError> {
        let p = &self.plant;
        finite("robot.q", &p.q, p.t)?;
        finite("robot.v", &p.v, p.t)?;
        finite("target.q", &p.qt, p.t)?;
        finite("target.v", &p.vt, p.t)?;
        let dt = self.setup.scenario.dt;
        let h = dt * span as f64;
        self.integrator.set_span(span);
        let (mut parts, integrator) = self.parts();
        integrator.begin(&mut parts, observer.is_some())?;
        if let Some(o) = observer {
            o.observe(self);
        }
        let (mut parts, integrator) = self.parts();
        integrator.finish(&mut parts, h)?;
        let p = &mut self.plant;
        normalize4(&mut p.q[3..7]);
        normalize4(&mut p.qt[3..7]);
        self.setup.contact.advance_memory(&self.contacts.records, &mut p.memory, h);
        p.steps += span as u64;
        p.t = p.steps as f64 * dt;
        let n_tips = self.setup.contact.tips.len();
        for (tally, rec) in self.non_tip.iter_mut().zip(&self.contacts.records[n_tips..]) {
            tally.count(rec, p.t, span as u64);
        }
        self.supervise();
        Ok(())
    }
}

fn normalize4(q: &mut [f64]) {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    q.iter_mut().for_each(|x| *x /= n);
}
