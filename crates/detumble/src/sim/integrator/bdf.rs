//! Linearly implicit BDF of order `m` = 2, 3 or 4, a W-method: each step evaluates the closed
//! loop once, at the state `y^` extrapolated through the last `m` states, and solves
//! `(I - beta h J) D = -rho + beta h f(y^)` for `y_n+1 = y^ + D`, where
//! `rho = y^ + sum_i alpha_i y_n+1-i` (the BDF formula `y_n+1 + sum_i alpha_i y_n+1-i =
//! beta h f(y_n+1)` linearized about `y^`) and `J` holds the controllers' feedback as in ROS2.
//! The order is `m` whatever `J` (the linearization error multiplies `D = O(h^m)`), one
//! evaluation per step. Configurations are differenced in the tangent space at `y_n` (the free
//! joints on SE(3), exactly). The explicit parts (target, filters, adaptive estimates) follow
//! the extrapolated BDF of the same order. ROS2 takes the first step and the step after a
//! contact event (a multistep method must not extrapolate across the kink); the order then
//! rises by one per step, as the history fills, to the method's.
//!
//! With `coarse` (`bdf_steady`) the history holds four states with their ages in steps of
//! `dt`, and a step may span `2 dt` ([`Bdf::set_span`]): the same formula on the states 2 and
//! 4 steps back. Any step takes the highest order up to the method's whose states lie at
//! multiples of its span in the history, so after coarse steps a fine one starts again with
//! ROS2, as after a restart.
//!
//! Coefficients: Hairer and Wanner, *Solving ODEs II*, §III.1 (BDF); the extrapolation is the
//! polynomial through the `m` last states.

use super::super::arm::ArmControl;
use super::super::forward::Stage;
use super::rosenbrock2::Rosenbrock2;
use super::w_stage::per_arm;
use super::{integrate_reduced, Parts};
use crate::dynamics::{reduced_inverse_dynamics_on_kinematics, reduced_mass_matrix_on_kinematics};
use crate::model::Joint;
use crate::sim::SimError;

/// The highest order.
const MAX_ORDER: usize = 4;

/// The order of a coarse step.
const COARSE_ORDER: usize = 3;

/// `alpha_i` of `y_n+1-i`, i = 1..=m, for m = 2, 3, 4 (`alpha_0` = 1).
const ALPHA: [[f64; MAX_ORDER]; 3] = [
    [-4.0 / 3.0, 1.0 / 3.0, 0.0, 0.0],
    [-18.0 / 11.0, 9.0 / 11.0, -2.0 / 11.0, 0.0],
    [-48.0 / 25.0, 36.0 / 25.0, -16.0 / 25.0, 3.0 / 25.0],
];

/// `beta` for m = 2, 3, 4.
const BETA: [f64; 3] = [2.0 / 3.0, 6.0 / 11.0, 12.0 / 25.0];

/// The extrapolation to `t_n+1` through `y_n .. y_n+1-m`: weight of `y_n-j`, j = 0..m-1.
const GAMMA: [[f64; MAX_ORDER]; 3] = [[2.0, -1.0, 0.0, 0.0], [3.0, -3.0, 1.0, 0.0], [4.0, -6.0, 4.0, -1.0]];

/// `out = w[0] y0 + sum_j w[j] past(j)`, j = 1..m-1, element by element and in that order
/// (`y0` `None`: zero).
fn combine<'a>(out: &mut [f64], w: &[f64; MAX_ORDER], m: usize, y0: Option<&[f64]>, past: impl Fn(usize) -> &'a [f64]) {
    let n = out.len();
    match y0 {
        Some(y) => out.iter_mut().zip(&y[..n]).for_each(|(o, y)| *o = w[0] * y),
        None => out.fill(0.0),
    }
    for j in 1..m {
        out.iter_mut().zip(&past(j)[..n]).for_each(|(o, y)| *o += w[j] * y);
    }
}

