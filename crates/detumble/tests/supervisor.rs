//! The grip supervisor (`sim/supervisor.rs`): each trigger fires on a case built to reach it
//! and the run ends `released` with that reason, the release separates the tips, a condition
//! shorter than its persistence time does not fire, and the paper's case is never released.
//!
//! The short runs are the built-in `sim2_ppasmc` with the drive schedule moved to [0, 5] s
//! (first tip contact at ~2.7 s, as in `scenarios.rs`); in it the effectors' total normal force
//! never stays above ~0.51 N (1.3 F_pr) for 0.5 s but peaks at ~12.6 N (31 F_pr) at the
//! impacts, the impedance adjustment stays within [-0.005, 0.036] m of the +-0.1 m limits, the
//! drive within [0.165, 0.175] m of its [0.05, 0.346] m range, there are no funnel clamps and
//! the target moves at most ~0.3 mm in the grasp: every threshold below is set well to one side
//! of those margins.

use detumble::sim::record::Recorder;
use detumble::sim::supervisor::{Inputs, Phase, Supervisor, SupervisorParams};
use detumble::sim::{Scenario, Simulation, StopReason, Trigger};

/// The short run with `sets` applied.
fn short(duration: f64, sets: &[&str]) -> Scenario {
    let d = format!("duration={duration}");
    let mut all = vec!["effector.schedule=[0.0, 5.0]", d.as_str()];
    all.extend_from_slice(sets);
    Scenario::builtin("sim2_ppasmc", &all).unwrap()
}

/// Runs `sc` to its end; the stop reason, the simulation and its record.
fn run(sc: Scenario) -> (StopReason, Simulation, Recorder) {
    let mut sim = Simulation::new(sc).unwrap();
    let mut rec = Recorder::new(&sim);
    let stop = sim.run(&mut rec, |_| {}).unwrap();
    (stop, sim, rec)
}

/// Asserts `stop` is a release by `want` whose tips separated, and that no tip touches at the
/// end (neither in the simulation's last contact records nor in the last recorded row).
fn released_and_separated(stop: StopReason, sim: &Simulation, rec: &Recorder, want: Trigger) {
    match stop {
        StopReason::Released { reason, t, separated } => {
            assert_eq!(reason, want, "{stop:?}");
            assert!(separated, "{stop:?}");
            assert!(t > 0.0 && t < sim.t(), "{stop:?} at the end t = {}", sim.t());
            // the release phase takes at least the settle time
            assert!(sim.t() - t >= sim.scenario().supervisor.settle_time - 1e-9, "{stop:?}, end {}", sim.t());
            let msg = stop.message(&sim.scenario().supervisor).unwrap();
            assert!(msg.contains(&want.message(&sim.scenario().supervisor)), "{msg}");
        }
        other => panic!("expected a release by {want:?}, got {other:?}"),
    }
    assert!(sim.records().iter().all(|r| r.gap >= 0.0), "a tip touches at the end: {:?}", sim.records());
    for k in 1..=6 {
        let gap = rec.require(&format!("tip{k}_gap")).unwrap();
        assert!(*gap.last().unwrap() >= 0.0, "tip {k} touches in the last record");
    }
    assert!(matches!(sim.supervisor().phase(), Phase::Released { .. }));
}

#[test]
fn normal_force_trigger_fires_on_a_tiny_multiple_and_releases() {
    // 0.5 F_pr = 0.2 N, held for 0.5 s: reached right after contact; the same run with the
    // default (10 F_pr = 4 N) is not released (its force holds at most ~1.3 F_pr)
    let (stop, sim, rec) = run(short(30.0, &["supervisor.normal_force_factor=0.5"]));
    released_and_separated(stop, &sim, &rec, Trigger::NormalForce { effector: 1 });
    let (stop, sim, _) = run(short(15.0, &[]));
    assert_eq!(stop, StopReason::Duration);
    assert_eq!(sim.supervisor().phase(), Phase::Watching);
}

#[test]
fn a_spike_shorter_than_its_persistence_time_does_not_fire() {
    // 5 F_pr = 2 N: the impacts exceed it (peaks ~12.6 N) but not for 0.5 s; with a 2 ms
    // persistence the same impacts fire the trigger
    let (stop, _, _) = run(short(15.0, &["supervisor.normal_force_factor=5"]));
    assert_eq!(stop, StopReason::Duration);
    let (stop, _, _) = run(short(15.0, &["supervisor.normal_force_factor=5", "supervisor.normal_force_time=0.002"]));
    assert!(matches!(stop, StopReason::Released { reason: Trigger::NormalForce { .. }, .. }), "{stop:?}");
}

