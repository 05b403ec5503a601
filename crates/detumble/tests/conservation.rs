//! Conservation laws of the free-floating tree under a classical RK4 integrator written here.
//!
//! With zero gravity and no external forces, joint torques are internal: the spatial
//! momentum of the whole tree (linear momentum `P` and angular momentum about the world
//! origin `L_o`, from [`momentum`]) is exactly constant along the true motion, and so the
//! centre of mass moves on the straight line `c(t) = c(0) + P t / m`. With zero torques the
//! kinetic energy is constant too. The dynamics come from [`aba`] and the configuration rate
//! from [`configuration_rate`], so these laws test ABA (bias forces, articulated inertias,
//! free-joint handling), the quaternion kinematics and the momentum/centre-of-mass routines
//! all together: a wrong Coriolis term, a wrong base-velocity convention or a wrong
//! quaternion rate shows up as a secular drift orders of magnitude above the bounds below.
//!
//! Integrator: state `(q, v)`, `q` as a plain vector in `R^nq`, classical RK4 at `dt = 1 ms`
//! for 100 s (1e5 steps), quaternions renormalized with [`normalize`] after each step.
//!
//! Tolerances (all relative to the initial value's norm):
//! * momentum (`P`, `L_o`): 1e-9. RK4 does not conserve a nonlinear invariant such as
//!   `A(q) v` exactly; its error per step is `O((omega dt)^5)` with `omega` the fastest rate
//!   of the motion (here ~1 rad/s), ~1e-15 per step, 1e-10 over 1e5 steps in the worst
//!   (coherent) case; round-off adds ~1e-16 per step, 1e-11 as a random walk. A real error in
//!   the dynamics (e.g. a missing `v x* I v` term, which acts like a spurious external
//!   wrench of order `|I| omega^2`) gives a relative drift of order 1 within seconds.
//! * kinetic energy (zero torques): 1e-8. Same argument; energy is quadratic in `v`, so its
//!   truncation error is about twice the momentum's, and the bound leaves another 5x.
//! * centre of mass: `|c(t) - c(0) - P(0) t / m| <= 1e-9 (|P(0)| / m) T + 1e-12 m`, the
//!   distance a momentum error of 1e-9 relative would accumulate over the run `T`
//!   (plus a round-off floor on positions of order 10 m).
//!
//! Measured worst values (run with `--nocapture` to print them): relative drift of `P` and
//! `L_o` 8e-14 to 7e-13, of the kinetic energy 4e-14 to 1e-13, centre of mass within 6e-13 m
//! of its line over 2 to 10 m of travel, in all four runs.

mod common;

use common::dual_arm;
use detumble::configuration::{configuration_rate, normalize};
use detumble::dynamics::{aba, center_of_mass, crba, forward_kinematics, kinetic_energy, momentum, Data};
use detumble::math::{Force, Vec3};
use detumble::model::random::{random_configuration, random_tree, Rng, TreeOptions};
use detumble::model::Joint;
use detumble::Model;

const DT: f64 = 1e-3;
const STEPS: usize = 100_000;
/// Observe every this many steps (1000 samples over the run).
const OBSERVE: usize = 100;

const MOMENTUM_TOL: f64 = 1e-9;
const ENERGY_TOL: f64 = 1e-8;
const COM_REL_TOL: f64 = 1e-9;
const COM_ABS_TOL: f64 = 1e-12;

/// Internal actuation on every non-base DOF: `tau_k = amp_k cos(w_k t + phi_k)`, plus on
/// the servoed joints a PD hold `- kp_k (q_k - q0_k) - kd_k v_k`; zero on the free base's six.
struct Torques {
    amp: Vec<f64>,
    w: Vec<f64>,
    phi: Vec<f64>,
    /// (q index, v index, q0, kp, kd) of each servoed 1-DOF joint
    servo: Vec<(usize, usize, f64, f64, f64)>,
}

impl Torques {
    fn zero(nv: usize) -> Self {
        Torques { amp: vec![0.0; nv], w: vec![0.0; nv], phi: vec![0.0; nv], servo: Vec::new() }
    }

