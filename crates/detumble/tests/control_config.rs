//! Controllers as plug-ins: the `[control.law]` configuration, the factory
//! `detumble::control::build`, the old flat spelling of `[control]`, and the computed-torque
//! controller against independent checks:
//!
//! 1. the factory builds each kind with its name, size, internal state and dynamics request,
//!    and refuses bad input naming the field;
//! 2. the old spelling (`control.kind`, `control.smc_arm`, ...) in files and `--set` reads to
//!    the same scenario as the new one; what cannot be carried over is refused with the new
//!    spelling named, at its line;
//! 3. computed torque on a known 3-DOF model with configuration-dependent, coupled inertia and
//!    velocity-product bias (`M(x) x_ddot + h(x, v) = Q`): the closed-loop error follows the
//!    analytic solution of `e_ddot + K_d e_dot + K_p e = 0` (under-, critically and
//!    over-damped DOFs), and its slopes match central differences;
//! 4. computed torque in the full simulation (`sim2_ppasmc`, 60 s): no divergence, the
//!    target is braked.

use detumble::control::{
    build, ArmDynamics, ComputedTorque, ControlLaw, ControllerKind, CtGains, JointController, SmcConfig,
};
use detumble::sim::builtin::find;
use detumble::sim::output::parse_scenario;
use detumble::sim::record::Recorder;
use detumble::sim::{Scenario, Simulation, StopReason};
use detumble::Error;

fn builtin(name: &str, sets: &[&str]) -> detumble::Result<Scenario> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    parse_scenario(find(name).unwrap().toml, name, &sets)
}

fn message(r: detumble::Result<Scenario>) -> String {
    r.expect_err("must be refused").to_string()
}

// ---------------------------------------------------------------------------------------------
// 1. the factory

#[test]
fn the_factory_builds_each_kind() {
    let beta = [2.0, 3.0, 1.5, 1.0, 0.5, 0.2, 0.1, 0.3];
    for (kind, internal, dynamics) in [
        (ControllerKind::Smc, 0, false),
        (ControllerKind::Ppasmc, 16, false),
        (ControllerKind::ComputedTorque, 0, true),
    ] {
        let law = ControlLaw::default_for(kind);
        assert_eq!(law.kind(), kind);
        let c = build(&law, &beta, "control (arm 1)").unwrap();
        assert_eq!(c.name(), kind.as_str());
        assert_eq!(c.dofs(), 8);
        assert_eq!(c.internal_len(), internal, "{kind:?}");
        assert_eq!(c.needs_dynamics(), dynamics, "{kind:?}");
        assert_eq!(c.sliding().len(), 8);
    }
    // the sizes follow the estimates, not a fixed arm
    let c = build(&ControlLaw::default_for(ControllerKind::Ppasmc), &[1.0; 20], "x").unwrap();
    assert_eq!((c.dofs(), c.internal_len()), (20, 40));
    match build(&ControlLaw::default(), &[], "x") {
        Err(Error::DimensionMismatch { quantity, .. }) => assert_eq!(quantity, "x.beta"),
        other => panic!("{:?}", other.map(|c| c.name())),
    }
    let mut bad = SmcConfig::default();
    bad.claw.k = -1.0;
    let e = build(&ControlLaw::Smc(bad), &beta, "control (arm 2)").err().unwrap().to_string();
    assert!(e.contains("control (arm 2)[7].k"), "{e}");
    let e = build(&ControlLaw::default_for(ControllerKind::ComputedTorque), &[1.0, -1.0], "c").err().unwrap();
    assert!(e.to_string().contains("c.beta[1]"), "{e}");
}

#[test]
fn the_factory_reproduces_the_built_in_smc_law() {
    // SMC from the factory is the law of SmcGains per DOF, arm gains then claw gains
    let mut cfg = SmcConfig::default();
    cfg.claw.lambda = 5.0;
    let beta = [2.0, 3.0, 0.7];
    let mut c = build(&ControlLaw::Smc(cfg), &beta, "x").unwrap();
    let (e, ed, xr) = ([0.01, -0.02, 0.003], [0.1, 0.2, -0.3], [1.0, -2.0, 0.5]);
    let mut q = [0.0; 3];
    c.update(0.0, 1e-3, &e, &ed, &xr, &mut q);
    for k in 0..3 {
        let g = if k < 2 { cfg.arm } else { cfg.claw };
        assert_eq!(q[k].to_bits(), g.law(beta[k], e[k], ed[k], xr[k]).0.to_bits(), "DOF {k}");
    }
}