/// One state of the history.
struct Past {
    /// Robot reduced configuration.
    q: Vec<f64>,
    /// Robot reduced velocity.
    v: Vec<f64>,
    /// Target configuration `[x y z qw qx qy qz]` [m, -].
    qt: [f64; 7],
    /// Target velocity `[omega_body; v_body]` [rad/s, m/s].
    vt: [f64; 6],
    /// Per arm: internal states.
    x: Vec<Vec<f64>>,
}

impl Past {
    fn new(nq: usize, nv: usize, arms: &[ArmControl]) -> Self {
        Past { q: vec![0.0; nq], v: vec![0.0; nv], qt: [0.0; 7], vt: [0.0; 6], x: per_arm(arms) }
    }
}

/// ROS2 for start-up (its buffers are shared), the history and the BDF's own buffers.
pub(crate) struct Bdf {
    ros: Rosenbrock2,
    /// The method's order, 2 to 4.
    order: usize,
    /// The past states, the latest first; the first `depth` are valid.
    past: Vec<Past>,
    /// `age[i]`: steps of `dt` from `past[i]` to the state at the step's start.
    age: Vec<usize>,
    /// The number of valid past states.
    depth: usize,
    /// Whether steps of `2 dt` may be taken ([`Bdf::coarse_ready`]).
    coarse: bool,
    /// The current step's length in steps of `dt` (1, or 2 for a coarse step).
    span: usize,
    /// The current step's order (1: a ROS2 step).
    m: usize,
    /// `past[idx[j - 1]]` is the state `j * span` steps of `dt` before the step's start.
    idx: [usize; MAX_ORDER - 1],
    /// The state at the step's start, kept for the history.
    now: Past,
    /// Tangent offsets at `y_n` of the robot's past configurations, `u[j - 1]` for the state
    /// `j * span` steps of `dt` back.
    u: Vec<Vec<f64>>,
    /// The same for the target [rad, m].
    ut: [[f64; 6]; MAX_ORDER - 1],
    /// The extrapolated robot configuration as a tangent offset at `y_n`.
    u_hat: Vec<f64>,
    /// Whether the current step is a ROS2 step.
    starting: bool,
    /// Whether the current BDF step evaluated its start for the record.
    observed: bool,
    /// Clamp-event counters before that evaluation.
    clamp_counts: [u64; 2],
    /// Steps between fresh mass matrices in `W`.
    refresh: usize,
    /// Whether the grip is rough now (see [`Bdf::set_rough`]).
    rough: bool,
}

/// ROS2 steps a step is split into while the grip is rough.
const ROUGH_SUBSTEPS: usize = 2;

/// Relative change of a slope term on `W`'s diagonal that makes a new factor.
const SLOPE_TOL: f64 = 0.1;

impl Bdf {
    /// The method of `order` (2 to 4) with buffers for `nq`, `nv` reduced coordinates and the
    /// arms' internal states; a fresh mass matrix in `W` every `refresh` steps.
    ///
    /// With `coarse`, the history is kept over four steps, so that a coarse step
    /// ([`Bdf::set_span`]) can take BDF3 on every other state.
    pub(crate) fn new(order: usize, coarse: bool, nq: usize, nv: usize, arms: &[ArmControl], refresh: usize) -> Self {
        let order = order.clamp(2, MAX_ORDER);
        let kept = if coarse { (2 * (COARSE_ORDER - 1)).max(order - 1) } else { order - 1 };
        Bdf {
            ros: Rosenbrock2::new(nq, nv, arms),
            order,
            past: (0..kept).map(|_| Past::new(nq, nv, arms)).collect(),
            age: vec![0; kept],
            depth: 0,
            coarse,
            span: 1,
            m: 1,
            idx: [0; MAX_ORDER - 1],
            now: Past::new(nq, nv, arms),
            u: (1..MAX_ORDER).map(|_| vec![0.0; nv]).collect(),
            ut: [[0.0; 6]; MAX_ORDER - 1],
            u_hat: vec![0.0; nv],
            starting: true,
            observed: false,
            clamp_counts: [0; 2],
            refresh: refresh.max(1),
            rough: false,
        }
    }

