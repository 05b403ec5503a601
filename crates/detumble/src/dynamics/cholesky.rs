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
    debug_assert_eq!(h.nrows(), n);
    let s = h.as_mut_slice();
    for k in (0..n).rev() {
        // column k, and the columns of its ancestors (all before it)
        let (lo, hi) = s.split_at_mut(k * n);
        let col_k = &mut hi[..n];
        let hkk = col_k[k];
        if hkk.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(Error::NotPositiveDefinite { what: "mass matrix", index: k, pivot: hkk });
        }
        let inv_hkk = 1.0 / hkk;
        // k's ancestors i, nearest first, as runs of consecutive DOFs: the ancestors of an i
        // in run t are the rest of that run below it and the runs after t (so no per-i lookup)
        let runs = tree.ancestor_runs(k);
        for (t, run) in runs.iter().enumerate() {
            for i in run.clone().rev() {
                // H(k, i) lives at (i, k); update row i on its own ancestors j: H(i, j) at
                // (j, i) (their entries of column k are still H's, overwritten only at their
                // own turn)
                let col_i = &mut lo[i * n..(i + 1) * n];
                let hki = col_k[i];
                let a = hki * inv_hkk;
                col_i[i] -= a * hki;
                axpy(&mut col_i[run.start..i], -a, &col_k[run.start..i]);
                for r in &runs[t + 1..] {
                    axpy(&mut col_i[r.clone()], -a, &col_k[r.clone()]);
                }
                col_k[i] = a;
            }
        }
    }
    Ok(())
}

/// `x += alpha y` over equal-length slices.
#[inline(always)]
fn axpy(x: &mut [f64], alpha: f64, y: &[f64]) {
    for (x, y) in x.iter_mut().zip(y) {
        *x += alpha * y;
    }
}

/// Solves `(L^T D L) x = b` in place, given the factor from [`ltdl_in_place`]. The ancestors
/// of each DOF are walked as runs of consecutive indices ([`DofTree::ancestor_runs`]), so each
/// substitution is a few contiguous `axpy`s and dot products.
pub fn ltdl_solve_in_place(l: &DMatrix<f64>, tree: &DofTree, x: &mut [f64]) {
    let n = tree.len();
    let s = l.as_slice();
    // L^T z = b (back substitution, leaves first)
    for k in (0..n).rev() {
        let xk = x[k];
        let col = &s[k * n..(k + 1) * n];
        for r in tree.ancestor_runs(k) {
            for (xi, li) in x[r.clone()].iter_mut().zip(&col[r.clone()]) {
                *xi -= li * xk;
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
}
