//! The simulation runner: determinism, step-size convergence of the metrics, scenario
//! validation with errors that name the field, and a divergence that stops with a typed error
//! while keeping what was recorded.
//!
//! Runs are short: the drive schedule is moved to [0, 2] s so the tips reach the face within a
//! few seconds (contact from about 2.5 s), and 12-20 s of simulated time cover several
//! contact-force transients.

use detumble::sim::metrics::table5_change;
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

/// The full 900 s Simulation-2 run at the default step (`bdf_steady`, 5 ms) against the same
/// run at half the step, and against the second-order BDF2 at 1 ms (the default before BDF3,
/// and what the paper's numbers in `docs/reproduction.md` were first reproduced with). Step
/// halving moves every Table 5 metric by less than 1 %; BDF2 at 1 ms is within 0.5 % (the
/// speed issue's acceptance bound: BDF2's own error at 1 ms is up to 0.35 %, measured against
/// BDF3 at 2.5 ms). Measured at the commit of `bdf_steady`: halving 0.14 % (PPASMC, the joint-7
/// error mean), 0.066 % (SMC, displacement range); against BDF2 0.49 % (PPASMC, the joint-7
/// error mean), 0.075 % (SMC). Under `bdf3` at 5 ms they were 0.10 %, 0.008 %, 0.39 % and
/// 0.005 %. Window 400-500 s.
fn table5_converges(name: &str) {
    let a = builtin(name);
    assert_eq!(a.dt, Scenario::default().dt, "the test is meant for the default step");
    assert_eq!(a.integrator, Scenario::default().integrator);
    let mut half = a.clone();
    half.dt = 0.5 * a.dt;
    let mut bdf2 = a.clone();
    bdf2.integrator = detumble::sim::IntegratorKind::Bdf2;
    bdf2.dt = 1e-3;
    let summary = |sc: Scenario| {
        let (r, rec) = run(sc);
        assert!(r.is_ok(), "{name}: {r:?}");
        metrics::summarize(&rec, [400.0, 500.0]).unwrap()
    };
    let (m, mh, m2) = (summary(a), summary(half), summary(bdf2));
    let (c, n) = table5_change(&m, &mh);
    eprintln!("{name}: step halving moves {n} most, by {c:.2e}");
    assert!(c < 0.01, "{name} {n}: step halving changes it by {c:.2e}");
    let (c, n) = table5_change(&m, &m2);
    eprintln!("{name}: BDF2 at 1 ms moves {n} most, by {c:.2e}");
    assert!(c < 0.005, "{name} {n}: BDF2 at 1 ms changes it by {c:.2e}");
}

#[test]
fn table5_ppasmc_converges() {
    table5_converges("sim2_ppasmc");
}

#[test]
fn table5_smc_converges() {
    table5_converges("sim2_smc");
}

