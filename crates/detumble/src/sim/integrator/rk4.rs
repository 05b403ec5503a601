//! Classical RK4 on the closed loop with the controllers held over their period (zero-order
//! hold); quaternions integrate in R^4 and are renormalized after the step.

use super::super::forward::{Rates, Stage};
use super::{sampled_begin, Parts};
use crate::sim::SimError;

/// Stage states and the four stages' rates.
pub(crate) struct Rk4 {
    xq: Vec<f64>,
    xv: Vec<f64>,
    xqt: [f64; 7],
    xvt: [f64; 6],
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    kqt: [[f64; 7]; 4],
    kvt: [[f64; 6]; 4],
}

impl Rk4 {
    /// Buffers for `nq`, `nv` reduced coordinates.
    pub(crate) fn new(nq: usize, nv: usize) -> Self {
        Rk4 {
            xq: vec![0.0; nq],
            xv: vec![0.0; nv],
            xqt: [0.0; 7],
            xvt: [0.0; 6],
            kq: std::array::from_fn(|_| vec![0.0; nq]),
            kv: std::array::from_fn(|_| vec![0.0; nv]),
            kqt: [[0.0; 7]; 4],
            kvt: [[0.0; 6]; 4],
        }
    }

    /// Stage 1 at the step's start (and the control update when due).
    pub(crate) fn begin(&mut self, p: &mut Parts) -> Result<(), SimError> {
        let [kq, ..] = &mut self.kq;
        let [kv, ..] = &mut self.kv;
        sampled_begin(p, kq, kv, &mut self.kqt[0], &mut self.kvt[0])
    }

    /// Stages 2-4 and the weighted sum.
    pub(crate) fn finish(&mut self, p: &mut Parts, dt: f64) -> Result<(), SimError> {
        let t = p.plant.t;
        const C: [f64; 3] = [0.5, 0.5, 1.0];
        for s in 1..4 {
            let h = C[s - 1] * dt;
            let x = &*p.plant;
            for k in 0..x.q.len() {
                self.xq[k] = x.q[k] + h * self.kq[s - 1][k];
            }
            for k in 0..x.v.len() {
                self.xv[k] = x.v[k] + h * self.kv[s - 1][k];
            }
            for k in 0..7 {
                self.xqt[k] = x.qt[k] + h * self.kqt[s - 1][k];
            }
            for k in 0..6 {
                self.xvt[k] = x.vt[k] + h * self.kvt[s - 1][k];
            }
            let stage = Stage { q: &self.xq, v: &self.xv, qt: &self.xqt, vt: &self.xvt };
            let out = Rates { q: &mut self.kq[s], v: &mut self.kv[s], qt: &mut self.kqt[s], vt: &mut self.kvt[s] };
            p.fwd.rates(&stage, &p.plant.memory, p.stage, t, out)?;
        }
        let w = dt / 6.0;
        let x = &mut *p.plant;
        for k in 0..x.q.len() {
            x.q[k] += w * (self.kq[0][k] + 2.0 * self.kq[1][k] + 2.0 * self.kq[2][k] + self.kq[3][k]);
        }
        for k in 0..x.v.len() {
            x.v[k] += w * (self.kv[0][k] + 2.0 * self.kv[1][k] + 2.0 * self.kv[2][k] + self.kv[3][k]);
        }
        for k in 0..7 {
            x.qt[k] += w * (self.kqt[0][k] + 2.0 * self.kqt[1][k] + 2.0 * self.kqt[2][k] + self.kqt[3][k]);
        }
        for k in 0..6 {
            x.vt[k] += w * (self.kvt[0][k] + 2.0 * self.kvt[1][k] + 2.0 * self.kvt[2][k] + self.kvt[3][k]);
        }
        Ok(())
    }
}
