//! Algorithms against each other (spatial_v2's checkDynamics, Pinocchio's unit tests):
//! ABA(RNEA(q, v, a)) = a; CRBA a + RNEA(q, v, 0) = RNEA(q, v, a); M rebuilt column by column
//! from RNEA equals CRBA; CRBA + LTDL forward dynamics equals ABA.
//!
//! Tolerance: 1e-10 relative (max-norm, floor 1). The algorithms share no code path beyond
//! the joint transforms, so agreement is limited only by round-off, which for trees of up to
//! 40 bodies and condition numbers up to ~1e6 stays below 1e-11.

mod common;

use common::{dual_arm, random_trees, rel_err};
use detumble::dynamics::{aba, crba, forward_dynamics_crba, rnea, Data};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::Model;

const TOL: f64 = 1e-10;

fn check_model(model: &Model, seed: u64, samples: usize) {
    let mut rng = Rng::new(seed);
    let mut data = Data::new(model);
    let nv = model.nv();
    for s in 0..samples {
        let q = random_configuration(model, &mut rng);
        let v = random_vector(nv, 1.0, &mut rng);
        let a = random_vector(nv, 1.0, &mut rng);
        let tau = rnea(model, &mut data, &q, &v, &a, None).as_slice().to_vec();
        let ddq = aba(model, &mut data, &q, &v, &tau, None).as_slice().to_vec();
        let e = rel_err(&ddq, &a, 1.0);
        assert!(e < TOL, "{} sample {s}: ABA(RNEA(a)) != a, rel err {e:e}", model.name());

        let bias = rnea(model, &mut data, &q, &v, &vec![0.0; nv], None).as_slice().to_vec();
        let m = crba(model, &mut data, &q).clone();
        let ma: Vec<f64> =
            (&m * nalgebra::DVector::from_column_slice(&a)).iter().zip(&bias).map(|(x, b)| x + b).collect();
        let e = rel_err(&ma, &tau, 1.0);
        assert!(e < TOL, "{} sample {s}: CRBA a + h != RNEA, rel err {e:e}", model.name());

        // M column by column from RNEA(q, 0, e_k) (no velocity, no gravity)
        let zero = vec![0.0; nv];
        for k in 0..nv {
            let mut ek = vec![0.0; nv];
            ek[k] = 1.0;
            let col = rnea(model, &mut data, &q, &zero, &ek, None).as_slice().to_vec();
            let e = rel_err(&col, m.column(k).as_slice(), 1.0);
            assert!(e < TOL, "{} sample {s}: M column {k} from RNEA differs from CRBA, rel err {e:e}", model.name());
        }
        // symmetric
        assert!((&m - m.transpose()).amax() <= 1e-14 * m.amax());

        let fd = forward_dynamics_crba(model, &mut data, &q, &v, &tau, None).unwrap().as_slice().to_vec();
        let e = rel_err(&fd, &a, 1.0);
        assert!(e < TOL, "{} sample {s}: CRBA+LTDL forward dynamics != a, rel err {e:e}", model.name());
    }
}

#[test]
fn random_trees_all_algorithms_agree() {
    let trees = random_trees();
    assert!(trees.len() >= 20);
    assert!(trees.iter().any(|m| m.nb() == 40), "the set includes a 40-body tree");
    for (k, m) in trees.iter().enumerate() {
        check_model(m, 100 + k as u64, 5);
    }
}

#[test]
fn dual_arm_all_algorithms_agree() {
    let m = dual_arm();
    assert_eq!(m.nq(), 29);
    assert_eq!(m.nv(), 28);
    check_model(&m, 7, 20);
}

#[test]
fn external_forces_enter_as_jacobian_transpose() {
    // RNEA with f_ext equals RNEA without minus J^T w (world wrench about the origin)
    use detumble::dynamics::{body_jacobian, Frame};
    use detumble::math::{Force, Vec3};
    let model = dual_arm();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(3);
    let nv = model.nv();
    let q = random_configuration(&model, &mut rng);
    let v = random_vector(nv, 1.0, &mut rng);
    let a = random_vector(nv, 1.0, &mut rng);
    let mut fext = vec![Force::ZERO; model.nb()];
    let b = model.nb() - 2;
    fext[b] = Force::new(Vec3::new(0.3, -0.2, 0.5), Vec3::new(1.0, 2.0, -3.0));
    let tau0 = rnea(&model, &mut data, &q, &v, &a, None).clone();
    let tau1 = rnea(&model, &mut data, &q, &v, &a, Some(&fext)).clone();
    let mut j = nalgebra::DMatrix::zeros(6, nv);
    body_jacobian(&model, &data, b, Frame::World, &mut j);
    let jt_f = j.transpose() * fext[b].to_vector();
    let expect: Vec<f64> = tau0.iter().zip(jt_f.iter()).map(|(t, f)| t - f).collect();
    let e = rel_err(tau1.as_slice(), &expect, 1.0);
    assert!(e < TOL, "rel err {e:e}");
    // and ABA with the same forces inverts it
    let ddq = aba(&model, &mut data, &q, &v, tau1.as_slice(), Some(&fext)).clone();
    assert!(rel_err(ddq.as_slice(), &a, 1.0) < TOL);
}