#[test]
fn the_default_and_rosenbrock_agree() {
    // two different methods (the default `bdf_steady` at 5 ms, the one-step ROS2 at the 1 ms
    // its accuracy was measured at) on the same 200 s of Simulation 2 (contact from 20 s):
    // their Table 5 metrics agree within the 1 % that step halving is held to (measured at the
    // commit of `bdf_steady`: 0.37 % PPASMC, the joint-4 error mean; 0.26 % SMC, the
    // tip-distance range; under `bdf3` 0.43 % and 0.26 %). Window 150-200 s.
    for name in ["sim2_ppasmc", "sim2_smc"] {
        let mut a = builtin(name);
        a.duration = 200.0;
        let mut b = a.clone();
        b.integrator = detumble::sim::IntegratorKind::Rosenbrock2;
        b.dt = 1e-3;
        let (ra, reca) = run(a);
        let (rb, recb) = run(b);
        assert!(ra.is_ok() && rb.is_ok());
        let (ma, mb) =
            (metrics::summarize(&reca, [150.0, 200.0]).unwrap(), metrics::summarize(&recb, [150.0, 200.0]).unwrap());
        let (c, n) = table5_change(&ma, &mb);
        eprintln!("{name}: default vs rosenbrock2 at 1 ms: {n} by {c:.2e}");
        assert!(c < 0.01, "{name} {n}: default vs rosenbrock2 differ by {c:.2e}");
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

/// The BDF methods converge at their order on a smooth stretch (the first 2 s of Simulation 2:
/// the arms move, no contact, so no restart after the start): the end state's error (robot
/// configuration and velocity) against BDF4 at a sixteenth of the coarsest step falls by about
/// `2^m` per halving of 10, 5 and 2.5 ms. Measured: BDF2 2.04 and 2.01, BDF3 2.92 and 2.88;
/// required: within 0.3 of the order. BDF4 is started by ROS2, BDF2 and BDF3, whose local
/// errors (`O(h^3)`, `O(h^3)`, `O(h^4)`) bound it to third order over a stretch this short
/// (measured 1.78 and 2.81), so it is only required to be more accurate than BDF3.
#[test]
fn the_bdf_methods_converge_at_their_order() {
    use detumble::sim::IntegratorKind::{Bdf2, Bdf3, Bdf4};
    let end_state = |integrator, dt: f64| {
        let sc = Scenario { integrator, dt, record_dt: 0.04, ..Default::default() };
        let mut sim = Simulation::new(sc).unwrap();
        for _ in 0..(2.0 / dt).round() as usize {
            sim.step().unwrap();
        }
        assert!(sim.records().iter().all(|r| !r.in_contact), "contact in the smooth stretch");
        [sim.q(), sim.v()].concat()
    };
    let reference = end_state(Bdf4, 1e-2 / 16.0);
    let errors = |integrator| -> Vec<f64> {
        [1e-2, 5e-3, 2.5e-3]
            .iter()
            .map(|&dt| {
                end_state(integrator, dt).iter().zip(&reference).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt()
            })
            .collect()
    };
    let (e2, e3, e4) = (errors(Bdf2), errors(Bdf3), errors(Bdf4));
    for (name, err, order) in [("bdf2", &e2, 2.0), ("bdf3", &e3, 3.0)] {
        for w in err.windows(2) {
            let p = (w[0] / w[1]).log2();
            assert!(p > order - 0.3, "{name}: observed order {p:.2} (errors {err:?})");
        }
    }
    for k in 0..3 {
        assert!(e4[k] < e3[k], "bdf4 less accurate than bdf3: {e4:?} vs {e3:?}");
    }
}

/// `bdf_steady` on the smooth stretch of the test above, run by the run loop (which takes its
/// coarse steps; `Simulation::step` never does): the first 2 s of Simulation 2, no contact, the
/// tips far from the face. Most of the time is covered by coarse steps (BDF3 at `2 dt` on
/// every other state of the history), and the end state's error against BDF4 at a sixteenth
/// of the coarsest step falls at third order from 10 to 2.5 ms (measured 2.99; required:
/// within 0.3 of it, as for `bdf3`). Its error at `dt` is that of `bdf3` at `2 dt`, the coarse
/// step's length, within 50 % (measured 1.10, 1.09 and 0.73 times), and above `bdf3`'s at `dt`.
#[test]
fn bdf_steady_takes_coarse_steps_and_converges_at_third_order() {
    use detumble::sim::IntegratorKind::{Bdf3, Bdf4, BdfSteady};
    struct Nothing;
    impl detumble::sim::Observer for Nothing {
        fn observe(&mut self, _: &Simulation) {}
    }
    let end_state = |integrator, dt: f64, by_run_loop: bool| {
        let sc = Scenario { integrator, dt, duration: 2.0, record_dt: 0.04, ..Default::default() };
        let mut sim = Simulation::new(sc).unwrap();
        if by_run_loop {
            sim.run(&mut Nothing, |_| {}).unwrap();
        } else {
            for _ in 0..(2.0 / dt).round() as usize {
                sim.step().unwrap();
            }
        }
        assert!((sim.t() - 2.0).abs() < 1e-9 && sim.steps() == (2.0 / dt).round() as u64);
        assert!(sim.records().iter().all(|r| !r.in_contact), "contact in the smooth stretch");
        (sim.coarse_steps(), [sim.q(), sim.v()].concat())
    };
    let (_, reference) = end_state(Bdf4, 1e-2 / 16.0, false);
    let error = |x: &[f64]| x.iter().zip(&reference).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    let dts = [1e-2, 5e-3, 2.5e-3];
    let mut steady = Vec::new();
    for &dt in &dts {
        let (coarse, x) = end_state(BdfSteady, dt, true);
        let steps = (2.0 / dt).round() as u64;
        assert!(2 * coarse > steps * 9 / 10, "dt {dt}: {coarse} coarse steps cover under 90 % of {steps}");
        steady.push(error(&x));
        // the same run stepped by `Simulation::step` is bdf3's, bit for bit
        let (none, by_step) = end_state(BdfSteady, dt, false);
        assert_eq!((none, &by_step), (0, &end_state(Bdf3, dt, false).1), "dt {dt}");
    }
    // over both halvings at once: the step at which the coarse steps begin (after six of
    // `dt`) moves with `dt`, so one halving alone wobbles about the order (measured 2.49, 3.50)
    let p = (steady[0] / steady[2]).log2() / 2.0;
    assert!(p > 2.7, "bdf_steady: observed order {p:.2} (errors {steady:?})");
    for (k, &dt) in dts.iter().enumerate() {
        let (at_dt, at_2dt) = (error(&end_state(Bdf3, dt, false).1), error(&end_state(Bdf3, 2.0 * dt, false).1));
        eprintln!("dt {dt}: bdf_steady {:e}, bdf3 {at_dt:e}, bdf3 at 2 dt {at_2dt:e}", steady[k]);
        assert!(
            steady[k] > at_dt && steady[k] < 1.5 * at_2dt,
            "dt {dt}: {} against bdf3's {at_dt:e} .. {at_2dt:e}",
            steady[k]
        );
    }
}

/// The coarse steps of `bdf_steady` keep off every approach: over 12 s of Simulation 2 with
/// the tips reaching the face at ~2.5 s, no interval between records that held a coarse step
/// began with a free tip or a non-tip shape nearer the target than
/// `COARSE_CLEARANCE` (the records' gaps, of the state itself, against the step's decision on
/// the last evaluation, of the extrapolated state: 10 % slack for the difference), or with the
/// supervisor not quiet; and once the grip holds (6-12 s) at least 90 % of the time is covered
/// by coarse steps.
#[test]
fn bdf_steady_keeps_coarse_steps_off_the_approach() {
    use detumble::sim::COARSE_CLEARANCE;
    struct Log(Vec<(f64, u64, f64, bool)>);
    impl detumble::sim::Observer for Log {
        fn observe(&mut self, sim: &Simulation) {
            let free = sim.records().iter().chain(sim.shape_records()).filter(|r| !r.in_contact);
            let nearest = free.map(|r| r.gap).fold(f64::INFINITY, f64::min);
            self.0.push((sim.t(), sim.coarse_steps(), nearest, sim.supervisor().quiet()));
        }
    }
    let mut sc = short(ControllerKind::Ppasmc, 12.0);
    sc.integrator = detumble::sim::IntegratorKind::BdfSteady;
    let mut sim = Simulation::new(sc).unwrap();
    let mut log = Log(Vec::new());
    sim.run(&mut log, |_| {}).unwrap();
    assert!(sim.records().iter().all(|r| r.in_contact), "the grip holds at the end");
    let mut approach = 0;
    for w in log.0.windows(2) {
        let ((t, c0, gap, quiet), (_, c1, _, _)) = (w[0], w[1]);
        if c1 > c0 {
            assert!(
                gap > 0.9 * COARSE_CLEARANCE && quiet,
                "coarse step at t = {t} s: nearest free gap {gap} m, quiet {quiet}"
            );
        } else if gap < COARSE_CLEARANCE {
            approach += 1;
        }
    }
    assert!(approach > 0, "the approach was never stepped finely");
    let at = |t: f64| log.0.iter().find(|r| r.0 >= t - 1e-9).unwrap().1;
    let covered = 2.0 * (at(12.0 - 0.01) - at(6.0)) as f64 * 5e-3;
    assert!(covered > 0.9 * 6.0, "coarse steps cover {covered} s of 6 s of grip");
}
