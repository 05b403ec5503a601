//! Analytic derivatives against central finite differences (FD) along the configuration
//! manifold, and the Lie-group maps `integrate`/`difference` against each other.
//!
//! Every FD here moves along `q(t) = integrate(q, v, t)` (the joints' exponential maps), so
//! it checks the velocity convention of each joint type (free: body twist; spherical: child-
//! frame angular velocity) as well as the kinematics/dynamics routine itself:
//!
//! * (a) `body_jacobian` (World and Local) and `point_jacobian`, column by column, against the
//!   FD of body poses along `v = e_k`;
//! * (b) `forward_kinematics` twists against `J v`, and its spatial accelerations (with `a`)
//!   against the FD of the body twists along `(q(t), v + a t)`, i.e. against `Jdot v + J a`;
//! * (c) `difference(q, integrate(q, v)) = v` and `integrate(q0, difference(q0, q1)) = q1`;
//! * (d) energy and Lagrange: `dT/dt = v . tau + sum_i <V_i, f_i>` along an ABA trajectory
//!   (the power balance, which needs the Coriolis terms of ABA to satisfy `v^T (Mdot/2 - C) v
//!   = 0` and external forces to enter with the right convention), and on Euclidean trees
//!   (1-DOF joints, fixed base) the Euler-Lagrange identity `h = Mdot v - dT/dq + dV/dq`, with
//!   and without gravity;
//! * (e) Newton-Euler for the whole tree: the rate of total spatial momentum (world, about
//!   the origin) equals the sum of external wrenches (`f_ext`, the base joint's actuation and
//!   gravity), from the FD of `momentum` along an ABA trajectory.
//!
//! Tolerances. Central differences with step `eps = 1e-6` on quantities of size `X` have a
//! truncation error `eps^2 |X'''| / 6` and a round-off error `~1e-16 |X| / eps`. Here poses are
//! within ~10 m, twists and momenta within ~100 (SI units) and third derivatives along unit
//! velocities of the same order, so truncation is ~1e-10 and round-off ~1e-9 absolute, i.e.
//! <= 1e-9 relative to the derivative's own scale (max-norm, floor 1). The FD checks use
//! 1e-7, a 100x margin, while any real error (a wrong sign, axis, frame or missing term)
//! is of relative size ~1. Identities that involve no FD (twist = `J v`, round trips) use
//! 1e-12: they differ only by a few round-offs in a few dozen operations.

mod common;

use common::{dual_arm, rel_err};
use detumble::configuration::{difference, integrate};
use detumble::dynamics::{
    aba, body_jacobian, center_of_mass, crba, forward_kinematics, kinetic_energy, momentum, point_jacobian, rnea, Data,
    Frame,
};
use detumble::math::{Force, Mat3, Motion, Transform, Vec3};
use detumble::model::random::{random_configuration, random_tree, random_vector, Rng, TreeOptions};
use detumble::model::Joint;
use detumble::Model;
use nalgebra::{DMatrix, DVector};

const EPS: f64 = 1e-6;
const FD_TOL: f64 = 1e-7;
const EXACT_TOL: f64 = 1e-12;

/// Random trees with every joint type (free and fixed bases), and the dual arm.
fn models() -> Vec<Model> {
    let mut v: Vec<Model> = (0..8u64)
        .map(|s| {
            random_tree(
                300 + s,
                TreeOptions { bodies: 5 + 4 * s as usize, free_base: s % 2 == 0, ..Default::default() },
            )
        })
        .collect();
    let kinds: std::collections::HashSet<&str> =
        v.iter().flat_map(|m| m.bodies().iter().map(|b| b.joint.type_name())).collect();
    for k in ["floating", "spherical", "revolute", "prismatic", "fixed"] {
        assert!(kinds.contains(k), "the random trees include a {k} joint");
    }
    v.push(dual_arm());
    v
}

fn integrated(model: &Model, q: &[f64], v: &[f64], t: f64) -> Vec<f64> {
    let mut out = vec![0.0; model.nq()];
    integrate(model, q, v, t, &mut out);
    out
}

fn poses(model: &Model, data: &mut Data, q: &[f64]) -> Vec<Transform> {
    forward_kinematics(model, data, q, None, None);
    data.world_from_body.clone()
}

/// `vee` of the skew-symmetric part of `w`.
fn vee_skew(w: &Mat3) -> Vec3 {
    Vec3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5
}

