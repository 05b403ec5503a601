//! The simulation state as one value: everything a run carries from one plant step to the next
//! (time, robot and target states, the arms' control internals, the contact memory), so a run
//! can be saved, branched and restored.
//!
//! [`Simulation::set_state`] restarts the multistep history (the `bdf2` integrator's first step
//! after it is a ROS2 step, as after a contact event): a state set from outside need not lie on
//! the trajectory that history came from. The sampled integrators (`rk4`,
//! `semi_implicit_euler`) carry no history, so with them a run restored from a state continues
//! bit-identically to the run it was taken from; with any integrator, two runs restored from
//! the same state are bit-identical to each other.

use super::Simulation;
use crate::configuration::check_vector;
use crate::contact::ContactMemory;
use crate::error::{Error, Result};

/// Per-arm control state (the 8 controlled coordinates: joints 1-7 \[rad\], the drive `x_c` \[m\]).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ArmState {
    /// Impedance adjustment `(dx [m], dx_dot [m/s], dx_ddot [m/s^2])`.
    pub impedance: [f64; 3],
    /// Filtered total normal force of the effector \[N\].
    pub force_filtered: f64,
    /// Its rate at the last continuous evaluation [N/s].
    pub force_rate: f64,
    /// The controller's internal states (PPASMC: `[beta_hat (8); f_hat (8)]`; SMC: none).
    pub controller: Vec<f64>,
    /// The controller's funnel clamp-event counter [-].
    pub clamp_events: u64,
    /// Held commands (7 joint torques [N m], drive force \[N\]).
    pub command: [f64; 8],
    /// Current references `(x_r, x_r_dot, x_r_ddot)` per coordinate [rad, rad/s, rad/s^2; m, m/s, m/s^2].
    pub reference: [[f64; 3]; 8],
    /// Tracking errors `e = x_r - x` at the last control update [rad; m].
    pub error: [f64; 8],
    /// Full-pose following: the joint references the next update refines (warm start) \[rad\].
    pub full_ref: [f64; 7],
}

/// The whole state of a [`Simulation`] between two plant steps.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SimState {
    /// Simulated time \[s\] (always `steps * dt`).
    pub t: f64,
    /// Plant steps taken [-].
    pub steps: u64,
    /// Robot reduced configuration (free base `[x y z qw qx qy qz]` [m, -], then the joints).
    pub q: Vec<f64>,
    /// Robot reduced velocity (base `[omega_body; v_body]` [rad/s, m/s], then the joints).
    pub v: Vec<f64>,
    /// Target configuration `[x y z qw qx qy qz]` [m, -].
    pub qt: [f64; 7],
    /// Target velocity `[omega_body; v_body]` [rad/s, m/s].
    pub vt: [f64; 6],
    /// Per-arm control state (two arms).
    pub arms: Vec<ArmState>,
    /// Per-tip contact history.
    pub memory: ContactMemory,
    /// Which tips touched at the last step (bit k: tip k).
    pub contact_mask: u64,
}

impl Simulation {
    /// The current state (a copy).
    pub fn state(&self) -> SimState {
        let mut s = SimState {
            q: vec![0.0; self.plant.q.len()],
            v: vec![0.0; self.plant.v.len()],
            arms: (self.ctl.arms.iter())
                .map(|a| ArmState { controller: vec![0.0; a.controller.internal_len()], ..Default::default() })
                .collect(),
            memory: self.plant.memory.clone(),
            ..Default::default()
        };
        self.state_into(&mut s);
        s
    }

    /// [`Simulation::state`] into `s`, which must have its shape (as made by `state`): no
    /// allocation (the record thread's copies, `pipeline.rs`).
    pub(crate) fn state_into(&self, s: &mut SimState) {
        s.t = self.plant.t;
        s.steps = self.plant.steps;
        s.q.copy_from_slice(&self.plant.q);
        s.v.copy_from_slice(&self.plant.v);
        s.qt = self.plant.qt;
        s.vt = self.plant.vt;
        for (o, a) in s.arms.iter_mut().zip(&self.ctl.arms) {
            o.impedance = [a.impedance.dx, a.impedance.dx_dot, a.impedance.dx_ddot];
            o.force_filtered = a.force_filtered;
            o.force_rate = a.force_rate;
            a.controller.internal_state(&mut o.controller);
            o.clamp_events = a.controller.clamp_events();
            o.command = a.command;
            o.reference = a.reference.map(|(x, xd, xdd)| [x, xd, xdd]);
            o.error = a.error;
            o.full_ref = a.full_ref;
        }
        s.memory.clone_from(&self.plant.memory);
        s.contact_mask = self.plant.contact_mask;
    }

