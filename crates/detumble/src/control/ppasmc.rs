//! Prescribed-performance adaptive sliding-mode control, per DOF (paper eqs. 21-30 as
//! corrected; derivation in `docs/control.md`).
//!
//! Plant (frozen coefficients): `beta x_ddot = Q + f`. With the transform of [`super::ppc`]:
//!
//! ```text
//! s      = lambda theta + theta_dot                          (E12: the paper prints lambda theta_dot)
//! W      = lambda theta_dot + D + C x_r_ddot                 (the paper sets x_r_ddot = 0)
//! Q      = beta_hat / C (W + k s + epsilon sw(s)) - f_hat    (eq. 29)
//! beta_hat_dot = gamma_beta W s     (projected onto [beta_min, beta_max])
//! f_hat_dot    = -gamma_f C s                                (eq. 30; its signs are right)
//! ```
//!
//! With `e_beta = beta_hat - beta`, `e_f = f_hat - f` and the Lyapunov function
//! `V = beta s^2 / 2 + e_beta^2 / (2 gamma_beta) + e_f^2 / (2 gamma_f)` (E16: weighted by the
//! true `beta`), `V_dot = -beta_hat (k s^2 + epsilon s sw(s)) <= 0` while `beta_hat > 0`.
//!
//! **Anti-windup** (`docs/control.md` §4, "Wind-up"). `f_hat` is an integral action (gain
//! `gamma_f / alpha^2` for small errors), so it winds up whenever the loop cannot act on its
//! error. Three guards, all inactive while nothing saturates (the unsaturated law is unchanged
//! to the bit):
//!
//! * actuator limit `|Q| <= Q_max` ([`JointController::set_limits`]): the command is clipped and
//!   `f_hat` is back-calculated, `f_hat_dot += (Q_raw - Q_sat) / T_t` (Astrom & Hagglund,
//!   *PID Controllers: Theory, Design and Tuning*, 1995, integrator windup, back-calculation)
//!   with the tracking time `T_t = sqrt(T_i T_d) = sqrt(K_d / K_i)` of the law's small-error
//!   PID form (`K_d = beta_hat(0) (k + lambda)`, `K_i = gamma_f lambda / alpha_inf^2`), at least
//!   [`MIN_TRACKING_TIME`]; `beta_hat` is frozen while the command is clipped (its gradient is
//!   that of the unsaturated loop);
//! * projection of `f_hat` onto `[-Q_max, Q_max]` (Ioannou & Sun, *Robust Adaptive Control*,
//!   1996, the projection modification): an estimate the actuator cannot realize is useless,
//!   and the set is bounded whatever the excitation;
//! * conditional integration ([`JointController::hold_integral`], Astrom & Hagglund): an outer
//!   loop that has saturated (the impedance adjustment at its retreat limit) stops `f_hat` and
//!   `beta_hat` from pushing the command further in the direction the outer loop can no longer
//!   correct.

use super::boundary::{Boundary, BoundaryFn};
use super::ppc::{Funnel, Transformed};
use super::{JointController, Switching};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Smallest back-calculation tracking time \[s\] (ten 1 kHz control periods, so that the
/// explicit integrators stay well inside their stability limit).
pub const MIN_TRACKING_TIME: f64 = 0.01;

/// PPASMC gains for one DOF.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpasmcGains {
    /// Surface slope `lambda` [1/s] (Table 4: 3).
    pub lambda: f64,
    /// Reaching gain `k` [1/s] (Table 4: 10 for the arm joints, 5 for the effector).
    pub k: f64,
    /// Switching gain `epsilon` [1/s^2] (Table 4: 0.001).
    pub epsilon: f64,
    /// Adaptation gain of `beta_hat`, `gamma_beta` (Table 4 `Gamma_1`: 20 arm, 0.05 effector).
    pub gamma_beta: f64,
    /// Adaptation gain of `f_hat`, `gamma_f` (Table 4 `Gamma_2`: 3 arm, 0.5 effector).
    pub gamma_f: f64,
    /// `sgn` or saturation (default: saturation, layer 0.01 1/s).
    pub switching: Switching,
    /// Feed the reference acceleration forward (`C x_r_ddot` in `W`); the paper sets it to
    /// zero (`false` reproduces that literally).
    pub feedforward: bool,
    /// Projection bounds of `beta_hat` relative to its initial value (default [0.2, 5]).
    pub beta_range: [f64; 2],
}