/// Twist of a moving frame from its poses at `-eps`, `0`, `+eps`: `(world, local)`, where the
/// world twist is about the world origin and the local one is in the frame's own axes.
fn fd_twist(minus: &Transform, mid: &Transform, plus: &Transform, eps: f64) -> (Motion, Motion) {
    let rdot = (plus.rot - minus.rot) / (2.0 * eps);
    let omega = vee_skew(&(rdot * mid.rot.transpose()));
    let pdot = (plus.trans - minus.trans) / (2.0 * eps);
    let world = Motion::new(omega, pdot - omega.cross(&mid.trans));
    let local = Motion::new(mid.rot.tr_mul(&omega), mid.rot.tr_mul(&pdot));
    (world, local)
}

fn max_rel(err: f64, scale: f64) -> f64 {
    err / scale.max(1.0)
}

#[test]
fn jacobians_match_finite_differences_of_poses() {
    let mut worst = [0.0f64; 3];
    for (mi, model) in models().iter().enumerate() {
        let mut rng = Rng::new(40 + mi as u64);
        let mut data = Data::new(model);
        let nv = model.nv();
        let q = random_configuration(model, &mut rng);
        let x0 = poses(model, &mut data, &q);
        // analytic Jacobians at q
        let mut jw = vec![DMatrix::zeros(6, nv); model.nb()];
        let mut jl = vec![DMatrix::zeros(6, nv); model.nb()];
        let mut jp = vec![DMatrix::zeros(3, nv); model.nb()];
        let points: Vec<Vec3> = (0..model.nb())
            .map(|_| Vec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)))
            .collect();
        for b in 0..model.nb() {
            body_jacobian(model, &data, b, Frame::World, &mut jw[b]);
            body_jacobian(model, &data, b, Frame::Local, &mut jl[b]);
            point_jacobian(model, &data, b, &points[b], &mut jp[b]);
        }
        let mut fdw = vec![DMatrix::zeros(6, nv); model.nb()];
        let mut fdl = vec![DMatrix::zeros(6, nv); model.nb()];
        let mut fdp = vec![DMatrix::zeros(3, nv); model.nb()];
        for k in 0..nv {
            let mut ek = vec![0.0; nv];
            ek[k] = 1.0;
            let xp = poses(model, &mut data, &integrated(model, &q, &ek, EPS));
            let xm = poses(model, &mut data, &integrated(model, &q, &ek, -EPS));
            for b in 0..model.nb() {
                let (w, l) = fd_twist(&xm[b], &x0[b], &xp[b], EPS);
                w.write_to(fdw[b].column_mut(k).as_mut_slice());
                l.write_to(fdl[b].column_mut(k).as_mut_slice());
                let pv = (xp[b].act_point(&points[b]) - xm[b].act_point(&points[b])) / (2.0 * EPS);
                fdp[b].column_mut(k).copy_from(&pv);
            }
        }
        for b in 0..model.nb() {
            let name = format!("{} body {} ({})", model.name(), b, model.bodies()[b].name);
            for (kind, ana, fd, w) in [
                ("world Jacobian", &jw[b], &fdw[b], 0),
                ("local Jacobian", &jl[b], &fdl[b], 1),
                ("point Jacobian", &jp[b], &fdp[b], 2),
            ] {
                let e = max_rel((ana - fd).amax(), fd.amax());
                worst[w] = worst[w].max(e);
                assert!(e < FD_TOL, "{name}: {kind} differs from FD by {e:e} relative\nanalytic {ana}\nFD {fd}");
            }
            // columns of joints that do not move the body are exactly zero
            for k in 0..nv {
                if !model.is_ancestor(model.dof_body()[k], b) {
                    assert!(jw[b].column(k).amax() == 0.0 && jp[b].column(k).amax() == 0.0, "{name}: column {k}");
                }
            }
        }
    }
    println!("worst relative FD error: world J {:.1e}, local J {:.1e}, point J {:.1e}", worst[0], worst[1], worst[2]);
}

