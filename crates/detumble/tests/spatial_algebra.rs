//! Spatial algebra identities on seeded random inputs (nalgebra-style property checks):
//! transform round trips, action duality (power is frame-invariant), matrix forms against
//! the operator forms, inertia transport, exponential/logarithm maps.
//!
//! Tolerance 1e-12 (absolute, on quantities of order 1): each identity is a handful of
//! floating-point operations on O(1) values, so round-off stays below 1e-14.

use approx::assert_relative_eq;
use detumble::math::so3::{matrix_to_quat, quat_exp, quat_log, quat_to_matrix, se3_v, se3_v_inv};
use detumble::math::{Force, Mat3, Motion, SpatialInertia, Transform, Vec3};
use detumble::model::random::Rng;
use detumble::model::urdf::{matrix_to_rpy, rpy_to_matrix};

const TOL: f64 = 1e-12;
const N: usize = 200;

fn vec3(rng: &mut Rng) -> Vec3 {
    Vec3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0))
}
fn transform(rng: &mut Rng) -> Transform {
    Transform::new(rng.rotation(), vec3(rng))
}
fn motion(rng: &mut Rng) -> Motion {
    Motion::new(vec3(rng), vec3(rng))
}
fn force(rng: &mut Rng) -> Force {
    Force::new(vec3(rng), vec3(rng))
}

#[test]
fn transform_compose_inverse_round_trip() {
    let mut rng = Rng::new(1);
    for _ in 0..N {
        let (a, b) = (transform(&mut rng), transform(&mut rng));
        let p = vec3(&mut rng);
        let ab = a.compose(&b);
        assert_relative_eq!(ab.act_point(&p), a.act_point(&b.act_point(&p)), epsilon = TOL);
        let id = a.compose(&a.inverse());
        assert_relative_eq!(id.rot, Mat3::identity(), epsilon = TOL);
        assert_relative_eq!(id.trans, Vec3::zeros(), epsilon = TOL);
        let ic = a.inv_compose(&b);
        let ic2 = a.inverse().compose(&b);
        assert_relative_eq!(ic.rot, ic2.rot, epsilon = TOL);
        assert_relative_eq!(ic.trans, ic2.trans, epsilon = TOL);
        assert_relative_eq!(a.act_inv_point(&a.act_point(&p)), p, epsilon = TOL);
    }
}

#[test]
fn actions_are_inverse_and_dual() {
    let mut rng = Rng::new(2);
    for _ in 0..N {
        let x = transform(&mut rng);
        let (m, f) = (motion(&mut rng), force(&mut rng));
        let m2 = x.act_inv_motion(&x.act_motion(&m));
        assert!((m2 - m).amax() < TOL);
        let f2 = x.act_inv_force(&x.act_force(&f));
        assert!((f2 - f).amax() < TOL);
        // power is invariant: <X f, X m> = <f, m>
        assert!((x.act_force(&f).dot(&x.act_motion(&m)) - f.dot(&m)).abs() < TOL * 10.0);
        // composition acts as successive actions
        let y = transform(&mut rng);
        assert!((x.compose(&y).act_motion(&m) - x.act_motion(&y.act_motion(&m))).amax() < 10.0 * TOL);
        assert!((x.compose(&y).act_force(&f) - x.act_force(&y.act_force(&f))).amax() < 10.0 * TOL);
        // matrix forms
        assert!((x.motion_matrix() * m.to_vector() - x.act_motion(&m).to_vector()).amax() < TOL);
        assert!((x.force_matrix() * f.to_vector() - x.act_force(&f).to_vector()).amax() < TOL);
        let inv_t = x.motion_matrix().try_inverse().unwrap().transpose();
        assert!((inv_t - x.force_matrix()).amax() < TOL);
    }
}

#[test]
fn cross_products_match_their_definitions() {
    let mut rng = Rng::new(3);
    for _ in 0..N {
        let (v, m, f) = (motion(&mut rng), motion(&mut rng), force(&mut rng));
        // crf = -crm^T: <v x* f, m> = -<f, v x m>
        assert!((v.cross_force(&f).dot(&m) + f.dot(&v.cross_motion(&m))).abs() < 10.0 * TOL);
        // crm(v) v = 0
        assert!(v.cross_motion(&v).amax() < TOL);
        // transforms commute with cross products: X(v x m) = (Xv) x (Xm)
        let x = transform(&mut rng);
        let lhs = x.act_motion(&v.cross_motion(&m));
        let rhs = x.act_motion(&v).cross_motion(&x.act_motion(&m));
        assert!((lhs - rhs).amax() < 100.0 * TOL);
        let lhs = x.act_force(&v.cross_force(&f));
        let rhs = x.act_motion(&v).cross_force(&x.act_force(&f));
        assert!((lhs - rhs).amax() < 100.0 * TOL);
    }
}

