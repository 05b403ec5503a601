//! The control layer (`detumble::control`, equations in `docs/control.md`, reference values
//! from the paper analysis `ANALYSIS.md` §3 and its scripts 04/05) against independent
//! checks:
//!
//! 1. boundaries: `alpha_dot`, `alpha_ddot` of both [`BoundaryFn`] kinds against finite
//!    differences (FD), Table 4's `PAPER_ARM`/`PAPER_CLAW` and Fig. 12's examples against the
//!    tabulated values of ANALYSIS §3.4 / results 04;
//! 2. the error transformation: `theta_dot` and `theta_ddot = C e_ddot + D` against FD along a
//!    smooth error trajectory (symmetric and asymmetric funnels, both boundary kinds), the sign
//!    and monotonicity of `theta(e)`, and the clamp at and beyond the funnel's edge;
//! 3. exact-model closed loops (PPASMC with `beta_hat = beta`, `f_hat = f`; SMC with
//!    `beta_bar = beta`, `f = 0`): `s_dot = -k s - eps sw(s)` along the plant response;
//! 4. the Lyapunov function `V = beta s^2/2 + e_beta^2/(2 gamma_beta) + e_f^2/(2 gamma_f)` of the
//!    continuous adaptive loop never increases, its decrease equals `int beta_hat (k s^2 + eps s
//!    sw)`, and with flipped adaptation signs `V` grows by orders of magnitude;
//! 5. a 1 kg double integrator with a 50 % mass error and a sinusoidal disturbance under the
//!    stateful, sampled (1 kHz, ZOH) `Ppasmc` and `Smc`: PPASMC stays inside its funnel with no
//!    clamp event, both match ANALYSIS §3.5's small-error (PD + I vs PD) analysis, and PPASMC
//!    tracks better than SMC wherever that analysis says it should;
//! 6. impedance: settling, limits, the exact drive map `L_c^-1` and its rates;
//! 7. references: the quintic, the jets, and the wrist-following reference;
//! 8. invalid gains and initial errors are rejected before a run, naming the field.
//!
//! FD scheme and tolerances. All first derivatives are checked with the 4th-order central
//! difference `(f(t-2h) - 8 f(t-h) + 8 f(t+h) - f(t+2h)) / (12 h)`, whose truncation error is
//! `h^4 |f^(5)| / 30` and whose round-off is `~1.5 u |f| / h` (`u = 1.1e-16`). Second
//! derivatives are checked as the FD of the analytic first derivative (so each level is
//! checked against the one below it). Errors are relative, `|fd - an| / max(|an|, floor)`,
//! with `floor = 1e-3 x` the largest `|an|` of that quantity over the sampled times (the
//! derivatives cross zero, where a pure relative error is undefined); the floor is 1000x below
//! the quantity's scale, so it cannot hide an O(1) error. The step sizes and the resulting
//! error budgets are given with each test; every FD tolerance is `1e-6`, >= 1000x above the
//! budget (20x for the quintic, whose values are large against its rates), while a wrong sign
//! or missing term gives an error of order 1.
//!
//! The tests print their measured values (`cargo test -- --nocapture`).

use detumble::control::boundary::{Boundary, BoundaryFn};
use detumble::control::impedance::{drive_reference, Impedance, ImpedanceParams};
use detumble::control::jet::Jet;
use detumble::control::ppasmc::{ppasmc_law, Ppasmc, PpasmcGains};
use detumble::control::ppc::Funnel;
use detumble::control::reference::{Following, Quintic, WristFollowing};
use detumble::control::smc::{Smc, SmcGains};
use detumble::control::{JointController, Switching};
use detumble::math::{Mat3, Vec3};
use detumble::robot::EffectorGeometry;
use detumble::Error;

// ---------------------------------------------------------------------------------------------
// helpers

/// 4th-order central difference of `f` at `t` with step `h`.
fn fd(f: impl Fn(f64) -> f64, t: f64, h: f64) -> f64 {
    (f(t - 2.0 * h) - 8.0 * f(t - h) + 8.0 * f(t + h) - f(t + 2.0 * h)) / (12.0 * h)
}

/// Pairs `(fd, analytic)` collected over the sampled times; `worst()` is the largest
/// `|fd - an| / max(|an|, 1e-3 max|an|)`.
#[derive(Default)]
struct FdCheck {
    pairs: Vec<(f64, f64)>,
}

impl FdCheck {
    fn push(&mut self, fd: f64, an: f64) {
        assert!(fd.is_finite() && an.is_finite(), "non-finite value: fd {fd}, analytic {an}");
        self.pairs.push((fd, an));
    }
    fn worst(&self) -> f64 {
        let scale = self.pairs.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        assert!(scale > 0.0, "a derivative that is zero everywhere checks nothing");
        let floor = 1e-3 * scale;
        self.pairs.iter().map(|(f, a)| (f - a).abs() / a.abs().max(floor)).fold(0.0, f64::max)
    }
}

