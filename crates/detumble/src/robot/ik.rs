//! Damped least-squares inverse kinematics on a subset of the reduced coordinates
//! (Wampler 1986; Buss 2004): `dq = J^T (J J^T + lambda^2 1)^-1 e`, iterated.

use crate::dynamics::{body_jacobian, forward_kinematics, point_jacobian, Data, Frame};
use crate::error::{Error, Result};
use crate::math::so3::{matrix_to_quat, quat_log};
use crate::math::{Mat3, Vec3};
use crate::model::Model;
use crate::robot::dual_arm::ArmIndices;
use nalgebra::{DMatrix, DVector};

/// A pose goal for a point fixed on a body.
#[derive(Clone, Debug)]
pub struct IkGoal {
    /// The body carrying the point.
    pub body: usize,
    /// The point in the body frame \[m\].
    pub point_body: Vec3,
    /// Desired world position of the point \[m\].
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
    /// Final position error \[m\].
    pub position_error: f64,
    /// Final orientation error \[rad\] (0 for position-only goals).
    pub rotation_error: f64,
}

/// Moves the reduced coordinates `coords` (1-DOF joints; `dofs` their reduced velocity
/// indices) of `q_r` by damped Gauss-Newton steps (damping `lambda` \[m\]) until the weighted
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

/// A palm pose goal with its first two time derivatives (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseJet {
    /// Desired `world_from_palm` rotation.
    pub rotation: Mat3,
    /// Its angular velocity [rad/s].
    pub omega: Vec3,
    /// Its angular acceleration [rad/s^2].
    pub alpha: Vec3,
    /// Desired palm origin \[m\].
    pub position: Vec3,
    /// Its velocity [m/s].
    pub velocity: Vec3,
    /// Its acceleration [m/s^2].
    pub acceleration: Vec3,
}

/// Preallocated workspace of [`pose_references`] (so that it allocates nothing).
#[derive(Clone, Debug)]
pub struct PoseWork {
    data: Data,
    q: Vec<f64>,
    q_tree: Vec<f64>,
    v_tree: Vec<f64>,
    jp: DMatrix<f64>,
    jb: DMatrix<f64>,
    zeros: Vec<f64>,
}

impl PoseWork {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> Self {
        PoseWork {
            data: Data::new(model),
            q: vec![0.0; model.reduction().nq()],
            q_tree: vec![0.0; model.nq()],
            v_tree: vec![0.0; model.nv()],
            jp: DMatrix::zeros(3, model.nv()),
            jb: DMatrix::zeros(6, model.nv()),
            zeros: vec![0.0; model.nv()],
        }
    }
}

/// Largest 2-norm of the seven joint reference rates [rad/s] that [`pose_references`] returns:
/// above it the solve is damped until it is met (a trust region), so that near a singular arm
/// pose the references slow down instead of exploding. Well above the paper's case under full
/// following (`docs/control.md` §6), so it does not act away from singular poses.
pub const MAX_REFERENCE_RATE: f64 = 1.0;

/// Largest 2-norm of one Gauss-Newton step of the joint references \[rad\] in [`pose_references`]
/// (the same trust region for the position refinement): a control period's worth of
/// [`MAX_REFERENCE_RATE`] at the paper's 1 ms control step, times ten.
pub const MAX_REFERENCE_STEP: f64 = 1e-2;