#[test]
fn impedance_trigger_fires_when_the_band_covers_the_adjustment() {
    // eps = 0.0995 m of the +-0.1 m limits: any |dx| > 0.5 mm counts as "at the limit"
    let (stop, sim, rec) = run(short(30.0, &["supervisor.impedance_eps=0.0995"]));
    released_and_separated(stop, &sim, &rec, Trigger::ImpedanceLimit { effector: 1 });
}

#[test]
fn drive_trigger_fires_when_the_band_covers_the_drive() {
    // eps = 0.15 m of xc_min = 0.05 m: x_c <= 0.2 m (it stays within [0.165, 0.175] m) counts
    let (stop, sim, rec) = run(short(30.0, &["supervisor.drive_eps=0.15"]));
    released_and_separated(stop, &sim, &rec, Trigger::DriveLimit { effector: 1 });
}

#[test]
fn clamp_rate_trigger_fires_on_a_tight_funnel() {
    // a clamp margin of 1 % of the funnel: ~990 clamp events per s after contact, above the
    // default 100 per s; with the paper's margin (0.95) there are none
    let (stop, sim, rec) = run(short(30.0, &["control.law.funnel.margin=0.01"]));
    released_and_separated(stop, &sim, &rec, Trigger::ClampRate { arm: 1 });
}

#[test]
fn drift_trigger_fires_on_a_tiny_distance() {
    // 10 um for 0.1 s: the target moves ~0.3 mm in the grasp over the run
    let (stop, sim, rec) = run(short(30.0, &["supervisor.drift=1e-5", "supervisor.drift_time=0.1"]));
    released_and_separated(stop, &sim, &rec, Trigger::Drift);
}

#[test]
fn actuator_trigger_fires_when_the_limits_are_too_small_to_hold_the_arm() {
    // saturation_time = 0.5 s (off by default) with 0.05 N m on every joint and 0.05 N on the
    // drive: the commands that hold the approach (e.g. ~42 N m on joint 1 at t = 0) sit at the
    // limits from the start, so the trigger fires at 0.5 s, before any contact; with the
    // default limits the paper's first 60 s never saturate (checked here too)
    let (stop, sim, rec) = run(short(
        10.0,
        &[
            "supervisor.saturation_time=0.5",
            "control.limits.joint_torque=[0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]",
            "control.limits.drive_force=0.05",
        ],
    ));
    match stop {
        StopReason::Released { reason: Trigger::ActuatorLimit { arm: 1, dof }, t, .. } => {
            assert!((1..=8).contains(&dof), "{stop:?}");
            assert!((t - 0.5).abs() < 0.01, "fired at {t} s, expected 0.5 s after the start");
            released_and_separated(stop, &sim, &rec, Trigger::ActuatorLimit { arm: 1, dof });
        }
        other => panic!("expected an actuator release of arm 1, got {other:?}"),
    }
    let (stop, _, _) =
        run(Scenario::builtin("sim2_ppasmc", &["duration=60", "supervisor.saturation_time=0.5"]).unwrap());
    assert_eq!(stop, StopReason::Duration);
}

#[test]
fn actuator_saturation_is_watched_from_the_start_and_a_break_restarts_it() {
    let params = SupervisorParams { saturation_time: 0.5, ..Default::default() };
    let mut s = Supervisor::new(params, 0.4, [-0.1, 0.1], [0.05, 0.35]);
    let sat = |t: f64, on: bool| Inputs {
        touching: false,
        saturated: [if on { Some(1) } else { None }, None],
        ..pressing(t, 0.0)
    };
    // 0.49 s saturated, one step free, then saturated again: fires 0.5 s after the break
    for k in 0..490 {
        assert_eq!(s.update(&sat(1e-3 * k as f64, true)), None, "step {k}");
    }
    assert_eq!(s.update(&sat(0.490, false)), None);
    let mut fired = None;
    for k in 491..2000 {
        if let Some(tr) = s.update(&sat(1e-3 * k as f64, true)) {
            fired = Some((k, tr));
            break;
        }
    }
    assert_eq!(fired, Some((991, Trigger::ActuatorLimit { arm: 1, dof: 2 })));
}