/// One classical RK4 step of `y' = f(t, y)`.
fn rk4<const N: usize>(t: f64, y: [f64; N], dt: f64, f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N]) -> [f64; N] {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| -> [f64; N] { std::array::from_fn(|i| a[i] + s * b[i]) };
    let k1 = f(t, &y);
    let k2 = f(t + 0.5 * dt, &add(&y, &k1, 0.5 * dt));
    let k3 = f(t + 0.5 * dt, &add(&y, &k2, 0.5 * dt));
    let k4 = f(t + dt, &add(&y, &k3, dt));
    std::array::from_fn(|i| y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

fn rx(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rz(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
/// Rotation about unit `axis` by `angle` (Rodrigues).
fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let k = skew(axis);
    Mat3::identity() + angle.sin() * k + (1.0 - angle.cos()) * k * k
}

/// The paper's scalar plant `beta x_ddot = Q + f` as seen by the controller: a smooth
/// reference `x_r(t) = a sin(w t)`.
fn sine_ref(a: f64, w: f64) -> impl Fn(f64) -> (f64, f64, f64) {
    move |t: f64| (a * (w * t).sin(), a * w * (w * t).cos(), -a * w * w * (w * t).sin())
}

// ---------------------------------------------------------------------------------------------
// 1. boundaries

/// Fig. 12's traditional example `0.7 e^{-0.5 t} + 0.01`.
const FIG12_EXP: BoundaryFn = BoundaryFn::Exponential { alpha0: 0.71, alpha_inf: 0.01, rate: 0.5 };
/// Fig. 12's proposed example `0.7 e^{-0.05 (t - 0.1)^2} + 0.01`.
const FIG12_GAUSS: BoundaryFn = BoundaryFn::Gaussian { p1: 0.7, p2: 0.05, p3: 0.1, p4: 0.01 };

/// FD step 1e-3 s: the fastest boundary here has `|alpha^(5)| <= 0.2 * 2^5 = 6.4` (the
/// exponential with rate 2) and the Gaussians `|alpha^(5)| <~ p1 (2 p2)^(5/2) * 10 ~ 2`, so the
/// truncation is `<= 1e-12 * 6.4 / 30 ~ 2e-13`; round-off `1.5e-16 * 0.7 / 1e-3 ~ 1e-13`; both
/// far below the floors (`1e-3 x` scales of 0.01-1).
#[test]
fn boundary_derivatives_match_finite_differences() {
    let cases = [
        ("PAPER_ARM", BoundaryFn::PAPER_ARM),
        ("PAPER_CLAW", BoundaryFn::PAPER_CLAW),
        ("Fig. 12 exponential", FIG12_EXP),
        ("Fig. 12 Gaussian", FIG12_GAUSS),
        ("steep exponential", BoundaryFn::Exponential { alpha0: 0.3, alpha_inf: 0.1, rate: 2.0 }),
    ];
    let h = 1e-3;
    for (name, b) in cases {
        assert!(b.validate().is_ok(), "{name} is a valid boundary");
        let (mut d1, mut d2) = (FdCheck::default(), FdCheck::default());
        // 0 to 40 s every 0.05 s, covering both bumps (5 s, 20 s) and their tails
        for i in 0..=800 {
            let t = 0.05 * i as f64;
            let (a, ad, add) = b.eval(t);
            assert!(a > 0.0, "{name}: alpha({t}) = {a} must stay positive");
            d1.push(fd(|t| b.eval(t).0, t, h), ad);
            d2.push(fd(|t| b.eval(t).1, t, h), add);
        }
        let (w1, w2) = (d1.worst(), d2.worst());
        println!("{name}: worst FD relative error alpha_dot {w1:.2e}, alpha_ddot {w2:.2e}");
        assert!(w1 <= 1e-6, "{name}: alpha_dot vs FD {w1:e}");
        assert!(w2 <= 1e-6, "{name}: alpha_ddot vs FD {w2:e}");
    }
}

/// ANALYSIS §3.4's table (5 decimals, so rounding <= 5e-6; tolerance 1e-5) and results 04's
/// Table 4 values (5-6 decimals, same tolerance).
#[test]
fn boundary_values_match_the_paper_tables() {
    let table = [
        (0.0, 0.71000, 0.70965),
        (1.0, 0.43457, 0.68222),
        (2.0, 0.26752, 0.59440),
        (5.0, 0.06746, 0.22073),
        (10.0, 0.01472, 0.01521),
        (15.0, 0.01039, 0.01001),
    ];
    for (t, a0, a1) in table {
        let (e, g) = (FIG12_EXP.eval(t).0, FIG12_GAUSS.eval(t).0);
        assert!((e - a0).abs() <= 1e-5, "Fig. 12 exponential at t = {t}: {e} vs {a0}");
        assert!((g - a1).abs() <= 1e-5, "Fig. 12 Gaussian at t = {t}: {g} vs {a1}");
    }
    // the initial slopes quoted in results 04: +0.00700 (Gaussian) and -0.35000 (exponential)
    assert!((FIG12_GAUSS.eval(0.0).1 - 0.007).abs() <= 1e-5);
    assert!((FIG12_EXP.eval(0.0).1 + 0.35).abs() <= 1e-5);
    let arm_t = [0.0, 2.0, 4.0, 5.0, 6.0, 8.0, 60.0, 900.0];
    let arm = [0.100001, 0.102222, 0.221306, 0.3, 0.221306, 0.102222, 0.1, 0.1];
    let claw_t = [0.0, 17.0, 19.0, 20.0, 21.0, 23.0, 60.0, 900.0];
    let claw = [0.1, 0.13306, 0.263746, 0.3, 0.263746, 0.13306, 0.1, 0.1];
    for k in 0..arm_t.len() {
        let a = BoundaryFn::PAPER_ARM.eval(arm_t[k]).0;
        assert!((a - arm[k]).abs() <= 1e-5, "PAPER_ARM at t = {}: {a} vs {}", arm_t[k], arm[k]);
        let c = BoundaryFn::PAPER_CLAW.eval(claw_t[k]).0;
        assert!((c - claw[k]).abs() <= 1e-5, "PAPER_CLAW at t = {}: {c} vs {}", claw_t[k], claw[k]);
    }
    // the bump peaks at p3 with a zero slope, exactly
    let (a, ad, _) = BoundaryFn::PAPER_ARM.eval(5.0);
    assert!((a - 0.3).abs() <= 1e-15 && ad == 0.0, "PAPER_ARM peak: {a}, slope {ad}");
}

// ---------------------------------------------------------------------------------------------
// 2. transformation

/// Smooth error trajectory `e(t) = 0.05 sin(1.3 t) + 0.02` and its two derivatives.
fn err_traj(t: f64) -> (f64, f64, f64) {
    (0.05 * (1.3 * t).sin() + 0.02, 0.05 * 1.3 * (1.3 * t).cos(), -0.05 * 1.69 * (1.3 * t).sin())
}

/// FD step 1e-4 s (4th order). `theta` is O(1) with rates O(1-10) and its 5th derivative is
/// at most O(1e2) here (`|h| <= 0.7`, time scales >= 0.7 s), so truncation `1e-16 * 1e2 / 30`
/// is negligible and round-off `1.5e-16 * 1 / 1e-4 ~ 2e-12` dominates: ~1e-9 relative at the
/// floor, 1e-6 is the tolerance.
#[test]
fn transform_rates_match_finite_differences() {
    let funnels =
        [("symmetric", Funnel::default()), ("asymmetric", Funnel { delta_l: 0.6, delta_u: 1.3, margin: 0.95 })];
    let bounds = [
        ("Gaussian PAPER_ARM", BoundaryFn::PAPER_ARM),
        ("exponential", BoundaryFn::Exponential { alpha0: 0.3, alpha_inf: 0.1, rate: 0.5 }),
    ];
    // includes the rise, the peak and the fall of the Gaussian bump (5 +- 3 s)
    let times = [0.0, 0.4, 1.1, 2.5, 3.3, 3.7, 4.2, 4.6, 5.0, 5.3, 5.9, 6.2, 6.8, 7.5, 9.0, 12.0, 20.0];
    let h = 1e-4;
    for (fname, funnel) in funnels {
        for (bname, b) in bounds {
            let tr = |t: f64| {
                let (e, ed, _) = err_traj(t);
                let out = funnel.transform(e, ed, b.eval(t));
                assert!(!out.clamped, "the test trajectory stays inside the margin (t = {t})");
                out
            };
            let (mut c1, mut c2) = (FdCheck::default(), FdCheck::default());
            for &t in &times {
                let x = tr(t);
                let (_, _, edd) = err_traj(t);
                c1.push(fd(|t| tr(t).theta, t, h), x.theta_dot);
                c2.push(fd(|t| tr(t).theta_dot, t, h), x.c * edd + x.d);
                // h really is e / alpha unclamped
                assert!((x.h - err_traj(t).0 / b.eval(t).0).abs() <= 1e-15);
            }
            let (w1, w2) = (c1.worst(), c2.worst());
            println!("{fname} funnel, {bname}: worst FD relative error theta_dot {w1:.2e}, theta_ddot {w2:.2e}");
            assert!(w1 <= 1e-6, "{fname}/{bname}: theta_dot vs FD {w1:e}");
            assert!(w2 <= 1e-6, "{fname}/{bname}: C e_ddot + D vs FD {w2:e}");
        }
    }
}

/// Sign and monotonicity of `theta = psi(e / alpha)` (exact comparisons: `psi` is strictly
/// increasing by > 1e-4 between neighbouring samples, far above round-off).
#[test]
fn transform_sign_and_monotonicity() {
    for delta in [0.5, 1.0, 2.0] {
        let funnel = Funnel { delta_l: delta, delta_u: delta, margin: 0.95 };
        for alpha in [0.01, 0.1, 0.3] {
            let n = 2000;
            let mut prev = f64::NEG_INFINITY;
            for i in 0..=n {
                // e from -0.94 delta alpha to +0.94 delta alpha (inside the margin)
                let e = (-0.94 + 1.88 * i as f64 / n as f64) * delta * alpha;
                let x = funnel.transform(e, 0.0, (alpha, 0.0, 0.0));
                assert!(!x.clamped);
                assert!(x.theta > prev, "theta strictly increasing in e (delta {delta}, alpha {alpha}, e {e})");
                prev = x.theta;
                if e != 0.0 {
                    assert_eq!(x.theta.signum(), e.signum(), "theta keeps the sign of e = {e}");
                }
                let m = funnel.transform(-e, 0.0, (alpha, 0.0, 0.0));
                assert!(
                    (m.theta + x.theta).abs() <= 1e-13 * x.theta.abs().max(1.0),
                    "psi is odd for delta_L = delta_U"
                );
                assert!(x.c > 0.0, "C = psi'/alpha > 0");
            }
            assert_eq!(funnel.transform(0.0, 0.0, (alpha, 0.0, 0.0)).theta, 0.0);
        }
    }
    // asymmetric funnel: still increasing; theta = 0 at h = (delta_U - delta_L)/2 (ANALYSIS 04)
    let funnel = Funnel { delta_l: 0.5, delta_u: 1.0, margin: 0.95 };
    let mut prev = f64::NEG_INFINITY;
    for i in 0..=1000 {
        let h = -0.47 + 1.41 * i as f64 / 1000.0;
        let th = funnel.transform(h * 0.1, 0.0, (0.1, 0.0, 0.0)).theta;
        assert!(th > prev);
        prev = th;
    }
    assert!(funnel.transform(0.25 * 0.1, 0.0, (0.1, 0.0, 0.0)).theta.abs() <= 1e-15);
}

/// Errors at and beyond the funnel: clamped to `margin * delta`, finite, consistent with the
/// transform at the clamped error (1e-12 relative: the same formulas on inputs differing by
/// one rounding of `h alpha / alpha`).
#[test]
fn transform_clamps_outside_the_margin() {
    let alpha = (0.1, 0.03, -0.02);
    for funnel in [Funnel::default(), Funnel { delta_l: 0.6, delta_u: 1.3, margin: 0.9 }] {
        let (a, m) = (alpha.0, funnel.margin);
        let (dl, du) = (funnel.delta_l, funnel.delta_u);
        let upper = [(m + 0.01) * du * a, du * a, 1.5 * du * a, 1e3, 1e300, f64::INFINITY];
        let lower = [-(m + 0.01) * dl * a, -dl * a, -2.0 * dl * a, -1e3, -1e300, f64::NEG_INFINITY];
        for (&e, hc) in upper.iter().map(|e| (e, m * du)).chain(lower.iter().map(|e| (e, -m * dl))) {
            for e_dot in [0.0, 0.3, -4.0] {
                let x = funnel.transform(e, e_dot, alpha);
                assert!(x.clamped, "e = {e} must be clamped");
                assert_eq!(x.h, hc, "clamped h for e = {e}");
                for (what, v) in [("theta", x.theta), ("theta_dot", x.theta_dot), ("c", x.c), ("d", x.d)] {
                    assert!(v.is_finite(), "{what} = {v} for e = {e}");
                }
                let inside = funnel.transform(hc * a, e_dot, alpha);
                for (u, v) in
                    [(x.theta, inside.theta), (x.theta_dot, inside.theta_dot), (x.c, inside.c), (x.d, inside.d)]
                {
                    assert!((u - v).abs() <= 1e-12 * v.abs().max(1.0), "clamped values {u} vs {v} at the margin");
                }
                // the law stays finite too
                let law = ppasmc_law(&PpasmcGains::default(), &funnel, alpha, e, e_dot, 0.5, 1.0, 0.2);
                assert!(
                    law.q.is_finite() && law.s.is_finite() && law.beta_hat_dot.is_finite() && law.f_hat_dot.is_finite()
                );
            }
        }
        // just inside the margin: not clamped
        assert!(!funnel.transform((m - 0.01) * du * a, 0.0, alpha).clamped);
        assert!(!funnel.transform(-(m - 0.01) * dl * a, 0.0, alpha).clamped);
        assert!(funnel.contains((m - 0.01) * du * a, a) && !funnel.contains(du * a, a) && !funnel.contains(-dl * a, a));
    }
}

// ---------------------------------------------------------------------------------------------
// 3. exact-model closed loops

/// PPASMC with the true `beta`, `f` (adaptation frozen by passing them at every evaluation)
/// and SMC with `beta_bar = beta`, `f = 0`, integrated by RK4 (dt = 1 ms, 10 s, law evaluated
/// at every stage: a continuous controller). At each step, `s_dot` from the plant's `e_ddot`
/// must equal `-k s - eps sw(s)` to 1e-9 absolute (1/s^2): the two sides are sums of terms of
/// size <= ~1e3 (`k s`, `W`, `C Q / beta` with C ~ 10), whose round-off is ~1e-13.
#[test]
fn exact_model_closed_loop_obeys_the_reaching_law() {
    let beta = 2.0;
    let f = |t: f64| 0.7 + 0.3 * (0.9 * t).sin();
    let xr = sine_ref(0.05, 0.35);
    let b = BoundaryFn::PAPER_ARM;
    let funnel = Funnel::default();
    let variants = [
        ("Table 4 gains, saturation", PpasmcGains::default()),
        ("sign", PpasmcGains { switching: Switching::Sign, ..Default::default() }),
        (
            "large eps, wide layer",
            PpasmcGains { epsilon: 0.5, switching: Switching::Saturation { layer: 0.2 }, ..Default::default() },
        ),
        ("paper-literal (no feedforward)", PpasmcGains { feedforward: false, ..Default::default() }),
    ];
    let dt = 1e-3;
    for (name, g) in variants {
        let law = |t: f64, y: &[f64; 2]| {
            let (r, rd, rdd) = xr(t);
            ppasmc_law(&g, &funnel, b.eval(t), r - y[0], rd - y[1], rdd, beta, f(t))
        };
        // e(0) = 0.04 (h = 0.4), e_dot(0) = -0.1 + x_r_dot(0)
        let mut y = [-0.04, 0.1];
        let mut t = 0.0;
        let (mut worst, mut scale, mut s0) = (0.0f64, 0.0f64, None);
        for _ in 0..10_000 {
            let l = law(t, &y);
            assert!(!l.transformed.clamped);
            s0.get_or_insert(l.s);
            let (_, _, rdd) = xr(t);
            let e_ddot = rdd - (l.q + f(t)) / beta;
            let tr = l.transformed;
            let s_dot = g.lambda * tr.theta_dot + tr.c * e_ddot + tr.d;
            let mut target = -g.k * l.s - g.epsilon * g.switching.apply(l.s);
            if !g.feedforward {
                // the paper drops C x_r_ddot from W, so it reappears in s_dot
                target += tr.c * rdd;
            }
            worst = worst.max((s_dot - target).abs());
            scale = scale.max(l.w.abs()).max((g.k * l.s).abs());
            y = rk4(t, y, dt, &mut |t, y| [y[1], (law(t, y).q + f(t)) / beta]);
            t += dt;
        }
        let (r, _, _) = xr(t);
        let e_end = r - y[0];
        println!("PPASMC exact model, {name}: max |s_dot + k s + eps sw| = {worst:.2e} (terms up to {scale:.2e}); s(0) = {:.3e}, e(10 s) = {e_end:.2e}", s0.unwrap());
        assert!(worst <= 1e-9, "{name}: reaching-law residual {worst:e}");
        assert!(s0.unwrap().abs() > 0.1, "the check starts off the sliding surface");
        if g.feedforward {
            assert!(e_end.abs() < 1e-6, "{name}: exact model tracks, e(10 s) = {e_end:e}");
        }
    }

    // SMC: s = lambda e + e_dot, s_dot = lambda e_dot + e_ddot
    for (name, g) in
        [("saturation", SmcGains::default()), ("sign", SmcGains { switching: Switching::Sign, ..Default::default() })]
    {
        let law = |t: f64, y: &[f64; 2]| {
            let (r, rd, rdd) = xr(t);
            let (e, ed) = (r - y[0], rd - y[1]);
            let (q, s) = g.law(beta, e, ed, rdd);
            (q, s, e, ed)
        };
        let mut y = [-0.04, 0.1];
        let mut t = 0.0;
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            let (q, s, e, ed) = law(t, &y);
            assert!((s - (g.lambda * e + ed)).abs() <= 1e-15);
            let e_ddot = xr(t).2 - q / beta;
            let s_dot = g.lambda * ed + e_ddot;
            worst = worst.max((s_dot + g.k * s + g.epsilon * g.switching.apply(s)).abs());
            y = rk4(t, y, dt, &mut |t, y| [y[1], law(t, y).0 / beta]);
            t += dt;
        }
        println!("SMC exact model, {name}: max |s_dot + k s + eps sw| = {worst:.2e}");
        assert!(worst <= 1e-9, "SMC {name}: reaching-law residual {worst:e}");
    }

    // the switching functions themselves
    let sat = Switching::Saturation { layer: 0.01 };
    assert_eq!((sat.apply(0.005), sat.apply(-0.02), sat.apply(0.0)), (0.5, -1.0, 0.0));
    assert_eq!(
        (Switching::Sign.apply(1e-300), Switching::Sign.apply(-3.0), Switching::Sign.apply(0.0)),
        (1.0, -1.0, 0.0)
    );
}

// ---------------------------------------------------------------------------------------------
// 4. Lyapunov

struct LyapunovRun {
    v0: f64,
    v_max: f64,
    v_end: f64,
    max_increase: f64,
    /// `max |V(t) + int_0^t beta_hat (k s^2 + eps s sw) - V(0)|`
    balance: f64,
    beta_hat_min: f64,
    clamps: usize,
    diverged: bool,
    t_end: f64,
}

/// Scalar plant `beta x_ddot = Q + f` with frozen unknown `beta = 2`, `f = 0.7`; estimates
/// `beta_hat(0) = 1`, `f_hat(0) = 0`; reference `0.05 sin(0.8 t)` starting at the state (s(0)
/// = 0); PAPER_ARM funnel. State `(x, x_dot, beta_hat, f_hat, z)` with `z_dot = beta_hat (k
/// s^2 + eps s sw)` integrated alongside, RK4 at dt, the law evaluated at every stage; no
/// projection. `V` is always evaluated with the positive gains of `v_gains`.
fn lyapunov_run(g: PpasmcGains, v_gains: (f64, f64), dt: f64, t_end: f64) -> LyapunovRun {
    let (beta, f) = (2.0, 0.7);
    let xr = sine_ref(0.05, 0.8);
    let b = BoundaryFn::PAPER_ARM;
    let funnel = Funnel::default();
    let law = |t: f64, y: &[f64; 5]| {
        let (r, rd, rdd) = xr(t);
        ppasmc_law(&g, &funnel, b.eval(t), r - y[0], rd - y[1], rdd, y[2], y[3])
    };
    let lyap = |t: f64, y: &[f64; 5]| {
        let s = law(t, y).s;
        0.5 * beta * s * s + (y[2] - beta).powi(2) / (2.0 * v_gains.0) + (y[3] - f).powi(2) / (2.0 * v_gains.1)
    };
    let mut y = [0.0, xr(0.0).1, 1.0, 0.0, 0.0];
    let mut t = 0.0;
    let v0 = lyap(t, &y);
    let mut out = LyapunovRun {
        v0,
        v_max: v0,
        v_end: v0,
        max_increase: f64::NEG_INFINITY,
        balance: 0.0,
        beta_hat_min: y[2],
        clamps: 0,
        diverged: false,
        t_end: 0.0,
    };
    let mut v_prev = v0;
    let n = (t_end / dt).round() as usize;
    for _ in 0..n {
        let mut clamped = false;
        y = rk4(t, y, dt, &mut |t, y| {
            let l = law(t, y);
            clamped |= l.transformed.clamped;
            let z_dot = y[2] * (g.k * l.s * l.s + g.epsilon * l.s * g.switching.apply(l.s));
            [y[1], (l.q + f) / beta, l.beta_hat_dot, l.f_hat_dot, z_dot]
        });
        t += dt;
        out.clamps += clamped as usize;
        let v = lyap(t, &y);
        if !(v.is_finite() && y.iter().all(|x| x.is_finite())) {
            out.diverged = true;
            break;
        }
        out.max_increase = out.max_increase.max(v - v_prev);
        out.v_max = out.v_max.max(v);
        out.balance = out.balance.max((v + y[4] - v0).abs());
        out.beta_hat_min = out.beta_hat_min.min(y[2]);
        out.v_end = v;
        v_prev = v;
        if v > 1e6 * v0 {
            out.diverged = true;
            break;
        }
    }
    out.t_end = t;
    out
}

/// Gains `gamma_beta = 5`, `gamma_f = 3` (Table 4's `lambda`, `k`, `eps`): then `V(0) = 1/10 +
/// 0.49/6 = 0.18` bounds `|e_beta| <= sqrt(2 gamma_beta V(0)) = 1.35`, so `beta_hat >= 0.65 > 0`
/// whatever happens (`V_dot <= 0` needs `beta_hat > 0`), and `|s| <= sqrt(2 V(0) / beta) = 0.43`
/// keeps `|h| <= tanh(0.43 / lambda) = 0.14`, far from the clamp: the continuous laws apply
/// unmodified. Tolerances: with the saturation the right-hand side is smooth and RK4's local
/// error at dt = 1e-4 is ~1e-17, so `V` may not increase by more than 1e-12 per step (the
/// brief's bound, ~1e4x the round-off of `V ~ 0.2`); the energy balance `V(t) + int beta_hat (k
/// s^2 + eps s sw) = V(0)` holds to RK4's global error, <= 1e-9 x V(0). With `sgn` the field
/// jumps at `s = 0`, so RK4 is first order there; V must still not rise by more than 1e-12 per
/// step (the chattering `|s| ~ eps dt` makes the excess ~`beta s^2 ~ 1e-14`).
#[test]
fn lyapunov_function_never_increases_and_flipped_signs_diverge() {
    let base = PpasmcGains { gamma_beta: 5.0, gamma_f: 3.0, ..Default::default() };
    let dt = 1e-4;
    for (name, g) in [("saturation", base), ("sign", PpasmcGains { switching: Switching::Sign, ..base })] {
        let r = lyapunov_run(g, (5.0, 3.0), dt, 20.0);
        println!(
            "Lyapunov, {name}: V(0) = {:.4e}, V(20 s) = {:.4e}, max V increase per step = {:.2e}, energy balance error = {:.2e}, min beta_hat = {:.3}",
            r.v0, r.v_end, r.max_increase, r.balance, r.beta_hat_min
        );
        assert!(!r.diverged && r.clamps == 0 && (r.t_end - 20.0).abs() < 1e-9);
        assert!(r.max_increase <= 1e-12, "{name}: V increased by {:e} in one step", r.max_increase);
        assert!(r.beta_hat_min > 0.0);
        assert!(r.v_end < 0.9 * r.v0, "{name}: V decreases, {} -> {}", r.v0, r.v_end);
        if name == "saturation" {
            assert!(r.balance <= 1e-9 * r.v0, "V_dot = -beta_hat (k s^2 + eps s sat): balance error {:e}", r.balance);
        }
    }
    // flipped adaptation signs (negative gammas in the pure law), V with the positive gammas
    let flipped = PpasmcGains { gamma_beta: -5.0, gamma_f: -3.0, ..Default::default() };
    let r = lyapunov_run(flipped, (5.0, 3.0), dt, 20.0);
    println!(
        "Lyapunov, flipped signs: V(0) = {:.4e}, max V = {:.4e} (x{:.3e}), diverged = {} at t = {:.3} s, clamped stages in {} steps",
        r.v0,
        r.v_max,
        r.v_max / r.v0,
        r.diverged,
        r.t_end,
        r.clamps
    );
    // the same loop with the printed signs loses 59 % of V (above); flipped, V must grow > 10x
    assert!(r.v_max > 10.0 * r.v0, "flipped signs: V grows by more than 10x (got {}x)", r.v_max / r.v0);
}

// ---------------------------------------------------------------------------------------------
// 5. double integrator with mass error and disturbance

struct DiRun {
    /// RMS error over the whole run.
    rms: f64,
    /// RMS error over t in [10, 30] s (after PAPER_ARM's bump at 5 +- 3 s).
    rms_late: f64,
    /// Largest `|e| / (delta alpha(t))`.
    max_h: f64,
}

/// Mass 1 kg, `x_ddot = Q + f(t)`, `f = 0.5 sin(w t)`, reference `0.1 (1 - cos 0.5 t)` with
/// `x(0) = x_r(0)`, `x_dot(0) = x_r_dot(0)`; the controller samples the exact error every 1 ms
/// and holds `Q` (ZOH); the plant is integrated by RK4 at 0.5 ms for 30 s.
fn double_integrator(ctrl: &mut dyn JointController, w: f64, funnel_of: Option<(BoundaryFn, Funnel)>) -> DiRun {
    let xr = |t: f64| (0.1 * (1.0 - (0.5 * t).cos()), 0.05 * (0.5 * t).sin(), 0.025 * (0.5 * t).cos());
    let dist = |t: f64| 0.5 * (w * t).sin();
    let (dt_c, sub) = (1e-3, 2);
    let dt_p = dt_c / sub as f64;
    let mut y = [xr(0.0).0, xr(0.0).1];
    let (mut sum, mut sum_late, mut n, mut n_late, mut max_h) = (0.0, 0.0, 0usize, 0usize, 0.0f64);
    let mut q = [0.0];
    let mut t = 0.0;
    for i in 0..30_000 {
        let (r, rd, rdd) = xr(t);
        ctrl.update(t, dt_c, &[r - y[0]], &[rd - y[1]], &[rdd], &mut q);
        for j in 0..sub {
            let qh = q[0];
            y = rk4(t, y, dt_p, &mut |t, y| [y[1], qh + dist(t)]);
            // exact multiples of the step, so that t lands on 10 s and 30 s
            t = (i * sub + j + 1) as f64 * dt_p;
            let e = xr(t).0 - y[0];
            assert!(e.is_finite());
            sum += e * e;
            n += 1;
            if t > 10.0 {
                sum_late += e * e;
                n_late += 1;
            }
            if let Some((b, funnel)) = funnel_of {
                let a = b.eval(t).0;
                let bound = if e >= 0.0 { funnel.delta_u * a } else { funnel.delta_l * a };
                max_h = max_h.max(e.abs() / bound);
            }
        }
    }
    DiRun { rms: (sum / n as f64).sqrt(), rms_late: (sum_late / n_late as f64).sqrt(), max_h }
}

/// `|z|` of `z = re + j im`.
fn cabs(re: f64, im: f64) -> f64 {
    re.hypot(im)
}

/// PPASMC (Table 4 arm gains, PAPER_ARM funnel) against SMC (Table 4 SMC gains), both with the
/// model estimate (`beta_hat(0)`, `beta_bar`) 0.5 or 1.5 x the true mass, under `f = 0.5 sin(w
/// t)` for w = 2 rad/s (the brief's) and 0.35 rad/s (ANALYSIS script 05's).
///
/// Pass: PPASMC keeps `|e| < delta alpha(t)` at every plant step with zero clamp events, in all
/// four cases. For w = 2 rad/s the late (t > 10 s, alpha = 0.1) RMS of both controllers must
/// match the small-error linear analysis of ANALYSIS §3.5 to 5 % (the 20 s window holds 6.4
/// periods, so the RMS of a sinusoid over it deviates from `A / sqrt 2` by < 1 %; the reference
/// term adds < 0.1 %): PPASMC is the PD + I loop `p^2 + beta_hat (k + lambda) p + beta_hat k
/// lambda + G (1 + lambda / p)` with `G = gamma_f / alpha^2 = 300`, SMC the PD `p^2 + beta_bar
/// (k + lambda + eps/phi) p + beta_bar lambda (k + eps/phi)` (its `|s| < phi`, so the
/// saturation is linear), each driven by `(1 - beta_est) x_r_ddot - f`. PPASMC's whole-run RMS
/// must be below SMC's wherever that analysis predicts it (both mass errors at 0.35 rad/s,
/// 0.5 x at 2 rad/s). At 2 rad/s with the 1.5 x model the analysis predicts the opposite
/// (SMC's stiffness 1.5 x 363 beats PPASMC's integrator `G lambda / w = 450`), so no ordering
/// is asserted there, only the predicted values.
#[test]
fn ppasmc_beats_smc_on_a_double_integrator_with_mass_error() {
    let (pg, sg) = (PpasmcGains::default(), SmcGains::default());
    let Switching::Saturation { layer: phi } = sg.switching else { unreachable!("SMC default is saturation") };
    for w in [2.0, 0.35] {
        for beta_est in [0.5, 1.5] {
            let mut pp =
                Ppasmc::new(vec![pg], vec![BoundaryFn::PAPER_ARM], Funnel::default(), vec![beta_est], "ppasmc")
                    .unwrap();
            pp.check_initial(0.0, &[0.0], "ppasmc").unwrap();
            let p = double_integrator(&mut pp, w, Some((BoundaryFn::PAPER_ARM, Funnel::default())));
            let mut smc = Smc::new(vec![sg], vec![beta_est], "smc").unwrap();
            let s = double_integrator(&mut smc, w, None);
            println!(
                "double integrator, f = 0.5 sin({w} t), model mass {beta_est} x true: RMS e PPASMC {:.3e}, SMC {:.3e} (SMC/PPASMC {:.2}); t > 10 s: PPASMC {:.3e}, SMC {:.3e} (SMC/PPASMC {:.2}); PPASMC max |e|/(delta alpha) = {:.3e}, clamp events {}, beta_hat(30 s) = {:.3}, f_hat(30 s) = {:.3}",
                p.rms,
                s.rms,
                s.rms / p.rms,
                p.rms_late,
                s.rms_late,
                s.rms_late / p.rms_late,
                p.max_h,
                pp.clamp_events,
                pp.beta_hat[0],
                pp.f_hat[0]
            );
            assert!(p.max_h < 1.0, "PPASMC left its funnel: max |e|/alpha = {}", p.max_h);
            assert_eq!(pp.clamp_events, 0);
            assert_eq!(JointController::clamp_events(&pp), 0);
            if w == 2.0 {
                let bh = pp.beta_hat[0];
                let g = pg.gamma_f / 0.1f64.powi(2);
                let den_pp =
                    |w: f64| cabs(-w * w + bh * pg.k * pg.lambda + g, bh * (pg.k + pg.lambda) * w - g * pg.lambda / w);
                let ks = sg.k + sg.epsilon / phi;
                let den_smc = |w: f64| cabs(-w * w + beta_est * sg.lambda * ks, beta_est * (ks + sg.lambda) * w);
                let pred = |den: &dyn Fn(f64) -> f64, b: f64| {
                    let (af, ar) = (0.5 / den(w), (1.0 - b).abs() * 0.025 / den(0.5));
                    ((af * af + ar * ar) / 2.0).sqrt()
                };
                let (pred_pp, pred_smc) = (pred(&den_pp, bh), pred(&den_smc, beta_est));
                println!("    linear prediction for t > 10 s: PPASMC {pred_pp:.3e}, SMC {pred_smc:.3e}");
                assert!(
                    (p.rms_late / pred_pp - 1.0).abs() < 0.05,
                    "PPASMC late RMS {} vs predicted {pred_pp}",
                    p.rms_late
                );
                assert!(
                    (s.rms_late / pred_smc - 1.0).abs() < 0.05,
                    "SMC late RMS {} vs predicted {pred_smc}",
                    s.rms_late
                );
            }
            if w != 2.0 || beta_est == 0.5 {
                assert!(p.rms < s.rms, "PPASMC RMS {} must be below SMC's {}", p.rms, s.rms);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 6. impedance

/// Defaults `M_e = 10`, `C_e = 15`, `K_e = 10`: `omega_n = sqrt(K/M) = 1 rad/s`, `zeta = C / (2
/// sqrt(K M)) = 0.75`, so the transient decays as `exp(-0.75 t)`: `e^-45 ~ 3e-20` after 60 s,
/// and the RK4 fixed point is the exact equilibrium, so `|dx - dF/K_e| <= 1e-6` (the brief's
/// bound) has ~14 orders of margin. The step response is also compared with the closed form
/// to 1e-9 (RK4 at 1 ms on a 1 rad/s mode: global error ~1e-13).
#[test]
fn impedance_settles_and_respects_limits() {
    let p = ImpedanceParams::default();
    p.validate("impedance").unwrap();
    let (wn, zeta) = ((p.stiffness / p.mass).sqrt(), p.damping / (2.0 * (p.stiffness * p.mass).sqrt()));
    assert!((wn - 1.0).abs() < 1e-15 && (zeta - 0.75).abs() < 1e-15);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for f_meas in [0.1, 0.0, 0.9] {
        let mut imp = Impedance::new(p);
        let target = (p.force_ref - f_meas) / p.stiffness;
        let dt = 1e-3;
        let mut worst: f64 = 0.0;
        for i in 1..=60_000 {
            imp.update(f_meas, dt);
            let t = i as f64 * dt;
            let exact = target * (1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin()));
            worst = worst.max((imp.dx - exact).abs());
        }
        println!(
            "impedance F_p = {f_meas}: dx(60 s) = {:.12} (target {target}), max |dx - closed form| = {worst:.2e}",
            imp.dx
        );
        assert!((imp.dx - target).abs() <= 1e-6 && imp.dx_dot.abs() <= 1e-6 && imp.dx_ddot.abs() <= 1e-6);
        assert!(worst <= 1e-9, "step response vs closed form: {worst:e}");
    }
    // limits: a target of +0.04 / -0.06 m beyond +-0.02 m is clamped and stopped there
    let p = ImpedanceParams { limits: [-0.02, 0.02], ..Default::default() };
    for (f_meas, lim) in [(0.0, 0.02), (1.0, -0.02)] {
        let mut imp = Impedance::new(p);
        for _ in 0..60_000 {
            imp.update(f_meas, 1e-3);
            assert!(imp.dx >= -0.02 && imp.dx <= 0.02, "dx = {} outside the limits", imp.dx);
        }
        assert_eq!(imp.dx, lim);
        assert_eq!(imp.dx_dot, 0.0);
    }
}

/// The exact map from the adjustment to the drive reference (default effector geometry:
/// `R0 = 0.2`, `l_f = 0.5`, drive range [0.05, 0.3464] m).
#[test]
fn drive_reference_inverts_the_reach_and_has_exact_rates() {
    let eff = EffectorGeometry::default();
    let (lo, hi) = (eff.axial_reach(eff.xc_min), eff.axial_reach(eff.xc_max));
    // inversion over the whole range (1e-12: a sqrt, a division and a few products)
    let n = 1000;
    for i in 0..=n {
        let x = eff.xc_min + (eff.xc_max - eff.xc_min) * i as f64 / n as f64;
        let ((xc, xd, xdd), clamped) = drive_reference(&eff, (x, 0.0, 0.0), (0.0, 0.0, 0.0));
        assert!((xc - x).abs() <= 1e-12, "L_c^-1(L_c({x})) = {xc}");
        assert!(xd == 0.0 && xdd == 0.0);
        if i > 0 && i < n {
            assert!(!clamped, "x_c = {x} is inside the drive range");
        }
    }
    // any adjustment stays inside the range, with the flag set exactly when the reach leaves it
    for i in 0..=100 {
        let x = eff.xc_min + (eff.xc_max - eff.xc_min) * i as f64 / 100.0;
        for j in -200..=200 {
            let dx = 0.005 * j as f64;
            let big_l = eff.axial_reach(x) + dx;
            let ((xc, xd, xdd), clamped) = drive_reference(&eff, (x, 0.02, -0.01), (dx, 0.01, 0.003));
            assert!(xc >= eff.xc_min && xc <= eff.xc_max, "x_c = {xc} outside the drive range (x {x}, dx {dx})");
            assert!(xc.is_finite() && xd.is_finite() && xdd.is_finite());
            assert_eq!(clamped, big_l <= lo || big_l >= hi, "clamp flag at L = {big_l}");
            if clamped {
                assert!(xd == 0.0 && xdd == 0.0);
            } else {
                assert!((eff.axial_reach(xc) - big_l).abs() <= 1e-12, "L_c(x_c) = L_ref");
            }
        }
    }
    for (dx, end) in [(1.0, eff.xc_max), (-1.0, eff.xc_min), (100.0, eff.xc_max), (-100.0, eff.xc_min)] {
        let ((xc, _, _), clamped) = drive_reference(&eff, (0.2, 0.0, 0.0), (dx, 0.0, 0.0));
        assert!(clamped && xc == end);
    }
    // rates along a smooth nominal schedule and a smooth adjustment (reach stays in (lo, hi)):
    // FD step 1e-4 s, x_c ~ 0.2 m with time scales >= 0.5 s: round-off 1.5e-16 * 0.2 / 1e-4
    // ~ 3e-13, truncation negligible
    let nominal = |t: f64| (0.18 + 0.08 * (0.6 * t).sin(), 0.048 * (0.6 * t).cos(), -0.0288 * (0.6 * t).sin());
    let adjust = |t: f64| {
        let w = 1.7;
        (0.02 * (w * t + 0.3).sin(), 0.02 * w * (w * t + 0.3).cos(), -0.02 * w * w * (w * t + 0.3).sin())
    };
    let xc = |t: f64| {
        let (x, clamped) = drive_reference(&eff, nominal(t), adjust(t));
        assert!(!clamped);
        x
    };
    let (mut c1, mut c2) = (FdCheck::default(), FdCheck::default());
    for i in 0..=200 {
        let t = 0.1 * i as f64;
        let (_, xd, xdd) = xc(t);
        c1.push(fd(|t| xc(t).0, t, 1e-4), xd);
        c2.push(fd(|t| xc(t).1, t, 1e-4), xdd);
    }
    let (w1, w2) = (c1.worst(), c2.worst());
    println!("drive reference: worst FD relative error x_c_dot {w1:.2e}, x_c_ddot {w2:.2e}");
    assert!(w1 <= 1e-6 && w2 <= 1e-6, "drive reference rates vs FD: {w1:e}, {w2:e}");
}

// ---------------------------------------------------------------------------------------------
// 7. references

/// Rest-to-rest quintic: endpoints exact, zero rate and acceleration at both ends, midpoint
/// `(x0 + x1)/2` with peak rate `1.875 dx / T` (1e-15: a handful of roundings of O(0.1)
/// values), derivatives vs FD (step 1e-4 s; the 5th derivative is the constant `720 dx / T^5
/// = 1.6e-5`, so truncation `h^4 x^(5) / 30 ~ 5e-23`; round-off `1.5e-16 * 0.17 / 1e-4 ~
/// 3e-13`, which against the floor `1e-3 x 6.6e-3 m/s` is ~5e-8 relative: the value, 0.1-0.17
/// m, is large against the rates, so this is the loosest FD check here, still 20x inside 1e-6).
#[test]
fn quintic_schedule() {
    let q = Quintic { t0: 10.0, t1: 30.0, x0: 0.1, x1: 0.17 };
    assert_eq!(q.eval(10.0), (0.1, 0.0, 0.0));
    assert_eq!(q.eval(30.0), (0.17, 0.0, 0.0));
    assert_eq!(q.eval(-5.0), (0.1, 0.0, 0.0));
    assert_eq!(q.eval(100.0), (0.17, 0.0, 0.0));
    // continuity just inside the ends (x - x0 = O(s^3), rate O(s^2), acceleration O(s))
    for (t, x) in [(10.0 + 1e-6, 0.1), (30.0 - 1e-6, 0.17)] {
        let (v, d, dd) = q.eval(t);
        assert!((v - x).abs() < 1e-15 && d.abs() < 1e-12 && dd.abs() < 1e-7, "{t}: {v} {d} {dd}");
    }
    let (m, md, mdd) = q.eval(20.0);
    assert!((m - 0.135).abs() < 1e-15 && (md - 1.875 * 0.07 / 20.0).abs() < 1e-15 && mdd.abs() < 1e-15);
    let (mut c1, mut c2) = (FdCheck::default(), FdCheck::default());
    for i in 1..200 {
        let t = 10.0 + 0.1 * i as f64;
        let (_, d, dd) = q.eval(t);
        c1.push(fd(|t| q.eval(t).0, t, 1e-4), d);
        c2.push(fd(|t| q.eval(t).1, t, 1e-4), dd);
    }
    let (w1, w2) = (c1.worst(), c2.worst());
    println!("quintic: worst FD relative error rate {w1:.2e}, acceleration {w2:.2e}");
    assert!(w1 <= 1e-6 && w2 <= 1e-6);
}

/// Jets through `sqrt`, `asin`, `atan2` (all four quadrants), `*`, `/` along smooth inputs
/// with analytic derivatives; FD step 1e-4 (values O(1), time scales >= 0.5: round-off ~2e-12
/// absolute).
#[test]
fn jet_derivatives_match_finite_differences() {
    fn jet(a: f64, w: f64, c: f64, t: f64) -> Jet {
        Jet::new(c + a * (w * t).sin(), a * w * (w * t).cos(), -a * w * w * (w * t).sin())
    }
    let u = |t: f64| jet(0.8, 1.3, 1.5, t); // in [0.7, 2.3]
    let v = |t: f64| jet(0.6, 0.7, 0.1, t); // in [-0.5, 0.7]: asin domain, changes sign
    let w = |t: f64| jet(1.0, 0.45, 0.2, t); // in [-0.8, 1.2]
    type F = Box<dyn Fn(f64) -> Jet>;
    let cases: Vec<(&str, F)> = vec![
        ("sqrt", Box::new(move |t| u(t).sqrt())),
        ("asin", Box::new(move |t| v(t).asin())),
        ("atan2", Box::new(move |t| Jet::atan2(v(t), w(t)))),
        ("mul", Box::new(move |t| u(t) * v(t))),
        ("div", Box::new(move |t| v(t) / u(t))),
        ("composite", Box::new(move |t| (u(t) * w(t) - v(t)).sqrt() * 0.5 / (u(t) + v(t) * v(t)))),
    ];
    for (name, f) in &cases {
        let (mut c1, mut c2) = (FdCheck::default(), FdCheck::default());
        let mut quadrants = [false; 4];
        for i in 0..=300 {
            let t = 0.05 * i as f64;
            if *name == "atan2" {
                // angle FD across the branch cut at +-pi is meaningless: skip its neighbourhood
                let (y, x) = (v(t).v, w(t).v);
                if x < 0.0 && y.abs() < 0.05 {
                    continue;
                }
                quadrants[(y < 0.0) as usize * 2 + (x < 0.0) as usize] = true;
            }
            if *name == "composite" && (u(t).v * w(t).v - v(t).v) <= 0.05 {
                continue;
            }
            let j = f(t);
            c1.push(fd(|t| f(t).v, t, 1e-4), j.d);
            c2.push(fd(|t| f(t).d, t, 1e-4), j.dd);
        }
        if *name == "atan2" {
            assert_eq!(quadrants, [true; 4], "atan2 checked in all four quadrants");
        }
        assert!(c1.pairs.len() > 100, "{name}: enough samples ({})", c1.pairs.len());
        let (w1, w2) = (c1.worst(), c2.worst());
        println!("jet {name}: worst FD relative error d {w1:.2e}, dd {w2:.2e}");
        assert!(w1 <= 1e-6 && w2 <= 1e-6, "jet {name}: {w1:e}, {w2:e}");
    }
    // values are the plain functions
    let (a, b) = (Jet::new(0.3, 1.0, 2.0), Jet::new(-1.2, 0.5, 0.1));
    assert_eq!(Jet::atan2(a, b).v, 0.3f64.atan2(-1.2));
    assert_eq!(a.asin().v, 0.3f64.asin());
    assert_eq!((a / b).v, 0.3 / -1.2);
}

/// The wrist reference for a face normal spinning about a fixed axis, for a wrist turning about
/// `+x, +y, +z` and for the mirrored arm's `-x, +y, -z` (joint angle = sign x Cardan angle).
#[test]
fn wrist_following_reproduces_the_minimal_rotation() {
    for signs in [[1.0, 1.0, 1.0], [-1.0, 1.0, -1.0]] {
        let link4 = rz(0.4) * ry(-0.3) * rx(0.25);
        let q0 = [0.3, -0.5, 0.8];
        let wrist = |q: [f64; 3]| rx(signs[0] * q[0]) * ry(signs[1] * q[1]) * rz(signs[2] * q[2]);
        let hand0 = link4 * wrist(q0);
        let n0 = hand0 * Vec3::new(-1.0, 0.0, 0.0);
        // spin axis 35 deg from n0 (so the normal swings up to 70 deg away from n0, never to -n0)
        let p = hand0 * Vec3::new(0.0, 1.0, 0.0);
        let axis = (n0 * 35f64.to_radians().cos() + p * 35f64.to_radians().sin()).normalize();
        let omega = axis * 0.35;
        let normal = |t: f64| {
            let n = axis_angle(&axis, 0.35 * t) * n0;
            let nd = omega.cross(&n);
            (n, nd, omega.cross(&nd))
        };
        let wf = WristFollowing {
            mode: Following::Orientation,
            world_from_link4: link4,
            world_from_hand0: hand0,
            n0,
            q0,
            axis_signs: signs,
        };
        let eval = |t: f64| {
            let (n, nd, ndd) = normal(t);
            wf.eval(&n, &nd, &ndd)
        };
        // (a) at n = n0: q0 (1e-12: one asin/atan2 round trip)
        let at0 = wf.eval(&n0, &omega.cross(&n0), &omega.cross(&omega.cross(&n0)));
        for k in 0..3 {
            assert!((at0[k].0 - q0[k]).abs() <= 1e-12, "signs {signs:?}: q{}(0) = {} vs {}", k + 5, at0[k].0, q0[k]);
        }
        // (b) the angles rebuild R_h = S(n0 -> n) R_h0 (independent Rodrigues construction), and
        // the hand maps its initial normal direction onto n (1e-12: a few 3x3 products)
        let (mut c1, mut c2) = (FdCheck::default(), FdCheck::default());
        let (mut worst_r, mut max_angle, mut min_cos_b) = (0.0f64, 0.0f64, 1.0f64);
        let n_hand = hand0.transpose() * n0;
        for i in 0..=180 {
            let t = 0.1 * i as f64; // one spin period is 2 pi / 0.35 = 17.95 s
            let (n, _, _) = normal(t);
            let q = eval(t);
            let r = link4 * wrist([q[0].0, q[1].0, q[2].0]);
            let c = n0.cross(&n);
            let ang = c.norm().atan2(n0.dot(&n));
            let s = if c.norm() > 0.0 { axis_angle(&c.normalize(), ang) } else { Mat3::identity() };
            worst_r = worst_r.max((r - s * hand0).abs().max()).max((r * n_hand - n).abs().max());
            max_angle = max_angle.max(ang);
            min_cos_b = min_cos_b.min(q[1].0.cos());
            // (c) rates vs FD (step 1e-4 s: angles O(1), time scale 1/0.35 s; round-off ~2e-12)
            for k in 0..3 {
                c1.push(fd(|t| eval(t)[k].0, t, 1e-4), q[k].1);
                c2.push(fd(|t| eval(t)[k].1, t, 1e-4), q[k].2);
            }
        }
        let (w1, w2) = (c1.worst(), c2.worst());
        println!(
            "wrist following, signs {signs:?}: max |R(q) - S R_h0| = {worst_r:.2e}, max swing {:.1} deg, min cos q6 = {min_cos_b:.3}, worst FD relative error rates {w1:.2e}, accelerations {w2:.2e}",
            max_angle.to_degrees()
        );
        assert!(max_angle > 60f64.to_radians() && min_cos_b > 0.1, "the path swings far but avoids gimbal lock");
        assert!(worst_r <= 1e-12, "signs {signs:?}: rebuilt hand orientation off by {worst_r:e}");
        assert!(w1 <= 1e-6 && w2 <= 1e-6, "signs {signs:?}: wrist rates vs FD: {w1:e}, {w2:e}");
        // mode None holds q0
        let hold = WristFollowing { mode: Following::None, ..wf };
        let (n, nd, ndd) = normal(3.0);
        assert_eq!(hold.eval(&n, &nd, &ndd), q0.map(|q| (q, 0.0, 0.0)));
    }
}

// ---------------------------------------------------------------------------------------------
// 8. invalid parameters

fn expect_invalid<T: std::fmt::Debug>(r: detumble::Result<T>, needle: &str) {
    match r {
        Err(e @ (Error::InvalidParameter { .. } | Error::DimensionMismatch { .. })) => {
            let msg = e.to_string();
            assert!(msg.contains(needle), "error '{msg}' must name '{needle}'");
        }
        other => panic!("expected an InvalidParameter/DimensionMismatch naming '{needle}', got {other:?}"),
    }
}

#[test]
fn bad_gains_are_rejected_naming_the_field() {
    let sg = SmcGains::default();
    let smc = |g: SmcGains, b: Vec<f64>| Smc::new(vec![g, SmcGains::default()], b, "arm1.smc");
    assert!(smc(sg, vec![1.0, 2.0]).is_ok());
    expect_invalid(smc(SmcGains { lambda: 0.0, ..sg }, vec![1.0, 1.0]), "arm1.smc[0].lambda");
    expect_invalid(smc(SmcGains { lambda: f64::NAN, ..sg }, vec![1.0, 1.0]), "lambda");
    expect_invalid(smc(SmcGains { k: -1.0, ..sg }, vec![1.0, 1.0]), "arm1.smc[0].k");
    expect_invalid(smc(SmcGains { epsilon: -0.1, ..sg }, vec![1.0, 1.0]), "epsilon");
    expect_invalid(
        smc(SmcGains { switching: Switching::Saturation { layer: 0.0 }, ..sg }, vec![1.0, 1.0]),
        "switching.layer",
    );
    expect_invalid(smc(sg, vec![1.0, 0.0]), "beta_bar[1]");
    expect_invalid(smc(sg, vec![1.0]), "beta_bar");
    assert!(matches!(smc(sg, vec![1.0]), Err(Error::DimensionMismatch { expected: 2, found: 1, .. })));

    let pg = PpasmcGains::default();
    let arm = BoundaryFn::PAPER_ARM;
    let pp = |g: PpasmcGains, b: BoundaryFn, f: Funnel, beta0: Vec<f64>| {
        Ppasmc::new(vec![PpasmcGains::default(), g], vec![arm, b], f, beta0, "arm2.ppasmc")
    };
    let fun = Funnel::default();
    assert!(pp(pg, arm, fun, vec![1.0, 1.0]).is_ok());
    expect_invalid(pp(PpasmcGains { lambda: -3.0, ..pg }, arm, fun, vec![1.0, 1.0]), "arm2.ppasmc.gains[1].lambda");
    expect_invalid(pp(PpasmcGains { k: 0.0, ..pg }, arm, fun, vec![1.0, 1.0]), "gains[1].k");
    expect_invalid(pp(PpasmcGains { gamma_beta: 0.0, ..pg }, arm, fun, vec![1.0, 1.0]), "gains[1].gamma_beta");
    expect_invalid(pp(PpasmcGains { gamma_f: -3.0, ..pg }, arm, fun, vec![1.0, 1.0]), "gains[1].gamma_f");
    expect_invalid(pp(PpasmcGains { epsilon: -1.0, ..pg }, arm, fun, vec![1.0, 1.0]), "gains[1].epsilon");
    expect_invalid(pp(PpasmcGains { beta_range: [1.5, 5.0], ..pg }, arm, fun, vec![1.0, 1.0]), "beta_range");
    expect_invalid(
        pp(PpasmcGains { switching: Switching::Saturation { layer: 0.0 }, ..pg }, arm, fun, vec![1.0, 1.0]),
        "gains[1].switching.layer",
    );
    let gauss = |p4: f64| BoundaryFn::Gaussian { p1: 0.2, p2: 0.5, p3: 5.0, p4 };
    expect_invalid(pp(pg, gauss(0.0), fun, vec![1.0, 1.0]), "boundaries[1].p4");
    expect_invalid(pp(pg, gauss(-0.1), fun, vec![1.0, 1.0]), "p4");
    let expo = |alpha0: f64, alpha_inf: f64| BoundaryFn::Exponential { alpha0, alpha_inf, rate: 0.5 };
    assert!(pp(pg, expo(0.3, 0.1), fun, vec![1.0, 1.0]).is_ok());
    expect_invalid(pp(pg, expo(0.3, 0.0), fun, vec![1.0, 1.0]), "boundaries[1].alpha_inf");
    expect_invalid(pp(pg, expo(0.3, -0.1), fun, vec![1.0, 1.0]), "alpha_inf");
    expect_invalid(pp(pg, expo(0.1, 0.1), fun, vec![1.0, 1.0]), "boundaries[1].alpha0");
    expect_invalid(pp(pg, expo(0.05, 0.1), fun, vec![1.0, 1.0]), "alpha0");
    expect_invalid(pp(pg, arm, Funnel { margin: 1.0, ..fun }, vec![1.0, 1.0]), "funnel.margin");
    expect_invalid(pp(pg, arm, Funnel { delta_l: 0.0, ..fun }, vec![1.0, 1.0]), "funnel.delta_l");
    expect_invalid(pp(pg, arm, fun, vec![1.0, 0.0]), "beta0[1]");
    expect_invalid(pp(pg, arm, fun, vec![1.0, -2.0]), "beta0[1]");
    expect_invalid(pp(pg, arm, fun, vec![1.0]), "arm2.ppasmc.beta0");
    expect_invalid(Ppasmc::new(vec![pg, pg], vec![arm], fun, vec![1.0, 1.0], "arm2.ppasmc"), "arm2.ppasmc.boundaries");

    // initial error outside the funnel names the DOF (alpha_arm(0) = 0.100001)
    let c = pp(pg, arm, fun, vec![1.0, 1.0]).unwrap();
    assert!(c.check_initial(0.0, &[0.05, -0.09], "arm2.ppasmc").is_ok());
    expect_invalid(c.check_initial(0.0, &[0.05, 0.15], "arm2.ppasmc"), "arm2.ppasmc.boundaries[1]");
    expect_invalid(c.check_initial(0.0, &[-0.1001, 0.0], "arm2.ppasmc"), "arm2.ppasmc.boundaries[0]");
    // at t0 = 5 s the arm funnel is 0.3 wide: 0.15 is admissible there
    assert!(c.check_initial(5.0, &[0.05, 0.15], "arm2.ppasmc").is_ok());

    // impedance
    expect_invalid(
        ImpedanceParams { stiffness: -10.0, ..Default::default() }.validate("impedance"),
        "impedance.stiffness",
    );
    expect_invalid(ImpedanceParams { mass: 0.0, ..Default::default() }.validate("impedance"), "impedance.mass");
    expect_invalid(ImpedanceParams { damping: -1.0, ..Default::default() }.validate("impedance"), "impedance.damping");
    expect_invalid(
        ImpedanceParams { limits: [0.01, 0.1], ..Default::default() }.validate("impedance"),
        "impedance.limits",
    );
}
