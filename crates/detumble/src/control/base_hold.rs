//! Station keeping of the servicer's base: an ideal attitude-and-position PD (reaction wheels
//! and thrusters) holding the initial base pose, or the initial offset from the target's centre
//! (relative station keeping), applied as the free joint's generalized force.

use crate::math::so3::{matrix_to_quat, quat_log, quat_to_matrix};
use crate::math::{Mat3, Vec3};

/// The base hold's gains and references.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseHold {
    /// Natural frequency of the hold [rad/s].
    pub omega_n: f64,
    /// Damping ratio of the hold [-].
    pub zeta: f64,
    /// Whether the position reference follows the target's body origin (relative station keeping).
    pub track_target: bool,
    /// Base mass \[kg\].
    pub mass: f64,
    /// Base inertia about its centre of mass, body frame [kg m^2].
    pub inertia_com: Mat3,
    /// Base position held (world, at t = 0) \[m\].
    pub position: Vec3,
    /// Base attitude held (`world_from_base` at t = 0).
    pub attitude: Mat3,
    /// Target body origin at t = 0 (world) \[m\].
    pub target_p0: Vec3,
}

impl BaseHold {
    /// Writes the hold's wrench into `tau[..6]` (body frame `[torque; force]` [N m; N], the
    /// free joint's generalized force) for the base state `q_base = [x y z qw qx qy qz]`,
    /// `v_base = [omega_body; v_body]` and the target state `qt`, `vt` (same layout).
    pub fn wrench(&self, q_base: &[f64], v_base: &[f64], qt: &[f64; 7], vt: &[f64; 6], tau: &mut [f64]) {
        let (q, v) = (q_base, v_base);
        let (m, i_c) = (self.mass, self.inertia_com);
        let r = quat_to_matrix(&q[3..7]);
        let (w2, c) = (self.omega_n * self.omega_n, 2.0 * self.zeta * self.omega_n);
        // position reference: the initial pose, or the initial offset from the target's
        // centre (relative station keeping) with the target's velocity as rate reference
        let (p_ref, v_ref) = if self.track_target {
            let rt = quat_to_matrix(&qt[3..7]);
            let p_t = Vec3::new(qt[0], qt[1], qt[2]);
            (self.position + (p_t - self.target_p0), rt * Vec3::new(vt[3], vt[4], vt[5]))
        } else {
            (self.position, Vec3::zeros())
        };
        let e_p = p_ref - Vec3::new(q[0], q[1], q[2]);
        let e_r = quat_log(&matrix_to_quat(&(self.attitude * r.transpose())));
        let w_body = Vec3::new(v[0], v[1], v[2]);
        let v_body = Vec3::new(v[3], v[4], v[5]);
        // world-frame PD, applied as a body-frame wrench (the free joint's generalized force)
        let f_world = (e_p * w2 + (v_ref - r * v_body) * c) * m;
        let n_body = i_c * (r.transpose() * e_r * w2 - w_body * c);
        let f_body = r.transpose() * f_world;
        tau[..3].copy_from_slice(n_body.as_slice());
        tau[3..6].copy_from_slice(f_body.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::so3::matrix_to_quat;

    fn hold(track_target: bool) -> BaseHold {
        BaseHold {
            omega_n: 0.5,
            zeta: 0.7,
            track_target,
            mass: 200.0,
            inertia_com: Mat3::from_diagonal(&Vec3::new(30.0, 40.0, 50.0)),
            position: Vec3::new(1.0, -2.0, 0.5),
            attitude: Mat3::identity(),
            target_p0: Vec3::new(0.0, 0.0, 3.0),
        }
    }

    fn pose(p: Vec3, r: &Mat3) -> [f64; 7] {
        let qr = matrix_to_quat(r);
        [p.x, p.y, p.z, qr[0], qr[1], qr[2], qr[3]]
    }

    #[test]
    fn at_the_reference_the_wrench_is_zero() {
        let h = hold(false);
        let mut tau = [1.0; 8];
        h.wrench(
            &pose(h.position, &Mat3::identity()),
            &[0.0; 6],
            &[0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0],
            &[0.0; 6],
            &mut tau,
        );
        assert_eq!(&tau[..6], &[0.0; 6]);
        // only the base's six entries are written
        assert_eq!(&tau[6..], &[1.0, 1.0]);
    }

    #[test]
    fn a_rotated_offset_base_is_pulled_back_in_its_body_frame() {
        let h = hold(false);
        // base rotated 90 deg about z, displaced by (0.1, 0, 0), moving at 0.2 m/s along body x
        let r = Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let q = pose(h.position + Vec3::new(0.1, 0.0, 0.0), &r);
        let v = [0.0, 0.0, 0.0, 0.2, 0.0, 0.0];
        let mut tau = [0.0; 6];
        h.wrench(&q, &v, &[0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0], &[0.0; 6], &mut tau);
        // world PD: F = m (w^2 e_p - c v_world), e_p = (-0.1, 0, 0), v_world = R (0.2, 0, 0) = (0, 0.2, 0)
        let (w2, c) = (0.25, 2.0 * 0.7 * 0.5);
        let f_world = Vec3::new(-0.1 * w2, -0.2 * c, 0.0) * 200.0;
        let f_body = r.transpose() * f_world;
        for k in 0..3 {
            assert!((tau[3 + k] - f_body[k]).abs() < 1e-12, "force {k}: {} vs {}", tau[3 + k], f_body[k]);
        }
        // attitude error: rotation back by -90 deg about z, in the body frame about z as well
        let n_z = 50.0 * (-std::f64::consts::FRAC_PI_2) * w2;
        assert!((tau[2] - n_z).abs() < 1e-9, "torque z: {} vs {n_z}", tau[2]);
        assert!(tau[0].abs() < 1e-12 && tau[1].abs() < 1e-12);
    }

    #[test]
    fn tracking_moves_the_reference_with_the_target() {
        let h = hold(true);
        // the target moved by (0, 0.3, 0) and moves at 0.1 m/s along world y (identity attitude)
        let qt = [0.0, 0.3, 3.0, 1.0, 0.0, 0.0, 0.0];
        let vt = [0.0, 0.0, 0.0, 0.0, 0.1, 0.0];
        let mut tau = [0.0; 6];
        h.wrench(
            &pose(h.position + Vec3::new(0.0, 0.3, 0.0), &Mat3::identity()),
            &[0.0, 0.0, 0.0, 0.0, 0.1, 0.0],
            &qt,
            &vt,
            &mut tau,
        );
        assert!(tau.iter().all(|x| x.abs() < 1e-12), "{tau:?}");
        // standing still while the target moves: a damping force along +y
        h.wrench(&pose(h.position + Vec3::new(0.0, 0.3, 0.0), &Mat3::identity()), &[0.0; 6], &qt, &vt, &mut tau);
        assert!((tau[4] - 200.0 * 0.7 * 0.1).abs() < 1e-12, "{tau:?}");
    }
}