#[test]
fn rnea_on_kinematics_reuses_forward_kinematics_exactly() {
    // the split entry point (kinematics first, then RNEA on them, which is also how `rnea`
    // itself is built) run again on the workspace the full call left behind: bitwise-equal
    // joint forces, so no pass reads a stale value (e.g. accumulates into last call's forces)
    use detumble::dynamics::{forward_kinematics, rnea_on_kinematics};
    for (k, model) in random_trees().iter().chain(std::iter::once(&dual_arm())).enumerate() {
        let mut rng = Rng::new(500 + k as u64);
        let mut data = Data::new(model);
        let q = random_configuration(model, &mut rng);
        let v = random_vector(model.nv(), 1.0, &mut rng);
        let a = random_vector(model.nv(), 1.0, &mut rng);
        let full = rnea(model, &mut data, &q, &v, &a, None).clone();
        forward_kinematics(model, &mut data, &q, Some(&v), None);
        let split = rnea_on_kinematics(model, &mut data, &v, &a, None).clone();
        assert!(full.iter().zip(split.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "{}", model.name());
    }
}

/// `crba_upper` writes `crba`'s upper triangle on the sparsity pattern (entries `(j, k)` with
/// `j` equal to or an ancestor DOF of `k`) and nothing else: a sentinel in every other entry
/// survives it, and `fill_lower_triangle` then mirrors the pattern so that the matrix is
/// `crba`'s, bit for bit (the same products, only copied).
#[test]
fn the_upper_crba_is_the_full_ones_upper_triangle() {
    use detumble::dynamics::{crba_upper, fill_lower_triangle};
    let mut models = random_trees();
    models.push(dual_arm());
    for (k, model) in models.iter().enumerate() {
        let mut rng = Rng::new(500 + k as u64);
        let q = random_configuration(model, &mut rng);
        let mut data = Data::new(model);
        let full = crba(model, &mut data, &q).clone();
        const SENTINEL: f64 = -7.25;
        let mut upper = Data::new(model);
        upper.mass_matrix.fill(SENTINEL);
        crba_upper(model, &mut upper, &q);
        let tree = model.dof_tree();
        let n = model.nv();
        let on_pattern = |j: usize, c: usize| j == c || tree.ancestors(c).contains(&j);
        for c in 0..n {
            for j in 0..n {
                let got = upper.mass_matrix[(j, c)];
                if j <= c && on_pattern(j, c) {
                    assert_eq!(got, full[(j, c)], "model {k}: M({j}, {c})");
                } else {
                    assert_eq!(got, SENTINEL, "model {k}: M({j}, {c}) was written");
                }
            }
        }
        fill_lower_triangle(model, &mut upper);
        for c in 0..n {
            for j in 0..n {
                let on = on_pattern(j, c) || on_pattern(c, j);
                let want = if on { full[(j, c)] } else { SENTINEL };
                assert_eq!(upper.mass_matrix[(j, c)], want, "model {k}: M({j}, {c}) after the fill");
            }
        }
    }
}

/// A tree of revolute joints about `±x`, `±y`, `±z` (with fixed, prismatic and spherical
/// joints, branches, massless bodies and a free, revolute or fixed root), and its twin whose
/// placements are turned by 1e-200 rad: the twin's joints all take the general path
/// (`LinkKind::General`), the original's revolutes the passes specialized for their axis.
fn axis_aligned_tree(seed: u64, nb: usize, root: usize, twin: bool) -> Model {
    use detumble::math::{so3::axis_angle, Mat3, SpatialInertia, Transform, Vec3};
    use detumble::model::{Joint, ModelBuilder};
    let mut rng = Rng::new(seed);
    let tilt = if twin { axis_angle(&Vec3::z(), 1e-200) } else { Mat3::identity() };
    let axis = |rng: &mut Rng| {
        let mut a = Vec3::zeros();
        a[rng.below(3)] = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        a
    };
    let root_joint = match root {
        0 => Joint::Free,
        1 => Joint::Revolute { axis: axis(&mut rng) },
        _ => Joint::Fixed,
    };
    let mut b = ModelBuilder::new(format!("axes{seed}")).gravity(Vec3::new(0.3, -0.2, -9.81));
    let t0 = Vec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-0.5, 0.5));
    b.add_body("b0", None, "j0", root_joint, Transform::new(tilt, t0), rng.inertia());
    for i in 1..nb {
        let parent = if rng.uniform() < 0.55 { i - 1 } else { rng.below(i) };
        let u = rng.uniform();
        let joint = match u {
            u if u < 0.75 => Joint::Revolute { axis: axis(&mut rng) },
            u if u < 0.83 => Joint::Fixed,
            u if u < 0.92 => Joint::Prismatic { axis: axis(&mut rng) },
            _ => Joint::Spherical,
        };
        let mut trans = Vec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-0.5, 0.5));
        if rng.uniform() < 0.4 {
            // an offset along one axis, as most arm links have (`Link::along`)
            let keep = rng.below(3);
            (0..3).filter(|&c| c != keep).for_each(|c| trans[c] = 0.0);
        }
        let inertia = if rng.uniform() < 0.1 { SpatialInertia::ZERO } else { rng.inertia() };
        b.add_body(format!("b{i}"), Some(parent), format!("j{i}"), joint, Transform::new(tilt, trans), inertia);
    }
    b.build().expect("a valid tree")
}

