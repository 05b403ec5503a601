//! Articulated-body algorithm for forward dynamics (RBDA Table 7.1, floating base as in §9.3).

use super::Data;
use crate::math::{Force, Mat6, Motion, Offset, Planar, Transform, Vec6};
use crate::model::{Joint, Link, LinkKind, Model};
use nalgebra::{DVector, Matrix3, Vector3};

/// Joint accelerations `ddq` for configuration `q`, velocity `v`, joint forces `tau` and
/// external world-frame forces `f_ext` (per body, about the world origin). Writes `data.ddq`.
///
/// Symbols follow RBDA: `IA` = `ia`, `pA` = `pa`, `U`, `D`, `u`, `c`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> &'d DVector<f64> {
    debug_assert_eq!(q.len(), model.nq());
    debug_assert_eq!(v.len(), model.nv());
    debug_assert_eq!(tau.len(), model.nv());
    let bodies = model.bodies();
    // pass 1: kinematics, then velocity-product accelerations and bias forces
    super::forward_kinematics(model, data, q, Some(v), None);
    for (i, link) in model.links().iter().enumerate() {
        let vi = data.v[i];
        data.c[i] = match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => Planar::<0>::cross_rate(&vi, sign * v[link.v]),
            LinkKind::RevAxis { axis: 1, sign } => Planar::<1>::cross_rate(&vi, sign * v[link.v]),
            LinkKind::RevAxis { sign, .. } => Planar::<2>::cross_rate(&vi, sign * v[link.v]),
            LinkKind::General => {
                let joint = &bodies[i].joint;
                joint.cross_joint_motion(&vi, &joint.motion(&v[model.v_range(i)]))
            }
        };
        let inertia = &bodies[i].inertia;
        data.ia[i] = inertia.to_matrix();
        let mut pa = vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(fe) = f_ext.filter(|fe| fe[i] != Force::ZERO) {
            pa -= data.world_from_body[i].act_inv_force(&fe[i]);
        }
        data.pa[i] = pa;
    }
    // pass 2: articulated inertias and bias forces, leaves to root
    for i in (0..model.nb()).rev() {
        let link = &model.links()[i];
        match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => {
                by_offset!(link, o, revolute_backward::<0>(data, i, link, sign, tau, o))
            }
            LinkKind::RevAxis { axis: 1, sign } => {
                by_offset!(link, o, revolute_backward::<1>(data, i, link, sign, tau, o))
            }
            LinkKind::RevAxis { sign, .. } => by_offset!(link, o, revolute_backward::<2>(data, i, link, sign, tau, o)),
            LinkKind::General => general_backward(model, data, i, tau),
        }
    }
    // pass 3: accelerations, root to leaves
    let a0 = Motion::new(Vector3::zeros(), -model.gravity());
    for (i, link) in model.links().iter().enumerate() {
        let ai = match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => {
                by_offset!(link, o, revolute_forward::<0>(data, i, link, sign, &a0, o))
            }
            LinkKind::RevAxis { axis: 1, sign } => {
                by_offset!(link, o, revolute_forward::<1>(data, i, link, sign, &a0, o))
            }
            LinkKind::RevAxis { sign, .. } => by_offset!(link, o, revolute_forward::<2>(data, i, link, sign, &a0, o)),
            LinkKind::General => general_forward(model, data, i, &a0),
        };
        data.a[i] = ai;
    }
    &data.ddq
}