impl Default for PpasmcGains {
    fn default() -> Self {
        PpasmcGains {
            lambda: 3.0,
            k: 10.0,
            epsilon: 0.001,
            gamma_beta: 20.0,
            gamma_f: 3.0,
            switching: Switching::Saturation { layer: 0.01 },
            feedforward: true,
            beta_range: [0.2, 5.0],
        }
    }
}

impl PpasmcGains {
    /// Table 4's gains for the effector DOF `x_c`.
    pub fn paper_claw() -> Self {
        PpasmcGains { k: 5.0, gamma_beta: 0.05, gamma_f: 0.5, ..Default::default() }
    }

    /// Checks every gain; `prefix` names the scenario table.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let bad = |f: &str, r: String| Err(Error::InvalidParameter { field: format!("{prefix}.{f}"), reason: r });
        for (name, x) in
            [("lambda", self.lambda), ("k", self.k), ("gamma_beta", self.gamma_beta), ("gamma_f", self.gamma_f)]
        {
            if !(x.is_finite() && x > 0.0) {
                return bad(name, format!("must be positive, got {x}"));
            }
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return bad("epsilon", format!("must be >= 0, got {}", self.epsilon));
        }
        let [lo, hi] = self.beta_range;
        if !(lo > 0.0 && lo <= 1.0 && hi >= 1.0 && hi.is_finite()) {
            return bad("beta_range", format!("must satisfy 0 < lo <= 1 <= hi, got [{lo}, {hi}]"));
        }
        self.switching
            .validate()
            .map_err(|(f, r)| Error::InvalidParameter { field: format!("{prefix}.switching.{f}"), reason: r })
    }
}

/// One evaluation of the law for one DOF.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PpasmcLaw {
    /// Command `Q`.
    pub q: f64,
    /// Sliding variable `s`.
    pub s: f64,
    /// `W = lambda theta_dot + D + C x_r_ddot`.
    pub w: f64,
    /// The transformed error.
    pub transformed: Transformed,
    /// `d beta_hat / dt` before projection.
    pub beta_hat_dot: f64,
    /// `d f_hat / dt`.
    pub f_hat_dot: f64,
}

/// The PPASMC law for one DOF (pure: no state), with boundary value `alpha = (a, a_dot,
/// a_ddot)`, estimates `beta_hat`, `f_hat`. Gains are used as given (no validation), so tests
/// may flip the adaptation signs.
#[inline]
pub fn ppasmc_law(
    g: &PpasmcGains,
    funnel: &Funnel,
    alpha: (f64, f64, f64),
    e: f64,
    e_dot: f64,
    xr_ddot: f64,
    beta_hat: f64,
    f_hat: f64,
) -> PpasmcLaw {
    let tr = funnel.transform(e, e_dot, alpha);
    let s = g.lambda * tr.theta + tr.theta_dot;
    let ff = if g.feedforward { tr.c * xr_ddot } else { 0.0 };
    let w = g.lambda * tr.theta_dot + tr.d + ff;
    let q = beta_hat / tr.c * (w + g.k * s + g.epsilon * g.switching.apply(s)) - f_hat;
    PpasmcLaw { q, s, w, transformed: tr, beta_hat_dot: g.gamma_beta * w * s, f_hat_dot: -g.gamma_f * tr.c * s }
}

