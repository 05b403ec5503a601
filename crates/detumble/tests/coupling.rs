//! Coupled coordinates (`ModelBuilder::couple`, `Reduction`, `reduced_dynamics`,
//! `reduced_forward_dynamics`) against independent constructions.
//!
//! The test model is the paper's effector on a free-floating base: an arm (shoulder, elbow,
//! spherical wrist) ending in a prismatic drive slider whose body carries three revolute
//! finger hinges, each coupled to the slider by `theta = atan(R0 / x_c)` (`CouplingFn::Atan`,
//! R0 = 0.2 m), plus a second arm whose elbow follows its shoulder linearly. A "cross"
//! variant adds a linear coupling across branches (driver not an ancestor of its follower),
//! which switches the reduced factorization from the tree-sparse to the dense path.
//!
//! Checks and tolerances:
//! * (a) `g_matrix` against central finite differences (FD) of `expand_q` along the reduced
//!   manifold (`eps = 1e-6`; truncation `eps^2 |g'''| ~ 1e-12 * 1e2`, round-off
//!   `1e-16 / eps = 1e-10`: tolerance 1e-7); `expand_a` against the FD of `expand_v` (same
//!   1e-7); `expand_v`, `reduce_force` and `reduce_matrix` against `G v`, `G^T tau`,
//!   `G^T M G` formed densely (1e-12: a handful of round-offs);
//! * (b) `reduced_forward_dynamics` against a constrained full-tree solve: tree `M` and `h`
//!   from `crba`/`rnea`, constraints `phi = q_f - g(q_d) = 0` enforced at acceleration level
//!   `Phi a = -Phidot v`, the KKT system `[[M, Phi^T], [Phi, 0]]` solved by LU. Both are exact
//!   methods; they differ by round-off amplified by the condition number of the KKT matrix
//!   (~1e4 here), so 1e-10 relative (max-norm, floor 1);
//! * (c) Lagrange in reduced coordinates, on the fixed-base Euclidean variant (1-DOF joints
//!   only, so `v_r = qdot_r` and the plain Euler-Lagrange equations hold): with
//!   `T(q_r, v_r)` = tree kinetic energy of the expanded state, `h_r = Mdot_r v_r - dT/dq_r +
//!   dV/dq_r` (FD, `eps = 1e-6`; quantities ~1e2, so round-off ~1e-8 absolute, ~1e-9
//!   relative: tolerance 1e-7), with and without gravity;
//! * (d) world-frame external forces enter the reduced equations as `G^T J^T f`
//!   (`point_jacobian` and `body_jacobian` times `G`; exact identity, 1e-12 relative);
//! * (e) malformed couplings are rejected with `Error::InvalidCoupling` naming the joint;
//! * (f) the URDF round trip `to_urdf` -> `parse_urdf` keeps every coupling (Atan through
//!   `<detumble_coupling>`, Linear through `<mimic>`) and gives the same `M_r` and `h_r` to
//!   1e-12 relative (the only changes are the round-off of re-deriving placements from
//!   roll-pitch-yaw and inertias from their centre-of-mass form).

mod common;

use common::rel_err;
use detumble::configuration::{difference, integrate};
use detumble::dynamics::{
    body_jacobian, center_of_mass, crba, forward_kinematics, kinetic_energy, point_jacobian, reduced_dynamics,
    reduced_forward_dynamics, rnea, Data, Frame,
};
use detumble::math::so3::axis_angle;
use detumble::math::{Force, Mat3, SpatialInertia, Transform, Vec3};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::model::urdf::{parse_urdf, to_urdf, RootJoint};
use detumble::model::{Coupling, CouplingFn, Joint};
use detumble::{Error, Model, ModelBuilder};
use nalgebra::{DMatrix, DVector};

const FD_EPS: f64 = 1e-6;
const FD_TOL: f64 = 1e-7;
const EXACT_TOL: f64 = 1e-12;
const KKT_TOL: f64 = 1e-10;
const R0: f64 = 0.2;

