//! Recursive Newton-Euler inverse dynamics (RBDA Table 5.1).

use super::Data;
use crate::math::{Force, Motion};
use crate::model::Model;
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
    for (i, body) in model.bodies().iter().enumerate() {
        let vr = model.v_range(i);
        let x = &data.parent_from_body[i];
        let vj = body.joint.motion(&v[vr.clone()]);
        let aj = body.joint.motion(&a[vr]);
        let a_par = match body.parent {
            Some(p) => x.act_inv_motion_axis(&data.a[p], model.rot_kind(i)),
            None => x.act_inv_motion(&a0),
        };
        let vi = data.v[i];
        let ai = a_par + aj + body.joint.cross_joint_motion(&vi, &vj);
        data.a[i] = ai;
        let inertia = &body.inertia;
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
    for i in (0..model.nb()).rev() {
        let body = &model.bodies()[i];
        let vr = model.v_range(i);
        body.joint.project_force(&data.f[i], &mut data.tau.as_mut_slice()[vr]);
        if let Some(p) = body.parent {
            let fp = data.parent_from_body[i].act_force_axis(&data.f[i], model.rot_kind(i));
            data.f[p] += fp;
        }
    }
    &data.tau
}
