//! Forward dynamics by CRBA + sparse `L^T D L` (RBDA §6.1 with §6.5).

use super::cholesky::{ltdl_in_place, ltdl_solve_in_place};
use super::crba::crba_from_placements;
use super::{rnea, Data};
use crate::error::Result;
use crate::math::Force;
use crate::model::Model;
use nalgebra::DVector;

/// Joint accelerations from `M(q) ddq = tau - h(q, v, f_ext)`, with `M` from CRBA and `h` from
/// RNEA at zero acceleration, solved by the sparse factorization. Writes `data.mass_matrix` (its
/// upper triangle, see [`super::fill_lower_triangle`]),
/// `data.bias`, `data.chol`, `data.ddq`.
pub fn forward_dynamics_crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d DVector<f64>> {
    // h(q, v) = RNEA(q, v, 0): use ddq as the zero-acceleration scratch
    data.ddq.fill(0.0);
    let zero = std::mem::take(&mut data.ddq);
    rnea(model, data, q, v, zero.as_slice(), f_ext);
    data.ddq = zero;
    data.bias.as_mut_slice().copy_from_slice(data.tau.as_slice());
    // M(q) on the placements that RNEA just computed (copied as one slice: nalgebra's
    // `copy_from` goes entry by entry, with two loop counters)
    crba_from_placements(model, data);
    data.chol.as_mut_slice().copy_from_slice(data.mass_matrix.as_slice());
    ltdl_in_place(&mut data.chol, model.dof_tree())?;
    for (k, x) in data.ddq.iter_mut().enumerate() {
        *x = tau[k] - data.bias[k];
    }
    ltdl_solve_in_place(&data.chol, model.dof_tree(), data.ddq.as_mut_slice());
    Ok(&data.ddq)
}
