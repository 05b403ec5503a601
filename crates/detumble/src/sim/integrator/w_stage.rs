//! The W-methods' shared linear stage (ROS2 and the BDFs): the controllers' feedback slopes as
//! the approximate Jacobian, `W = M + c D + c^2 (K + b_z + c a_z)` factored, and one stage
//! solve with the integral states' correction. `K` and `D` are diagonal, except on the arms
//! whose controller feeds back through the arm's inertia (computed torque), where they are
//! the blocks `K_ij = sqrt(K_p,i K_p,j) M_ij`, `D_ij = sqrt(K_d,i K_d,j) M_ij`: exact for
//! equal gains on the arm's DOFs, symmetric positive semi-definite always.

use super::super::arm::ArmControl;
use super::super::SimError;
use crate::dynamics::cholesky::{ltdl_in_place, ltdl_solve_in_place};
use crate::model::DofTree;
use crate::robot::dual_arm::ArmIndices;
use nalgebra::DMatrix;

/// An arm whose feedback goes through its inertia: its reduced DOFs and `(sqrt(K_p),
/// sqrt(K_d))` of each [1/s, 1/s^0.5].
type InertiaBlock = ([usize; 8], [(f64, f64); 8]);

/// Slopes, the factored `W` and the arms' internal states at the step start with their rates.
pub(crate) struct WStage {
    /// The factor of `W`.
    w_factor: DMatrix<f64>,
    /// The reduced mass matrix in the factor (it may be some steps old: a W-method only needs
    /// an approximate `W`).
    m_w: DMatrix<f64>,
    /// Per DOF: the slope terms `c D + c^2 (K + b_z + c a_z)` in the factor.
    diag_w: Vec<f64>,
    /// The coefficient `c` of the factor [s] (NaN before the first).
    c_w: f64,
    /// Steps since `m_w` was computed.
    pub(crate) m_age: usize,
    /// Per arm: the DOFs and `(sqrt(K_p), sqrt(K_d))` of each if its feedback goes through the
    /// arm's inertia (else `None`).
    blocks: Vec<Option<InertiaBlock>>,
    /// The blocks in the factor.
    blocks_w: Vec<Option<InertiaBlock>>,
    /// Per DOF: `K = dQ/de` [N m/rad; N/m].
    slope_k: Vec<f64>,
    /// Per DOF: `D = dQ/de_dot` [N m s/rad; N s/m].
    slope_d: Vec<f64>,
    /// Per DOF: the integral state's slope `dz_dot/dq`.
    slope_za: Vec<f64>,
    /// Per DOF: the integral state's slope `dz_dot/dv`.
    slope_zb: Vec<f64>,
    /// Per DOF: its integral state as `(arm, internal index)`.
    pub(crate) z_index: Vec<Option<(usize, usize)>>,
    /// Per DOF: the integral state's right-hand side, then its stage increment.
    pub(crate) z_rhs: Vec<f64>,
    /// Per arm: internal states at the step start (`[dx, dx_dot, force_filtered, controller...]`).
    pub(crate) x_start: Vec<Vec<f64>>,
    /// Per arm: their stage-1 rates.
    pub(crate) rate1: Vec<Vec<f64>>,
    /// Per arm: their stage-2 rates (ROS2).
    pub(crate) rate2: Vec<Vec<f64>>,
    /// Per arm: scratch of the internal states' length.
    pub(crate) scratch: Vec<Vec<f64>>,
}

/// Per-arm buffers of each arm's internal-state length.
pub(crate) fn per_arm(arms: &[ArmControl]) -> Vec<Vec<f64>> {
    arms.iter().map(|a| vec![0.0; a.internal_len()]).collect()
}

impl WStage {
    /// Buffers for `nv` reduced DOFs and the arms' internal states.
    pub(crate) fn new(nv: usize, arms: &[ArmControl]) -> Self {
        WStage {
            w_factor: DMatrix::zeros(nv, nv),
            m_w: DMatrix::zeros(nv, nv),
            diag_w: vec![0.0; nv],
            c_w: f64::NAN,
            m_age: 0,
            blocks: vec![None; arms.len()],
            blocks_w: vec![None; arms.len()],
            slope_k: vec![0.0; nv],
            slope_d: vec![0.0; nv],
            slope_za: vec![0.0; nv],
            slope_zb: vec![0.0; nv],
            z_index: vec![None; nv],
            z_rhs: vec![0.0; nv],
            x_start: per_arm(arms),
            rate1: per_arm(arms),
            rate2: per_arm(arms),
            scratch: per_arm(arms),
        }
    }

