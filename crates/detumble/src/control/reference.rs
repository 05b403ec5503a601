//! Reference generation with exact first and second derivatives: quintic schedules, held
//! joints, and the wrist (spherical-joint) reference that makes the effector follow the coning
//! contact face.

use super::jet::{matmul_const, minimal_rotation, Jet, JetVec3};
use crate::math::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// A rest-to-rest quintic from `x0` at `t0` to `x1` at `t1` (zero rate and acceleration at both
/// ends), constant outside `[t0, t1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quintic {
    /// Start time \[s\].
    pub t0: f64,
    /// End time \[s\] (`> t0`).
    pub t1: f64,
    /// Start value.
    pub x0: f64,
    /// End value.
    pub x1: f64,
}

impl Quintic {
    /// `(x, x_dot, x_ddot)` at time `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let span = self.t1 - self.t0;
        if t <= self.t0 {
            return (self.x0, 0.0, 0.0);
        }
        if t >= self.t1 {
            return (self.x1, 0.0, 0.0);
        }
        let s = (t - self.t0) / span;
        let dx = self.x1 - self.x0;
        let (s2, s3) = (s * s, s * s * s);
        (
            self.x0 + dx * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2),
            dx * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / span,
            dx * (60.0 * s - 180.0 * s2 + 120.0 * s3) / (span * span),
        )
    }
}

/// How the wrist follows the coning contact face.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Following {
    /// Hold the initial wrist angles (the hand does not follow the face).
    None,
    /// Rotate the hand by the minimal rotation taking the initial face normal to the current
    /// one, `R_h(t) = S(n0 -> n(t)) R_h(0)`, so the hand axis stays normal to the face.
    #[default]
    Orientation,
    /// Full pose following of the face's non-spinning frame: the orientation as
    /// [`Following::Orientation`] and the palm moving with the face centre,
    /// `p_h(t) = c(t) + S(n0 -> n(t)) (p_h(0) - c(0))`; all seven arm joints move (resolved-rate
    /// references from the robot's Jacobian, see [`PoseGoal`]). The tips still slide, so the
    /// target is still braked, but the face no longer jumps under them.
    Full,
}

/// Desired palm pose and its first two derivatives (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseGoal {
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

fn vee(m: &JetMat3Values) -> Vec3 {
    Vec3::new(0.5 * (m[2][1] - m[1][2]), 0.5 * (m[0][2] - m[2][0]), 0.5 * (m[1][0] - m[0][1]))
}

type JetMat3Values = [[f64; 3]; 3];

impl WristFollowing {
    /// The palm pose goal of [`Following::Full`], from the face normal `n` and face centre `c`
    /// with their first two derivatives (world), given the palm origin `p_h0` and face centre
    /// `c0` at the start.
    #[allow(clippy::too_many_arguments)]
    pub fn pose_goal(
        &self,
        n: &Vec3,
        n_dot: &Vec3,
        n_ddot: &Vec3,
        c: &Vec3,
        c_dot: &Vec3,
        c_ddot: &Vec3,
        p_h0: &Vec3,
        c0: &Vec3,
    ) -> PoseGoal {
        let jn: JetVec3 = std::array::from_fn(|k| Jet::new(n[k], n_dot[k], n_ddot[k]));
        let j0: JetVec3 = std::array::from_fn(|k| Jet::constant(self.n0[k]));
        let s = minimal_rotation(&j0, &jn);
        let r = matmul_const(&s, &self.world_from_hand0);
        let val = |f: fn(&Jet) -> f64, m: &[[Jet; 3]; 3]| -> JetMat3Values {
            std::array::from_fn(|i| std::array::from_fn(|j| f(&m[i][j])))
        };
        let (rv, rd, rdd) = (val(|j| j.v, &r), val(|j| j.d, &r), val(|j| j.dd, &r));
        let mul_t = |a: &JetMat3Values, b: &JetMat3Values| -> JetMat3Values {
            std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[j][k]).sum()))
        };
        // [omega x] = Rdot R^T; [alpha x] = skew part of Rddot R^T
        let omega = vee(&mul_t(&rd, &rv));
        let alpha = vee(&mul_t(&rdd, &rv));
        // palm origin: c + S (p_h0 - c0)
        let d = p_h0 - c0;
        let sd: [Jet; 3] = std::array::from_fn(|i| s[i][0] * d[0] + s[i][1] * d[1] + s[i][2] * d[2]);
        PoseGoal {
            rotation: Mat3::from_fn(|i, j| rv[i][j]),
            omega,
            alpha,
            position: c + Vec3::new(sd[0].v, sd[1].v, sd[2].v),
            velocity: c_dot + Vec3::new(sd[0].d, sd[1].d, sd[2].d),
            acceleration: c_ddot + Vec3::new(sd[0].dd, sd[1].dd, sd[2].dd),
        }
    }
}

