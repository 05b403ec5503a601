//! The two-stage Rosenbrock-W method ROS2 (Verwer, Spee, Blom and Hundsdorfer, SIAM J. Sci.
//! Comput. 20, 1999), gamma = 1 + 1/sqrt(2): second order whatever the approximate Jacobian,
//! L-stable in the part it holds. The Jacobian kept is the controllers' feedback,
//! `dQ/dq = -K`, `dQ/dv = -D` (diagonal), so with `W = M + gamma h D + (gamma h)^2 K`
//! (factored once per step): `W k_v = M f_v - gamma h K f_q`, `k_q = f_q + gamma h k_v`, where
//! stage 1 has `f = (v, M^-1 (tau - h))` at `y_n` and stage 2 `f(y_n + h k1) - 2 k1`;
//! `y_n+1 = y_n + h (3/2 k1 + 1/2 k2)` (configurations on the free joints' SE(3)). The
//! target, the impedance and force filters and the adaptive estimates are outside the
//! Jacobian, where the method reduces to Heun's.

use super::super::arm::ArmControl;
use super::super::forward::Stage;
use super::w_stage::WStage;
use super::{integrate_reduced, integrate_reduced_in_place, Parts};
use crate::dynamics::cholesky::{ltdl_in_place, ltdl_solve_in_place};
use crate::dynamics::reduced_dynamics_on_kinematics;
use crate::model::Joint;
use crate::sim::SimError;
use nalgebra::DMatrix;

/// ROS2's stage state, stage vectors and W-stage.
pub(crate) struct Rosenbrock2 {
    /// The shared W-stage.
    pub(crate) w: WStage,
    /// Stage robot configuration.
    pub(crate) xq: Vec<f64>,
    /// Stage robot velocity.
    pub(crate) xv: Vec<f64>,
    /// Stage target configuration.
    pub(crate) xqt: [f64; 7],
    /// Stage target velocity.
    pub(crate) xvt: [f64; 6],
    /// `k1_v`, `k1_q`, `k2_v`, `k2_q` (reduced velocity length).
    pub(crate) kv: [Vec<f64>; 4],
    kvt: [[f64; 6]; 2],
    /// The mass matrix at `y_n`.
    m_start: DMatrix<f64>,
    /// Scratch of the reduced velocity length.
    pub(crate) scratch_nv: Vec<f64>,
}

impl Rosenbrock2 {
    /// Buffers for `nq`, `nv` reduced coordinates and the arms' internal states.
    pub(crate) fn new(nq: usize, nv: usize, arms: &[ArmControl]) -> Self {
        Rosenbrock2 {
            w: WStage::new(nv, arms),
            xq: vec![0.0; nq],
            xv: vec![0.0; nv],
            xqt: [0.0; 7],
            xvt: [0.0; 6],
            kv: std::array::from_fn(|_| vec![0.0; nv]),
            kvt: [[0.0; 6]; 2],
            m_start: DMatrix::zeros(nv, nv),
            scratch_nv: vec![0.0; nv],
        }
    }

    /// Stage 1's closed-loop evaluation at `y_n`.
    pub(crate) fn begin(&mut self, p: &mut Parts) -> Result<(), SimError> {
        let t = p.plant.t;
        let x = p.plant.stage();
        p.fwd.closed_loop(&x, &p.plant.memory, p.step, t)?;
        Ok(())
    }