fn box_inertia(mass: f64, com: Vec3, dims: [f64; 3]) -> SpatialInertia {
    let [a, b, c] = dims;
    let k = mass / 12.0;
    SpatialInertia::from_com(
        mass,
        com,
        Mat3::from_diagonal(&Vec3::new(k * (b * b + c * c), k * (a * a + c * c), k * (a * a + b * b))),
    )
}

struct Variant {
    base: Joint,
    /// wrist joint type (spherical, or revolute for the Euclidean variant)
    wrist: Joint,
    /// add a coupling across branches
    cross: bool,
}

/// The effector model described in the module doc; returns the builder (couplings declared)
/// so that error cases can add to it.
fn effector_builder(var: &Variant) -> ModelBuilder {
    let mut b =
        ModelBuilder::new(format!("effector_{}_{}", var.base.type_name(), if var.cross { "cross" } else { "tree" }));
    let base = b.add_body(
        "base",
        None,
        "root_joint",
        var.base,
        Transform::IDENTITY,
        box_inertia(60.0, Vec3::new(0.05, -0.02, 0.01), [1.0, 0.8, 0.6]),
    );
    let rz = |a: f64| axis_angle(&Vec3::z(), a);
    let link = |m: f64, l: f64| box_inertia(m, Vec3::new(l / 2.0, 0.0, 0.0), [l, 0.08, 0.08]);
    let sh = b.add_body(
        "link1",
        Some(base),
        "shoulder",
        Joint::Revolute { axis: Vec3::z() },
        Transform::new(rz(0.3), Vec3::new(0.5, 0.3, 0.0)),
        link(3.0, 0.8),
    );
    let el = b.add_body(
        "link2",
        Some(sh),
        "elbow",
        Joint::Revolute { axis: Vec3::y() },
        Transform::from_translation(Vec3::new(0.8, 0.0, 0.0)),
        link(2.5, 0.7),
    );
    let wr = b.add_body(
        "wrist_link",
        Some(el),
        "wrist",
        var.wrist,
        Transform::from_translation(Vec3::new(0.7, 0.0, 0.0)),
        box_inertia(0.4, Vec3::new(0.03, 0.0, 0.0), [0.06, 0.06, 0.06]),
    );
    let wheel = b.add_body(
        "wheel",
        Some(wr),
        "slide",
        Joint::Prismatic { axis: Vec3::x() },
        Transform::from_translation(Vec3::new(0.06, 0.0, 0.0)),
        box_inertia(0.8, Vec3::zeros(), [0.05, 0.2, 0.2]),
    );
    let fingers = [
        ("f0", Vec3::new(0.05, 0.15, 0.0), Vec3::new(0.0, 0.0, 1.0)),
        ("f1", Vec3::new(0.05, -0.075, 0.129_903_810_6), Vec3::new(0.0, -0.866_025_403_8, -0.5)),
        ("f2", Vec3::new(0.05, -0.075, -0.129_903_810_6), Vec3::new(0.0, 0.866_025_403_8, -0.5)),
    ];
    for (k, (name, at, axis)) in fingers.iter().enumerate() {
        b.add_body(
            format!("finger{k}"),
            Some(wheel),
            *name,
            Joint::Revolute { axis: axis.normalize() },
            Transform::from_translation(*at),
            link(0.5, 0.3),
        );
    }
    let sh2 = b.add_body(
        "link1b",
        Some(base),
        "shoulder_b",
        Joint::Revolute { axis: Vec3::z() },
        Transform::new(rz(-0.4), Vec3::new(0.5, -0.3, 0.0)),
        link(3.0, 0.8),
    );
    b.add_body(
        "link2b",
        Some(sh2),
        "elbow_b",
        Joint::Revolute { axis: Vec3::y() },
        Transform::from_translation(Vec3::new(0.8, 0.0, 0.0)),
        link(2.5, 0.7),
    );
    b.add_body(
        "link3b",
        Some(sh2),
        "aux_b",
        Joint::Revolute { axis: Vec3::x() },
        Transform::from_translation(Vec3::new(0.3, 0.0, 0.1)),
        link(0.7, 0.3),
    );
    b.couple("f0", "slide", CouplingFn::Atan { r0: R0, multiplier: 1.0, offset: 0.0 });
    b.couple("f1", "slide", CouplingFn::Atan { r0: R0, multiplier: 1.0, offset: 0.0 });
    b.couple("f2", "slide", CouplingFn::Atan { r0: R0, multiplier: 0.8, offset: -0.1 });
    b.couple("elbow_b", "shoulder_b", CouplingFn::Linear { multiplier: -0.5, offset: 0.3 });
    if var.cross {
        b.couple("aux_b", "elbow", CouplingFn::Linear { multiplier: 0.7, offset: -0.2 });
    }
    b
}