/// PPASMC on `n` DOFs with its adaptive estimates (internal state, exposed for logging).
#[derive(Clone, Debug)]
pub struct Ppasmc {
    gains: Vec<PpasmcGains>,
    boundaries: Vec<BoundaryFn>,
    funnel: Funnel,
    beta_min: Vec<f64>,
    beta_max: Vec<f64>,
    /// Current `beta_hat` per DOF.
    pub beta_hat: Vec<f64>,
    /// Current `f_hat` per DOF.
    pub f_hat: Vec<f64>,
    /// Last evaluation per DOF.
    pub last: Vec<PpasmcLaw>,
    /// Number of (DOF, update) pairs whose error was clamped at the funnel margin.
    pub clamp_events: u64,
    s: Vec<f64>,
    /// Actuator limit `Q_max` per DOF (`+inf`: none) [N m; N].
    q_max: Vec<f64>,
    /// Back-calculation tracking time `T_t` per DOF \[s\].
    tracking: Vec<f64>,
    /// `Q_raw - Q_sat` of the last evaluation per DOF (0 unless clipped) [N m; N].
    excess: Vec<f64>,
    /// Conditional-integration hold per DOF (+1: `f_hat` may not raise `Q`, -1: may not lower it, 0: free).
    hold: Vec<f64>,
    /// Per DOF: the first DOF with an identical boundary (their values are computed once per time).
    boundary_group: Vec<usize>,
    /// The last boundary value: `(t [s], group, (alpha, alpha_dot, alpha_ddot))`.
    alpha_cache: (f64, usize, (f64, f64, f64)),
}

impl Ppasmc {
    /// Validated controller with initial estimates `beta0` (`f_hat(0) = 0`); `prefix` names
    /// the scenario table in errors.
    pub fn new(
        gains: Vec<PpasmcGains>,
        boundaries: Vec<BoundaryFn>,
        funnel: Funnel,
        beta0: Vec<f64>,
        prefix: &str,
    ) -> Result<Self> {
        let n = gains.len();
        for (what, len) in [("boundaries", boundaries.len()), ("beta0", beta0.len())] {
            if len != n {
                return Err(Error::DimensionMismatch { quantity: format!("{prefix}.{what}"), expected: n, found: len });
            }
        }
        for (k, g) in gains.iter().enumerate() {
            g.validate(&format!("{prefix}.gains[{k}]"))?;
        }
        for (k, b) in boundaries.iter().enumerate() {
            b.validate().map_err(|(f, r)| Error::InvalidParameter {
                field: format!("{prefix}.boundaries[{k}].{f}"),
                reason: r,
            })?;
        }
        funnel
            .validate()
            .map_err(|(f, r)| Error::InvalidParameter { field: format!("{prefix}.funnel.{f}"), reason: r })?;
        if let Some(k) = beta0.iter().position(|b| !(b.is_finite() && *b > 0.0)) {
            return Err(Error::InvalidParameter {
                field: format!("{prefix}.beta0[{k}]"),
                reason: format!("must be positive, got {}", beta0[k]),
            });
        }
        let tracking = gains
            .iter()
            .zip(&boundaries)
            .zip(&beta0)
            .map(|((g, b), &beta)| {
                let a_inf = b.eval(1e9).0;
                (beta * (g.k + g.lambda) * a_inf * a_inf / (g.gamma_f * g.lambda)).sqrt().max(MIN_TRACKING_TIME)
            })
            .collect();
        let beta_min = beta0.iter().zip(&gains).map(|(b, g)| b * g.beta_range[0]).collect();
        let beta_max = beta0.iter().zip(&gains).map(|(b, g)| b * g.beta_range[1]).collect();
        Ok(Ppasmc {
            gains,
            funnel,
            beta_min,
            beta_max,
            f_hat: vec![0.0; n],
            beta_hat: beta0,
            last: vec![PpasmcLaw::default(); n],
            clamp_events: 0,
            s: vec![0.0; n],
            q_max: vec![f64::INFINITY; n],
            tracking,
            excess: vec![0.0; n],
            hold: vec![0.0; n],
            boundary_group: (0..n).map(|k| (0..=k).find(|&j| boundaries[j] == boundaries[k]).unwrap_or(k)).collect(),
            alpha_cache: (f64::NAN, 0, (0.0, 0.0, 0.0)),
            boundaries,
        })
    }

    /// Checks that the initial errors `e0` lie inside the funnels at `t0` (Theorem 1 needs it);
    /// the error names the DOF.
    pub fn check_initial(&self, t0: f64, e0: &[f64], prefix: &str) -> Result<()> {
        for (k, (&e, b)) in e0.iter().zip(&self.boundaries).enumerate() {
            let a = b.eval(t0).0;
            if !self.funnel.contains(e, a) {
                return Err(Error::InvalidParameter {
                    field: format!("{prefix}.boundaries[{k}]"),
                    reason: format!(
                        "initial error {e:e} lies outside the funnel (-{}, {}) x alpha(0) = {a:e}",
                        self.funnel.delta_l, self.funnel.delta_u
                    ),
                });
            }
        }
        Ok(())
    }

