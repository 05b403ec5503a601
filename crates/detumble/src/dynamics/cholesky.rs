//! Sparse `L^T D L` factorization of a joint-space mass matrix exploiting branch-induced
//! sparsity (RBDA §6.5, Tables 6.3 and 6.4).
//!
//! With the expanded parent array `lambda` (DOF `k`'s parent DOF, `lambda(k) < k`, see
//! [`DofTree`]), entry
//! `(k, j)` can be non-zero only if `j` is `k` or an ancestor of `k`; the factor keeps that
//! pattern, so the work is O(n d^2) for depth `d` instead of O(n^3).

use crate::error::{Error, Result};
use crate::model::DofTree;
use nalgebra::DMatrix;

/// Factorizes `h = L^T D L` in place: afterwards the diagonal of `h` holds `D` and the strict
/// upper triangle (on the sparsity pattern) holds `L^T`, i.e. `L(k, i)` at position `(i, k)`
/// (unit diagonal implied). Only the upper triangle on the pattern is read, one contiguous
/// column per DOF.
pub fn ltdl_in_place(h: &mut DMatrix<f64>, tree: &DofTree) -> Result<()> {
    let n = tree.len();
    assert!(h.nrows() == n && h.ncols() == n, "ltdl_in_place: a {}x{} matrix for {n} DOFs", h.nrows(), h.ncols());
    let s = h.as_mut_slice();
    for k in (0..n).rev() {
        let hkk = s[k * n + k];
        if hkk.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(Error::NotPositiveDefinite { what: "mass matrix", index: k, pivot: hkk });
        }
        let inv_hkk = 1.0 / hkk;
        // k's ancestors i, nearest first, as runs of consecutive DOFs: the ancestors of an i
        // in run t are the rest of that run below it and the runs after t (so no per-i lookup)
        let runs = tree.ancestor_runs(k);
        let base = s.as_mut_ptr();
        for (t, run) in runs.iter().enumerate() {
            let later = &runs[t + 1..];
            let lo = run.start;
            // the ancestors i of the run two at a time, nearest first: H(k, i) lives at (i, k);
            // row i is updated on itself and its own ancestors j, H(i, j) at (j, i) (their
            // entries of column k are still H's, overwritten only at their own turn); the two
            // rows share the reads of column k, and the nearer one's diagonal is its last
            // entry. Each entry gets the single-row update `x + (-a) y`.
            let mut i = run.end;
            while i > lo {
                // SAFETY: `DofTree::new` guarantees every ancestor run of k lies in 0..k, so
                // the rows i1 >= i0 >= lo are below k < n and each range below lies in
                // 0..i1 + 1: the entries of columns i1 and i0 (written) and of column k (read)
                // are in bounds of the n x n matrix and pairwise disjoint, and no other
                // reference to `s` is alive here
                unsafe {
                    let col_k = base.add(k * n);
                    let y = |r: &std::ops::Range<usize>| std::slice::from_raw_parts(col_k.add(r.start), r.len());
                    let x = |c: usize, r: &std::ops::Range<usize>| {
                        std::slice::from_raw_parts_mut(base.add(c * n + r.start), r.len())
                    };
                    if i - lo >= 2 {
                        let (i1, i0) = (i - 1, i - 2);
                        let (a1, a0) = (*col_k.add(i1) * inv_hkk, *col_k.add(i0) * inv_hkk);
                        let own = lo..i0 + 1;
                        axpy2(x(i1, &own), x(i0, &own), -a1, -a0, y(&own));
                        *base.add(i1 * n + i1) += -a1 * *col_k.add(i1);
                        for r in later {
                            axpy2(x(i1, r), x(i0, r), -a1, -a0, y(r));
                        }
                        (*col_k.add(i1), *col_k.add(i0)) = (a1, a0);
                        i -= 2;
                    } else {
                        let i0 = i - 1;
                        let a0 = *col_k.add(i0) * inv_hkk;
                        let own = lo..i0 + 1;
                        axpy(x(i0, &own), -a0, y(&own));
                        for r in later {
                            axpy(x(i0, r), -a0, y(r));
                        }
                        *col_k.add(i0) = a0;
                        i -= 1;
                    }
                }
            }
        }
    }
    Ok(())
}