    /// After a continuous control evaluation: the controllers' slope diagonals `K`, `D` and
    /// integral slopes per DOF, and per arm the internal states (into `x_start`) and their
    /// rates (into `rate1`).
    pub(crate) fn gather_slopes(&mut self, arms: &[ArmControl], indices: &[ArmIndices]) {
        self.slope_k.iter_mut().for_each(|x| *x = 0.0);
        self.slope_d.iter_mut().for_each(|x| *x = 0.0);
        self.slope_za.iter_mut().for_each(|x| *x = 0.0);
        self.slope_zb.iter_mut().for_each(|x| *x = 0.0);
        self.z_index.iter_mut().for_each(|x| *x = None);
        for (a, (arm, idx)) in arms.iter().zip(indices).enumerate() {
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
            // feedback through the arm's inertia: the block replaces the diagonal (a DOF
            // whose command is clipped has no feedback: its slope is 0)
            self.blocks[a] = None;
            if (0..8).all(|k| arm.controller.inertia_feedback(k).is_some()) {
                let gains = std::array::from_fn(|k| match arm.controller.inertia_feedback(k) {
                    Some((kp, kd)) if arm.slope_edot[k] != 0.0 => (kp.sqrt(), kd.sqrt()),
                    _ => (0.0, 0.0),
                });
                for d in idx.dofs {
                    self.slope_k[d] = 0.0;
                    self.slope_d[d] = 0.0;
                }
                self.blocks[a] = Some((idx.dofs, gains));
            }
            arm.internal_state(&mut self.x_start[a]);
            arm.internal_rate(&mut self.rate1[a]);
        }
    }

    /// The slope terms of DOF `d` on `W`'s diagonal for coefficient `c` [s].
    fn diag_term(&self, d: usize, c: f64) -> f64 {
        let (za, zb) = (self.slope_za[d], self.slope_zb[d]);
        c * self.slope_d[d] + c * c * (self.slope_k[d] + zb + c * za)
    }

    /// Factors `W = M + c D + c^2 (K + b_z + c a_z)` (`m`: the reduced mass matrix, kept for
    /// [`Self::refactor`]; `t`: the time for errors [s]).
    pub(crate) fn factor_w(&mut self, m: &DMatrix<f64>, c: f64, t: f64, tree: &DofTree) -> Result<(), SimError> {
        self.m_w.copy_from(m);
        self.m_age = 0;
        self.refactor(c, t, tree)
    }

    /// Factors `W` again from the kept mass matrix with the present slopes and coefficient `c`.
    pub(crate) fn refactor(&mut self, c: f64, t: f64, tree: &DofTree) -> Result<(), SimError> {
        self.w_factor.as_mut_slice().copy_from_slice(self.m_w.as_slice());
        for d in 0..self.slope_k.len() {
            self.diag_w[d] = self.diag_term(d, c);
            self.w_factor[(d, d)] += self.diag_w[d];
        }
        for (dofs, g) in self.blocks.iter().flatten() {
            for i in 0..8 {
                for j in 0..8 {
                    let (di, dj) = (dofs[i], dofs[j]);
                    let w = c * g[i].1 * g[j].1 + c * c * g[i].0 * g[j].0;
                    self.w_factor[(di, dj)] += w * self.m_w[(di, dj)];
                }
            }
        }
        self.blocks_w.clone_from_slice(&self.blocks);
        self.c_w = c;
        ltdl_in_place(&mut self.w_factor, tree).map_err(|source| {
            self.c_w = f64::NAN;
            SimError::Dynamics { t, source }
        })
    }

    /// Whether the factor was made with coefficient `c` and its slope terms are within `tol`
    /// (relative to that diagonal entry of `W`) of the present slopes'.
    pub(crate) fn fits(&self, c: f64, tol: f64) -> bool {
        self.c_w == c
            && self.blocks_w == self.blocks
            && (0..self.diag_w.len()).all(|d| {
                let now = self.diag_term(d, c);
                (now - self.diag_w[d]).abs() <= tol * (self.m_w[(d, d)] + self.diag_w[d]).abs()
            })
    }

    /// One stage of the linear system with coefficient `c`. On entry `kv` holds `M r_v`, `kq`
    /// holds `r_q` and `z_rhs` the integral states' `r_z` (0 for DOFs without one); on exit
    /// they hold `k_v` from `W k_v = M r_v - c (K + c a_z) r_q - c r_z`, `k_q = r_q + c k_v` and
    /// `k_z = r_z + c (a_z k_q + b_z k_v)`.
    pub(crate) fn solve_w(&mut self, c: f64, kv: &mut [f64], kq: &mut [f64], tree: &DofTree) {
        let nv = kv.len();
        for d in 0..nv {
            kv[d] = kv[d] - c * (self.slope_k[d] + c * self.slope_za[d]) * kq[d] - c * self.z_rhs[d];
        }
        for (dofs, g) in self.blocks_w.iter().flatten() {
            for i in 0..8 {
                let mut s = 0.0;
                for j in 0..8 {
                    s += g[i].0 * g[j].0 * self.m_w[(dofs[i], dofs[j])] * kq[dofs[j]];
                }
                kv[dofs[i]] -= c * s;
            }
        }
        ltdl_solve_in_place(&self.w_factor, tree, kv);
        for d in 0..nv {
            kq[d] += c * kv[d];
            self.z_rhs[d] += c * (self.slope_za[d] * kq[d] + self.slope_zb[d] * kv[d]);
        }
    }
}