    /// Amplitudes scaled by the effective inertia `1 / (M^-1)_kk` at `q0` (the inertia a
    /// joint's torque sees with all other joints free), so that every joint sees an
    /// acceleration of about `accel` [rad/s^2 or m/s^2]; frequencies in [0.5, 2] rad/s.
    /// Joints whose name contains `servoed` also get a PD hold at their initial coordinate,
    /// natural frequency 1 rad/s and damping ratio 0.7 on the locked inertia `M_kk`.
    fn new(model: &Model, q0: &[f64], accel: f64, servoed: &[&str], rng: &mut Rng) -> Self {
        let nv = model.nv();
        let mut data = Data::new(model);
        let m = crba(model, &mut data, q0).clone();
        let minv = m.clone().try_inverse().expect("M is invertible");
        let mut t = Torques::zero(nv);
        for (i, b) in model.bodies().iter().enumerate() {
            if matches!(b.joint, Joint::Free) {
                continue;
            }
            for k in model.v_range(i) {
                t.amp[k] = accel / minv[(k, k)] * rng.range(0.5, 1.0);
                t.w[k] = rng.range(0.5, 2.0);
                t.phi[k] = rng.range(0.0, std::f64::consts::TAU);
            }
            if servoed.iter().any(|s| b.joint_name.contains(s)) {
                assert_eq!(b.joint.nv(), 1, "servo on 1-DOF joints only");
                let (qi, vi) = (model.q_index(i), model.v_index(i));
                let (wn, zeta) = (1.0, 0.7);
                t.servo.push((qi, vi, q0[qi], m[(vi, vi)] * wn * wn, 2.0 * zeta * wn * m[(vi, vi)]));
            }
        }
        t
    }

    fn eval(&self, time: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        for k in 0..out.len() {
            out[k] = self.amp[k] * (self.w[k] * time + self.phi[k]).cos();
        }
        for &(qi, vi, q0, kp, kd) in &self.servo {
            out[vi] -= kp * (q[qi] - q0) + kd * v[vi];
        }
    }
}

/// Classical RK4 on `(q, v)` with `qdot = configuration_rate(q, v)`, `vdot = aba(q, v, tau(t))`.
struct Rk4<'m> {
    model: &'m Model,
    data: Data,
    tau: Vec<f64>,
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    qs: Vec<f64>,
    vs: Vec<f64>,
}

impl<'m> Rk4<'m> {
    fn new(model: &'m Model) -> Self {
        let (nq, nv) = (model.nq(), model.nv());
        let zq = || vec![0.0; nq];
        let zv = || vec![0.0; nv];
        Rk4 {
            model,
            data: Data::new(model),
            tau: zv(),
            kq: [zq(), zq(), zq(), zq()],
            kv: [zv(), zv(), zv(), zv()],
            qs: zq(),
            vs: zv(),
        }
    }

    /// Derivative at stage `s` from `(self.qs, self.vs)` at time `t`.
    fn stage(&mut self, s: usize, t: f64, torques: &Torques) {
        configuration_rate(self.model, &self.qs, &self.vs, &mut self.kq[s]);
        torques.eval(t, &self.qs, &self.vs, &mut self.tau);
        let a = aba(self.model, &mut self.data, &self.qs, &self.vs, &self.tau, None);
        self.kv[s].copy_from_slice(a.as_slice());
    }

    fn step(&mut self, t: f64, q: &mut [f64], v: &mut [f64], torques: &Torques) {
        let h = DT;
        self.qs.copy_from_slice(q);
        self.vs.copy_from_slice(v);
        self.stage(0, t, torques);
        for (s, c) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
            for k in 0..q.len() {
                self.qs[k] = q[k] + c * h * self.kq[s - 1][k];
            }
            for k in 0..v.len() {
                self.vs[k] = v[k] + c * h * self.kv[s - 1][k];
            }
            self.stage(s, t + c * h, torques);
        }
        for k in 0..q.len() {
            q[k] += h / 6.0 * (self.kq[0][k] + 2.0 * self.kq[1][k] + 2.0 * self.kq[2][k] + self.kq[3][k]);
        }
        for k in 0..v.len() {
            v[k] += h / 6.0 * (self.kv[0][k] + 2.0 * self.kv[1][k] + 2.0 * self.kv[2][k] + self.kv[3][k]);
        }
        normalize(self.model, q);
    }
}

