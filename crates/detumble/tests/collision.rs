//! Collision geometry beyond the tips (`detumble::contact::collision`, `[collision]`).
//!
//! Every check can fail on a plausible bug; tolerances are stated next to each assertion:
//!
//! 1. **Capsule signed distance against brute force**: 2,000 seeded capsules against boxes and
//!    cylinders, the exact gap against the minimum of an independent signed distance (Inigo
//!    Quilez's closed forms, not `detect.rs`) over 2,001 samples of the segment. The sampled
//!    minimum is never below the exact one (1e-9 m: `TOLERANCE / 2` plus rounding) and at most
//!    half a sample spacing above it (the signed distance is 1-Lipschitz).
//! 2. **Discs and boxes against brute force**: the same for rounded discs (polar grid) and boxes
//!    (3-D grid), with the grid's covering radius as the bound.
//! 3. **Analytic cases**: a capsule parallel to a box face, its end on a face, penetrating; a
//!    capsule parallel to a cylinder's axis, end on a cap, through the axis (1e-9 m).
//! 4. **Newton's third law**: a penetrating shaft's wrench on its body and the target's sum to
//!    zero (1e-12 relative), the force is the normal law's `k delta` along the normal (1e-9),
//!    and its moment is that of a force at the contact point.
//! 5. **Broad phase** (proptest, 3,000 cases of random shapes, parts and poses): its lower
//!    bound never exceeds the exact gap (1e-9 m, the narrow phase's tolerance), so it never
//!    skips a pair the narrow phase finds touching; its point query matches the independent
//!    signed distance (1e-12 m). A seeded run of the same generator checks that the cases
//!    cover both outcomes (>= 10 % touching, >= 10 % skipped).
//! 6. **Validation**: every `[collision]` field; errors name it.

use detumble::contact::collision::{
    broad_phase, core_min, point_sdf, sdf_local, shape_solid, solid_bound, Core, Shape, ShapeId, WorldCore, TOLERANCE,
};
use detumble::contact::{
    CollisionParams, ContactMemory, ContactModel, ContactParams, ContactRecord, FrictionLaw, NormalLaw,
};
use detumble::math::{Force, Mat3, Motion, Transform, Vec3};
use detumble::model::random::Rng;
use detumble::target::{Part, Solid};
use detumble::Error;
use proptest::prelude::*;

fn rand_vec(rng: &mut Rng, s: f64) -> Vec3 {
    Vec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s))
}

/// Independent signed distance of a local point to a box (half-extents `h`) or a cylinder
/// (radius `r`, half-length `h`, axis z): the closed forms `|max(q, 0)| + min(max q, 0)`.
fn sdf_local_ref(p: &Vec3, solid: &Solid) -> f64 {
    match *solid {
        Solid::Box { half } => {
            let q = p.abs() - half;
            let outside = Vec3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0)).norm();
            outside + q.x.max(q.y).max(q.z).min(0.0)
        }
        Solid::Cylinder { radius, half_length } => {
            let d = (p.x.hypot(p.y) - radius, p.z.abs() - half_length);
            d.0.max(0.0).hypot(d.1.max(0.0)) + d.0.max(d.1).min(0.0)
        }
    }
}

fn sdf(p: &Vec3, x: &Transform, solid: &Solid) -> f64 {
    sdf_local_ref(&x.act_inv_point(p), solid)
}

fn rand_solid(rng: &mut Rng) -> Solid {
    if rng.uniform() < 0.5 {
        Solid::Box { half: Vec3::new(rng.range(0.05, 1.0), rng.range(0.05, 1.0), rng.range(0.05, 1.0)) }
    } else {
        Solid::Cylinder { radius: rng.range(0.05, 1.0), half_length: rng.range(0.05, 1.0) }
    }
}

fn rand_core(rng: &mut Rng, kind: usize) -> WorldCore {
    let c = rand_vec(rng, 1.5);
    match kind {
        0 => {
            let d = rng.unit_vector() * rng.range(0.0, 2.0);
            WorldCore::Segment { a: c - d * 0.5, b: c + d * 0.5 }
        }
        1 => {
            let n = rng.unit_vector();
            let Core::Disc { u, w, radius, .. } = Shape::disc_core(c, n, rng.range(0.0, 0.6)) else { unreachable!() };
            WorldCore::Disc { center: c, u, w, radius }
        }
        _ => WorldCore::Cuboid {
            center: c,
            axes: rng.rotation(),
            half: Vec3::new(rng.range(0.01, 0.5), rng.range(0.01, 0.5), rng.range(0.01, 0.5)),
        },
    }
}