// ---------------------------------------------------------------------------------------------
// 2. the scenario spelling, old and new

#[test]
fn the_old_spelling_reads_as_the_new_one() {
    let old =
        "[control]\nkind = \"smc\"\ndt = 2e-3\n\n[control.smc_arm]\nk = 100.0\n\n[control.smc_claw]\nlambda = 4.0\n";
    let new = "[control]\ndt = 2e-3\n\n[control.law]\nkind = \"smc\"\n\n[control.law.arm]\nk = 100.0\n\n\
               [control.law.claw]\nlambda = 4.0\n";
    let a = parse_scenario(old, "old.toml", &[]).unwrap();
    let b = parse_scenario(new, "new.toml", &[]).unwrap();
    assert_eq!(a, b);
    let ControlLaw::Smc(c) = a.control.law else { panic!("{:?}", a.control.law) };
    assert_eq!((c.arm.k, c.arm.lambda, c.claw.lambda, c.claw.k), (100.0, 3.0, 4.0, 120.0));
    assert_eq!(a.control.dt, 2e-3);
    // the PPASMC tables of the old spelling
    let old = "[control]\nkind = \"ppasmc\"\n[control.ppasmc_claw]\nk = 7.0\n[control.funnel]\nmargin = 0.9\n\
               [control.boundary_arm]\nkind = \"exponential\"\nalpha0 = 0.3\nalpha_inf = 0.1\nrate = 1.0\n";
    let a = parse_scenario(old, "old.toml", &[]).unwrap();
    let ControlLaw::Ppasmc(p) = a.control.law else { panic!() };
    // (a partly written gains table fills from `PpasmcGains::default()`, the arm's gains, as
    // before: gamma_beta 20, not the claw's 0.05)
    assert_eq!((p.claw.k, p.claw.gamma_beta, p.funnel.margin), (7.0, 20.0, 0.9));
    assert!(matches!(p.boundary_arm, detumble::control::BoundaryFn::Exponential { .. }));
    // the resolved scenario is written in the new spelling and reads back equal
    let text = toml::to_string(&a).unwrap();
    assert!(text.contains("[control.law]") && !text.contains("ppasmc_claw"), "{text}");
    assert_eq!(parse_scenario(&text, "back.toml", &[]).unwrap(), a);
}

#[test]
fn old_set_paths_still_work() {
    // `--set control.kind=smc` switches the law, with SMC's defaults
    let sw = builtin("sim2_ppasmc", &["control.kind=smc"]).unwrap();
    assert_eq!(sw.control, builtin("sim2_smc", &[]).unwrap().control);
    assert_eq!(sw.control, builtin("sim2_ppasmc", &["control.law.kind=smc"]).unwrap().control);
    // the old gain paths of the running law
    let a = builtin("sim2_smc", &["control.smc_arm.k=100", "control.smc_claw.switching.layer=0.02"]).unwrap();
    let b = builtin("sim2_smc", &["control.law.arm.k=100", "control.law.claw.switching.layer=0.02"]).unwrap();
    assert_eq!(a, b);
    let ControlLaw::Smc(c) = a.control.law else { panic!() };
    assert_eq!(c.arm.k, 100.0);
    // switch, then set the new law's gains
    let ct = builtin("sim2_smc", &["control.law.kind=computed_torque", "control.law.arm.omega_n=15"]).unwrap();
    let ControlLaw::ComputedTorque(c) = ct.control.law else { panic!() };
    assert_eq!((c.arm.omega_n, c.arm.zeta, c.claw.omega_n), (15.0, 1.0, 20.0));
    // switching the variant of any tagged table starts from the new variant's fields
    let s = builtin("sim2_smc", &["control.law.arm.switching.kind=sign"]).unwrap();
    let ControlLaw::Smc(c) = s.control.law else { panic!() };
    assert_eq!(c.arm.switching, detumble::control::Switching::Sign);
    // setting the same kind keeps the gains
    let k = builtin("sim2_smc", &["control.smc_arm.k=90", "control.kind=smc"]).unwrap();
    let ControlLaw::Smc(c) = k.control.law else { panic!() };
    assert_eq!(c.arm.k, 90.0);
}

