//! The hand-shaped deformable end-effector (paper Sec. 2.2, eqs. 1-4, Table 1).
//!
//! A drive carriage slides along the hand axis `X_h` at `x_c`; a wheel of radius `R0` on it
//! carries connectors in each finger's dovetail groove, so every finger line passes through
//! the wheel rim point `(x_c, R0)` and the finger opening angle is (corrected eq. 4, erratum
//! E1-E2 of the paper: the printed denominators read `x_c + R0^2`)
//!
//! ```text
//! theta      = atan(R0 / x_c)
//! theta_dot  = -R0 xdot / (x_c^2 + R0^2)
//! theta_ddot = 2 R0 x_c xdot^2 / (x_c^2 + R0^2)^2 - R0 xddot / (x_c^2 + R0^2)
//! ```
//!
//! Three fingers of length `l_f` hinge at the palm origin at azimuths `phi_p` about `X_h`; tip
//! (centre) `p = l_f [cos theta, sin theta cos phi, sin theta sin phi]` in the hand frame, so the
//! axial reach is `L_c = l_f cos theta` and the tip-circle radius `r_c = l_f sin theta`.

use crate::math::Vec3;

/// Geometry and mass properties of one deformable effector. Lengths \[m\], masses \[kg\],
/// inertias [kg m^2], angles \[rad\].
#[derive(Clone, Debug, PartialEq)]
pub struct EffectorGeometry {
    /// Drive wheel radius `R0` \[m\] (paper: 0.2).
    pub r0: f64,
    /// Finger length from hinge to tip centre `l_f` \[m\] (paper: 0.5).
    pub finger_length: f64,
    /// Smallest drive position (fully open) \[m\] (paper Table 1: 0.05).
    pub xc_min: f64,
    /// Largest drive position (closed) \[m\] (Table 1 with erratum E3: 0.2 sqrt 3 = 0.3464).
    pub xc_max: f64,
    /// Finger azimuths about `X_h`, measured from `Y_h` towards `Z_h` \[rad\].
    pub finger_azimuths: [f64; 3],
    /// Radius of the spherical finger tip \[m\] (not in the paper; default 0.025).
    pub tip_radius: f64,
}

impl Default for EffectorGeometry {
    fn default() -> Self {
        EffectorGeometry {
            r0: 0.2,
            finger_length: 0.5,
            xc_min: 0.05,
            xc_max: 0.2 * 3f64.sqrt(),
            finger_azimuths: [90f64.to_radians(), 210f64.to_radians(), 330f64.to_radians()],
            tip_radius: 0.025,
        }
    }
}

impl EffectorGeometry {
    /// Finger opening angle `theta = atan(R0 / x_c)` \[rad\].
    #[inline]
    pub fn theta(&self, xc: f64) -> f64 {
        self.r0.atan2(xc)
    }

    /// `d theta / dt` [rad/s] for drive rate `xc_dot` [m/s] (corrected eq. 4).
    #[inline]
    pub fn theta_dot(&self, xc: f64, xc_dot: f64) -> f64 {
        -self.r0 * xc_dot / (xc * xc + self.r0 * self.r0)
    }

    /// `d^2 theta / dt^2` [rad/s^2] (corrected eq. 4).
    #[inline]
    pub fn theta_ddot(&self, xc: f64, xc_dot: f64, xc_ddot: f64) -> f64 {
        let d = xc * xc + self.r0 * self.r0;
        2.0 * self.r0 * xc * xc_dot * xc_dot / (d * d) - self.r0 * xc_ddot / d
    }

    /// Axial reach of the tip centres along `X_h`, `L_c = l_f cos theta` \[m\].
    #[inline]
    pub fn axial_reach(&self, xc: f64) -> f64 {
        self.finger_length * xc / (xc * xc + self.r0 * self.r0).sqrt()
    }

    /// `(L_c, L_c_dot, L_c_ddot)` [m, m/s, m/s^2] along a drive trajectory `(x_c, x_c_dot,
    /// x_c_ddot)` (chain rule with `dL/dx = l_f R0^2 / q^(3/2)`, `d2L/dx2 = -3 l_f R0^2 x_c /
    /// q^(5/2)`, `q = x_c^2 + R0^2`).
    pub fn axial_reach_jet(&self, x: (f64, f64, f64)) -> (f64, f64, f64) {
        let (xc, xd, xdd) = x;
        let (l, r) = (self.finger_length, self.r0);
        let q = xc * xc + r * r;
        let l1 = l * r * r / (q * q.sqrt());
        let l2 = -3.0 * l * r * r * xc / (q * q * q.sqrt());
        (self.axial_reach(xc), l1 * xd, l2 * xd * xd + l1 * xdd)
    }

    /// Tip-circle radius `r_c = l_f sin theta` \[m\].
    #[inline]
    pub fn tip_circle_radius(&self, xc: f64) -> f64 {
        self.finger_length * self.r0 / (xc * xc + self.r0 * self.r0).sqrt()
    }

    /// `d L_c / d x_c = l_f R0^2 / (x_c^2 + R0^2)^(3/2)` [-].
    #[inline]
    pub fn reach_slope(&self, xc: f64) -> f64 {
        let d = xc * xc + self.r0 * self.r0;
        self.finger_length * self.r0 * self.r0 / (d * d.sqrt())
    }

    /// Exact inverse of [`Self::axial_reach`]: `x_c = R0 L / sqrt(l_f^2 - L^2)` for
    /// `0 < L < l_f` \[m\]; `None` outside that range.
    #[inline]
    pub fn xc_from_reach(&self, reach: f64) -> Option<f64> {
        let l = self.finger_length;
        if reach <= 0.0 || reach >= l || !reach.is_finite() {
            return None;
        }
        Some(self.r0 * reach / (l * l - reach * reach).sqrt())
    }

    /// Tip centre of finger `p` in the hand frame \[m\].
    pub fn tip_position(&self, xc: f64, p: usize) -> Vec3 {
        let th = self.theta(xc);
        let phi = self.finger_azimuths[p];
        self.finger_length * Vec3::new(th.cos(), th.sin() * phi.cos(), th.sin() * phi.sin())
    }

    /// Checks ranges: positive lengths, `0 < xc_min < xc_max`, tip radius smaller than the
    /// finger. Returns the offending field and reason.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let pos = |name: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err((name, format!("must be positive and finite, got {x}")))
            }
        };
        pos("r0", self.r0)?;
        pos("finger_length", self.finger_length)?;
        pos("xc_min", self.xc_min)?;
        pos("tip_radius", self.tip_radius)?;
        if !(self.xc_max.is_finite() && self.xc_max > self.xc_min) {
            return Err(("xc_max", format!("must exceed xc_min = {} m, got {}", self.xc_min, self.xc_max)));
        }
        if self.tip_radius >= self.finger_length {
            return Err((
                "tip_radius",
                format!("{} m is not smaller than the finger length {} m", self.tip_radius, self.finger_length),
            ));
        }
        Ok(())
    }

    /// Checks that `xc` lies in `[xc_min, xc_max]`.
    pub fn check_xc(&self, xc: f64) -> Result<(), String> {
        if xc.is_finite() && xc >= self.xc_min - 1e-12 && xc <= self.xc_max + 1e-12 {
            Ok(())
        } else {
            Err(format!("x_c = {xc} m is outside [{}, {}] m", self.xc_min, self.xc_max))
        }
    }
}