    /// The law of DOF `k` at time `t` [s] from its current estimates: counts a clamp event,
    /// keeps the sliding variable, the evaluation (for `advance`) and the excess over the
    /// actuator limit; returns the evaluation and the saturated command.
    #[inline]
    fn evaluate(&mut self, k: usize, t: f64, e: f64, e_dot: f64, xr_ddot: f64) -> (PpasmcLaw, f64) {
        // DOFs with the same boundary share its value at `t` (same bits as evaluating it again)
        let group = self.boundary_group[k];
        let alpha = if self.alpha_cache.0 == t && self.alpha_cache.1 == group {
            self.alpha_cache.2
        } else {
            let a = self.boundaries[k].eval(t);
            self.alpha_cache = (t, group, a);
            a
        };
        let law = ppasmc_law(&self.gains[k], &self.funnel, alpha, e, e_dot, xr_ddot, self.beta_hat[k], self.f_hat[k]);
        if law.transformed.clamped {
            self.clamp_events += 1;
        }
        self.s[k] = law.s;
        self.last[k] = law;
        let lim = self.q_max[k];
        let q = law.q.clamp(-lim, lim);
        self.excess[k] = if q == law.q { 0.0 } else { law.q - q };
        (law, q)
    }

    /// `d beta_hat / dt` of DOF `k` at the last evaluation: the law's, frozen while the
    /// command is clipped, and held where it would move the command in the held direction
    /// (`dQ/d beta_hat = (Q + f_hat) / beta_hat`; before the projection onto
    /// `[beta_min, beta_max]`).
    #[inline]
    fn beta_rate(&self, k: usize) -> f64 {
        let law = &self.last[k];
        let h = self.hold[k];
        if self.excess[k] != 0.0 || (h != 0.0 && h * law.beta_hat_dot * (law.q + self.f_hat[k]) > 0.0) {
            0.0
        } else {
            law.beta_hat_dot
        }
    }

    /// `d f_hat / dt` of DOF `k` at the last evaluation without the back-calculation: the
    /// law's, held (conditional integration) and projected onto `[-Q_max, Q_max]`.
    #[inline]
    fn f_adapt_rate(&self, k: usize) -> f64 {
        let r = self.last[k].f_hat_dot;
        let h = self.hold[k];
        // Q = ... - f_hat: f_hat falling raises Q
        if (h > 0.0 && r < 0.0) || (h < 0.0 && r > 0.0) {
            return 0.0;
        }
        let (f, m) = (self.f_hat[k], self.q_max[k]);
        if (f >= m && r > 0.0) || (f <= -m && r < 0.0) {
            return 0.0;
        }
        r
    }

    /// The back-calculation rate of `f_hat` of DOF `k`, `(Q_raw - Q_sat) / T_t` (0 unless clipped).
    #[inline]
    fn f_back_rate(&self, k: usize) -> f64 {
        self.excess[k] / self.tracking[k]
    }

    /// The back-calculation tracking time `T_t` of DOF `k` \[s\].
    pub fn tracking_time(&self, k: usize) -> f64 {
        self.tracking[k]
    }

    /// The actuator limit of DOF `k` (`+inf`: none) [N m; N].
    pub fn limit(&self, k: usize) -> f64 {
        self.q_max[k]
    }

    /// The boundary of DOF `k`.
    pub fn boundary(&self, k: usize) -> &BoundaryFn {
        &self.boundaries[k]
    }
}

