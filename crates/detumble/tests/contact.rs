//! Contact module (`detumble::contact`): detection, normal laws, friction, wrenches, memory.
//!
//! Every check below can fail on a plausible bug (wrong sign, wrong frame, wrong point of
//! application, wrong law); tolerances are stated next to each assertion. Summary:
//!
//! 1. **Newton's third law** (2000 random poses/twists/laws, 4 tips on 3 of 4 robot bodies, a
//!    main box and a panel): the robot wrenches plus the target wrench sum to zero about the
//!    world origin and about a random point `c` (moments `ang - c x lin`), and each body's wrench
//!    is the sum of `p x F, F` of its tips; 1e-12 relative to `sum |F| (1 + |p| + |c|)`
//!    (the sums are a handful of products of O(1) numbers: rounding ~1e-16).
//! 2. **Normal laws**: a tip at rest pressed `d` = 1 mm into a face gets `k d` (linear) and
//!    `k d^n` (Hunt-Crossley) to 1e-12 relative (the penetration is a difference of O(1) m
//!    coordinates, rounded to ~1e-16 m = 1e-13 of `d`), 1e-10 on a rotated target 6 m away;
//!    nothing (force, friction, wrench) when separated; zero when the damper would pull
//!    (linear `k d + c d' < 0`, Hunt-Crossley `1 + 1.5 (1 - e) d' / v0 < 0`) and the exact law
//!    otherwise; the memory latches the impact speed and clears on separation.
//! 3. **Friction**: on 4000 random states the friction is tangent, opposes and is parallel to
//!    the slip (regularized: `sin` of the angle <= 1e-12), has magnitude `mu F_n tanh(|v|/v_s)`
//!    and stays in the cone `mu_max F_n` (1e-12 slack); stick-slip slipping samples carry
//!    exactly `mu_k F_n`. A target spinning at 0.35 rad/s about the normal of the face a
//!    resting tip presses at radius `r` receives the torque `-mu F_n r tanh(omega r / v_s)`
//!    about its spin axis through its centre (1e-12 relative + 1e-14 m of lever-arm rounding;
//!    the force acts at the surface point, so there is no penetration moment arm), which
//!    brakes the spin (negative power).
//! 4. **Hunt-Crossley drop**: a free ball (one-body `Joint::Free` model, ABA) falls at 0.1 m/s
//!    onto a fixed, rotated cube; classical RK4 written here at dt = 1e-5 s recomputes the
//!    contact wrench at every stage (the library's `Rk4::step` holds `f_ext` over a step, which
//!    is first order in the force; it is checked separately). The measured `v_out / v_in`
//!    matches the law's own first integral `a - ln(1 + a) = -x - ln(1 - x)` to 1e-9, and the
//!    parameter `e` to 2 % for e = 0.5, 0.8 and 0.95. (With the classical first-order damping
//!    `1.5 (1 - e) / v0` it rebounded at 0.6630, 0.8329 and 0.9524; the library now solves the
//!    exact factor a(e).)
//! 5. **No energy creation**: a spinning ball bouncing between two walls 2 mm away (linear with
//!    and without damping, Hunt-Crossley e = 0.8 and 1, regularized and stick-slip friction):
//!    kinetic plus spring energy never rises above its running minimum by more than the RK4
//!    error of the step holding a force kink, `4 * 0.042 (k / m) v^(n-1) dt^(n+1)` of E0
//!    (1.7e-7 linear, 2.4e-9 Hunt-Crossley at dt = 1e-5 s; halving dt must shrink it by 3x).
//! 6. **Detection**: `detect::sphere_box` against a brute-force minimum over the six face
//!    rectangles on 10,000 seeded poses (inside, face, edge and corner regions each >= 500):
//!    gap and point to 1e-12 m, normal to 1e-12 + 1e-14 m / distance (a direction from a
//!    difference vector); near-ties within 1e-9 m are skipped. Also through `evaluate` with an
//!    offset box on a target.
//! 7. **Stick-slip**: a 0.1 kg tip held at F_n = 10 N and pulled by T: it holds at `T / k_t`
//!    (1 %) for T = 0.3 and 0.7 mu_s F_n, and for T = 1.2 mu_s F_n breaks away and slides with
//!    acceleration `(T - mu_k F_n) / m` (1e-9). Driven at a constant slip speed, the law
//!    re-stuck after every slip and averaged (mu_s + mu_k) / 2 F_n before the slipping state was kept
//!    in the contact memory (fixed; the test guards it).
//! 8. **Validation**: each bad parameter gives `Error::InvalidParameter` whose field and
//!    `Display` name it (`contact.normal.stiffness`, `contact.friction.mu`, `tips[1].radius`).
//!
//! Also: panels built by `TargetParams` are contact boxes (`target_part` 1 and 2), and `Target::parts` lists them.
//!
//! Run with `--nocapture` for the measured values.

use detumble::configuration::{configuration_rate, normalize};
use detumble::contact::{
    detect, ContactMemory, ContactModel, ContactParams, ContactRecord, FrictionLaw, NormalLaw, Tip,
};
use detumble::dynamics::Rk4;
use detumble::dynamics::{aba, forward_kinematics, Data};
use detumble::math::so3::{axis_angle, quat_to_matrix};
use detumble::math::{Force, Mat3, Motion, SpatialInertia, Transform, Vec3};
use detumble::model::random::Rng;
use detumble::model::Joint;
use detumble::target::{Panel, Part, Solid, TargetParams};
use detumble::{Error, Model, ModelBuilder};

// ---------------------------------------------------------------------------------------------
// helpers
// ---------------------------------------------------------------------------------------------

fn rand_vec(rng: &mut Rng, s: f64) -> Vec3 {
    Vec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s))
}

fn rand_pose(rng: &mut Rng, s: f64) -> Transform {
    Transform::new(rng.rotation(), rand_vec(rng, s))
}

fn rand_twist(rng: &mut Rng, w: f64, v: f64) -> Motion {
    Motion::new(rand_vec(rng, w), rand_vec(rng, v))
}

const LINEAR: NormalLaw = NormalLaw::Linear { stiffness: 1e4, damping: 50.0 };
const NO_FRICTION: FrictionLaw = FrictionLaw::Regularized { mu: 0.0, speed: 1e-3 };

fn hunt_crossley(e: f64) -> NormalLaw {
    NormalLaw::HuntCrossley { stiffness: 1e5, exponent: 1.5, restitution: e, reference_speed: 1e-3 }
}

fn params(normal: NormalLaw, friction: FrictionLaw) -> ContactParams {
    ContactParams { normal, friction }
}

/// A contact model with one tip of radius `radius` at the origin of robot body 0.
fn one_tip(p: ContactParams, radius: f64, boxes: Vec<Part>) -> ContactModel {
    ContactModel::new(p, vec![Tip { body: 0, center_body: Vec3::zeros(), radius }], boxes).unwrap()
}

fn cube(half: f64) -> Vec<Part> {
    vec![Part::cuboid(Vec3::zeros(), Vec3::repeat(half))]
}

/// Result of evaluating a one-tip model once.
struct Eval {
    rec: ContactRecord,
    f_robot: Force,
    f_target: Force,
}

/// Evaluates a one-tip model with the tip's body at `x_tip` moving with body twist `v_tip`.
fn eval_one(
    cm: &ContactModel,
    x_tip: &Transform,
    v_tip: &Motion,
    x_target: &Transform,
    v_target: &Motion,
    memory: &ContactMemory,
) -> Eval {
    let mut rec = [ContactRecord::default()];
    let mut f_robot = [Force::ZERO];
    let mut f_target = Force::ZERO;
    cm.evaluate(&[*x_tip], &[*v_tip], x_target, v_target, memory, &mut rec, &mut f_robot, &mut f_target);
    Eval { rec: rec[0], f_robot: f_robot[0], f_target }
}

/// Elastic potential of the spring part of a normal law at penetration `delta` [J].
fn potential(law: &NormalLaw, delta: f64) -> f64 {
    if delta <= 0.0 {
        return 0.0;
    }
    match *law {
        NormalLaw::Linear { stiffness, .. } => 0.5 * stiffness * delta * delta,
        NormalLaw::HuntCrossley { stiffness, exponent, .. } => {
            stiffness * delta.powf(exponent + 1.0) / (exponent + 1.0)
        }
    }
}

// --- a free rigid ball integrated by RK4 with the contact force recomputed at every stage ----

/// A one-body model with a free joint: a solid ball of `mass` [kg] and `radius` [m].
fn ball(mass: f64, radius: f64) -> Model {
    let i = 0.4 * mass * radius * radius;
    let mut b = ModelBuilder::new("ball");
    b.add_body(
        "ball",
        None,
        "ball_free",
        Joint::Free,
        Transform::IDENTITY,
        SpatialInertia::from_com(mass, Vec3::zeros(), Mat3::identity() * i),
    );
    b.build().unwrap()
}

/// The (non-integrated) target: contact model, fixed pose and twist.
struct Scene {
    cm: ContactModel,
    x_target: Transform,
    v_target: Motion,
}

/// Contact wrenches on the robot bodies at `(q, v)` (also leaves the kinematics of that state in
/// `data` and the records in `records`).
fn contact_forces(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    memory: &ContactMemory,
    q: &[f64],
    v: &[f64],
    records: &mut [ContactRecord],
    f: &mut [Force],
) {
    forward_kinematics(model, data, q, Some(v), None);
    f.fill(Force::ZERO);
    let mut f_target = Force::ZERO;
    scene.cm.evaluate(
        &data.world_from_body,
        &data.v,
        &scene.x_target,
        &scene.v_target,
        memory,
        records,
        f,
        &mut f_target,
    );
}

