//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::math::{Force, Motion, SpatialInertia, Vec3};
use crate::model::{Joint, LinkKind, Model};
use nalgebra::DMatrix;

/// Joint-space mass matrix `M(q)` (full symmetric, `nv x nv`) into `data.mass_matrix`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    super::forward_kinematics(model, data, q, None, None);
    crba_from_placements(model, data);
    fill_lower_triangle(model, data);
    &data.mass_matrix
}

/// The upper triangle of `M(q)` on its sparsity pattern (entries `(j, k)` for `j` equal to `k`
/// or an ancestor DOF of `k`) into `data.mass_matrix`, the strict lower triangle left as it
/// was: Pinocchio's `crba` contract, and all that the `L^T D L` factorization reads.
pub fn crba_upper<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    super::forward_kinematics(model, data, q, None, None);
    crba_from_placements(model, data);
    &data.mass_matrix
}

/// Copies the upper triangle of `data.mass_matrix` into its strict lower triangle on the
/// sparsity pattern, after [`crba_upper`] (or anything built on it), so that it is the full
/// symmetric `M(q)`.
pub fn fill_lower_triangle(model: &Model, data: &mut Data) {
    let n = model.nv();
    let tree = model.dof_tree();
    let m = data.mass_matrix.as_mut_slice();
    for k in 0..n {
        for r in tree.ancestor_runs(k) {
            for j in r.clone() {
                m[k + j * n] = m[j + k * n];
            }
        }
    }
}

/// CRBA on placements already in `data.world_from_body`: the upper triangle of `M` on its
/// pattern, as [`crba_upper`] leaves it.
///
/// Composite inertias are accumulated in **world-aligned axes about each body's own origin**
/// (every parallel-axis shift is a local link offset, so the round-off is that of a local
/// CRBA; about the world origin, light links far from it would lose ~1e-8 relative). Each row's
/// force `F = Ic_i S_i` is then moved once to the world origin, where the motion subspaces are
/// also expressed, so `M_jk = S_j . F` costs one dot product per ancestor DOF (Pinocchio's
/// WORLD convention for the products); the entries of DOF `k` fill column `k` above the
/// diagonal, contiguous in memory. A revolute joint about a coordinate axis behind a
/// translation-only placement has `S` = a column of the body's rotation and `F` without the
/// linear part of `S`.
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data) {
    let bodies = model.bodies();
    let links = model.links();
    for (i, link) in links.iter().enumerate() {
        let x = &data.world_from_body[i];
        data.ic[i] = if model.is_massless(i) { SpatialInertia::ZERO } else { bodies[i].inertia.rotated(&x.rot) };
        match link.kind {
            LinkKind::RevAxis { axis, sign } => {
                let ang = x.rot.column(axis) * sign;
                data.s_axes[link.v] = Motion::new(ang, Vec3::zeros());
                data.s_world[link.v] = Motion::new(ang, x.trans.cross(&ang));
            }
            LinkKind::General => {
                for k in 0..link.nv {
                    // S in world axes about the body's origin, then about the world origin (as
                    // `act_motion` does)
                    let s = bodies[i].joint.subspace_column(k);
                    let r = Motion::new(x.rot * s.ang, x.rot * s.lin);
                    data.s_axes[link.v + k] = r;
                    data.s_world[link.v + k] = Motion::new(r.ang, r.lin + x.trans.cross(&r.ang));
                }
            }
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
        let link = &links[i];
        let ic = data.ic[i];
        let x = data.world_from_body[i];
        for k in link.v..link.v + link.nv {
            // F = Ic_i S_k about p_i (world axes), then about the world origin
            let sk = &data.s_axes[k];
            let f = match link.kind {
                LinkKind::RevAxis { .. } => Force::new(ic.i_o * sk.ang, sk.ang.cross(&ic.h)),
                LinkKind::General => ic.mul_motion(sk),
            };
            let f = Force::new(f.ang + x.trans.cross(&f.lin), f.lin);
            // column k: M(j, k) = S_j . F for k and its ancestor DOFs j (a DOF below the free
            // root has all six of its DOFs among its ancestors, the last run starting at 0)
            let col = &mut m[k * n..(k + 1) * n];
            let s_world = &data.s_world[..n];
            col[k] = s_world[k].dot(&f);
            let runs = tree.ancestor_runs(k);
            let below_root = free_root && k >= 6 && runs.last().is_some_and(|r| r.start == 0);
            let stop = if below_root { 6 } else { 0 };
            for r in runs {
                let lo = r.start.max(stop).min(r.end);
                for (c, s) in col[lo..r.end].iter_mut().zip(&s_world[lo..r.end]) {
                    *c = s.dot(&f);
                }
            }
            if below_root {
                let fb = world_from_root.act_inv_force(&f);
                col[..3].copy_from_slice(fb.ang.as_slice());
                col[3..6].copy_from_slice(fb.lin.as_slice());
            }
        }
        // accumulate the composite inertia into the parent, shifted to the parent's origin
        if let Some(p) = link.parent {
            let c = data.ic[i].translated(&(x.trans - data.world_from_body[p].trans));
            data.ic[p] += c;
        }
    }
}