fn effector(var: &Variant) -> Model {
    effector_builder(var).build().expect("the effector model is valid")
}

fn floating_variants() -> Vec<Model> {
    [false, true]
        .iter()
        .map(|&cross| effector(&Variant { base: Joint::Free, wrist: Joint::Spherical, cross }))
        .collect()
}

/// Random reduced state with the slider extended by 5 to 30 cm (the effector's range).
fn reduced_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let red = model.reduction();
    let q_tree = random_configuration(model, rng);
    let mut q_r = vec![0.0; red.nq()];
    red.reduce_q(&q_tree, &mut q_r);
    let slide_q = model.q_index(model.joint_index("slide").unwrap());
    let r = red.reduced_q_to_tree().iter().position(|&t| t == slide_q).expect("the slider is a reduced coordinate");
    q_r[r] = rng.range(0.05, 0.3);
    (q_r, random_vector(red.nv(), 1.0, rng))
}

fn expand(model: &Model, q_r: &[f64], v_r: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let red = model.reduction();
    let (mut q, mut v) = (vec![0.0; model.nq()], vec![0.0; model.nv()]);
    red.expand_q(q_r, &mut q);
    red.expand_v(q_r, v_r, &mut v);
    (q, v)
}

/// Moves along the reduced manifold: expand, integrate the tree, drop the followers (their
/// coordinates, the only place where `G` would enter, are discarded).
fn reduced_integrate(model: &Model, q_r: &[f64], v_r: &[f64], t: f64) -> Vec<f64> {
    let (q, v) = expand(model, q_r, v_r);
    let mut qt = vec![0.0; model.nq()];
    integrate(model, &q, &v, t, &mut qt);
    let mut out = vec![0.0; q_r.len()];
    model.reduction().reduce_q(&qt, &mut out);
    out
}

#[test]
fn model_has_the_expected_reduction() {
    for model in floating_variants() {
        let red = model.reduction();
        let followers = if model.name().contains("cross") { 5 } else { 4 };
        assert_eq!(red.couplings().len(), followers);
        assert_eq!(red.nv(), model.nv() - followers);
        assert_eq!(red.nq(), model.nq() - followers);
        assert!(!red.is_identity());
        // tree-sparse pattern when every driver is an ancestor, a chain (dense) otherwise
        let chain = red.dof_parent().iter().enumerate().all(|(k, p)| *p == k.checked_sub(1));
        assert_eq!(chain, model.name().contains("cross"), "{}", model.name());
    }
}