/// One classical RK4 step of `dt` with the contact wrench recomputed at each of the four stages
/// (the memory is held over the step, as the module prescribes), followed by the evaluation of
/// the end state (records, kinematics in `data`) and `advance_memory`.
#[allow(clippy::too_many_arguments)]
fn rk4_step(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    memory: &mut ContactMemory,
    q: &mut [f64],
    v: &mut [f64],
    records: &mut [ContactRecord],
    dt: f64,
) {
    const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
    let (nq, nv) = (model.nq(), model.nv());
    let tau = vec![0.0; nv];
    let mut f = vec![Force::ZERO; model.nb()];
    let mut kq = vec![vec![0.0; nq]; 4];
    let mut kv = vec![vec![0.0; nv]; 4];
    let mut qs = q.to_vec();
    let mut vs = v.to_vec();
    for s in 0..4 {
        if s > 0 {
            for k in 0..nq {
                qs[k] = q[k] + C[s] * dt * kq[s - 1][k];
            }
            for k in 0..nv {
                vs[k] = v[k] + C[s] * dt * kv[s - 1][k];
            }
        }
        contact_forces(model, data, scene, memory, &qs, &vs, records, &mut f);
        configuration_rate(model, &qs, &vs, &mut kq[s]);
        let a = aba(model, data, &qs, &vs, &tau, Some(&f));
        kv[s].copy_from_slice(a.as_slice());
    }
    for k in 0..nq {
        q[k] += dt / 6.0 * (kq[0][k] + 2.0 * kq[1][k] + 2.0 * kq[2][k] + kq[3][k]);
    }
    for k in 0..nv {
        v[k] += dt / 6.0 * (kv[0][k] + 2.0 * kv[1][k] + 2.0 * kv[2][k] + kv[3][k]);
    }
    normalize(model, q);
    contact_forces(model, data, scene, memory, q, v, records, &mut f);
    scene.cm.advance_memory(records, memory, dt);
}

/// Initial `(q, v)` of the ball: centre at `p` [m], identity attitude, world velocity `vel`
/// [m/s], angular velocity `w` [rad/s] (body = world axes at t = 0).
fn ball_state(p: Vec3, vel: Vec3, w: Vec3) -> (Vec<f64>, Vec<f64>) {
    (vec![p.x, p.y, p.z, 1.0, 0.0, 0.0, 0.0], vec![w.x, w.y, w.z, vel.x, vel.y, vel.z])
}

// ---------------------------------------------------------------------------------------------
// 1. Newton's third law
// ---------------------------------------------------------------------------------------------

/// A point in the target frame at a signed distance in `[-0.6 r, 0.2 r]` of a random face of
/// `bx` measured from the sphere surface of radius `r`, over 95 % of that face.
fn point_near_box(rng: &mut Rng, bx: &Part, r: f64) -> Vec3 {
    let Solid::Box { half } = bx.solid else { unreachable!("a box part") };
    let i = rng.below(3);
    let s = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    let mut p = Vec3::zeros();
    for j in 0..3 {
        p[j] =
            if j == i { s * (half[j] + r + rng.range(-0.6, 0.2) * r) } else { 0.95 * rng.range(-1.0, 1.0) * half[j] };
    }
    bx.center + p
}

#[test]
fn newtons_third_law_holds_about_every_point() {
    let mut rng = Rng::new(0xC0_47AC7);
    let boxes = vec![
        Part::cuboid(Vec3::zeros(), Vec3::new(0.5, 0.4, 0.3)),
        Part::cuboid(Vec3::new(1.2, 0.0, 0.05), Vec3::new(0.6, 0.01, 0.25)),
    ];
    // four tips: two on body 0, one on body 2, one on body 3; body 1 carries none
    let tip_bodies = [0usize, 0, 2, 3];
    let nb = 4;
    let (mut contacts, mut worst, mut worst_c, mut worst_body) = (0usize, 0.0f64, 0.0f64, 0.0f64);
    for trial in 0..2000 {
        let normal = if trial % 2 == 0 { LINEAR } else { hunt_crossley(rng.range(0.3, 1.0)) };
        let friction = if trial % 4 < 2 {
            FrictionLaw::Regularized { mu: rng.range(0.0, 1.0), speed: 1e-3 }
        } else {
            FrictionLaw::StickSlip {
                mu_static: 0.6,
                mu_kinetic: 0.4,
                stiffness: 1e3,
                damping: 5.0,
                restick_speed: 1e-4,
            }
        };
        let x_target = rand_pose(&mut rng, 3.0);
        let v_target = rand_twist(&mut rng, 1.0, 1.0);
        let robot_x: Vec<Transform> = (0..nb).map(|_| rand_pose(&mut rng, 3.0)).collect();
        let robot_v: Vec<Motion> = (0..nb).map(|_| rand_twist(&mut rng, 1.0, 1.0)).collect();
        let tips: Vec<Tip> = tip_bodies
            .iter()
            .map(|&b| {
                let radius = rng.range(0.005, 0.05);
                let bx = boxes[rng.below(boxes.len())];
                let c_world = x_target.act_point(&point_near_box(&mut rng, &bx, radius));
                Tip { body: b, center_body: robot_x[b].act_inv_point(&c_world), radius }
            })
            .collect();
        let n = tips.len();
        let cm = ContactModel::new(params(normal, friction), tips, boxes.clone()).unwrap();
        let mut memory = ContactMemory::new(n);
        for k in 0..n {
            memory.impact_speed[k] = if rng.uniform() < 0.5 { 0.0 } else { rng.range(0.01, 1.0) };
            memory.deflection[k] = rand_vec(&mut rng, 2e-3);
        }
        let mut records = vec![ContactRecord::default(); n];
        let mut f_robot = vec![Force::ZERO; nb];
        let mut f_target = Force::ZERO;
        cm.evaluate(&robot_x, &robot_v, &x_target, &v_target, &memory, &mut records, &mut f_robot, &mut f_target);

        // moments about a random point c: ang - c x lin
        let c = rand_vec(&mut rng, 10.0);
        let about_c = |f: &Force| Transform::from_translation(c).act_inv_force(f);
        let mut sum = f_target;
        let mut sum_c = about_c(&f_target);
        for f in &f_robot {
            sum += *f;
            sum_c += about_c(f);
        }
        // force scale: sum over tips of |F| (1 + |p|) (and + |c| about c)
        let mut scale = 0.0;
        let mut scale_c = 0.0;
        let mut expected = vec![Force::ZERO; nb];
        for (tip, rec) in cm.tips.iter().zip(&records) {
            let f = rec.force_on_tip();
            assert!(rec.normal_force >= 0.0);
            if !rec.in_contact {
                assert_eq!(f, Vec3::zeros(), "separated tip carries a force: {rec:?}");
                continue;
            }
            if rec.normal_force > 0.0 {
                contacts += 1;
            }
            scale += f.norm() * (1.0 + rec.point.norm());
            scale_c += f.norm() * (1.0 + rec.point.norm() + c.norm());
            expected[tip.body] += Force::new(rec.point.cross(&f), f);
        }
        assert_eq!(f_robot[1], Force::ZERO, "a body without tips received a wrench");
        if scale == 0.0 {
            continue;
        }
        let e = sum.amax() / scale;
        let ec = sum_c.amax() / scale_c;
        assert!(e <= 1e-12, "trial {trial}: wrench sum about the origin {sum:?} (scale {scale})");
        assert!(ec <= 1e-12, "trial {trial}: wrench sum about {c:?}: {sum_c:?} (scale {scale_c})");
        for b in 0..nb {
            let eb = (f_robot[b] - expected[b]).amax() / scale;
            assert!(
                eb <= 1e-12,
                "trial {trial}: body {b} wrench {:?} != sum of point forces {:?}",
                f_robot[b],
                expected[b]
            );
            worst_body = worst_body.max(eb);
        }
        worst = worst.max(e);
        worst_c = worst_c.max(ec);
    }
    println!("third law: {contacts} loaded contacts; worst relative sum {worst:.1e} (origin), {worst_c:.1e} (random point), per-body {worst_body:.1e}");
    assert!(contacts > 3000, "only {contacts} loaded contacts in 8000 tip samples");
}

// ---------------------------------------------------------------------------------------------
// 2. Normal laws at rest, separated, receding; memory
// ---------------------------------------------------------------------------------------------

/// Half-extents of the box used for the face tests, and the tip radius.
const HALF: [f64; 3] = [0.5, 0.4, 0.3];
const RADIUS: f64 = 0.02;

/// Tip pose with its centre at height `RADIUS - d` above the `+y` face at `(x, z)` (axis-aligned
/// box at the origin).
fn above_top_face(x: f64, z: f64, d: f64) -> Transform {
    Transform::from_translation(Vec3::new(x, HALF[1] + RADIUS - d, z))
}

fn face_box() -> Vec<Part> {
    vec![Part::cuboid(Vec3::zeros(), Vec3::from(HALF))]
}

