//! The forward pass: from a state to its rates, in named stages like MuJoCo's `mj_forward`:
//! kinematics -> contact -> actuation (held arm commands, drive end stops) -> base hold ->
//! dynamics, plus the control stages (force filter, impedance, references, control laws).
//! It knows nothing of the integrators: they hand it the state to evaluate ([`Stage`]) and
//! where to put the contact records ([`Contacts`]) and the rates ([`Rates`]).

use super::arm::ArmControl;
use super::{finite, Contacts, Control, Setup, SimError, Work};
use crate::contact::{ContactMemory, ContactRecord};
use crate::control::impedance::drive_reference;
use crate::control::reference::Following;
use crate::dynamics::{aba, forward_kinematics, reduced_forward_dynamics};
use crate::math::Force;
use crate::model::Joint;
use crate::robot::ik::{pose_references, PoseJet};

/// A state to evaluate: the robot's reduced `(q, v)` and the target's `(qt, vt)`.
#[derive(Clone, Copy)]
pub(crate) struct Stage<'a> {
    /// Robot reduced configuration.
    pub(crate) q: &'a [f64],
    /// Robot reduced velocity.
    pub(crate) v: &'a [f64],
    /// Target configuration `[x y z qw qx qy qz]` [m, -].
    pub(crate) qt: &'a [f64; 7],
    /// Target velocity `[omega_body; v_body]` [rad/s, m/s].
    pub(crate) vt: &'a [f64; 6],
}

/// Where the rates of a state go: `dq/dt`, `dv/dt` of the robot and the target.
pub(crate) struct Rates<'a> {
    /// Robot configuration rate.
    pub(crate) q: &'a mut [f64],
    /// Robot acceleration.
    pub(crate) v: &'a mut [f64],
    /// Target configuration rate.
    pub(crate) qt: &'a mut [f64; 7],
    /// Target body acceleration `[alpha; a]` [rad/s^2, m/s^2].
    pub(crate) vt: &'a mut [f64; 6],
}

/// The forward pass over a simulation's models, workspaces and controllers.
pub(crate) struct Forward<'a> {
    /// Models and constants.
    pub(crate) setup: &'a Setup,
    /// Kinematics and dynamics workspaces, joint forces.
    pub(crate) work: &'a mut Work,
    /// Arm controllers.
    pub(crate) ctl: &'a mut Control,
}

