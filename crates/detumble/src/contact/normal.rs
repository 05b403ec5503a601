//! Unilateral compliant normal laws: the force never pulls.

use serde::{Deserialize, Serialize};

/// Normal contact law (penetration `delta` > 0 [m], its rate `delta_dot` [m/s]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum NormalLaw {
    /// Clamped linear spring-damper `F = max(0, k delta + c delta_dot)` for `delta > 0`.
    Linear {
        /// Stiffness `k` [N/m] (default 1e4: 0.04 mm at the 0.4 N target force).
        stiffness: f64,
        /// Damping `c` [N s/m] (default 50).
        damping: f64,
    },
    /// Hunt-Crossley `F = max(0, k delta^n (1 + 3 (1 - e) / 2 * delta_dot / v0))`, with `v0`
    /// the approach speed recorded when the contact began (or `reference_speed` for contacts
    /// that begin at rest), so that an impact rebounds with restitution close to `e`.
    HuntCrossley {
        /// Stiffness `k` [N/m^n].
        stiffness: f64,
        /// Exponent `n` [-] (1.5: Hertz, sphere on a plane).
        exponent: f64,
        /// Coefficient of restitution `e` in (0, 1].
        restitution: f64,
        /// Approach speed used when a contact begins slower than it [m/s].
        reference_speed: f64,
    },
}

impl Default for NormalLaw {
    fn default() -> Self {
        NormalLaw::Linear { stiffness: 1e4, damping: 50.0 }
    }
}

impl NormalLaw {
    /// Normal force magnitude [N] at penetration `delta` [m] and rate `delta_dot` [m/s]
    /// (positive: approaching), for a contact that began with approach speed `v0` [m/s].
    /// Zero when separated and whenever the damper would pull.
    #[inline]
    pub fn force(&self, delta: f64, delta_dot: f64, v0: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        match *self {
            NormalLaw::Linear { stiffness, damping } => (stiffness * delta + damping * delta_dot).max(0.0),
            NormalLaw::HuntCrossley { stiffness, exponent, restitution, reference_speed } => {
                let v0 = v0.max(reference_speed);
                let f = stiffness * delta.powf(exponent) * (1.0 + 1.5 * (1.0 - restitution) * delta_dot / v0);
                f.max(0.0)
            }
        }
    }

    /// Checks the parameters, naming the field at fault.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let pos = |name: &'static str, x: f64| if x.is_finite() && x > 0.0 { Ok(()) } else { Err((name, format!("must be positive and finite, got {x}"))) };
        match *self {
            NormalLaw::Linear { stiffness, damping } => {
                pos("stiffness", stiffness)?;
                if !(damping.is_finite() && damping >= 0.0) {
                    return Err(("damping", format!("must be >= 0, got {damping}")));
                }
            }
            NormalLaw::HuntCrossley { stiffness, exponent, restitution, reference_speed } => {
                pos("stiffness", stiffness)?;
                pos("exponent", exponent)?;
                pos("reference_speed", reference_speed)?;
                if !(restitution > 0.0 && restitution <= 1.0) {
                    return Err(("restitution", format!("must be in (0, 1], got {restitution}")));
                }
            }
        }
        Ok(())
    }
}
