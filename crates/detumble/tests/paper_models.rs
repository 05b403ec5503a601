//! The paper's concrete models against the paper and against independent constructions:
//! the deformable effector (Sec. 2.2, eqs. 1-4 with errata E1-E3, Table 1), the motion-
//! adjustment study (Sec. 2.4, Table 3, erratum E3b), the dual-arm robot (Sec. 2.3, eqs. 5-7,
//! Table 2 and the defaults of ANALYSIS.md section 5), its URDF export, and the parameter
//! checks.
//!
//! Reference numbers are those of `shared/paper/ANALYSIS.md` sections 1.2-1.4, 4.2-4.5 and
//! `shared/paper/results/02_effector_kinematics.txt` (independent Python/sympy).
//!
//! Checks and tolerances (each is also stated where it is asserted):
//! * Table 1 values to 1e-3 in the table's units (deg, m): the table prints three decimals;
//! * `theta_dot`, `theta_ddot` against Richardson-extrapolated central differences of `theta`
//!   along `x_c(t) = 0.17 + 0.05 sin t`: truncation `O(h^4) ~ 1e-13`, round-off
//!   `eps |theta| / h^2 ~ 1e-10` at `h = 1e-3`, so 1e-6 relative to the largest rate on the
//!   trajectory is a loose bound that still catches any formula error (the printed eq. 4, E1,
//!   is off by a factor 3); `reach_slope` likewise against the FD of `axial_reach`;
//! * `xc_from_reach(axial_reach(x)) = x` to 1e-12 (a few round-offs of a sqrt and a division);
//! * Table 3: `delta x_c = -0.2411`, `delta r_c = +0.1924` to 5e-4 m (Table 3 prints four
//!   decimals of metres; the analysis reproduces them to 1e-4); the arm-only retreat to 1 mm
//!   and no joint beyond 2 deg (Table 3's largest change is 1.93 deg);
//! * mass matrix symmetry, `G^T M G` and URDF round trip to 1e-12 relative (max norm): exact
//!   identities up to a handful of round-offs on entries up to ~1e4;
//! * reduced forward dynamics against a KKT-constrained tree solve to 1e-9 relative (max norm,
//!   floor 1): both are exact methods and differ only by round-off amplified by the KKT
//!   condition number (a 2 t base against 0.2 kg m^2 fingers); measured ~5e-14;
//! * unforced reduced RK4 (dt = 1 ms, 100 s, `|v_r| ~ 0.23`), once with zero torques and once
//!   with a conservative spring on the drive sliders: momentum to 1e-9 and energy to 1e-6
//!   relative. RK4's local error is `~(omega dt)^5 ~ 1e-18` per step for `omega ~ 0.2 rad/s`
//!   (`~(6e-3)^5` for the spring), so the bounds sit far above truncation and round-off and
//!   catch only an `M_r`/`h_r` inconsistent with the tree (e.g. a wrong `theta_ddot` term).

mod common;

use common::rel_err;
use detumble::dynamics::{
    crba, forward_kinematics, kinetic_energy, momentum, reduced_dynamics, reduced_forward_dynamics, rnea, Data,
};
use detumble::math::{Force, Vec3};
use detumble::model::random::Rng;
use detumble::model::urdf::{parse_urdf, to_urdf, RootJoint};
use detumble::model::{Coupling, Joint};
use detumble::robot::adjust::{table3, TABLE3_Q0_DEG};
use detumble::robot::{EffectorGeometry, Robot, RobotParams};
use detumble::target::{Panel, TargetParams};
use detumble::{Error, Model};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

const XC_CLOSED: f64 = 0.346_410_161_513_775_4; // 0.2 sqrt 3 (erratum E3)

fn robot() -> Robot {
    RobotParams::default().build().expect("default robot builds")
}

// ---------------------------------------------------------------------------------------------
// 1. Effector kinematics (Table 1, eq. 4 corrected)
// ---------------------------------------------------------------------------------------------