#[test]
fn static_penetration_gives_k_delta_and_k_delta_n() {
    let d = 1e-3;
    let x = above_top_face(0.1, -0.05, d);
    let rest = Motion::ZERO;
    let mem = ContactMemory::new(1);
    let cases = [
        (LINEAR, 1e4 * d),
        (hunt_crossley(0.7), 1e5 * d.powf(1.5)),
        (NormalLaw::HuntCrossley { stiffness: 3e4, exponent: 1.0, restitution: 0.3, reference_speed: 0.05 }, 3e4 * d),
    ];
    for friction in [
        FrictionLaw::default(),
        FrictionLaw::StickSlip { mu_static: 0.5, mu_kinetic: 0.3, stiffness: 1e3, damping: 5.0, restick_speed: 1e-4 },
    ] {
        for (law, expected) in cases {
            let cm = one_tip(params(law, friction), RADIUS, face_box());
            let ev = eval_one(&cm, &x, &rest, &Transform::IDENTITY, &Motion::ZERO, &mem);
            let r = &ev.rec;
            assert!(r.in_contact);
            // the penetration is formed as (0.4 + 0.02 - 1e-3) - 0.4 - 0.02: rounding of
            // ~1e-16 m on 1e-3 m, i.e. 1e-13 relative, times the exponent 1.5
            assert!((r.gap + d).abs() <= 1e-12 * d, "{law:?}: gap {}", r.gap);
            assert!(
                (r.normal_force - expected).abs() <= 1e-12 * expected,
                "{law:?}: F_n {} != {expected}",
                r.normal_force
            );
            assert_eq!(r.normal, Vec3::new(0.0, 1.0, 0.0));
            assert!((r.point - Vec3::new(0.1, 0.4, -0.05)).norm() <= 1e-15);
            assert_eq!(r.penetration_rate, 0.0);
            assert_eq!(r.friction_force, Vec3::zeros(), "{friction:?}: friction at rest with no deflection");
            assert!(!r.slipping);
            // wrenches: F_n n applied at the point, and its opposite on the target
            let f = Vec3::new(0.0, r.normal_force, 0.0);
            assert_eq!(ev.f_robot, Force::new(r.point.cross(&f), f));
            assert_eq!(ev.f_target, -ev.f_robot);
        }
    }
    // same geometry on a rotated target far from the origin: coordinates of ~6 m are rounded to
    // ~1e-15 m, so the penetration (1e-3 m) is exact to ~1e-12 relative; allow 1e-10
    let mut rng = Rng::new(7);
    for _ in 0..100 {
        let xt = Transform::new(rng.rotation(), Vec3::new(6.0, 0.0, 0.0) + rand_vec(&mut rng, 1.0));
        let local = Vec3::new(rng.range(-0.45, 0.45), HALF[1] + RADIUS - d, rng.range(-0.25, 0.25));
        let x = Transform::new(rng.rotation(), xt.act_point(&local));
        for (law, expected) in cases {
            let cm = one_tip(params(law, FrictionLaw::default()), RADIUS, face_box());
            let ev = eval_one(&cm, &x, &Motion::ZERO, &xt, &Motion::ZERO, &mem);
            assert!(
                (ev.rec.normal_force - expected).abs() <= 1e-10 * expected,
                "{law:?}: {} != {expected}",
                ev.rec.normal_force
            );
            assert!((ev.rec.normal - xt.rot * Vec3::y()).norm() <= 1e-15);
        }
    }
}

#[test]
fn separated_tip_gets_nothing_and_wrenches_are_added() {
    // prefilled wrench arrays: evaluate adds, so a separated tip must leave them bit-identical
    let pre_r = Force::new(Vec3::new(1.0, -2.0, 3.0), Vec3::new(0.5, 0.25, -4.0));
    let pre_t = Force::new(Vec3::new(-7.0, 0.125, 2.0), Vec3::new(1.5, -0.75, 0.0));
    let mut mem = ContactMemory::new(1);
    mem.impact_speed[0] = 0.3;
    mem.deflection[0] = Vec3::new(1e-3, 0.0, -2e-3);
    let sliding = Motion::new(Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.3, -0.2, 0.1));
    for law in [LINEAR, hunt_crossley(0.5)] {
        for friction in [
            FrictionLaw::default(),
            FrictionLaw::StickSlip {
                mu_static: 0.5,
                mu_kinetic: 0.3,
                stiffness: 1e3,
                damping: 5.0,
                restick_speed: 1e-4,
            },
        ] {
            let cm = one_tip(params(law, friction), RADIUS, face_box());
            for gap in [1e-4, 1e-9, 0.0] {
                let x = above_top_face(0.1, 0.1, -gap);
                let mut rec = [ContactRecord::default()];
                let (mut fr, mut ft) = ([pre_r], pre_t);
                cm.evaluate(&[x], &[sliding], &Transform::IDENTITY, &Motion::ZERO, &mem, &mut rec, &mut fr, &mut ft);
                assert!(!rec[0].in_contact, "gap {gap}: {:?}", rec[0]);
                assert!(rec[0].gap >= 0.0 && (rec[0].gap - gap).abs() <= 1e-15);
                assert_eq!(rec[0].normal_force, 0.0);
                assert_eq!(rec[0].friction_force, Vec3::zeros());
                assert_eq!((fr[0], ft), (pre_r, pre_t), "a separated tip changed the wrenches");
            }
            // in contact, the increments are the point force and its opposite
            let x = above_top_face(0.1, 0.1, 1e-3);
            let mut rec = [ContactRecord::default()];
            let (mut fr, mut ft) = ([pre_r], pre_t);
            cm.evaluate(&[x], &[Motion::ZERO], &Transform::IDENTITY, &Motion::ZERO, &mem, &mut rec, &mut fr, &mut ft);
            let f = rec[0].force_on_tip();
            assert!(f.norm() > 1.0);
            let w = Force::new(rec[0].point.cross(&f), f);
            assert!((fr[0] - pre_r - w).amax() <= 1e-14 * (1.0 + w.amax()));
            assert!((ft - pre_t + w).amax() <= 1e-14 * (1.0 + w.amax()));
        }
    }
}

#[test]
fn normal_force_never_pulls_while_receding() {
    let d = 1e-3; // k d = 10 N for the linear law
    let x = above_top_face(0.0, 0.0, d);
    let mem0 = ContactMemory::new(1);
    // tip velocities: receding along +y at `vr`, plus sliding along x (friction must follow F_n)
    let twist = |vr: f64| Motion::new(Vec3::zeros(), Vec3::new(0.2, vr, 0.0));
    let lin = one_tip(params(LINEAR, FrictionLaw::default()), RADIUS, face_box());
    // k d + c ddot = 10 - 50 * 0.5 < 0: zero, and no friction
    let ev = eval_one(&lin, &x, &twist(0.5), &Transform::IDENTITY, &Motion::ZERO, &mem0);
    assert!(ev.rec.in_contact);
    assert_eq!(ev.rec.penetration_rate, -0.5);
    assert_eq!(ev.rec.normal_force, 0.0);
    assert_eq!(ev.rec.friction_force, Vec3::zeros());
    assert_eq!(ev.f_robot, Force::ZERO);
    assert_eq!(ev.f_target, Force::ZERO);
    // the damper's limit: exactly at k d + c ddot = 0 (ddot = -0.2) still zero
    let ev = eval_one(&lin, &x, &twist(0.2), &Transform::IDENTITY, &Motion::ZERO, &mem0);
    assert!(ev.rec.normal_force.abs() <= 1e-12 * 10.0);
    // receding slowly: 10 - 50 * 0.1 = 5 N; approaching: 10 + 5 = 15 N
    for (vr, f) in [(0.1, 5.0), (-0.1, 15.0)] {
        let ev = eval_one(&lin, &x, &twist(vr), &Transform::IDENTITY, &Motion::ZERO, &mem0);
        assert!((ev.rec.normal_force - f).abs() <= 1e-12 * f, "vr {vr}: {} != {f}", ev.rec.normal_force);
    }

    // Hunt-Crossley, e = 0.5 (a(e) = 1.4328), impact speed 0.2 m/s: F = k d^1.5 (1 + a ddot / 0.2)
    let hc = one_tip(params(hunt_crossley(0.5), FrictionLaw::default()), RADIUS, face_box());
    let a = hunt_crossley(0.5).damping_factor();
    assert!((a - 1.4328).abs() < 1e-4, "a(0.5) = {a}");
    let kd = 1e5 * d.powf(1.5);
    let mut mem = ContactMemory::new(1);
    mem.impact_speed[0] = 0.2;
    for (vr, factor) in [(0.5, 0.0), (0.3, 0.0), (0.1, 1.0 - a * 0.5), (0.0, 1.0), (-0.1, 1.0 + a * 0.5)] {
        let ev = eval_one(&hc, &x, &twist(vr), &Transform::IDENTITY, &Motion::ZERO, &mem);
        let f = kd * factor;
        assert!((ev.rec.normal_force - f).abs() <= 1e-12 * kd, "vr {vr}: {} != {f}", ev.rec.normal_force);
        if factor == 0.0 {
            assert_eq!(ev.rec.normal_force, 0.0);
            assert_eq!(ev.rec.friction_force, Vec3::zeros());
            assert_eq!(ev.f_robot, Force::ZERO);
        }
    }
    // a contact beginning now (no memory) uses the current approach speed as v0:
    // 1 + a * 0.1 / 0.1 = 1 + a; one beginning at rest uses the reference speed (1 + 0 = 1)
    let ev = eval_one(&hc, &x, &twist(-0.1), &Transform::IDENTITY, &Motion::ZERO, &mem0);
    assert!((ev.rec.normal_force - (1.0 + a) * kd).abs() <= 1e-12 * kd);
}