/// Pass 2 for a revolute joint about `sign * e_K` behind a translation-only placement (its
/// translation `trans`): `U` is a column of `IA`, `D` its diagonal entry, the transform to the
/// parent turns one plane.
#[inline(always)]
fn revolute_backward<const K: usize>(
    data: &mut Data,
    i: usize,
    link: &Link,
    sign: f64,
    tau: &[f64],
    trans: &impl Offset,
) {
    let ia = data.ia[i];
    let pa = data.pa[i].to_vector();
    let u: Vec6 = ia.column(K) * sign;
    let dinv = 1.0 / ia[(K, K)];
    let uu = tau[link.v] - sign * pa[K];
    data.ab_u[i].set_column(0, &u);
    data.ab_dinv[i][(0, 0)] = dinv;
    data.ab_uu[i][0] = uu;
    let Some(p) = link.parent else { return };
    let ia_a = minus_outer(&ia, &u, &(u * dinv));
    let pa_a = Force::from_vector(&(pa + ia_a * data.c[i].to_vector() + u * (uu * dinv)));
    let x = &data.parent_from_body[i];
    let r = Planar::<K>::of_matrix(&x.rot);
    add_to(&mut data.ia[p], &Transform::act_mat6_planar_by(&r, trans, &ia_a));
    data.pa[p] += r.force_to_parent(trans, &pa_a);
}

/// Pass 3 for a revolute joint about `sign * e_K` behind a translation-only placement (its
/// translation `trans`).
#[inline(always)]
fn revolute_forward<const K: usize>(
    data: &mut Data,
    i: usize,
    link: &Link,
    sign: f64,
    a0: &Motion,
    trans: &impl Offset,
) -> Motion {
    let x = &data.parent_from_body[i];
    let r = Planar::<K>::of_matrix(&x.rot);
    let ap = match link.parent {
        Some(p) => &data.a[p],
        None => a0,
    };
    let a_par = r.inv_motion(trans, ap);
    let mut a = a_par + data.c[i];
    let u = data.ab_u[i].column(0);
    let qdd = data.ab_dinv[i][(0, 0)] * (data.ab_uu[i][0] - u.dot(&a.to_vector()));
    data.ddq[link.v] = qdd;
    a.ang[K] += sign * qdd;
    a
}

/// Pass 2 for any joint.
fn general_backward(model: &Model, data: &mut Data, i: usize, tau: &[f64]) {
    let body = &model.bodies()[i];
    let vr = model.v_range(i);
    let ia = data.ia[i];
    let pa = data.pa[i].to_vector();
    let (ia_a, pa_a) = match body.joint {
        Joint::Revolute { .. } | Joint::Prismatic { .. } => {
            let s = body.joint.subspace_column(0).to_vector();
            let u = ia * s;
            let d = s.dot(&u);
            let uu = tau[vr.start] - s.dot(&pa);
            let dinv = 1.0 / d;
            data.ab_u[i].set_column(0, &u);
            data.ab_dinv[i][(0, 0)] = dinv;
            data.ab_uu[i][0] = uu;
            if body.parent.is_none() {
                return;
            }
            let ia_a = minus_outer(&ia, &u, &(u * dinv));
            (ia_a, pa + ia_a * data.c[i].to_vector() + u * (uu * dinv))
        }
        Joint::Spherical => {
            // S = [I3; 0]: U = IA[:, 0..3], D = IA[0..3, 0..3]
            let u = ia.fixed_view::<6, 3>(0, 0).into_owned();
            let d: Matrix3<f64> = ia.fixed_view::<3, 3>(0, 0).into_owned();
            let dinv = d.try_inverse().unwrap_or_else(Matrix3::zeros);
            let uu = Vector3::new(tau[vr.start], tau[vr.start + 1], tau[vr.start + 2]) - pa.fixed_rows::<3>(0);
            data.ab_u[i].fixed_view_mut::<6, 3>(0, 0).copy_from(&u);
            data.ab_dinv[i].fixed_view_mut::<3, 3>(0, 0).copy_from(&dinv);
            data.ab_uu[i].fixed_rows_mut::<3>(0).copy_from(&uu);
            if body.parent.is_none() {
                return;
            }
            let udinv = u * dinv;
            let ia_a = ia - udinv * u.transpose();
            (ia_a, pa + ia_a * data.c[i].to_vector() + udinv * uu)
        }
        Joint::Free => {
            // root only (checked at build): D = IA, u = tau - pA; D's Cholesky factor is kept
            // (zero if D is not positive definite) for the solve of pass 3
            data.ab_dinv[i] = ia.cholesky().map(|c| c.unpack()).unwrap_or_else(Mat6::zeros);
            data.ab_uu[i] = Vec6::from_column_slice(&tau[vr]) - pa;
            return;
        }
        Joint::Fixed => {
            if body.parent.is_none() {
                return;
            }
            (ia, pa + ia * data.c[i].to_vector())
        }
    };
    let p = body.parent.expect("non-root by construction");
    let x = &data.parent_from_body[i];
    let f = Force::from_vector(&pa_a);
    if model.links()[i].fixed_axes {
        // no rotation between the frames: only the shift to the parent's origin
        add_to(&mut data.ia[p], &x.act_mat6_translation(&ia_a));
        data.pa[p] += Force::new(f.ang + x.trans.cross(&f.lin), f.lin);
    } else {
        add_to(&mut data.ia[p], &x.act_mat6(&ia_a));
        data.pa[p] += x.act_force(&f);
    }
}

