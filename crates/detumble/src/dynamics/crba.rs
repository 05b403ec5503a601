//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::model::Model;
use nalgebra::DMatrix;

/// Joint-space mass matrix `M(q)` (full symmetric, `nv x nv`) into `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    for (i, body) in model.bodies().iter().enumerate() {
        let x = body.placement.compose(&body.joint.transform(&q[model.q_range(i)]));
        data.parent_from_body[i] = x;
        data.world_from_body[i] = match body.parent {
            Some(p) => data.world_from_body[p].compose(&x),
            None => x,
        };
    }
    crba_from_placements(model, data);
    &data.mass_matrix
}

/// CRBA on placements already in `data.parent_from_body`.
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data) {
    let bodies = model.bodies();
    for (i, body) in bodies.iter().enumerate() {
        data.ic[i] = body.inertia;
    }
    let m = &mut data.mass_matrix;
    for i in (0..model.nb()).rev() {
        let body = &bodies[i];
        let vi = model.v_index(i);
        let ic = data.ic[i];
        for k in 0..body.joint.nv() {
            // F = Ic_i S_ik, in body i's frame
            let mut f = ic.mul_motion(&body.joint.subspace_column(k));
            let row = vi + k;
            for l in 0..=k {
                let val = body.joint.subspace_column(l).dot(&f);
                m[(row, vi + l)] = val;
                m[(vi + l, row)] = val;
            }
            // walk up the ancestors: F expressed in each ancestor's frame
            let mut j = i;
            while let Some(p) = bodies[j].parent {
                f = data.parent_from_body[j].act_force(&f);
                j = p;
                let vj = model.v_index(j);
                for l in 0..bodies[j].joint.nv() {
                    let val = bodies[j].joint.subspace_column(l).dot(&f);
                    m[(row, vj + l)] = val;
                    m[(vj + l, row)] = val;
                }
            }
        }
        // accumulate the composite inertia into the parent
        if let Some(p) = body.parent {
            let t = ic.transformed(&data.parent_from_body[i]);
            data.ic[p] += t;
        }
    }
}
