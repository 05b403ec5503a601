//! The simulation runner: determinism, step-size convergence of the metrics, scenario
//! validation with errors that name the field, and a divergence that stops with a typed error
//! while keeping what was recorded.
//!
//! Runs are short: the drive schedule is moved to [0, 2] s so the tips reach the face within a
//! few seconds (contact from about 2.5 s), and 12-20 s of simulated time cover several
//! contact-force transients.

use detumble::sim::output::parse_scenario;
use detumble::sim::record::Recorder;
use detumble::sim::{metrics, ControllerKind, Scenario, SimError, Simulation};

fn short(kind: ControllerKind, duration: f64) -> Scenario {
    let mut sc = Scenario::default();
    sc.control.law = detumble::control::ControlLaw::default_for(kind);
    sc.duration = duration;
    sc.effector.schedule = [0.0, 2.0];
    sc
}

fn run(sc: Scenario) -> (Result<detumble::sim::StopReason, SimError>, Recorder) {
    let mut sim = Simulation::new(sc).expect("valid scenario");
    let mut rec = Recorder::new(&sim);
    let r = sim.run(&mut rec, |_| {});
    (r, rec)
}

/// `run`, plus the final state at full precision (robot q and v, target q and v).
fn run_with_state(sc: Scenario) -> (Result<detumble::sim::StopReason, SimError>, Recorder, Vec<f64>) {
    let mut sim = Simulation::new(sc).expect("valid scenario");
    let mut rec = Recorder::new(&sim);
    let r = sim.run(&mut rec, |_| {});
    let state = [sim.q(), sim.v(), &sim.target_q()[..], &sim.target_v()[..]].concat();
    (r, rec, state)
}