#[test]
fn inertia_forms_and_transport_agree() {
    let mut rng = Rng::new(4);
    for _ in 0..N {
        let i = rng.inertia();
        let v = motion(&mut rng);
        assert!((i.to_matrix() * v.to_vector() - i.mul_motion(&v).to_vector()).amax() < TOL * 10.0);
        // com / inertia_com round trip
        let j = SpatialInertia::from_com(i.mass, i.com(), i.inertia_com());
        assert_relative_eq!(j.i_o, i.i_o, epsilon = TOL);
        assert_relative_eq!(j.h, i.h, epsilon = TOL);
        // rigid transport equals the general 6x6 transport, and momentum transports as a force
        let x = transform(&mut rng);
        let it = i.transformed(&x);
        assert!((it.to_matrix() - x.act_mat6(&i.to_matrix())).amax() < 1e3 * TOL);
        let p1 = it.mul_motion(&x.act_motion(&v));
        let p2 = x.act_force(&i.mul_motion(&v));
        assert!((p1 - p2).amax() < 1e2 * TOL);
        // kinetic energy is frame-invariant
        assert!((it.kinetic_energy(&x.act_motion(&v)) - i.kinetic_energy(&v)).abs() < 1e2 * TOL);
        assert!(i.check_physical().is_ok());
    }
    // triangle-inequality violation is caught
    let bad = SpatialInertia::from_com(1.0, Vec3::zeros(), Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 3.0)));
    assert!(bad.check_physical().unwrap_err().contains("triangle"));
    let neg = SpatialInertia::from_com(-1.0, Vec3::zeros(), Mat3::identity());
    assert!(neg.check_physical().unwrap_err().contains("negative mass"));
}

/// A random inertia whose `i_o` is symmetric to round-off only, as a composite's is: its
/// off-diagonal entries broken by a few ulps.
fn lopsided_inertia(rng: &mut Rng) -> SpatialInertia {
    let mut i = rng.inertia();
    i.i_o[(1, 0)] *= 1.0 + 4.0 * f64::EPSILON;
    i.i_o[(2, 1)] *= 1.0 - 2.0 * f64::EPSILON;
    i.i_o[(0, 2)] *= 1.0 + 2.0 * f64::EPSILON;
    i
}

/// The planar turn of an inertia is the general one by the rotation's matrix, exactly (the
/// same products less the zeros and ones, each off-diagonal entry from the same row), for every
/// axis and quadrant, on inertias whose rotational part is symmetric only to round-off; rotating
/// then shifting is the rigid transport.
#[test]
fn the_planar_turn_of_an_inertia_is_the_general_one() {
    use detumble::math::Planar;
    fn check<const K: usize>(i: &SpatialInertia, q: f64) {
        let p = Planar::<K>::of_angle(q, if q > 0.5 { -1.0 } else { 1.0 });
        let (a, b) = (i.rotated_planar(&p), i.rotated(&p.matrix()));
        assert!(a.i_o == b.i_o && a.h == b.h && a.mass == b.mass, "K = {K}, q = {q}: {a:?} against {b:?}");
    }
    let mut rng = Rng::new(7);
    for n in 0..N {
        let i = lopsided_inertia(&mut rng);
        let q = -3.0 + 6.0 * n as f64 / N as f64;
        check::<0>(&i, q);
        check::<1>(&i, q);
        check::<2>(&i, q);
        let x = transform(&mut rng);
        assert_relative_eq!(
            i.rotated(&x.rot).translated(&x.trans).to_matrix(),
            i.transformed(&x).to_matrix(),
            epsilon = TOL
        );
    }
}

/// The shift of an inertia along a coordinate axis is the general shift by that vector,
/// exactly (the same sums less their zero products, each off-diagonal entry from the same
/// row; `==` also takes a zero of either sign as equal), for every axis and both directions,
/// on inertias whose rotational part is symmetric only to round-off.
#[test]
fn the_shift_along_an_axis_is_the_general_one() {
    fn check<const A: usize>(i: &SpatialInertia, dist: f64) {
        let mut d = Vec3::zeros();
        d[A] = dist;
        let (a, b) = (i.translated_along::<A>(dist), i.translated(&d));
        assert!(a.i_o == b.i_o && a.h == b.h && a.mass == b.mass, "A = {A}, d = {dist}: {a:?} against {b:?}");
    }
    let mut rng = Rng::new(8);
    for _ in 0..N {
        let i = lopsided_inertia(&mut rng);
        let dist = rng.range(-3.0, 3.0);
        check::<0>(&i, dist);
        check::<1>(&i, dist);
        check::<2>(&i, dist);
    }
}

#[test]
fn exponential_and_logarithm_maps() {
    let mut rng = Rng::new(5);
    for k in 0..N {
        // angles in [0, 3] rad (the logarithm returns angles in [0, pi]), and tiny ones to
        // exercise the series branches
        let angle = if k % 4 == 0 { 1e-9 * rng.uniform() } else { 3.0 * rng.uniform() };
        let w = rng.unit_vector() * angle;
        let q = quat_exp(&w);
        assert_relative_eq!(quat_log(&q), w, epsilon = TOL);
        let r = quat_to_matrix(&q);
        let r_ref = nalgebra::Rotation3::new(w).into_inner();
        assert_relative_eq!(r, r_ref, epsilon = TOL);
        let q2 = matrix_to_quat(&r);
        assert_relative_eq!(quat_to_matrix(&q2), r, epsilon = TOL);
        assert_relative_eq!(se3_v(&w) * se3_v_inv(&w), Mat3::identity(), epsilon = TOL);
        let rpy = [rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0)];
        let m = rpy_to_matrix(&rpy);
        assert_relative_eq!(rpy_to_matrix(&matrix_to_rpy(&m)), m, epsilon = TOL);
    }
}
