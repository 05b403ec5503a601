//! The sliding-mode baseline (paper Table 4, "SMC"; its law is not printed, see
//! `docs/control.md`): `s = lambda e + e_dot`,
//! `Q = beta_bar (x_r_ddot + lambda e_dot + k s + epsilon sw(s))` with a fixed model estimate
//! `beta_bar`. With an exact model the closed loop obeys `s_dot = -k s - epsilon sw(s)`.

use super::{JointController, Switching};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// SMC gains for one DOF.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmcGains {
    /// Surface slope `lambda` [1/s] (Table 4: 3).
    pub lambda: f64,
    /// Reaching gain `k` [1/s] (Table 4: 120).
    pub k: f64,
    /// Switching gain `epsilon` [unit/s^2] (Table 4: 0.01).
    pub epsilon: f64,
    /// `sgn` or its boundary-layer saturation (default: saturation, layer 0.01 unit/s).
    pub switching: Switching,
}

impl Default for SmcGains {
    fn default() -> Self {
        SmcGains { lambda: 3.0, k: 120.0, epsilon: 0.01, switching: Switching::Saturation { layer: 0.01 } }
    }
}

impl SmcGains {
    /// Checks `lambda > 0`, `k > 0`, `epsilon >= 0` and the switching layer.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let bad = |f: &str, r: String| Err(Error::InvalidParameter { field: format!("{prefix}.{f}"), reason: r });
        if !(self.lambda.is_finite() && self.lambda > 0.0) {
            return bad("lambda", format!("must be positive, got {}", self.lambda));
        }
        if !(self.k.is_finite() && self.k > 0.0) {
            return bad("k", format!("must be positive, got {}", self.k));
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return bad("epsilon", format!("must be >= 0, got {}", self.epsilon));
        }
        self.switching
            .validate()
            .map_err(|(f, r)| Error::InvalidParameter { field: format!("{prefix}.switching.{f}"), reason: r })
    }

    /// The law for one DOF: returns `(Q, s)` for error `e`, rate `e_dot`, reference
    /// acceleration `xr_ddot` and model estimate `beta_bar`.
    #[inline]
    pub fn law(&self, beta_bar: f64, e: f64, e_dot: f64, xr_ddot: f64) -> (f64, f64) {
        let s = self.lambda * e + e_dot;
        (beta_bar * (xr_ddot + self.lambda * e_dot + self.k * s + self.epsilon * self.switching.apply(s)), s)
    }
}

/// SMC on `n` DOFs with fixed estimates `beta_bar` (e.g. the diagonal of the mass matrix at
/// the initial configuration).
#[derive(Clone, Debug)]
pub struct Smc {
    gains: Vec<SmcGains>,
    beta_bar: Vec<f64>,
    /// Sliding variables of the last update.
    pub s: Vec<f64>,
}

impl Smc {
    /// Validated controller; `prefix` names the scenario table in errors.
    pub fn new(gains: Vec<SmcGains>, beta_bar: Vec<f64>, prefix: &str) -> Result<Self> {
        if gains.len() != beta_bar.len() {
            return Err(Error::DimensionMismatch {
                quantity: format!("{prefix}.beta_bar"),
                expected: gains.len(),
                found: beta_bar.len(),
            });
        }
        for (k, g) in gains.iter().enumerate() {
            g.validate(&format!("{prefix}[{k}]"))?;
        }
        if let Some(k) = beta_bar.iter().position(|b| !(b.is_finite() && *b > 0.0)) {
            return Err(Error::InvalidParameter {
                field: format!("{prefix}.beta_bar[{k}]"),
                reason: format!("must be positive, got {}", beta_bar[k]),
            });
        }
        let n = gains.len();
        Ok(Smc { gains, beta_bar, s: vec![0.0; n] })
    }
}

impl JointController for Smc {
    fn name(&self) -> &'static str {
        "smc"
    }
    fn dofs(&self) -> usize {
        self.gains.len()
    }
    fn linearize(
        &mut self,
        _t: f64,
        e: &[f64],
        e_dot: &[f64],
        xr_ddot: &[f64],
        q: &mut [f64],
        dq_de: &mut [f64],
        dq_dedot: &mut [f64],
    ) {
        for k in 0..self.gains.len() {
            let g = &self.gains[k];
            let (qk, s) = g.law(self.beta_bar[k], e[k], e_dot[k], xr_ddot[k]);
            q[k] = qk;
            self.s[k] = s;
            (dq_de[k], dq_dedot[k]) = g.switching.reaching_slopes(self.beta_bar[k], g.lambda, g.k, g.epsilon, s);
        }
    }
    fn advance(&mut self, _dt: f64) {}
    fn update(&mut self, _t: f64, _dt: f64, e: &[f64], e_dot: &[f64], xr_ddot: &[f64], q: &mut [f64]) {
        for k in 0..self.gains.len() {
            let (qk, s) = self.gains[k].law(self.beta_bar[k], e[k], e_dot[k], xr_ddot[k]);
            q[k] = qk;
            self.s[k] = s;
        }
    }
    fn sliding(&self) -> &[f64] {
        &self.s
    }
}
