//! Composite-rigid-body algorithm for the joint-space mass matrix (RBDA Table 6.2).

use super::Data;
use crate::math::{Along, Force, Offset, Planar, SpatialInertia, Vec3};
use crate::model::{Joint, LinkKind, Model};
use nalgebra::DMatrix;

/// Joint-space mass matrix `M(q)` (full symmetric, `nv x nv`) into `data.mass_matrix`.
///
/// Writes `data.parent_from_body` (of the bodies that have a parent) and `data.ic` on the way,
/// and not `data.world_from_body`: the pass works in body frames only, where a root's place in
/// the world does not enter (as Pinocchio's `crba` in its LOCAL convention computes no world
/// placements).
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    super::kinematics::joint_placements(model, data, q);
    crba_pass::<true>(model, data);
    &data.mass_matrix
}

/// The upper triangle of `M(q)` on its sparsity pattern (entries `(j, k)` for `j` equal to `k`
/// or an ancestor DOF of `k`) into `data.mass_matrix`, the strict lower triangle left as it
/// was: Pinocchio's `crba` contract, and all that the `L^T D L` factorization reads. Writes
/// the same fields as [`crba`](fn@crba).
pub fn crba_upper<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    debug_assert_eq!(q.len(), model.nq());
    super::kinematics::joint_placements(model, data, q);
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

/// CRBA on the joint placements already in `data.parent_from_body` (from
/// [`super::forward_kinematics`], RNEA or [`super::kinematics::joint_placements`]): the upper
/// triangle of `M` on its pattern, as [`crba_upper`] leaves it. Writes `data.ic`.
///
/// Everything is in body frames. Composite inertias are accumulated in each body's own frame
/// (`Ic_i` starts as body `i`'s inertia and is moved into its parent's frame by `X_up`), and so
/// are the row forces `F_k = Ic_i S_k` of RBDA's inner loop: as the pass reaches body `i`, the
/// forces of all the DOFs of its subtree (contiguous, `link.v..link.v_end`) are in `i`'s frame,
/// where `M(j, k) = S_j . F_k` for `i`'s own DOFs `j`; then all of them move to the parent's
/// frame at once (`F = X_up^* F`, Pinocchio's `Fcrb` block). The forces are kept by rows (a
/// `6 x nv` matrix, each component contiguous over the DOFs), so that the move is one loop
/// over the subtree's columns. A revolute joint about a coordinate axis behind a
/// translation-only placement turns the composite by a planar congruence
/// ([`SpatialInertia::rotated_planar`]) and the forces in one plane, its `F` is a column of
/// `Ic_i` and its entries a component of the forces; an offset along one axis
/// ([`crate::model::Link::along`]) shifts both with the zero products skipped. A free root's
/// block of `M` is its composite inertia, and its rows for the DOFs below it are the forces
/// in its frame.
pub(crate) fn crba_from_placements(model: &Model, data: &mut Data) {
    crba_pass::<false>(model, data);
}

