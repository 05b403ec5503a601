//! Semi-implicit (symplectic) Euler with the controllers held over their period (zero-order
//! hold): velocities first, then configurations with the new velocities.

use super::{sampled_begin, Parts};
use crate::model::Joint;
use crate::sim::SimError;

/// Rates at the step's start.
pub(crate) struct Euler {
    kq: Vec<f64>,
    kv: Vec<f64>,
    kqt: [f64; 7],
    kvt: [f64; 6],
}

impl Euler {
    /// Buffers for `nq`, `nv` reduced coordinates.
    pub(crate) fn new(nq: usize, nv: usize) -> Self {
        Euler { kq: vec![0.0; nq], kv: vec![0.0; nv], kqt: [0.0; 7], kvt: [0.0; 6] }
    }

    /// The rates at the step's start (and the control update when due).
    pub(crate) fn begin(&mut self, p: &mut Parts) -> Result<(), SimError> {
        sampled_begin(p, &mut self.kq, &mut self.kv, &mut self.kqt, &mut self.kvt)
    }

    /// `v += dt a`, then `q += dt qdot(v_new)` (robot and target).
    pub(crate) fn finish(&mut self, p: &mut Parts, dt: f64) -> Result<(), SimError> {
        let s = &mut *p.plant;
        for k in 0..s.v.len() {
            s.v[k] += dt * self.kv[k];
        }
        for k in 0..6 {
            s.vt[k] += dt * self.kvt[k];
        }
        Joint::Free.configuration_rate(&s.q[..7], &s.v[..6], &mut self.kq[..7]);
        // reduced coordinate k >= 7 is 1-DOF with velocity index k - 1
        for k in 7..s.q.len() {
            s.q[k] += dt * s.v[k - 1];
        }
        for k in 0..7 {
            s.q[k] += dt * self.kq[k];
        }
        let mut qtd = [0.0; 7];
        Joint::Free.configuration_rate(&s.qt, &s.vt, &mut qtd);
        for k in 0..7 {
            s.qt[k] += dt * qtd[k];
        }
        Ok(())
    }
}
