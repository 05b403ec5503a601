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
    sc.control.kind = kind;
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

#[test]
fn runs_are_bit_identical() {
    for kind in [ControllerKind::Smc, ControllerKind::Ppasmc] {
        let (r1, a) = run(short(kind, 8.0));
        let (r2, b) = run(short(kind, 8.0));
        assert!(r1.is_ok() && r2.is_ok());
        assert_eq!(a.len(), b.len());
        for (ca, cb) in a.columns.iter().zip(&b.columns) {
            // bitwise equality, NaN-safe
            assert!(ca.iter().zip(cb).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        // and there was contact, so the comparison covers the contact path
        let gap = a.column("tip1_gap").unwrap();
        assert!(gap.iter().any(|g| *g < 0.0), "{kind:?}: no contact in the determinism run");
    }
}

#[test]
fn metrics_converge_under_step_halving() {
    // first order (linearly implicit Euler): halving dt from 1 ms to 0.5 ms must change the
    // averaged Table 5 metrics of the first 40 s by less than 1 % (measured: 0.04-0.7 %). The
    // max-minus-min metrics (tip-distance range) move by ~4 % over a 20 s window, and full 900 s
    // runs do not yet converge in dt (docs/reproduction.md): neither is claimed here.
    for kind in [ControllerKind::Smc, ControllerKind::Ppasmc] {
        let mut a = short(kind, 40.0);
        a.dt = 1e-3;
        let mut b = a.clone();
        b.dt = 5e-4;
        b.control.dt = 5e-4;
        let (ra, reca) = run(a);
        let (rb, recb) = run(b);
        assert!(ra.is_ok() && rb.is_ok());
        let (ma, mb) = (metrics::summarize(&reca, [20.0, 40.0]), metrics::summarize(&recb, [20.0, 40.0]));
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-12);
        let checks = [
            ("omega_y slope", ma.angular_acceleration_y, mb.angular_acceleration_y),
            ("mean normal force 1", ma.normal_force_mean[0], mb.normal_force_mean[0]),
            ("mean normal force 2", ma.normal_force_mean[1], mb.normal_force_mean[1]),
            ("torque y in contact", ma.torque_in_contact[1], mb.torque_in_contact[1]),
        ];
        for (name, x, y) in checks {
            assert!(rel(x, y) < 0.01, "{kind:?} {name}: {x} (1 ms) vs {y} (0.5 ms)");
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
    assert!(err.contains("line 3"), "{err}");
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
    }
    let msg = err.to_string();
    assert!(msg.contains("t = "), "{msg}");
    // what was recorded before the failure is kept, and it is finite
    assert!(rec.len() > 100, "{} samples", rec.len());
    let t = rec.column("t").unwrap();
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    assert!(rec.column("omega_y").unwrap()[..rec.len() / 2].iter().all(|x| x.is_finite()));
}