#[test]
fn what_cannot_carry_over_is_refused_naming_the_new_spelling() {
    // gains of another law than the running one
    let m = message(builtin("sim2_ppasmc", &["control.smc_arm.k=nan"]));
    assert!(m.starts_with("--set control.smc_arm.k=nan: control.smc_arm.k:"), "{m}");
    assert!(m.contains("control.law.arm") && m.contains("control.law.kind = \"smc\""), "{m}");
    // in a file: an old table of another law, or old beside new
    let m = message(parse_scenario("[control]\nkind = \"ppasmc\"\n\n[control.smc_arm]\nk = 1.0\n", "f.toml", &[]));
    assert!(m.contains("control.smc_arm") && m.contains("control.law.arm"), "{m}");
    let m = message(parse_scenario("[control]\nkind = \"smc\"\n\n[control.law]\nkind = \"smc\"\n", "f.toml", &[]));
    assert!(m.contains("control.kind") && m.contains("[control.law]"), "{m}");
    // an unknown law
    let m = message(parse_scenario("[control.law]\nkind = \"pid\"\n", "f.toml", &[]));
    assert!(m.contains("pid") && m.contains("computed_torque"), "{m}");
    let m = message(builtin("sim2_smc", &["control.kind=pid"]));
    assert!(m.contains("pid"), "{m}");
    // a gain of another law's table
    let m =
        message(parse_scenario("[control.law]\nkind = \"computed_torque\"\n[control.law.arm]\nk = 1.0\n", "f", &[]));
    assert!(m.contains("unknown field") && m.contains('k'), "{m}");
}

#[test]
fn validation_names_the_field_and_its_line() {
    let m = message(builtin("sim2_smc", &["control.law.arm.k=-1"]));
    assert!(m.starts_with("--set control.law.arm.k=-1: control.law.arm.k: must be positive"), "{m}");
    let m = message(builtin("sim2_smc", &["control.smc_claw.lambda=-1"]));
    assert!(m.contains("control.law.claw.lambda") && m.contains("positive"), "{m}");
    let m = message(builtin("sim2_ppasmc", &["control.law.kind=computed_torque", "control.law.claw.zeta=0"]));
    assert!(m.contains("control.law.claw.zeta: must be positive"), "{m}");
    // a value written in the old spelling is located at its own line, named in the new one
    let m = message(parse_scenario("[control]\nkind = \"smc\"\n\n[control.smc_arm]\nk = -1.0\n", "f.toml", &[]));
    assert!(m.starts_with("f.toml:5: control.law.arm.k: must be positive"), "{m}");
    let m = message(parse_scenario(
        "[control.law]\nkind = \"ppasmc\"\n\n[control.law.boundary_claw]\nkind = \"gaussian\"\np1 = inf\np2 = 0.2\n\
         p3 = 20.0\np4 = 0.1\n",
        "f.toml",
        &[],
    ));
    assert!(m.starts_with("f.toml:6: control.law.boundary_claw.p1:"), "{m}");
}

// ---------------------------------------------------------------------------------------------
// 3. computed torque on a known model

/// A 3-DOF plant `M(x) x_ddot + h(x, v) = Q` with coupled, configuration-dependent inertia.
fn plant_mass(x: &[f64; 3]) -> [f64; 9] {
    let c = x[1].cos();
    let (m00, m01, m11, m12, m22) = (2.0 + 0.5 * c, 0.3 + 0.2 * c, 1.0, 0.1 * x[2].sin(), 0.5);
    [m00, m01, 0.0, m01, m11, m12, 0.0, m12, m22]
}

fn plant_bias(x: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    [-0.5 * x[1].sin() * v[1] * v[1], 0.3 * v[0] * v[1] + 0.2 * x[0], 0.2 * v[2] * v[2].abs()]
}

fn solve3(m: &[f64; 9], b: &[f64; 3]) -> [f64; 3] {
    let a = nalgebra::Matrix3::from_row_slice(m);
    let x = a.lu().solve(&nalgebra::Vector3::from_row_slice(b)).unwrap();
    [x[0], x[1], x[2]]
}