impl JointController for Ppasmc {
    fn name(&self) -> &'static str {
        "ppasmc"
    }
    fn dofs(&self) -> usize {
        self.gains.len()
    }
    /// Computes `Q` and its slopes. The slopes are the law's small-error limit,
    /// `dQ/de ~ beta_hat (k + eps sw') lambda` and `dQ/de_dot ~ beta_hat (lambda + k + eps sw')`
    /// (for `|h| << 1`, `alpha_dot ~ 0`): they only stabilize the implicit step, the command
    /// itself is exact.
    fn linearize(
        &mut self,
        t: f64,
        e: &[f64],
        e_dot: &[f64],
        xr_ddot: &[f64],
        q: &mut [f64],
        dq_de: &mut [f64],
        dq_dedot: &mut [f64],
    ) {
        for k in 0..self.gains.len() {
            let bh = self.beta_hat[k];
            let (law, qk) = self.evaluate(k, t, e[k], e_dot[k], xr_ddot[k]);
            q[k] = qk;
            let g = &self.gains[k];
            (dq_de[k], dq_dedot[k]) = if self.excess[k] != 0.0 {
                // clipped: the command no longer depends on the errors
                (0.0, 0.0)
            } else {
                g.switching.reaching_slopes(bh, g.lambda, g.k, g.epsilon, law.s)
            };
        }
    }

    /// The commands of `linearize` (without the slopes), then `advance(dt)`.
    fn update(&mut self, t: f64, dt: f64, e: &[f64], e_dot: &[f64], xr_ddot: &[f64], q: &mut [f64]) {
        for k in 0..self.gains.len() {
            q[k] = self.evaluate(k, t, e[k], e_dot[k], xr_ddot[k]).1;
        }
        self.advance(dt);
    }

    /// Advances the estimates over `dt` by explicit Euler with projection; the
    /// back-calculation, linear in `f_hat`, over `dt` exactly (`T_t (1 - exp(-dt / T_t))`
    /// instead of `dt`), so that it is stable for any control period.
    fn advance(&mut self, dt: f64) {
        for k in 0..self.gains.len() {
            self.beta_hat[k] = (self.beta_hat[k] + dt * self.beta_rate(k)).clamp(self.beta_min[k], self.beta_max[k]);
            let mut f = self.f_hat[k] + dt * self.f_adapt_rate(k);
            if self.excess[k] != 0.0 {
                let tt = self.tracking[k];
                f += tt * (-(dt / tt)).exp_m1().abs() * self.f_back_rate(k);
            }
            let m = self.q_max[k];
            self.f_hat[k] = f.clamp(-m, m);
        }
    }

    /// `[beta_hat; f_hat]`.
    fn internal_len(&self) -> usize {
        2 * self.gains.len()
    }

    fn internal_state(&self, x: &mut [f64]) {
        let n = self.gains.len();
        x[..n].copy_from_slice(&self.beta_hat);
        x[n..2 * n].copy_from_slice(&self.f_hat);
    }

    fn internal_rate(&self, r: &mut [f64]) {
        let n = self.gains.len();
        for k in 0..n {
            r[k] = self.beta_rate(k);
            r[n + k] = self.f_adapt_rate(k) + self.f_back_rate(k);
        }
    }

    fn set_internal_state(&mut self, x: &[f64]) {
        let n = self.gains.len();
        for k in 0..n {
            self.beta_hat[k] = x[k].clamp(self.beta_min[k], self.beta_max[k]);
            self.f_hat[k] = x[n + k].clamp(-self.q_max[k], self.q_max[k]);
        }
    }

    /// `f_hat_dot = -gamma_f C s` with `s ~ C (lambda e + e_dot)` near zero error; none while
    /// the command is clipped (it then does not depend on `f_hat`) or the adaptation is held or
    /// projected (its rate is then 0 whatever the errors).
    fn integral_feedback(&self, k: usize) -> Option<(usize, f64, f64)> {
        if self.excess[k] != 0.0 || (self.f_adapt_rate(k) == 0.0 && self.last[k].f_hat_dot != 0.0) {
            return None;
        }
        let g = &self.gains[k];
        let c = self.last[k].transformed.c;
        Some((self.gains.len() + k, -g.gamma_f * c * c * g.lambda, -g.gamma_f * c * c))
    }

    fn set_clamp_events(&mut self, n: u64) {
        self.clamp_events = n;
    }

    /// Clips `|Q|` to `q_max` per DOF and bounds `f_hat` by it (extra entries ignored).
    fn set_limits(&mut self, q_max: &[f64]) {
        for (m, &l) in self.q_max.iter_mut().zip(q_max) {
            *m = l;
        }
    }

    fn hold_integral(&mut self, k: usize, direction: f64) {
        self.hold[k] = direction;
    }

    fn sliding(&self) -> &[f64] {
        &self.s
    }
    fn clamp_events(&self) -> u64 {
        self.clamp_events
    }
}