    /// While `rough` (a non-tip shape touching, the supervisor releasing), each step is taken
    /// as [`ROUGH_SUBSTEPS`] ROS2 steps: in those impacts runs diverged at 5 ms that 1 ms holds
    /// (`docs/control.md` §7). The history stays on the step's grid.
    pub(crate) fn set_rough(&mut self, rough: bool) {
        self.rough = rough;
    }

    /// Forgets the history, and the rough grip until the next [`Bdf::set_rough`] (as in a
    /// new simulation, so that a restored state runs on alike in both).
    pub(crate) fn restart(&mut self) {
        self.depth = 0;
        self.rough = false;
    }

    /// The highest order up to `target` whose states `span`, `2 span`, ... steps back are all
    /// in the history (1: none), their places in `idx`.
    fn order_for(&mut self, span: usize, target: usize) -> usize {
        let mut m = 1;
        while m < target {
            match self.age[..self.depth].iter().position(|&a| a == m * span) {
                Some(i) => self.idx[m - 1] = i,
                None => break,
            }
            m += 1;
        }
        m
    }

    /// Whether the next step may be a coarse one: coarse steps allowed, the grip not rough,
    /// and the states 2 and 4 steps back in the history (BDF3 at `2 dt`).
    pub(crate) fn coarse_ready(&mut self) -> bool {
        self.coarse && !self.rough && self.order_for(2, COARSE_ORDER) == COARSE_ORDER
    }

    /// Whether coarse steps are allowed at all.
    pub(crate) fn coarse_capable(&self) -> bool {
        self.coarse
    }

    /// The next step's length in steps of `dt`: 2 only after [`Bdf::coarse_ready`] said so.
    pub(crate) fn set_span(&mut self, span: usize) {
        self.span = span;
    }

    /// A ROS2 step's first stage (at a start, and for the first of a rough step's ROS2
    /// steps), or, for a recorded BDF step, the closed loop at the state itself for the record
    /// (changing no state: the clamp counters are restored in `finish`).
    pub(crate) fn begin(&mut self, p: &mut Parts, recording: bool) -> Result<(), SimError> {
        let target = if self.span == 2 { COARSE_ORDER } else { self.order };
        self.m = self.order_for(self.span, target);
        self.starting = self.m < 2;
        self.observed = false;
        if self.starting || self.rough {
            return self.ros.begin(p);
        }
        if recording {
            self.clamp_counts = std::array::from_fn(|a| p.fwd.ctl.arms[a].controller.clamp_events());
            let t = p.plant.t;
            let x = p.plant.stage();
            p.fwd.closed_loop(&x, &p.plant.memory, p.step, t)?;
            self.observed = true;
        }
        Ok(())
    }

