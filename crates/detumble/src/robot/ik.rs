//! Damped least-squares inverse kinematics on a subset of the reduced coordinates
//! (Wampler 1986; Buss 2004): `dq = J^T (J J^T + lambda^2 1)^-1 e`, iterated.

use crate::dynamics::{body_jacobian, forward_kinematics, point_jacobian, Data, Frame};
use crate::error::{Error, Result};
use crate::math::so3::{matrix_to_quat, quat_log};
use crate::math::{Mat3, Vec3};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// A pose goal for a point fixed on a body.
#[derive(Clone, Debug)]
pub struct IkGoal {
    /// The body carrying the point.
    pub body: usize,
    /// The point in the body frame [m].
    pub point_body: Vec3,
    /// Desired world position of the point [m].
    pub position: Vec3,
    /// Desired world orientation of the body (`world_from_body` rotation), or `None` for a
    /// position-only goal.
    pub rotation: Option<Mat3>,
    /// Weight of the orientation error against the position error [m/rad]: the solver
    /// minimizes `|e_p|^2 + w^2 |e_r|^2`, so a small weight makes the position the priority
    /// when both cannot be met.
    pub rotation_weight: f64,
}

/// Outcome of [`solve_dls`].
#[derive(Clone, Debug, PartialEq)]
pub struct IkReport {
    /// Iterations used.
    pub iterations: usize,
    /// Final position error [m].
    pub position_error: f64,
    /// Final orientation error [rad] (0 for position-only goals).
    pub rotation_error: f64,
}

/// Moves the reduced coordinates `coords` (1-DOF joints; `dofs` their reduced velocity
/// indices) of `q_r` by damped Gauss-Newton steps (damping `lambda` [m]) until the weighted
/// error falls below `tol` or the steps stop making progress (a joint step below 1e-12 rad:
/// the goal is then met in the weighted least-squares sense). Returns the final errors, which
/// the caller should check; fails with `InvalidParameter { field: "ik" }` after `max_iter`
/// iterations without convergence.
#[allow(clippy::too_many_arguments)]
pub fn solve_dls(
    model: &Model,
    data: &mut Data,
    q_r: &mut [f64],
    coords: &[usize],
    dofs: &[usize],
    goal: &IkGoal,
    lambda: f64,
    tol: f64,
    max_iter: usize,
) -> Result<IkReport> {
    let red = model.reduction();
    let nv = model.nv();
    let rows = if goal.rotation.is_some() { 6 } else { 3 };
    let n = dofs.len();
    let mut q_tree = vec![0.0; model.nq()];
    let mut jp = DMatrix::<f64>::zeros(3, nv);
    let mut jb = DMatrix::<f64>::zeros(6, nv);
    let mut j = DMatrix::<f64>::zeros(rows, n);
    let mut e = DVector::<f64>::zeros(rows);
    for it in 0..=max_iter {
        red.expand_q(q_r, &mut q_tree);
        forward_kinematics(model, data, &q_tree, None, None);
        let pose = data.world_from_body[goal.body];
        let ep = goal.position - pose.act_point(&goal.point_body);
        let er = match goal.rotation {
            Some(r) => quat_log(&matrix_to_quat(&(r * pose.rot.transpose()))),
            None => Vec3::zeros(),
        };
        let w = goal.rotation_weight;
        let report = IkReport { iterations: it, position_error: ep.norm(), rotation_error: er.norm() };
        if (ep.norm_squared() + w * w * er.norm_squared()).sqrt() <= tol {
            return Ok(report);
        }
        if it == max_iter {
            break;
        }
        point_jacobian(model, data, goal.body, &goal.point_body, &mut jp);
        if rows == 6 {
            body_jacobian(model, data, goal.body, Frame::World, &mut jb);
        }
        for (c, &r) in dofs.iter().enumerate() {
            // reduced column: tree column of the DOF plus its followers (none for arm joints)
            let mut g = vec![0.0; nv];
            let mut vr = vec![0.0; red.nv()];
            vr[r] = 1.0;
            red.expand_v(q_r, &vr, &mut g);
            for row in 0..3 {
                j[(row, c)] = (0..nv).map(|t| jp[(row, t)] * g[t]).sum::<f64>();
            }
            if rows == 6 {
                for row in 0..3 {
                    j[(3 + row, c)] = w * (0..nv).map(|t| jb[(row, t)] * g[t]).sum::<f64>();
                }
            }
        }
        for k in 0..3 {
            e[k] = ep[k];
            if rows == 6 {
                e[3 + k] = w * er[k];
            }
        }
        let jjt: DMatrix<f64> = &j * j.transpose() + DMatrix::<f64>::identity(rows, rows) * (lambda * lambda);
        let y: DVector<f64> = jjt
            .cholesky()
            .ok_or_else(|| Error::InvalidParameter { field: "ik".into(), reason: "singular damped system".into() })?
            .solve(&e);
        let dq: DVector<f64> = j.transpose() * y;
        for (c, &k) in coords.iter().enumerate() {
            q_r[k] += dq[c];
        }
        if dq.amax() < 1e-12 {
            return Ok(IkReport { iterations: it + 1, ..report });
        }
    }
    Err(Error::InvalidParameter { field: "ik".into(), reason: format!("did not converge in {max_iter} iterations") })
}
