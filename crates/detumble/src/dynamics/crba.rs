//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::math::{Force, Motion, Planar, SpatialInertia, Transform};
use crate::model::{Joint, Link, LinkKind, Model};
use nalgebra::DMatrix;

/// Joint-space mass matrix `M(q)` (full symmetric, `nv x nv`) into `data.mass_matrix`.
///
/// Writes `data.parent_from_body`, `data.root_from_body`, `data.s_root` and `data.ic` on the
/// way, and not `data.world_from_body`: `M` does not depend on where a tree's root is, so the
/// pass works in each root's frame (as Pinocchio's `crba` in its LOCAL convention computes no
/// world placements).
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    root_frame_pass(model, data, Some(q));
    backward_pass(model, data, Frame::Root);
    fill_lower_triangle(model, data);
    &data.mass_matrix
}

/// The upper triangle of `M(q)` on its sparsity pattern (entries `(j, k)` for `j` equal to `k`
/// or an ancestor DOF of `k`) into `data.mass_matrix`, the strict lower triangle left as it
/// was: Pinocchio's `crba` contract, and all that the `L^T D L` factorization reads. Writes
/// the same fields as [`crba`](fn@crba).
pub fn crba_upper<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    root_frame_pass(model, data, Some(q));
    backward_pass(model, data, Frame::Root);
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

/// CRBA on the kinematics already in `data` (`parent_from_body` and `world_from_body`, from
/// [`super::forward_kinematics`] or RNEA): the upper triangle of `M` on its pattern, as
/// [`crba_upper`] leaves it. The products are taken in world axes, where the placements
/// already are (a pass into the root's frame would cost a composition per body, more than
/// the free root's rows that it saves); writes `data.s_world` and `data.ic`.
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data) {
    let bodies = model.bodies();
    for (i, link) in model.links().iter().enumerate() {
        let x = &data.world_from_body[i];
        match link.kind {
            LinkKind::RevAxis { axis, sign } => {
                let ang = x.rot.column(axis) * sign;
                data.s_frame[link.v] = Motion::new(ang, x.trans.cross(&ang));
            }
            LinkKind::General => {
                for k in 0..link.nv {
                    // S in world axes about the body's origin, then about the world origin (as
                    // `act_motion` does)
                    data.s_frame[link.v + k] = x.act_motion(&bodies[i].joint.subspace_column(k));
                }
            }
        }
    }
    backward_pass(model, data, Frame::World);
}

/// The frame in which [`backward_pass`] takes the products `S_j . F`.
#[derive(Clone, Copy, PartialEq)]
enum Frame {
    /// World axes about the world origin (the poses `data.world_from_body`).
    World,
    /// Each tree root's axes about its origin (the poses `data.root_from_body`).
    Root,
}

/// The forward pass: each body's pose in the frame of its tree's root
/// (`root_from_body = root_from_parent parent_from_body`, the identity for a root) and its
/// joint's motion subspace there (into `data.s_frame`). With `q`, the joint placements `parent_from_body`
/// are computed too (as [`super::forward_kinematics`] computes them); without, read from
/// `data`.
fn root_frame_pass(model: &Model, data: &mut Data, q: Option<&[f64]>) {
    let links = model.links();
    for (i, link) in links.iter().enumerate() {
        // the pose of the parent in the root's frame, `None` when the parent is the root (whose
        // own frame it is: the composition with the identity is skipped)
        let up = link.parent.filter(|&p| links[p].parent.is_some());
        match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => axis_body::<0>(data, i, link, up, sign, q),
            LinkKind::RevAxis { axis: 1, sign } => axis_body::<1>(data, i, link, up, sign, q),
            LinkKind::RevAxis { sign, .. } => axis_body::<2>(data, i, link, up, sign, q),
            LinkKind::General => general_body(model, data, i, up, q),
        }
    }
}

/// [`root_frame_pass`] for a revolute joint about `sign e_K` behind the translation
/// `link.trans`; `up` is the parent when it is not a root.
#[inline(always)]
fn axis_body<const K: usize>(data: &mut Data, i: usize, link: &Link, up: Option<usize>, sign: f64, q: Option<&[f64]>) {
    let r = match q {
        Some(q) => {
            let r = Planar::<K>::of_angle(q[link.q], sign);
            data.parent_from_body[i] = Transform::new(r.matrix(), link.trans);
            r
        }
        None => Planar::<K>::of_matrix(&data.parent_from_body[i].rot),
    };
    let x = match (link.parent, up) {
        (_, Some(p)) => {
            let w = &data.root_from_body[p];
            let t = match link.along {
                Some(a) => w.trans + w.rot.column(a) * link.trans[a],
                None => w.trans + w.rot * link.trans,
            };
            Transform::new(r.left_mul(&w.rot), t)
        }
        (Some(_), None) => Transform::new(r.matrix(), link.trans),
        (None, None) => Transform::IDENTITY,
    };
    let ang = x.rot.column(K) * sign;
    data.s_frame[link.v] = Motion::new(ang, x.trans.cross(&ang));
    data.root_from_body[i] = x;
}

