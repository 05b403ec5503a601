//! The prescribed-performance error transformation (paper eqs. 10, 11, 17-20, corrected).
//!
//! With `e = x_r - x`, `h = e / alpha` in `(-delta_L, delta_U)` and
//! `theta = psi(h) = ln((delta_L + h) / (delta_U - h)) / 2`:
//!
//! ```text
//! psi'(h)   = (1/(delta_L + h) + 1/(delta_U - h)) / 2                      > 0
//! psi''(h)  = (1/(delta_U - h)^2 - 1/(delta_L + h)^2) / 2
//! h_dot     = e_dot / alpha - e alpha_dot / alpha^2                      (E9: the paper drops 1/alpha)
//! theta_dot = psi'(h) h_dot
//! theta_ddot = C e_ddot + D                                              (E10: the paper writes e_dot)
//! C = psi'(h) / alpha
//! D = psi''(h) h_dot^2 + psi'(h) (2 alpha_dot^2 e - alpha alpha_ddot e - 2 alpha alpha_dot e_dot) / alpha^3
//! ```
//!
//! At the funnel's edge `psi` diverges. The transform clamps `h` to a margin inside the funnel
//! (`|h| <= margin * delta`), reports it, and so never returns NaN.

use serde::{Deserialize, Serialize};

/// Funnel shape: `-delta_L alpha < e < delta_U alpha`, and the clamp margin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Funnel {
    /// Lower scale `delta_L` > 0 (paper: unspecified; default 1, symmetric).
    pub delta_l: f64,
    /// Upper scale `delta_U` > 0 (default 1).
    pub delta_u: f64,
    /// Clamp `h` to `[-margin delta_L, margin delta_U]` (default 0.95).
    pub margin: f64,
}

impl Default for Funnel {
    fn default() -> Self {
        Funnel { delta_l: 1.0, delta_u: 1.0, margin: 0.95 }
    }
}

/// The transformed error and what the control law needs from it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Transformed {
    /// Normalized error `h = e / alpha` (after clamping).
    pub h: f64,
    /// Transformed error `theta = psi(h)`.
    pub theta: f64,
    /// Its rate.
    pub theta_dot: f64,
    /// `C = psi'(h) / alpha`: `theta_ddot = C e_ddot + D`.
    pub c: f64,
    /// `D`.
    pub d: f64,
    /// Whether `h` was clamped (the error left the margin of the funnel).
    pub clamped: bool,
}

impl Funnel {
    /// Checks `delta_L, delta_U > 0` and `0 < margin < 1`; names the field at fault.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.delta_l.is_finite() && self.delta_l > 0.0) {
            return Err(("delta_l", format!("must be positive, got {}", self.delta_l)));
        }
        if !(self.delta_u.is_finite() && self.delta_u > 0.0) {
            return Err(("delta_u", format!("must be positive, got {}", self.delta_u)));
        }
        if !(self.margin > 0.0 && self.margin < 1.0) {
            return Err(("margin", format!("must be in (0, 1), got {}", self.margin)));
        }
        Ok(())
    }

    /// Whether an error `e` lies strictly inside the funnel of width `alpha`.
    pub fn contains(&self, e: f64, alpha: f64) -> bool {
        let h = e / alpha;
        h > -self.delta_l && h < self.delta_u
    }

    /// Transforms error `e`, its rate `e_dot`, given the boundary `(alpha, alpha_dot, alpha_ddot)`.
    #[inline]
    pub fn transform(&self, e: f64, e_dot: f64, alpha: (f64, f64, f64)) -> Transformed {
        let (a, ad, add) = alpha;
        let (dl, du) = (self.delta_l, self.delta_u);
        let raw = e / a;
        let h = raw.clamp(-self.margin * dl, self.margin * du);
        let clamped = h != raw;
        // at the clamp, use the error consistent with the clamped h
        let e = if clamped { h * a } else { e };
        let (lo, hi) = (dl + h, du - h);
        let theta = 0.5 * (lo / hi).ln();
        let p1 = 0.5 * (1.0 / lo + 1.0 / hi);
        let p2 = 0.5 * (1.0 / (hi * hi) - 1.0 / (lo * lo));
        let h_dot = e_dot / a - e * ad / (a * a);
        let c = p1 / a;
        let d = p2 * h_dot * h_dot + p1 * (2.0 * ad * ad * e - a * add * e - 2.0 * a * ad * e_dot) / (a * a * a);
        Transformed { h, theta, theta_dot: p1 * h_dot, c, d, clamped }
    }
}
