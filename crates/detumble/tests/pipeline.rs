//! Records on a second thread (`Simulation::run_while_pipelined`, `sim/pipeline.rs`): the
//! observer sees exactly what the serial `Simulation::run_while` shows it. Each case runs both
//! ways and compares every recorded column and the report's replay frames bit for bit, the stop
//! reason or error, and (when the run ends normally) the final state at full precision, which
//! any difference on the way would reach.
//!
//! The cases cover what the shadow simulation on the second thread must reproduce: contact
//! with each built-in controller (the computed-torque one reads the dynamics) under the
//! default `bdf_steady` with its coarse steps (whose count each record point compares), funnel clamps
//! (whose counters the record evaluation advances and the serial step puts back), a supervisor
//! release (its plan is copied to the shadow), a non-tip contact (rough steps of ROS2 substeps,
//! the shapes' tallies), a divergence (the error and the records up to it), and the cases that
//! fall back to the serial loop (full-pose following, a sampled integrator).

use detumble::control::reference::Following;
use detumble::control::{ControlLaw, ControllerKind};
use detumble::sim::record::Recorder;
use detumble::sim::{Observer, Scenario, SimError, Simulation, StopReason};
use detumble::target::Panel;

/// A recorder, plus what an observer can read that the recorder does not record: the whole
/// state, the non-tip shapes' records and tallies, the supervisor, the sliding variables
/// (each record point's as one line of exact `Debug` output).
struct Probe {
    rec: Recorder,
    seen: Vec<String>,
}

impl Observer for Probe {
    fn observe(&mut self, sim: &Simulation) {
        self.rec.observe(sim);
        let sliding: Vec<&[f64]> = (0..2).map(|a| sim.controller(a).sliding()).collect();
        self.seen.push(format!(
            "{} {:?} {:?} {:?} {:?} {:?} {:?}",
            sim.coarse_steps(),
            sim.state(),
            sim.shape_records(),
            sim.non_tip_contacts(),
            sim.supervisor(),
            sliding,
            sim.base_hold_wrench_world(),
        ));
    }
}

/// The default scenario with the drive schedule moved to [0, 2] s (contact from about 2.5 s).
fn short(kind: ControllerKind, duration: f64) -> Scenario {
    let mut sc = Scenario { duration, ..Default::default() };
    sc.control.law = ControlLaw::default_for(kind);
    sc.effector.schedule = [0.0, 2.0];
    sc
}

/// One way of running: the result, the records, the final state (robot q, v; target q, v).
type Outcome = (Result<Option<StopReason>, SimError>, Recorder, Vec<f64>);

