//! Forward kinematics: poses, twists and spatial accelerations of every body (RBDA §4.4).

use super::Data;
use crate::math::sincos::{sin_cos, sin_cos2};
use crate::math::so3::axis_angle_sc;
use crate::math::{Motion, Offset, Planar, Transform};
use crate::model::{Joint, Link, LinkKind, Model};

/// Computes body placements for `q`, and if given, twists for `v` and spatial accelerations
/// for `a` (all in body frames; accelerations exclude gravity).
///
/// `q` has length `nq`, `v` and `a` length `nv`. A revolute joint about a coordinate axis
/// behind a translation-only placement (the paper robot's arm joints, with their default axes) takes a pass
/// specialized at compile time for its axis ([`Planar`]); any other joint the general one.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64], v: Option<&[f64]>, a: Option<&[f64]>) {
    debug_assert_eq!(q.len(), model.nq());
    // the joint placements first (their sines and cosines two at a time), then the pass
    joint_placements(model, data, q);
    for (i, link) in model.links().iter().enumerate() {
        if link.parent.is_none() {
            data.parent_from_body[i] = model.parent_from_body(i, &q[model.q_range(i)]);
        }
        match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => {
                by_offset!(link, o, revolute_body::<0>(data, i, link, sign, v, a, o))
            }
            LinkKind::RevAxis { axis: 1, sign } => {
                by_offset!(link, o, revolute_body::<1>(data, i, link, sign, v, a, o))
            }
            LinkKind::RevAxis { sign, .. } => by_offset!(link, o, revolute_body::<2>(data, i, link, sign, v, a, o)),
            LinkKind::General => general_body(model, data, i, v, a),
        }
    }
}

/// `parent_from_body` of every body that has a parent for `q`, and nothing else: what the
/// CRBA reads (it works in body frames only, and a root's placement in the world does not
/// enter `M`), as [`forward_kinematics`] computes it. The roots' entries are left as they were.
pub fn joint_placements(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.nq());
    let (links, bodies) = (model.links(), model.bodies());
    // a revolute joint behind a translation-only placement: its rotation from the sine and
    // cosine of its angle alone, which are taken two at a time (`sin_cos2`), the odd one alone
    let paired = |i: usize| match links[i].kind {
        LinkKind::RevAxis { .. } => true,
        LinkKind::General => matches!(bodies[i].joint, Joint::Revolute { .. }) && model.placement_is_translation(i),
    };
    let mut pending: Option<usize> = None;
    for (i, link) in links.iter().enumerate().filter(|(_, l)| l.parent.is_some()) {
        if !paired(i) {
            data.parent_from_body[i] = model.parent_from_body(i, &q[model.q_range(i)]);
            continue;
        }
        match pending.take() {
            None => pending = Some(i),
            Some(j) => {
                let [(sj, cj), (si, ci)] = sin_cos2([q[links[j].q], q[link.q]]);
                data.parent_from_body[j] = revolute_placement(model, j, sj, cj);
                data.parent_from_body[i] = revolute_placement(model, i, si, ci);
            }
        }
    }
    if let Some(j) = pending {
        let (s, c) = sin_cos(q[links[j].q]);
        data.parent_from_body[j] = revolute_placement(model, j, s, c);
    }
}

/// The placement of body `i`'s revolute joint behind a translation-only placement, from the
/// sine and cosine of its angle (as [`Model::parent_from_body`] computes it: a coordinate
/// axis's planar matrix, Rodrigues otherwise).
#[inline(always)]
fn revolute_placement(model: &Model, i: usize, s: f64, c: f64) -> Transform {
    let link = &model.links()[i];
    let m = match (link.kind, &model.bodies()[i].joint) {
        (LinkKind::RevAxis { axis: 0, sign }, _) => Planar::<0> { c, s: s * sign }.matrix(),
        (LinkKind::RevAxis { axis: 1, sign }, _) => Planar::<1> { c, s: s * sign }.matrix(),
        (LinkKind::RevAxis { sign, .. }, _) => Planar::<2> { c, s: s * sign }.matrix(),
        (_, Joint::Revolute { axis }) => axis_angle_sc(axis, s, c),
        _ => unreachable!("a revolute joint"),
    };
    Transform::new(m, link.trans)
}

/// One body on a revolute joint about `sign * e_K` behind the translation `link.trans` (as the
/// [`Offset`] `p`).
#[inline(always)]
fn revolute_body<const K: usize>(
    data: &mut Data,
    i: usize,
    link: &Link,
    sign: f64,
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    p: &impl Offset,
) {
    let r = Planar::<K>::of_matrix(&data.parent_from_body[i].rot);
    data.world_from_body[i] = match link.parent {
        Some(par) => {
            let w = &data.world_from_body[par];
            Transform::new(r.left_mul(&w.rot), w.trans + p.turned(&w.rot))
        }
        None => Transform::new(r.matrix(), link.trans),
    };
    let Some(v) = v else { return };
    // v_i = X_up v_parent + S qdot, S = sign e_K
    let qd = sign * v[link.v];
    let mut vi = match link.parent {
        Some(par) => {
            let vp = &data.v[par];
            r.inv_motion(p, vp)
        }
        None => Motion::ZERO,
    };
    vi.ang[K] += qd;
    data.v[i] = vi;
    let Some(a) = a else { return };
    // a_i = X_up a_parent + S qddot + v_i x S qdot
    let mut ai = match link.parent {
        Some(par) => {
            let ap = &data.a[par];
            r.inv_motion(p, ap)
        }
        None => Motion::ZERO,
    };
    ai += Planar::<K>::cross_rate(&vi, qd);
    ai.ang[K] += sign * a[link.v];
    data.a[i] = ai;
}

/// One body on any joint: `placement * X_J(q)` (already in `data.parent_from_body`), the
/// joint's own motion subspace.
fn general_body(model: &Model, data: &mut Data, i: usize, v: Option<&[f64]>, a: Option<&[f64]>) {
    let body = &model.bodies()[i];
    let x = data.parent_from_body[i];
    data.world_from_body[i] = match body.parent {
        Some(p) => data.world_from_body[p].compose(&x),
        None => x,
    };
    let Some(v) = v else { return };
    // twist: v_i = X_up v_parent + S qdot
    let vr = model.v_range(i);
    let vj = body.joint.motion(&v[vr.clone()]);
    let v_par = match body.parent {
        Some(p) => x.act_inv_motion(&data.v[p]),
        None => Motion::ZERO,
    };
    let vi = v_par + vj;
    data.v[i] = vi;
    let Some(a) = a else { return };
    // acceleration: a_i = X_up a_parent + S qddot + v_i x S qdot
    let aj = body.joint.motion(&a[vr]);
    let a_par = match body.parent {
        Some(p) => x.act_inv_motion(&data.a[p]),
        None => Motion::ZERO,
    };
    data.a[i] = a_par + aj + body.joint.cross_joint_motion(&vi, &vj);
}