#[test]
fn kinematic_twists_and_accelerations_match_jacobians_and_finite_differences() {
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for (mi, model) in models().iter().enumerate() {
        let mut rng = Rng::new(70 + mi as u64);
        let mut data = Data::new(model);
        let nv = model.nv();
        let q = random_configuration(model, &mut rng);
        let v = random_vector(nv, 1.0, &mut rng);
        let a = random_vector(nv, 1.0, &mut rng);
        forward_kinematics(model, &mut data, &q, Some(&v), Some(&a));
        let (twists, accels, x0) = (data.v.clone(), data.a.clone(), data.world_from_body.clone());
        let vv = DVector::from_column_slice(&v);
        let mut j = DMatrix::zeros(6, nv);
        for b in 0..model.nb() {
            body_jacobian(model, &data, b, Frame::Local, &mut j);
            let jv = &j * &vv;
            let e = rel_err(twists[b].to_vector().as_slice(), jv.as_slice(), 1.0);
            worst_v = worst_v.max(e);
            assert!(e < EXACT_TOL, "{} body {b}: twist != J_local v ({e:e})", model.name());
            body_jacobian(model, &data, b, Frame::World, &mut j);
            let jv = &j * &vv;
            let tw = x0[b].act_motion(&twists[b]).to_vector();
            let e = rel_err(tw.as_slice(), jv.as_slice(), 1.0);
            worst_v = worst_v.max(e);
            assert!(e < EXACT_TOL, "{} body {b}: world twist != J_world v ({e:e})", model.name());
        }
        // d/dt of the body-frame twist along (integrate(q, v, t), v + a t) is the body-frame
        // spatial acceleration (the body frame's own motion drops out: v x v = 0)
        let twist_at = |data: &mut Data, t: f64| {
            let qt = integrated(model, &q, &v, t);
            let vt: Vec<f64> = v.iter().zip(&a).map(|(v, a)| v + a * t).collect();
            forward_kinematics(model, data, &qt, Some(&vt), None);
            data.v.clone()
        };
        let (vp, vm) = (twist_at(&mut data, EPS), twist_at(&mut data, -EPS));
        for b in 0..model.nb() {
            let fd = (vp[b] - vm[b]) * (0.5 / EPS);
            let e = rel_err(accels[b].to_vector().as_slice(), fd.to_vector().as_slice(), 1.0);
            worst_a = worst_a.max(e);
            assert!(e < FD_TOL, "{} body {b}: FK acceleration differs from FD of twists by {e:e}", model.name());
        }
    }
    println!("worst: twist vs J v {worst_v:.1e}, acceleration vs FD {worst_a:.1e}");
}

/// Whether `a` and `b` agree to `tol` coordinate-wise, treating each quaternion up to sign.
fn configuration_error(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    let mut e = 0.0f64;
    for (i, body) in model.bodies().iter().enumerate() {
        let r = model.q_range(i);
        let (x, y) = (&a[r.clone()], &b[r]);
        let quat = match body.joint {
            Joint::Spherical => 0..4,
            Joint::Free => 3..7,
            _ => 0..0,
        };
        let sign = if quat.is_empty()
            || x[quat.clone()].iter().zip(&y[quat.clone()]).map(|(p, q)| p * q).sum::<f64>() >= 0.0
        {
            1.0
        } else {
            -1.0
        };
        for k in 0..x.len() {
            let s = if quat.contains(&k) { sign } else { 1.0 };
            e = e.max((x[k] - s * y[k]).abs());
        }
    }
    e
}

#[test]
fn integrate_and_difference_are_inverse() {
    let mut worst = 0.0f64;
    for (mi, model) in models().iter().enumerate() {
        let mut rng = Rng::new(90 + mi as u64);
        let (nq, nv) = (model.nq(), model.nv());
        for _ in 0..20 {
            let q0 = random_configuration(model, &mut rng);
            // |omega| <= sqrt(3) < pi per joint, inside the logarithm's principal range
            let v = random_vector(nv, 1.0, &mut rng);
            let q1 = integrated(model, &q0, &v, 1.0);
            let mut d = vec![0.0; nv];
            difference(model, &q0, &q1, &mut d);
            let e = rel_err(&d, &v, 1.0);
            worst = worst.max(e);
            assert!(e < EXACT_TOL, "{}: difference(q, integrate(q, v)) != v ({e:e})", model.name());
            // the other way round, between two unrelated configurations (rotations up to pi)
            let q2 = random_configuration(model, &mut rng);
            difference(model, &q0, &q2, &mut d);
            let q3 = integrated(model, &q0, &d, 1.0);
            let e = configuration_error(model, &q3, &q2);
            worst = worst.max(e);
            assert!(e < EXACT_TOL, "{}: integrate(q0, difference(q0, q1)) != q1 ({e:e})", model.name());
            // and the trivial cases
            difference(model, &q0, &q0, &mut d);
            assert!(d.iter().all(|x| x.abs() < EXACT_TOL), "{}: difference(q, q) != 0", model.name());
            let q4 = integrated(model, &q0, &vec![0.0; nv], 1.0);
            assert!(configuration_error(model, &q4, &q0) < EXACT_TOL, "{}: integrate(q, 0) != q", model.name());
            assert_eq!(q4.len(), nq);
        }
    }
    println!("worst round-trip error {worst:.1e}");
}