#[test]
fn memory_latches_the_impact_speed_and_clears_on_separation() {
    let cm = one_tip(
        params(
            hunt_crossley(0.5),
            FrictionLaw::StickSlip {
                mu_static: 0.5,
                mu_kinetic: 0.3,
                stiffness: 1e3,
                damping: 0.0,
                restick_speed: 1e-4,
            },
        ),
        RADIUS,
        face_box(),
    );
    let mut mem = ContactMemory::new(1);
    let approach = Motion::new(Vec3::zeros(), Vec3::new(0.01, -0.25, 0.0));
    let ev = eval_one(&cm, &above_top_face(0.0, 0.0, 1e-4), &approach, &Transform::IDENTITY, &Motion::ZERO, &mem);
    cm.advance_memory(&[ev.rec], &mut mem, 1e-3);
    assert_eq!(mem.impact_speed[0], 0.25);
    // sticking: the deflection integrates the slip velocity (0.01 m/s for 1 ms)
    assert!((mem.deflection[0] - Vec3::new(1e-5, 0.0, 0.0)).norm() <= 1e-18);
    // a slower state later in the same contact keeps the latched speed
    let slower = Motion::new(Vec3::zeros(), Vec3::new(0.0, -0.05, 0.0));
    let ev = eval_one(&cm, &above_top_face(0.0, 0.0, 5e-4), &slower, &Transform::IDENTITY, &Motion::ZERO, &mem);
    cm.advance_memory(&[ev.rec], &mut mem, 1e-3);
    assert_eq!(mem.impact_speed[0], 0.25);
    // separation clears everything
    let ev = eval_one(&cm, &above_top_face(0.0, 0.0, -1e-4), &slower, &Transform::IDENTITY, &Motion::ZERO, &mem);
    cm.advance_memory(&[ev.rec], &mut mem, 1e-3);
    assert_eq!(mem, ContactMemory::new(1));
}

// ---------------------------------------------------------------------------------------------
// 3. Friction: direction, cone, torque on a spinning face
// ---------------------------------------------------------------------------------------------

#[test]
fn friction_opposes_slip_and_stays_in_the_cone() {
    let mut rng = Rng::new(31);
    let box_half = Vec3::new(0.5, 0.4, 0.3);
    let boxes = vec![Part::cuboid(Vec3::new(0.1, -0.2, 0.05), box_half)];
    let (mut n_reg, mut n_stick, mut n_slip) = (0, 0, 0);
    let mut worst_dir = 0.0f64;
    for trial in 0..4000 {
        let regularized = trial % 2 == 0;
        let (friction, mu_max) = if regularized {
            let mu = rng.range(0.0, 1.0);
            (FrictionLaw::Regularized { mu, speed: 10f64.powf(rng.range(-4.0, -1.0)) }, mu)
        } else {
            let mk = rng.range(0.0, 0.8);
            let ms = mk + rng.range(0.0, 0.4);
            (
                FrictionLaw::StickSlip {
                    mu_static: ms,
                    mu_kinetic: mk,
                    stiffness: 1e3,
                    damping: rng.range(0.0, 20.0),
                    restick_speed: 1e-4,
                },
                ms,
            )
        };
        let law = if trial % 3 == 0 { LINEAR } else { hunt_crossley(rng.range(0.2, 1.0)) };
        let cm = one_tip(params(law, friction), RADIUS, boxes.clone());
        let xt = rand_pose(&mut rng, 5.0);
        let vt = rand_twist(&mut rng, 1.0, 0.5);
        // tip centre pressed into the +y face, speeds over four decades
        let local = boxes[0].center
            + Vec3::new(rng.range(-0.45, 0.45), box_half.y + RADIUS - rng.range(1e-5, 2e-3), rng.range(-0.25, 0.25));
        let x = Transform::new(rng.rotation(), xt.act_point(&local));
        let s = 10f64.powf(rng.range(-4.0, 0.0));
        let v = rand_twist(&mut rng, s, s);
        let n = xt.rot * Vec3::y();
        let mut mem = ContactMemory::new(1);
        mem.impact_speed[0] = rng.range(0.0, 0.5);
        let z = rand_vec(&mut rng, 5e-3);
        mem.deflection[0] = z - n * z.dot(&n); // tangent, as advance_memory keeps it
        let ev = eval_one(&cm, &x, &v, &xt, &vt, &mem);
        let r = ev.rec;
        assert!(r.in_contact);
        // slip velocity, independently: material-point velocities at the contact point
        let vp_tip = x.rot * (v.lin + v.ang.cross(&x.act_inv_point(&r.point)));
        let vp_tgt = xt.rot * (vt.lin + vt.ang.cross(&xt.act_inv_point(&r.point)));
        let vrel = vp_tip - vp_tgt;
        let vscale = 1.0 + vrel.norm();
        assert!((r.slip_velocity - (vrel - n * vrel.dot(&n))).norm() <= 1e-12 * vscale);
        assert!((r.penetration_rate + vrel.dot(&n)).abs() <= 1e-12 * vscale);
        let ft = r.friction_force;
        // cone (1e-12 slack: the magnitude is mu F_n times a factor <= 1 in floating point)
        assert!(
            ft.norm() <= mu_max * r.normal_force * (1.0 + 1e-12),
            "{friction:?}: |F_t| {} > {}",
            ft.norm(),
            mu_max * r.normal_force
        );
        // tangent to the face (the slip velocity and the deflection are tangent)
        assert!(ft.dot(&n).abs() <= 1e-12 * (ft.norm() + 1e-300));
        if regularized {
            n_reg += 1;
            let vs = r.slip_velocity;
            let (mu, speed) = match friction {
                FrictionLaw::Regularized { mu, speed } => (mu, speed),
                _ => unreachable!(),
            };
            let mag = mu * r.normal_force * (vs.norm() / speed).tanh();
            assert!((ft.norm() - mag).abs() <= 1e-12 * mag.max(1e-300));
            if mag > 0.0 {
                assert!(ft.dot(&vs) < 0.0, "friction does not oppose the slip");
                let dir = ft.cross(&vs).norm() / (ft.norm() * vs.norm());
                worst_dir = worst_dir.max(dir);
                assert!(dir <= 1e-12, "friction not parallel to the slip: sin = {dir:e}");
                assert!(r.slipping);
            }
        } else if r.slipping {
            n_slip += 1;
            let mk = match friction {
                FrictionLaw::StickSlip { mu_kinetic, .. } => mu_kinetic,
                _ => unreachable!(),
            };
            assert!((ft.norm() - mk * r.normal_force).abs() <= 1e-12 * r.normal_force);
        } else {
            n_stick += 1;
        }
    }
    println!("friction: {n_reg} regularized, {n_stick} sticking, {n_slip} slipping samples; worst sin(F_t, v_t) {worst_dir:.1e}");
    assert!(n_stick > 100 && n_slip > 100);
}

#[test]
fn offset_grasp_friction_pushes_the_target_sideways() {
    // Three tips at rest at 120 deg on a circle of radius r, pressed equally into the +y face of
    // a target spinning about y at 0.35 rad/s, with the circle's centre offset by delta from the
    // spin axis. Friction on the target is -mu F_n (y x rho_i) / |rho_i| per tip
    // (rho_i = delta + r e_i); for |delta| << r the sum is -mu F / (2 r) (y x delta) with
    // F = 3 F_n: perpendicular to the offset, of size mu F |delta| / (2 r). This is the
    // mechanism that makes a frictional squeeze of a spinning target unstable in translation
    // (docs/reproduction.md). The neglected terms are O(|delta| / r) relative: tolerance
    // 2 |delta| / r.
    let (omega, mu, r) = (0.35, 0.08, 0.38);
    let cm = one_tip(params(LINEAR, FrictionLaw::Regularized { mu, speed: 1e-3 }), RADIUS, cube(0.5));
    let mut rng = Rng::new(11);
    for _ in 0..50 {
        let xt = Transform::new(rng.rotation(), Vec3::new(6.0, 0.0, 0.0) + rand_vec(&mut rng, 0.5));
        let vt = Motion::new(Vec3::new(0.0, omega, 0.0), Vec3::zeros());
        let (dmag, dphi, phase) = (rng.range(1e-4, 2e-3), rng.range(0.0, 6.3), rng.range(0.0, 6.3));
        let delta_local = Vec3::new(dmag * dphi.cos(), 0.0, dmag * dphi.sin());
        let mut f = Vec3::zeros();
        let mut f_normal = 0.0;
        for i in 0..3 {
            let phi = phase + i as f64 * std::f64::consts::TAU / 3.0;
            let local = delta_local + Vec3::new(r * phi.cos(), 0.5 + RADIUS - 1e-3, r * phi.sin());
            let x = Transform::new(Mat3::identity(), xt.act_point(&local));
            let ev = eval_one(&cm, &x, &Motion::ZERO, &xt, &vt, &ContactMemory::new(1));
            assert!(ev.rec.in_contact && ev.rec.slipping);
            f += ev.f_target.lin;
            f_normal += ev.rec.normal_force;
        }
        let y = xt.rot * Vec3::y();
        // the normal forces are along the face normal: the in-plane part is the friction
        let f = f - y * f.dot(&y);
        let delta = xt.rot * delta_local;
        let expected = -(mu * f_normal / (2.0 * r)) * y.cross(&delta);
        let err = (f - expected).norm() / expected.norm();
        assert!(err <= 2.0 * dmag / r, "offset {dmag:.1e} m: force {f:?} vs {expected:?} (rel {err:.1e})");
        // perpendicular to the offset (to the same order)
        assert!(f.dot(&delta).abs() <= 2.0 * dmag / r * f.norm() * dmag);
    }
}