    /// Sets the state (as taken by [`Simulation::state`], possibly edited) and restarts the
    /// multistep history. Checks every length and that every number is finite; on error the
    /// simulation is unchanged. The time is `steps * dt`; `t` must agree with it to 1e-9 s.
    pub fn set_state(&mut self, s: &SimState) -> Result<()> {
        check_vector("state.q", &s.q, self.plant.q.len())?;
        check_vector("state.v", &s.v, self.plant.v.len())?;
        check_vector("state.target_q", &s.qt, 7)?;
        check_vector("state.target_v", &s.vt, 6)?;
        if s.arms.len() != self.ctl.arms.len() {
            return Err(Error::DimensionMismatch {
                quantity: "state.arms".into(),
                expected: self.ctl.arms.len(),
                found: s.arms.len(),
            });
        }
        let n_tips = self.plant.memory.impact_speed.len();
        let m = &s.memory;
        for (what, len) in [
            ("impact_speed", m.impact_speed.len()),
            ("deflection", m.deflection.len()),
            ("deflection_rate", m.deflection_rate.len()),
            ("slipping", m.slipping.len()),
        ] {
            if len != n_tips {
                return Err(Error::DimensionMismatch {
                    quantity: format!("state.contact.{what}"),
                    expected: n_tips,
                    found: len,
                });
            }
        }
        check_vector("state.contact.impact_speed", &m.impact_speed, n_tips)?;
        let flat = |v: &[crate::math::Vec3]| v.iter().flat_map(|x| x.iter().copied()).collect::<Vec<f64>>();
        check_vector("state.contact.deflection", &flat(&m.deflection), 3 * n_tips)?;
        check_vector("state.contact.deflection_rate", &flat(&m.deflection_rate), 3 * n_tips)?;
        for (k, (a, arm)) in s.arms.iter().zip(&self.ctl.arms).enumerate() {
            let p = |f: &str| format!("state.arms[{k}].{f}");
            check_vector(&p("controller"), &a.controller, arm.controller.internal_len())?;
            check_vector(&p("impedance"), &a.impedance, 3)?;
            check_vector(&p("force_filter"), &[a.force_filtered, a.force_rate], 2)?;
            check_vector(&p("command"), &a.command, 8)?;
            check_vector(&p("reference"), a.reference.as_flattened(), 24)?;
            check_vector(&p("error"), &a.error, 8)?;
            check_vector(&p("full_ref"), &a.full_ref, 7)?;
        }
        let dt = self.setup.scenario.dt;
        let t = s.steps as f64 * dt;
        let off = (s.t - t).abs();
        if off.is_nan() || off > 1e-9 {
            return Err(Error::InvalidParameter {
                field: "state.t".into(),
                reason: format!("t = {} s does not match steps * dt = {} * {} s = {t} s", s.t, s.steps, dt),
            });
        }
        self.load_state(s);
        self.integrator.restart();
        // what the coarse steps' decision carries from step to step starts afresh too
        (self.gaps_seen.0, self.clamps_seen) = (u64::MAX, u64::MAX);
        Ok(())
    }

    /// Sets the state from `s` (of the shape [`Simulation::state`] makes, its time `steps *
    /// dt`) without checking it and without touching the integrator's history; no allocation.
    pub(crate) fn load_state(&mut self, s: &SimState) {
        self.plant.t = s.steps as f64 * self.setup.scenario.dt;
        self.plant.steps = s.steps;
        self.plant.q.copy_from_slice(&s.q);
        self.plant.v.copy_from_slice(&s.v);
        self.plant.qt = s.qt;
        self.plant.vt = s.vt;
        for (arm, a) in self.ctl.arms.iter_mut().zip(&s.arms) {
            arm.impedance.dx = a.impedance[0];
            arm.impedance.dx_dot = a.impedance[1];
            arm.impedance.dx_ddot = a.impedance[2];
            arm.force_filtered = a.force_filtered;
            arm.force_rate = a.force_rate;
            arm.controller.set_internal_state(&a.controller);
            arm.controller.set_clamp_events(a.clamp_events);
            arm.command = a.command;
            arm.reference = a.reference.map(|[x, xd, xdd]| (x, xd, xdd));
            arm.error = a.error;
            arm.full_ref = a.full_ref;
        }
        self.plant.memory.clone_from(&s.memory);
        self.plant.contact_mask = s.contact_mask;
    }
}
