//! Unilateral compliant normal laws: the force never pulls.

use serde::{Deserialize, Serialize};

/// Normal contact law (penetration `delta` > 0 \[m\], its rate `delta_dot` [m/s]).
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
    /// Hunt-Crossley `F = max(0, k delta^n (1 + a(e) delta_dot / v0))`, with `v0` the approach
    /// speed recorded when the contact began (or `reference_speed` for contacts that begin at
    /// rest). `a(e)` solves the impact's first integral `a - ln(1 + a) = -e a - ln(1 - e a)`,
    /// so an impact rebounds with restitution exactly `e`; its first-order expansion is the
    /// classical `3 (1 - e) / 2` (accurate only near e = 1: it rebounds at 0.83 for e = 0.8).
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
    /// Normal force magnitude \[N\] at penetration `delta` \[m\] and rate `delta_dot` [m/s]
    /// (positive: approaching), for a contact that began with approach speed `v0` [m/s].
    /// Zero when separated and whenever the damper would pull.
    #[inline]
    pub fn force(&self, delta: f64, delta_dot: f64, v0: f64) -> f64 {
        self.force_with(delta, delta_dot, v0, self.damping_factor())
    }

    /// [`NormalLaw::force`] with the Hunt-Crossley factor `a(e)` precomputed by
    /// [`NormalLaw::damping_factor`] (ignored by the linear law).
    #[inline]
    pub fn force_with(&self, delta: f64, delta_dot: f64, v0: f64, a: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        match *self {
            NormalLaw::Linear { stiffness, damping } => (stiffness * delta + damping * delta_dot).max(0.0),
            NormalLaw::HuntCrossley { stiffness, exponent, reference_speed, .. } => {
                let v0 = v0.max(reference_speed);
                let f = stiffness * delta.powf(exponent) * (1.0 + a * delta_dot / v0);
                f.max(0.0)
            }
        }
    }

    /// The Hunt-Crossley damping factor `a(e)` (0 for the linear law and for e = 1): the root
    /// in (0, 1/e) of `a - ln(1 + a) + e a + ln(1 - e a) = 0`, by bisection.
    pub fn damping_factor(&self) -> f64 {
        let NormalLaw::HuntCrossley { restitution: e, .. } = *self else { return 0.0 };
        if e >= 1.0 {
            return 0.0;
        }
        let f = |a: f64| a - a.ln_1p() + e * a + (-e * a).ln_1p();
        // f > 0 near 0 (f ~ a^2 (1 - e^2) / 2 ... > 0) and f -> -inf as a -> 1/e
        let (mut lo, mut hi) = (1e-12, 1.0 / e * (1.0 - 1e-15));
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Checks the parameters, naming the field at fault.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let pos = |name: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err((name, format!("must be positive and finite, got {x}")))
            }
        };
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