    /// The rest of the step of length `h` [s].
    pub(crate) fn finish(&mut self, p: &mut Parts, h: f64) -> Result<(), SimError> {
        const GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;
        let t = p.plant.t;
        let gh = GAMMA * h;
        let nv = p.plant.v.len();
        let f_target = p.step.wrench;
        let setup = p.fwd.setup;
        let model = &setup.robot.model;
        let tree = model.reduction().dof_tree();
        let clamp_counts: [u64; 2] = std::array::from_fn(|a| p.fwd.ctl.arms[a].controller.clamp_events());
        self.w.gather_slopes(&p.fwd.ctl.arms, &setup.robot.arms);
        {
            let (wk, s) = (&mut *p.fwd.work, &*p.plant);
            reduced_dynamics_on_kinematics(model, &mut wk.rdata, &s.q, &s.v, Some(&wk.f_robot));
            // M_n is needed again at stage 2, after the stage's dynamics overwrote it
            self.m_start.as_mut_slice().copy_from_slice(wk.rdata.mass_matrix_r.as_slice());
            self.w.factor_w(&wk.rdata.mass_matrix_r, gh, t, tree)?;
            // k1: kv[0] (velocity part), kv[1] (configuration part, tangent), z in z_rhs:
            // M r_v = tau - h, r_q = v, r_z = z_dot
            for d in 0..nv {
                self.kv[0][d] = wk.tau[d] - wk.rdata.bias_r[d];
                self.kv[1][d] = s.v[d];
                self.w.z_rhs[d] = self.w.z_index[d].map_or(0.0, |(a, i)| self.w.rate1[a][i]);
            }
        }
        {
            let [k0, k1, ..] = &mut self.kv;
            self.w.solve_w(gh, k0, k1, tree);
        }
        for d in 0..nv {
            if let Some((a, i)) = self.w.z_index[d] {
                self.w.rate1[a][i] = self.w.z_rhs[d];
            }
        }
        self.kvt[0] = p.fwd.target_acceleration(&p.plant.qt, &p.plant.vt, &f_target);
        // ---- stage state y_n + h k1
        let s = &*p.plant;
        for d in 0..nv {
            self.scratch_nv[d] = h * self.kv[1][d];
        }
        integrate_reduced(&s.q, &self.scratch_nv, &mut self.xq);
        let mut step = [0.0; 6];
        for d in 0..nv {
            self.xv[d] = s.v[d] + h * self.kv[0][d];
        }
        for k in 0..6 {
            step[k] = h * s.vt[k];
            self.xvt[k] = s.vt[k] + h * self.kvt[0][k];
        }
        Joint::Free.integrate(&s.qt, &step, &mut self.xqt);
        for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
            let x = &mut self.w.scratch[a];
            for k in 0..x.len() {
                x[k] = self.w.x_start[a][k] + h * self.w.rate1[a][k];
            }
            arm.set_internal_state(x);
        }
        // ---- stage 2 at t + h
        let stage = Stage { q: &self.xq, v: &self.xv, qt: &self.xqt, vt: &self.xvt };
        let f_target2 = p.fwd.closed_loop(&stage, &p.plant.memory, p.stage, t + h)?;
        {
            let wk = &mut *p.fwd.work;
            reduced_dynamics_on_kinematics(model, &mut wk.rdata, &self.xq, &self.xv, Some(&wk.f_robot));
            wk.rdata.chol_r.as_mut_slice().copy_from_slice(wk.rdata.mass_matrix_r.as_slice());
            ltdl_in_place(&mut wk.rdata.chol_r, tree).map_err(|source| SimError::Dynamics { t: t + h, source })?;
            for d in 0..nv {
                self.scratch_nv[d] = wk.tau[d] - wk.rdata.bias_r[d];
            }
            ltdl_solve_in_place(&wk.rdata.chol_r, tree, &mut self.scratch_nv);
        }
        // f2 = f(y_s) - 2 k1: velocity part into scratch, configuration part into kv[3]
        for d in 0..nv {
            self.scratch_nv[d] -= 2.0 * self.kv[0][d];
            self.kv[3][d] = self.xv[d] - 2.0 * self.kv[1][d];
        }
        // internal states: k2 = f(y_s) - 2 k1 (plus the implicit correction of z below)
        for (a, arm) in p.fwd.ctl.arms.iter().enumerate() {
            let r2 = &mut self.w.scratch[a];
            arm.internal_rate(r2);
            for k in 0..r2.len() {
                self.w.rate2[a][k] = r2[k] - 2.0 * self.w.rate1[a][k];
            }
        }
        // k2 with M r_v = M_n f2_v, r_q = f2_q, r_z = f2_z
        for i in 0..nv {
            let mut s = 0.0;
            for j in 0..nv {
                s += self.m_start[(i, j)] * self.scratch_nv[j];
            }
            self.kv[2][i] = s;
            self.w.z_rhs[i] = self.w.z_index[i].map_or(0.0, |(a, k)| self.w.rate2[a][k]);
        }
        {
            let [_, _, k2, k3] = &mut self.kv;
            self.w.solve_w(gh, k2, k3, tree);
        }
        for d in 0..nv {
            if let Some((a, i)) = self.w.z_index[d] {
                self.w.rate2[a][i] = self.w.z_rhs[d];
            }
        }
        self.kvt[1] = p.fwd.target_acceleration(&self.xqt, &self.xvt, &f_target2);
        // ---- combine: y_n+1 = y_n + h (3/2 k1 + 1/2 k2); Heun's for the explicit parts
        let s = &mut *p.plant;
        for d in 0..nv {
            self.scratch_nv[d] = h * (1.5 * self.kv[1][d] + 0.5 * self.kv[3][d]);
            s.v[d] += h * (1.5 * self.kv[0][d] + 0.5 * self.kv[2][d]);
        }
        integrate_reduced_in_place(&mut s.q, &self.scratch_nv);
        for k in 0..6 {
            step[k] = 0.5 * h * (s.vt[k] + self.xvt[k]);
            s.vt[k] += 0.5 * h * (self.kvt[0][k] + self.kvt[1][k]);
        }
        let qt0 = s.qt;
        Joint::Free.integrate(&qt0, &step, &mut s.qt);
        for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
            let x = &mut self.w.scratch[a];
            for k in 0..x.len() {
                x[k] = self.w.x_start[a][k] + h * (1.5 * self.w.rate1[a][k] + 0.5 * self.w.rate2[a][k]);
            }
            arm.set_internal_state(x);
            arm.controller.set_clamp_events(clamp_counts[a]);
        }
        Ok(())
    }
}
