//! Sparse `L^T D L` factorization of a joint-space mass matrix exploiting branch-induced
//! sparsity (RBDA §6.5, Tables 6.3 and 6.4).
//!
//! With the expanded parent array `lambda` (DOF `k`'s parent DOF, `lambda(k) < k`), entry
//! `(k, j)` can be non-zero only if `j` is `k` or an ancestor of `k`; the factor keeps that
//! pattern, so the work is O(n d^2) for depth `d` instead of O(n^3).

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Factorizes `h = L^T D L` in place: afterwards the diagonal of `h` holds `D` and the strict
/// lower triangle (on the sparsity pattern) holds `L` (unit diagonal implied). Only the lower
/// triangle on the pattern is read.
pub fn ltdl_in_place(h: &mut DMatrix<f64>, lambda: &[Option<usize>]) -> Result<()> {
    let n = lambda.len();
    for k in (0..n).rev() {
        let hkk = h[(k, k)];
        if !(hkk > 0.0) {
            return Err(Error::NotPositiveDefinite { what: "mass matrix", index: k, pivot: hkk });
        }
        let mut i = lambda[k];
        while let Some(ii) = i {
            let a = h[(k, ii)] / hkk;
            let mut j = Some(ii);
            while let Some(jj) = j {
                h[(ii, jj)] -= a * h[(k, jj)];
                j = lambda[jj];
            }
            h[(k, ii)] = a;
            i = lambda[ii];
        }
    }
    Ok(())
}

/// Solves `(L^T D L) x = b` in place, given the factor from [`ltdl_in_place`].
pub fn ltdl_solve_in_place(l: &DMatrix<f64>, lambda: &[Option<usize>], x: &mut [f64]) {
    let n = lambda.len();
    // L^T z = b (back substitution, leaves first)
    for k in (0..n).rev() {
        let xk = x[k];
        let mut i = lambda[k];
        while let Some(ii) = i {
            x[ii] -= l[(k, ii)] * xk;
            i = lambda[ii];
        }
    }
    // D y = z
    for (k, xk) in x.iter_mut().enumerate().take(n) {
        *xk /= l[(k, k)];
    }
    // L x = y (forward substitution, root first)
    for k in 0..n {
        let mut s = x[k];
        let mut i = lambda[k];
        while let Some(ii) = i {
            s -= l[(k, ii)] * x[ii];
            i = lambda[ii];
        }
        x[k] = s;
    }
}