#[test]
fn spinning_face_is_braked_by_mu_fn_r() {
    // target spinning about its body y axis (the face normal of its +y face) at 0.35 rad/s; tip at
    // rest in the world, pressed 1 mm into that face at radius r from the spin axis
    let omega = 0.35;
    let mu = 0.3;
    let speed = 1e-3;
    let cm = one_tip(params(LINEAR, FrictionLaw::Regularized { mu, speed }), RADIUS, cube(0.5));
    let mut rng = Rng::new(5);
    let mut worst = 0.0f64;
    for k in 0..300 {
        let xt = Transform::new(rng.rotation(), Vec3::new(6.0, 0.0, 0.0) + rand_vec(&mut rng, 0.5));
        let vt = Motion::new(Vec3::new(0.0, omega, 0.0), Vec3::zeros());
        // every third sample at a radius where |v_t| = omega r is comparable to v_s
        let r = if k % 3 == 0 { rng.range(1e-3, 1e-2) } else { rng.range(0.05, 0.45) };
        let phi = rng.range(0.0, std::f64::consts::TAU);
        let local = Vec3::new(r * phi.cos(), 0.5 + RADIUS - 1e-3, r * phi.sin());
        let x = Transform::new(rng.rotation(), xt.act_point(&local));
        let ev = eval_one(&cm, &x, &Motion::ZERO, &xt, &vt, &ContactMemory::new(1));
        let rec = ev.rec;
        assert!(rec.in_contact && rec.slipping);
        // the face moves tangentially: no penetration rate, F_n = k d (rounding 1e-12 relative)
        assert!(rec.penetration_rate.abs() <= 1e-14);
        assert!((rec.normal_force - 10.0).abs() <= 1e-10 * 10.0);
        let fnf = rec.normal_force;
        // relative velocity of the tip: minus the face's velocity omega x rho, |.| = omega r
        let axis = xt.rot * Vec3::y();
        let v_face = (axis * omega).cross(&(rec.point - xt.trans));
        assert!((rec.slip_velocity + v_face).norm() <= 1e-12);
        let ft = rec.friction_force;
        assert!(ft.dot(&rec.slip_velocity) < 0.0);
        // torque of the target's wrench about its spin axis through its centre: ang - c x lin
        let about_centre = Transform::from_translation(xt.trans).act_inv_force(&ev.f_target);
        let torque = about_centre.ang.dot(&axis);
        let expected = -mu * fnf * r * (omega * r / speed).tanh();
        // exact: the contact point lies on the face, so the normal force has no moment about
        // the axis and the friction acts at exactly r; tanh(omega r / v_s) is evaluated with
        // the same expression. Only rounding remains: 1e-12 relative, plus the ~1e-15 m rounding
        // of the ~6 m pose in the lever arm, 1e-14 m * mu F_n (it matters at r ~ 1 mm)
        let e = (torque - expected).abs() / expected.abs();
        worst = worst.max(e);
        assert!(
            (torque - expected).abs() <= 1e-12 * expected.abs() + 1e-14 * mu * fnf,
            "r {r}: torque {torque} != {expected} (rel {e:e})"
        );
        // decelerating: the wrench does negative work on the spinning target
        assert!(torque * omega < 0.0);
        let power = ev.f_target.dot(&xt.act_motion(&vt));
        assert!(power < 0.0);
        // at the large radii tanh(omega r / v_s) = 1 to the last bit: torque = -mu F_n r
        if r >= 0.05 {
            assert!((torque + mu * fnf * r).abs() <= 1e-12 * mu * fnf * r + 1e-14 * mu * fnf);
        }
    }
    println!("spinning face: worst relative torque error {worst:.1e}");
}

// ---------------------------------------------------------------------------------------------
// 4. Hunt-Crossley drop test
// ---------------------------------------------------------------------------------------------

/// Restitution predicted by the first integral of `m v dv = -k delta^n (1 + alpha v) d delta`,
/// `alpha = 1.5 (1 - e) / v0`: with `a = alpha v_in`, `x = alpha v_out` solves
/// `a - ln(1 + a) = -x - ln(1 - x)`, independent of `m`, `k` and `n`; returns `x / a`.
fn hunt_crossley_first_integral(e: f64, v_in: f64, v0: f64) -> f64 {
    // the law's damping factor a(e) (solved by the library), scaled to this impact speed
    let a = hunt_crossley(e).damping_factor() * v_in / v0;
    if a == 0.0 {
        return 1.0;
    }
    let c = a - a.ln_1p();
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if -m - (-m).ln_1p() < c {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi) / a
}

/// Drops a 1 kg ball (radius 5 cm) at `v_in` = 0.1 m/s onto a fixed cube (posed away from the
/// origin) with the Hunt-Crossley law of restitution `e`, at step `dt`; returns (measured
/// v_out / v_in, first-integral prediction with the latched impact speed). `library`: step with
/// [`Rk4::step`], which holds the contact wrench of the step's start over the step (first
/// order in the force), instead of the stage-recomputed [`rk4_step`].
fn drop_test(e: f64, dt: f64, library: bool) -> (f64, f64) {
    let radius = 0.05;
    let v_in = 0.1;
    let model = ball(1.0, radius);
    let mut data = Data::new(&model);
    let scene = Scene {
        cm: one_tip(params(hunt_crossley(e), NO_FRICTION), radius, cube(0.5)),
        x_target: Transform::new(axis_angle(&Vec3::new(-1.0, 0.5, 2.0).normalize(), 1.1), Vec3::new(3.0, -1.0, 2.0)),
        v_target: Motion::ZERO,
    };
    // falling onto the +y face along its normal
    let n = scene.x_target.rot * Vec3::y();
    let start = scene.x_target.act_point(&Vec3::new(0.1, 0.5 + radius + 1e-4, -0.2));
    let (mut q, mut v) = ball_state(start, -n * v_in, Vec3::zeros());
    let mut mem = ContactMemory::new(1);
    let mut rec = [ContactRecord::default()];
    let mut lib = Rk4::new(&model);
    let mut f = vec![Force::ZERO; 1];
    let tau = [0.0; 6];
    let (mut began, mut v0) = (false, 0.0);
    for _ in 0..1_000_000 {
        if library {
            contact_forces(&model, &mut data, &scene, &mem, &q, &v, &mut rec, &mut f);
            lib.step(&model, &mut data, &mut q, &mut v, &tau, Some(&f), dt);
            contact_forces(&model, &mut data, &scene, &mem, &q, &v, &mut rec, &mut f);
            scene.cm.advance_memory(&rec, &mut mem, dt);
        } else {
            rk4_step(&model, &mut data, &scene, &mut mem, &mut q, &mut v, &mut rec, dt);
        }
        if rec[0].in_contact && !began {
            began = true;
            v0 = mem.impact_speed[0];
        }
        if began && !rec[0].in_contact {
            // separated: no force from here on, the velocity is final
            let v_world = data.world_from_body[0].rot * data.v[0].lin;
            return (v_world.dot(&n) / v_in, hunt_crossley_first_integral(e, v_in, v0));
        }
    }
    panic!("e = {e}: the ball did not leave the wall");
}

#[test]
fn hunt_crossley_drop_follows_its_first_integral() {
    // RK4 at dt = 1e-5 s with the force recomputed per stage: the smooth part errs by
    // ~(omega dt)^4 ~ 1e-13 (omega ~ 60 rad/s over a ~50 ms contact); the step holding the onset
    // (and the release) of F ~ delta^1.5 errs on the impulse by ~0.014 k v^1.5 dt^2.5, i.e.
    // at most ~1e-9 of m v (measured: 6e-11). Tolerance 1e-9 on v_out / v_in.
    let mut worst = 0.0f64;
    for e in [0.5, 0.8, 0.95, 1.0] {
        let (meas, pred) = drop_test(e, 1e-5, false);
        println!(
            "Hunt-Crossley e = {e}: measured v_out / v_in = {meas:.7}, first integral {pred:.7}, |diff| {:.1e}",
            (meas - pred).abs()
        );
        assert!((meas - pred).abs() <= 1e-9, "e = {e}: measured {meas} vs first integral {pred}");
        worst = worst.max((meas - pred).abs());
        // the library integrator, wrench held over each step: first order in dt. Holding the
        // force of the step's start lags it by dt / 2, a negative damping that changes the
        // restitution by ~ omega dt ~ 6e-4 at dt = 1e-5 s; tolerance 5e-3, and halving dt must
        // roughly halve the error (checked: ratio < 0.7)
        let (lib1, _) = drop_test(e, 1e-5, true);
        let (lib2, _) = drop_test(e, 5e-6, true);
        let (err1, err2) = ((lib1 - pred).abs(), (lib2 - pred).abs());
        println!("  Rk4::step with held wrench: dt 1e-5 -> {lib1:.7} (err {err1:.1e}), dt 5e-6 -> {lib2:.7} (err {err2:.1e})");
        assert!(err1 <= 5e-3 && err2 < 0.7 * err1, "e = {e}: library RK4 errors {err1:e}, {err2:e}");
    }
    println!("worst |measured - first integral| = {worst:.1e}");
}

fn assert_restitution(e: f64) {
    let (meas, _) = drop_test(e, 1e-5, false);
    assert!((meas / e - 1.0).abs() <= 0.02, "restitution parameter {e}: measured v_out / v_in = {meas:.4}");
}

#[test]
fn hunt_crossley_restitution_matches_e_095() {
    assert_restitution(0.95);
}

#[test]
fn hunt_crossley_restitution_matches_e_080() {
    assert_restitution(0.8);
}

#[test]
fn hunt_crossley_restitution_matches_e_050() {
    assert_restitution(0.5);
}