fn run(sc: &Scenario, pipelined: bool) -> (Outcome, Vec<String>) {
    let mut sim = Simulation::new(sc.clone()).expect("valid scenario");
    let mut p = Probe { rec: Recorder::new(&sim).with_replay(&sim, 20.0), seen: Vec::new() };
    let r = if pipelined { sim.run_while_pipelined(&mut p, |_| true) } else { sim.run_while(&mut p, |_| true) };
    let state = [sim.q(), sim.v(), &sim.target_q()[..], &sim.target_v()[..]].concat();
    ((r, p.rec, state), p.seen)
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Runs `sc` both ways and asserts the outcomes are the same; returns the serial one.
fn same_both_ways(what: &str, sc: &Scenario, expect_pipelined: bool) -> Outcome {
    let sim = Simulation::new(sc.clone()).unwrap();
    assert_eq!(sim.records_pipelined(), expect_pipelined, "{what}: records_pipelined");
    let ((ra, a, sa), seen_a) = run(sc, false);
    let ((rb, b, sb), seen_b) = run(sc, true);
    for (k, (x, y)) in seen_a.iter().zip(&seen_b).enumerate() {
        // (not assert_eq: the lines are long)
        assert!(x == y, "{what}: what the observer saw at record {k} differs:\n{x}\n{y}");
    }
    assert_eq!(format!("{ra:?}"), format!("{rb:?}"), "{what}: stop or error");
    assert!(a.len() > 10, "{what}: {} records", a.len());
    assert_eq!(a.len(), b.len(), "{what}: number of records");
    for (k, (ca, cb)) in a.columns.iter().zip(&b.columns).enumerate() {
        assert_eq!(bits(&ca.to_f64()), bits(&cb.to_f64()), "{what}: column {}", a.channels[k].name);
    }
    let (fa, fb) = (a.replay.as_ref().unwrap(), b.replay.as_ref().unwrap());
    assert_eq!(fa.len(), fb.len(), "{what}: replay frames");
    for k in 0..fa.len() {
        let same = fa.frame(k).iter().zip(fb.frame(k)).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{what}: replay frame {k}");
    }
    // after an error the pipelined main thread may have stepped on past it (documented)
    if ra.is_ok() {
        assert_eq!(bits(&sa), bits(&sb), "{what}: final state");
    }
    (ra, a, sa)
}

fn any_contact(rec: &Recorder) -> bool {
    rec.column("tip1_gap").unwrap().iter().any(|g| *g < 0.0)
}

#[test]
fn each_controller_with_contact_records_the_same() {
    struct Nothing;
    impl Observer for Nothing {
        fn observe(&mut self, _: &Simulation) {}
    }
    for kind in [ControllerKind::Smc, ControllerKind::Ppasmc, ControllerKind::ComputedTorque] {
        let (r, rec, _) = same_both_ways(&format!("{kind:?}"), &short(kind, 8.0), true);
        assert_eq!(r.unwrap(), Some(StopReason::Duration));
        assert!(any_contact(&rec), "{kind:?}: the comparison covers contact");
        // and the default's coarse steps (their count is in each record's line above)
        let mut sim = Simulation::new(short(kind, 8.0)).unwrap();
        sim.run(&mut Nothing, |_| {}).unwrap();
        assert!(sim.coarse_steps() > 100, "{kind:?}: {} coarse steps", sim.coarse_steps());
    }
}

#[test]
fn funnel_clamps_and_a_release_record_the_same() {
    // a clamp margin of 1 % of the funnel: hundreds of clamp events per second after contact,
    // released by the clamp-rate trigger (as in `supervisor.rs`)
    let sc = Scenario::builtin(
        "sim2_ppasmc",
        &["effector.schedule=[0.0, 5.0]", "duration=20", "control.law.funnel.margin=0.01"],
    )
    .unwrap();
    let (r, rec, _) = same_both_ways("clamps", &sc, true);
    assert!(matches!(r.unwrap(), Some(StopReason::Released { .. })), "the case reaches a release");
    let clamps = rec.column("arm1_clamp_events").unwrap();
    assert!(clamps.last().is_some_and(|c| *c > 0.0), "the case has clamp events");
}

#[test]
fn a_non_tip_contact_records_the_same() {
    // a panel turning into arm 1's fingers (as in `non_tip_contact.rs`), supervisor off and on
    for supervisor in [false, true] {
        let mut sc = Scenario { duration: 6.0, ..Default::default() };
        sc.effector.schedule = [0.0, 2.0];
        sc.supervisor.enabled = supervisor;
        sc.target.panels.push(Panel { mass: 5.0, size: [0.6, 0.1, 0.05], center: [0.5, 0.7, 0.0] });
        let (r, _, _) = same_both_ways(&format!("blade, supervisor {supervisor}"), &sc, true);
        assert_eq!(matches!(r.unwrap(), Some(StopReason::Released { .. })), supervisor);
    }
}

#[test]
fn a_divergence_stops_both_ways_with_the_same_error_and_records() {
    // an absurd contact stiffness blows the contact force up at first touch
    let mut sc = short(ControllerKind::Smc, 10.0);
    sc.contact.normal = detumble::contact::NormalLaw::Linear { stiffness: 1e14, damping: 0.0 };
    let (r, rec, _) = same_both_ways("divergence", &sc, true);
    assert!(r.is_err(), "the case diverges");
    assert!(rec.len() > 100);
}

#[test]
fn an_interrupted_run_records_the_same() {
    let sc = short(ControllerKind::Ppasmc, 8.0);
    let outcome = |pipelined: bool| {
        let mut sim = Simulation::new(sc.clone()).unwrap();
        let mut rec = Recorder::new(&sim);
        let stop = |t: f64| t < 4.0;
        let r = if pipelined { sim.run_while_pipelined(&mut rec, stop) } else { sim.run_while(&mut rec, stop) };
        (r.unwrap(), sim.t(), bits(&rec.column("omega_y").unwrap()), bits(&rec.column("tip2_Fn").unwrap()))
    };
    let (a, b) = (outcome(false), outcome(true));
    assert_eq!(a.0, None, "stopped by progress");
    assert_eq!(a, b);
}

#[test]
fn full_pose_following_and_sampled_integrators_run_serially() {
    let mut full = short(ControllerKind::Smc, 3.0);
    full.control.following = Following::Full;
    assert!(same_both_ways("full-pose following", &full, false).0.is_ok());
    let mut rk4 = short(ControllerKind::Smc, 3.0);
    rk4.integrator = detumble::sim::IntegratorKind::Rk4;
    rk4.dt = 1e-3;
    assert!(same_both_ways("rk4", &rk4, false).0.is_ok());
}