#[test]
fn runs_are_bit_identical() {
    for kind in [ControllerKind::Smc, ControllerKind::Ppasmc] {
        let (r1, a, sa) = run_with_state(short(kind, 8.0));
        let (r2, b, sb) = run_with_state(short(kind, 8.0));
        assert!(r1.is_ok() && r2.is_ok());
        assert_eq!(a.len(), b.len());
        for (ca, cb) in a.columns.iter().zip(&b.columns) {
            // bitwise equality of the records (at their stored precision), NaN-safe
            assert!(ca.to_f64().iter().zip(cb.to_f64().iter()).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        // and of the full-precision state at the end, which any difference on the way reaches
        assert!(sa.iter().zip(&sb).all(|(x, y)| x.to_bits() == y.to_bits()));
        // and there was contact, so the comparison covers the contact path
        let gap = a.column("tip1_gap").unwrap();
        assert!(gap.iter().any(|g| *g < 0.0), "{kind:?}: no contact in the determinism run");
    }
}

/// A built-in scenario as shipped.
fn builtin(name: &str) -> Scenario {
    let b = detumble::sim::builtin::find(name).expect("built-in scenario");
    parse_scenario(b.toml, name, &[]).expect("valid built-in scenario")
}

/// Relative change of `x` against `y` [-].
fn rel(x: f64, y: f64) -> f64 {
    (x - y).abs() / y.abs().max(1e-300)
}

/// The Table 5 metrics of a run as (name, value) pairs. The resultant force on the target is
/// a difference of two ~0.4 N squeezes that is ideally zero, so it is compared on the scale of
/// the normal force (divided by effector 1's mean in-contact normal force) rather than on its
/// own.
fn table5(m: &metrics::Summary) -> Vec<(String, f64)> {
    let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let f_scale = norm(&m.normal_force_in_contact[0]);
    let mut out = vec![
        ("omega_y slope".to_string(), m.angular_acceleration_y),
        ("displacement range".to_string(), m.displacement_range),
        ("|F_n| effector 1".to_string(), f_scale),
        ("|F_n| effector 2".to_string(), norm(&m.normal_force_in_contact[1])),
        ("|torque| in contact".to_string(), norm(&m.torque_in_contact)),
        ("torque_y in contact".to_string(), m.torque_in_contact[1]),
        ("tip-distance range".to_string(), m.tip_distance_range),
    ];
    for k in 0..3 {
        out.push((format!("resultant force {k} / |F_n|"), m.force_in_contact[k] / f_scale));
    }
    for (k, e) in m.joint_error_mean_deg.iter().enumerate() {
        out.push((format!("mean |e| joint {}", k + 1), *e));
    }
    out
}

/// The full 900 s Simulation-2 run at the default step (BDF2, 1 ms) against the same run at
/// half the step: every Table 5 metric changes by less than 1 % (measured at the commit of
/// this test: at most 0.22 %, the PPASMC joint-5 error mean; deceleration, forces and torques
/// by <= 0.01 %). The resultant force is compared on the normal-force scale (see `table5`).
fn table5_converges_under_step_halving(name: &str) {
    let a = builtin(name);
    assert_eq!(a.dt, 1e-3, "the test is meant for the default step");
    let mut b = a.clone();
    b.dt = 0.5 * a.dt;
    let (ra, reca) = run(a);
    let (rb, recb) = run(b);
    assert!(ra.is_ok() && rb.is_ok(), "{name}: {ra:?} {rb:?}");
    let (ma, mb) =
        (metrics::summarize(&reca, [400.0, 500.0]).unwrap(), metrics::summarize(&recb, [400.0, 500.0]).unwrap());
    for ((name_a, x), (_, y)) in table5(&ma).into_iter().zip(table5(&mb)) {
        let change = if name_a.starts_with("resultant force") { (x - y).abs() } else { rel(x, y) };
        assert!(change < 0.01, "{name} {name_a}: {x} (1 ms) vs {y} (0.5 ms), change {change:.2e}");
    }
}

#[test]
fn table5_ppasmc_converges_under_step_halving() {
    table5_converges_under_step_halving("sim2_ppasmc");
}

#[test]
fn table5_smc_converges_under_step_halving() {
    table5_converges_under_step_halving("sim2_smc");
}

#[test]
fn bdf2_and_rosenbrock_agree() {
    // two different second-order methods (one- and two-step) at the default 1 ms on the same
    // 200 s of Simulation 2 (contact from 20 s): their Table 5 metrics agree within the 1 %
    // that step halving is held to (measured: at most 0.56 %, the PPASMC joint-4 error mean;
    // <= 0.05 % for deceleration, forces and torques). Window 150-200 s for the windowed
    // metrics.
    for name in ["sim2_ppasmc", "sim2_smc"] {
        let mut a = builtin(name);
        a.duration = 200.0;
        let mut b = a.clone();
        b.integrator = detumble::sim::IntegratorKind::Rosenbrock2;
        let (ra, reca) = run(a);
        let (rb, recb) = run(b);
        assert!(ra.is_ok() && rb.is_ok());
        let (ma, mb) =
            (metrics::summarize(&reca, [150.0, 200.0]).unwrap(), metrics::summarize(&recb, [150.0, 200.0]).unwrap());
        for ((n, x), (_, y)) in table5(&ma).into_iter().zip(table5(&mb)) {
            let change = if n.starts_with("resultant force") { (x - y).abs() } else { rel(x, y) };
            assert!(change < 0.01, "{name} {n}: {x} (bdf2) vs {y} (rosenbrock2), change {change:.2e}");
        }
    }
}

#[test]
fn bad_scenarios_name_the_field() {
    let base = "name = \"t\"\nduration = 10.0\n";
    let cases: &[(&str, &str)] = &[
        ("name = \"t\"\ndurtion = 10.0\n", "durtion"),
        ("duration = \"ten\"\n", "duration"),
        ("dt = -0.001\n", "dt"),
        ("[effector]\nxc_initial = 0.5\n", "effector.xc_initial"),
        ("duration = nan\n", "duration"),
        ("[control]\nkind = \"pid\"\n", "kind"),
        ("[contact.friction]\nlaw = \"regularized\"\nmu = -0.1\nspeed = 0.001\n", "contact.friction.mu"),
        ("[target]\nmass = -5.0\n", "target.mass"),
    ];
    for (text, field) in cases {
        let err =
            parse_scenario(text, "test.toml", &[]).and_then(|sc| Simulation::new(sc).map(|_| ())).expect_err(text);
        let msg = err.to_string();
        assert!(msg.contains(field), "{text:?}: message {msg:?} does not name {field}");
    }
    // the line of the offending key is reported for syntax and type errors
    let err = parse_scenario("name = \"t\"\n\nduration = \"ten\"\n", "test.toml", &[]).unwrap_err().to_string();
    assert!(err.starts_with("test.toml:3: duration:"), "{err}");
    // overrides go through the same checks
    let err = parse_scenario(base, "test.toml", &["dt=0".into()]).unwrap_err().to_string();
    assert!(err.contains("dt"), "{err}");
    let sc =
        parse_scenario(base, "test.toml", &["control.force_filter=0.01".into(), "effector.standoff = 0.01".into()])
            .unwrap();
    assert_eq!((sc.control.force_filter, sc.effector.standoff), (0.01, 0.01));
}

#[test]
fn divergence_stops_with_the_quantity_and_keeps_the_record() {
    // an absurd contact stiffness makes the explicit contact force blow up at first touch
    let mut sc = short(ControllerKind::Smc, 10.0);
    sc.contact.normal = detumble::contact::NormalLaw::Linear { stiffness: 1e14, damping: 0.0 };
    let (r, rec) = run(sc);
    let err = r.expect_err("must diverge");
    match &err {
        SimError::NonFinite { quantity, t, .. } => {
            assert!(quantity.starts_with("robot.") || quantity.starts_with("target."), "{err}");
            assert!(*t > 0.0 && *t < 10.0);
        }
        SimError::Dynamics { t, .. } => assert!(*t > 0.0 && *t < 10.0),
        SimError::Controller { .. } => panic!("no external controller in this run: {err}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("t = "), "{msg}");
    // what was recorded before the failure is kept, and it is finite
    assert!(rec.len() > 100, "{} samples", rec.len());
    let t = rec.column("t").unwrap();
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    assert!(rec.column("omega_y").unwrap()[..rec.len() / 2].iter().all(|x| x.is_finite()));
}
