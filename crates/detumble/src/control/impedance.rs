//! Impedance force regulation (paper eqs. 8-9) and the exact map from the axial tip adjustment
//! to the effector drive reference.
//!
//! `M_e dx_ddot + C_e dx_dot + K_e dx = F_pr - F_p`: `dx > 0` advances the tips towards the
//! target along the effector axis. The reference reach is `L_ref = L_c(x_c,nom) + dx` and the
//! drive reference its exact inverse `x_c = R0 L / sqrt(l_f^2 - L^2)`, with rates by the chain
//! rule.

use crate::error::{Error, Result};
use crate::robot::EffectorGeometry;
use serde::{Deserialize, Serialize};

/// Impedance parameters (Table 4: `[10 15 10]`; the paper's 0.4 N per side).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpedanceParams {
    /// Virtual mass `M_e` \[kg\].
    pub mass: f64,
    /// Virtual damping `C_e` [N s/m].
    pub damping: f64,
    /// Virtual stiffness `K_e` [N/m].
    pub stiffness: f64,
    /// Desired total normal force of one effector `F_pr` \[N\].
    pub force_ref: f64,
    /// Limits of the adjustment `dx` \[m\].
    pub limits: [f64; 2],
}

impl Default for ImpedanceParams {
    fn default() -> Self {
        ImpedanceParams { mass: 10.0, damping: 15.0, stiffness: 10.0, force_ref: 0.4, limits: [-0.1, 0.1] }
    }
}

impl ImpedanceParams {
    /// Checks positive `M_e`, `K_e`, non-negative `C_e`, ordered limits; names the field.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let bad = |f: &str, r: String| Err(Error::InvalidParameter { field: format!("{prefix}.{f}"), reason: r });
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return bad("mass", format!("must be positive, got {}", self.mass));
        }
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return bad("stiffness", format!("must be positive, got {}", self.stiffness));
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return bad("damping", format!("must be >= 0, got {}", self.damping));
        }
        if !(self.force_ref.is_finite() && self.force_ref >= 0.0) {
            return bad("force_ref", format!("must be >= 0, got {}", self.force_ref));
        }
        if !(self.limits[0] <= 0.0 && self.limits[1] >= 0.0 && self.limits.iter().all(|x| x.is_finite())) {
            return bad("limits", format!("must bracket 0, got {:?}", self.limits));
        }
        Ok(())
    }
}

/// The impedance filter's state.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Impedance {
    /// Parameters.
    pub params: ImpedanceParams,
    /// Adjustment `dx` \[m\].
    pub dx: f64,
    /// Its rate [m/s].
    pub dx_dot: f64,
    /// Its acceleration at the last update [m/s^2].
    pub dx_ddot: f64,
}

impl Impedance {
    /// A filter at rest.
    pub fn new(params: ImpedanceParams) -> Self {
        Impedance { params, ..Default::default() }
    }

    fn accel(&self, dx: f64, dxd: f64, f_measured: f64) -> f64 {
        let p = &self.params;
        (p.force_ref - f_measured - p.damping * dxd - p.stiffness * dx) / p.mass
    }

    /// The acceleration `dx_ddot` [m/s^2] at the current state for the measured force
    /// `f_measured` \[N\] (eq. 8 solved for it); also stored in `dx_ddot`.
    pub fn rate(&mut self, f_measured: f64) -> f64 {
        self.dx_ddot = self.accel(self.dx, self.dx_dot, f_measured);
        self.dx_ddot
    }

    /// Sets the state `(dx, dx_dot)` [m, m/s], stopping it at the limits (`dx` clamped, rate
    /// zeroed there).
    pub fn set_state(&mut self, dx: f64, dx_dot: f64) {
        let [lo, hi] = self.params.limits;
        if dx < lo || dx > hi {
            self.dx = dx.clamp(lo, hi);
            self.dx_dot = 0.0;
        } else {
            self.dx = dx;
            self.dx_dot = dx_dot;
        }
    }

    /// Advances the filter over `dt` \[s\] with the measured force `f_measured` \[N\] held (RK4),
    /// then clamps `dx` to its limits (stopping it there).
    pub fn update(&mut self, f_measured: f64, dt: f64) {
        let (x, v) = (self.dx, self.dx_dot);
        let a1 = self.accel(x, v, f_measured);
        let (x2, v2) = (x + 0.5 * dt * v, v + 0.5 * dt * a1);
        let a2 = self.accel(x2, v2, f_measured);
        let (x3, v3) = (x + 0.5 * dt * v2, v + 0.5 * dt * a2);
        let a3 = self.accel(x3, v3, f_measured);
        let (x4, v4) = (x + dt * v3, v + dt * a3);
        let a4 = self.accel(x4, v4, f_measured);
        self.set_state(x + dt / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4), v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4));
        self.dx_ddot = self.accel(self.dx, self.dx_dot, f_measured);
    }
}

/// Drive reference `(x_c, x_c_dot, x_c_ddot)` and whether it was clamped to the drive range,
/// from the nominal drive schedule `(x_nom, x_nom_dot, x_nom_ddot)` and the adjustment
/// `(dx, dx_dot, dx_ddot)`.
pub fn drive_reference(
    eff: &EffectorGeometry,
    nominal: (f64, f64, f64),
    adjust: (f64, f64, f64),
) -> ((f64, f64, f64), bool) {
    let (r, l) = (eff.r0, eff.finger_length);
    // L(x) and its derivatives along the nominal schedule, plus the adjustment
    let (l0, l_dot, l_ddot) = eff.axial_reach_jet(nominal);
    let big_l = l0 + adjust.0;
    let ld = l_dot + adjust.1;
    let ldd = l_ddot + adjust.2;
    let lo = eff.axial_reach(eff.xc_min);
    let hi = eff.axial_reach(eff.xc_max);
    if big_l <= lo || big_l >= hi {
        let x = if big_l <= lo { eff.xc_min } else { eff.xc_max };
        return ((x, 0.0, 0.0), true);
    }
    // x(L) and its derivatives
    let w = l * l - big_l * big_l;
    let x = r * big_l / w.sqrt();
    let x1 = r * l * l / (w * w.sqrt());
    let x2 = 3.0 * r * l * l * big_l / (w * w * w.sqrt());
    ((x, x1 * ld, x2 * ld * ld + x1 * ldd), false)
}