/// [`root_frame_pass`] for any other joint.
fn general_body(model: &Model, data: &mut Data, i: usize, up: Option<usize>, q: Option<&[f64]>) {
    let body = &model.bodies()[i];
    let x_up = match q {
        Some(q) => {
            let x = model.parent_from_body(i, &q[model.q_range(i)]);
            data.parent_from_body[i] = x;
            x
        }
        None => data.parent_from_body[i],
    };
    let x = match (body.parent, up) {
        (_, Some(p)) => data.root_from_body[p].compose(&x_up),
        (Some(_), None) => x_up,
        (None, None) => Transform::IDENTITY,
    };
    if body.parent.is_none() && body.joint == Joint::Free {
        // (a free root's subspace is never read: its block and rows are copied as they are)
        data.root_from_body[i] = x;
        return;
    }
    for k in 0..body.joint.nv() {
        // S in the root's axes about the body's origin, then about the root's origin (as
        // `act_motion` does)
        data.s_frame[model.links()[i].v + k] = x.act_motion(&body.joint.subspace_column(k));
    }
    data.root_from_body[i] = x;
}

/// The backward pass (RBDA Table 6.2), the products in `frame`.
///
/// Composite inertias are accumulated **in each body's own frame** (`Ic_i` starts as body
/// `i`'s inertia and is moved into its parent's frame by `X_up`, every shift a local link
/// offset, so the round-off is that of a local CRBA). A revolute joint about a coordinate axis
/// behind a translation-only placement turns it by a planar congruence
/// ([`SpatialInertia::rotated_planar`]), and its row's force `F = Ic_i S_i` is a column of
/// `Ic_i`. `F` is then expressed once in `frame`, where the motion subspaces are also
/// expressed, so `M_jk = S_j . F` costs one dot product per ancestor DOF; the entries of DOF
/// `k` fill column `k` above the diagonal, contiguous in memory. A free root's columns are the
/// unit twists of its own frame: its block of `M` is its composite inertia, and its rows for
/// the DOFs below it are `F` in that frame (`F` itself in [`Frame::Root`]).
fn backward_pass(model: &Model, data: &mut Data, frame: Frame) {
    let bodies = model.bodies();
    let links = model.links();
    for (ic, body) in data.ic.iter_mut().zip(bodies) {
        *ic = body.inertia;
    }
    let tree = model.dof_tree();
    let n = model.nv();
    let free_root = matches!(bodies.first(), Some(b) if b.parent.is_none() && b.joint == Joint::Free);
    let poses = match frame {
        Frame::World => &data.world_from_body,
        Frame::Root => &data.root_from_body,
    };
    let s_frame = &data.s_frame[..n];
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
        let x = &poses[i];
        for k in link.v..link.v + link.nv {
            // F = Ic_i S_k in the body's frame, then in `frame`
            let f = match link.kind {
                LinkKind::RevAxis { axis: 0, sign } => axis_force::<0>(&ic, sign),
                LinkKind::RevAxis { axis: 1, sign } => axis_force::<1>(&ic, sign),
                LinkKind::RevAxis { sign, .. } => axis_force::<2>(&ic, sign),
                LinkKind::General => general_force(&ic, &bodies[i].joint, k - link.v),
            };
            let f = if frame == Frame::World || link.parent.is_some() { x.act_force(&f) } else { f };
            // column k: M(j, k) = S_j . F for k and its ancestor DOFs j (a DOF below the free
            // root has all six of its DOFs among its ancestors, the last run starting at 0)
            let col = &mut m[k * n..(k + 1) * n];
            col[k] = s_frame[k].dot(&f);
            let runs = tree.ancestor_runs(k);
            let below_root = free_root && runs.last().is_some_and(|r| r.start == 0);
            let stop = if below_root { 6 } else { 0 };
            for r in runs {
                for j in r.start.max(stop)..r.end {
                    // SAFETY: `DofTree::new` guarantees every ancestor run of k lies in 0..k,
                    // and `col` and `s_frame` have length n > k
                    unsafe { *col.get_unchecked_mut(j) = s_frame.get_unchecked(j).dot(&f) };
                }
            }
            if below_root {
                let f = if frame == Frame::World { world_from_root.act_inv_force(&f) } else { f };
                col[..3].copy_from_slice(f.ang.as_slice());
                col[3..6].copy_from_slice(f.lin.as_slice());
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
                // (no rotation between a prismatic or fixed joint's frames behind a
                // translation-only placement)
                LinkKind::General if link.fixed_axes => ic,
                LinkKind::General => ic.rotated(&x.rot),
            };
            let c = match link.along {
                Some(0) => turned.translated_along::<0>(x.trans[0]),
                Some(1) => turned.translated_along::<1>(x.trans[1]),
                Some(2) => turned.translated_along::<2>(x.trans[2]),
                _ => turned.translated(&x.trans),
            };
            if p + 1 == i {
                carry = Some(c);
            } else {
                data.ic[p] += c;
            }
        }
    }
}

/// `Ic S_k` for column `k` of any joint's subspace: [`SpatialInertia::mul_motion`] less its
/// products with the zero half of a revolute or prismatic joint's `S` (the same sums
/// otherwise).
#[inline(always)]
fn general_force(ic: &SpatialInertia, joint: &Joint, k: usize) -> Force {
    match joint {
        Joint::Revolute { axis } => Force::new(ic.i_o * axis, -ic.h.cross(axis)),
        Joint::Prismatic { axis } => Force::new(ic.h.cross(axis), axis * ic.mass),
        _ => ic.mul_motion(&joint.subspace_column(k)),
    }
}

/// `Ic S` for `S = sign e_K` (angular): column `K` of `i_o` and `sign e_K x h`.
#[inline(always)]
fn axis_force<const K: usize>(ic: &SpatialInertia, sign: f64) -> Force {
    Force::new(ic.i_o.column(K) * sign, Planar::<K>::cross_axis(&ic.h) * -sign)
}
