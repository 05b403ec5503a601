//! The tumbling target (paper Sec. 2.1, Fig. 2, Table 4): the motion envelope of the paper's
//! isotropic cube against `shared/paper/ANALYSIS.md` 1.1 and 4.1 (and
//! `results/01_target_motion.txt`), and torque-free propagation with `dynamics::Rk4`
//! against closed forms and conservation laws.
//!
//! Checks and tolerances:
//! * envelope figures to the precision the analysis prints them (cone 4.0447 deg +- 1e-3,
//!   tilt 8.089 +- 0.01 deg, period 17.955 +- 0.01 s, jumps +- 0.02-0.05 cm, slope
//!   0.141 +- 0.002, extents +- 2 mm); the report samples at 10 ms, so a sampled extremum is
//!   off by at most `(|omega| dt)^2 / 8 ~ 1.5e-8` relative: the tolerances are set by the
//!   printed digits, not by the sampling;
//! * RK4 at dt = 1 ms: the local error is `~ (|omega| dt)^5 / 120 ~ 5e-20` for
//!   `|omega| = 0.35 rad/s`, so after 9e5 steps truncation is ~1e-14 and round-off
//!   (~1e-16 per step, random-walk to ~1e-13, systematic at worst ~1e-10) dominates. Hence:
//!   isotropic `omega_body` constant to 1e-9 rad/s and the attitude equal to
//!   `exp(omega t)` to 1e-8 rad over 900 s; the axisymmetric precession to 1e-8 rad/s over
//!   300 s; `H` about the centre of mass, `P` and the energy to 1e-9 relative over 900 s; the
//!   centre of mass on its straight line to 1e-8 m.

use detumble::dynamics::Rk4;
use detumble::dynamics::{center_of_mass, forward_kinematics, kinetic_energy, momentum, Data};
use detumble::math::so3::{matrix_to_quat, quat_log};
use detumble::math::{Mat3, Vec3};
use detumble::paper::envelope::{analyze, propagate};
use detumble::target::{Panel, Target, TargetParams};

fn deg(x: f64) -> f64 {
    x.to_degrees()
}

// ---------------------------------------------------------------------------------------------
// 7. Motion envelope of the paper's cube
// ---------------------------------------------------------------------------------------------

