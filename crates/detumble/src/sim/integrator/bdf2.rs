//! The linearly implicit two-step BDF2 (a W-method: the stage is evaluated at the extrapolated
//! state `y^ = 2 y_n - y_n-1`, `y_n+1 = y^ + D` with
//! `(I - 2/3 h J) D = -2/3 (y_n - y_n-1) + 2/3 h f(y^)`, `J` the controllers' feedback as in
//! ROS2): second order whatever `J`, one evaluation per step. Configurations are differenced in
//! the tangent space at `y_n` (free joints on SE(3)). The explicit parts (target, filters,
//! adaptive estimates) follow the extrapolated BDF2. ROS2 starts it, at the first step and
//! after a contact event (a multistep method must not extrapolate across the kink).

use super::super::arm::ArmControl;
use super::super::forward::Stage;
use super::rosenbrock2::{History, Rosenbrock2};
use super::w_stage::per_arm;
use super::{integrate_reduced, integrate_reduced_in_place, Parts};
use crate::dynamics::{reduced_inverse_dynamics_on_kinematics, reduced_mass_matrix_on_kinematics};
use crate::model::Joint;
use crate::sim::SimError;

/// ROS2 for start-up (its buffers are shared), the history and BDF2's own buffers.
pub(crate) struct Bdf2 {
    ros: Rosenbrock2,
    hist: History,
    /// Per arm: internal states at the current step.
    x_now: Vec<Vec<f64>>,
    /// Per arm: which internal states are in the implicit part.
    implicit: Vec<Vec<bool>>,
    /// Whether the current step is a ROS2 step.
    starting: bool,
    /// Whether the current BDF2 step evaluated its start for the record.
    observed: bool,
    /// Clamp-event counters before that evaluation.
    clamp_counts: [u64; 2],
    /// Steps between fresh mass matrices in `W`.
    refresh: usize,
}

/// Relative change of a slope term on `W`'s diagonal that makes a new factor.
const SLOPE_TOL: f64 = 0.1;

impl Bdf2 {
    /// Buffers for `nq`, `nv` reduced coordinates and the arms' internal states; a fresh mass
    /// matrix in `W` every `refresh` steps.
    pub(crate) fn new(nq: usize, nv: usize, arms: &[ArmControl], refresh: usize) -> Self {
        Bdf2 {
            ros: Rosenbrock2::new(nq, nv, arms),
            hist: History::new(nv, arms),
            x_now: per_arm(arms),
            implicit: arms.iter().map(|a| vec![false; a.internal_len()]).collect(),
            starting: true,
            observed: false,
            clamp_counts: [0; 2],
            refresh: refresh.max(1),
        }
    }

    /// Forgets the history.
    pub(crate) fn restart(&mut self) {
        self.hist.valid = false;
    }

    /// A ROS2 step's first stage, or, for a recorded BDF2 step, the closed loop at the state
    /// itself for the record (changing no state: the clamp counters are restored in `finish`).
    pub(crate) fn begin(&mut self, p: &mut Parts, recording: bool) -> Result<(), SimError> {
        self.starting = !self.hist.valid;
        self.observed = false;
        if self.starting {
            return self.ros.begin(p);
        }
        if recording {
            self.clamp_counts = std::array::from_fn(|a| p.fwd.ctl.arms[a].controller.clamp_events());
            let t = p.plant.t;
            let x = p.plant.stage();
            p.fwd.closed_loop(&x, &p.plant.memory, p.step, t)?;
            self.observed = true;
        }
        Ok(())
    }