#[test]
fn effector_reproduces_table1() {
    let e = EffectorGeometry::default();
    assert!((e.xc_max - XC_CLOSED).abs() < 1e-15, "closed limit 0.2 sqrt 3 (E3), got {}", e.xc_max);
    // (x_c, theta [deg], L_c [m], r_c [m]) from Table 1 (closed state at 0.3464, erratum E3)
    // and ANALYSIS.md 4.2 for the intermediate rows. Tolerance 1e-3 in table units.
    let rows = [
        (XC_CLOSED, 30.000, 0.433, 0.250),
        (0.05, 75.964, 0.121, 0.485),
        (0.10, 63.435, 0.2236, 0.4472),
        (0.17, 49.635, 0.3238, 0.3810),
    ];
    for (xc, th, lc, rc) in rows {
        let (t, l, r) = (e.theta(xc).to_degrees(), e.axial_reach(xc), e.tip_circle_radius(xc));
        println!("x_c = {xc:.4}: theta = {t:.4} deg, L_c = {l:.5} m, r_c = {r:.5} m");
        assert!((t - th).abs() < 1e-3, "x_c = {xc}: theta = {t} deg, Table 1: {th}");
        assert!((l - lc).abs() < 1e-3, "x_c = {xc}: L_c = {l} m, Table 1: {lc}");
        assert!((r - rc).abs() < 1e-3, "x_c = {xc}: r_c = {r} m, Table 1: {rc}");
    }
    // the printed closed state x_c = 0.350 does NOT give 30 deg (erratum E3): 29.745 deg
    assert!((e.theta(0.35).to_degrees() - 29.745).abs() < 1e-3);
}

#[test]
fn effector_rates_match_finite_differences() {
    let e = EffectorGeometry::default();
    let x = |t: f64| 0.17 + 0.05 * t.sin();
    let xd = |t: f64| 0.05 * t.cos();
    let xdd = |t: f64| -0.05 * t.sin();
    let th = |t: f64| e.theta(x(t));
    // Richardson-extrapolated central differences: D(h) has error c h^2 + O(h^4), so
    // (4 D(h/2) - D(h)) / 3 is O(h^4) ~ 1e-12 at h = 1e-3; round-off eps / h^2 ~ 1e-10.
    let h = 1e-3;
    let d1 = |t: f64, h: f64| (th(t + h) - th(t - h)) / (2.0 * h);
    let d2 = |t: f64, h: f64| (th(t + h) - 2.0 * th(t) + th(t - h)) / (h * h);
    let ts: Vec<f64> = (0..200).map(|k| 0.037 * k as f64).collect();
    let rate = |t: f64| e.theta_dot(x(t), xd(t));
    let acc = |t: f64| e.theta_ddot(x(t), xd(t), xdd(t));
    let scale1 = ts.iter().map(|&t| rate(t).abs()).fold(0.0, f64::max);
    let scale2 = ts.iter().map(|&t| acc(t).abs()).fold(0.0, f64::max);
    let (mut w1, mut w2) = (0.0f64, 0.0f64);
    for &t in &ts {
        let fd1 = (4.0 * d1(t, h / 2.0) - d1(t, h)) / 3.0;
        let fd2 = (4.0 * d2(t, h / 2.0) - d2(t, h)) / 3.0;
        // relative to the largest value on the trajectory (the rates cross zero)
        let e1 = (rate(t) - fd1).abs() / scale1;
        let e2 = (acc(t) - fd2).abs() / scale2;
        w1 = w1.max(e1);
        w2 = w2.max(e2);
        assert!(e1 < 1e-6, "t = {t}: theta_dot = {} but FD gives {fd1} (rel {e1:e})", rate(t));
        assert!(e2 < 1e-6, "t = {t}: theta_ddot = {} but FD gives {fd2} (rel {e2:e})", acc(t));
    }
    println!("theta_dot worst rel err {w1:.1e}, theta_ddot worst rel err {w2:.1e}");
    // the corrected eq. 4 at the analysis' check point (erratum E1): -0.029028 rad/s
    assert!((e.theta_dot(0.17, 0.01) + 0.029028).abs() < 1e-6, "{}", e.theta_dot(0.17, 0.01));
    assert!((e.theta_ddot(0.17, 0.01, 0.001) + 0.001470).abs() < 1e-6, "{}", e.theta_ddot(0.17, 0.01, 0.001));
}

#[test]
fn reach_inverse_and_slope() {
    let e = EffectorGeometry::default();
    let mut worst = 0.0f64;
    let mut worst_slope = 0.0f64;
    for k in 0..=400 {
        let xc = e.xc_min + (e.xc_max - e.xc_min) * k as f64 / 400.0;
        let back = e.xc_from_reach(e.axial_reach(xc)).expect("reach inside (0, l_f)");
        worst = worst.max((back - xc).abs());
        assert!((back - xc).abs() < 1e-12, "xc_from_reach(axial_reach({xc})) = {back}");
        // central FD, h = 1e-5: truncation h^2 |L'''| / 6 ~ 1e-9, round-off 1e-16 / h ~ 1e-11;
        // slope in [0.31, 2.3], so 1e-7 absolute
        let h = 1e-5;
        let fd = (e.axial_reach(xc + h) - e.axial_reach(xc - h)) / (2.0 * h);
        worst_slope = worst_slope.max((e.reach_slope(xc) - fd).abs());
        assert!((e.reach_slope(xc) - fd).abs() < 1e-7, "x_c = {xc}: reach_slope {} vs FD {fd}", e.reach_slope(xc));
    }
    // ANALYSIS.md 1.2: dL_c/dx_c = 1.106 at 0.17 and 1.789 at 0.10
    assert!((e.reach_slope(0.17) - 1.1059).abs() < 1e-4);
    assert!((e.reach_slope(0.10) - 1.7889).abs() < 1e-4);
    // outside (0, l_f) there is no drive position
    for bad in [0.0, -0.1, 0.5, 0.7, f64::NAN] {
        assert!(e.xc_from_reach(bad).is_none(), "reach {bad} must have no x_c");
    }
    println!("xc_from_reach worst {worst:.1e} m, reach_slope worst {worst_slope:.1e}");
}

