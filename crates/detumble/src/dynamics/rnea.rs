//! Recursive Newton-Euler inverse dynamics (RBDA Table 5.1).

use super::Data;
use crate::math::{Force, Motion, Offset, Planar, Transform};
use crate::model::{Link, LinkKind, Model};
use nalgebra::DVector;

/// Joint forces `tau = M(q) a + h(q, v) - J^T f_ext` for configuration `q`, velocity `v` and
/// acceleration `a`; `f_ext` holds one world-frame spatial force per body (about the world
/// origin). Writes `data.tau` (and kinematics, `data.a`, `data.f`) and returns it.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: Option<&[Force]>,
) -> &'d DVector<f64> {
    debug_assert_eq!(q.len(), model.nq());
    debug_assert_eq!(v.len(), model.nv());
    debug_assert_eq!(a.len(), model.nv());
    // kinematics: placements and twists, then the dynamics passes on them
    super::forward_kinematics(model, data, q, Some(v), None);
    rnea_on_kinematics(model, data, v, a, f_ext)
}

/// RNEA on kinematics already in `data` (`parent_from_body`, `world_from_body` and the twists
/// `v` of the same `q`, `v`, e.g. from [`super::forward_kinematics`]): only the accelerations,
/// the body forces and the backward pass are computed. Writes `data.a`, `data.f`, `data.tau`.
pub fn rnea_on_kinematics<'d>(
    model: &Model,
    data: &'d mut Data,
    v: &[f64],
    a: &[f64],
    f_ext: Option<&[Force]>,
) -> &'d DVector<f64> {
    let a0 = Motion::new(nalgebra::Vector3::zeros(), -model.gravity());
    for (i, link) in model.links().iter().enumerate() {
        let ai = match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => {
                by_offset!(link, o, revolute_acceleration::<0>(data, i, link, sign, v, a, &a0, o))
            }
            LinkKind::RevAxis { axis: 1, sign } => {
                by_offset!(link, o, revolute_acceleration::<1>(data, i, link, sign, v, a, &a0, o))
            }
            LinkKind::RevAxis { sign, .. } => {
                by_offset!(link, o, revolute_acceleration::<2>(data, i, link, sign, v, a, &a0, o))
            }
            LinkKind::General => general_acceleration(model, data, i, v, a, &a0),
        };
        data.a[i] = ai;
        let vi = data.v[i];
        let inertia = &model.bodies()[i].inertia;
        let mut fi = if model.is_massless(i) {
            Force::ZERO
        } else {
            inertia.mul_motion(&ai) + vi.cross_force(&inertia.mul_motion(&vi))
        };
        // (most bodies carry no external force: skip the transform for those)
        if let Some(fe) = f_ext.filter(|fe| fe[i] != Force::ZERO) {
            fi -= data.world_from_body[i].act_inv_force(&fe[i]);
        }
        data.f[i] = fi;
    }
    // backward pass: tau_i = S_i^T f_i, f_parent += X_up^T f_i
    let tau = data.tau.as_mut_slice();
    for (i, link) in model.links().iter().enumerate().rev() {
        let fi = data.f[i];
        let x = &data.parent_from_body[i];
        let fp = match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => {
                by_offset!(link, o, revolute_force::<0>(x, o, &fi, sign, &mut tau[link.v]))
            }
            LinkKind::RevAxis { axis: 1, sign } => {
                by_offset!(link, o, revolute_force::<1>(x, o, &fi, sign, &mut tau[link.v]))
            }
            LinkKind::RevAxis { sign, .. } => {
                by_offset!(link, o, revolute_force::<2>(x, o, &fi, sign, &mut tau[link.v]))
            }
            LinkKind::General => {
                model.bodies()[i].joint.project_force(&fi, &mut tau[link.v..link.v + link.nv]);
                x.act_force(&fi)
            }
        };
        if let Some(p) = link.parent {
            data.f[p] += fp;
        }
    }
    &data.tau
}

/// `a_i = X_up a_parent + S qddot + v_i x S qdot` for a revolute joint about `sign * e_K`
/// behind a translation-only placement (`a_parent = -gravity` for a root).
#[inline(always)]
fn revolute_acceleration<const K: usize>(
    data: &Data,
    i: usize,
    link: &Link,
    sign: f64,
    v: &[f64],
    a: &[f64],
    a0: &Motion,
    trans: &impl Offset,
) -> Motion {
    let x = &data.parent_from_body[i];
    let r = Planar::<K>::of_matrix(&x.rot);
    let ap = match link.parent {
        Some(p) => &data.a[p],
        None => a0,
    };
    let mut ai = r.inv_motion(trans, ap);
    let (vi, qd) = (&data.v[i], sign * v[link.v]);
    ai += Planar::<K>::cross_rate(vi, qd);
    ai.ang[K] += sign * a[link.v];
    ai
}

/// The same for any joint, through its own motion subspace.
fn general_acceleration(model: &Model, data: &Data, i: usize, v: &[f64], a: &[f64], a0: &Motion) -> Motion {
    let body = &model.bodies()[i];
    let vr = model.v_range(i);
    let x = &data.parent_from_body[i];
    let vj = body.joint.motion(&v[vr.clone()]);
    let aj = body.joint.motion(&a[vr]);
    let a_par = match body.parent {
        Some(p) => x.act_inv_motion(&data.a[p]),
        None => x.act_inv_motion(a0),
    };
    a_par + aj + body.joint.cross_joint_motion(&data.v[i], &vj)
}

/// `tau = S^T f` into `tau` and `X_up^T f` (the force on the parent, parent frame) for a
/// revolute joint about `sign * e_K` behind a translation-only placement `x` (its translation
/// `trans`).
#[inline(always)]
fn revolute_force<const K: usize>(x: &Transform, trans: &impl Offset, f: &Force, sign: f64, tau: &mut f64) -> Force {
    *tau = sign * f.ang[K];
    let r = Planar::<K>::of_matrix(&x.rot);
    r.force_to_parent(trans, f)
}
