//! Linearly implicit Euler with the controllers evaluated continuously:
//! `(M + dt D + dt^2 K) dv = dt (Q + tau - h - dt K v)`, where `K = dQ/de` and `D = dQ/de_dot`
//! are the controllers' slopes (the stiff feedback is implicit, contact and base hold
//! explicit), then `q += dt v_new`; the target steps by semi-implicit Euler.

use super::{finite, integrate_reduced_in_place, Parts};
use crate::dynamics::cholesky::{ltdl_in_place, ltdl_solve_in_place};
use crate::dynamics::reduced_dynamics_on_kinematics;
use crate::model::Joint;
use crate::sim::SimError;

/// The implicit system's right-hand side and the configuration increment.
pub(crate) struct LinearlyImplicit {
    rhs: Vec<f64>,
    dq: Vec<f64>,
}

impl LinearlyImplicit {
    /// Buffers for `nv` reduced DOFs.
    pub(crate) fn new(nv: usize) -> Self {
        LinearlyImplicit { rhs: vec![0.0; nv], dq: vec![0.0; nv] }
    }

    /// Forces at the step's start, the continuous control update and its commands.
    pub(crate) fn begin(&mut self, p: &mut Parts) -> Result<(), SimError> {
        let t = p.plant.t;
        let x = p.plant.stage();
        p.fwd.forces(&x, &p.plant.memory, p.step);
        p.fwd.control(&x, &p.step.records, t, true);
        for a in &p.fwd.ctl.arms {
            finite("robot.command", &a.command, t)?;
        }
        p.fwd.actuation(&x);
        Ok(())
    }

    /// The implicit robot step, the target's semi-implicit Euler step, the controllers' advance.
    pub(crate) fn finish(&mut self, p: &mut Parts, dt: f64) -> Result<(), SimError> {
        let t = p.plant.t;
        let f_target = p.step.wrench;
        let (setup, w, s) = (p.fwd.setup, &mut *p.fwd.work, &mut *p.plant);
        let model = &setup.robot.model;
        // the kinematics of this state are in rdata already (from `forces`)
        reduced_dynamics_on_kinematics(model, &mut w.rdata, &s.q, &s.v, Some(&w.f_robot));
        // implicit matrix and right-hand side
        w.rdata.chol_r.as_mut_slice().copy_from_slice(w.rdata.mass_matrix_r.as_slice());
        for (k, x) in self.rhs.iter_mut().enumerate() {
            *x = dt * (w.tau[k] - w.rdata.bias_r[k]);
        }
        for (arm, idx) in p.fwd.ctl.arms.iter().zip(&setup.robot.arms) {
            for k in 0..8 {
                let d = idx.dofs[k];
                w.rdata.chol_r[(d, d)] += dt * arm.slope_edot[k] + dt * dt * arm.slope_e[k];
                self.rhs[d] -= dt * dt * arm.slope_e[k] * s.v[d];
            }
        }
        let tree = model.reduction().dof_tree();
        ltdl_in_place(&mut w.rdata.chol_r, tree).map_err(|source| SimError::Dynamics { t, source })?;
        ltdl_solve_in_place(&w.rdata.chol_r, tree, &mut self.rhs);
        for k in 0..s.v.len() {
            s.v[k] += self.rhs[k];
        }
        // positions with the new velocities: the base on SE(3), the rest additive
        for k in 0..s.v.len() {
            self.dq[k] = dt * s.v[k];
        }
        integrate_reduced_in_place(&mut s.q, &self.dq);
        // target: semi-implicit Euler on its own dynamics
        let at = p.fwd.target_acceleration(&p.plant.qt, &p.plant.vt, &f_target);
        let s = &mut *p.plant;
        let mut vb = [0.0; 6];
        for k in 0..6 {
            s.vt[k] += dt * at[k];
            vb[k] = s.vt[k] * dt;
        }
        let qt0 = s.qt;
        Joint::Free.integrate(&qt0, &vb, &mut s.qt);
        for a in &mut p.fwd.ctl.arms {
            a.controller.advance(dt);
        }
        Ok(())
    }
}