#[test]
fn disabled_supervisor_never_releases() {
    let (stop, sim, _) =
        run(short(10.0, &["supervisor.enabled=false", "supervisor.normal_force_factor=0.5", "supervisor.drift=1e-5"]));
    assert_eq!(stop, StopReason::Duration);
    assert_eq!(sim.supervisor().phase(), Phase::Watching);
}

#[test]
fn paper_case_is_not_released() {
    // Simulation 2 under PPASMC as the paper runs it, its first 60 s (contact from ~20 s)
    let (stop, sim, _) = run(Scenario::builtin("sim2_ppasmc", &["duration=60"]).unwrap());
    assert_eq!(stop, StopReason::Duration);
    assert_eq!(sim.supervisor().phase(), Phase::Watching);
}

/// Synthetic inputs: touching, effector 1 pressing with `f` \[N\], everything else at rest.
fn pressing(t: f64, f: f64) -> Inputs {
    Inputs { t, touching: true, normal_force: [f, 0.4], xc: [0.17; 2], xc_ref: [0.17; 2], ..Default::default() }
}

#[test]
fn persistence_state_machine() {
    // F_pr = 0.4 N, 10 F_pr = 4 N for 0.5 s, evaluated every 1 ms
    let p = SupervisorParams::default();
    let mut s = Supervisor::new(p, 0.4, [-0.1, 0.1], [0.05, 0.35]);
    let mut k = 0u64;
    let mut step = |s: &mut Supervisor, f: f64, n: usize| {
        let mut fired = None;
        for _ in 0..n {
            k += 1;
            fired = fired.or(s.update(&pressing(k as f64 * 1e-3, f)));
        }
        (fired, k as f64 * 1e-3)
    };
    // below the threshold for 1 s, above it for 0.4 s, below, above for 0.45 s: nothing
    assert_eq!(step(&mut s, 0.4, 1000).0, None);
    assert_eq!(step(&mut s, 5.0, 400).0, None);
    assert_eq!(step(&mut s, 0.4, 1).0, None);
    assert_eq!(step(&mut s, 5.0, 450).0, None);
    assert_eq!(s.phase(), Phase::Watching);
    // a break resets the timer: from here 0.5 s of an unbroken run is needed (fires on the
    // 501st sample above, 0.5 s after the first)
    assert_eq!(step(&mut s, 0.4, 1).0, None);
    assert_eq!(step(&mut s, 5.0, 500).0, None);
    let (fired, tf) = step(&mut s, 5.0, 1);
    assert_eq!(fired, Some(Trigger::NormalForce { effector: 1 }));
    assert!(matches!(s.phase(), Phase::Releasing { t, .. } if t == tf));
    // releasing: ends once no tip has touched for the settle time (1 s)
    for k in 0..1000 {
        s.update(&Inputs { t: tf + 1e-3 * (k + 1) as f64, touching: false, ..pressing(0.0, 0.0) });
    }
    assert!(s.releasing());
    s.update(&Inputs { t: tf + 1.001 + 1e-9, touching: false, ..pressing(0.0, 0.0) });
    assert!(matches!(s.phase(), Phase::Released { separated: true, .. }), "{:?}", s.phase());
}

#[test]
fn release_times_out_when_a_tip_keeps_touching() {
    let p = SupervisorParams { normal_force_time: 0.01, ..Default::default() };
    let mut s = Supervisor::new(p, 0.4, [-0.1, 0.1], [0.05, 0.35]);
    let mut fired_at = None;
    for k in 0..100 {
        let t = 1e-3 * k as f64;
        if s.update(&pressing(t, 10.0)).is_some() {
            fired_at = Some(t);
        }
    }
    let tf = fired_at.expect("fires after 10 ms");
    assert!((tf - 0.01).abs() < 1e-9, "{tf}");
    // still touching: released (not separated) at max_release_time
    s.update(&pressing(tf + p.max_release_time - 1e-6, 10.0));
    assert!(s.releasing());
    s.update(&pressing(tf + p.max_release_time, 10.0));
    assert!(matches!(s.phase(), Phase::Released { separated: false, .. }), "{:?}", s.phase());
}

#[test]
fn nothing_is_watched_before_first_contact() {
    // the drive at its end and a huge force, but no tip touching: no trigger
    let mut s = Supervisor::new(SupervisorParams::default(), 0.4, [-0.1, 0.1], [0.05, 0.35]);
    for k in 0..5000 {
        let x = Inputs { touching: false, xc: [0.05; 2], ..pressing(1e-3 * k as f64, 100.0) };
        assert_eq!(s.update(&x), None);
    }
}