/// [`crba_from_placements`], with `FULL` each entry mirrored below the diagonal too (the
/// symmetric `M` of [`crba`](fn@crba); a row of `M` above the diagonal is a column below it,
/// contiguous).
fn crba_pass<const FULL: bool>(model: &Model, data: &mut Data) {
    let bodies = model.bodies();
    let links = model.links();
    // (only a body with side children gathers their composites in `data.ic` before its turn)
    for ((ic, body), link) in data.ic.iter_mut().zip(bodies).zip(links) {
        if link.side_children {
            *ic = body.inertia;
        }
    }
    let n = model.nv();
    let m = data.mass_matrix.as_mut_slice();
    // (the unchecked indexing below rests on this length and on the model's `v < v_end <= nv`)
    assert_eq!(m.len(), n * n, "a workspace made for another model");
    let (r0, fr) = data.f_rows.split_at_mut(n);
    let (r1, fr) = fr.split_at_mut(n);
    let (r2, fr) = fr.split_at_mut(n);
    let (r3, fr) = fr.split_at_mut(n);
    let (r4, fr) = fr.split_at_mut(n);
    let mut rows: [&mut [f64]; 6] = [r0, r1, r2, r3, r4, &mut fr[..n]];
    // the composite of the body processed next (`i - 1`) when it is the parent: carried in
    // registers, not stored and at once reloaded
    let mut carry = None;
    for i in (0..model.nb()).rev() {
        let link = &links[i];
        let own = if link.side_children { data.ic[i] } else { bodies[i].inertia };
        let ic = match carry.take() {
            Some(c) => own + c,
            None => own,
        };
        data.ic[i] = ic;
        let (v0, end) = (link.v, link.v_end);
        match link.kind {
            LinkKind::RevAxis { axis: 0, sign } => axis_entries::<0, FULL>(&mut rows, m, n, v0, end, &ic, sign),
            LinkKind::RevAxis { axis: 1, sign } => axis_entries::<1, FULL>(&mut rows, m, n, v0, end, &ic, sign),
            LinkKind::RevAxis { sign, .. } => axis_entries::<2, FULL>(&mut rows, m, n, v0, end, &ic, sign),
            LinkKind::General => match &bodies[i].joint {
                Joint::Free => {
                    // S = the unit twists of the root's frame: the block is Ic, the rows the
                    // forces themselves
                    let block = ic.to_matrix();
                    for k in 0..6 {
                        m[(v0 + k) * n + v0..(v0 + k) * n + v0 + k + 1]
                            .copy_from_slice(&block.as_slice()[k * 6..k * 6 + k + 1]);
                    }
                    if FULL {
                        // (mirrored from the upper triangle: a composite's rotational inertia
                        // is symmetric to round-off only)
                        for c in 0..6 {
                            for r in c + 1..6 {
                                m[(v0 + c) * n + v0 + r] = m[(v0 + r) * n + v0 + c];
                            }
                        }
                        for (c, row) in rows.iter().enumerate() {
                            m[(v0 + c) * n + v0 + 6..(v0 + c) * n + end].copy_from_slice(&row[v0 + 6..end]);
                        }
                    }
                    for k in v0 + 6..end {
                        for (c, row) in rows.iter().enumerate() {
                            // SAFETY: k < end <= n and v0 + c < v0 + 6 <= k, so the index is below
                            // n n = m.len() (asserted above)
                            unsafe { *m.get_unchecked_mut(v0 + c + k * n) = row[k] };
                        }
                    }
                }
                joint => {
                    for k in 0..link.nv {
                        put_column(&mut rows, v0 + k, &general_force(&ic, joint, k));
                    }
                    for jj in 0..link.nv {
                        // M(j, k) = S_j . F_k (a revolute or prismatic joint's S on one half)
                        let (j, s) = (v0 + jj, joint.subspace_column(jj));
                        let dot =
                            |r: &[&mut [f64]], v: &Vec3, k: usize| (v.x * r[0][k] + v.y * r[1][k]) + v.z * r[2][k];
                        for k in j..end {
                            m[j + k * n] = match joint {
                                Joint::Revolute { axis } => dot(&rows[..3], axis, k),
                                Joint::Prismatic { axis } => dot(&rows[3..], axis, k),
                                _ => dot(&rows[..3], &s.ang, k) + dot(&rows[3..], &s.lin, k),
                            };
                            if FULL {
                                m[k + j * n] = m[j + k * n];
                            }
                        }
                    }
                }
            },
        }
        // move the composite and the subtree's forces into the parent's frame
        if let Some(p) = link.parent {
            let x = &data.parent_from_body[i];
            let [r0, r1, r2, r3, r4, r5] = &mut rows;
            let rows = [
                &mut r0[v0..end],
                &mut r1[v0..end],
                &mut r2[v0..end],
                &mut r3[v0..end],
                &mut r4[v0..end],
                &mut r5[v0..end],
            ];
            macro_rules! planar {
                ($k:literal) => {{
                    let r = Planar::<$k>::of_matrix(&x.rot);
                    match link.along {
                        Some(0) => move_forces(rows, |v| r.mul(v), &Along::<0>(x.trans[0])),
                        Some(1) => move_forces(rows, |v| r.mul(v), &Along::<1>(x.trans[1])),
                        Some(2) => move_forces(rows, |v| r.mul(v), &Along::<2>(x.trans[2])),
                        _ => move_forces(rows, |v| r.mul(v), &x.trans),
                    }
                    ic.rotated_planar(&r)
                }};
            }
            let turned = match link.kind {
                LinkKind::RevAxis { axis: 0, .. } => planar!(0),
                LinkKind::RevAxis { axis: 1, .. } => planar!(1),
                LinkKind::RevAxis { .. } => planar!(2),
                // (no rotation between a prismatic or fixed joint's frames behind a
                // translation-only placement)
                LinkKind::General if link.fixed_axes => {
                    move_forces(rows, |v| *v, &x.trans);
                    ic
                }
                LinkKind::General => {
                    move_forces(rows, |v| x.rot * v, &x.trans);
                    ic.rotated(&x.rot)
                }
            };
            // (the general turn takes the planar one's products, up to its skipped zeros and
            // ones; so does the shift along an axis)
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

/// For a revolute joint about `sign e_K` (DOF `v0`, subtree DOFs `v0..end`): its force
/// `F = Ic S` (column `K` of `Ic` and `sign e_K x h`) into column `v0` of the rows `fr`, and
/// its row of `M`, `M(v0, k) = S . F_k = sign F_k[K]`, from the forces in its frame.
#[inline(always)]
fn axis_entries<const K: usize, const FULL: bool>(
    rows: &mut [&mut [f64]; 6],
    m: &mut [f64],
    n: usize,
    v0: usize,
    end: usize,
    ic: &SpatialInertia,
    sign: f64,
) {
    put_column(rows, v0, &axis_force::<K>(ic, sign));
    debug_assert!(v0 < end && end * n <= m.len());
    let row = &rows[K][v0..end];
    // (two at a time: one packed product)
    let pairs = row.chunks_exact(2);
    let odd = pairs.remainder().first().map(|f| (v0 + row.len() - 1, *f));
    for (t, f) in pairs.enumerate() {
        let k = v0 + 2 * t;
        let (e0, e1) = (sign * f[0], sign * f[1]);
        // SAFETY: v0 <= k < k + 1 < end <= n (the subtree's DOFs), so v0 + (k + 1) n < n n =
        // m.len() (the length asserted by the caller)
        unsafe {
            *m.get_unchecked_mut(v0 + k * n) = e0;
            *m.get_unchecked_mut(v0 + (k + 1) * n) = e1;
        }
    }
    if let Some((k, f)) = odd {
        m[v0 + k * n] = sign * f;
    }
    if FULL {
        // (the same entries below the diagonal: column v0 from the diagonal down)
        for (e, f) in m[v0 * n + v0..v0 * n + end].iter_mut().zip(row) {
            *e = sign * f;
        }
    }
}

/// Column `k` of the force rows (`rows[c][k]` its component `c`, angular first).
#[inline(always)]
fn put_column(rows: &mut [&mut [f64]; 6], k: usize, f: &Force) {
    for (row, x) in rows.iter_mut().zip([f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z]) {
        row[k] = x;
    }
}

/// `F = X_up^* F` for every column of `rows` (a force in the body's frame expressed in the
/// parent's, `parent_from_body = (R, p)`): `lin = R lin`, `ang = R ang + p x lin`, with `turn`
/// the product by `R` (as `Transform::act_force` and `Planar::force_to_parent` compute it).
#[inline(always)]
fn move_forces(rows: [&mut [f64]; 6], turn: impl Fn(&Vec3) -> Vec3, p: &impl Offset) {
    let [a0, a1, a2, l0, l1, l2] = rows;
    let len = a0.len();
    let (a1, a2, l0, l1, l2) = (&mut a1[..len], &mut a2[..len], &mut l0[..len], &mut l1[..len], &mut l2[..len]);
    let one = |ang: Vec3, lin: Vec3| {
        let lin = turn(&lin);
        (turn(&ang) + p.cross(&lin), lin)
    };
    // two columns at a time, written lane by lane to adjacent entries (which the compiler
    // packs into two-wide products), then the odd one
    let mut t = 0;
    while t + 2 <= len {
        let (ang0, lin0) = one(Vec3::new(a0[t], a1[t], a2[t]), Vec3::new(l0[t], l1[t], l2[t]));
        let (ang1, lin1) = one(Vec3::new(a0[t + 1], a1[t + 1], a2[t + 1]), Vec3::new(l0[t + 1], l1[t + 1], l2[t + 1]));
        (a0[t], a0[t + 1], a1[t], a1[t + 1], a2[t], a2[t + 1]) = (ang0.x, ang1.x, ang0.y, ang1.y, ang0.z, ang1.z);
        (l0[t], l0[t + 1], l1[t], l1[t + 1], l2[t], l2[t + 1]) = (lin0.x, lin1.x, lin0.y, lin1.y, lin0.z, lin1.z);
        t += 2;
    }
    if t < len {
        let (ang, lin) = one(Vec3::new(a0[t], a1[t], a2[t]), Vec3::new(l0[t], l1[t], l2[t]));
        (a0[t], a1[t], a2[t]) = (ang.x, ang.y, ang.z);
        (l0[t], l1[t], l2[t]) = (lin.x, lin.y, lin.z);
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