    /// The rest of the ROS2 step, or the BDF2 step; then the restart on a contact event.
    pub(crate) fn finish(&mut self, p: &mut Parts, h: f64) -> Result<(), SimError> {
        if self.starting {
            self.ros.finish(p, h, Some(&mut self.hist))?;
        } else {
            if self.observed {
                for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
                    arm.controller.set_clamp_events(self.clamp_counts[a]);
                }
            }
            self.step(p, h)?;
        }
        let mask = p.step.records.iter().enumerate().fold(0u64, |m, (k, r)| m | (u64::from(r.in_contact) << k));
        if mask != p.plant.contact_mask {
            self.hist.valid = false;
            p.plant.contact_mask = mask;
        }
        Ok(())
    }

    /// One BDF2 step of length `h` [s].
    fn step(&mut self, p: &mut Parts, h: f64) -> Result<(), SimError> {
        let t = p.plant.t;
        let c = 2.0 / 3.0 * h;
        let nv = p.plant.v.len();
        let (r, hs) = (&mut self.ros, &mut self.hist);
        let setup = p.fwd.setup;
        let model = &setup.robot.model;
        let tree = model.reduction().dof_tree();
        // ---- the extrapolated state y^ at t + h
        let s = &*p.plant;
        integrate_reduced(&s.q, &hs.dq_prev, &mut r.xq);
        for d in 0..nv {
            r.xv[d] = 2.0 * s.v[d] - hs.v_prev[d];
        }
        Joint::Free.integrate(&s.qt, &hs.dqt_prev, &mut r.xqt);
        for k in 0..6 {
            r.xvt[k] = 2.0 * s.vt[k] - hs.vt_prev[k];
        }
        for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
            let (x, xe) = (&mut self.x_now[a], &mut r.w.scratch[a]);
            arm.internal_state(x);
            for k in 0..x.len() {
                xe[k] = 2.0 * x[k] - hs.x_prev[a][k];
            }
            arm.set_internal_state(xe);
        }
        let stage = Stage { q: &r.xq, v: &r.xv, qt: &r.xqt, vt: &r.xvt };
        let f_target = p.fwd.closed_loop(&stage, &p.plant.memory, p.stage, t + h)?;
        // the step's contact records (for the contact memory and event detection) are those of y^
        p.step.records.copy_from_slice(&p.stage.records);
        p.step.wrench = f_target;
        // slopes and the rates at y^ (x_start: the extrapolated internal states)
        r.w.gather_slopes(&p.fwd.ctl.arms, &setup.robot.arms);
        {
            let wk = &mut *p.fwd.work;
            // the right-hand side with one RNEA and no mass matrix:
            // c (tau - M_r w - h_r) = c (tau - h_r) - 2/3 M_r (v_n - v_n-1), w = (v_n - v_n-1) / c
            let s = &*p.plant;
            for d in 0..nv {
                r.scratch_nv[d] = 2.0 / 3.0 * (s.v[d] - hs.v_prev[d]) / c;
            }
            reduced_inverse_dynamics_on_kinematics(
                model,
                &mut wk.rdata,
                &r.xq,
                &r.xv,
                &r.scratch_nv,
                Some(&wk.f_robot),
                &mut r.kv[0],
            );
            // W: a fresh mass matrix every `refresh` steps, refactored in between only when
            // the controllers' slopes moved (a W-method is second order with any bounded
            // approximation of W, `docs/control.md` §7)
            if r.w.m_age >= self.refresh {
                reduced_mass_matrix_on_kinematics(model, &mut wk.rdata, &r.xq);
                r.w.factor_w(&wk.rdata.mass_matrix_r, c, t + h, tree)?;
            } else if !r.w.fits(c, SLOPE_TOL) {
                r.w.refactor(c, t + h, tree)?;
            }
            r.w.m_age += 1;
            // D = y_n+1 - y^: r_q = -2/3 (u_n - u_n-1) + c v^ (tangent at y_n: u_n = 0,
            // u_n-1 = -dq_prev) in kv[1], M r_v = -2/3 M (v_n - v_n-1) + c (tau - h) in kv[0],
            // r_z = -2/3 (z_n - z_n-1) + c z_dot^
            for d in 0..nv {
                r.kv[1][d] = -2.0 / 3.0 * hs.dq_prev[d] + c * r.xv[d];
                r.kv[0][d] = c * (wk.tau[d] - r.kv[0][d]);
                r.w.z_rhs[d] = r.w.z_index[d]
                    .map_or(0.0, |(a, k)| -2.0 / 3.0 * (self.x_now[a][k] - hs.x_prev[a][k]) + c * r.w.rate1[a][k]);
            }
        }
        {
            let [k0, k1, ..] = &mut r.kv;
            r.w.solve_w(c, k0, k1, tree);
        }
        // ---- the new state
        let s = &mut *p.plant;
        for d in 0..nv {
            hs.v_prev[d] = s.v[d];
            s.v[d] = r.xv[d] + r.kv[0][d];
            hs.dq_prev[d] += r.kv[1][d];
        }
        integrate_reduced_in_place(&mut s.q, &hs.dq_prev);
        let at = p.fwd.target_acceleration(&r.xqt, &r.xvt, &f_target);
        let s = &mut *p.plant;
        for k in 0..6 {
            let vt_new = 4.0 / 3.0 * s.vt[k] - 1.0 / 3.0 * hs.vt_prev[k] + c * at[k];
            hs.dqt_prev[k] = hs.dqt_prev[k] / 3.0 + c * r.xvt[k];
            hs.vt_prev[k] = s.vt[k];
            s.vt[k] = vt_new;
        }
        let qt0 = s.qt;
        Joint::Free.integrate(&qt0, &hs.dqt_prev, &mut s.qt);
        // internal states: explicit BDF2, except the integral states z in the implicit part,
        // z_n+1 = z^ + D_z
        self.implicit.iter_mut().for_each(|v| v.iter_mut().for_each(|b| *b = false));
        for d in 0..nv {
            if let Some((a, k)) = r.w.z_index[d] {
                r.w.rate2[a][k] = 2.0 * self.x_now[a][k] - hs.x_prev[a][k] + r.w.z_rhs[d];
                self.implicit[a][k] = true;
            }
        }
        for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
            let x = &mut r.w.scratch[a];
            let (xn, xp) = (&self.x_now[a], &mut hs.x_prev[a]);
            for k in 0..x.len() {
                x[k] = if self.implicit[a][k] {
                    r.w.rate2[a][k]
                } else {
                    4.0 / 3.0 * xn[k] - 1.0 / 3.0 * xp[k] + c * r.w.rate1[a][k]
                };
            }
            xp.copy_from_slice(xn);
            arm.set_internal_state(x);
        }
        Ok(())
    }
}
