//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::math::{Force, Motion, Planar, SpatialInertia};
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

/// CRBA on placements already in `data.world_from_body` and `data.parent_from_body`: the
/// upper triangle of `M` on its pattern, as [`crba_upper`] leaves it.
///
/// Composite inertias are accumulated **in each body's own frame** (RBDA Table 6.2: `Ic_i`
/// starts as body `i`'s inertia and is moved into its parent's frame by `X_up`, every shift a
/// local link offset, so the round-off is that of a local CRBA). A revolute joint about a
/// coordinate axis behind a translation-only placement turns it by a planar congruence
/// ([`SpatialInertia::rotated_planar`]), and its row's force `F = Ic_i S_i` is a column of
/// `Ic_i`. `F` is then expressed once in world axes about the world origin, where the motion
/// subspaces are also expressed, so `M_jk = S_j . F` costs one dot product per ancestor DOF
/// (Pinocchio's WORLD convention for the products); the entries of DOF `k` fill column `k`
/// above the diagonal, contiguous in memory. A free root's own block is its composite inertia,
/// and its rows for the DOFs below it are `F` in the root's frame.
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data) {
    let bodies = model.bodies();
    let links = model.links();
    for (i, link) in links.iter().enumerate() {
        data.ic[i] = bodies[i].inertia;
        let x = &data.world_from_body[i];
        match link.kind {
            LinkKind::RevAxis { axis, sign } => {
                let ang = x.rot.column(axis) * sign;
                data.s_world[link.v] = Motion::new(ang, x.trans.cross(&ang));
            }
            LinkKind::General => {
                for k in 0..link.nv {
                    // S in world axes about the body's origin, then about the world origin (as
                    // `act_motion` does)
                    let s = bodies[i].joint.subspace_column(k);
                    data.s_world[link.v + k] = x.act_motion(&s);
                }
            }
        }
    }
    let tree = model.dof_tree();
    let n = model.nv();
    // a free root's six columns are the unit twists of its body frame: its block of `M` is its
    // composite inertia, and its rows of the columns below it `F` in that frame
    let free_root = matches!(bodies.first(), Some(b) if b.parent.is_none() && b.joint == Joint::Free);
    let world_from_root = data.world_from_body.first().copied().unwrap_or_default();
    let m = data.mass_matrix.as_mut_slice();
    // the composite of the body processed next (`i - 1`) when it is the parent: carried in
    // registers, not stored and at once reloaded
    let mut carry = None;
    for i in (0..model.nb()).rev() {
        let link = &links[i];
        let ic = match carry.take() {
            Some(c) => {
                let ic = data.ic[i] + c;
                data.ic[i] = ic;
                ic
            }
            None => data.ic[i],
        };
        if free_root && i == 0 {
            let block = ic.to_matrix();
            for k in 0..6 {
                m[k * n..k * n + k + 1].copy_from_slice(&block.as_slice()[k * 6..k * 6 + k + 1]);
            }
            continue;
        }
        let x = &data.world_from_body[i];
        for k in link.v..link.v + link.nv {
            // F = Ic_i S_k in the body's frame, then in world axes about the world origin
            let f = match link.kind {
                LinkKind::RevAxis { axis: 0, sign } => axis_force::<0>(&ic, sign),
                LinkKind::RevAxis { axis: 1, sign } => axis_force::<1>(&ic, sign),
                LinkKind::RevAxis { sign, .. } => axis_force::<2>(&ic, sign),
                LinkKind::General => ic.mul_motion(&bodies[i].joint.subspace_column(k - link.v)),
            };
            let f = x.act_force(&f);
            // column k: M(j, k) = S_j . F for k and its ancestor DOFs j (a DOF below the free
            // root has all six of its DOFs among its ancestors, the last run starting at 0)
            let col = &mut m[k * n..(k + 1) * n];
            let s_world = &data.s_world[..n];
            col[k] = s_world[k].dot(&f);
            let runs = tree.ancestor_runs(k);
            let below_root = free_root && runs.last().is_some_and(|r| r.start == 0);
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
        // accumulate the composite inertia into the parent, in the parent's frame
        if let Some(p) = link.parent {
            // turned, then shifted (the general turn takes the planar one's products, up to
            // its skipped zeros and ones)
            let x = &data.parent_from_body[i];
            let turned = match link.kind {
                LinkKind::RevAxis { axis: 0, .. } => ic.rotated_planar(&Planar::<0>::of_matrix(&x.rot)),
                LinkKind::RevAxis { axis: 1, .. } => ic.rotated_planar(&Planar::<1>::of_matrix(&x.rot)),
                LinkKind::RevAxis { .. } => ic.rotated_planar(&Planar::<2>::of_matrix(&x.rot)),
                LinkKind::General => ic.rotated(&x.rot),
            };
            let c = turned.translated(&x.trans);
            if p + 1 == i {
                carry = Some(c);
            } else {
                data.ic[p] += c;
            }
        }
    }
}

/// `Ic S` for `S = sign e_K` (angular): column `K` of `i_o` and `sign e_K x h`.
#[inline(always)]
fn axis_force<const K: usize>(ic: &SpatialInertia, sign: f64) -> Force {
    Force::new(ic.i_o.column(K) * sign, Planar::<K>::cross_axis(&ic.h) * -sign)
}