/// Samples of a core and their covering radius (every core point within it of a sample) [m].
fn samples(core: &WorldCore) -> (Vec<Vec3>, f64) {
    match *core {
        WorldCore::Segment { a, b } => {
            let n = 2000;
            ((0..=n).map(|i| a + (b - a) * (i as f64 / n as f64)).collect(), 0.5 * (b - a).norm() / n as f64)
        }
        WorldCore::Disc { center, u, w, radius } => {
            let (nr, na) = (100, 400);
            let mut v = vec![center];
            for i in 1..=nr {
                let r = radius * i as f64 / nr as f64;
                for j in 0..na {
                    let phi = std::f64::consts::TAU * j as f64 / na as f64;
                    v.push(center + u * (r * phi.cos()) + w * (r * phi.sin()));
                }
            }
            // radial half-step plus the arc half-step at the rim
            (v, 0.5 * radius / nr as f64 + radius * std::f64::consts::PI / na as f64)
        }
        WorldCore::Cuboid { center, axes, half } => {
            let n = 30;
            let mut v = Vec::new();
            for i in 0..=n {
                for j in 0..=n {
                    for k in 0..=n {
                        let f = |m: usize, h: f64| h * (2.0 * m as f64 / n as f64 - 1.0);
                        v.push(center + axes * Vec3::new(f(i, half.x), f(j, half.y), f(k, half.z)));
                    }
                }
            }
            (v, (half / n as f64).norm())
        }
    }
}

fn check_against_samples(rng: &mut Rng, kind: usize, cases: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for case in 0..cases {
        let solid = rand_solid(rng);
        let x = Transform::new(rng.rotation(), rand_vec(rng, 0.3));
        let core = rand_core(rng, kind);
        let r = rng.range(0.0, 0.1);
        let exact = shape_solid(&core, r, &x, &solid);
        let (pts, cover) = samples(&core);
        let sampled = pts.iter().map(|p| sdf(p, &x, &solid)).fold(f64::INFINITY, f64::min) - r;
        // the sampled minimum over core points cannot beat the true minimum, nor exceed it by
        // more than the covering radius (1-Lipschitz)
        assert!(sampled >= exact.gap - 1e-9, "case {case} kind {kind}: sampled {sampled} < exact {}", exact.gap);
        assert!(
            sampled <= exact.gap + cover + 1e-9,
            "case {case} kind {kind}: sampled {sampled} > exact {} + cover {cover}",
            exact.gap
        );
        // the reported point is on the surface and its normal's signed distance matches
        assert!(sdf(&exact.point, &x, &solid).abs() < 1e-9, "case {case}: point off the surface");
        assert!((exact.normal.norm() - 1.0).abs() < 1e-12);
        worst = worst.max(sampled - exact.gap);
    }
    worst
}

#[test]
fn capsule_against_brute_force() {
    let mut rng = Rng::new(14);
    let worst = check_against_samples(&mut rng, 0, 2000);
    println!("capsules: sampled minimum at most {worst:.3e} m above the exact one");
}

#[test]
fn discs_and_boxes_against_brute_force() {
    let mut rng = Rng::new(15);
    let w1 = check_against_samples(&mut rng, 1, 200);
    let w2 = check_against_samples(&mut rng, 2, 40);
    println!("discs {w1:.3e} m, boxes {w2:.3e} m");
}

fn seg(a: Vec3, b: Vec3) -> WorldCore {
    WorldCore::Segment { a, b }
}

