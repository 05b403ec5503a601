//! Target shapes and contact patches (`detumble::target`, `detumble::contact::detect`).
//!
//! Every check can fail on a plausible bug (wrong region, wrong frame, wrong sign, a missing
//! term in a rate); tolerances are stated next to each assertion. Summary:
//!
//! 1. **Sphere against cylinder**: `detect::sphere_cylinder` against a closest point computed
//!    another way (the minimum over the side, parameterized by `atan2` and `cos`/`sin`, and the
//!    two cap discs) on 10,000 seeded poses (inside, side, cap and rim regions each >= 1000): gap
//!    and point to 1e-12 m, normal to 1e-12 + 1e-14 m / distance; near-ties within 1e-9 m are
//!    skipped. Every 50th pose also against a dense sampling of the surface (no sample nearer
//!    than the answer by more than 1e-12 m, and the answer within the sampling's resolution of
//!    the nearest sample), and through `ContactModel::evaluate` with the cylinder offset on a
//!    moving target (1e-12).
//! 2. **Friction on the side**: a resting tip pressed 1 mm into the side of a cylinder spinning
//!    at 0.35 rad/s about its axis receives `-mu F_n r tanh(omega r / v_s)` of torque about the
//!    axis (1e-12 relative): the force acts at the side point, radius `r` from the axis.
//! 3. **Patch rates**: for every box face and the cylinder's side and caps, the patch's point
//!    and normal velocities and accelerations from `Target::patch` match central differences of
//!    the patch along a constant-twist motion (rates 1e-8, accelerations 1e-6 in SI units, at
//!    h = 1e-4 s and 1e-3 s: truncation ~1e-9 and ~1e-8, rounding ~1e-12 and ~1e-10). The side
//!    patch is the side point facing the approach direction (`(a x d) x a / |a x d|`, 1e-14)
//!    and lies on the surface (1e-14 m).
//! 4. **Box face unchanged**: the `+y` patch is bit for bit what the simulation computed before
//!    the patch API (`R (0, s, 0)`, `omega x n`, `x (0, s h, 0)`, ...).
//! 5. **Validation**: a cylinder's diameter `size[0] = size[1]`, its faces (`side`, `+z`, `-z`),
//!    a box's (no `side`), the solid cylinder's inertia; errors name the field.
//!
//! Run with `--nocapture` for the measured values.

use detumble::contact::{
    detect, ContactMemory, ContactModel, ContactParams, ContactRecord, FrictionLaw, NormalLaw, Tip,
};
use detumble::math::so3::{axis_angle, quat_to_matrix};
use detumble::math::{Force, Motion, Transform, Vec3};
use detumble::model::random::Rng;
use detumble::target::{ContactFace, Part, Solid, Target, TargetParams, TargetShape};
use detumble::Error;

fn rand_vec(rng: &mut Rng, s: f64) -> Vec3 {
    Vec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s))
}

fn rand_pose(rng: &mut Rng, s: f64) -> Transform {
    Transform::new(rng.rotation(), rand_vec(rng, s))
}

