//! Dynamics in reduced (coupled) coordinates: `M_r = G^T M G`, `h_r = G^T (h + M gamma)`.
//! See [`crate::model::coupling`] for the definitions.

use super::cholesky::{ltdl_in_place, ltdl_solve_in_place};
use super::crba::crba_from_placements;
use super::{rnea, Data};
use crate::error::Result;
use crate::math::Force;
use crate::model::Model;

/// Reduced mass matrix and bias forces at reduced configuration `q_r` and velocity `v_r`,
/// with world-frame external forces `f_ext` (per body) mapped through `G^T`. Writes
/// `data.q_tree`, `data.v_tree`, `data.a_tree` (= gamma), `data.mass_matrix` (its upper triangle),
/// `data.mass_matrix_r` and `data.bias_r`.
pub fn reduced_dynamics(model: &Model, data: &mut Data, q_r: &[f64], v_r: &[f64], f_ext: Option<&[Force]>) {
    let red = model.reduction();
    debug_assert_eq!(q_r.len(), red.nq());
    debug_assert_eq!(v_r.len(), red.nv());
    // expand to the tree: q = g(q_r), v = G v_r, gamma = Gdot v_r
    red.expand_q(q_r, data.q_tree.as_mut_slice());
    red.expand_v(q_r, v_r, data.v_tree.as_mut_slice());
    data.bias_r.fill(0.0);
    let zero = std::mem::take(&mut data.bias_r);
    red.expand_a(q_r, v_r, zero.as_slice(), data.a_tree.as_mut_slice());
    data.bias_r = zero;
    // h + M gamma = RNEA(q, v, gamma, f_ext)
    let (q, v, g) =
        (std::mem::take(&mut data.q_tree), std::mem::take(&mut data.v_tree), std::mem::take(&mut data.a_tree));
    rnea(model, data, q.as_slice(), v.as_slice(), g.as_slice(), f_ext);
    (data.q_tree, data.v_tree, data.a_tree) = (q, v, g);
    red.reduce_force(q_r, data.tau.as_slice(), data.bias_r.as_mut_slice());
    // M on the placements RNEA computed, then G^T M G
    crba_from_placements(model, data);
    red.reduce_matrix(q_r, &data.mass_matrix, &mut data.mass_matrix_r);
}

/// [`reduced_dynamics`] on kinematics already in `data` for the expanded state (placements and
/// twists from [`super::forward_kinematics`] at `q = g(q_r)`, `v = G v_r`), skipping the joint
/// transforms a second time. Writes the same fields (except `q_tree`, `v_tree`).
pub fn reduced_dynamics_on_kinematics(
    model: &Model,
    data: &mut Data,
    q_r: &[f64],
    v_r: &[f64],
    f_ext: Option<&[Force]>,
) {
    let red = model.reduction();
    red.expand_v(q_r, v_r, data.v_tree.as_mut_slice());
    data.bias_r.fill(0.0);
    let zero = std::mem::take(&mut data.bias_r);
    red.expand_a(q_r, v_r, zero.as_slice(), data.a_tree.as_mut_slice());
    data.bias_r = zero;
    let (v, g) = (std::mem::take(&mut data.v_tree), std::mem::take(&mut data.a_tree));
    super::rnea::rnea_on_kinematics(model, data, v.as_slice(), g.as_slice(), f_ext);
    (data.v_tree, data.a_tree) = (v, g);
    red.reduce_force(q_r, data.tau.as_slice(), data.bias_r.as_mut_slice());
    crba_from_placements(model, data);
    red.reduce_matrix(q_r, &data.mass_matrix, &mut data.mass_matrix_r);
}

/// Reduced inverse dynamics `tau_r = M_r a_r + h_r` (generalized forces, reduced coordinates
/// [N m or N]) into `out`, on kinematics already in `data` for the expanded state, with one
/// RNEA and no mass matrix (`G^T RNEA(q, G v_r, G a_r + gamma, f_ext)`). Writes `data.v_tree`,
/// `data.a_tree` and RNEA's fields.
pub fn reduced_inverse_dynamics_on_kinematics(
    model: &Model,
    data: &mut Data,
    q_r: &[f64],
    v_r: &[f64],
    a_r: &[f64],
    f_ext: Option<&[Force]>,
    out: &mut [f64],
) {
    let red = model.reduction();
    red.expand_v(q_r, v_r, data.v_tree.as_mut_slice());
    red.expand_a(q_r, v_r, a_r, data.a_tree.as_mut_slice());
    let (v, g) = (std::mem::take(&mut data.v_tree), std::mem::take(&mut data.a_tree));
    super::rnea::rnea_on_kinematics(model, data, v.as_slice(), g.as_slice(), f_ext);
    (data.v_tree, data.a_tree) = (v, g);
    red.reduce_force(q_r, data.tau.as_slice(), out);
}

/// The reduced mass matrix `M_r = G^T M G` alone into `data.mass_matrix_r`, on the placements
/// already in `data.world_from_body` (from kinematics at `q = g(q_r)`).
pub fn reduced_mass_matrix_on_kinematics(model: &Model, data: &mut Data, q_r: &[f64]) {
    crba_from_placements(model, data);
    model.reduction().reduce_matrix(q_r, &data.mass_matrix, &mut data.mass_matrix_r);
}

/// Reduced accelerations from `M_r a_r = tau_r - h_r`, into `data.ddq_r`.
pub fn reduced_forward_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q_r: &[f64],
    v_r: &[f64],
    tau_r: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d nalgebra::DVector<f64>> {
    reduced_dynamics(model, data, q_r, v_r, f_ext);
    let tree = model.reduction().dof_tree();
    data.chol_r.as_mut_slice().copy_from_slice(data.mass_matrix_r.as_slice());
    ltdl_in_place(&mut data.chol_r, tree)?;
    for k in 0..tau_r.len() {
        data.ddq_r[k] = tau_r[k] - data.bias_r[k];
    }
    ltdl_solve_in_place(&data.chol_r, tree, data.ddq_r.as_mut_slice());
    Ok(&data.ddq_r)
}