#[test]
fn g_matrix_and_expansions_match_finite_differences() {
    let mut worst = [0.0f64; 2];
    for model in floating_variants() {
        let red = model.reduction();
        let (nv, nvr) = (model.nv(), red.nv());
        let mut rng = Rng::new(1);
        for _ in 0..5 {
            let (q_r, v_r) = reduced_state(&model, &mut rng);
            let g = red.g_matrix(&q_r);
            assert_eq!((g.nrows(), g.ncols()), (nv, nvr));
            // (a) columns of G from FD of expand_q along e_k
            let mut fd = DMatrix::zeros(nv, nvr);
            for k in 0..nvr {
                let mut ek = vec![0.0; nvr];
                ek[k] = 1.0;
                let (mut qp, mut qm) = (vec![0.0; model.nq()], vec![0.0; model.nq()]);
                red.expand_q(&reduced_integrate(&model, &q_r, &ek, FD_EPS), &mut qp);
                red.expand_q(&reduced_integrate(&model, &q_r, &ek, -FD_EPS), &mut qm);
                let mut d = vec![0.0; nv];
                difference(&model, &qm, &qp, &mut d);
                fd.column_mut(k).copy_from_slice(&d.iter().map(|x| x / (2.0 * FD_EPS)).collect::<Vec<_>>());
            }
            let e = (&g - &fd).amax() / fd.amax().max(1.0);
            worst[0] = worst[0].max(e);
            assert!(e < FD_TOL, "{}: G differs from FD of expand_q by {e:e}", model.name());
            // expand_v = G v_r, reduce_force = G^T tau, reduce_matrix = G^T M G
            let (q, v) = expand(&model, &q_r, &v_r);
            let gv = &g * DVector::from_column_slice(&v_r);
            assert!(rel_err(&v, gv.as_slice(), 1.0) < EXACT_TOL, "{}: expand_v != G v", model.name());
            let tau = random_vector(nv, 1.0, &mut rng);
            let mut tau_r = vec![0.0; nvr];
            red.reduce_force(&q_r, &tau, &mut tau_r);
            let gt_tau = g.transpose() * DVector::from_column_slice(&tau);
            assert!(rel_err(&tau_r, gt_tau.as_slice(), 1.0) < EXACT_TOL, "{}: reduce_force != G^T tau", model.name());
            let mut data = Data::new(&model);
            let m = crba(&model, &mut data, &q).clone();
            let mut m_r = DMatrix::zeros(nvr, nvr);
            red.reduce_matrix(&q_r, &m, &mut m_r);
            let dense = g.transpose() * &m * &g;
            let e = (&m_r - &dense).amax() / dense.amax();
            assert!(e < EXACT_TOL, "{}: reduce_matrix != G^T M G ({e:e})", model.name());
            // expand_a = G a_r + Gdot v_r: FD of expand_v along (q_r(t), v_r + a_r t)
            let a_r = random_vector(nvr, 1.0, &mut rng);
            let mut a_tree = vec![0.0; nv];
            red.expand_a(&q_r, &v_r, &a_r, &mut a_tree);
            let v_at = |t: f64| {
                let vt: Vec<f64> = v_r.iter().zip(&a_r).map(|(v, a)| v + a * t).collect();
                expand(&model, &reduced_integrate(&model, &q_r, &v_r, t), &vt).1
            };
            let (vp, vm) = (v_at(FD_EPS), v_at(-FD_EPS));
            let fd_a: Vec<f64> = vp.iter().zip(&vm).map(|(p, m)| (p - m) / (2.0 * FD_EPS)).collect();
            let e = rel_err(&a_tree, &fd_a, 1.0);
            worst[1] = worst[1].max(e);
            assert!(e < FD_TOL, "{}: expand_a differs from FD of expand_v by {e:e}", model.name());
        }
    }
    println!("worst FD error: G {:.1e}, expand_a {:.1e}", worst[0], worst[1]);
}

/// External forces for the tests: a point force on a finger, a wrench on the far arm.
fn external_forces(model: &Model, q_tree: &[f64]) -> Vec<Force> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q_tree, None, None);
    let mut f = vec![Force::ZERO; model.nb()];
    let finger = model.body_index("finger1").unwrap();
    let tip = data.world_from_body[finger].act_point(&Vec3::new(0.3, 0.0, 0.0));
    f[finger] = Force::from_point_force(&tip, &Vec3::new(2.0, -1.0, 3.0));
    let arm = model.body_index("link2b").unwrap();
    f[arm] = Force::new(Vec3::new(0.2, 0.5, -0.3), Vec3::new(-1.0, 0.5, 0.25));
    f
}