// ---------------------------------------------------------------------------------------------
// 5. Energy is never created
// ---------------------------------------------------------------------------------------------

/// Bounces a 1 kg ball (radius 5 cm, spinning, sliding along the walls) between two fixed
/// walls 2 mm away on either side for `t_end` seconds; returns (initial energy, final energy,
/// largest rise of the energy above its running minimum, number of impacts).
fn bounce(law: NormalLaw, friction: FrictionLaw, dt: f64, t_end: f64) -> (f64, f64, f64, usize) {
    let radius = 0.05;
    let clearance = 2e-3;
    let model = ball(1.0, radius);
    let mut data = Data::new(&model);
    let wall = Vec3::new(0.1, 1.0, 1.0);
    let xw = radius + clearance + wall.x;
    let scene = Scene {
        cm: one_tip(
            params(law, friction),
            radius,
            vec![Part::cuboid(Vec3::new(-xw, 0.0, 0.0), wall), Part::cuboid(Vec3::new(xw, 0.0, 0.0), wall)],
        ),
        // the walls' holder sits away from the origin, rotated, and does not move
        x_target: Transform::new(axis_angle(&Vec3::new(1.0, 2.0, -2.0).normalize(), 0.7), Vec3::new(6.0, -1.0, 2.0)),
        v_target: Motion::ZERO,
    };
    let rot = scene.x_target.rot;
    let (mut q, mut v) =
        ball_state(scene.x_target.trans, rot * Vec3::new(0.2, 0.03, -0.02), rot * Vec3::new(1.0, -2.0, 3.0));
    let mut mem = ContactMemory::new(1);
    let mut rec = [ContactRecord::default()];
    let inertia = model.bodies()[0].inertia;
    let energy = |data: &Data, rec: &ContactRecord| {
        inertia.kinetic_energy(&data.v[0]) + if rec.in_contact { potential(&law, -rec.gap) } else { 0.0 }
    };
    forward_kinematics(&model, &mut data, &q, Some(&v), None);
    let e0 = inertia.kinetic_energy(&data.v[0]);
    let (mut e_min, mut rise, mut impacts, mut was_in) = (e0, 0.0f64, 0, false);
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        rk4_step(&model, &mut data, &scene, &mut mem, &mut q, &mut v, &mut rec, dt);
        let e = energy(&data, &rec[0]);
        rise = rise.max(e - e_min);
        e_min = e_min.min(e);
        if rec[0].in_contact && !was_in {
            impacts += 1;
        }
        was_in = rec[0].in_contact;
    }
    let e_end = energy(&data, &rec[0]);
    (e0, e_end, rise, impacts)
}

/// Integration-noise bound on the energy of one impact, relative to `E0`: the RK4 step in which
/// the contact begins (or ends) integrates a force `k (v (t - tau))_+^n` with a kink inside the
/// step; its Simpson-weighted stages err on the impulse by at most `0.042 k v^n dt^(n+1)`
/// (maximum over the kink position, n = 1 and 1.5), i.e. on the energy by `v` times that,
/// relative `2 * 0.042 (k / m) v^(n-1) dt^(n+1)`; onset and release both count, hence 4 * 0.042.
fn impact_noise(law: &NormalLaw, mass: f64, v: f64, dt: f64) -> f64 {
    let (k, n) = match *law {
        NormalLaw::Linear { stiffness, .. } => (stiffness, 1.0),
        NormalLaw::HuntCrossley { stiffness, exponent, .. } => (stiffness, exponent),
    };
    4.0 * 0.042 * (k / mass) * v.powf(n - 1.0) * dt.powf(n + 1.0)
}

#[test]
fn contact_never_creates_energy() {
    let mu = FrictionLaw::Regularized { mu: 0.3, speed: 1e-3 };
    let cases = [
        ("linear c = 10, friction", NormalLaw::Linear { stiffness: 1e4, damping: 10.0 }, mu, false),
        ("linear c = 0, frictionless", NormalLaw::Linear { stiffness: 1e4, damping: 0.0 }, NO_FRICTION, true),
        ("Hunt-Crossley e = 0.8, friction", hunt_crossley(0.8), mu, false),
        ("Hunt-Crossley e = 1, frictionless", hunt_crossley(1.0), NO_FRICTION, true),
        (
            "stick-slip friction, linear c = 10",
            NormalLaw::Linear { stiffness: 1e4, damping: 10.0 },
            FrictionLaw::StickSlip {
                mu_static: 0.4,
                mu_kinetic: 0.3,
                stiffness: 1e3,
                damping: 2.0,
                restick_speed: 1e-4,
            },
            false,
        ),
    ];
    let mut rises = Vec::new();
    for dt in [1e-5, 5e-6] {
        for (name, law, friction, conservative) in cases {
            let (e0, e_end, rise, impacts) = bounce(law, friction, dt, 0.5);
            let noise = impact_noise(&law, 1.0, 0.2, dt);
            println!(
                "dt {dt:e}, {name}: {impacts} impacts, E_end / E0 = {:.10}, largest rise {:.2e} of E0 (bound {noise:.1e})",
                e_end / e0,
                rise / e0
            );
            assert!(impacts >= 4, "{name}: only {impacts} impacts");
            assert!(rise <= noise * e0, "dt {dt}, {name}: energy rose by {:e} of E0 > {noise:e}", rise / e0);
            if conservative {
                let drift = (e_end / e0 - 1.0).abs();
                assert!(drift <= impacts as f64 * noise, "dt {dt}, {name}: E_end / E0 - 1 = {drift:e}");
            } else {
                assert!(e_end < 0.9 * e0, "{name}: nothing dissipated: E_end / E0 = {}", e_end / e0);
            }
            rises.push((name, conservative, rise / e0));
        }
    }
    // the rises of the conservative laws are discretization error: halving dt divides them by
    // 2^(n+1) (4 for the linear spring, 5.7 for n = 1.5); a genuine energy source would not shrink
    let n = cases.len();
    for k in 0..n {
        let (name, conservative, r1) = rises[k];
        if conservative {
            let r2 = rises[k + n].2;
            assert!(r2 <= r1 / 3.0, "{name}: rise {r1:e} at dt, {r2:e} at dt / 2");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Sphere-box detection against brute force
// ---------------------------------------------------------------------------------------------

/// Brute force: the minimum over the six face rectangles of the distance from `c` to the
/// rectangle (clamped projection onto the face plane); signed negative inside. Returns
/// (gap, point, normal, distance, unique) where `unique` is false when another face is within
/// 1e-9 m of the nearest one with a different closest point.
fn brute_force(c: &Vec3, radius: f64, x: &Transform, half: &Vec3) -> (f64, Vec3, Vec3, f64, bool) {
    let axes = [x.rot.column(0).into_owned(), x.rot.column(1).into_owned(), x.rot.column(2).into_owned()];
    let d = c - x.trans;
    let inside = (0..3).all(|i| d.dot(&axes[i]).abs() < half[i]);
    let mut faces = Vec::new();
    for i in 0..3 {
        for s in [-1.0, 1.0] {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let u = d.dot(&axes[j]).clamp(-half[j], half[j]);
            let w = d.dot(&axes[k]).clamp(-half[k], half[k]);
            let q = x.trans + axes[i] * (s * half[i]) + axes[j] * u + axes[k] * w;
            faces.push(((c - q).norm(), q, axes[i] * s));
        }
    }
    faces.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (dist, q, n_face) = faces[0];
    let unique = faces[1..].iter().all(|f| f.0 > dist + 1e-9 || (f.1 - q).norm() <= 1e-9);
    if inside {
        (-dist - radius, q, n_face, dist, unique)
    } else {
        (dist - radius, q, (c - q) / dist, dist, true)
    }
}

#[test]
fn sphere_box_matches_brute_force() {
    let mut rng = Rng::new(2024);
    let mut region = [0usize; 4]; // inside, face, edge, corner
    let (mut skipped, mut touching, mut worst_gap, mut worst_point, mut worst_normal) = (0, 0, 0.0f64, 0.0f64, 0.0f64);
    for trial in 0..10_000 {
        let half = Vec3::new(rng.range(0.05, 1.0), rng.range(0.05, 1.0), rng.range(0.05, 1.0));
        let xb = rand_pose(&mut rng, 5.0);
        let u = Vec3::new(rng.range(-1.8, 1.8), rng.range(-1.8, 1.8), rng.range(-1.8, 1.8));
        let outside_axes = (0..3).filter(|&i| u[i].abs() > 1.0).count();
        region[outside_axes] += 1;
        let c = xb.act_point(&half.component_mul(&u));
        let radius = rng.range(1e-3, 0.3);
        let p = detect::sphere_box(&c, radius, &xb, &half);
        let (gap, point, normal, dist, unique) = brute_force(&c, radius, &xb, &half);
        assert!((p.gap - gap).abs() <= 1e-12, "trial {trial}: gap {} vs brute force {gap}", p.gap);
        worst_gap = worst_gap.max((p.gap - gap).abs());
        if p.gap < 0.0 {
            touching += 1;
        }
        if !unique {
            skipped += 1;
            continue;
        }
        assert!((p.point - point).norm() <= 1e-12, "trial {trial}: point {:?} vs {point:?}", p.point);
        // a direction (c - q) / |c - q| carries the ~1e-15 m rounding of the pose divided by dist
        let tol_n = 1e-12 + 1e-14 / dist;
        assert!((p.normal - normal).norm() <= tol_n, "trial {trial}: normal {:?} vs {normal:?}", p.normal);
        assert!((p.normal.norm() - 1.0).abs() <= 1e-14);
        worst_point = worst_point.max((p.point - point).norm());
        worst_normal = worst_normal.max((p.normal - normal).norm());

        // the same through ContactModel::evaluate, with the box offset inside a moving target
        if trial % 10 == 0 {
            let centre = rand_vec(&mut rng, 1.0);
            let xt = xb.compose(&Transform::from_translation(-centre));
            let cm = one_tip(ContactParams::default(), radius, vec![Part::cuboid(centre, half)]);
            let xtip = Transform::new(rng.rotation(), c);
            let ev = eval_one(&cm, &xtip, &Motion::ZERO, &xt, &rand_twist(&mut rng, 1.0, 1.0), &ContactMemory::new(1));
            // composing the offset rounds the box pose by ~1e-15 m more
            assert!((ev.rec.gap - gap).abs() <= 1e-12);
            assert!((ev.rec.point - point).norm() <= 1e-12);
            assert!((ev.rec.normal - normal).norm() <= 1e-12 + 1e-14 / dist);
            assert_eq!(ev.rec.in_contact, gap < 0.0);
        }
    }
    println!(
        "detection: regions inside/face/edge/corner {region:?}, {touching} touching, {skipped} near-ties skipped; worst gap {worst_gap:.1e} m, point {worst_point:.1e} m, normal {worst_normal:.1e}"
    );
    assert!(region.iter().all(|&n| n >= 500), "regions {region:?}");
    assert!((1000..=9000).contains(&touching), "{touching} touching");
    assert!(skipped < 100);
}

// ---------------------------------------------------------------------------------------------
// 7. Stick-slip
// ---------------------------------------------------------------------------------------------

/// Outcome of a stick-slip run.
struct StickSlipRun {
    x: Vec<f64>,
    v: Vec<f64>,
    slipping: Vec<bool>,
    slipped: usize,
    max_friction: f64,
}

const MU_S: f64 = 0.5;
const MU_K: f64 = 0.3;
const K_T: f64 = 1e3;

/// A 0.1 kg tip held 1 mm deep in the `+y` face of a fixed box (F_n = k d = 10 N, no normal
/// motion) and pulled along `x` by `load` [N]: `m x'' = load + F_t`, RK4 at `dt` with the
/// friction recomputed per stage from the held bristle deflection, then `advance_memory`.
fn stick_slip(load: f64, damping: f64, dt: f64, t_end: f64) -> StickSlipRun {
    let m = 0.1;
    let d = 1e-3;
    let friction =
        FrictionLaw::StickSlip { mu_static: MU_S, mu_kinetic: MU_K, stiffness: K_T, damping, restick_speed: 1e-4 };
    // a face 10 m long, so that the sliding tip stays on it
    let long = vec![Part::cuboid(Vec3::zeros(), Vec3::new(5.0, HALF[1], HALF[2]))];
    let cm = one_tip(params(LINEAR, friction), RADIUS, long);
    let mut mem = ContactMemory::new(1);
    let xt = Transform::IDENTITY;
    let force = |x: f64, v: f64, mem: &ContactMemory| {
        let ev = eval_one(
            &cm,
            &above_top_face(x, 0.0, d),
            &Motion::new(Vec3::zeros(), Vec3::new(v, 0.0, 0.0)),
            &xt,
            &Motion::ZERO,
            mem,
        );
        assert!((ev.rec.normal_force - 10.0).abs() <= 1e-11);
        ev.rec
    };
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let mut run = StickSlipRun { x: vec![], v: vec![], slipping: vec![], slipped: 0, max_friction: 0.0 };
    let steps = (t_end / dt).round() as usize;
    for _ in 0..steps {
        let acc = |xs: f64, vs: f64| (load + force(xs, vs, &mem).friction_force.x) / m;
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * dt * k1v, acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v));
        let (k3x, k3v) = (v + 0.5 * dt * k2v, acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v));
        let (k4x, k4v) = (v + dt * k3v, acc(x + dt * k3x, v + dt * k3v));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        let rec = force(x, v, &mem);
        let ft = rec.friction_force;
        assert!(ft.y == 0.0 && ft.z == 0.0, "friction left the load's line: {ft:?}");
        run.max_friction = run.max_friction.max(ft.norm());
        if rec.slipping {
            run.slipped += 1;
            assert!((ft.norm() - MU_K * rec.normal_force).abs() <= 1e-12 * rec.normal_force);
        }
        cm.advance_memory(&[rec], &mut mem, dt);
        assert!(mem.deflection[0].y == 0.0, "deflection left the face");
        run.x.push(x);
        run.v.push(v);
        run.slipping.push(rec.slipping);
    }
    run
}

