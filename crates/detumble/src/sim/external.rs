//! A user's own joint controller in the loop, in place of the built-in SMC/PPASMC.
//!
//! The guidance layer stays the library's: at every control update the force filter, the
//! impedance loop and the references (wrist following, drive schedule) are computed as for the
//! built-in controllers, and then, instead of the built-in law, an [`ExternalController`] is
//! handed an [`Observation`] (what a real controller measures, plus those references) and
//! writes the 16 commands, which are held over the control period (zero-order hold). Only the
//! sampled integrators (`rk4`, `semi_implicit_euler`) have a control period, so only they
//! accept one.

use super::arm::ArmControl;
use super::{Control, Plant, Setup, SimError, Simulation};
use crate::contact::ContactRecord;
use crate::error::{Error, Result};

/// What a controller sees at a control update, per arm `a` (0: the arm at +y, 1: at -y) and
/// controlled coordinate `k` (0-6: arm joints 1-7 \[rad\]; 7: the effector drive `x_c` \[m\]).
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Time of the update \[s\].
    pub t: f64,
    /// Joint positions `x` [rad; m].
    pub q: [[f64; 8]; 2],
    /// Joint rates `x_dot` [rad/s; m/s].
    pub v: [[f64; 8]; 2],
    /// The guidance layer's references `[x_r, x_r_dot, x_r_ddot]` [rad, rad/s, rad/s^2; m, m/s, m/s^2].
    pub reference: [[[f64; 3]; 8]; 2],
    /// Tracking errors `e = x_r - x` [rad; m] (as the built-in controllers get them).
    pub error: [[f64; 8]; 2],
    /// Tracking-error rates `e_dot = x_r_dot - x_dot` [rad/s; m/s].
    pub error_rate: [[f64; 8]; 2],
    /// The built-in controllers' model estimates of each coordinate's inertia (`beta_bar` of
    /// SMC, `beta_hat(0)` of PPASMC, per `control.beta_estimate`) [kg m^2; kg].
    pub beta: [[f64; 8]; 2],
    /// Filtered total normal force of each effector, the impedance loop's input \[N\].
    pub force_filtered: [f64; 2],
    /// Force on each fingertip (normal plus friction), world frame \[N\]; tips 0-2 on arm 0.
    pub tip_force: Vec<[f64; 3]>,
    /// Normal force magnitude on each fingertip \[N\].
    pub tip_normal_force: Vec<f64>,
    /// Whether each fingertip touches the target.
    pub tip_in_contact: Vec<bool>,
    /// Target pose `[x y z qw qx qy qz]` (world) [m, -].
    pub target_q: [f64; 7],
    /// Target twist `[omega_body; v_body]` (body frame) [rad/s, m/s].
    pub target_v: [f64; 6],
    /// Servicer base pose `[x y z qw qx qy qz]` (world) [m, -].
    pub base_q: [f64; 7],
    /// Servicer base twist `[omega_body; v_body]` (body frame) [rad/s, m/s].
    pub base_v: [f64; 6],
}

impl Observation {
    /// An empty observation for `n_tips` fingertips (allocated once, refilled in place).
    pub fn new(n_tips: usize) -> Self {
        Observation {
            t: 0.0,
            q: [[0.0; 8]; 2],
            v: [[0.0; 8]; 2],
            reference: [[[0.0; 3]; 8]; 2],
            error: [[0.0; 8]; 2],
            error_rate: [[0.0; 8]; 2],
            beta: [[0.0; 8]; 2],
            force_filtered: [0.0; 2],
            tip_force: vec![[0.0; 3]; n_tips],
            tip_normal_force: vec![0.0; n_tips],
            tip_in_contact: vec![false; n_tips],
            target_q: [0.0; 7],
            target_v: [0.0; 6],
            base_q: [0.0; 7],
            base_v: [0.0; 6],
        }
    }
}

