//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::math::{Force, Motion};
use crate::model::Model;
use nalgebra::DMatrix;

/// Joint-space mass matrix `M(q)` (full symmetric, `nv x nv`) into `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    for (i, body) in model.bodies().iter().enumerate() {
        let x = model.parent_from_body(i, &q[model.q_range(i)]);
        data.parent_from_body[i] = x;
        data.world_from_body[i] = match body.parent {
            Some(p) => data.world_from_body[p].compose_axis(&x, model.rot_kind(i)),
            None => x,
        };
    }
    crba_from_placements(model, data);
    &data.mass_matrix
}

/// CRBA on placements already in `data.world_from_body`.
///
/// Composite inertias are accumulated in **world-aligned axes about each body's own origin**
/// (every parallel-axis shift is a local link offset, so the round-off is that of a local
/// CRBA; about the world origin, light links far from it would lose ~1e-8 relative). Each row's
/// force `F = Ic_i S_i` is then moved once to the world origin, where the motion subspaces are
/// also expressed, so `M_ij = S_j . F` costs one dot product per ancestor DOF (Pinocchio's
/// WORLD convention for the products).
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data) {
    let bodies = model.bodies();
    for (i, body) in bodies.iter().enumerate() {
        let x = &data.world_from_body[i];
        data.ic[i] = body.inertia.rotated(&x.rot);
        let vi = model.v_index(i);
        for k in 0..body.joint.nv() {
            data.s_world[vi + k] = x.act_motion(&body.joint.subspace_column(k));
        }
    }
    let tree = model.dof_tree();
    let n = model.nv();
    let m = data.mass_matrix.as_mut_slice();
    for i in (0..model.nb()).rev() {
        let ic = data.ic[i];
        let x = data.world_from_body[i];
        for row in model.v_range(i) {
            // F = Ic_i S_row about p_i (world axes), then about the world origin
            let s = bodies[i].joint.subspace_column(row - model.v_index(i));
            let f = ic.mul_motion(&Motion::new(x.rot * s.ang, x.rot * s.lin));
            let f = Force::new(f.ang + x.trans.cross(&f.lin), f.lin);
            // M(row, j) = S_j . F for row and its ancestor DOFs j
            m[row + row * n] = data.s_world[row].dot(&f);
            for &j in tree.ancestors(row) {
                let val = data.s_world[j].dot(&f);
                m[row + j * n] = val;
                m[j + row * n] = val;
            }
        }
        // accumulate the composite inertia into the parent, shifted to the parent's origin
        if let Some(p) = bodies[i].parent {
            let c = data.ic[i].translated(&(x.trans - data.world_from_body[p].trans));
            data.ic[p] += c;
        }
    }
}
