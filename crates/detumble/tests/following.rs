//! The full-pose-following goal (`Following::Full`): at the start it is the initial palm pose,
//! its rotation is `S(n0 -> n) R_h0`, and its angular and linear rates and accelerations match
//! finite differences along a coning face (4th-order central differences, step 1e-3 s: error
//! ~h^4 f^(5) ~ 1e-13 for rates of order 0.3 rad/s; tolerance 1e-7 relative to the rate scale).

use detumble::control::reference::{Following, WristFollowing};
use detumble::math::so3::{axis_angle, matrix_to_quat, quat_log};
use detumble::math::{Mat3, Vec3};

fn face(t: f64, w: &Vec3, n0: &Vec3, c_off: &Vec3, origin: &Vec3) -> (Vec3, Vec3, Vec3, Vec3, Vec3, Vec3) {
    // a body spinning at constant w about `origin`: n(t) = R(t) n0, c(t) = origin + R(t) c_off
    let r = axis_angle(&(w / w.norm()), w.norm() * t);
    let n = r * n0;
    let nd = w.cross(&n);
    let ndd = w.cross(&nd);
    let rc = r * c_off;
    (n, nd, ndd, origin + rc, w.cross(&rc), w.cross(&w.cross(&rc)))
}

#[test]
fn pose_goal_starts_at_the_initial_pose_and_has_exact_rates() {
    let hand0 = axis_angle(&Vec3::new(0.3, -0.5, 0.8).normalize(), 1.1);
    let n0 = Vec3::new(0.0, 1.0, 0.0);
    let follow = WristFollowing {
        mode: Following::Full,
        world_from_link4: Mat3::identity(),
        world_from_hand0: hand0,
        n0,
        q0: [0.0; 3],
        axis_signs: [1.0; 3],
    };
    let w = Vec3::new(1.0, 20.0, -1.0).map(f64::to_radians);
    let origin = Vec3::new(6.0, 0.0, 0.0);
    let c_off = Vec3::new(0.0, 0.5, 0.0);
    let p_h0 = Vec3::new(6.0, 0.85, 0.0);
    let c0 = origin + c_off;
    let goal_at = |t: f64| {
        let (n, nd, ndd, c, cd, cdd) = face(t, &w, &n0, &c_off, &origin);
        follow.pose_goal(&n, &nd, &ndd, &c, &cd, &cdd, &p_h0, &c0)
    };
    let g0 = goal_at(0.0);
    assert!((g0.rotation - hand0).amax() < 1e-14);
    assert!((g0.position - p_h0).amax() < 1e-14);
    let h = 1e-3;
    let d4 = |f: &dyn Fn(f64) -> Vec3, t: f64| {
        (f(t - 2.0 * h) - f(t - h) * 8.0 + f(t + h) * 8.0 - f(t + 2.0 * h)) / (12.0 * h)
    };
    for &t in &[0.3, 2.0, 7.5, 13.0] {
        let g = goal_at(t);
        // rotation maps n0 to n(t) (through the hand: S n0 = n)
        let (n, ..) = face(t, &w, &n0, &c_off, &origin);
        let s = g.rotation * hand0.transpose();
        assert!((s * n0 - n).amax() < 1e-12);
        // angular velocity: the log of R(t+h) R(t)^T per step
        let rot_vec = |tt: f64| {
            let q = matrix_to_quat(&(goal_at(tt).rotation * g.rotation.transpose()));
            quat_log(&q)
        };
        let omega_fd = d4(&rot_vec, t);
        assert!(
            (omega_fd - g.omega).amax() <= 1e-7 * g.omega.amax().max(1e-3),
            "t {t}: omega {:?} vs {:?}",
            g.omega,
            omega_fd
        );
        let alpha_fd = d4(&|tt| goal_at(tt).omega, t);
        assert!(
            (alpha_fd - g.alpha).amax() <= 1e-7 * g.omega.amax().max(1e-3),
            "t {t}: alpha {:?} vs {:?}",
            g.alpha,
            alpha_fd
        );
        let v_fd = d4(&|tt| goal_at(tt).position, t);
        assert!((v_fd - g.velocity).amax() <= 1e-7 * g.velocity.amax().max(1e-3), "t {t}: v");
        let a_fd = d4(&|tt| goal_at(tt).velocity, t);
        assert!((a_fd - g.acceleration).amax() <= 1e-7 * g.velocity.amax().max(1e-3), "t {t}: a");
    }
}