/// Constraint Jacobian `Phi` (one row per follower: `+1` at the follower, `-g'` at the driver)
/// and `Phi a = -Phidot v = g'' xdot^2`, from the coupling declarations alone.
fn constraints(model: &Model, q: &[f64], v: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let cs: &[Coupling] = model.reduction().couplings();
    let mut phi = DMatrix::zeros(cs.len(), model.nv());
    let mut rhs = DVector::zeros(cs.len());
    for (r, c) in cs.iter().enumerate() {
        let (f, d) = (model.joint_index(&c.follower).unwrap(), model.joint_index(&c.driver).unwrap());
        let (x, xd) = (q[model.q_index(d)], v[model.v_index(d)]);
        let h = 1e-4;
        // g' and g'' of the declared function by its closed form, cross-checked against eval
        let (g0, g1, g2) = match c.function {
            CouplingFn::Linear { multiplier, offset } => (multiplier * x + offset, multiplier, 0.0),
            CouplingFn::Atan { r0, multiplier, offset } => {
                let d2 = x * x + r0 * r0;
                (multiplier * (r0 / x).atan() + offset, -multiplier * r0 / d2, 2.0 * multiplier * r0 * x / (d2 * d2))
            }
        };
        let (e0, e1, e2) = c.function.eval(x);
        assert!((g0 - e0).abs() < 1e-14 && (g1 - e1).abs() < 1e-14 && (g2 - e2).abs() < 1e-13, "{}: eval", c.follower);
        let fd1 = (c.function.eval(x + h).0 - c.function.eval(x - h).0) / (2.0 * h);
        assert!((fd1 - g1).abs() < 1e-6, "{}: g' against FD", c.follower);
        // the tree state satisfies the constraint
        assert!((q[model.q_index(f)] - g0).abs() < 1e-14);
        phi[(r, model.v_index(f))] = 1.0;
        phi[(r, model.v_index(d))] = -g1;
        rhs[r] = g2 * xd * xd;
    }
    (phi, rhs)
}

#[test]
fn reduced_forward_dynamics_matches_constrained_tree() {
    let mut worst = 0.0f64;
    for model in floating_variants() {
        let red = model.reduction();
        let (nv, nvr) = (model.nv(), red.nv());
        let mut data = Data::new(&model);
        let mut rng = Rng::new(2);
        for s in 0..10 {
            let (q_r, v_r) = reduced_state(&model, &mut rng);
            let (q, v) = expand(&model, &q_r, &v_r);
            let tau = random_vector(nv, 5.0, &mut rng); // including follower torques
            let fext = external_forces(&model, &q);
            let fe = (s % 2 == 1).then_some(fext.as_slice());
            // reduced
            let mut tau_r = vec![0.0; nvr];
            red.reduce_force(&q_r, &tau, &mut tau_r);
            let a_r = reduced_forward_dynamics(&model, &mut data, &q_r, &v_r, &tau_r, fe).unwrap().clone();
            let mut a_red = vec![0.0; nv];
            red.expand_a(&q_r, &v_r, a_r.as_slice(), &mut a_red);
            // constrained tree (KKT)
            let m = crba(&model, &mut data, &q).clone();
            let h = rnea(&model, &mut data, &q, &v, &vec![0.0; nv], fe).clone();
            let (phi, gamma) = constraints(&model, &q, &v);
            let nc = phi.nrows();
            let mut kkt = DMatrix::zeros(nv + nc, nv + nc);
            kkt.view_mut((0, 0), (nv, nv)).copy_from(&m);
            kkt.view_mut((0, nv), (nv, nc)).copy_from(&phi.transpose());
            kkt.view_mut((nv, 0), (nc, nv)).copy_from(&phi);
            let mut rhs = DVector::zeros(nv + nc);
            rhs.rows_mut(0, nv).copy_from(&(DVector::from_column_slice(&tau) - h));
            rhs.rows_mut(nv, nc).copy_from(&gamma);
            let sol = kkt.lu().solve(&rhs).expect("KKT system is regular");
            let a_kkt = sol.rows(0, nv);
            let e = rel_err(&a_red, a_kkt.as_slice(), 1.0);
            worst = worst.max(e);
            assert!(
                e < KKT_TOL,
                "{} sample {s}: reduced accelerations differ from the KKT solve by {e:e}",
                model.name()
            );
        }
    }
    println!("worst reduced-vs-KKT error {worst:.1e}");
}