#[test]
fn capsule_analytic_cases() {
    let bx = Solid::Box { half: Vec3::new(0.5, 0.4, 0.3) };
    let x = Transform::IDENTITY;
    let r = 0.02;
    // parallel to the +y face at height 0.1 over it, inside the face's outline
    let p = shape_solid(&seg(Vec3::new(-0.3, 0.5, 0.1), Vec3::new(0.3, 0.5, -0.1)), r, &x, &bx);
    assert!((p.gap - (0.1 - r)).abs() < 1e-9, "{p:?}");
    assert!((p.normal - Vec3::y()).norm() < 1e-12);
    // end on the +x face, perpendicular, 0.05 away
    let p = shape_solid(&seg(Vec3::new(0.55, 0.1, 0.0), Vec3::new(1.5, 0.1, 0.0)), r, &x, &bx);
    assert!((p.gap - (0.05 - r)).abs() < 1e-9, "{p:?}");
    assert!((p.point - Vec3::new(0.5, 0.1, 0.0)).norm() < 1e-9);
    // penetrating: parallel to the +z face, 0.05 under it (the nearest face)
    let p = shape_solid(&seg(Vec3::new(-0.2, 0.0, 0.25), Vec3::new(0.2, 0.0, 0.25)), r, &x, &bx);
    assert!((p.gap - (-0.05 - r)).abs() < 1e-9, "{p:?}");
    assert!((p.normal - Vec3::z()).norm() < 1e-12);
    // over an edge: the segment crosses above the edge x = 0.5, z = 0.3 diagonally
    let p = shape_solid(&seg(Vec3::new(0.3, 0.0, 0.6), Vec3::new(0.8, 0.0, 0.1)), r, &x, &bx);
    // the segment x + z = 0.9 passes the edge point (0.5, 0.3) at distance 0.1 / sqrt 2
    assert!((p.gap - (0.1 / 2f64.sqrt() - r)).abs() < 1e-9, "{p:?}");

    let cyl = Solid::Cylinder { radius: 0.4, half_length: 0.6 };
    let xc = Transform::new(Mat3::identity(), Vec3::new(1.0, 2.0, 3.0));
    let o = Vec3::new(1.0, 2.0, 3.0);
    // parallel to the axis at 0.5 from it, within the length
    let p = shape_solid(&seg(o + Vec3::new(0.3, 0.4, -0.5), o + Vec3::new(0.3, 0.4, 0.5)), r, &xc, &cyl);
    assert!((p.gap - (0.1 - r)).abs() < 1e-9, "{p:?}");
    // end on the +z cap, along the axis, 0.07 away
    let p = shape_solid(&seg(o + Vec3::new(0.1, 0.0, 0.67), o + Vec3::new(0.1, 0.0, 2.0)), r, &xc, &cyl);
    assert!((p.gap - (0.07 - r)).abs() < 1e-9, "{p:?}");
    assert!((p.normal - Vec3::z()).norm() < 1e-12);
    // through the axis at z = 0.1, across: deepest on the axis, 0.4 from the side
    let p = shape_solid(&seg(o + Vec3::new(-1.0, 0.0, 0.1), o + Vec3::new(1.0, 0.0, 0.1)), r, &xc, &cyl);
    assert!((p.gap - (-0.4 - r)).abs() < 1e-9, "{p:?}");
    // a rounded disc parallel to the +y box face (y = 0.4), 0.08 over it: gap 0.08 - r everywhere
    let d = Shape::disc_core(Vec3::new(0.0, 0.48, 0.0), Vec3::y(), 0.2);
    let Core::Disc { center, u, w, radius } = d else { unreachable!() };
    let p = shape_solid(&WorldCore::Disc { center, u, w, radius }, r, &x, &bx);
    assert!((p.gap - (0.08 - r)).abs() < 1e-9, "{p:?}");
    // the 1e-9 m tolerances above hold while the search tolerance is at most that
    const { assert!(TOLERANCE <= 1e-9) };
}

#[test]
fn newtons_third_law_of_a_shaft() {
    let params = ContactParams {
        normal: NormalLaw::Linear { stiffness: 1e4, damping: 50.0 },
        friction: FrictionLaw::Regularized { mu: 0.3, speed: 1e-3 },
    };
    let parts = vec![Part::cuboid(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.5, 0.5, 0.5))];
    let shaft = Shape::new(
        ShapeId::FingerShaft { arm: 1, finger: 0 },
        1,
        Core::Segment { a: Vec3::zeros(), b: Vec3::new(0.5, 0.0, 0.0) },
        0.015,
    );
    let cm = ContactModel::new(params, vec![], parts).unwrap().with_shapes(vec![shaft]);
    assert_eq!(cm.n_records(), 1);
    // body 1 lies along world x, 0.01 into the +y face; sliding along x, approaching
    let x_body = Transform::new(Mat3::identity(), Vec3::new(-0.2, 0.5 + 0.015 - 0.01, 0.1));
    let twist = Motion::new(Vec3::new(0.0, 0.0, 0.1), Vec3::new(0.05, -0.002, 0.0));
    let x_target = Transform::new(Mat3::identity(), Vec3::zeros());
    let v_target = Motion::new(Vec3::new(0.0, 0.3, 0.0), Vec3::zeros());
    let mut rec = [ContactRecord::default()];
    let mut f_robot = [Force::ZERO; 2];
    let mut f_target = Force::ZERO;
    let mem = ContactMemory::new(1);
    cm.evaluate(
        &[Transform::IDENTITY, x_body],
        &[Motion::ZERO, twist],
        &x_target,
        &v_target,
        &mem,
        &mut rec,
        &mut f_robot,
        &mut f_target,
    );
    let r = rec[0];
    assert!(r.in_contact && (r.gap + 0.01).abs() < 1e-9, "{r:?}");
    assert_eq!(f_robot[0], Force::ZERO);
    let sum = (f_robot[1] + f_target).to_vector();
    let scale = f_target.to_vector().amax();
    assert!(scale > 1.0 && sum.amax() <= 1e-12 * scale, "{sum:?} vs {scale}");
    // linear law: k delta + c delta_dot with delta = 0.01 m
    assert!((r.normal_force - (1e4 * 0.01 + 50.0 * r.penetration_rate)).abs() < 1e-9, "{r:?}");
    assert!((r.normal - Vec3::y()).norm() < 1e-12);
    // the moment is that of the force at the contact point (on the face y = 0.5)
    assert!((r.point.y - 0.5).abs() < 1e-12);
    let f = r.force_on_tip();
    let expect = Force::from_point_force(&r.point, &f);
    assert!((f_robot[1].to_vector() - expect.to_vector()).amax() < 1e-12 * scale);
    assert!(r.friction_force.norm() > 0.0 && r.friction_force.norm() <= 0.3 * r.normal_force * (1.0 + 1e-12));
}