#[derive(Debug, Default)]
struct Drift {
    /// max |P(t) - P(0)| / |P(0)|
    lin: f64,
    /// max |L_o(t) - L_o(0)| / |L_o(0)|
    ang: f64,
    /// max |T(t) - T(0)| / T(0)
    energy: f64,
    /// max |c(t) - c(0) - P(0) t / m| [m]
    com: f64,
    /// |P(0)| / m * T: distance the centre of mass travels [m]
    com_travel: f64,
    /// largest |v_k| seen (max joint rate) and its DOF
    vmax: (f64, usize),
    p0: Force,
    t0: f64,
}

fn observe(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> (Force, f64, Vec3) {
    forward_kinematics(model, data, q, Some(v), None);
    (momentum(model, data), kinetic_energy(model, data), center_of_mass(model, data))
}

fn simulate(model: &Model, q0: &[f64], v0: &[f64], torques: &Torques) -> Drift {
    let mut data = Data::new(model);
    let (p0, e0, c0) = observe(model, &mut data, q0, v0);
    let mass = model.total_mass();
    let mut d = Drift { p0, t0: e0, com_travel: p0.lin.norm() / mass * DT * STEPS as f64, ..Default::default() };
    let (mut q, mut v) = (q0.to_vec(), v0.to_vec());
    let mut rk = Rk4::new(model);
    for n in 0..STEPS {
        rk.step(n as f64 * DT, &mut q, &mut v, torques);
        if (n + 1) % OBSERVE == 0 {
            let t = (n + 1) as f64 * DT;
            let (p, e, c) = observe(model, &mut data, &q, &v);
            assert!(p.amax().is_finite() && e.is_finite(), "{}: state blew up at t = {t}", model.name());
            d.lin = d.lin.max((p.lin - p0.lin).norm() / p0.lin.norm());
            d.ang = d.ang.max((p.ang - p0.ang).norm() / p0.ang.norm());
            d.energy = d.energy.max((e - e0).abs() / e0);
            d.com = d.com.max((c - c0 - p0.lin * (t / mass)).norm());
            for (k, x) in v.iter().enumerate() {
                if x.abs() > d.vmax.0 {
                    d.vmax = (x.abs(), k);
                }
            }
        }
    }
    d
}

/// Initial state: random configuration (base near the origin, sliders short), base twist
/// components up to 0.1 rad/s and 0.06 m/s, revolute and spherical joint rates up to
/// 0.06 rad/s, prismatic joints at rest (so sliders do not run away over 100 s), all times
/// `speed`. Joints whose name contains `centred` start at 0 and at rest.
///
/// Why the dual arm needs care: its wrist is three revolute joints (axes x, y, z) on 10 g
/// links 2 cm apart, i.e. an Euler-angle chart of the hand's orientation, singular at
/// `w2 = +-pi/2`. In free motion the 8 kg hand swings like a free body on that near-ball
/// joint; whenever it passes near the gimbal lock the wrist rates reach 10-60 rad/s and RK4
/// at 1 ms is no longer accurate to 1e-9 (measured with random wrist angles and 10x these
/// rates: drift of `L_o` 1.3e-5, 1.3e-6, 7.6e-8 at dt = 1, 0.5, 0.25 ms, i.e. converging as
/// `dt^4`: step-size error, not a dynamics error). So the dual arm's wrists start centred,
/// its torque-free run is slower (`SPEED`), and under torques its wrists and sliders are
/// servoed (see `Torques::new`). The largest joint rate seen is printed.
fn initial_state(model: &Model, seed: u64, centred: Option<&str>, speed: f64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let mut q = random_configuration(model, &mut rng);
    let mut v = vec![0.0; model.nv()];
    for (i, b) in model.bodies().iter().enumerate() {
        let (qr, vr) = (model.q_range(i), model.v_range(i));
        match b.joint {
            Joint::Free => {
                for k in 0..3 {
                    q[qr.start + k] *= 0.3;
                    v[vr.start + k] = 0.1 * rng.range(-1.0, 1.0);
                    v[vr.start + 3 + k] = 0.06 * rng.range(-1.0, 1.0);
                }
            }
            Joint::Revolute { .. } | Joint::Spherical => {
                vr.clone().for_each(|k| v[k] = rng.range(-0.06, 0.06));
            }
            Joint::Prismatic { .. } => {
                // short slides: keep the tree compact
                q[qr.start] *= 0.1;
            }
            Joint::Fixed => {}
        }
        if centred.is_some_and(|s| b.joint_name.contains(s)) {
            assert_eq!(b.joint.nv(), 1);
            q[qr.start] = 0.0;
            v[vr.start] = 0.0;
        }
    }
    v.iter_mut().for_each(|x| *x *= speed);
    (q, v)
}

fn free_random_tree() -> Model {
    let m = random_tree(23, TreeOptions { bodies: 10, free_base: true, ..Default::default() });
    let kinds: Vec<&str> = m.bodies().iter().map(|b| b.joint.type_name()).collect();
    assert!(kinds.contains(&"spherical") && kinds.contains(&"revolute"), "tree mixes joint types: {kinds:?}");
    m
}

fn report(name: &str, d: &Drift) {
    println!(
        "{name}: |P0| = {:.3e}, |Lo0| = {:.3e}, T0 = {:.3e}; drift P {:.2e}, Lo {:.2e}, T {:.2e}, \
         com {:.2e} m over {:.2e} m; max joint rate {:.2e} (dof {})",
        d.p0.lin.norm(),
        d.p0.ang.norm(),
        d.t0,
        d.lin,
        d.ang,
        d.energy,
        d.com,
        d.com_travel,
        d.vmax.0,
        d.vmax.1
    );
}

fn check_momentum(name: &str, d: &Drift) {
    assert!(d.p0.lin.norm() > 1e-2 && d.p0.ang.norm() > 1e-2, "{name}: initial momentum is not negligible");
    assert!(d.lin <= MOMENTUM_TOL, "{name}: linear momentum drifted by {:e} relative", d.lin);
    assert!(d.ang <= MOMENTUM_TOL, "{name}: angular momentum drifted by {:e} relative", d.ang);
    let com_tol = COM_REL_TOL * d.com_travel + COM_ABS_TOL;
    assert!(d.com <= com_tol, "{name}: centre of mass left its straight line by {:e} m (bound {com_tol:e})", d.com);
}

#[test]
fn random_tree_momentum_conserved_under_internal_torques() {
    let model = free_random_tree();
    let (q0, v0) = initial_state(&model, 5, None, 1.0);
    let torques = Torques::new(&model, &q0, 0.05, &[], &mut Rng::new(6));
    let d = simulate(&model, &q0, &v0, &torques);
    report("random tree, torques", &d);
    check_momentum("random tree, torques", &d);
    // the torques do work: the energy must change (otherwise this case tests nothing extra)
    assert!(d.energy > 1e-3, "torques changed the kinetic energy (relative {:e})", d.energy);
}

#[test]
fn dual_arm_momentum_conserved_under_internal_torques() {
    let model = dual_arm();
    let (q0, v0) = initial_state(&model, 11, Some("_w"), 1.0);
    // the wrists and the (unbounded) sliders are servoed (PD, also internal torques) so that
    // the shaken arms neither throw the hands into the wrist's gimbal lock nor random-walk the
    // sliders out by tens of metres (see `initial_state`)
    let torques = Torques::new(&model, &q0, 0.05, &["_w", "_slide"], &mut Rng::new(12));
    assert_eq!(torques.servo.len(), 8);
    let d = simulate(&model, &q0, &v0, &torques);
    report("dual arm, torques", &d);
    check_momentum("dual arm, torques", &d);
    assert!(d.energy > 1e-3, "torques changed the kinetic energy (relative {:e})", d.energy);
}

#[test]
fn random_tree_energy_conserved_without_torques() {
    let model = free_random_tree();
    let (q0, v0) = initial_state(&model, 21, None, 1.0);
    let d = simulate(&model, &q0, &v0, &Torques::zero(model.nv()));
    report("random tree, free", &d);
    check_momentum("random tree, free", &d);
    assert!(d.energy <= ENERGY_TOL, "kinetic energy drifted by {:e} relative", d.energy);
}

/// Speed factor of the torque-free dual-arm run (see `initial_state`): measured, wrist rates
/// stay below 1 rad/s for factors 0.25 to 0.5 and several seeds; at 1.0 the hand reaches the
/// gimbal lock (47 rad/s).
const SPEED: f64 = 0.3;

#[test]
fn dual_arm_energy_conserved_without_torques() {
    let model = dual_arm();
    let (q0, v0) = initial_state(&model, 31, Some("_w"), SPEED);
    let d = simulate(&model, &q0, &v0, &Torques::zero(model.nv()));
    report("dual arm, free", &d);
    check_momentum("dual arm, free", &d);
    assert!(d.energy <= ENERGY_TOL, "kinetic energy drifted by {:e} relative", d.energy);
}