#[test]
fn reduced_bias_satisfies_lagrange_equations() {
    let mut worst = 0.0f64;
    for cross in [false, true] {
        let base = effector(&Variant { base: Joint::Fixed, wrist: Joint::Revolute { axis: Vec3::x() }, cross });
        for g in [Vec3::zeros(), Vec3::new(0.5, -2.0, -9.81)] {
            let model = base.to_builder().gravity(g).build().unwrap();
            let red = model.reduction();
            let nvr = red.nv();
            assert_eq!(red.nq(), nvr, "Euclidean reduced coordinates");
            let mut data = Data::new(&model);
            let mut rng = Rng::new(3);
            let mass = model.total_mass();
            for s in 0..5 {
                let (q_r, v_r) = reduced_state(&model, &mut rng);
                reduced_dynamics(&model, &mut data, &q_r, &v_r, None);
                let (m_r, h_r) = (data.mass_matrix_r.clone(), data.bias_r.clone());
                // T = v_r^T M_r v_r / 2 exactly
                let lagrangian = |data: &mut Data, q_r: &[f64]| {
                    let (q, v) = expand(&model, q_r, &v_r);
                    forward_kinematics(&model, data, &q, Some(&v), None);
                    kinetic_energy(&model, data) + mass * g.dot(&center_of_mass(&model, data))
                };
                let (q, v) = expand(&model, &q_r, &v_r);
                forward_kinematics(&model, &mut data, &q, Some(&v), None);
                let t = kinetic_energy(&model, &data);
                let vv = DVector::from_column_slice(&v_r);
                assert!(
                    (t - 0.5 * vv.dot(&(&m_r * &vv))).abs() < EXACT_TOL * t,
                    "{}: T != v^T M_r v / 2",
                    model.name()
                );
                // Mdot_r v_r along q_r + v_r t
                let shifted = |t: f64| -> Vec<f64> { q_r.iter().zip(&v_r).map(|(q, v)| q + v * t).collect() };
                reduced_dynamics(&model, &mut data, &shifted(FD_EPS), &v_r, None);
                let mp = data.mass_matrix_r.clone();
                reduced_dynamics(&model, &mut data, &shifted(-FD_EPS), &v_r, None);
                let mdot_v = (mp - &data.mass_matrix_r) / (2.0 * FD_EPS) * &vv;
                let mut expected = vec![0.0; nvr];
                for k in 0..nvr {
                    let mut at = |dx: f64| {
                        let mut qk = q_r.clone();
                        qk[k] += dx;
                        lagrangian(&mut data, &qk)
                    };
                    let dl = (at(FD_EPS) - at(-FD_EPS)) / (2.0 * FD_EPS);
                    expected[k] = mdot_v[k] - dl;
                }
                let e = rel_err(h_r.as_slice(), &expected, 1.0);
                worst = worst.max(e);
                assert!(e < FD_TOL, "{} (g = {g:?}) sample {s}: h_r != Mdot_r v_r - dL/dq_r ({e:e})", model.name());
            }
        }
    }
    println!("worst reduced Lagrange error {worst:.1e}");
}

#[test]
fn external_forces_map_through_g_transpose() {
    let mut worst = 0.0f64;
    for model in floating_variants() {
        let red = model.reduction();
        let (nv, nvr) = (model.nv(), red.nv());
        let mut data = Data::new(&model);
        let mut rng = Rng::new(4);
        for _ in 0..5 {
            let (q_r, v_r) = reduced_state(&model, &mut rng);
            let (q, _) = expand(&model, &q_r, &v_r);
            let fext = external_forces(&model, &q);
            reduced_dynamics(&model, &mut data, &q_r, &v_r, None);
            let h0 = data.bias_r.clone();
            reduced_dynamics(&model, &mut data, &q_r, &v_r, Some(&fext));
            let h1 = data.bias_r.clone();
            // generalized force of the external forces: J_p^T F (finger tip) + J^T w (arm)
            forward_kinematics(&model, &mut data, &q, None, None);
            let finger = model.body_index("finger1").unwrap();
            let mut jp = DMatrix::zeros(3, nv);
            point_jacobian(&model, &data, finger, &Vec3::new(0.3, 0.0, 0.0), &mut jp);
            let mut tau_ext = jp.transpose() * fext[finger].lin;
            let arm = model.body_index("link2b").unwrap();
            let mut j = DMatrix::zeros(6, nv);
            body_jacobian(&model, &data, arm, Frame::World, &mut j);
            tau_ext += j.transpose() * fext[arm].to_vector();
            let expected = red.g_matrix(&q_r).transpose() * tau_ext;
            let got = &h0 - &h1;
            let e = rel_err(got.as_slice(), expected.as_slice(), 1.0);
            worst = worst.max(e);
            assert!(e < EXACT_TOL, "{}: f_ext does not enter as G^T J^T f ({e:e})", model.name());
            assert_eq!(got.len(), nvr);
        }
    }
    println!("worst G^T J^T f error {worst:.1e}");
}