/// `a - u w^T`.
#[inline(always)]
fn minus_outer(a: &Mat6, u: &Vec6, w: &Vec6) -> Mat6 {
    let mut o = *a;
    for (col, wc) in o.as_mut_slice().chunks_exact_mut(6).zip(w.iter()) {
        for (x, ur) in col.iter_mut().zip(u.iter()) {
            *x -= ur * wc;
        }
    }
    o
}

/// `a += b`, entry by entry.
#[inline(always)]
fn add_to(a: &mut Mat6, b: &Mat6) {
    for (a, b) in a.as_mut_slice().iter_mut().zip(b.as_slice()) {
        *a += b;
    }
}

/// `D^-1 u` from the lower Cholesky factor `l` of `D` (a zero factor gives zero).
#[inline]
fn cholesky_solve6(l: &Mat6, u: &Vec6) -> Vec6 {
    let mut y = *u;
    if l[(0, 0)] == 0.0 {
        return Vec6::zeros();
    }
    for r in 0..6 {
        let mut acc = y[r];
        for c in 0..r {
            acc -= l[(r, c)] * y[c];
        }
        y[r] = acc / l[(r, r)];
    }
    for r in (0..6).rev() {
        let mut acc = y[r];
        for c in r + 1..6 {
            acc -= l[(c, r)] * y[c];
        }
        y[r] = acc / l[(r, r)];
    }
    y
}

/// Pass 3 for any joint.
fn general_forward(model: &Model, data: &mut Data, i: usize, a0: &Motion) -> Motion {
    let body = &model.bodies()[i];
    let x = &data.parent_from_body[i];
    let a_par = match body.parent {
        Some(p) => x.act_inv_motion(&data.a[p]),
        None => x.act_inv_motion(a0),
    };
    let ap = (a_par + data.c[i]).to_vector();
    let vs = model.v_index(i);
    let ai = match body.joint {
        Joint::Revolute { .. } | Joint::Prismatic { .. } => {
            let u = data.ab_u[i].column(0);
            let qdd = data.ab_dinv[i][(0, 0)] * (data.ab_uu[i][0] - u.dot(&ap));
            data.ddq[vs] = qdd;
            ap + body.joint.subspace_column(0).to_vector() * qdd
        }
        Joint::Spherical => {
            let u = data.ab_u[i].fixed_view::<6, 3>(0, 0);
            let dinv = data.ab_dinv[i].fixed_view::<3, 3>(0, 0);
            let qdd = dinv * (data.ab_uu[i].fixed_rows::<3>(0) - u.transpose() * ap);
            data.ddq.as_mut_slice()[vs..vs + 3].copy_from_slice(qdd.as_slice());
            let mut a = ap;
            a[0] += qdd[0];
            a[1] += qdd[1];
            a[2] += qdd[2];
            a
        }
        Joint::Free => {
            // IA (a' + qdd) = u  =>  qdd = IA^-1 u - a'
            let qdd = cholesky_solve6(&data.ab_dinv[i], &data.ab_uu[i]) - ap;
            data.ddq.as_mut_slice()[vs..vs + 6].copy_from_slice(qdd.as_slice());
            ap + qdd
        }
        Joint::Fixed => ap,
    };
    Motion::from_vector(&ai)
}