/// `e(t)` of `e_ddot + 2 zeta wn e_dot + wn^2 e = 0` from `(e0, e0_dot)`.
fn analytic(wn: f64, zeta: f64, e0: f64, ed0: f64, t: f64) -> f64 {
    if (zeta - 1.0).abs() < 1e-12 {
        (e0 + (ed0 + wn * e0) * t) * (-wn * t).exp()
    } else if zeta < 1.0 {
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        (-zeta * wn * t).exp() * (e0 * (wd * t).cos() + (ed0 + zeta * wn * e0) / wd * (wd * t).sin())
    } else {
        let r = wn * (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-zeta * wn + r, -zeta * wn - r);
        let a = (ed0 - r2 * e0) / (r1 - r2);
        a * (r1 * t).exp() + (e0 - a) * (r2 * t).exp()
    }
}

fn reference(t: f64) -> [(f64, f64, f64); 3] {
    std::array::from_fn(|k| {
        let (a, w) = ([0.4, 0.3, 0.2][k], [1.0, 1.7, 2.3][k]);
        (a * (w * t).sin(), a * w * (w * t).cos(), -a * w * w * (w * t).sin())
    })
}

#[test]
fn computed_torque_closes_the_loop_to_the_designed_error_dynamics() {
    // under-, critically and over-damped DOFs
    let gains = [
        CtGains { omega_n: 5.0, zeta: 0.5 },
        CtGains { omega_n: 8.0, zeta: 1.0 },
        CtGains { omega_n: 12.0, zeta: 2.0 },
    ];
    let mut ct = ComputedTorque::new(gains.to_vec(), &[1.0; 3], "ct").unwrap();
    assert!(ct.needs_dynamics());
    // the plant starts off the reference: e(0) = r(0) - x(0), e_dot(0) = r_dot(0) - v(0)
    let (mut x, mut v) = ([0.05, -0.1, 0.2], [0.3, 0.0, -0.5]);
    let r0 = reference(0.0);
    let e0: [f64; 3] = std::array::from_fn(|k| r0[k].0 - x[k]);
    let ed0: [f64; 3] = std::array::from_fn(|k| r0[k].1 - v[k]);
    // the closed loop's acceleration, the controller evaluated continuously (as the implicit
    // integrators do) with the exact dynamics handed over
    let mut accel = |t: f64, x: &[f64; 3], v: &[f64; 3]| -> [f64; 3] {
        let (m, h) = (plant_mass(x), plant_bias(x, v));
        ct.set_dynamics(&ArmDynamics { mass: &m, bias: &h });
        let r = reference(t);
        let e: [f64; 3] = std::array::from_fn(|k| r[k].0 - x[k]);
        let ed: [f64; 3] = std::array::from_fn(|k| r[k].1 - v[k]);
        let xr: [f64; 3] = std::array::from_fn(|k| r[k].2);
        let (mut q, mut a, mut b) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        ct.linearize(t, &e, &ed, &xr, &mut q, &mut a, &mut b);
        let rhs: [f64; 3] = std::array::from_fn(|k| q[k] - h[k]);
        solve3(&m, &rhs)
    };
    // RK4, dt = 1e-4 s over 2 s: truncation error ~ (wn_max dt)^4 ~ 2e-12 of the error scale
    let dt = 1e-4;
    let mut worst = 0.0f64;
    let scale = e0.iter().chain(&ed0).fold(0.0f64, |m, x| m.max(x.abs()));
    for step in 0..20_000 {
        let t = step as f64 * dt;
        let k1v = accel(t, &x, &v);
        let (x2, v2) =
            (std::array::from_fn(|k| x[k] + 0.5 * dt * v[k]), std::array::from_fn(|k| v[k] + 0.5 * dt * k1v[k]));
        let k2v = accel(t + 0.5 * dt, &x2, &v2);
        let (x3, v3) =
            (std::array::from_fn(|k| x[k] + 0.5 * dt * v2[k]), std::array::from_fn(|k| v[k] + 0.5 * dt * k2v[k]));
        let k3v = accel(t + 0.5 * dt, &x3, &v3);
        let (x4, v4) = (std::array::from_fn(|k| x[k] + dt * v3[k]), std::array::from_fn(|k| v[k] + dt * k3v[k]));
        let k4v = accel(t + dt, &x4, &v4);
        for k in 0..3 {
            x[k] += dt / 6.0 * (v[k] + 2.0 * v2[k] + 2.0 * v3[k] + v4[k]);
            v[k] += dt / 6.0 * (k1v[k] + 2.0 * k2v[k] + 2.0 * k3v[k] + k4v[k]);
        }
        let r = reference(t + dt);
        for k in 0..3 {
            let want = analytic(gains[k].omega_n, gains[k].zeta, e0[k], ed0[k], t + dt);
            worst = worst.max(((r[k].0 - x[k]) - want).abs() / scale);
        }
    }
    println!("computed torque vs analytic error dynamics: worst |e - e_analytic| / scale = {worst:.2e}");
    // 1e-9: >= 100x the RK4 budget; a dropped bias, coupling term or a wrong gain gives 1e-3+
    assert!(worst < 1e-9, "{worst:e}");
}