#[test]
fn bad_supervisor_fields_are_located_errors() {
    for (set, field) in [
        ("supervisor.normal_force_factor=0", "supervisor.normal_force_factor"),
        ("supervisor.drift=-1", "supervisor.drift"),
        ("supervisor.saturation_time=0", "supervisor.saturation_time"),
        ("supervisor.backoff_speed=0", "supervisor.backoff_speed"),
        ("supervisor.settle_time=30", "supervisor.settle_time"),
        ("supervisor.enabled=3", "supervisor.enabled"),
        ("supervisor.nonsense=1", "supervisor"),
    ] {
        let e = Scenario::builtin("sim2_ppasmc", &[set]).expect_err(set).to_string();
        assert!(e.contains(field), "{set}: {e}");
    }
}

/// The four cases of `sweeps/robustness_spins.toml` that diverged at the 5 ms default step
/// before rough grips were stepped finer (`docs/control.md` §7): a cube tumbling at about
/// 20 deg/s strikes the hands, the supervisor releases it, and the impacts go on while the hands
/// back off. Each must end released, the tips separated, not diverged. Measured at the commit
/// of this test: releases at 2.29 s (non-tip contact), 2.60 s (normal force), 4.10 s and
/// 5.64 s (non-tip contact); without the finer steps all four diverged (the first with a NaN
/// configuration at 6.3 s).
#[test]
fn violent_releases_do_not_diverge_at_the_default_step() {
    for omega in [
        [-19.88617087320463, 3.8785798089139303, -8.26775348075318],
        [-19.529278370291113, 9.102062522525866, 4.160375343357822],
        [-0.43481699904160453, 19.887860760828364, 12.88271760728385],
        [-3.84303259498785, -20.196668482859018, 9.050458047851732],
    ] {
        let w = format!("target.omega_deg=[{}, {}, {}]", omega[0], omega[1], omega[2]);
        let sc = Scenario::builtin("sim2_ppasmc", &["duration=60", "stop_omega_deg=1.0", w.as_str()]).unwrap();
        assert_eq!(sc.dt, Scenario::default().dt);
        let mut sim = Simulation::new(sc).unwrap();
        let mut rec = Recorder::new(&sim);
        let stop = sim.run(&mut rec, |_| {});
        match stop {
            Ok(StopReason::Released { separated, .. }) => assert!(separated, "{omega:?}: {stop:?}"),
            other => panic!("{omega:?}: expected a release, got {other:?}"),
        }
    }
}

/// While the funnel clamps (PPASMC with a 1 % margin: clamps from first contact until the
/// clamp-rate trigger releases the grip), `bdf_steady` keeps to steps of `dt`: a coarse step
/// needs a step without a clamp before it. Over the clamping stretch (first contact to the
/// release, 2 s) coarse steps cover under a tenth of the time: measured none, and 0.58 s
/// without that condition.
#[test]
fn funnel_clamps_keep_bdf_steady_to_fine_steps() {
    struct Log(Vec<(f64, u64, bool)>);
    impl detumble::sim::Observer for Log {
        fn observe(&mut self, sim: &Simulation) {
            self.0.push((sim.t(), sim.coarse_steps(), sim.records().iter().any(|r| r.in_contact)));
        }
    }
    let mut sim = Simulation::new(short(30.0, &["control.law.funnel.margin=0.01"])).unwrap();
    let mut log = Log(Vec::new());
    let stop = sim.run(&mut log, |_| {}).unwrap();
    let StopReason::Released { reason: Trigger::ClampRate { .. }, t: released, .. } = stop else {
        panic!("expected a clamp-rate release, got {stop:?}")
    };
    let first = *log.0.iter().find(|r| r.2).expect("contact");
    let at_release = log.0.iter().find(|r| r.0 >= released - 1e-9).expect("the release").1;
    let covered = 2.0 * (at_release - first.1) as f64 * sim.scenario().dt;
    let stretch = released - first.0;
    eprintln!("coarse steps cover {covered} s of {stretch} s of clamping");
    assert!(stretch > 1.0, "clamping for {stretch} s only");
    assert!(covered < 0.1 * stretch, "coarse steps cover {covered} s of {stretch} s of clamping");
}
