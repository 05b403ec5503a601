//! Tangential friction: regularized Coulomb, or stick-slip with a tangential spring (bristle)
//! memory. The friction force never leaves the cone `|F_t| <= mu F_n`.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Friction law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum FrictionLaw {
    /// `F_t = -mu F_n tanh(|v_t| / v_s) v_t / |v_t|` (always kinetic for `|v_t| >> v_s`).
    Regularized {
        /// Friction coefficient `mu` [-] (default 0.08: calibrated so that the paper's PPASMC
        /// deceleration, -0.0177 deg/s^2, is reproduced; see docs/reproduction.md).
        mu: f64,
        /// Regularization speed `v_s` [m/s] (default 1e-3, against ~0.1 m/s of sliding).
        speed: f64,
    },
    /// Elastic-plastic bristle: a tangential spring `k_t` with damper `c_t` on the deflection
    /// `z`; while `|k_t z + c_t v_t| <= mu_s F_n` the tip sticks, beyond it slips with
    /// `|F_t| = mu_k F_n` opposing the slip, and the deflection is projected back onto the
    /// kinetic cone; a slipping tip sticks again only once its slip speed drops below
    /// `restick_speed`.
    StickSlip {
        /// Static coefficient `mu_s` [-].
        mu_static: f64,
        /// Kinetic coefficient `mu_k` [-] (`<= mu_s`).
        mu_kinetic: f64,
        /// Tangential stiffness `k_t` [N/m].
        stiffness: f64,
        /// Tangential damping `c_t` [N s/m].
        damping: f64,
        /// Slip speed below which a slipping tip may stick again [m/s] (default 1e-4).
        #[serde(default = "default_restick")]
        restick_speed: f64,
    },
}

fn default_restick() -> f64 {
    1e-4
}

impl Default for FrictionLaw {
    fn default() -> Self {
        FrictionLaw::Regularized { mu: 0.08, speed: 1e-3 }
    }
}

impl FrictionLaw {
    /// Friction force on the tip \[N\] for normal force `fn_` \[N\], tangential slip velocity of the
    /// tip relative to the surface `v_t` [m/s], bristle deflection `z` \[m\] and whether the tip
    /// was slipping at the last step; also returns the deflection rate to integrate (the slip
    /// velocity for the bristle law, zero for the regularized law) and whether the tip slips.
    #[inline]
    pub fn force(&self, fn_: f64, v_t: &Vec3, z: &Vec3, was_slipping: bool) -> (Vec3, Vec3, bool) {
        if fn_ <= 0.0 {
            return (Vec3::zeros(), Vec3::zeros(), false);
        }
        match *self {
            FrictionLaw::Regularized { mu, speed } => {
                let s = v_t.norm();
                if s == 0.0 {
                    return (Vec3::zeros(), Vec3::zeros(), false);
                }
                (-(mu * fn_ * (s / speed).tanh() / s) * v_t, Vec3::zeros(), true)
            }
            FrictionLaw::StickSlip { mu_static, mu_kinetic, stiffness, damping, restick_speed } => {
                let speed = v_t.norm();
                if was_slipping && speed > restick_speed {
                    // sliding: kinetic friction against the slip
                    return (-(mu_kinetic * fn_ / speed) * v_t, *v_t, true);
                }
                let trial = -(stiffness * z + damping * v_t);
                let t = trial.norm();
                if t <= mu_static * fn_ {
                    (trial, *v_t, false)
                } else {
                    // breaking away: kinetic force along the trial direction; the deflection
                    // keeps following the slip and is projected back onto the kinetic cone after
                    // the step
                    (trial * (mu_kinetic * fn_ / t), *v_t, true)
                }
            }
        }
    }

    /// The largest friction coefficient (the cone bound).
    pub fn mu_max(&self) -> f64 {
        match *self {
            FrictionLaw::Regularized { mu, .. } => mu,
            FrictionLaw::StickSlip { mu_static, .. } => mu_static,
        }
    }

    /// After a slipping step, the deflection consistent with the kinetic force.
    pub fn project_deflection(&self, fn_: f64, z: &Vec3) -> Vec3 {
        match *self {
            FrictionLaw::StickSlip { mu_kinetic, stiffness, .. } => {
                let lim = mu_kinetic * fn_.max(0.0) / stiffness;
                let n = z.norm();
                if n > lim && n > 0.0 {
                    z * (lim / n)
                } else {
                    *z
                }
            }
            FrictionLaw::Regularized { .. } => Vec3::zeros(),
        }
    }

    /// Checks the parameters, naming the field at fault.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        match *self {
            FrictionLaw::Regularized { mu, speed } => {
                if !(mu.is_finite() && mu >= 0.0) {
                    return Err(("mu", format!("must be >= 0, got {mu}")));
                }
                if !(speed.is_finite() && speed > 0.0) {
                    return Err(("speed", format!("must be positive, got {speed}")));
                }
            }
            FrictionLaw::StickSlip { mu_static, mu_kinetic, stiffness, damping, restick_speed } => {
                if !(restick_speed.is_finite() && restick_speed >= 0.0) {
                    return Err(("restick_speed", format!("must be >= 0, got {restick_speed}")));
                }
                if !(mu_kinetic.is_finite() && mu_kinetic >= 0.0) {
                    return Err(("mu_kinetic", format!("must be >= 0, got {mu_kinetic}")));
                }
                if !(mu_static.is_finite() && mu_static >= mu_kinetic) {
                    return Err(("mu_static", format!("must be >= mu_kinetic = {mu_kinetic}, got {mu_static}")));
                }
                if !(stiffness.is_finite() && stiffness > 0.0) {
                    return Err(("stiffness", format!("must be positive, got {stiffness}")));
                }
                if !(damping.is_finite() && damping >= 0.0) {
                    return Err(("damping", format!("must be >= 0, got {damping}")));
                }
            }
        }
        Ok(())
    }
}