/// A random shape on a body: capsule, rounded disc or box, in the body frame.
fn rand_shape(rng: &mut Rng, kind: usize) -> Shape {
    let c = rand_vec(rng, 0.3);
    let r = rng.range(0.0, 0.1);
    let core = match kind {
        0 => {
            let d = rng.unit_vector() * rng.range(0.0, 2.0);
            Core::Segment { a: c - d * 0.5, b: c + d * 0.5 }
        }
        1 => Shape::disc_core(c, rng.unit_vector(), rng.range(0.0, 0.6)),
        _ => Core::Cuboid {
            center: c,
            half: Vec3::new(rng.range(0.01, 0.5), rng.range(0.01, 0.5), rng.range(0.01, 0.5)),
        },
    };
    Shape::new(ShapeId::Base, 0, core, if kind == 2 { 0.0 } else { r })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn broad_phase_never_skips_a_contact(seed in any::<u64>(), kind in 0usize..3) {
        let mut rng = Rng::new(seed);
        let shape = rand_shape(&mut rng, kind);
        let part = Part { center: rand_vec(&mut rng, 0.5), solid: rand_solid(&mut rng) };
        let x_target = Transform::new(rng.rotation(), rand_vec(&mut rng, 0.3));
        let x_body = Transform::new(rng.rotation(), rand_vec(&mut rng, 1.0));
        let world_from_part = x_target.compose(&Transform::from_translation(part.center));
        let core = shape.core.to_world(&x_body);
        let exact = shape_solid(&core, shape.radius, &world_from_part, &part.solid);
        let c_target = x_target.act_inv_point(&x_body.act_point(&shape.bound_center));
        let bp = broad_phase(&shape, &c_target, &x_target.rot, &x_body.rot, &part, solid_bound(&part.solid));
        let lower = match bp {
            Ok(lb) => lb,
            Err(lb) => {
                prop_assert!(lb > 0.0);
                prop_assert!(exact.gap >= 0.0, "skipped a contact: {exact:?}");
                lb
            }
        };
        // the bound is a lower bound of the exact gap (to the narrow phase's 0.5e-9 m)
        prop_assert!(lower <= exact.gap + 1e-9, "lower bound {lower} above the gap {}", exact.gap);
        // the broad phase's point query agrees with the independent signed distance
        let p = rand_vec(&mut rng, 1.5);
        prop_assert!((sdf_local(&p, &part.solid).0 - sdf_local_ref(&p, &part.solid)).abs() < 1e-12);
        prop_assert!((point_sdf(&p, &world_from_part, &part.solid).gap - sdf(&p, &world_from_part, &part.solid)).abs() < 1e-12);
    }
}