/// `$fixed::<N>(args)` for a length `$len` of 0 to 16, `$any(args)` for any other: the
/// runs of a robot's tree are short, and straight-line code for each length beats a loop of
/// unknown length there (its vectorized body and scalar tail cost more to set up than the work).
macro_rules! by_length {
    ($len:expr, $fixed:ident, $any:ident, $args:tt) => {
        by_length!(@ $len, $fixed, $any, $args, 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    };
    (@ $len:expr, $fixed:ident, $any:ident, $args:tt, $($n:literal)*) => {
        match $len {
            $($n => $fixed::<$n> $args,)*
            _ => $any $args,
        }
    };
}

/// `x += alpha y` over equal-length slices, dispatched on the length ([`by_length`]); the sums
/// are the same, entry by entry, at every length.
#[inline(always)]
fn axpy(x: &mut [f64], alpha: f64, y: &[f64]) {
    by_length!(x.len(), axpy_n, axpy_any, (x, alpha, y))
}

/// [`axpy`] for any length.
#[inline(always)]
fn axpy_any(x: &mut [f64], alpha: f64, y: &[f64]) {
    for (x, y) in x.iter_mut().zip(y) {
        *x += alpha * y;
    }
}

/// `x1 += alpha1 y` and `x2 += alpha2 y` over equal-length slices, each entry as [`axpy`]
/// updates it (one read of `y` for both), dispatched on the length as [`axpy`] is.
#[inline(always)]
fn axpy2(x1: &mut [f64], x2: &mut [f64], alpha1: f64, alpha2: f64, y: &[f64]) {
    by_length!(y.len(), axpy2_n, axpy2_any, (x1, x2, alpha1, alpha2, y))
}

/// [`axpy2`] for any length.
#[inline(always)]
fn axpy2_any(x1: &mut [f64], x2: &mut [f64], alpha1: f64, alpha2: f64, y: &[f64]) {
    for ((x1, x2), y) in x1.iter_mut().zip(x2.iter_mut()).zip(y) {
        *x1 += alpha1 * y;
        *x2 += alpha2 * y;
    }
}

/// [`axpy2`] over the first `N` entries.
#[inline(always)]
fn axpy2_n<const N: usize>(x1: &mut [f64], x2: &mut [f64], alpha1: f64, alpha2: f64, y: &[f64]) {
    let (x1, x2, y) = (&mut x1[..N], &mut x2[..N], &y[..N]);
    for j in 0..N {
        x1[j] += alpha1 * y[j];
        x2[j] += alpha2 * y[j];
    }
}

/// `x = (x + alpha1 y1) + alpha2 y2` over equal-length slices: [`axpy`] with `y1`, then with
/// `y2`, entry by entry in one pass; dispatched on the length as [`axpy`] is.
#[inline(always)]
fn axpy_two(x: &mut [f64], alpha1: f64, y1: &[f64], alpha2: f64, y2: &[f64]) {
    by_length!(x.len(), axpy_two_n, axpy_two_any, (x, alpha1, y1, alpha2, y2))
}

/// [`axpy_two`] for any length.
#[inline(always)]
fn axpy_two_any(x: &mut [f64], alpha1: f64, y1: &[f64], alpha2: f64, y2: &[f64]) {
    for ((x, y1), y2) in x.iter_mut().zip(y1).zip(y2) {
        *x = (*x + alpha1 * y1) + alpha2 * y2;
    }
}

/// [`axpy_two`] over the first `N` entries.
#[inline(always)]
fn axpy_two_n<const N: usize>(x: &mut [f64], alpha1: f64, y1: &[f64], alpha2: f64, y2: &[f64]) {
    let (x, y1, y2) = (&mut x[..N], &y1[..N], &y2[..N]);
    for j in 0..N {
        x[j] = (x[j] + alpha1 * y1[j]) + alpha2 * y2[j];
    }
}

/// `x += alpha y` over the first `N` entries.
#[inline(always)]
fn axpy_n<const N: usize>(x: &mut [f64], alpha: f64, y: &[f64]) {
    let (x, y) = (&mut x[..N], &y[..N]);
    for j in 0..N {
        x[j] += alpha * y[j];
    }
}

/// Solves `(L^T D L) x = b` in place, given the factor from [`ltdl_in_place`]. The ancestors
/// of each DOF are walked as runs of consecutive indices ([`DofTree::ancestor_runs`]), so each
/// substitution is a few contiguous `axpy`s and dot products.
pub fn ltdl_solve_in_place(l: &DMatrix<f64>, tree: &DofTree, x: &mut [f64]) {
    let n = tree.len();
    let s = l.as_slice();
    // L^T z = b (back substitution, leaves first); a DOF whose parent is the DOF before it
    // goes with it: the child's update of the parent's entry first, then both updates of
    // their common ancestors in one pass, each entry the child's then the parent's, as one
    // after the other would do them
    let parents = tree.parents();
    let mut k = n;
    while k > 0 {
        k -= 1;
        let xk = x[k];
        let col = &s[k * n..(k + 1) * n];
        if k > 0 && parents[k] == Some(k - 1) {
            let p = k - 1;
            x[p] += -xk * col[p];
            let (xp, col_p) = (x[p], &s[p * n..(p + 1) * n]);
            for r in tree.ancestor_runs(p) {
                axpy_two(&mut x[r.clone()], -xk, &col[r.clone()], -xp, &col_p[r.clone()]);
            }
            k = p;
        } else {
            for r in tree.ancestor_runs(k) {
                axpy(&mut x[r.clone()], -xk, &col[r.clone()]);
            }
        }
    }
    // D y = z
    for k in 0..n {
        x[k] /= s[k + k * n];
    }
    // L x = y (forward substitution, root first)
    for k in 0..n {
        let col = &s[k * n..(k + 1) * n];
        let mut acc = 0.0;
        for r in tree.ancestor_runs(k) {
            acc += dot(&col[r.clone()], &x[r.clone()]);
        }
        x[k] -= acc;
    }
}

/// `a . b` over equal-length slices, in four interleaved partial sums (a shorter chain of
/// dependent additions than one running sum).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    by_length!(a.len(), dot_n, dot_any, (a, b))
}