fn coupling_error(b: ModelBuilder) -> (String, String) {
    match b.build() {
        Err(e @ Error::InvalidCoupling { .. }) => {
            let Error::InvalidCoupling { joint, .. } = &e else { unreachable!() };
            (joint.clone(), e.to_string())
        }
        Err(e) => panic!("expected InvalidCoupling, got {e:?}"),
        Ok(_) => panic!("expected InvalidCoupling, the model was built"),
    }
}

#[test]
fn malformed_couplings_are_rejected_naming_the_joint() {
    let var = Variant { base: Joint::Free, wrist: Joint::Spherical, cross: false };
    let atan = CouplingFn::Atan { r0: R0, multiplier: 1.0, offset: 0.0 };
    // (what, declaration to add, joint the error must name, substring of the reason)
    type Case = (&'static str, Box<dyn Fn(&mut ModelBuilder)>, &'static str, &'static str);
    let cases: Vec<Case> = vec![
        ("spherical follower", Box::new(move |b| b.couple("wrist", "slide", atan)), "wrist", "1-DOF"),
        ("free-joint follower", Box::new(move |b| b.couple("root_joint", "slide", atan)), "root_joint", "1-DOF"),
        (
            "spherical driver",
            Box::new(move |b| b.couple("aux_b", "wrist", atan)),
            "aux_b",
            "driver joint 'wrist' must be a 1-DOF",
        ),
        (
            "missing driver",
            Box::new(move |b| b.couple("aux_b", "nope", atan)),
            "aux_b",
            "driver joint 'nope' does not exist",
        ),
        ("missing follower", Box::new(move |b| b.couple("ghost", "slide", atan)), "ghost", "no such joint"),
        ("follower twice", Box::new(move |b| b.couple("f0", "elbow", atan)), "f0", "follower twice"),
        ("follower drives", Box::new(move |b| b.couple("aux_b", "f1", atan)), "f1", "cannot also drive"),
        ("self drive", Box::new(move |b| b.couple("aux_b", "aux_b", atan)), "aux_b", "cannot drive itself"),
        (
            "zero r0",
            Box::new(|b| b.couple("aux_b", "slide", CouplingFn::Atan { r0: 0.0, multiplier: 1.0, offset: 0.0 })),
            "aux_b",
            "r0 must be positive",
        ),
        (
            "negative r0",
            Box::new(|b| b.couple("aux_b", "slide", CouplingFn::Atan { r0: -0.2, multiplier: 1.0, offset: 0.0 })),
            "aux_b",
            "r0 must be positive",
        ),
        (
            "NaN r0",
            Box::new(|b| b.couple("aux_b", "slide", CouplingFn::Atan { r0: f64::NAN, multiplier: 1.0, offset: 0.0 })),
            "aux_b",
            "r0 must be positive",
        ),
        (
            "infinite multiplier",
            Box::new(|b| b.couple("aux_b", "slide", CouplingFn::Linear { multiplier: f64::INFINITY, offset: 0.0 })),
            "aux_b",
            "finite",
        ),
    ];
    for (what, add, joint, reason) in cases {
        let mut b = effector_builder(&var);
        add(&mut b);
        let (j, msg) = coupling_error(b);
        assert_eq!(j, joint, "{what}: error names joint '{j}'");
        assert!(msg.contains(&format!("'{joint}'")) && msg.contains(reason), "{what}: message {msg:?}");
    }
    // the unmodified builder is fine (the errors above come from the added declaration)
    assert!(effector_builder(&var).build().is_ok());
}

#[test]
fn urdf_coupling_declarations_are_checked() {
    let model = effector(&Variant { base: Joint::Free, wrist: Joint::Spherical, cross: false });
    let text = to_urdf(&model).unwrap();
    let with = |extra: &str| text.replace("</robot>", &format!("{extra}\n</robot>"));
    // atan without r0
    let e =
        parse_urdf(&with(r#"<detumble_coupling follower="aux_b" driver="slide" function="atan"/>"#), RootJoint::Free)
            .unwrap_err();
    assert!(matches!(e, Error::Urdf { .. }) && e.to_string().contains("r0"), "{e}");
    // unknown function
    let e =
        parse_urdf(&with(r#"<detumble_coupling follower="aux_b" driver="slide" function="cubic"/>"#), RootJoint::Free)
            .unwrap_err();
    assert!(matches!(e, Error::Urdf { .. }) && e.to_string().contains("cubic"), "{e}");
    // missing follower attribute
    let e = parse_urdf(&with(r#"<detumble_coupling driver="slide"/>"#), RootJoint::Free).unwrap_err();
    assert!(matches!(e, Error::Urdf { .. }) && e.to_string().contains("follower"), "{e}");
    // r0 <= 0 and a missing driver reach the coupling checks
    let e = parse_urdf(
        &with(r#"<detumble_coupling follower="aux_b" driver="slide" function="atan" r0="-1"/>"#),
        RootJoint::Free,
    )
    .unwrap_err();
    assert!(matches!(&e, Error::InvalidCoupling { joint, .. } if joint == "aux_b"), "{e}");
    let e = parse_urdf(&with(r#"<detumble_coupling follower="aux_b" driver="nope"/>"#), RootJoint::Free).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidCoupling { joint, .. } if joint == "aux_b") && e.to_string().contains("nope"),
        "{e}"
    );
    // a <mimic> naming a missing joint
    let bad = text.replacen(r#"<mimic joint="shoulder_b""#, r#"<mimic joint="no_such_joint""#, 1);
    assert_ne!(bad, text);
    let e = parse_urdf(&bad, RootJoint::Free).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidCoupling { joint, .. } if joint == "elbow_b")
            && e.to_string().contains("no_such_joint"),
        "{e}"
    );
}

fn sorted_couplings(model: &Model) -> Vec<Coupling> {
    let mut c = model.reduction().couplings().to_vec();
    c.sort_by(|a, b| a.follower.cmp(&b.follower));
    c
}

#[test]
fn urdf_round_trip_preserves_couplings_and_dynamics() {
    for original in floating_variants() {
        let text = to_urdf(&original).unwrap();
        assert_eq!(text.matches("<detumble_coupling").count(), 3, "Atan couplings as <detumble_coupling>");
        let mimics = if original.name().contains("cross") { 2 } else { 1 };
        assert_eq!(text.matches("<mimic").count(), mimics, "Linear couplings as <mimic>");
        let parsed = parse_urdf(&text, RootJoint::Free).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(sorted_couplings(&parsed), sorted_couplings(&original), "{}", original.name());
        let names =
            |m: &Model| m.bodies().iter().map(|b| (b.name.clone(), b.joint_name.clone(), b.parent)).collect::<Vec<_>>();
        assert_eq!(names(&parsed), names(&original));
        assert_eq!(parsed.reduction().reduced_v_to_tree(), original.reduction().reduced_v_to_tree());
        let (mut d0, mut d1) = (Data::new(&original), Data::new(&parsed));
        let mut rng = Rng::new(5);
        for _ in 0..5 {
            let (q_r, v_r) = reduced_state(&original, &mut rng);
            reduced_dynamics(&original, &mut d0, &q_r, &v_r, None);
            reduced_dynamics(&parsed, &mut d1, &q_r, &v_r, None);
            let e = (&d0.mass_matrix_r - &d1.mass_matrix_r).amax() / d0.mass_matrix_r.amax();
            assert!(e < EXACT_TOL, "{}: M_r changed by {e:e} in the URDF round trip", original.name());
            let e = rel_err(d1.bias_r.as_slice(), d0.bias_r.as_slice(), 1.0);
            assert!(e < EXACT_TOL, "{}: h_r changed by {e:e} in the URDF round trip", original.name());
        }
        // and once more: the exported text is a fixed point
        assert_eq!(to_urdf(&parsed).unwrap().lines().count(), text.lines().count());
    }
}