/// A few point forces on random bodies, as world wrenches about the world origin.
fn random_external_forces(model: &Model, data: &mut Data, q: &[f64], rng: &mut Rng) -> Vec<Force> {
    forward_kinematics(model, data, q, None, None);
    let mut f = vec![Force::ZERO; model.nb()];
    for _ in 0..3 {
        let b = rng.below(model.nb());
        let p_body = Vec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
        let p = data.world_from_body[b].act_point(&p_body);
        let force = Vec3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        f[b] += Force::from_point_force(&p, &force);
        f[b].ang += Vec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-0.5, 0.5));
    }
    f
}

/// Joint torques `tau = RNEA(q, v, a*)` for random accelerations `a*` in [-1, 1], and the
/// ABA accelerations for them. Random *torques* would not do: on the dual arm's 10 g wrist
/// links a 1 N m torque gives ~1e5 rad/s^2, and the FD truncation error along such a
/// trajectory (~`eps^2 |a|^2`) would exceed the tolerance without any error in the code.
fn torques_for_unit_accelerations(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    fext: Option<&[Force]>,
    rng: &mut Rng,
) -> (Vec<f64>, Vec<f64>) {
    let target = random_vector(model.nv(), 1.0, rng);
    let tau = rnea(model, data, q, v, &target, fext).as_slice().to_vec();
    let a = aba(model, data, q, v, &tau, fext).as_slice().to_vec();
    assert!(rel_err(&a, &target, 1.0) < 1e-9, "{}: ABA(RNEA(a)) = a", model.name());
    (tau, a)
}

/// Runs `f` at `(integrate(q, v, t), v + a t)` for `t = +-eps` and returns the central FD.
fn fd_along<F: FnMut(&[f64], &[f64]) -> Vec<f64>>(
    model: &Model,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    mut f: F,
) -> Vec<f64> {
    let mut at = |t: f64| {
        let qt = integrated(model, q, v, t);
        let vt: Vec<f64> = v.iter().zip(a).map(|(v, a)| v + a * t).collect();
        f(&qt, &vt)
    };
    let (p, m) = (at(EPS), at(-EPS));
    p.iter().zip(&m).map(|(p, m)| (p - m) / (2.0 * EPS)).collect()
}

#[test]
fn power_balance_along_aba_trajectories() {
    // dT/dt = v . tau + sum_i <V_i (world, about origin), f_ext_i (world, about origin)>.
    // The error is measured relative to the gross power (the sum of the terms' magnitudes):
    // the net power can be small by cancellation while the FD round-off scales with T
    // itself (up to ~3e3 J on the dual arm: 1e-16 * 3e3 / 1e-6 = 3e-7 W absolute).
    let mut worst = 0.0f64;
    for (mi, model) in models().iter().enumerate() {
        let mut rng = Rng::new(110 + mi as u64);
        let mut data = Data::new(model);
        let nv = model.nv();
        for with_forces in [false, true] {
            let q = random_configuration(model, &mut rng);
            let v = random_vector(nv, 1.0, &mut rng);
            let fext = random_external_forces(model, &mut data, &q, &mut rng);
            let fe = with_forces.then_some(fext.as_slice());
            let (tau, a) = torques_for_unit_accelerations(model, &mut data, &q, &v, fe, &mut rng);
            forward_kinematics(model, &mut data, &q, Some(&v), None);
            // net power, and the gross power (sum of magnitudes of its terms) as the scale
            let mut power: f64 = v.iter().zip(&tau).map(|(v, t)| v * t).sum();
            let mut gross: f64 = v.iter().zip(&tau).map(|(v, t)| (v * t).abs()).sum();
            if with_forces {
                for b in 0..model.nb() {
                    let p = data.world_from_body[b].act_motion(&data.v[b]).dot(&fext[b]);
                    power += p;
                    gross += p.abs();
                }
            }
            let dt = fd_along(model, &q, &v, &a, |qt, vt| {
                forward_kinematics(model, &mut data, qt, Some(vt), None);
                vec![kinetic_energy(model, &data)]
            })[0];
            let e = (dt - power).abs() / gross.max(1.0);
            worst = worst.max(e);
            assert!(e < FD_TOL, "{} (f_ext: {with_forces}): dT/dt = {dt} but power = {power} ({e:e})", model.name());
        }
    }
    println!("worst power-balance error {worst:.1e}");
}