/// The axis-specialized passes of forward kinematics, RNEA, CRBA, ABA and CRBA + LTDL
/// against the general ones on the twin trees above (180 trees of 1 to 30 bodies, both axis
/// signs, three kinds of root, with an external force). Both do the same products up to
/// skipped zeros and ones, so they differ by the twin's 1e-200 tilt alone (observed: 6e-200);
/// 1e-15 relative (max-norm, floor 1, a few ulps) would admit a reordered sum but not an error
/// in a specialized formula.
#[test]
fn the_axis_specialized_passes_are_the_general_ones() {
    use detumble::dynamics::forward_kinematics;
    use detumble::math::{Force, Vec3};
    use detumble::model::LinkKind;
    const TIGHT: f64 = 1e-15;
    let (mut flipped, mut revolute_roots, mut along, mut worst) = (0, 0, 0, 0.0_f64);
    for seed in 0..60u64 {
        for root in 0..3 {
            let nb = 1 + (seed as usize * 7) % 30;
            let (m, g) = (axis_aligned_tree(seed, nb, root, false), axis_aligned_tree(seed, nb, root, true));
            assert!(g.links().iter().all(|l| l.kind == LinkKind::General), "the twin takes the general path");
            flipped +=
                m.links().iter().filter(|l| matches!(l.kind, LinkKind::RevAxis { sign, .. } if sign < 0.0)).count();
            revolute_roots += usize::from(matches!(m.links()[0].kind, LinkKind::RevAxis { .. }));
            along += m.links().iter().filter(|l| l.along.is_some()).count();
            assert!(g.links().iter().all(|l| l.along.is_none()), "the twin shifts by the general vector");
            let mut rng = Rng::new(seed + 1000);
            let (mut dm, mut dg) = (Data::new(&m), Data::new(&g));
            let nv = m.nv();
            let q = random_configuration(&m, &mut rng);
            let (v, a, tau) =
                (random_vector(nv, 1.0, &mut rng), random_vector(nv, 1.0, &mut rng), random_vector(nv, 1.0, &mut rng));
            let mut f_ext = vec![Force::ZERO; m.nb()];
            f_ext[m.nb() - 1] = Force::new(Vec3::new(0.1, 0.2, -0.3), Vec3::new(1.0, -2.0, 0.5));
            let mut check = |what: &str, x: &[f64], y: &[f64]| {
                let e = rel_err(x, y, 1.0);
                worst = worst.max(e);
                assert!(e < TIGHT, "seed {seed} root {root}: {what} differs by {e:e}");
            };
            forward_kinematics(&m, &mut dm, &q, Some(&v), Some(&a));
            forward_kinematics(&g, &mut dg, &q, Some(&v), Some(&a));
            for i in 0..m.nb() {
                let (xm, xg) = (&dm.world_from_body[i], &dg.world_from_body[i]);
                check("world rotation", xm.rot.as_slice(), xg.rot.as_slice());
                check("world position", xm.trans.as_slice(), xg.trans.as_slice());
                check("twist", dm.v[i].to_vector().as_slice(), dg.v[i].to_vector().as_slice());
                check("acceleration", dm.a[i].to_vector().as_slice(), dg.a[i].to_vector().as_slice());
            }
            let tm = rnea(&m, &mut dm, &q, &v, &a, Some(&f_ext)).clone();
            check("RNEA", tm.as_slice(), rnea(&g, &mut dg, &q, &v, &a, Some(&f_ext)).as_slice());
            let mm = crba(&m, &mut dm, &q).clone();
            check("CRBA", mm.as_slice(), crba(&g, &mut dg, &q).as_slice());
            let am = aba(&m, &mut dm, &q, &v, &tau, Some(&f_ext)).clone();
            check("ABA", am.as_slice(), aba(&g, &mut dg, &q, &v, &tau, Some(&f_ext)).as_slice());
            // (a massless leaf makes M singular: then both refuse it)
            match (
                forward_dynamics_crba(&m, &mut dm, &q, &v, &tau, Some(&f_ext)),
                forward_dynamics_crba(&g, &mut dg, &q, &v, &tau, Some(&f_ext)),
            ) {
                (Ok(x), Ok(y)) => check("CRBA + LTDL", x.as_slice(), y.as_slice()),
                (x, y) => assert_eq!(x.is_ok(), y.is_ok(), "seed {seed} root {root}: one factorization failed"),
            }
        }
    }
    assert!(flipped > 100 && revolute_roots > 10, "{flipped} -e_K axes, {revolute_roots} revolute roots");
    assert!(along > 300, "{along} revolute links with an offset along one axis");
    eprintln!("axis-specialized against general passes: largest difference {worst:e}");
}
