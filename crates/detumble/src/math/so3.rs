//! Rotations: axis-angle, quaternions and the SO(3)/SE(3) exponential and logarithm maps.
//!
//! Quaternions are stored `[w, x, y, z]` (scalar first), Hamilton convention, and represent
//! the rotation `parent_from_child`.

use super::{skew, Mat3, Vec3};

/// Rotation matrix of angle `angle` \[rad\] about the unit axis `axis` (Rodrigues).
#[inline]
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = super::sincos::sin_cos(angle);
    axis_angle_sc(axis, s, c)
}

/// [`axis_angle`] from the sine `s` and cosine `c` of the angle.
#[inline]
pub fn axis_angle_sc(axis: &Vec3, s: f64, c: f64) -> Mat3 {
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Mat3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Rotation matrix of the quaternion `[w, x, y, z]`, which need not be normalized exactly
/// (it is normalized here).
#[inline]
pub fn quat_to_matrix(q: &[f64]) -> Mat3 {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    Mat3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Quaternion `[w, x, y, z]` (with `w >= 0`) of a rotation matrix.
pub fn matrix_to_quat(r: &Mat3) -> [f64; 4] {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
    let mut out = [q.w, q.i, q.j, q.k];
    if out[0] < 0.0 {
        out.iter_mut().for_each(|x| *x = -*x);
    }
    out
}

/// Hamilton product `a * b` of quaternions `[w, x, y, z]`.
#[inline]
pub fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Quaternion of the rotation vector `w` \[rad\] (SO(3) exponential).
#[inline]
pub fn quat_exp(w: &Vec3) -> [f64; 4] {
    let th = w.norm();
    let half = 0.5 * th;
    // sin(th/2)/th, with its Taylor series near zero
    let k = if th < 1e-6 { 0.5 - th * th / 48.0 } else { half.sin() / th };
    [half.cos(), k * w.x, k * w.y, k * w.z]
}

/// Rotation vector \[rad\] of the unit quaternion `q` (SO(3) logarithm, angle in [0, pi]).
#[inline]
pub fn quat_log(q: &[f64; 4]) -> Vec3 {
    let (mut w, mut v) = (q[0], Vec3::new(q[1], q[2], q[3]));
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    let th = 2.0 * s.atan2(w);
    // th / sin(th/2), with its Taylor series near zero
    let k = if s < 1e-8 { 2.0 / w } else { th / s };
    v * k
}

/// The left Jacobian-like matrix `V(w)` of SE(3): `exp([w, u]) = (exp(w), V(w) u)`.
pub fn se3_v(w: &Vec3) -> Mat3 {
    let th2 = w.norm_squared();
    let wx = skew(w);
    let (a, b) = if th2 < 1e-10 {
        (0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0)
    } else {
        let th = th2.sqrt();
        ((1.0 - th.cos()) / th2, (th - th.sin()) / (th2 * th))
    };
    Mat3::identity() + wx * a + wx * wx * b
}

/// Inverse of [`se3_v`].
pub fn se3_v_inv(w: &Vec3) -> Mat3 {
    let th2 = w.norm_squared();
    let wx = skew(w);
    let c = if th2 < 1e-10 {
        1.0 / 12.0 + th2 / 720.0
    } else {
        let th = th2.sqrt();
        (1.0 - 0.5 * th * th.sin() / (1.0 - th.cos())) / th2
    };
    Mat3::identity() - wx * 0.5 + wx * wx * c
}