    /// The rest of the ROS2 or BDF step; then the history, and its restart on a contact event.
    pub(crate) fn finish(&mut self, p: &mut Parts, h: f64) -> Result<(), SimError> {
        {
            let (s, now) = (&*p.plant, &mut self.now);
            now.q.copy_from_slice(&s.q);
            now.v.copy_from_slice(&s.v);
            now.qt = s.qt;
            now.vt = s.vt;
            for (a, arm) in p.fwd.ctl.arms.iter().enumerate() {
                arm.internal_state(&mut now.x[a]);
            }
        }
        if self.rough {
            // the step as ROS2 steps of h / ROUGH_SUBSTEPS; `begin` made the first one's
            // first stage
            let (t0, hs) = (p.plant.t, h / ROUGH_SUBSTEPS as f64);
            for i in 0..ROUGH_SUBSTEPS {
                if i > 0 {
                    self.ros.begin(p)?;
                }
                self.ros.finish(p, hs)?;
                p.plant.t = t0 + (i + 1) as f64 * hs;
            }
            p.plant.t = t0;
        } else if self.starting {
            self.ros.finish(p, h)?;
        } else {
            if self.observed {
                for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
                    arm.controller.set_clamp_events(self.clamp_counts[a]);
                }
            }
            self.step(p, h)?;
        }
        // the state at the step's start becomes the latest past one
        if !self.past.is_empty() {
            self.past.rotate_right(1);
            std::mem::swap(&mut self.past[0], &mut self.now);
            self.age.rotate_right(1);
            self.age[0] = 0;
            self.age.iter_mut().for_each(|a| *a += self.span);
        }
        self.depth = (self.depth + 1).min(self.past.len());
        let mask = p.step.records.iter().enumerate().fold(0u64, |m, (k, r)| m | (u64::from(r.in_contact) << k));
        if mask != p.plant.contact_mask {
            self.depth = 0;
            p.plant.contact_mask = mask;
        }
        Ok(())
    }

    /// One BDF step of length `h` [s] at the order the history allows.
    fn step(&mut self, p: &mut Parts, h: f64) -> Result<(), SimError> {
        let (m, idx) = (self.m, self.idx);
        let (alpha, gamma) = (&ALPHA[m - 2], &GAMMA[m - 2]);
        let t = p.plant.t;
        let c = BETA[m - 2] * h;
        let nv = p.plant.v.len();
        let nq = p.plant.q.len();
        let r = &mut self.ros;
        let setup = p.fwd.setup;
        let model = &setup.robot.model;
        let tree = model.reduction().dof_tree();
        let now = &self.now;
        // ---- the past states as tangent offsets at y_n (u_0 = 0)
        for j in 1..m {
            let (pq, u) = (&self.past[idx[j - 1]].q, &mut self.u[j - 1]);
            Joint::Free.difference(&now.q[..7], &pq[..7], &mut u[..6]);
            for k in 7..nq {
                u[k - 1] = pq[k] - now.q[k];
            }
            Joint::Free.difference(&now.qt, &self.past[idx[j - 1]].qt, &mut self.ut[j - 1]);
        }
        // ---- the extrapolated state y^ at t + h
        let past = &self.past;
        combine(&mut self.u_hat, gamma, m, None, |j| &self.u[j - 1]);
        combine(&mut r.xv, gamma, m, Some(&now.v), |j| &past[idx[j - 1]].v);
        integrate_reduced(&now.q, &self.u_hat, &mut r.xq);
        let mut ut_hat = [0.0; 6];
        for k in 0..6 {
            let mut vh = gamma[0] * now.vt[k];
            for j in 1..m {
                ut_hat[k] += gamma[j] * self.ut[j - 1][k];
                vh += gamma[j] * self.past[idx[j - 1]].vt[k];
            }
            r.xvt[k] = vh;
        }
        Joint::Free.integrate(&now.qt, &ut_hat, &mut r.xqt);
        for (a, arm) in p.fwd.ctl.arms.iter_mut().enumerate() {
            let xe = &mut r.w.scratch[a];
            combine(xe, gamma, m, Some(&now.x[a]), |j| &past[idx[j - 1]].x[a]);
            arm.set_internal_state(xe);
        }
        let stage = Stage { q: &r.xq, v: &r.xv, qt: &r.xqt, vt: &r.xvt };
        let f_target = p.fwd.closed_loop(&stage, &p.plant.memory, p.stage, t + h)?;
        // the step's contact records (for the contact memory and event detection) are those of y^
        p.step.records.copy_from_slice(&p.stage.records);
        p.step.wrench = f_target;
        // slopes and the rates at y^ (x_start: the extrapolated internal states)
        r.w.gather_slopes(&p.fwd.ctl.arms, &setup.robot.arms);
        // rho = sum_j (gamma_j + alpha_j+1) y_n-j, per part
        let w: [f64; MAX_ORDER] = std::array::from_fn(|j| gamma[j] + alpha[j]);
        {
            let wk = &mut *p.fwd.work;
            // the right-hand side with one RNEA and no mass matrix:
            // c (tau - M_r w - h_r) = c (tau - h_r) - M_r rho_v, w = rho_v / c
            combine(&mut r.scratch_nv, &w, m, Some(&now.v), |j| &past[idx[j - 1]].v);
            r.scratch_nv.iter_mut().for_each(|x| *x /= c);
            reduced_inverse_dynamics_on_kinematics(
                model,
                &mut wk.rdata,
                &r.xq,
                &r.xv,
                &r.scratch_nv,
                Some(&wk.f_robot),
                &mut r.kv[0],
            );
            // W: a fresh mass matrix every `refresh` steps, refactored in between only when
            // the controllers' slopes or the coefficient moved (a W-method keeps its order with
            // any bounded approximation of W, `docs/control.md` §7)
            if r.w.m_age >= self.refresh {
                reduced_mass_matrix_on_kinematics(model, &mut wk.rdata, &r.xq);
                r.w.factor_w(&wk.rdata.mass_matrix_r, c, t + h, tree)?;
            } else if !r.w.fits(c, SLOPE_TOL) {
                r.w.refactor(c, t + h, tree)?;
            }
            r.w.m_age += 1;
            // D = y_n+1 - y^: r_q = -rho_q + c v^ in kv[1], M r_v = -M rho_v + c (tau - h) in
            // kv[0], r_z = -rho_z + c z_dot^
            combine(&mut r.kv[1], &w, m, None, |j| &self.u[j - 1]);
            for d in 0..nv {
                r.kv[1][d] = -r.kv[1][d] + c * r.xv[d];
                r.kv[0][d] = c * (wk.tau[d] - r.kv[0][d]);
                r.w.z_rhs[d] = r.w.z_index[d].map_or(0.0, |(a, k)| {
                    let mut rho = w[0] * now.x[a][k];
                    for j in 1..m {
                        rho += w[j] * past[idx[j - 1]].x[a][k];
                    }
                    -rho + c * r.w.rate1[a][k]
                });
            }
        }
        {
            let [k0, k1, ..] = &mut r.kv;
            r.w.solve_w(c, k0, k1, tree);
        }
        // ---- the new state: y^ + D for the robot, the explicit BDF for the rest,
        // y_n+1 = -sum_j alpha_j+1 y_n-j + c f(y^)
        let s = &mut *p.plant;
        for d in 0..nv {
            s.v[d] = r.xv[d] + r.kv[0][d];
            self.u_hat[d] += r.kv[1][d];
        }
        integrate_reduced(&now.q, &self.u_hat, &mut s.q);
        let at = p.fwd.target_acceleration(&r.xqt, &r.xvt, &f_target);
        let s = &mut *p.plant;
        let mut ut_new = [0.0; 6];
        for k in 0..6 {
            let mut vt = -alpha[0] * now.vt[k] + c * at[k];
            let mut ut = c * r.xvt[k];
            for j in 1..m {
                vt -= alpha[j] * self.past[idx[j - 1]].vt[k];
                ut -= alpha[j] * self.ut[j - 1][k];
            }
            s.vt[k] = vt;
            ut_new[k] = ut;
        }
        Joint::Free.integrate(&now.qt, &ut_new, &mut s.qt);
        // internal states: explicit BDF, except the integral states z in the implicit part,
        // z_n+1 = z^ + D_z
        for (a, x) in r.w.scratch.iter_mut().enumerate() {
            let (rate1, n) = (&r.w.rate1[a], x.len());
            for (k, xk) in x.iter_mut().enumerate() {
                *xk = -alpha[0] * now.x[a][k] + c * rate1[k];
            }
            for j in 1..m {
                x.iter_mut().zip(&past[idx[j - 1]].x[a][..n]).for_each(|(xk, y)| *xk -= alpha[j] * y);
            }
        }
        for d in 0..nv {
            if let Some((a, k)) = r.w.z_index[d] {
                r.w.scratch[a][k] = r.w.x_start[a][k] + r.w.z_rhs[d];
            }
        }
        for (arm, x) in p.fwd.ctl.arms.iter_mut().zip(&r.w.scratch) {
            arm.set_internal_state(x);
        }
        Ok(())
    }
}
