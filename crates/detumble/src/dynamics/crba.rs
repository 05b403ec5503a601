//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::math::{Force, Motion};
use crate::model::{Joint, Model};
use nalgebra::DMatrix;

/// Joint-space mass matrix `M(q)` (full symmetric, `nv x nv`) into `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    super::forward_kinematics(model, data, q, None, None);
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
            // S in world axes about the body's origin, then about the world origin (as
            // `act_motion` does)
            let s = body.joint.subspace_column(k);
            let r = Motion::new(x.rot * s.ang, x.rot * s.lin);
            data.s_axes[vi + k] = r;
            data.s_world[vi + k] = Motion::new(r.ang, r.lin + x.trans.cross(&r.ang));
        }
    }
    let tree = model.dof_tree();
    let n = model.nv();
    // a free root's six columns are the unit twists of its body frame: its row of `M` is
    // `F` in that frame, one transform instead of six dot products
    let free_root = matches!(bodies.first(), Some(b) if b.parent.is_none() && b.joint == Joint::Free);
    let world_from_root = data.world_from_body.first().copied().unwrap_or_default();
    let m = data.mass_matrix.as_mut_slice();
    for i in (0..model.nb()).rev() {
        let ic = data.ic[i];
        let x = data.world_from_body[i];
        for row in model.v_range(i) {
            // F = Ic_i S_row about p_i (world axes), then about the world origin
            let f = ic.mul_motion(&data.s_axes[row]);
            let f = Force::new(f.ang + x.trans.cross(&f.lin), f.lin);
            // M(row, j) = S_j . F for row and its ancestor DOFs j (nearest first, so the free
            // root's DOFs come last)
            m[row + row * n] = data.s_world[row].dot(&f);
            // (a DOF below the free root has all six of its DOFs among its ancestors, the last
            // of them DOF 0)
            let below_root = free_root && row >= 6 && tree.ancestors(row).last() == Some(&0);
            let stop = if below_root { 6 } else { 0 };
            for &j in tree.ancestors(row) {
                if j < stop {
                    break;
                }
                let val = data.s_world[j].dot(&f);
                m[row + j * n] = val;
                m[j + row * n] = val;
            }
            if below_root {
                let fb = world_from_root.act_inv_force(&f);
                let vals = [fb.ang.x, fb.ang.y, fb.ang.z, fb.lin.x, fb.lin.y, fb.lin.z];
                for (j, val) in vals.into_iter().enumerate() {
                    m[row + j * n] = val;
                    m[j + row * n] = val;
                }
            }
        }
        // accumulate the composite inertia into the parent, shifted to the parent's origin
        if let Some(p) = bodies[i].parent {
            let c = data.ic[i].translated(&(x.trans - data.world_from_body[p].trans));
            data.ic[p] += c;
        }
    }
}
