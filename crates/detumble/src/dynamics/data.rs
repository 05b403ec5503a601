//! Preallocated workspace for one [`Model`]: every intermediate and result of the algorithms.

use crate::math::{Force, Mat6, Motion, SpatialInertia, Transform, Vec6};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// Workspace of the dynamics algorithms (Pinocchio's `Data`, MuJoCo's `mjData`). Create once
/// per model with [`Data::new`]; no algorithm allocates afterwards.
#[derive(Clone, Debug)]
pub struct Data {
    /// `parent_from_body` of each body (world for roots); computed by kinematics.
    pub parent_from_body: Vec<Transform>,
    /// `world_from_body` pose of each body; computed by kinematics.
    pub world_from_body: Vec<Transform>,
    /// Body twist, body frame [rad/s, m/s]; computed by kinematics with `v`.
    pub v: Vec<Motion>,
    /// Body spatial acceleration, body frame [rad/s^2, m/s^2] (includes `-gravity` in RNEA);
    /// computed by kinematics with `a`, by RNEA and by ABA.
    pub a: Vec<Motion>,
    /// Spatial force transmitted by each body's joint, body frame [N m, N]; computed by RNEA.
    pub f: Vec<Force>,
    /// Joint torques from RNEA [N m or N], length `nv`.
    pub tau: DVector<f64>,
    /// Composite rigid-body inertia of each subtree, in the body's own frame (about its
    /// origin); computed by CRBA.
    pub ic: Vec<SpatialInertia>,
    /// The CRBA's row forces `F_k = Ic S_k` of every DOF as a `6 x nv` matrix by rows
    /// (component `c` of DOF `k`'s force at `c * nv + k`, angular first), each in the frame of
    /// the body the pass last reached in its subtree.
    pub(crate) f_rows: Vec<f64>,
    /// Joint-space mass matrix `M(q)`, `nv x nv` [kg, kg m, kg m^2]: full symmetric after
    /// [`crba`](fn@super::crba), the upper triangle only (the strict lower one left as it was) after
    /// [`super::crba_upper`], `forward_dynamics_crba` and the reduced dynamics.
    pub mass_matrix: DMatrix<f64>,
    /// Bias forces `h(q, v) = C(q, v) v + g(q) - J^T f_ext`, length `nv`; computed by
    /// `forward_dynamics_crba`.
    pub bias: DVector<f64>,
    /// Sparse `L^T D L` factor of the mass matrix; computed by `forward_dynamics_crba`.
    pub chol: DMatrix<f64>,
    /// Joint accelerations, length `nv`; computed by ABA and `forward_dynamics_crba`.
    pub ddq: DVector<f64>,
    /// Articulated-body inertia, body frame; computed by ABA.
    pub ia: Vec<Mat6>,
    /// Articulated bias force, body frame; computed by ABA.
    pub pa: Vec<Force>,
    /// Velocity-product acceleration `v x S qdot`, body frame; computed by ABA.
    pub c: Vec<Motion>,
    pub(crate) ab_u: Vec<Mat6>,
    pub(crate) ab_dinv: Vec<Mat6>,
    pub(crate) ab_uu: Vec<Vec6>,
    /// Tree configuration expanded from reduced coordinates; computed by `reduced_dynamics`.
    pub q_tree: DVector<f64>,
    /// Tree velocity `G v_r`; computed by `reduced_dynamics`.
    pub v_tree: DVector<f64>,
    /// Tree acceleration `G a_r + gamma` (`gamma` alone in `reduced_dynamics`).
    pub a_tree: DVector<f64>,
    /// Reduced mass matrix `G^T M G`; computed by `reduced_dynamics`.
    pub mass_matrix_r: DMatrix<f64>,
    /// Reduced bias forces `G^T (h + M gamma)`; computed by `reduced_dynamics`.
    pub bias_r: DVector<f64>,
    /// Factor of the reduced mass matrix; computed by `reduced_forward_dynamics`.
    pub chol_r: DMatrix<f64>,
    /// Reduced accelerations; computed by `reduced_forward_dynamics`.
    pub ddq_r: DVector<f64>,
}

impl Data {
    /// Allocates a workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let (nb, nv, nq) = (model.nb(), model.nv(), model.nq());
        let nvr = model.reduction().nv();
        Data {
            parent_from_body: vec![Transform::IDENTITY; nb],
            world_from_body: vec![Transform::IDENTITY; nb],
            v: vec![Motion::ZERO; nb],
            a: vec![Motion::ZERO; nb],
            f: vec![Force::ZERO; nb],
            tau: DVector::zeros(nv),
            ic: vec![SpatialInertia::ZERO; nb],
            f_rows: vec![0.0; 6 * nv],
            mass_matrix: DMatrix::zeros(nv, nv),
            bias: DVector::zeros(nv),
            chol: DMatrix::zeros(nv, nv),
            ddq: DVector::zeros(nv),
            ia: vec![Mat6::zeros(); nb],
            pa: vec![Force::ZERO; nb],
            c: vec![Motion::ZERO; nb],
            ab_u: vec![Mat6::zeros(); nb],
            ab_dinv: vec![Mat6::zeros(); nb],
            ab_uu: vec![Vec6::zeros(); nb],
            q_tree: DVector::zeros(nq),
            v_tree: DVector::zeros(nv),
            a_tree: DVector::zeros(nv),
            mass_matrix_r: DMatrix::zeros(nvr, nvr),
            bias_r: DVector::zeros(nvr),
            chol_r: DMatrix::zeros(nvr, nvr),
            ddq_r: DVector::zeros(nvr),
        }
    }
}
