//! Fixed-step integration of a tree's equations of motion on its configuration manifold.
//!
//! Classical RK4 on the embedded state `(q, v)`: quaternion rates `dq/dt = q * [0, omega]/2`
//! integrate in R^4 and are renormalized once per step, which keeps fourth order (the
//! renormalization moves `q` by O(dt^5)).

use super::{aba, Data};
use crate::configuration::{configuration_rate, normalize};
use crate::math::Force;
use crate::model::Model;

/// Preallocated stage storage for [`Rk4::step`].
#[derive(Clone, Debug)]
pub struct Rk4 {
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    q_stage: Vec<f64>,
    v_stage: Vec<f64>,
}

impl Rk4 {
    /// Stage storage sized for `model`.
    pub fn new(model: &Model) -> Self {
        let (nq, nv) = (model.nq(), model.nv());
        Rk4 {
            kq: std::array::from_fn(|_| vec![0.0; nq]),
            kv: std::array::from_fn(|_| vec![0.0; nv]),
            q_stage: vec![0.0; nq],
            v_stage: vec![0.0; nv],
        }
    }

    /// Advances `(q, v)` by `dt` seconds under constant joint forces `tau` and world-frame
    /// external forces `f_ext` (held over the step), with accelerations from ABA.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &mut [f64],
        v: &mut [f64],
        tau: &[f64],
        f_ext: Option<&[Force]>,
        dt: f64,
    ) {
        const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        for s in 0..4 {
            // stage state: x + c_s dt k_{s-1}
            if s == 0 {
                self.q_stage.copy_from_slice(q);
                self.v_stage.copy_from_slice(v);
            } else {
                let h = C[s] * dt;
                for (k, x) in self.q_stage.iter_mut().enumerate() {
                    *x = q[k] + h * self.kq[s - 1][k];
                }
                for (k, x) in self.v_stage.iter_mut().enumerate() {
                    *x = v[k] + h * self.kv[s - 1][k];
                }
            }
            configuration_rate(model, &self.q_stage, &self.v_stage, &mut self.kq[s]);
            let a = aba(model, data, &self.q_stage, &self.v_stage, tau, f_ext);
            self.kv[s].copy_from_slice(a.as_slice());
        }
        let w = dt / 6.0;
        for (k, x) in q.iter_mut().enumerate() {
            *x += w * (self.kq[0][k] + 2.0 * self.kq[1][k] + 2.0 * self.kq[2][k] + self.kq[3][k]);
        }
        for (k, x) in v.iter_mut().enumerate() {
            *x += w * (self.kv[0][k] + 2.0 * self.kv[1][k] + 2.0 * self.kv[2][k] + self.kv[3][k]);
        }
        normalize(model, q);
    }
}