#[test]
fn tip_positions_lie_on_the_tip_circle() {
    let e = EffectorGeometry::default();
    for xc in [0.05, 0.1, 0.17, 0.25, XC_CLOSED] {
        let tips: Vec<Vec3> = (0..3).map(|p| e.tip_position(xc, p)).collect();
        for (p, t) in tips.iter().enumerate() {
            // 1e-12 m: a few round-offs of sin/cos times 0.5 m
            assert!((t.norm() - e.finger_length).abs() < 1e-12, "finger {p}: |tip| = {}", t.norm());
            assert!((t.x - e.axial_reach(xc)).abs() < 1e-12, "finger {p}: axial {} vs L_c", t.x);
            let radial = (t.y * t.y + t.z * t.z).sqrt();
            assert!((radial - e.tip_circle_radius(xc)).abs() < 1e-12, "finger {p}: radial {radial} vs r_c");
            // azimuth from Y_h towards Z_h as declared
            let az = t.z.atan2(t.y);
            let d = (az - e.finger_azimuths[p]).rem_euclid(std::f64::consts::TAU);
            assert!(d < 1e-12 || std::f64::consts::TAU - d < 1e-12, "finger {p}: azimuth {az}");
        }
        for p in 0..3 {
            let (a, b) = (tips[p], tips[(p + 1) % 3]);
            let (ra, rb) = (Vec3::new(0.0, a.y, a.z), Vec3::new(0.0, b.y, b.z));
            let ang = ra.cross(&rb).norm().atan2(ra.dot(&rb)).to_degrees();
            assert!((ang - 120.0).abs() < 1e-9, "fingers {p}, {}: {ang} deg apart", (p + 1) % 3);
        }
        // the tip-circle centre is on the hand axis at L_c
        let c = tips.iter().sum::<Vec3>() / 3.0;
        assert!((c - Vec3::new(e.axial_reach(xc), 0.0, 0.0)).norm() < 1e-12, "centre {c:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Table 3: motion adjustment
// ---------------------------------------------------------------------------------------------

#[test]
fn table3_adjustment() {
    let robot = robot();
    let q0 = TABLE3_Q0_DEG.map(f64::to_radians);
    let adj = table3(&robot, q0, XC_CLOSED, 0.2).expect("Table 3 runs");
    let dxc = adj.xc1 - adj.xc0;
    println!(
        "Table 3: xc0 = {:.4}, xc1 = {:.4}, dx_c = {dxc:.5}, dr_c = {:.5}, theta0 = {:.4} deg, theta1 = {:.4} deg",
        adj.xc0,
        adj.xc1,
        adj.delta_rc,
        adj.theta0.to_degrees(),
        adj.theta1.to_degrees()
    );
    println!("centre0 = {:?}, axis0 = {:?}", adj.center0, adj.axis0);
    println!(
        "arm dq [deg] = {:?} (Table 3: {:?}); ik = {:?}",
        adj.delta_q.map(|x| (x.to_degrees() * 1e3).round() / 1e3),
        detumble::paper::table3::TABLE3_DQ_DEG,
        adj.ik
    );
    // Way 1 (effector only): Table 3 / ANALYSIS 4.2, 5e-4 m (four printed decimals)
    assert!((dxc + 0.2411).abs() < 5e-4, "delta x_c = {dxc} m, Table 3: -0.2411");
    assert!((adj.delta_rc - 0.1924).abs() < 5e-4, "delta r_c = {} m, Table 3: +0.1924", adj.delta_rc);
    // erratum E3b: 30.00 deg at x_c = 0.3464, not 30.29 (1e-9 deg: exact atan)
    assert!((adj.theta0.to_degrees() - 30.0).abs() < 1e-9, "theta0 = {} deg", adj.theta0.to_degrees());
    assert!((adj.theta1.to_degrees() - 62.223).abs() < 1e-3, "theta1 = {} deg", adj.theta1.to_degrees());
    let goal = adj.center0 - adj.axis0 * 0.2;
    // the palm does not move, so the centre retreats exactly along -X_h: 1 mm requested; the
    // construction is exact, so 1e-9 m (round-off of forward kinematics at 6 m)
    let e_eff = (adj.center_effector - goal).norm();
    assert!(e_eff < 1e-3, "effector-only centre misses the retreat by {e_eff} m");
    assert!(e_eff < 1e-9, "effector-only centre misses the retreat by {e_eff} m (exact construction)");
    // Way 2 (arm only): reaches the retreat to 1 mm, no joint moves more than 2 deg
    let e_arm = (adj.center_arm - goal).norm();
    assert!(e_arm <= 1e-3, "arm-only centre misses the retreat by {e_arm} m");
    for (k, d) in adj.delta_q.iter().enumerate() {
        assert!(d.to_degrees().abs() <= 2.0, "joint {} moves {} deg (> 2 deg)", k + 1, d.to_degrees());
    }
    // the default arm layout (a fit to Table 3) puts the initial centre near [6, 1.5, 0]
    let e0 = (adj.center0 - Vec3::new(6.0, 1.5, 0.0)).norm();
    println!("initial tip-circle centre {:?}: {e0:.4} m from Table 3's [6, 1.5, 0]", adj.center0);
    assert!(e0 < 1e-2, "initial centre {:?} is {e0} m from [6, 1.5, 0]", adj.center0);
    println!("effector-only retreat error {e_eff:.1e} m, arm-only {e_arm:.1e} m");
}

// ---------------------------------------------------------------------------------------------
// 3. The dual-arm robot model
// ---------------------------------------------------------------------------------------------

/// Random reduced state: base pose and twist, arm joints in +-1 rad, `x_c` in the range.
fn random_state(robot: &Robot, rng: &mut Rng, v_scale: f64) -> (Vec<f64>, Vec<f64>) {
    let mut joints = [[0.0; 7]; 2];
    let mut xc = [0.0; 2];
    for a in 0..2 {
        for k in 0..7 {
            joints[a][k] = rng.range(-1.0, 1.0);
        }
        xc[a] = rng.range(0.05, XC_CLOSED);
    }
    let mut q = robot.configuration(joints, xc);
    for k in 0..3 {
        q[k] = rng.range(-2.0, 2.0);
    }
    q[3..7].copy_from_slice(&rng.quaternion());
    let nv = robot.model.reduction().nv();
    let v = (0..nv).map(|_| rng.range(-v_scale, v_scale)).collect();
    (q, v)
}

fn expand(model: &Model, q_r: &[f64], v_r: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let red = model.reduction();
    let (mut q, mut v) = (vec![0.0; model.nq()], vec![0.0; model.nv()]);
    red.expand_q(q_r, &mut q);
    red.expand_v(q_r, v_r, &mut v);
    (q, v)
}

#[test]
fn robot_dimensions_and_mass() {
    let robot = robot();
    let m = &robot.model;
    assert_eq!((m.nq(), m.nv()), (29, 28), "tree coordinates: 7 + 2 (7 + 1 + 3), 6 + 2 (7 + 1 + 3)");
    let red = m.reduction();
    assert_eq!((red.nq(), red.nv()), (23, 22), "reduced: the six finger hinges are followers");
    assert_eq!(red.couplings().len(), 6);
    let expected = 2000.0 + 2.0 * (31.5 + 2.0 + 0.8 + 7.5);
    assert!((m.total_mass() - expected).abs() < 1e-9, "total mass {} kg, expected {expected}", m.total_mass());
    // the arms' DOFs partition the 16 non-base reduced DOFs
    let mut all: Vec<usize> = robot.arms.iter().flat_map(|a| a.dofs).collect();
    all.sort_unstable();
    assert_eq!(all, (6..22).collect::<Vec<_>>());
    // the finger hinges of the tree equal theta(x_c) (the coupling is the paper's eq. 4)
    let q_r = robot.configuration([[0.1; 7], [-0.2; 7]], [0.1, 0.3]);
    let (q, _) = expand(m, &q_r, &[0.0; 22]);
    for (a, arm) in robot.arms.iter().enumerate() {
        let xc = q_r[arm.coords[7]];
        for &f in &arm.fingers {
            assert!((q[m.q_index(f)] - robot.effector.theta(xc)).abs() < 1e-15, "arm {a} finger hinge");
        }
    }
}

#[test]
fn reduced_mass_matrix_structure() {
    let robot = robot();
    let model = &robot.model;
    let red = model.reduction();
    let mut data = Data::new(model);
    let mut rng = Rng::new(11);
    let (mut w_sym, mut w_gmg, mut min_eig) = (0.0f64, 0.0f64, f64::INFINITY);
    for s in 0..20 {
        let (q_r, v_r) = random_state(&robot, &mut rng, 0.2);
        reduced_dynamics(model, &mut data, &q_r, &v_r, None);
        let mr = data.mass_matrix_r.clone();
        assert_eq!(mr.shape(), (22, 22));
        let scale = mr.amax();
        // symmetric to 1e-12 relative
        let asym = (&mr - mr.transpose()).amax() / scale;
        w_sym = w_sym.max(asym);
        assert!(asym <= 1e-12, "sample {s}: M_r asymmetric by {asym:e}");
        // positive definite: Cholesky succeeds and the smallest eigenvalue is positive
        assert!(mr.clone().cholesky().is_some(), "sample {s}: Cholesky of M_r fails");
        let eig = SymmetricEigen::new(mr.clone()).eigenvalues.min();
        min_eig = min_eig.min(eig);
        assert!(eig > 0.0, "sample {s}: min eigenvalue of M_r = {eig:e}");
        // paper eq. (7): arm 1 and arm 2 couple only through the base: exactly zero blocks
        for &i in &robot.arms[0].dofs {
            for &j in &robot.arms[1].dofs {
                assert_eq!(mr[(i, j)], 0.0, "sample {s}: M_r[{i}, {j}] (arm 1 x arm 2) = {:e}", mr[(i, j)]);
                assert_eq!(mr[(j, i)], 0.0, "sample {s}: M_r[{j}, {i}] (arm 2 x arm 1) = {:e}", mr[(j, i)]);
            }
        }
        // base-arm coupling blocks are not zero (the test above is not vacuous)
        let cpl = robot.arms[0].dofs.iter().map(|&j| (0..6).map(|i| mr[(i, j)].abs()).fold(0.0, f64::max));
        assert!(cpl.fold(0.0, f64::max) > 1e-3, "sample {s}: base/arm-1 coupling vanished");
        // M_r = G^T M G, dense, 1e-12 relative
        let (q, _) = expand(model, &q_r, &v_r);
        let mut d2 = Data::new(model);
        let m_tree = crba(model, &mut d2, &q).clone();
        let g = red.g_matrix(&q_r);
        assert_eq!(g.shape(), (28, 22));
        let gmg = g.transpose() * m_tree * &g;
        let e = (&mr - &gmg).amax() / scale;
        w_gmg = w_gmg.max(e);
        assert!(e <= 1e-12, "sample {s}: M_r differs from G^T M G by {e:e} (relative)");
    }
    println!("M_r asymmetry {w_sym:.1e}, |M_r - G^T M G| {w_gmg:.1e}, min eigenvalue {min_eig:.3e}");
}

#[test]
fn reduced_forward_dynamics_matches_kkt_solve() {
    let robot = robot();
    let model = &robot.model;
    let eff = &robot.effector;
    let (nv, nvr) = (model.nv(), model.reduction().nv());
    let mut data = Data::new(model);
    let mut rng = Rng::new(12);
    let mut worst = 0.0f64;
    for s in 0..20 {
        let (q_r, v_r) = random_state(&robot, &mut rng, 0.3);
        let tau_r: Vec<f64> = (0..nvr).map(|_| rng.range(-5.0, 5.0)).collect();
        let a_r = reduced_forward_dynamics(model, &mut data, &q_r, &v_r, &tau_r, None).expect("M_r is SPD").clone();
        // the full tree: M, h = RNEA(q, v, 0), actuation on the independent DOFs only
        let (q, v) = expand(model, &q_r, &v_r);
        let m = crba(model, &mut data, &q).clone();
        let h = rnea(model, &mut data, &q, &v, &vec![0.0; nv], None).clone();
        let mut tau = DVector::zeros(nv);
        for (r, &t) in model.reduction().reduced_v_to_tree().iter().enumerate() {
            tau[t] = tau_r[r];
        }
        // constraints theta_f = atan(R0 / x_c): Phi a = theta_ddot(x_c, xd, 0) with
        // Phi = [+1 at the finger, -dtheta/dx_c at the slider]; from EffectorGeometry only
        let mut phi = DMatrix::zeros(6, nv);
        let mut rhs_c = DVector::zeros(6);
        let mut row = 0;
        for arm in &robot.arms {
            let (wq, wv) = (model.q_index(arm.wheel), model.v_index(arm.wheel));
            let (x, xd) = (q[wq], v[wv]);
            for &f in &arm.fingers {
                assert!((q[model.q_index(f)] - eff.theta(x)).abs() < 1e-15);
                phi[(row, model.v_index(f))] = 1.0;
                phi[(row, wv)] = -eff.theta_dot(x, 1.0);
                rhs_c[row] = eff.theta_ddot(x, xd, 0.0);
                row += 1;
            }
        }
        let n = nv + 6;
        let mut kkt = DMatrix::zeros(n, n);
        kkt.view_mut((0, 0), (nv, nv)).copy_from(&m);
        kkt.view_mut((0, nv), (nv, 6)).copy_from(&phi.transpose());
        kkt.view_mut((nv, 0), (6, nv)).copy_from(&phi);
        let mut rhs = DVector::zeros(n);
        rhs.rows_mut(0, nv).copy_from(&(tau - h));
        rhs.rows_mut(nv, 6).copy_from(&rhs_c);
        let sol = kkt.lu().solve(&rhs).expect("KKT system is regular");
        let a_tree = sol.rows(0, nv).into_owned();
        // compare on the independent DOFs (the followers are then fixed by the constraint)
        let a_ind: Vec<f64> = model.reduction().reduced_v_to_tree().iter().map(|&t| a_tree[t]).collect();
        let e = rel_err(a_r.as_slice(), &a_ind, 1.0);
        // and the full tree acceleration G a_r + gamma
        let mut a_full = vec![0.0; nv];
        model.reduction().expand_a(&q_r, &v_r, a_r.as_slice(), &mut a_full);
        let e_full = rel_err(&a_full, a_tree.as_slice(), 1.0);
        worst = worst.max(e).max(e_full);
        assert!(e < 1e-9, "sample {s}: reduced accelerations differ from the KKT solve by {e:e}");
        assert!(e_full < 1e-9, "sample {s}: expanded accelerations differ from the KKT solve by {e_full:e}");
    }
    println!("worst reduced-vs-KKT error {worst:.1e}");
}

// ---------------------------------------------------------------------------------------------
// 4. Unforced robot: conservation under reduced RK4
// ---------------------------------------------------------------------------------------------

/// `dq_r/dt`: the free base block by the free joint's rate, the other reduced coordinates are
/// 1-DOF with `qdot = v` (checked in the test).
fn reduced_rate(q_r: &[f64], v_r: &[f64], out: &mut [f64]) {
    Joint::Free.configuration_rate(&q_r[0..7], &v_r[0..6], &mut out[0..7]);
    out[7..].copy_from_slice(&v_r[6..]);
}

fn invariants(model: &Model, data: &mut Data, q_r: &[f64], v_r: &[f64]) -> (Force, f64) {
    let (q, v) = expand(model, q_r, v_r);
    forward_kinematics(model, data, &q, Some(&v), None);
    (momentum(model, data), kinetic_energy(model, data))
}

/// Worst relative drifts of linear momentum, angular momentum and energy, and the range of
/// `x_c`, over `steps` RK4 steps of the reduced dynamics. `spring`: optional stiffness [N/m]
/// of a conservative drive spring `tau_xc = -k (x_c - 0.17)` on both sliders (an internal
/// force between palm and wheel, so the momenta stay conserved and the energy gains
/// `k (x_c - 0.17)^2 / 2`).
fn integrate_unforced(robot: &Robot, seed: u64, spring: Option<f64>, steps: usize) -> (f64, f64, f64, f64, f64) {
    let model = &robot.model;
    let red = model.reduction();
    let (nq, nv) = (red.nq(), red.nv());
    let mut rng = Rng::new(seed);
    let (mut q, mut v) = random_state(robot, &mut rng, 0.1);
    // start the drives mid-range, moving slowly
    for arm in &robot.arms {
        q[arm.coords[7]] = 0.17;
        v[arm.dofs[7]] = 0.01;
    }
    let vn = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut data = Data::new(model);
    let k = spring.unwrap_or(0.0);
    let potential = |q: &[f64]| robot.arms.iter().map(|a| 0.5 * k * (q[a.coords[7]] - 0.17).powi(2)).sum::<f64>();
    let (p0, t0) = invariants(model, &mut data, &q, &v);
    let e0 = t0 + potential(&q);
    let dt = 1e-3;
    let mut kq = vec![vec![0.0; nq]; 4];
    let mut kv = vec![vec![0.0; nv]; 4];
    let (mut qs, mut vs, mut tau) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
    let (mut w_lin, mut w_ang, mut w_e) = (0.0f64, 0.0f64, 0.0f64);
    let (mut xc_lo, mut xc_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let c = [0.0, 0.5, 0.5, 1.0];
    for step in 1..=steps {
        for s in 0..4 {
            for i in 0..nq {
                qs[i] = if s == 0 { q[i] } else { q[i] + c[s] * dt * kq[s - 1][i] };
            }
            for i in 0..nv {
                vs[i] = if s == 0 { v[i] } else { v[i] + c[s] * dt * kv[s - 1][i] };
            }
            reduced_rate(&qs, &vs, &mut kq[s]);
            for arm in &robot.arms {
                tau[arm.dofs[7]] = -k * (qs[arm.coords[7]] - 0.17);
            }
            let a = reduced_forward_dynamics(model, &mut data, &qs, &vs, &tau, None).expect("M_r SPD");
            kv[s].copy_from_slice(a.as_slice());
        }
        for i in 0..nq {
            q[i] += dt / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
        }
        for i in 0..nv {
            v[i] += dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
        }
        let n = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        q[3..7].iter_mut().for_each(|x| *x /= n);
        for arm in &robot.arms {
            xc_lo = xc_lo.min(q[arm.coords[7]]);
            xc_hi = xc_hi.max(q[arm.coords[7]]);
        }
        if step % 1000 == 0 {
            let (p, t) = invariants(model, &mut data, &q, &v);
            let el = (p.lin - p0.lin).norm() / p0.lin.norm();
            let ea = (p.ang - p0.ang).norm() / p0.ang.norm();
            let ee = (t + potential(&q) - e0).abs() / e0;
            w_lin = w_lin.max(el);
            w_ang = w_ang.max(ea);
            w_e = w_e.max(ee);
            let time = step as f64 * dt;
            assert!(el < 1e-9, "spring {spring:?}, t = {time}: linear momentum drifted by {el:e} (relative)");
            assert!(ea < 1e-9, "spring {spring:?}, t = {time}: angular momentum drifted by {ea:e} (relative)");
            assert!(ee < 1e-6, "spring {spring:?}, t = {time}: energy drifted by {ee:e} (relative)");
        }
    }
    println!(
        "{} s, drive spring {spring:?}: |v_r(0)| = {vn:.3}, |P0| = {:.3}, |L0| = {:.3}, E0 = {e0:.4} J; drift lin \
         {w_lin:.1e}, ang {w_ang:.1e}, energy {w_e:.1e}; x_c range [{xc_lo:.4}, {xc_hi:.4}] m",
        steps as f64 * dt,
        p0.lin.norm(),
        p0.ang.norm()
    );
    (w_lin, w_ang, w_e, xc_lo, xc_hi)
}

#[test]
fn unforced_robot_conserves_momentum_and_energy() {
    let robot = robot();
    let model = &robot.model;
    let red = model.reduction();
    // the reduced coordinates after the base are 1-DOF joints in matching order, so that
    // `reduced_rate` is the configuration rate of the reduced manifold
    assert!(matches!(model.bodies()[0].joint, Joint::Free));
    assert_eq!(&red.reduced_q_to_tree()[..7], &[0, 1, 2, 3, 4, 5, 6]);
    assert_eq!(&red.reduced_v_to_tree()[..6], &[0, 1, 2, 3, 4, 5]);
    assert_eq!(red.nq() - 7, red.nv() - 6);
    for k in 0..red.nq() - 7 {
        let body_v = model.dof_body()[red.reduced_v_to_tree()[6 + k]];
        assert_eq!(model.bodies()[body_v].joint.nq(), 1);
        assert_eq!(model.q_index(body_v), red.reduced_q_to_tree()[7 + k], "reduced q/v orders differ at {k}");
    }
    // (a) zero torques, as the paper's unforced system. The model has no joint limits and
    // nothing holds the sliders: the hand's rotation flings the wheel outwards, so x_c leaves
    // the physical range (it reaches tens of metres); the equations stay smooth (atan2), so
    // the conservation laws remain a valid check of M_r and h_r.
    integrate_unforced(&robot, 13, None, 100_000);
    // (b) the same with a conservative spring holding each slider near 0.17 m (k = 200 N/m:
    // period ~ 1 s against beta_8 ~ 6 kg, omega dt ~ 6e-3, RK4 energy error per step
    // ~ (omega dt)^6 / 72 ~ 1e-15), so the coupling is exercised inside the paper's range
    // [0.05, 0.3464] (k = 10 N/m still let x_c swing to [-0.22, 0.59] m)
    let (.., lo, hi) = integrate_unforced(&robot, 13, Some(200.0), 100_000);
    assert!(lo > 0.05 && hi < XC_CLOSED, "x_c in [{lo}, {hi}] left the effector's range");
}

// ---------------------------------------------------------------------------------------------
// 5. URDF export
// ---------------------------------------------------------------------------------------------

fn sorted_couplings(model: &Model) -> Vec<Coupling> {
    let mut c = model.reduction().couplings().to_vec();
    c.sort_by(|a, b| a.follower.cmp(&b.follower));
    c
}

#[test]
fn urdf_export_round_trip() {
    let robot = robot();
    let original = &robot.model;
    let text = to_urdf(original).expect("robot exports");
    let parsed = parse_urdf(&text, RootJoint::Free).unwrap_or_else(|e| panic!("re-parse fails: {e}"));
    assert_eq!(sorted_couplings(&parsed), sorted_couplings(original), "couplings survive the round trip");
    let names =
        |m: &Model| m.bodies().iter().map(|b| (b.name.clone(), b.joint_name.clone(), b.parent)).collect::<Vec<_>>();
    assert_eq!(names(&parsed), names(original), "same bodies in the same order");
    assert_eq!(parsed.reduction().reduced_v_to_tree(), original.reduction().reduced_v_to_tree());
    assert_eq!((parsed.nq(), parsed.nv()), (original.nq(), original.nv()));
    assert!((parsed.total_mass() - original.total_mass()).abs() < 1e-9);
    let (mut d0, mut d1) = (Data::new(original), Data::new(&parsed));
    let mut rng = Rng::new(14);
    let mut worst = 0.0f64;
    for _ in 0..5 {
        let (q_r, v_r) = random_state(&robot, &mut rng, 0.2);
        reduced_dynamics(original, &mut d0, &q_r, &v_r, None);
        reduced_dynamics(&parsed, &mut d1, &q_r, &v_r, None);
        // 1e-12 relative: placements re-derived from rpy and inertias from the CoM form
        let e = (&d0.mass_matrix_r - &d1.mass_matrix_r).amax() / d0.mass_matrix_r.amax();
        worst = worst.max(e);
        assert!(e < 1e-12, "M_r changed by {e:e} in the URDF round trip");
        let e = rel_err(d1.bias_r.as_slice(), d0.bias_r.as_slice(), 1.0);
        assert!(e < 1e-12, "h_r changed by {e:e} in the URDF round trip");
    }
    println!("URDF round trip: worst M_r change {worst:.1e}");
}

// ---------------------------------------------------------------------------------------------
// 6. Parameter checks
// ---------------------------------------------------------------------------------------------

fn expect_field<T: std::fmt::Debug>(r: Result<T, Error>, field: &str) {
    match r {
        Err(e @ Error::InvalidParameter { .. }) => {
            let Error::InvalidParameter { field: f, .. } = &e else { unreachable!() };
            assert_eq!(f, field, "wrong field in `{e}`");
            assert!(e.to_string().contains(field), "`{e}` does not name {field}");
        }
        other => panic!("expected InvalidParameter naming {field}, got {other:?}"),
    }
}

#[test]
fn bad_robot_parameters_name_the_field() {
    let with = |f: &dyn Fn(&mut RobotParams)| {
        let mut p = RobotParams::default();
        f(&mut p);
        p.build()
    };
    expect_field(with(&|p| p.base.mass = -1.0), "robot.base.mass");
    expect_field(with(&|p| p.arm.link_lengths[2] = 0.0), "robot.arm.link_lengths[2]");
    expect_field(with(&|p| p.hand.tip_radius = 0.5), "robot.hand.tip_radius");
    expect_field(with(&|p| p.hand.tip_radius = 0.7), "robot.hand.tip_radius");
    expect_field(with(&|p| p.hand.xc_max = 0.05), "robot.hand.xc_max");
    expect_field(with(&|p| p.hand.xc_max = 0.01), "robot.hand.xc_max");
    // triangle inequality violated: 0.01 + 0.01 < 1
    expect_field(with(&|p| p.hand.palm_inertia = [1.0, 0.01, 0.01]), "robot.hand.palm_inertia");
    expect_field(with(&|p| p.base.inertia = Some([1.0, 1.0, 5.0])), "robot.base.inertia");
    // table3 with x_c outside [0.05, 0.3464]
    let robot = robot();
    let q0 = TABLE3_Q0_DEG.map(f64::to_radians);
    expect_field(table3(&robot, q0, 0.4, 0.2), "xc0");
    expect_field(table3(&robot, q0, 0.04, 0.2), "xc0");
    expect_field(table3(&robot, q0, f64::NAN, 0.2), "xc0");
}

#[test]
fn bad_target_parameters_name_the_field() {
    let with = |f: &dyn Fn(&mut TargetParams)| {
        let mut p = TargetParams::default();
        f(&mut p);
        p.build()
    };
    assert!(TargetParams::default().build().is_ok());
    expect_field(with(&|p| p.mass = -500.0), "target.mass");
    expect_field(with(&|p| p.size[1] = 0.0), "target.size[1]");
    expect_field(with(&|p| p.omega_deg[2] = f64::NAN), "target.omega_deg[2]");
    let panel = Panel { mass: -1.0, size: [1.0, 0.02, 2.0], center: [0.0, 0.0, 1.5] };
    expect_field(with(&|p| p.panels = vec![panel.clone()]), "target.panels[0].mass");
    // principal moments violating the triangle inequality
    expect_field(with(&|p| p.inertia = Some([10.0, 10.0, 100.0])), "target.inertia");
    expect_field(with(&|p| p.inertia = Some([-1.0, 100.0, 100.0])), "target.inertia");
}