#[test]
fn validation_names_the_field() {
    let ok = CollisionParams::default();
    ok.validate(0.025, 0.2).unwrap();
    let field = |c: CollisionParams, tip: f64| match c.validate(tip, 0.2) {
        Err(Error::InvalidParameter { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    for (f, c) in [
        ("collision.finger_radius", CollisionParams { finger_radius: f64::NAN, ..ok }),
        ("collision.link_radius", CollisionParams { link_radius: -1.0, ..ok }),
        ("collision.palm_radius", CollisionParams { palm_radius: 0.0, ..ok }),
        ("collision.palm_thickness", CollisionParams { palm_thickness: f64::INFINITY, ..ok }),
        ("collision.wheel_thickness", CollisionParams { wheel_thickness: -0.1, ..ok }),
        ("collision.palm_thickness", CollisionParams { palm_thickness: 0.3, ..ok }),
        ("collision.wheel_thickness", CollisionParams { wheel_thickness: 0.5, ..ok }),
    ] {
        assert_eq!(field(c, 0.025), f);
    }
    // the shaft must be thinner than the tip
    assert_eq!(field(CollisionParams { finger_radius: 0.03, ..ok }, 0.025), "collision.finger_radius");
    // through a scenario, and the scenario parser names the table's fields
    let mut sc = detumble::sim::Scenario::default();
    sc.collision.link_radius = 0.0;
    match sc.validate() {
        Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "collision.link_radius"),
        other => panic!("{other:?}"),
    }
    let e = detumble::sim::parse::parse_scenario("[collision]\nlink_radus = 0.1\n", "x.toml", &[]).unwrap_err();
    assert!(e.to_string().contains("link_radus"), "{e}");
}

/// The property test's distribution is not vacuous: of 3,000 seeded cases of the same
/// generator, at least 10 % touch and at least 10 % are skipped by the broad phase.
#[test]
fn broad_phase_cases_cover_contacts_and_skips() {
    let mut rng = Rng::new(77);
    let (mut touching, mut skipped) = (0, 0);
    for case in 0..3000 {
        let shape = rand_shape(&mut rng, case % 3);
        let part = Part { center: rand_vec(&mut rng, 0.5), solid: rand_solid(&mut rng) };
        let x_target = Transform::new(rng.rotation(), rand_vec(&mut rng, 0.3));
        let x_body = Transform::new(rng.rotation(), rand_vec(&mut rng, 1.0));
        let world_from_part = x_target.compose(&Transform::from_translation(part.center));
        let exact = shape_solid(&shape.core.to_world(&x_body), shape.radius, &world_from_part, &part.solid);
        let c_target = x_target.act_inv_point(&x_body.act_point(&shape.bound_center));
        let bp = broad_phase(&shape, &c_target, &x_target.rot, &x_body.rot, &part, solid_bound(&part.solid));
        touching += usize::from(exact.gap < 0.0);
        skipped += usize::from(bp.is_err());
        assert!(bp.is_ok() || exact.gap >= 0.0, "case {case}: skipped a contact");
    }
    println!("{touching} touching, {skipped} skipped of 3000");
    assert!(touching >= 300 && skipped >= 300, "{touching} touching, {skipped} skipped");
}

/// The narrow phase's 1-D searches end on any geometry, however far from the origin or however
/// large: cores whose bracket cannot shrink to the tolerance (adjacent floats further apart than
/// 1e-9 m) used to spin forever (found by `fuzz_parsers::hostile_overrides_never_panic`). The
/// result must come back, and where the sizes are finite the gap must be finite too.
#[test]
fn the_searches_end_on_huge_and_far_geometry() {
    let solid = Solid::Box { half: Vec3::new(0.5, 0.4, 0.3) };
    let cases = [
        (seg(Vec3::new(-1e150, 0.2, 2.0), Vec3::new(1e150, -0.1, 2.0)), Transform::IDENTITY),
        (
            seg(Vec3::new(-3.0, 0.0, 1.0), Vec3::new(4.0, 0.5, 1.0)),
            Transform::from_translation(Vec3::new(1e12, 0.0, 0.0)),
        ),
        (
            WorldCore::Disc { center: Vec3::new(0.0, 0.0, 5.0), u: Vec3::x(), w: Vec3::y(), radius: 1e100 },
            Transform::IDENTITY,
        ),
        (
            WorldCore::Disc { center: Vec3::new(1e15, 0.0, 5.0), u: Vec3::x(), w: Vec3::y(), radius: 2.0 },
            Transform::IDENTITY,
        ),
        (seg(Vec3::new(f64::INFINITY, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)), Transform::IDENTITY),
        (seg(Vec3::new(f64::NAN, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)), Transform::IDENTITY),
    ];
    for (k, (core, x)) in cases.iter().enumerate() {
        let p = core_min(core, x, &solid);
        if k < 4 {
            assert!(p.gap.is_finite(), "case {k}: gap {}", p.gap);
        }
    }
}
