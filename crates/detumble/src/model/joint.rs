//! Joint models: transform, motion subspace and configuration maps (`jcalc` in RBDA §4.4).

use crate::math::so3::{axis_angle, quat_exp, quat_log, quat_mul, quat_to_matrix, se3_v, se3_v_inv};
use crate::math::{Force, Mat3, Motion, Planar, Transform, Vec3};

/// A joint between a body and its parent. The body frame is the joint's child frame; the
/// joint's parent frame is fixed to the parent body at the body's `placement`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Joint {
    /// Rotation about a unit `axis` (child-frame components, equal in both joint frames);
    /// `q` \[rad\], `v` [rad/s].
    Revolute {
        /// Unit rotation axis.
        axis: Vec3,
    },
    /// Translation along a unit `axis`; `q` \[m\], `v` [m/s].
    Prismatic {
        /// Unit translation axis.
        axis: Vec3,
    },
    /// Ball joint: `q` is a unit quaternion `[w, x, y, z]` (parent_from_child), `v` the
    /// relative angular velocity in the child frame [rad/s].
    Spherical,
    /// Rigid attachment, no coordinates.
    Fixed,
    /// Free (floating) joint: `q = [p (3) m, quaternion [w, x, y, z]]` with `p` the child origin
    /// in the parent frame and the quaternion parent_from_child; `v = [omega (3), v (3)]`, the
    /// child's twist expressed in the child frame (angular [rad/s], then linear velocity of
    /// the child origin [m/s]).
    Free,
}

impl Joint {
    /// Number of configuration coordinates.
    #[inline]
    pub fn nq(&self) -> usize {
        match self {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => 1,
            Joint::Spherical => 4,
            Joint::Fixed => 0,
            Joint::Free => 7,
        }
    }

    /// Number of velocity coordinates (degrees of freedom).
    #[inline]
    pub fn nv(&self) -> usize {
        match self {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => 1,
            Joint::Spherical => 3,
            Joint::Fixed => 0,
            Joint::Free => 6,
        }
    }