#[test]
fn computed_torque_slopes_match_central_differences() {
    let gains = vec![CtGains { omega_n: 20.0, zeta: 1.0 }, CtGains { omega_n: 7.0, zeta: 0.3 }, CtGains::default()];
    let mut ct = ComputedTorque::new(gains, &[1.0; 3], "ct").unwrap();
    let (x, v) = ([0.2, 0.7, -0.4], [0.1, -0.3, 0.5]);
    let (m, h) = (plant_mass(&x), plant_bias(&x, &v));
    ct.set_dynamics(&ArmDynamics { mass: &m, bias: &h });
    let (e, ed, xr) = ([0.01, -0.02, 0.03], [0.1, 0.05, -0.2], [0.5, -1.0, 2.0]);
    let mut eval = |e: &[f64; 3], ed: &[f64; 3]| {
        let (mut q, mut a, mut b) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        ct.linearize(0.0, e, ed, &xr, &mut q, &mut a, &mut b);
        (q, a, b)
    };
    let (q0, a, b) = eval(&e, &ed);
    let hstep = 1e-4;
    for k in 0..3 {
        let mut ep = e;
        let mut em = e;
        ep[k] += hstep;
        em[k] -= hstep;
        let fd_e = (eval(&ep, &ed).0[k] - eval(&em, &ed).0[k]) / (2.0 * hstep);
        let mut dp = ed;
        let mut dm = ed;
        dp[k] += hstep;
        dm[k] -= hstep;
        let fd_d = (eval(&e, &dp).0[k] - eval(&e, &dm).0[k]) / (2.0 * hstep);
        // Q is linear in (e, e_dot): the central difference is exact up to round-off
        // (~1e-16 |Q| / h ~ 1e-11 relative here); tolerance 1e-8
        assert!((fd_e - a[k]).abs() <= 1e-8 * a[k].abs(), "dQ{k}/de{k}: fd {fd_e} vs {}", a[k]);
        assert!((fd_d - b[k]).abs() <= 1e-8 * b[k].abs(), "dQ{k}/de_dot{k}: fd {fd_d} vs {}", b[k]);
        let (kp, kd) = (20.0f64.powi(2), 40.0);
        if k == 0 {
            assert_eq!((a[0], b[0]), (m[0] * kp, m[0] * kd));
        }
    }
    // the sampled update gives the same commands
    let mut q = [0.0; 3];
    ct.update(0.0, 1e-3, &e, &ed, &xr, &mut q);
    assert_eq!(q.map(f64::to_bits), q0.map(f64::to_bits));
}

// ---------------------------------------------------------------------------------------------
// 4. computed torque in the simulation

fn omega_after(sc: Scenario) -> (f64, f64, bool) {
    let mut sim = Simulation::new(sc).unwrap();
    let w0 = sim.target_omega_world().norm().to_degrees();
    let mut rec = Recorder::new(&sim);
    let stop = sim.run(&mut rec, |_| {}).expect("no divergence");
    assert_eq!(stop, StopReason::Duration);
    let contact = rec.column("tip1_gap [m]").unwrap().iter().any(|g| *g < 0.0);
    (w0, sim.target_omega_world().norm().to_degrees(), contact)
}

#[test]
fn computed_torque_brakes_the_target_in_sim2() {
    let ct = builtin("sim2_ppasmc", &["control.law.kind=computed_torque", "duration=60"]).unwrap();
    let (w0, w1, contact) = omega_after(ct);
    let (_, w_ppasmc, _) = omega_after(builtin("sim2_ppasmc", &["duration=60"]).unwrap());
    println!("|omega| 0 s: {w0:.4} deg/s; 60 s: computed torque {w1:.4}, PPASMC {w_ppasmc:.4}");
    assert!(contact, "no contact");
    assert!(w1.is_finite() && w1 < w0, "not braked: {w0} -> {w1} deg/s");
}