#[test]
fn stick_slip_holds_below_the_static_limit_and_slides_above() {
    let f_n = 10.0;
    let dt = 1e-4;
    // below mu_s F_n = 5 N (and above mu_k F_n = 3 N, so only static friction can hold it)
    for load in [0.3 * MU_S * f_n, 0.7 * MU_S * f_n] {
        let run = stick_slip(load, 10.0, dt, 0.5);
        let x_end = *run.x.last().unwrap();
        let v_end = *run.v.last().unwrap();
        println!("stick-slip hold, T = {load} N: x_end = {x_end:.6e} m (T / k_t = {:.6e}), v_end = {v_end:.1e} m/s, max |F_t| = {:.4} N", load / K_T, run.max_friction);
        assert_eq!(run.slipped, 0, "T = {load}: slipped");
        assert!(run.max_friction <= MU_S * f_n);
        // damping ratio 0.5 at 100 rad/s: transients decay as exp(-50 t), ~1e-11 by 0.5 s; the
        // bristle integrates the end-of-step velocity while x integrates by RK4, so z and x
        // differ by O(dt max|v|) ~ 1e-6 m: 1 % of T / k_t >= 1.5e-5 m covers it
        assert!((x_end - load / K_T).abs() <= 0.01 * load / K_T, "T = {load}: x_end = {x_end}");
        assert!(v_end.abs() <= 1e-6, "T = {load}: still moving at {v_end}");
        // bounded over the whole run by the first overshoot (16 % at damping ratio 0.5)
        assert!(run.x.iter().all(|&x| (0.0..=1.3 * load / K_T).contains(&x)));
    }
    // above mu_s F_n: breaks away and keeps sliding
    let load = 1.2 * MU_S * f_n;
    let t_end = 0.5;
    let run = stick_slip(load, 10.0, dt, t_end);
    let x_end = *run.x.last().unwrap();
    let v_end = *run.v.last().unwrap();
    let a_mean = v_end / t_end;
    println!(
        "stick-slip slide, T = {load} N: x_end = {x_end:.4} m, v_end = {v_end:.4} m/s, mean acceleration {a_mean:.3} m/s^2 \
         (T / m = {:.1} before the breakaway, (T - mu_k F_n) / m = {:.1} once sliding)",
        load / 0.1,
        (load - MU_K * f_n) / 0.1,
    );
    assert!(run.slipped > 0);
    assert!(run.max_friction <= MU_S * f_n * (1.0 + 1e-12));
    assert!(run.v[0] > 0.0);
    assert!(x_end > 100.0 * load / K_T);
    // keeps accelerating: the net force is at least T - mu_s F_n = 1 N on 0.1 kg
    let half = run.v.len() / 2;
    assert!(run.v[half..].windows(2).all(|w| w[1] > w[0]), "stopped accelerating");
    // once c_t v > (mu_s - mu_k) F_n (v > 0.2 m/s, from ~0.01 s on) every step slips with
    // |F_t| = mu_k F_n exactly, so RK4 integrates a constant acceleration: (T - mu_k F_n) / m
    // to rounding (1e-9 relative over 2500 steps). Over the whole run the mean acceleration is
    // higher, since friction builds up from zero before the breakaway.
    assert!(run.slipping[half..].iter().all(|&s| s), "second half not slipping throughout");
    let a2 = (run.v[run.v.len() - 1] - run.v[half - 1]) / ((run.v.len() - half) as f64 * dt);
    let a_kin = (load - MU_K * f_n) / 0.1;
    println!("  second-half acceleration {a2:.9} m/s^2 (kinetic {a_kin})");
    assert!((a2 / a_kin - 1.0).abs() <= 1e-9, "sliding acceleration {a2} != {a_kin}");
    assert!(a_mean > a_kin && a_mean < load / 0.1);
}

/// Drives the tip at a constant slip speed `v_drive` along the face for 2 s (F_n = 10 N);
/// returns the mean friction magnitude over the last second and the fraction of steps flagged
/// slipping there.
fn driven_sliding(v_drive: f64, damping: f64) -> (f64, f64) {
    let friction =
        FrictionLaw::StickSlip { mu_static: MU_S, mu_kinetic: MU_K, stiffness: K_T, damping, restick_speed: 1e-4 };
    let long = vec![Part::cuboid(Vec3::zeros(), Vec3::new(5.0, HALF[1], HALF[2]))];
    let cm = one_tip(params(LINEAR, friction), RADIUS, long);
    let mut mem = ContactMemory::new(1);
    let dt = 1e-4;
    let (mut sum, mut n, mut n_slip) = (0.0, 0usize, 0usize);
    let twist = Motion::new(Vec3::zeros(), Vec3::new(v_drive, 0.0, 0.0));
    for k in 0..20_000 {
        let x = above_top_face(v_drive * k as f64 * dt, 0.0, 1e-3);
        let ev = eval_one(&cm, &x, &twist, &Transform::IDENTITY, &Motion::ZERO, &mem);
        if k >= 10_000 {
            sum += ev.rec.friction_force.norm();
            n += 1;
            n_slip += usize::from(ev.rec.slipping);
        }
        cm.advance_memory(&[ev.rec], &mut mem, dt);
    }
    (sum / n as f64, n_slip as f64 / n as f64)
}