/// A joint controller run by the simulation at the control rate.
pub trait ExternalController: Send {
    /// Writes the commands `out[a][k]` (joint torques [N m], drive force \[N\]) for the
    /// observation `obs`; they are held until the next update. An `Err` stops the step with
    /// [`SimError::Controller`].
    fn command(&mut self, obs: &Observation, out: &mut [[f64; 8]; 2]) -> std::result::Result<(), String>;
}

impl Simulation {
    /// Puts `controller` in the loop in place of the built-in one (`None`: back to the
    /// built-in). Needs a sampled integrator (`rk4` or `semi_implicit_euler`).
    pub fn set_external_controller(&mut self, controller: Option<Box<dyn ExternalController>>) -> Result<()> {
        if controller.is_some() && self.setup.scenario.integrator.is_continuous() {
            return Err(Error::InvalidParameter {
                field: "integrator".into(),
                reason: format!(
                    "an external controller runs at the control rate with a zero-order hold, which needs a \
                     sampled integrator (rk4 or semi_implicit_euler), not {:?}",
                    self.setup.scenario.integrator
                ),
            });
        }
        self.ctl.external = controller;
        Ok(())
    }

    /// Whether an external controller is in the loop.
    pub fn has_external_controller(&self) -> bool {
        self.ctl.external.is_some()
    }

    /// The observation of the last control update (refilled at every update while an external
    /// controller is in the loop; filled on demand by [`Simulation::observe_now`]).
    pub fn observation(&self) -> &Observation {
        &self.ctl.observation
    }

    /// Fills [`Simulation::observation`] from the current state (the contact records and
    /// references of the last evaluation) and returns it.
    pub fn observe_now(&mut self) -> &Observation {
        let c = &mut self.ctl;
        fill_observation(&mut c.observation, &c.arms, &self.setup, &self.plant, &self.contacts.records);
        &c.observation
    }
}

/// Fills `obs` from the state `plant`, the contact `records` and the arms' references.
pub(crate) fn fill_observation(
    obs: &mut Observation,
    arms: &[ArmControl],
    setup: &Setup,
    plant: &Plant,
    records: &[ContactRecord],
) {
    let o = obs;
    o.t = plant.t;
    for (a, (arm, idx)) in arms.iter().zip(&setup.robot.arms).enumerate() {
        for k in 0..8 {
            let (r, rd, rdd) = arm.reference[k];
            let (x, xd) = (plant.q[idx.coords[k]], plant.v[idx.dofs[k]]);
            o.q[a][k] = x;
            o.v[a][k] = xd;
            o.reference[a][k] = [r, rd, rdd];
            // as the built-in controllers get them (`control_law`)
            o.error[a][k] = r - x;
            o.error_rate[a][k] = rd - xd;
            o.beta[a][k] = arm.beta[k];
        }
        o.force_filtered[a] = arm.force_filtered;
    }
    // the tips' records (the non-tip shapes' follow them)
    for (k, rec) in records[..setup.contact.tips.len()].iter().enumerate() {
        let f = rec.force_on_tip();
        o.tip_force[k] = [f.x, f.y, f.z];
        o.tip_normal_force[k] = rec.normal_force;
        o.tip_in_contact[k] = rec.in_contact;
    }
    o.target_q = plant.qt;
    o.target_v = plant.vt;
    o.base_q.copy_from_slice(&plant.q[..7]);
    o.base_v.copy_from_slice(&plant.v[..6]);
}

/// At a control update with an external controller: the observation, the controller's
/// commands into the held commands. Without one: nothing.
pub(crate) fn external_update(
    ctl: &mut Control,
    setup: &Setup,
    plant: &Plant,
    records: &[ContactRecord],
) -> std::result::Result<(), SimError> {
    let Some(ext) = ctl.external.as_mut() else { return Ok(()) };
    fill_observation(&mut ctl.observation, &ctl.arms, setup, plant, records);
    let mut out = [[0.0; 8]; 2];
    ext.command(&ctl.observation, &mut out).map_err(|message| SimError::Controller { t: plant.t, message })?;
    for (arm, cmd) in ctl.arms.iter_mut().zip(&out) {
        arm.command = *cmd;
    }
    Ok(())
}