#[test]
fn euler_lagrange_identity_on_euclidean_trees() {
    // For 1-DOF joints and a fixed base, v = qdot and the Lagrange equations give
    // h(q, v) = RNEA(q, v, 0) = Mdot v - dT/dq + dV/dq, with V = -m g . c(q).
    let mut worst = 0.0f64;
    for s in 0..6u64 {
        let base = random_tree(
            500 + s,
            TreeOptions { bodies: 4 + 3 * s as usize, free_base: false, spherical: false, ..Default::default() },
        );
        for g in [Vec3::zeros(), Vec3::new(0.3, -1.2, -9.81)] {
            let model = base.to_builder().gravity(g).build().expect("same tree with gravity");
            let mut rng = Rng::new(600 + s);
            let mut data = Data::new(&model);
            let nv = model.nv();
            assert_eq!(model.nq(), nv);
            let q = random_configuration(&model, &mut rng);
            let v = random_vector(nv, 1.0, &mut rng);
            let h = rnea(&model, &mut data, &q, &v, &vec![0.0; nv], None).as_slice().to_vec();
            // Mdot v: FD of M along q + v t
            let shifted = |t: f64| -> Vec<f64> { q.iter().zip(&v).map(|(q, v)| q + v * t).collect() };
            let mp = crba(&model, &mut data, &shifted(EPS)).clone();
            let mm = crba(&model, &mut data, &shifted(-EPS)).clone();
            let mdot_v = (mp - mm) / (2.0 * EPS) * DVector::from_column_slice(&v);
            // dT/dq and dV/dq coordinate by coordinate
            let mut lagrange = vec![0.0; nv];
            let mass = model.total_mass();
            for k in 0..nv {
                let mut l_at = |dx: f64| {
                    let mut qk = q.clone();
                    qk[k] += dx;
                    forward_kinematics(&model, &mut data, &qk, Some(&v), None);
                    let potential = -mass * g.dot(&center_of_mass(&model, &data));
                    kinetic_energy(&model, &data) - potential
                };
                let dl = (l_at(EPS) - l_at(-EPS)) / (2.0 * EPS);
                lagrange[k] = mdot_v[k] - dl;
            }
            let e = rel_err(&h, &lagrange, 1.0);
            worst = worst.max(e);
            assert!(e < FD_TOL, "{} (g = {g:?}): RNEA bias != Mdot v - dL/dq ({e:e})", model.name());
        }
    }
    println!("worst Euler-Lagrange error {worst:.1e}");
}

#[test]
fn momentum_rate_equals_external_wrench() {
    // d/dt (sum_i X_i I_i v_i) = sum_i f_ext_i + base actuation + gravity, whatever the
    // internal joint torques (free base, so the world exerts nothing else).
    let mut worst = 0.0f64;
    let free_models: Vec<Model> = models().into_iter().filter(|m| matches!(m.bodies()[0].joint, Joint::Free)).collect();
    assert!(free_models.len() >= 4);
    for (mi, base_model) in free_models.iter().enumerate() {
        for g in [Vec3::zeros(), Vec3::new(-0.4, 2.0, -9.81)] {
            let model = base_model.to_builder().gravity(g).build().expect("same tree with gravity");
            let mut rng = Rng::new(130 + mi as u64);
            let mut data = Data::new(&model);
            let nv = model.nv();
            let q = random_configuration(&model, &mut rng);
            let v = random_vector(nv, 1.0, &mut rng);
            let fext = random_external_forces(&model, &mut data, &q, &mut rng);
            let (tau, a) = torques_for_unit_accelerations(&model, &mut data, &q, &v, Some(&fext), &mut rng);
            // expected total wrench, world frame about the origin
            forward_kinematics(&model, &mut data, &q, None, None);
            let mut wrench = fext.iter().fold(Force::ZERO, |s, f| s + *f);
            // the free joint's tau is the body-frame wrench the world applies on the base
            let base_tau = Force::from_slice(&tau[model.v_range(0)]);
            wrench += data.world_from_body[0].act_force(&base_tau);
            let mass = model.total_mass();
            wrench += Force::from_point_force(&center_of_mass(&model, &data), &(g * mass));
            let rate = fd_along(&model, &q, &v, &a, |qt, vt| {
                forward_kinematics(&model, &mut data, qt, Some(vt), None);
                momentum(&model, &data).to_vector().as_slice().to_vec()
            });
            let e = rel_err(&rate, wrench.to_vector().as_slice(), 1.0);
            worst = worst.max(e);
            assert!(
                e < FD_TOL,
                "{} (g = {g:?}): momentum rate {rate:?} != external wrench {:?} ({e:e})",
                model.name(),
                wrench.to_vector().as_slice()
            );
        }
    }
    println!("worst Newton-Euler error {worst:.1e}");
}