/// Wrist-angle reference for one arm: the Cardan angles `(q5, q6, q7)` of a wrist turning
/// about `(s1 x, s2 y, s3 z)` (signs `axis_signs`), relative to link 4 (held fixed), that give the
/// hand orientation asked for by [`Following`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WristFollowing {
    /// Following mode.
    pub mode: Following,
    /// World orientation of link 4 (constant while joints 1-4 are held).
    pub world_from_link4: Mat3,
    /// World orientation of the hand at the start.
    pub world_from_hand0: Mat3,
    /// Face normal at the start, world (unit).
    pub n0: Vec3,
    /// Wrist angles at the start \[rad\].
    pub q0: [f64; 3],
    /// Sign of each wrist axis against +x, +y, +z (a mirrored arm turns about -x, +y, -z).
    pub axis_signs: [f64; 3],
}

impl WristFollowing {
    /// The wrist reference `[(q, q_dot, q_ddot); 3]` for the current face normal `n` (unit) and
    /// its first two time derivatives (world), e.g. `n_dot = omega x n`,
    /// `n_ddot = omega_dot x n + omega x n_dot` for a target spinning at `omega`.
    pub fn eval(&self, n: &Vec3, n_dot: &Vec3, n_ddot: &Vec3) -> [(f64, f64, f64); 3] {
        if self.mode == Following::None {
            return self.q0.map(|q| (q, 0.0, 0.0));
        }
        // past 90 deg of face tilt the minimal rotation degenerates (n -> -n0): hold the wrist
        if n.dot(&self.n0) < 0.0 {
            return self.q0.map(|q| (q, 0.0, 0.0));
        }
        let jn: JetVec3 = std::array::from_fn(|k| Jet::new(n[k], n_dot[k], n_ddot[k]));
        // R_rel = L4^T S H0 with S = 1 + [v x] + (v v^T - |v|^2 1) / (1 + c), v = n0 x n,
        // c = n0 . n (the minimal rotation), L4 = world_from_link4, H0 = world_from_hand0;
        // entry (i, j) with l = L4 column i, h = H0 column j is
        // l.h + v.(h x l) + ((v.l)(v.h) - |v|^2 l.h) / (1 + c): only the five entries the angles
        // need, with jets of v only where they are needed
        let m0 = &self.n0;
        let v: JetVec3 = [jn[2] * m0[1] - jn[1] * m0[2], jn[0] * m0[2] - jn[2] * m0[0], jn[1] * m0[0] - jn[0] * m0[1]];
        let dot_const = |a: &JetVec3, b: &Vec3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let k = Jet::constant(1.0) / (Jet::constant(1.0) + dot_const(&jn, m0));
        let v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let (l4, h0) = (&self.world_from_link4, &self.world_from_hand0);
        let l: [Vec3; 3] = std::array::from_fn(|i| l4.column(i).into_owned());
        let h: [Vec3; 3] = std::array::from_fn(|j| h0.column(j).into_owned());
        let vl: [Jet; 3] = std::array::from_fn(|i| dot_const(&v, &l[i]));
        let vh: [Jet; 3] = std::array::from_fn(|j| dot_const(&v, &h[j]));
        let r_rel = |i: usize, j: usize| {
            let a = l[i].dot(&h[j]);
            Jet::constant(a) + dot_const(&v, &h[j].cross(&l[i])) + k * (vl[i] * vh[j] - v2 * a)
        };
        // R = Rx(a) Ry(b) Rz(c): R02 = sin b, R12 = -sin a cos b, R22 = cos a cos b,
        // R01 = -cos b sin c, R00 = cos b cos c
        let b = r_rel(0, 2).asin();
        let a = Jet::atan2(-r_rel(1, 2), r_rel(2, 2));
        let c = Jet::atan2(-r_rel(0, 1), r_rel(0, 0));
        // keep the branch nearest the initial angles (atan2 wraps at pi)
        let unwrap = |j: Jet, q0: f64| {
            let k = ((q0 - j.v) / std::f64::consts::TAU).round();
            (j.v + k * std::f64::consts::TAU, j.d, j.dd)
        };
        // a joint turning about -x by q is Rx(-q): the joint angle is the Cardan angle times the sign
        let sg = self.axis_signs;
        let signed = |j: Jet, s: f64| Jet::new(j.v * s, j.d * s, j.dd * s);
        [
            unwrap(signed(a, sg[0]), self.q0[0]),
            unwrap(signed(b, sg[1]), self.q0[1]),
            unwrap(signed(c, sg[2]), self.q0[2]),
        ]
    }
}