/// Closest point of the cylinder surface (radius `r`, half-length `h`, axis z) to the local
/// point `p`, computed as the minimum over the side (`atan2`, `cos`, `sin`) and the two cap
/// discs: (signed gap of a sphere of radius `radius`, point, normal, distance, unique).
fn brute_force(p: &Vec3, radius: f64, r: f64, h: f64) -> (f64, Vec3, Vec3, f64, bool) {
    let phi = p.y.atan2(p.x);
    let rho = p.x.hypot(p.y);
    let (c, s) = (phi.cos(), phi.sin());
    let inside = rho <= r && p.z.abs() <= h;
    // candidates: (distance, point, inside normal)
    let mut cands: Vec<(f64, Vec3, Vec3)> = Vec::new();
    let q_side = Vec3::new(r * c, r * s, p.z.clamp(-h, h));
    cands.push(((p - q_side).norm(), q_side, Vec3::new(c, s, 0.0)));
    for sz in [-1.0, 1.0] {
        let q = if rho <= r { Vec3::new(p.x, p.y, sz * h) } else { Vec3::new(r * c, r * s, sz * h) };
        cands.push(((p - q).norm(), q, Vec3::new(0.0, 0.0, sz)));
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (dist, q, n_in) = cands[0];
    let unique = cands[1..].iter().all(|c| c.0 > dist + 1e-9 || (c.1 - q).norm() <= 1e-9) && rho > 1e-9;
    if inside {
        (-dist - radius, q, n_in, dist, unique)
    } else {
        (dist - radius, q, (p - q) / dist, dist, true)
    }
}

/// Nearest of a dense sampling of the cylinder surface to `p`, and the sampling's resolution
/// (the farthest any surface point is from its nearest sample) [m].
fn sampled_distance(p: &Vec3, r: f64, h: f64) -> (f64, f64) {
    let (n_phi, n_z, n_rho) = (720usize, 200usize, 100usize);
    let d_phi = std::f64::consts::TAU / n_phi as f64;
    let mut best = f64::INFINITY;
    for i in 0..n_phi {
        let phi = d_phi * i as f64;
        let (c, s) = (phi.cos(), phi.sin());
        for j in 0..=n_z {
            let z = -h + 2.0 * h * j as f64 / n_z as f64;
            best = best.min((p - Vec3::new(r * c, r * s, z)).norm());
        }
        for j in 0..=n_rho {
            let rr = r * j as f64 / n_rho as f64;
            for sz in [-h, h] {
                best = best.min((p - Vec3::new(rr * c, rr * s, sz)).norm());
            }
        }
    }
    let res = 0.5 * ((r * d_phi).powi(2) + (2.0 * h / n_z as f64).max(r / n_rho as f64).powi(2)).sqrt();
    (best, res)
}

fn one_tip(radius: f64, parts: Vec<Part>, friction: FrictionLaw) -> ContactModel {
    let p = ContactParams { normal: NormalLaw::Linear { stiffness: 1e4, damping: 50.0 }, friction };
    ContactModel::new(p, vec![Tip { body: 0, center_body: Vec3::zeros(), radius }], parts).unwrap()
}

fn eval_one(cm: &ContactModel, x_tip: &Transform, x_target: &Transform, v_target: &Motion) -> (ContactRecord, Force) {
    let mut rec = [ContactRecord::default()];
    let mut f_robot = [Force::ZERO];
    let mut f_target = Force::ZERO;
    let mem = ContactMemory::new(1);
    cm.evaluate(&[*x_tip], &[Motion::ZERO], x_target, v_target, &mem, &mut rec, &mut f_robot, &mut f_target);
    (rec[0], f_target)
}

#[test]
fn sphere_cylinder_matches_brute_force() {
    let mut rng = Rng::new(0xC71_1DE4);
    let mut region = [0usize; 4]; // inside, side, cap, rim
    let (mut skipped, mut touching, mut sampled) = (0, 0, 0);
    let (mut worst_gap, mut worst_point, mut worst_normal, mut worst_sample) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for trial in 0..10_000 {
        let r = rng.range(0.05, 1.0);
        let h = rng.range(0.05, 1.5);
        let xc = rand_pose(&mut rng, 5.0);
        // cylinder coordinates: radius up to 1.8 r (area-uniform), height up to 1.8 h
        let rho = 1.8 * r * rng.uniform().sqrt();
        let phi = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
        let z = rng.range(-1.8, 1.8) * h;
        region[usize::from(rho > r) + 2 * usize::from(z.abs() > h)] += 1;
        let local = Vec3::new(rho * phi.cos(), rho * phi.sin(), z);
        let c = xc.act_point(&local);
        let radius = rng.range(1e-3, 0.3);
        let p = detect::sphere_cylinder(&c, radius, &xc, r, h);
        let (gap, q, n, dist, unique) = brute_force(&local, radius, r, h);
        let (point, normal) = (xc.act_point(&q), xc.rot * n);
        // the local point carries the ~1e-15 m rounding of the pose
        assert!((p.gap - gap).abs() <= 1e-12, "trial {trial}: gap {} vs brute force {gap}", p.gap);
        worst_gap = worst_gap.max((p.gap - gap).abs());
        if p.gap < 0.0 {
            touching += 1;
        }
        if trial % 50 == 0 {
            // no sample of the surface is nearer than the answer; the answer is within the
            // sampling's resolution of the nearest sample
            let lib = (p.point - c).norm();
            let (best, res) = sampled_distance(&local, r, h);
            assert!(lib <= best + 1e-12, "trial {trial}: a sample at {best} is nearer than {lib}");
            assert!(best - lib <= res, "trial {trial}: nearest sample {best}, answer {lib}, resolution {res}");
            worst_sample = worst_sample.max((best - lib) / res);
            sampled += 1;
        }
        if !unique {
            skipped += 1;
            continue;
        }
        assert!((p.point - point).norm() <= 1e-12, "trial {trial}: point {:?} vs {point:?}", p.point);
        let tol_n = 1e-12 + 1e-14 / dist;
        assert!((p.normal - normal).norm() <= tol_n, "trial {trial}: normal {:?} vs {normal:?}", p.normal);
        assert!((p.normal.norm() - 1.0).abs() <= 1e-14);
        worst_point = worst_point.max((p.point - point).norm());
        worst_normal = worst_normal.max((p.normal - normal).norm());
        // through ContactModel::evaluate, the cylinder offset inside a moving target, next to
        // a far panel box
        if trial % 10 == 0 {
            let centre = rand_vec(&mut rng, 1.0);
            let xt = xc.compose(&Transform::from_translation(-centre));
            let parts = vec![
                Part { center: centre, solid: Solid::Cylinder { radius: r, half_length: h } },
                Part::cuboid(centre + Vec3::new(20.0, 0.0, 0.0), Vec3::repeat(0.5)),
            ];
            let cm = one_tip(radius, parts, FrictionLaw::default());
            let xtip = Transform::new(rng.rotation(), c);
            let v = Motion::new(rand_vec(&mut rng, 1.0), rand_vec(&mut rng, 1.0));
            let (rec, _) = eval_one(&cm, &xtip, &xt, &v);
            assert_eq!(rec.target_part, 0);
            assert!((rec.gap - gap).abs() <= 1e-12);
            assert!((rec.point - point).norm() <= 1e-12);
            assert!((rec.normal - normal).norm() <= 1e-12 + 1e-14 / dist);
            assert_eq!(rec.in_contact, gap < 0.0);
        }
    }
    println!(
        "cylinder detection: regions inside/side/cap/rim {region:?}, {touching} touching, {skipped} near-ties skipped; worst gap {worst_gap:.1e} m, point {worst_point:.1e} m, normal {worst_normal:.1e}; {sampled} sampled, worst (nearest sample - answer) / resolution {worst_sample:.2}"
    );
    assert!(region.iter().all(|&n| n >= 1000), "regions {region:?}");
    assert!((1000..=9000).contains(&touching), "{touching} touching");
    assert!(skipped < 100, "{skipped} skipped");
}

#[test]
fn side_friction_brakes_the_spin_about_the_axis() {
    let (r, h, radius, d, omega) = (0.5, 1.5, 0.025, 1e-3, 0.35);
    let (mu, vs) = (0.08, 1e-3);
    let cm = one_tip(
        radius,
        vec![Part { center: Vec3::zeros(), solid: Solid::Cylinder { radius: r, half_length: h } }],
        FrictionLaw::Regularized { mu, speed: vs },
    );
    // a tilted target 6 m away, spinning about its own axis
    let xt = Transform::new(axis_angle(&Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7), Vec3::new(6.0, 0.3, -0.2));
    let vt = Motion::new(Vec3::new(0.0, 0.0, omega), Vec3::zeros());
    for (phi, z) in [(0.3, 0.2), (2.0, -1.1), (-2.5, 0.0)] {
        let local = Vec3::new((r + radius - d) * f64::cos(phi), (r + radius - d) * f64::sin(phi), z);
        let (rec, f_target) = eval_one(&cm, &Transform::from_translation(xt.act_point(&local)), &xt, &vt);
        assert!(rec.in_contact && (rec.gap + d).abs() <= 1e-12, "{rec:?}");
        let fn_ = 1e4 * d;
        // no normal motion: the damper adds nothing (the side point slides tangentially)
        assert!((rec.normal_force - fn_).abs() <= 1e-12 * fn_ + 1e-10, "{}", rec.normal_force);
        // torque about the axis through the centre: the normal force has no moment about it
        let axis = xt.rot * Vec3::z();
        let torque = (f_target.ang - xt.trans.cross(&f_target.lin)).dot(&axis);
        let expected = -mu * fn_ * r * (omega * r / vs).tanh();
        assert!((torque - expected).abs() <= 1e-12 * expected.abs() + 1e-14 * fn_, "{torque} vs {expected}");
    }
}

/// A target built from `params`, and a constant-twist motion `(R(t), o(t), vt(t))`: world
/// angular velocity `w`, origin velocity `v`.
fn motion(target: &Target, w: Vec3, v: Vec3, t: f64) -> (Transform, [f64; 6]) {
    let r0 = quat_to_matrix(&target.q0[3..7]);
    let o0 = Vec3::new(target.q0[0], target.q0[1], target.q0[2]);
    let rot = axis_angle(&w.normalize(), w.norm() * t) * r0;
    let (wb, vb) = (rot.transpose() * w, rot.transpose() * v);
    (Transform::new(rot, o0 + v * t), [wb.x, wb.y, wb.z, vb.x, vb.y, vb.z])
}

#[test]
fn patch_rates_match_finite_differences() {
    let mut rng = Rng::new(77);
    let faces = [
        (TargetShape::Box, ContactFace::PlusX),
        (TargetShape::Box, ContactFace::MinusX),
        (TargetShape::Box, ContactFace::PlusY),
        (TargetShape::Box, ContactFace::MinusY),
        (TargetShape::Box, ContactFace::PlusZ),
        (TargetShape::Box, ContactFace::MinusZ),
        (TargetShape::Cylinder, ContactFace::Side),
        (TargetShape::Cylinder, ContactFace::PlusZ),
        (TargetShape::Cylinder, ContactFace::MinusZ),
    ];
    let (mut worst_rate, mut worst_acc) = (0.0f64, 0.0f64);
    for (shape, face) in faces {
        for _ in 0..20 {
            let size = match shape {
                TargetShape::Box => [rng.range(0.5, 2.0), rng.range(0.5, 2.0), rng.range(0.5, 2.0)],
                TargetShape::Cylinder => {
                    let dia = rng.range(0.5, 2.0);
                    [dia, dia, rng.range(1.0, 4.0)]
                }
            };
            let params = TargetParams {
                shape,
                contact_face: face,
                size,
                attitude_rpy_deg: [rng.range(-30.0, 30.0), rng.range(-30.0, 30.0), rng.range(-180.0, 180.0)],
                ..Default::default()
            };
            let target = params.build().unwrap();
            let w = rand_vec(&mut rng, 0.5);
            let v = rand_vec(&mut rng, 0.2);
            let t = rng.range(0.0, 5.0);
            if face == ContactFace::Side {
                // away from the patch's singularity (the axis turned towards the hand), where
                // the rates grow as 1 / |a x d|^k
                let (x, _) = motion(&target, w, v, t);
                if (x.rot * Vec3::z()).cross(&target.side_direction).norm() < 0.5 {
                    continue;
                }
            }
            for arm in 0..2 {
                let at = |t: f64| {
                    let (x, vt) = motion(&target, w, v, t);
                    target.patch(arm, &x, &vt)
                };
                let p = at(t);
                let (h1, h2) = (1e-4, 1e-3);
                let (a, b) = (at(t + h1), at(t - h1));
                let (c, d) = (at(t + h2), at(t - h2));
                let fd_v = (a.point - b.point) / (2.0 * h1);
                let fd_nd = (a.normal - b.normal) / (2.0 * h1);
                let fd_a = (c.point - 2.0 * p.point + d.point) / (h2 * h2);
                let fd_ndd = (c.normal - 2.0 * p.normal + d.normal) / (h2 * h2);
                let e_rate = (fd_v - p.velocity).norm().max((fd_nd - p.normal_rate).norm());
                let e_acc = (fd_a - p.acceleration).norm().max((fd_ndd - p.normal_acc).norm());
                assert!(e_rate <= 1e-8, "{shape:?} {face:?} arm {arm}: rate error {e_rate:.1e}");
                assert!(e_acc <= 1e-6, "{shape:?} {face:?} arm {arm}: acceleration error {e_acc:.1e}");
                worst_rate = worst_rate.max(e_rate);
                worst_acc = worst_acc.max(e_acc);
                assert!((p.normal.norm() - 1.0).abs() <= 1e-14);
                let (x, _) = motion(&target, w, v, t);
                let o = x.trans;
                if face == ContactFace::Side {
                    // the side point facing the approach direction d: n = (a x d) x a / |a x d|
                    let axis = x.rot * Vec3::z();
                    let dir = if arm == 0 { target.side_direction } else { -target.side_direction };
                    let n2 = axis.cross(&dir).cross(&axis).normalize();
                    assert!((p.normal - n2).norm() <= 1e-14, "{:?} vs {n2:?}", p.normal);
                    let rel = p.point - o;
                    assert!(rel.dot(&axis).abs() <= 1e-14);
                    assert!(((rel - axis * rel.dot(&axis)).norm() - 0.5 * size[0]).abs() <= 1e-14);
                } else {
                    // a flat face: arm 1 on the named face, arm 2 on the opposite one
                    let (k, s) = face.axis_sign().unwrap();
                    let s = if arm == 0 { s } else { -s };
                    let mut e = Vec3::zeros();
                    e[k] = s;
                    assert!((p.normal - x.rot * e).norm() <= 1e-15);
                    assert!((x.act_inv_point(&p.point) - e * (0.5 * size[k])).norm() <= 1e-14);
                }
            }
        }
    }
    println!("patch rates: worst rate error {worst_rate:.1e}, acceleration error {worst_acc:.1e}");
}

#[test]
fn box_face_patch_is_the_former_expression_bit_for_bit() {
    let mut rng = Rng::new(5);
    let target = TargetParams { size: [1.0, 1.3, 0.7], ..Default::default() }.build().unwrap();
    let h = target.half_size;
    for _ in 0..100 {
        let wt = rand_pose(&mut rng, 6.0);
        let vt: [f64; 6] = std::array::from_fn(|_| rng.range(-1.0, 1.0));
        for arm in 0..2 {
            let s = if arm == 0 { 1.0 } else { -1.0 };
            let p = target.patch(arm, &wt, &vt);
            let omega_w = wt.rot * Vec3::new(vt[0], vt[1], vt[2]);
            let n = wt.rot * Vec3::new(0.0, s, 0.0);
            let nd = omega_w.cross(&n);
            let r = wt.rot * Vec3::new(0.0, s * h.y, 0.0);
            let v_origin = wt.rot * Vec3::new(vt[3], vt[4], vt[5]);
            assert_eq!(p.normal, n);
            assert_eq!(p.normal_rate, nd);
            assert_eq!(p.normal_acc, omega_w.cross(&nd));
            assert_eq!(p.point, wt.act_point(&Vec3::new(0.0, s * h.y, 0.0)));
            assert_eq!(p.point, wt.trans + r);
            assert_eq!(p.velocity, v_origin + omega_w.cross(&r));
            assert_eq!(p.acceleration, omega_w.cross(&omega_w.cross(&r)));
        }
    }
}

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn shapes_and_faces_are_validated() {
    let cyl = TargetParams {
        shape: TargetShape::Cylinder,
        mass: 1500.0,
        size: [1.0, 1.0, 3.0],
        contact_face: ContactFace::Side,
        ..Default::default()
    };
    let t = cyl.build().unwrap();
    assert_eq!(t.shape, Solid::Cylinder { radius: 0.5, half_length: 1.5 });
    assert_eq!(t.half_size, Vec3::new(0.5, 0.5, 1.5));
    // m (3 r^2 + L^2) / 12 = 1500 (0.75 + 9) / 12, m r^2 / 2 = 1500 0.25 / 2
    let i = t.inertia().inertia_com();
    assert!((i[(0, 0)] - 1218.75).abs() <= 1e-9 && (i[(1, 1)] - 1218.75).abs() <= 1e-9);
    assert!((i[(2, 2)] - 187.5).abs() <= 1e-9);
    assert_eq!(t.parts().len(), 1);
    // the rim points' hull contains the cylinder: every rim point at least r from the axis
    let corners = t.corners();
    assert_eq!(corners.len(), 32);
    assert!(corners.iter().all(|c| c.xy().norm() >= 0.5 && c.z.abs() == 1.5));
    for face in [ContactFace::PlusZ, ContactFace::MinusZ] {
        assert!(TargetParams { contact_face: face, ..cyl.clone() }.build().is_ok());
    }
    for face in [ContactFace::PlusX, ContactFace::MinusX, ContactFace::PlusY, ContactFace::MinusY] {
        let e = TargetParams { contact_face: face, ..cyl.clone() }.build().unwrap_err();
        assert_eq!(field_of(e), "target.contact_face");
    }
    let e = TargetParams { size: [1.0, 1.2, 3.0], ..cyl.clone() }.build().unwrap_err();
    assert_eq!(field_of(e), "target.size[1]");
    let e = TargetParams { contact_face: ContactFace::Side, ..Default::default() }.build().unwrap_err();
    assert_eq!(field_of(e), "target.contact_face");
    // through the scenario parser: names, a located error for an override
    let sc = detumble::sim::output::parse_scenario(
        "[target]\nshape = \"cylinder\"\nsize = [1.0, 1.0, 3.0]\ncontact_face = \"side\"\n",
        "t.toml",
        &[],
    )
    .unwrap();
    assert_eq!((sc.target.shape, sc.target.contact_face), (TargetShape::Cylinder, ContactFace::Side));
    let sc = detumble::sim::output::parse_scenario("", "t.toml", &["target.contact_face=-y".into()]).unwrap();
    assert_eq!(sc.target.contact_face, ContactFace::MinusY);
    let e = detumble::sim::output::parse_scenario("", "t.toml", &["target.contact_face=side".into()]).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("target.contact_face") && msg.contains("--set target.contact_face=side"), "{msg}");
}
