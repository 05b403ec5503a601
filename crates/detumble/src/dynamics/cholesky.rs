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
        let ck = k * n;
        let hkk = s[k + ck];
        if hkk.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(Error::NotPositiveDefinite { what: "mass matrix", index: k, pivot: hkk });
        }
        let anc = tree.ancestors(k);
        for (t, &i) in anc.iter().enumerate() {
            // H(k, i) lives at (i, k); update row i on its own ancestors j: H(i, j) at (j, i)
            let hki = s[i + ck];
            let a = hki / hkk;
            let ci = i * n;
            s[i + ci] -= a * hki;
            for &j in &anc[t + 1..] {
                s[j + ci] -= a * s[j + ck];
            }
            s[i + ck] = a;
        }
    }
    Ok(())
}

/// Solves `(L^T D L) x = b` in place, given the factor from [`ltdl_in_place`].
pub fn ltdl_solve_in_place(l: &DMatrix<f64>, tree: &DofTree, x: &mut [f64]) {
    let n = tree.len();
    let s = l.as_slice();
    // L^T z = b (back substitution, leaves first)
    for k in (0..n).rev() {
        let xk = x[k];
        let ck = k * n;
        for &i in tree.ancestors(k) {
            x[i] -= s[i + ck] * xk;
        }
    }
    // D y = z
    for k in 0..n {
        x[k] /= s[k + k * n];
    }
    // L x = y (forward substitution, root first)
    for k in 0..n {
        let ck = k * n;
        let mut acc = x[k];
        for &i in tree.ancestors(k) {
            acc -= s[i + ck] * x[i];
        }
        x[k] = acc;
    }
}