#[test]
fn stick_slip_steady_sliding_is_kinetic() {
    // A tip driven along the face at a constant 1 or 10 cm/s slides all the time: the friction
    // should be kinetic, mu_k F_n = 3 N, and the record should say slipping. Tolerance 2 %: the
    // kinetic force is exactly mu_k F_n by construction and the damper adds nothing to its
    // magnitude; 2 % leaves room for a short re-stick after a direction change, none here.
    let runs: Vec<_> = [(0.01, 0.0), (0.1, 0.0), (0.01, 2.0), (0.1, 2.0)]
        .into_iter()
        .map(|(v_drive, damping)| {
            let (mean, slip_fraction) = driven_sliding(v_drive, damping);
            println!(
                "driven at {v_drive} m/s, c_t = {damping}: mean |F_t| = {mean:.4} N, slipping {:.1} % of steps",
                100.0 * slip_fraction
            );
            (v_drive, damping, mean, slip_fraction)
        })
        .collect();
    for (v_drive, damping, mean, slip_fraction) in runs {
        assert!(
            (mean / (MU_K * 10.0) - 1.0).abs() <= 0.02,
            "v {v_drive}, c_t {damping}: mean friction {mean} N != mu_k F_n = 3 N"
        );
        assert!(
            slip_fraction >= 0.9,
            "v {v_drive}, c_t {damping}: slipping on {:.1} % of the steps",
            100.0 * slip_fraction
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Parameter validation
// ---------------------------------------------------------------------------------------------

#[test]
fn invalid_parameters_name_their_field() {
    let reg = |mu: f64, speed: f64| FrictionLaw::Regularized { mu, speed };
    let ss = |mu_static: f64, mu_kinetic: f64, stiffness: f64, damping: f64| FrictionLaw::StickSlip {
        mu_static,
        mu_kinetic,
        stiffness,
        damping,
        restick_speed: 1e-4,
    };
    let hc = |stiffness: f64, exponent: f64, restitution: f64, reference_speed: f64| NormalLaw::HuntCrossley {
        stiffness,
        exponent,
        restitution,
        reference_speed,
    };
    let lin = |stiffness: f64, damping: f64| NormalLaw::Linear { stiffness, damping };
    let ok_f = FrictionLaw::default();
    let ok_n = NormalLaw::default();
    let cases: Vec<(ContactParams, &str)> = vec![
        (params(lin(-1.0, 50.0), ok_f), "contact.normal.stiffness"),
        (params(lin(0.0, 50.0), ok_f), "contact.normal.stiffness"),
        (params(lin(f64::NAN, 50.0), ok_f), "contact.normal.stiffness"),
        (params(lin(1e4, -1.0), ok_f), "contact.normal.damping"),
        (params(lin(1e4, f64::INFINITY), ok_f), "contact.normal.damping"),
        (params(hc(-1.0, 1.5, 0.5, 1e-3), ok_f), "contact.normal.stiffness"),
        (params(hc(1e5, 0.0, 0.5, 1e-3), ok_f), "contact.normal.exponent"),
        (params(hc(1e5, 1.5, 0.0, 1e-3), ok_f), "contact.normal.restitution"),
        (params(hc(1e5, 1.5, -0.2, 1e-3), ok_f), "contact.normal.restitution"),
        (params(hc(1e5, 1.5, 1.0 + 1e-12, 1e-3), ok_f), "contact.normal.restitution"),
        (params(hc(1e5, 1.5, f64::NAN, 1e-3), ok_f), "contact.normal.restitution"),
        (params(hc(1e5, 1.5, 0.5, 0.0), ok_f), "contact.normal.reference_speed"),
        (params(hc(1e5, 1.5, 0.5, -1e-3), ok_f), "contact.normal.reference_speed"),
        (params(ok_n, reg(-0.1, 1e-3)), "contact.friction.mu"),
        (params(ok_n, reg(f64::NAN, 1e-3)), "contact.friction.mu"),
        (params(ok_n, reg(0.3, 0.0)), "contact.friction.speed"),
        (params(ok_n, reg(0.3, -1e-3)), "contact.friction.speed"),
        (params(ok_n, ss(0.2, 0.3, 1e3, 1.0)), "contact.friction.mu_static"),
        (params(ok_n, ss(0.5, -0.1, 1e3, 1.0)), "contact.friction.mu_kinetic"),
        (params(ok_n, ss(0.5, 0.3, 0.0, 1.0)), "contact.friction.stiffness"),
        (params(ok_n, ss(0.5, 0.3, 1e3, -1.0)), "contact.friction.damping"),
    ];
    for (p, field) in &cases {
        for err in [p.validate().unwrap_err(), ContactModel::new(*p, vec![], cube(0.5)).unwrap_err()] {
            match &err {
                Error::InvalidParameter { field: f, .. } => assert_eq!(f, field, "{p:?}"),
                other => panic!("{p:?}: wrong variant {other:?}"),
            }
            let msg = err.to_string();
            assert!(msg.starts_with(&format!("{field}: ")), "message {msg:?} does not name {field}");
        }
    }
    // the boundaries that are admissible
    for p in [
        params(lin(1e4, 0.0), reg(0.0, 1e-3)),
        params(hc(1e5, 1.5, 1.0, 1e-3), ss(0.3, 0.3, 1e3, 0.0)),
        ContactParams::default(),
    ] {
        p.validate().unwrap();
    }
    assert_eq!(ContactParams::default().normal, NormalLaw::Linear { stiffness: 1e4, damping: 50.0 });
    assert_eq!(ContactParams::default().friction, FrictionLaw::Regularized { mu: 0.08, speed: 1e-3 });
    // tip radii: the index of the offending tip is named
    for radius in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let tips = vec![
            Tip { body: 0, center_body: Vec3::zeros(), radius: 0.02 },
            Tip { body: 1, center_body: Vec3::zeros(), radius },
        ];
        let err = ContactModel::new(ContactParams::default(), tips, cube(0.5)).unwrap_err();
        assert!(matches!(&err, Error::InvalidParameter { field, .. } if field == "tips[1].radius"), "{err:?}");
        assert!(err.to_string().starts_with("tips[1].radius: "), "{err}");
    }
}

// ---------------------------------------------------------------------------------------------
// Panels
// ---------------------------------------------------------------------------------------------

#[test]
fn panels_are_contact_boxes() {
    let params_t = TargetParams {
        attitude_rpy_deg: [10.0, -20.0, 30.0],
        panels: vec![
            Panel { mass: 20.0, size: [2.0, 0.02, 0.8], center: [1.6, 0.0, 0.0] },
            Panel { mass: 20.0, size: [2.0, 0.02, 0.8], center: [-1.6, 0.0, 0.0] },
        ],
        ..Default::default()
    };
    let target = params_t.build().unwrap();
    let mut boxes = vec![Part::cuboid(Vec3::zeros(), target.half_size)];
    boxes.extend(target.panel_boxes.iter().map(|&(center, half)| Part::cuboid(center, half)));
    assert_eq!(boxes, target.parts());
    assert_eq!(boxes.len(), 3);
    let xt = Transform::new(quat_to_matrix(&target.q0[3..7]), Vec3::new(target.q0[0], target.q0[1], target.q0[2]));
    // at rest: the spin of `target.v0` would make some faces recede faster than the damper allows
    let vt = Motion::ZERO;
    let cm = one_tip(ContactParams::default(), RADIUS, boxes.clone());
    let main_only = one_tip(ContactParams::default(), RADIUS, boxes[..1].to_vec());
    let d = 1e-3;
    // (body-frame tip centre, expected box, expected body-frame normal)
    let cases = [
        (Vec3::new(2.0, 0.01 + RADIUS - d, 0.1), 1, Vec3::y()),
        (Vec3::new(-2.2, -0.01 - RADIUS + d, -0.3), 2, -Vec3::y()),
        (Vec3::new(1.6, 0.0, 0.4 + RADIUS - d), 1, Vec3::z()),
        (Vec3::new(0.2, 0.5 + RADIUS - d, 0.1), 0, Vec3::y()),
    ];
    for (local, b, n_body) in cases {
        let x = Transform::from_translation(xt.act_point(&local));
        let ev = eval_one(&cm, &x, &Motion::ZERO, &xt, &vt, &ContactMemory::new(1));
        let r = ev.rec;
        assert!(r.in_contact && r.target_part == b, "{local:?}: {r:?}");
        assert!((r.gap + d).abs() <= 1e-12, "{local:?}: gap {}", r.gap);
        assert!((r.normal - xt.rot * n_body).norm() <= 1e-14);
        assert!(r.normal_force > 0.0 && ev.f_target.lin.norm() > 0.0);
        // the panel is what is touched: without it, the tip is far from the main box
        let ev_main = eval_one(&main_only, &x, &Motion::ZERO, &xt, &vt, &ContactMemory::new(1));
        assert_eq!(ev_main.rec.in_contact, b == 0);
        // separated just off the panel: the nearest box is still the panel
        let off = Transform::from_translation(xt.act_point(&(local + n_body * (2.0 * d))));
        let ev = eval_one(&cm, &off, &Motion::ZERO, &xt, &vt, &ContactMemory::new(1));
        assert!(!ev.rec.in_contact && ev.rec.target_part == b && (ev.rec.gap - d).abs() <= 1e-12);
    }
}