#[test]
fn envelope_of_the_paper_cube() {
    let target = TargetParams::default().build().expect("default target builds");
    // solid homogeneous cube: I = m a^2 / 6 = 83.333 kg m^2 on every axis, CoM at the origin
    let i = target.inertia().inertia_com();
    assert!((i - Mat3::identity() * (500.0 / 6.0)).amax() < 1e-12, "cube inertia {i}");
    assert!(target.inertia().com().norm() < 1e-15);
    let r = analyze(&target, 0.01).expect("the paper's target has an envelope");
    println!(
        "cone {:.5} deg (range {:.3e} rad), tilt {:.4} deg, period {:.4} s, ratios {:.5} {:.5}",
        deg(r.cone_half_angle),
        r.cone_half_angle_range.1 - r.cone_half_angle_range.0,
        deg(r.max_tilt),
        r.coning_period,
        r.nutation_ratio_component,
        r.nutation_ratio_total
    );
    println!(
        "jump centre {:.4} cm, corners {:?} cm, slope {:.5}; extents {:?}",
        r.jump_center * 100.0,
        r.jump_corners.map(|j| (j * 1e4).round() / 100.0),
        r.jump_slope,
        r.extents
    );
    // the contact face is +y (nearest omega = [1, 20, -1] deg/s), jumps along world Y
    assert_eq!(r.face_axis, (1, 1.0));
    assert_eq!(r.spin_axis, 1);
    // cone half-angle atan(sqrt 2 / 20) = 4.0447 deg, constant for an isotropic body
    let beta = (2f64.sqrt() / 20.0).atan();
    assert!((deg(r.cone_half_angle) - 4.0447).abs() < 1e-3, "cone half-angle {} deg", deg(r.cone_half_angle));
    assert!((r.cone_half_angle - beta).abs() < 1e-9, "cone half-angle {} vs atan(sqrt2/20) {beta}", r.cone_half_angle);
    let spread = r.cone_half_angle_range.1 - r.cone_half_angle_range.0;
    assert!(spread < 1e-9, "cone half-angle varies by {spread:e} rad for an isotropic body");
    // tilt of the face normal at most 2 beta = 8.089 deg ("within 10 deg")
    assert!((deg(r.max_tilt) - 8.089).abs() < 0.01, "max tilt {} deg", deg(r.max_tilt));
    // coning period 2 pi / |omega| = 17.955 s
    assert!((r.coning_period - 17.955).abs() < 0.01, "coning period {} s", r.coning_period);
    let w = Vec3::new(1.0, 20.0, -1.0).map(f64::to_radians).norm();
    assert!((r.coning_period - std::f64::consts::TAU / w).abs() < 0.01);
    // "nutation <= 5 %": per component 1/20, total sqrt 2 / 20 (exact from omega0)
    assert!((r.nutation_ratio_component - 0.05).abs() < 1e-12, "{}", r.nutation_ratio_component);
    assert!((r.nutation_ratio_total - 2f64.sqrt() / 20.0).abs() < 1e-12, "{}", r.nutation_ratio_total);
    assert!((r.nutation_ratio_total - 0.0707).abs() < 1e-4);
    // jumps: centre 0.50 cm; corners (results/01: 9.45, 9.99, 9.99, 10.45 cm; the
    // (0.5, 0.5, 0.5) and (-0.5, 0.5, -0.5) corners are the 9.99 ones)
    assert!((r.jump_center * 100.0 - 0.50).abs() < 0.02, "centre jump {} cm", r.jump_center * 100.0);
    let mut corners = r.jump_corners.map(|j| j * 100.0);
    corners.sort_by(f64::total_cmp);
    for (got, want) in corners.iter().zip([9.45, 9.99, 9.99, 10.45]) {
        assert!((got - want).abs() < 0.05, "corner jumps {corners:?} cm, expected [9.45, 9.99, 9.99, 10.45]");
    }
    // jump ~ 2 sin(beta) rho = 0.1411 rho
    assert!((r.jump_slope - 0.141).abs() < 0.002, "jump slope {}", r.jump_slope);
    assert_eq!(r.jumps.len(), 41 * 41);
    // every face point: 2 cm at rho ~ 0.14 m and 8 cm at rho ~ 0.57 m ("2 cm to 8 cm"), and the
    // face's largest jump is 10.45 cm
    let max_jump = r.jumps.iter().map(|j| j.1).fold(0.0, f64::max);
    assert!((max_jump * 100.0 - 10.45).abs() < 0.05, "largest face jump {} cm", max_jump * 100.0);
    // envelope extents: X, Z in +-0.762 m, Y in +-0.595 m
    for (d, half) in [(0, 0.762), (1, 0.595), (2, 0.762)] {
        let [lo, hi] = r.extents[d];
        assert!(
            (lo + half).abs() < 2e-3 && (hi - half).abs() < 2e-3,
            "axis {d}: extent [{lo}, {hi}], expected +-{half}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Torque-free propagation
// ---------------------------------------------------------------------------------------------

/// Conserved quantities of a one-body target: world-frame linear momentum, angular momentum
/// about the centre of mass, kinetic energy, centre of mass.
fn invariants(target: &Target, data: &mut Data, q: &[f64], v: &[f64]) -> (Vec3, Vec3, f64, Vec3) {
    let model = &target.model;
    forward_kinematics(model, data, q, Some(v), None);
    let h = momentum(model, data);
    let com = center_of_mass(model, data);
    (h.lin, h.ang - com.cross(&h.lin), kinetic_energy(model, data), com)
}

/// Integrates the target torque-free at `dt` for `steps` steps, calling `check(step, q, v)`
/// after every step.
fn run(target: &Target, dt: f64, steps: usize, mut check: impl FnMut(usize, &[f64], &[f64])) {
    let model = &target.model;
    let mut data = Data::new(model);
    let mut rk = Rk4::new(model);
    let (mut q, mut v) = (target.q0.to_vec(), target.v0.to_vec());
    let tau = [0.0; 6];
    for step in 1..=steps {
        rk.step(model, &mut data, &mut q, &mut v, &tau, None, dt);
        check(step, &q, &v);
    }
}

fn quat_matrix(q: &[f64]) -> Mat3 {
    detumble::math::so3::quat_to_matrix(&q[3..7])
}

#[test]
fn isotropic_cube_spins_uniformly() {
    let target = TargetParams::default().build().unwrap();
    let w0 = Vec3::new(target.v0[0], target.v0[1], target.v0[2]);
    let (dt, steps) = (1e-3, 900_000);
    let (mut w_err, mut r_err) = (0.0f64, 0.0f64);
    run(&target, dt, steps, |step, q, v| {
        let e = (Vec3::new(v[0], v[1], v[2]) - w0).amax();
        w_err = w_err.max(e);
        assert!(e < 1e-9, "t = {}: omega_body moved by {e:e} rad/s", step as f64 * dt);
        if step % 1000 == 0 {
            // constant body rate from R(0) = 1: R(t) = exp(omega0 t)
            let t = step as f64 * dt;
            let exact = nalgebra::Rotation3::new(w0 * t).into_inner();
            let d = quat_log(&matrix_to_quat(&(exact.transpose() * quat_matrix(q)))).norm();
            r_err = r_err.max(d);
            assert!(d < 1e-8, "t = {t}: attitude is {d:e} rad from exp(omega t)");
            // the centre of mass (the origin) stays at [6, 0, 0]
            let p = Vec3::new(q[0], q[1], q[2]) - Vec3::new(6.0, 0.0, 0.0);
            assert!(p.norm() < 1e-12, "t = {t}: the cube drifted by {p:?}");
        }
    });
    println!("isotropic cube, 900 s: |omega - omega0| <= {w_err:.1e} rad/s, attitude error {r_err:.1e} rad");
    // paper::envelope::propagate gives the same motion at its sample instants
    let samples = propagate(&target, 60.0, 1e-3, 1.0);
    assert_eq!(samples.len(), 61);
    for s in &samples {
        let exact = nalgebra::Rotation3::new(w0 * s.t).into_inner();
        let d = quat_log(&matrix_to_quat(&(exact.transpose() * s.pose.rot))).norm();
        assert!(d < 1e-10, "propagate t = {}: attitude {d:e} rad from exp(omega t)", s.t);
        assert!((s.omega_body - w0).amax() < 1e-12, "propagate t = {}: omega moved", s.t);
    }
}

#[test]
fn axisymmetric_target_precesses_as_the_closed_form() {
    // I1 = I2 = 100, I3 = 150: body-frame omega_3 constant and omega_perp rotating at
    // Omega = (I3 - I1) / I1 omega_3 (Euler's equations)
    let params =
        TargetParams { inertia: Some([100.0, 100.0, 150.0]), omega_deg: [3.0, 0.0, 20.0], ..Default::default() };
    let target = params.build().unwrap();
    let (w1, w3) = (3f64.to_radians(), 20f64.to_radians());
    let big_omega = (150.0 - 100.0) / 100.0 * w3;
    let (dt, steps) = (1e-3, 300_000);
    let mut data = Data::new(&target.model);
    let (_, h0, e0, _) = invariants(&target, &mut data, &target.q0, &target.v0);
    let (mut worst, mut worst_h) = (0.0f64, 0.0f64);
    let (mut wx_lo, mut wx_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    run(&target, dt, steps, |step, q, v| {
        let t = step as f64 * dt;
        let exact = Vec3::new(w1 * (big_omega * t).cos(), w1 * (big_omega * t).sin(), w3);
        let e = (Vec3::new(v[0], v[1], v[2]) - exact).amax();
        worst = worst.max(e);
        wx_lo = wx_lo.min(v[0]);
        wx_hi = wx_hi.max(v[0]);
        assert!(e < 1e-8, "t = {t}: omega_body = {:?}, closed form {exact:?} ({e:e} rad/s)", &v[..3]);
        if step % 1000 == 0 {
            let (_, h, en, _) = invariants(&target, &mut data, q, v);
            let eh = (h - h0).norm() / h0.norm();
            worst_h = worst_h.max(eh);
            assert!(eh < 1e-9, "t = {t}: H moved by {eh:e}");
            assert!((en - e0).abs() < 1e-9 * e0, "t = {t}: energy moved");
        }
    });
    // the transverse rate really rotates (the test is not vacuous): omega_x spans +-w1
    assert!(wx_lo < -0.99 * w1 && wx_hi > 0.99 * w1, "omega_x in [{wx_lo}, {wx_hi}]");
    println!(
        "axisymmetric, 300 s (Omega = {big_omega:.4} rad/s): omega error {worst:.1e} rad/s, H drift {worst_h:.1e}"
    );
}

/// Runs 900 s and checks `P`, `H` about the centre of mass, the energy, and the centre of mass
/// moving on a straight line at `P / m`. Returns the worst relative drifts.
fn check_conservation(name: &str, target: &Target) -> (f64, f64, f64, f64) {
    let model = &target.model;
    let mass = model.total_mass();
    let mut data = Data::new(model);
    let (p0, h0, e0, c0) = invariants(target, &mut data, &target.q0, &target.v0);
    let vc = p0 / mass;
    let (dt, steps) = (1e-3, 900_000);
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    run(target, dt, steps, |step, q, v| {
        if step % 500 != 0 {
            return;
        }
        let t = step as f64 * dt;
        let (p, h, e, c) = invariants(target, &mut data, q, v);
        let ep = (p - p0).norm() / p0.norm().max(1e-300);
        let eh = (h - h0).norm() / h0.norm();
        let ee = (e - e0).abs() / e0;
        let ec = (c - (c0 + vc * t)).norm();
        worst = (worst.0.max(ep), worst.1.max(eh), worst.2.max(ee), worst.3.max(ec));
        assert!(eh < 1e-9, "{name}, t = {t}: angular momentum about the CoM drifted by {eh:e}");
        assert!(((h.norm() - h0.norm()) / h0.norm()).abs() < 1e-9, "{name}, t = {t}: |H| drifted");
        assert!(ee < 1e-9, "{name}, t = {t}: kinetic energy drifted by {ee:e}");
        if p0.norm() > 0.0 {
            assert!(ep < 1e-9, "{name}, t = {t}: linear momentum drifted by {ep:e}");
        }
        assert!(ec < 1e-8, "{name}, t = {t}: centre of mass is {ec:e} m off its straight line");
    });
    println!(
        "{name}, 900 s: |P0| = {:.4} kg m/s, |H0| = {:.4} N m s, T0 = {e0:.4} J; drift P {:.1e}, H {:.1e}, \
         T {:.1e}, CoM {:.1e} m",
        p0.norm(),
        h0.norm(),
        worst.0,
        worst.1,
        worst.2,
        worst.3
    );
    worst
}

#[test]
fn asymmetric_box_conserves_momentum_and_energy() {
    let params = TargetParams { inertia: Some([80.0, 100.0, 90.0]), ..Default::default() };
    let target = params.build().unwrap();
    check_conservation("diag(80, 100, 90)", &target);
    // genuine nutation. Exact amplitude: for I = diag(Ix, Iy, Iz) with spin about y,
    // `Ix (Iy - Ix) wx^2 + Iz (Iy - Iz) wz^2` (= Iy 2T - |H|^2) is invariant, so
    // `max |wx| = sqrt((1600 * 1 + 900 * 1) / 1600) = 1.25 deg/s`; the nutation period is
    // `2 pi / (wy sqrt((Iy - Ix)(Iy - Iz) / (Ix Iz))) ~ 108 s`.
    // ANALYSIS 4.1 prints "omega_x between -1.250 and 1.000 deg/s": that is the range over the
    // 0-60 s window of its script (`solve_ivp(.., (0, 60), ..)`), where +1.000 is merely the
    // initial value; over a full period the range is +-1.250. Both are checked: the 60 s
    // window to the printed 3 decimals (+-2e-3 deg/s), the full period to 1e-6 deg/s (1 ms
    // sampling of a 108 s oscillation misses the peak by ~(2 pi 1e-3 / 108)^2 / 2 ~ 2e-9).
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut lo60, mut hi60) = (f64::INFINITY, f64::NEG_INFINITY);
    run(&target, 1e-3, 120_000, |step, _, v| {
        lo = lo.min(v[0]);
        hi = hi.max(v[0]);
        if step <= 60_000 {
            lo60 = lo60.min(v[0]);
            hi60 = hi60.max(v[0]);
        }
    });
    hi60 = hi60.max(target.v0[0]);
    println!(
        "diag(80, 100, 90): omega_x in [{:.4}, {:.4}] deg/s over 0-60 s, [{:.7}, {:.7}] deg/s over 120 s",
        deg(lo60),
        deg(hi60),
        deg(lo),
        deg(hi)
    );
    assert!(
        (deg(lo60) + 1.250).abs() < 2e-3 && (deg(hi60) - 1.000).abs() < 2e-3,
        "omega_x over 0-60 s in [{}, {}] deg/s, analysis: [-1.250, 1.000]",
        deg(lo60),
        deg(hi60)
    );
    assert!(
        (deg(lo) + 1.25).abs() < 1e-6 && (deg(hi) - 1.25).abs() < 1e-6,
        "omega_x over a nutation period in [{}, {}] deg/s, exact +-1.25",
        deg(lo),
        deg(hi)
    );
}

#[test]
fn paneled_target_conserves_momentum_and_its_centre_of_mass_drifts_uniformly() {
    // two unequal solar panels off the body axes: the centre of mass leaves the body origin
    // and the body axes are no longer principal
    let params = TargetParams {
        panels: vec![
            Panel { mass: 30.0, size: [2.0, 0.02, 1.0], center: [1.5, 0.0, 0.1] },
            Panel { mass: 20.0, size: [1.6, 0.02, 1.0], center: [-1.3, 0.05, 0.0] },
        ],
        ..Default::default()
    };
    let target = params.build().unwrap();
    assert!((target.model.total_mass() - 550.0).abs() < 1e-12);
    let c = target.inertia().com();
    let expected = Vec3::new(30.0 * 1.5 - 20.0 * 1.3, 20.0 * 0.05, 30.0 * 0.1) / 550.0;
    assert!((c - expected).norm() < 1e-15, "centre of mass {c:?}, expected {expected:?}");
    let ic = target.inertia().inertia_com();
    assert!(ic[(0, 1)].abs() > 1e-3 && ic[(0, 2)].abs() > 1e-3, "products of inertia vanish: {ic}");
    assert_eq!(target.corners().len(), 24);
    // the centre of mass really moves (the straight-line check is not vacuous): the body
    // origin starts at rest, so v_com = omega x c ~ 0.012 m/s
    let w = Vec3::new(target.v0[0], target.v0[1], target.v0[2]);
    assert!(w.cross(&c).norm() > 1e-2, "centre of mass speed {}", w.cross(&c).norm());
    check_conservation("cube + 2 panels", &target);
}