/// [`dot`] over the first `N` entries (the same sums, unrolled).
#[inline(always)]
fn dot_n<const N: usize>(a: &[f64], b: &[f64]) -> f64 {
    dot_any(&a[..N], &b[..N])
}

/// [`dot`] for any length.
#[inline(always)]
fn dot_any(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (p, q) in ca.zip(cb) {
        for j in 0..4 {
            acc[j] += p[j] * q[j];
        }
    }
    for (p, q) in ra.iter().zip(rb) {
        acc[0] += p * q;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{crba, Data};
    use crate::model::random::{random_configuration, random_tree, random_vector, Rng, TreeOptions};

    /// On random branched trees: the ancestor runs cover exactly the ancestor lists, and the
    /// sparse factor and solve reproduce a dense Cholesky solve of the CRBA mass matrix to
    /// 1e-10 relative (these matrices have condition numbers up to ~1e4, so a backward-stable
    /// solve loses at most ~1e-12).
    #[test]
    fn the_sparse_solve_is_the_dense_one() {
        for seed in 0..20 {
            let model = random_tree(seed, TreeOptions::default());
            let tree = model.dof_tree();
            for k in 0..tree.len() {
                let mut from_runs: Vec<usize> = tree.ancestor_runs(k).iter().flat_map(|r| r.clone().rev()).collect();
                assert_eq!(from_runs, tree.ancestors(k), "seed {seed} DOF {k}");
                from_runs.dedup();
                assert_eq!(from_runs.len(), tree.ancestors(k).len());
            }
            let mut rng = Rng::new(seed);
            let q = random_configuration(&model, &mut rng);
            let mut data = Data::new(&model);
            let m = crba(&model, &mut data, &q).clone();
            let b = random_vector(model.nv(), 1.0, &mut rng);
            let mut factor = m.clone();
            ltdl_in_place(&mut factor, tree).unwrap();
            let mut x = b.clone();
            ltdl_solve_in_place(&factor, tree, &mut x);
            let dense = m.clone().cholesky().unwrap().solve(&nalgebra::DVector::from_vec(b));
            let err = (nalgebra::DVector::from_vec(x) - &dense).amax() / dense.amax();
            assert!(err < 1e-10, "seed {seed}: relative error {err:e}");
        }
    }

    /// The factorization, with its runs, two-row updates and length dispatch, is the textbook
    /// loop of RBDA Table 6.3 (one ancestor row at a time, one entry at a time) bit for bit:
    /// each entry gets the same updates from the same operands in the same order; and so is
    /// the solve's back substitution (Table 6.4). On random branched trees (chains, forks, free
    /// and fixed roots) and the paper robot.
    #[test]
    fn the_factor_is_the_textbook_loops_bit_for_bit() {
        fn textbook(h: &mut DMatrix<f64>, tree: &DofTree) {
            for k in (0..tree.len()).rev() {
                let inv = 1.0 / h[(k, k)];
                let anc = tree.ancestors(k);
                for (t, &i) in anc.iter().enumerate() {
                    // H(k, i) at (i, k); row i on itself and on its ancestors j, H(i, j) at (j, i)
                    let a = h[(i, k)] * inv;
                    h[(i, i)] += -a * h[(i, k)];
                    for &j in &anc[t + 1..] {
                        h[(j, i)] += -a * h[(j, k)];
                    }
                    h[(i, k)] = a;
                }
            }
        }
        let mut models: Vec<_> = (0..30).map(|seed| random_tree(seed, TreeOptions::default())).collect();
        let urdf = include_str!("../../../../models/dual_arm.urdf");
        models.push(crate::model::urdf::parse_urdf(urdf, crate::model::urdf::RootJoint::Free).unwrap());
        let mut checked = 0;
        for (seed, model) in models.iter().enumerate() {
            let tree = model.dof_tree();
            let mut rng = Rng::new(seed as u64 + 77);
            let mut data = Data::new(model);
            let m = crba(model, &mut data, &random_configuration(model, &mut rng)).clone();
            let (mut fast, mut slow) = (m.clone(), m.clone());
            ltdl_in_place(&mut fast, tree).unwrap();
            textbook(&mut slow, tree);
            for k in 0..tree.len() {
                for &j in tree.ancestors(k).iter().chain([k].iter()) {
                    assert!(
                        fast[(j, k)] == slow[(j, k)],
                        "model {seed}: entry ({j}, {k}) {:e} against {:e}",
                        fast[(j, k)],
                        slow[(j, k)]
                    );
                    checked += 1;
                }
            }
            // the solve's back substitution (a DOF and its parent in one pass) against one
            // ancestor at a time; the rest of the solve as the solve does it
            let b = random_vector(model.nv(), 1.0, &mut rng);
            let mut x_fast = b.clone();
            ltdl_solve_in_place(&fast, tree, &mut x_fast);
            let (n, l, mut x) = (tree.len(), &slow, b);
            for k in (0..n).rev() {
                let xk = x[k];
                for &i in tree.ancestors(k) {
                    x[i] += -xk * l[(i, k)];
                }
            }
            for k in 0..n {
                x[k] /= l[(k, k)];
            }
            for k in 0..n {
                let col = &l.as_slice()[k * n..(k + 1) * n];
                let acc: f64 = tree.ancestor_runs(k).iter().map(|r| dot(&col[r.clone()], &x[r.clone()])).sum();
                x[k] -= acc;
            }
            assert!(x_fast.iter().zip(&x).all(|(a, b)| a == b), "model {seed}: the solves differ");
        }
        assert!(checked > 2_000, "{checked} entries");
    }

    /// The factorization's unchecked indexing relies on every ancestor run of DOF `k` lying in
    /// `0..k`: a parent array that breaks it (a parent after its child, a cycle) is refused
    /// when the tree is built, and a matrix of the wrong size when it is factorized.
    #[test]
    fn trees_and_matrices_that_break_the_invariant_are_refused() {
        let caught = |f: fn()| std::panic::catch_unwind(f).is_err();
        assert!(caught(|| {
            DofTree::new(vec![None, Some(2), Some(0)]);
        }));
        assert!(caught(|| {
            DofTree::new(vec![None, Some(1)]);
        }));
        assert!(caught(|| {
            let tree = DofTree::new(vec![None, Some(0), Some(1)]);
            let _ = ltdl_in_place(&mut DMatrix::identity(2, 2), &tree);
        }));
        // a valid tree and matrix still factorize
        let tree = DofTree::new(vec![None, Some(0), Some(0)]);
        let mut h = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 1.0, 1.0, 3.0, 0.0, 1.0, 0.0, 2.0]);
        assert!(ltdl_in_place(&mut h, &tree).is_ok());
    }
}