    /// Short type name as used in URDF (`revolute`, `prismatic`, `spherical`, `fixed`, `floating`).
    pub fn type_name(&self) -> &'static str {
        match self {
            Joint::Revolute { .. } => "revolute",
            Joint::Prismatic { .. } => "prismatic",
            Joint::Spherical => "spherical",
            Joint::Fixed => "fixed",
            Joint::Free => "floating",
        }
    }

    /// Joint transform `jointparent_from_child` for configuration `q` (length `nq`).
    #[inline]
    pub fn transform(&self, q: &[f64]) -> Transform {
        match self {
            Joint::Revolute { axis } => Transform::from_rotation(revolute_rotation(axis, q[0])),
            Joint::Prismatic { axis } => Transform::from_translation(axis * q[0]),
            Joint::Spherical => Transform::from_rotation(quat_to_matrix(q)),
            Joint::Fixed => Transform::IDENTITY,
            Joint::Free => Transform::new(quat_to_matrix(&q[3..7]), Vec3::new(q[0], q[1], q[2])),
        }
    }

    /// Joint twist `S v` in the child frame, for joint velocity `v` (length `nv`).
    #[inline(always)]
    pub fn motion(&self, v: &[f64]) -> Motion {
        match self {
            Joint::Revolute { axis } => Motion::new(axis * v[0], Vec3::zeros()),
            Joint::Prismatic { axis } => Motion::new(Vec3::zeros(), axis * v[0]),
            Joint::Spherical => Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::zeros()),
            Joint::Fixed => Motion::ZERO,
            Joint::Free => Motion::from_slice(v),
        }
    }

    /// `v x vj` for this joint's `vj = S qdot` (the velocity-product term of a body's
    /// acceleration, child frame), skipping the half of `vj` that is zero for a revolute,
    /// spherical or prismatic joint: equal to `v.cross_motion(vj)`.
    #[inline(always)]
    pub fn cross_joint_motion(&self, v: &Motion, vj: &Motion) -> Motion {
        match self {
            Joint::Revolute { .. } | Joint::Spherical => Motion::new(v.ang.cross(&vj.ang), v.lin.cross(&vj.ang)),
            Joint::Prismatic { .. } => Motion::new(Vec3::zeros(), v.ang.cross(&vj.lin)),
            Joint::Fixed => Motion::ZERO,
            Joint::Free => v.cross_motion(vj),
        }
    }

    /// Column `k` of the motion subspace `S` (child frame).
    #[inline]
    pub fn subspace_column(&self, k: usize) -> Motion {
        match self {
            Joint::Revolute { axis } => Motion::new(*axis, Vec3::zeros()),
            Joint::Prismatic { axis } => Motion::new(Vec3::zeros(), *axis),
            Joint::Spherical => {
                let mut a = Vec3::zeros();
                a[k] = 1.0;
                Motion::new(a, Vec3::zeros())
            }
            Joint::Fixed => Motion::ZERO,
            Joint::Free => {
                let mut m = [0.0; 6];
                m[k] = 1.0;
                Motion::from_slice(&m)
            }
        }
    }

    /// Generalized force `S^T f` of a child-frame wrench `f`, written into `out` (length `nv`).
    #[inline]
    pub fn project_force(&self, f: &Force, out: &mut [f64]) {
        match self {
            Joint::Revolute { axis } => out[0] = axis.dot(&f.ang),
            Joint::Prismatic { axis } => out[0] = axis.dot(&f.lin),
            Joint::Spherical => out[..3].copy_from_slice(f.ang.as_slice()),
            Joint::Fixed => {}
            Joint::Free => f.write_to(out),
        }
    }

    /// Neutral configuration (zero angles, identity quaternions) written into `q`.
    pub fn neutral(&self, q: &mut [f64]) {
        match self {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => q[0] = 0.0,
            Joint::Spherical => q.copy_from_slice(&[1.0, 0.0, 0.0, 0.0]),
            Joint::Fixed => {}
            Joint::Free => q.copy_from_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        }
    }

    /// Time derivative of the configuration coordinates `dq/dt` (length `nq`) for joint
    /// velocity `v` (length `nv`); quaternion rates follow `dq/dt = q * [0, omega] / 2`.
    #[inline]
    pub fn configuration_rate(&self, q: &[f64], v: &[f64], qdot: &mut [f64]) {
        match self {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => qdot[0] = v[0],
            Joint::Spherical => quat_rate(q, v, qdot),
            Joint::Fixed => {}
            Joint::Free => {
                let r = quat_to_matrix(&q[3..7]);
                let pd = r * Vec3::new(v[3], v[4], v[5]);
                qdot[..3].copy_from_slice(pd.as_slice());
                quat_rate(&q[3..7], &v[..3], &mut qdot[3..7]);
            }
        }
    }

    /// Configuration reached from `q` by moving with constant joint velocity `v` for unit time
    /// (exponential map on R, SO(3) or SE(3)), written into `out`.
    pub fn integrate(&self, q: &[f64], v: &[f64], out: &mut [f64]) {
        match self {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => out[0] = q[0] + v[0],
            Joint::Spherical => {
                let dq = quat_exp(&Vec3::new(v[0], v[1], v[2]));
                let qn = normalized_quat(&quat_mul(&[q[0], q[1], q[2], q[3]], &dq));
                out.copy_from_slice(&qn);
            }
            Joint::Fixed => {}
            Joint::Free => {
                let w = Vec3::new(v[0], v[1], v[2]);
                let u = Vec3::new(v[3], v[4], v[5]);
                let r = quat_to_matrix(&q[3..7]);
                let p = Vec3::new(q[0], q[1], q[2]) + r * (se3_v(&w) * u);
                let qn = normalized_quat(&quat_mul(&[q[3], q[4], q[5], q[6]], &quat_exp(&w)));
                out[..3].copy_from_slice(p.as_slice());
                out[3..7].copy_from_slice(&qn);
            }
        }
    }

    /// Joint velocity `v` such that `integrate(q0, v) = q1` (logarithm map), written into `out`.
    pub fn difference(&self, q0: &[f64], q1: &[f64], out: &mut [f64]) {
        match self {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => out[0] = q1[0] - q0[0],
            Joint::Spherical => {
                let inv = [q0[0], -q0[1], -q0[2], -q0[3]];
                let d = quat_mul(&inv, &[q1[0], q1[1], q1[2], q1[3]]);
                out.copy_from_slice(quat_log(&normalized_quat(&d)).as_slice());
            }
            Joint::Fixed => {}
            Joint::Free => {
                let inv = [q0[3], -q0[4], -q0[5], -q0[6]];
                let d = quat_mul(&inv, &[q1[3], q1[4], q1[5], q1[6]]);
                let w = quat_log(&normalized_quat(&d));
                let r0 = quat_to_matrix(&q0[3..7]);
                let dp = Vec3::new(q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]);
                let u = se3_v_inv(&w) * r0.tr_mul(&dp);
                out[..3].copy_from_slice(w.as_slice());
                out[3..6].copy_from_slice(u.as_slice());
            }
        }
    }

    /// Renormalizes the quaternion part of `q`, if any.
    #[inline]
    pub fn normalize(&self, q: &mut [f64]) {
        match self {
            Joint::Spherical => normalize_slice(q),
            Joint::Free => normalize_slice(&mut q[3..7]),
            _ => {}
        }
    }
}

/// Rotation of a revolute joint: exact closed forms for the coordinate axes, Rodrigues otherwise.
#[inline]
pub fn revolute_rotation(axis: &Vec3, angle: f64) -> Mat3 {
    // about -e_k by q is about e_k by -q (the mirrored arm's axes)
    match crate::math::coordinate_axis(axis) {
        Some((0, sign)) => Planar::<0>::of_angle(angle, sign).matrix(),
        Some((1, sign)) => Planar::<1>::of_angle(angle, sign).matrix(),
        Some((_, sign)) => Planar::<2>::of_angle(angle, sign).matrix(),
        None => axis_angle(axis, angle),
    }
}

#[inline]
fn quat_rate(q: &[f64], w: &[f64], out: &mut [f64]) {
    let d = quat_mul(&[q[0], q[1], q[2], q[3]], &[0.0, w[0], w[1], w[2]]);
    for k in 0..4 {
        out[k] = 0.5 * d[k];
    }
}

#[inline]
fn normalized_quat(q: &[f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

#[inline]
fn normalize_slice(q: &mut [f64]) {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    q.iter_mut().for_each(|x| *x /= n);
}
