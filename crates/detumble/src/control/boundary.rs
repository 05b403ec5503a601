//! Prescribed-performance boundary functions `alpha(t) > 0` with analytic first and second
//! derivatives (paper eqs. 12 and 13).

use serde::{Deserialize, Serialize};

/// A performance boundary: `alpha(t)` and its derivatives. Implement this for your own
/// boundary; it must stay positive for all `t >= 0`.
pub trait Boundary {
    /// `(alpha, d alpha/dt, d^2 alpha/dt^2)` at time `t` \[s\] (alpha in the unit of the error).
    fn eval(&self, t: f64) -> (f64, f64, f64);
}

/// The two boundaries of the paper, as scenario data.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BoundaryFn {
    /// Eq. (12): `alpha = (alpha0 - alpha_inf) exp(-l t) + alpha_inf`, `alpha0 > alpha_inf > 0`, `l > 0`.
    Exponential {
        /// Initial width `alpha0`.
        alpha0: f64,
        /// Final width `alpha_inf`.
        alpha_inf: f64,
        /// Convergence rate `l` [1/s].
        rate: f64,
    },
    /// Eq. (13), the paper's proposal: `alpha = p1 exp(-p2 (t - p3)^2) + p4`, all `p > 0`.
    Gaussian {
        /// Bump height `p1`.
        p1: f64,
        /// Bump sharpness `p2` [1/s^2].
        p2: f64,
        /// Bump centre `p3` \[s\].
        p3: f64,
        /// Floor `p4` (the steady width).
        p4: f64,
    },
}

impl Boundary for BoundaryFn {
    #[inline]
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            BoundaryFn::Exponential { alpha0, alpha_inf, rate } => {
                let g = (alpha0 - alpha_inf) * (-rate * t).exp();
                (g + alpha_inf, -rate * g, rate * rate * g)
            }
            BoundaryFn::Gaussian { p1, p2, p3, p4 } => {
                let d = t - p3;
                let g = p1 * (-p2 * d * d).exp();
                (g + p4, -2.0 * p2 * d * g, g * (4.0 * p2 * p2 * d * d - 2.0 * p2))
            }
        }
    }
}

impl BoundaryFn {
    /// Table 4's arm boundary `p_arm = [0.2, 0.5, 5, 0.1]` (rad).
    pub const PAPER_ARM: BoundaryFn = BoundaryFn::Gaussian { p1: 0.2, p2: 0.5, p3: 5.0, p4: 0.1 };
    /// Table 4's claw (effector) boundary `p_claw = [0.2, 0.2, 20, 0.1]` (m).
    pub const PAPER_CLAW: BoundaryFn = BoundaryFn::Gaussian { p1: 0.2, p2: 0.2, p3: 20.0, p4: 0.1 };

    /// Checks the parameters so that `alpha(t) > 0` for all `t`; names the field at fault.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let pos = |n: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err((n, format!("must be positive and finite, got {x}")))
            }
        };
        match *self {
            BoundaryFn::Exponential { alpha0, alpha_inf, rate } => {
                pos("alpha_inf", alpha_inf)?;
                pos("rate", rate)?;
                if !(alpha0.is_finite() && alpha0 > alpha_inf) {
                    return Err(("alpha0", format!("must exceed alpha_inf = {alpha_inf}, got {alpha0}")));
                }
            }
            BoundaryFn::Gaussian { p1, p2, p3, p4 } => {
                pos("p1", p1)?;
                pos("p2", p2)?;
                pos("p3", p3)?;
                pos("p4", p4)?;
            }
        }
        Ok(())
    }
}
