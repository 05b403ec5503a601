//! Computed torque, the textbook baseline: inverse-dynamics feed-forward with PD feedback on
//! the same errors `e = x_r - x` the sliding-mode laws use (`docs/control.md`):
//!
//! ```text
//! u   = x_r_ddot + K_d e_dot + K_p e              (per DOF, K_p = omega_n^2, K_d = 2 zeta omega_n)
//! Q   = M(q) u + h(q, v)                          (M, h: this arm's rows of the reduced dynamics)
//! dQ_k/de_k = M_kk K_p,k,  dQ_k/de_dot_k = M_kk K_d,k      (the slopes, exact on the diagonal)
//! ```
//!
//! With the exact model (`M x_ddot + h = Q`) the closed loop is `e_ddot + K_d e_dot + K_p e = 0`
//! per DOF. `M` is the block of this arm's DOFs and `h` their bias (velocity-product terms) at
//! the state of the update, handed over by the simulation through
//! [`JointController::set_dynamics`] because the controller asks for them
//! ([`JointController::needs_dynamics`]); the coupling to the floating base, the other arm and
//! the contact forces is left to the feedback. Memoryless: no internal state.

use super::{ArmDynamics, JointController};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Computed-torque gains for one DOF.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CtGains {
    /// Natural frequency `omega_n` of the error dynamics [rad/s] (default 20).
    pub omega_n: f64,
    /// Damping ratio `zeta` [-] (default 1, critical).
    pub zeta: f64,
}

impl Default for CtGains {
    /// `omega_n = 20 rad/s`, `zeta = 1`: `K_p = 400 1/s^2`, close to the SMC baseline's static
    /// stiffness `lambda k = 360 1/s^2` (so the contact reaction leaves the same small steady
    /// errors), critically damped, and 6x slower than SMC's fast pole `k = 120 1/s`, which keeps
    /// the modes the block model misses (base and other-arm coupling) well inside what the
    /// 1 kHz sampled controller resolves.
    fn default() -> Self {
        CtGains { omega_n: 20.0, zeta: 1.0 }
    }
}

impl CtGains {
    /// Proportional gain `K_p = omega_n^2` [1/s^2].
    pub fn kp(&self) -> f64 {
        self.omega_n * self.omega_n
    }

    /// Derivative gain `K_d = 2 zeta omega_n` [1/s].
    pub fn kd(&self) -> f64 {
        2.0 * self.zeta * self.omega_n
    }

    /// Checks `omega_n > 0` and `zeta > 0`; `prefix` names the scenario table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        for (name, x) in [("omega_n", self.omega_n), ("zeta", self.zeta)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::InvalidParameter {
                    field: format!("{prefix}.{name}"),
                    reason: format!("must be positive, got {x}"),
                });
            }
        }
        Ok(())
    }
}

/// Computed torque on `n` DOFs, with the last dynamics handed over by the simulation.
#[derive(Clone, Debug)]
pub struct ComputedTorque {
    gains: Vec<CtGains>,
    /// The arm's mass-matrix block, row-major `n x n` [kg m^2, kg m, kg].
    mass: Vec<f64>,
    /// The arm's bias forces `h` [N m; N].
    bias: Vec<f64>,
    /// PD-corrected accelerations `u` of the last update [rad/s^2; m/s^2].
    u: Vec<f64>,
    /// Logged error combination `e_dot + (K_p / K_d) e` of the last update.
    s: Vec<f64>,
}

impl ComputedTorque {
    /// Validated controller whose inertia is `diag(beta)` (and bias 0) until the first
    /// [`JointController::set_dynamics`]; `prefix` names the scenario table in errors.
    pub fn new(gains: Vec<CtGains>, beta: &[f64], prefix: &str) -> Result<Self> {
        let n = gains.len();
        if beta.len() != n {
            return Err(Error::DimensionMismatch {
                quantity: format!("{prefix}.beta"),
                expected: n,
                found: beta.len(),
            });
        }
        for (k, g) in gains.iter().enumerate() {
            g.validate(&format!("{prefix}[{k}]"))?;
        }
        if let Some(k) = beta.iter().position(|b| !(b.is_finite() && *b > 0.0)) {
            return Err(Error::InvalidParameter {
                field: format!("{prefix}.beta[{k}]"),
                reason: format!("must be positive, got {}", beta[k]),
            });
        }
        let mut mass = vec![0.0; n * n];
        for k in 0..n {
            mass[k * n + k] = beta[k];
        }
        Ok(ComputedTorque { gains, mass, bias: vec![0.0; n], u: vec![0.0; n], s: vec![0.0; n] })
    }

    /// The law into `q` (and `u`, `s`).
    fn law(&mut self, e: &[f64], e_dot: &[f64], xr_ddot: &[f64], q: &mut [f64]) {
        let n = self.gains.len();
        for k in 0..n {
            let g = &self.gains[k];
            let (kp, kd) = (g.kp(), g.kd());
            self.u[k] = xr_ddot[k] + kd * e_dot[k] + kp * e[k];
            self.s[k] = e_dot[k] + kp / kd * e[k];
        }
        for k in 0..n {
            let row = &self.mass[k * n..(k + 1) * n];
            q[k] = row.iter().zip(&self.u).map(|(m, u)| m * u).sum::<f64>() + self.bias[k];
        }
    }
}

impl JointController for ComputedTorque {
    fn name(&self) -> &'static str {
        "computed_torque"
    }
    fn dofs(&self) -> usize {
        self.gains.len()
    }
    fn needs_dynamics(&self) -> bool {
        true
    }
    /// Copies the block and bias (their sizes must be `n x n` and `n`; other sizes are ignored).
    fn set_dynamics(&mut self, dynamics: &ArmDynamics<'_>) {
        let n = self.gains.len();
        if dynamics.mass.len() == n * n && dynamics.bias.len() == n {
            self.mass.copy_from_slice(dynamics.mass);
            self.bias.copy_from_slice(dynamics.bias);
        }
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
        self.law(e, e_dot, xr_ddot, q);
        let n = self.gains.len();
        for k in 0..n {
            let m = self.mass[k * n + k];
            dq_de[k] = m * self.gains[k].kp();
            dq_dedot[k] = m * self.gains[k].kd();
        }
    }
    fn inertia_feedback(&self, k: usize) -> Option<(f64, f64)> {
        self.gains.get(k).map(|g| (g.kp(), g.kd()))
    }
    fn advance(&mut self, _dt: f64) {}
    fn update(&mut self, _t: f64, _dt: f64, e: &[f64], e_dot: &[f64], xr_ddot: &[f64], q: &mut [f64]) {
        self.law(e, e_dot, xr_ddot, q);
    }
    fn sliding(&self) -> &[f64] {
        &self.s
    }
}