/// Solves `(A + mu 1) x = b` for the least `mu >= 0` with `|x| <= limit` (Levenberg-Marquardt's
/// trust-region damping: `mu = 0`, the plain solve, whenever that is within the limit; else
/// `|x(mu)|`, which falls monotonically with `mu`, is bisected to the limit within 1e-3). Returns
/// the factorization used and `x`, or None when `A` is not positive definite.
fn bounded_solve(
    a: &nalgebra::SMatrix<f64, 7, 7>,
    b: &nalgebra::SVector<f64, 7>,
    limit: f64,
) -> Option<(nalgebra::Cholesky<f64, nalgebra::Const<7>>, nalgebra::SVector<f64, 7>)> {
    let ch = a.cholesky()?;
    let x = ch.solve(b);
    if x.norm() <= limit {
        return Some((ch, x));
    }
    let damped = |mu: f64| {
        let mut am = *a;
        for i in 0..7 {
            am[(i, i)] += mu;
        }
        let ch = am.cholesky()?;
        let x = ch.solve(b);
        Some((ch, x))
    };
    // |x(mu)| <= |b| / mu: mu = |b| / limit is always within the limit
    let (mut lo, mut hi) = (0.0, b.norm() / limit);
    let mut best = damped(hi)?;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let trial = damped(mid)?;
        if trial.1.norm() <= limit {
            hi = mid;
            best = trial;
            // within 1e-3 below the limit: close enough
            if best.1.norm() >= limit * (1.0 - 1e-3) {
                break;
            }
        } else {
            lo = mid;
        }
    }
    Some(best)
}

/// Resolved-rate references of the seven arm joints of `arm` for a palm pose goal at the
/// reduced configuration `q`: a few damped Gauss-Newton iterations refine the previous
/// references `q_ref` \[rad\] (warm start), then `q_dot = A^-1 J^T W x_dot` and
/// `q_ddot = A^-1 J^T W (x_ddot - Jdot q_dot)` with `A = J^T W J + lambda^2 1`,
/// `W = diag(1, 1, 1, w^2, w^2, w^2)` (position first; the planar default arm cannot meet every
/// 6-D goal exactly). Near a singular pose the steps and rates are held to
/// [`MAX_REFERENCE_STEP`] and [`MAX_REFERENCE_RATE`] by a larger damping, which then also
/// serves `q_ddot`. Returns `(q, q_dot, q_ddot)` per joint [rad, rad/s, rad/s^2].
pub fn pose_references(
    model: &Model,
    arm: &ArmIndices,
    q: &[f64],
    q_ref: &mut [f64; 7],
    goal: &PoseJet,
    w: &mut PoseWork,
) -> [(f64, f64, f64); 7] {
    use nalgebra::{SMatrix, SVector};
    const LAMBDA2: f64 = 1e-8;
    const W2: f64 = 1.0;
    let idx = arm;
    let red = model.reduction();
    let cols: [usize; 7] = std::array::from_fn(|k| model.v_index(idx.joint_bodies[k]));
    w.q.copy_from_slice(q);
    let mut a = SMatrix::<f64, 7, 7>::zeros();
    let build = |w: &mut PoseWork, a: &mut SMatrix<f64, 7, 7>| {
        point_jacobian(model, &w.data, idx.palm, &Vec3::zeros(), &mut w.jp);
        body_jacobian(model, &w.data, idx.palm, Frame::World, &mut w.jb);
        for i in 0..7 {
            for j in 0..7 {
                let (ci, cj) = (cols[i], cols[j]);
                let mut s = 0.0;
                for r in 0..3 {
                    s += w.jp[(r, ci)] * w.jp[(r, cj)] + W2 * w.jb[(r, ci)] * w.jb[(r, cj)];
                }
                a[(i, j)] = s + if i == j { LAMBDA2 } else { 0.0 };
            }
        }
    };
    let rhs = |w: &PoseWork, lin: &Vec3, ang: &Vec3| -> SVector<f64, 7> {
        SVector::<f64, 7>::from_fn(|i, _| {
            let c = cols[i];
            (0..3).map(|r| w.jp[(r, c)] * lin[r] + W2 * w.jb[(r, c)] * ang[r]).sum()
        })
    };
    for _ in 0..3 {
        for k in 0..7 {
            w.q[idx.coords[k]] = q_ref[k];
        }
        red.expand_q(&w.q, &mut w.q_tree);
        forward_kinematics(model, &mut w.data, &w.q_tree, None, None);
        let pose = w.data.world_from_body[idx.palm];
        let e_p = goal.position - pose.trans;
        let e_r = quat_log(&matrix_to_quat(&(goal.rotation * pose.rot.transpose())));
        build(w, &mut a);
        let Some((_, dq)) = bounded_solve(&a, &rhs(w, &e_p, &e_r), MAX_REFERENCE_STEP) else { break };
        for k in 0..7 {
            q_ref[k] += dq[k];
        }
        if dq.amax() < 1e-12 {
            break;
        }
    }
    // rates at the refined references
    for k in 0..7 {
        w.q[idx.coords[k]] = q_ref[k];
    }
    red.expand_q(&w.q, &mut w.q_tree);
    forward_kinematics(model, &mut w.data, &w.q_tree, None, None);
    build(w, &mut a);
    let Some((ch, qd)) = bounded_solve(&a, &rhs(w, &goal.velocity, &goal.omega), MAX_REFERENCE_RATE) else {
        return std::array::from_fn(|k| (q_ref[k], 0.0, 0.0));
    };
    // Jdot qdot: the palm's acceleration at zero joint accelerations
    w.v_tree.iter_mut().for_each(|x| *x = 0.0);
    for k in 0..7 {
        w.v_tree[cols[k]] = qd[k];
    }
    forward_kinematics(model, &mut w.data, &w.q_tree, Some(&w.v_tree), Some(&w.zeros));
    let x = w.data.world_from_body[idx.palm];
    let (vb, ab) = (w.data.v[idx.palm], w.data.a[idx.palm]);
    let bias_ang = x.rot * ab.ang;
    let bias_lin = x.rot * (ab.lin + vb.ang.cross(&vb.lin));
    let qdd = ch.solve(&rhs(w, &(goal.acceleration - bias_lin), &(goal.alpha - bias_ang)));
    std::array::from_fn(|k| (q_ref[k], qd[k], qdd[k]))
}