impl Forward<'_> {
    /// Kinematics of both bodies at `x` (poses and twists into the workspaces).
    pub(crate) fn kinematics(&mut self, x: &Stage) {
        let model = &self.setup.robot.model;
        let w = &mut *self.work;
        let red = model.reduction();
        red.expand_q(x.q, &mut w.q_tree);
        red.expand_v(x.q, x.v, &mut w.v_tree);
        forward_kinematics(model, &mut w.rdata, &w.q_tree, Some(&w.v_tree), None);
        forward_kinematics(&self.setup.target.model, &mut w.tdata, x.qt, Some(x.vt), None);
    }

    /// Contact at the last kinematics: records into `out.records`, the wrenches on the robot's
    /// bodies into `f_robot`, the wrench on the target (world, about the origin) into
    /// `out.wrench` and returned.
    pub(crate) fn contact(&mut self, memory: &ContactMemory, out: &mut Contacts) -> Force {
        let w = &mut *self.work;
        w.f_robot.iter_mut().for_each(|f| *f = Force::ZERO);
        let mut f_target = Force::ZERO;
        self.setup.contact.evaluate(
            &w.rdata.world_from_body,
            &w.rdata.v,
            &w.tdata.world_from_body[0],
            &w.tdata.v[0],
            memory,
            &mut out.records,
            &mut w.f_robot,
            &mut f_target,
        );
        out.wrench = f_target;
        f_target
    }

    /// Actuation at `x`: the arms' held commands, clipped to the actuator limits
    /// (`control.limits`), into `tau`, drive end stops added.
    pub(crate) fn actuation(&mut self, x: &Stage) {
        let eff = &self.setup.robot.effector;
        let lim = self.setup.scenario.control.limits.per_dof();
        for (arm, idx) in self.ctl.arms.iter().zip(&self.setup.robot.arms) {
            for k in 0..8 {
                self.work.tau[idx.dofs[k]] = arm.command[k].clamp(-lim[k], lim[k]);
            }
            let (xc, xd) = (x.q[idx.coords[7]], x.v[idx.dofs[7]]);
            self.work.tau[idx.dofs[7]] += end_stop(xc, xd, eff.xc_min, eff.xc_max);
        }
    }

    /// Base hold at `x`: its wrench into `tau[..6]` (when the scenario holds the base).
    pub(crate) fn base_hold(&mut self, x: &Stage) {
        if let Some(h) = &self.setup.base_hold {
            h.wrench(&x.q[..7], &x.v[..6], x.qt, x.vt, &mut self.work.tau);
        }
    }

    /// Kinematics -> contact -> actuation -> base hold at `x`: fills `f_robot`, `tau`, the
    /// contact records and wrench of `out`; returns the contact wrench on the target.
    pub(crate) fn forces(&mut self, x: &Stage, memory: &ContactMemory, out: &mut Contacts) -> Force {
        self.kinematics(x);
        let f_target = self.contact(memory, out);
        self.work.tau.iter_mut().for_each(|v| *v = 0.0);
        self.actuation(x);
        self.base_hold(x);
        f_target
    }

    /// The target's body acceleration `[alpha; a]` at `(qt, vt)` under the contact wrench `f` (world,
    /// about the origin).
    pub(crate) fn target_acceleration(&mut self, qt: &[f64; 7], vt: &[f64; 6], f: &Force) -> [f64; 6] {
        if let Some(b) = &self.setup.target.free_body {
            return b.acceleration(qt, vt, f);
        }
        let at = aba(&self.setup.target.model, &mut self.work.tdata, qt, vt, &[0.0; 6], Some(std::slice::from_ref(f)));
        std::array::from_fn(|k| at[k])
    }

    /// The whole forward pass at `x` (time `t` [s], for errors): forces, then the robot's and
    /// the target's dynamics and the configuration rates into `out`. Returns the contact
    /// wrench on the target.
    pub(crate) fn rates(
        &mut self,
        x: &Stage,
        memory: &ContactMemory,
        contacts: &mut Contacts,
        t: f64,
        out: Rates,
    ) -> Result<Force, SimError> {
        let f_target = self.forces(x, memory, contacts);
        let model = &self.setup.robot.model;
        let w = &mut *self.work;
        let a = reduced_forward_dynamics(model, &mut w.rdata, x.q, x.v, &w.tau, Some(&w.f_robot))
            .map_err(|source| SimError::Dynamics { t, source })?;
        out.v.copy_from_slice(a.as_slice());
        *out.vt = self.target_acceleration(x.qt, x.vt, &f_target);
        // configuration rates: the base is a free joint, every other reduced coordinate 1-DOF
        Joint::Free.configuration_rate(&x.q[..7], &x.v[..6], &mut out.q[..7]);
        out.q[7..].copy_from_slice(&x.v[6..]);
        Joint::Free.configuration_rate(x.qt, x.vt, out.qt);
        Ok(f_target)
    }

    /// Control update at the start of a period at the current state `x` (time `t`, contact
    /// `records`): force filter, impedance, references, controllers. With `continuous`, the
    /// controllers are linearized (commands and slopes) for the implicit step instead of
    /// advanced, and the filters step over the plant step.
    pub(crate) fn control(&mut self, x: &Stage, records: &[ContactRecord], t: f64, continuous: bool) {
        let sc = &self.setup.scenario;
        let dt = if continuous { sc.dt } else { sc.control.dt };
        let tau_f = sc.control.force_filter;
        for (a, arm) in self.ctl.arms.iter_mut().enumerate() {
            // measured total normal force of this effector, filtered
            let fp = effector_normal_force(records, a);
            arm.force_filtered = if tau_f > 0.0 {
                arm.force_filtered + (1.0 - (-dt / tau_f).exp()) * (fp - arm.force_filtered)
            } else {
                fp
            };
            arm.impedance.update(arm.force_filtered, dt);
        }
        self.control_law(x, t, if continuous { None } else { Some(dt) });
    }

    /// Continuous-time control at `x` (time `t`, contact `records`) without advancing
    /// anything: the force filter's and impedance filter's rates from their present states,
    /// then the references and the linearized laws (commands, slopes, internal-state rates).
    pub(crate) fn control_rates(&mut self, x: &Stage, records: &[ContactRecord], t: f64) {
        let tau_f = self.setup.scenario.control.force_filter;
        for (a, arm) in self.ctl.arms.iter_mut().enumerate() {
            let fp = effector_normal_force(records, a);
            if tau_f > 0.0 {
                arm.force_rate = (fp - arm.force_filtered) / tau_f;
            } else {
                arm.force_filtered = fp;
                arm.force_rate = 0.0;
            }
            arm.impedance.rate(arm.force_filtered);
        }
        self.control_law(x, t, None);
    }

    /// References (impedance-adjusted drive, wrist following, held joints) and the control
    /// laws at `x` and time `t`: `sampled = Some(dt)` runs a zero-order-hold update over `dt`,
    /// `None` linearizes (commands and slopes) for continuous control.
    fn control_law(&mut self, x: &Stage, t: f64, sampled: Option<f64>) {
        let setup = self.setup;
        let eff = &setup.robot.effector;
        let plan = setup.scenario.effector;
        let measured_arm = setup.scenario.control.wrist_on_measured_arm;
        let external = self.ctl.external.is_some();
        let limits = setup.scenario.control.limits.per_dof();
        let (q, v, vt) = (x.q, x.v, x.vt);
        let w = &mut *self.work;
        let wt = &w.tdata.world_from_body[0];
        let dynamics = &mut self.ctl.dynamics;
        if let Some(p) = dynamics.as_mut() {
            p.evaluate(&setup.robot.model, q, v);
        }
        for (a, (arm, idx)) in self.ctl.arms.iter_mut().zip(&setup.robot.arms).enumerate() {
            let adj = (arm.impedance.dx, arm.impedance.dx_dot, arm.impedance.dx_ddot);
            // references: joints 1-4 held (or, undeformable, moving the palm along the hand
            // axis by the approach L(x_sched(t)) - L(xc_initial) plus the impedance adjustment),
            // wrist following, drive
            let release = self.ctl.release;
            let axial = if let Some(r) = &release {
                // releasing: the offset at the trigger, backing off (see `supervisor.rs`)
                r.axial(a, t)
            } else if plan.deformable {
                (0.0, 0.0, 0.0)
            } else {
                let (l0, l1, l2) = eff.axial_reach_jet(setup.xc_schedule.eval(t));
                (l0 - eff.axial_reach(plan.xc_initial) + adj.0, l1 + adj.1, l2 + adj.2)
            };
            for k in 0..4 {
                let g = arm.arm_per_metre[k];
                arm.reference[k] = (arm.hold[k] + g * axial.0, g * axial.1, g * axial.2);
            }
            // the contact patch and its rates (the target's own acceleration neglected)
            let p = setup.target.patch(a, wt, vt);
            let (n, nd, ndd) = (p.normal, p.normal_rate, p.normal_acc);
            if arm.wrist.mode == Following::Full {
                let g = arm.wrist.pose_goal(&n, &nd, &ndd, &p.point, &p.velocity, &p.acceleration, &arm.p_h0, &arm.c0);
                // releasing: the palm goal backs off along the outward face normal (the
                // normal's rate neglected); `b` runs from 0 to -distance
                let (position, velocity, acceleration) = match &release {
                    Some(r) => {
                        let b = r.backoff(t);
                        (g.position - n * b.0, g.velocity - n * b.1, g.acceleration - n * b.2)
                    }
                    None => (g.position, g.velocity, g.acceleration),
                };
                let goal =
                    PoseJet { rotation: g.rotation, omega: g.omega, alpha: g.alpha, position, velocity, acceleration };
                let refs = pose_references(&setup.robot.model, idx, q, &mut arm.full_ref, &goal, &mut w.pose);
                arm.reference[..7].copy_from_slice(&refs);
            } else {
                if measured_arm {
                    arm.wrist.world_from_link4 = w.rdata.world_from_body[idx.joint_bodies[3]].rot;
                }
                let wr = arm.wrist.eval(&n, &nd, &ndd);
                arm.reference[4..7].copy_from_slice(&wr);
            }
            let (drive, drive_floor) = if let Some(r) = &release {
                // releasing: the fingers open on the release's own schedule
                (r.drive(a, t), false)
            } else if plan.deformable {
                let (r, clamped) = drive_reference(eff, setup.xc_schedule.eval(t), adj);
                (r, clamped && r.0 <= eff.xc_min)
            } else {
                ((plan.xc_desired, 0.0, 0.0), false)
            };
            arm.reference[7] = drive;
            // conditional integration: with the impedance adjustment (or the drive reference)
            // at its retreat limit while the force is still above its reference, the force loop
            // has lost authority, and no integral or adaptive state may press the hand harder
            // onto the face: not the drive's, nor joints 1-4's in the direction of `J^T X_h`
            // (`docs/control.md` §4, "Wind-up")
            // (within 1 % of its range: the multi-stage integrators evaluate states just off it)
            let imp = &arm.impedance;
            let [lo, hi] = imp.params.limits;
            let pinned = (imp.dx <= lo + 0.01 * (hi - lo) || drive_floor) && arm.force_filtered > imp.params.force_ref;
            let on = |x: f64| if pinned { x } else { 0.0 };
            if plan.deformable {
                arm.controller.hold_integral(7, on(1.0));
            }
            for k in 0..4 {
                arm.controller.hold_integral(k, on(arm.press_sign[k]));
            }
            if let Some(p) = dynamics.as_mut() {
                p.hand_over(&idx.dofs, arm.controller.as_mut());
            }
            control_arm(arm, idx, q, v, t, sampled, external, &limits);
        }
    }

    /// The closed loop at `x` at time `t` [s] (contact records into `contacts`): kinematics,
    /// contact, base hold, the continuous control laws, and their commands in `tau`. Returns
    /// the contact wrench on the target.
    pub(crate) fn closed_loop(
        &mut self,
        x: &Stage,
        memory: &ContactMemory,
        contacts: &mut Contacts,
        t: f64,
    ) -> Result<Force, SimError> {
        let f_target = self.forces(x, memory, contacts);
        self.control_rates(x, &contacts.records, t);
        for a in &self.ctl.arms {
            finite("robot.command", &a.command, t)?;
        }
        self.actuation(x);
        Ok(f_target)
    }
}

/// The control law of one arm from its references at `(q, v)`: errors, then the linearized
/// law (`sampled = None`) or a zero-order-hold update over `dt` (none with an external
/// controller, which writes the commands afterwards), its commands clipped to the actuator
/// `limits` (a clipped command has zero slopes).
#[allow(clippy::too_many_arguments)]
fn control_arm(
    arm: &mut ArmControl,
    idx: &crate::robot::dual_arm::ArmIndices,
    q: &[f64],
    v: &[f64],
    t: f64,
    sampled: Option<f64>,
    external: bool,
    limits: &[f64; 8],
) {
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
        None => arm.controller.linearize(t, &e, &ed, &xrdd, &mut arm.command, &mut arm.slope_e, &mut arm.slope_edot),
        // an external controller writes the commands afterwards (`external_update`)
        Some(_) if external => {}
        Some(dt) => arm.controller.update(t, dt, &e, &ed, &xrdd, &mut arm.command),
    }
    for k in 0..8 {
        let q = arm.command[k];
        if q.abs() > limits[k] {
            arm.command[k] = q.clamp(-limits[k], limits[k]);
            arm.slope_e[k] = 0.0;
            arm.slope_edot[k] = 0.0;
        }
    }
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
