//! Forward kinematics: poses, twists and spatial accelerations of every body (RBDA §4.4).

use super::Data;
use crate::math::Motion;
use crate::model::Model;

/// Computes body placements for `q`, and if given, twists for `v` and spatial accelerations
/// for `a` (all in body frames; accelerations exclude gravity).
///
/// `q` has length `nq`, `v` and `a` length `nv`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64], v: Option<&[f64]>, a: Option<&[f64]>) {
    debug_assert_eq!(q.len(), model.nq());
    for (i, body) in model.bodies().iter().enumerate() {
        let qi = &q[model.q_range(i)];
        // placement: parent_from_body = placement * X_J(q)
        let x = model.parent_from_body(i, qi);
        data.parent_from_body[i] = x;
        let k = model.rot_kind(i);
        data.world_from_body[i] = match body.parent {
            Some(p) => data.world_from_body[p].compose_axis(&x, k),
            None => x,
        };
        let Some(v) = v else { continue };
        // twist: v_i = X_up v_parent + S qdot
        let vr = model.v_range(i);
        let vj = body.joint.motion(&v[vr.clone()]);
        let v_par = match body.parent {
            Some(p) => x.act_inv_motion_axis(&data.v[p], k),
            None => Motion::ZERO,
        };
        let vi = v_par + vj;
        data.v[i] = vi;
        let Some(a) = a else { continue };
        // acceleration: a_i = X_up a_parent + S qddot + v_i x S qdot
        let aj = body.joint.motion(&a[vr]);
        let a_par = match body.parent {
            Some(p) => x.act_inv_motion_axis(&data.a[p], k),
            None => Motion::ZERO,
        };
        data.a[i] = a_par + aj + body.joint.cross_joint_motion(&vi, &vj);
    }
}