#[cfg(test)]
mod tests {
    use super::bounded_solve;
    use nalgebra::{SMatrix, SVector};

    /// A rank-deficient Gram matrix `J^T J + 1e-8 1` (6 x 7 `J` with one nearly dependent row,
    /// like an arm near a singular pose) and a right-hand side in its row space.
    fn near_singular(seed: u64) -> (SMatrix<f64, 7, 7>, SVector<f64, 7>) {
        let mut s = seed;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut j = SMatrix::<f64, 6, 7>::from_fn(|_, _| next());
        let (r0, r1) = (j.row(0).into_owned(), j.row(1).into_owned());
        j.set_row(5, &(r0 + r1 * 0.5 + r0 * 1e-4));
        let a = j.transpose() * j + SMatrix::<f64, 7, 7>::identity() * 1e-8;
        let e = SVector::<f64, 6>::from_fn(|_, _| next());
        (a, j.transpose() * e)
    }

    /// Within the limit the plain Cholesky solve comes back bit for bit; beyond it, the result
    /// is a damped solution `(A + mu 1) x = b` with `mu >= 0` whose norm lies in
    /// `[limit (1 - 1e-3), limit]`. The residual bound 1e-9 |b| allows for the conditioning of
    /// `A + mu 1` at the small `mu` found (about 1e-4 here) times double round-off.
    #[test]
    fn the_trust_region_returns_the_plain_or_a_damped_solve() {
        for seed in 1..20 {
            let (a, b) = near_singular(seed);
            let plain = a.cholesky().unwrap().solve(&b);
            let (_, x) = bounded_solve(&a, &b, 2.0 * plain.norm()).unwrap();
            assert_eq!(x, plain, "seed {seed}: within the limit");
            let limit = 0.1 * plain.norm();
            let (ch, x) = bounded_solve(&a, &b, limit).unwrap();
            assert!(x.norm() <= limit && x.norm() >= limit * (1.0 - 1e-3), "seed {seed}: |x| = {}", x.norm());
            let r = b - a * x;
            let mu = r.dot(&x) / x.norm_squared();
            assert!(mu > 0.0, "seed {seed}: mu = {mu}");
            assert!((r - x * mu).norm() <= 1e-9 * b.norm(), "seed {seed}: not a damped solve");
            // the returned factor is that of A + mu 1: it reproduces x
            assert!((ch.solve(&b) - x).norm() <= 1e-12 * x.norm().max(1.0), "seed {seed}: factor");
        }
    }
}
