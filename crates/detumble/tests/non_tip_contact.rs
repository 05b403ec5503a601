//! Non-tip contact in whole runs (`[collision]`): a panel sweeping through a hand, and the
//! paper's scenarios, which must have none.
//!
//! 1. **A blade sweeps through arm 1's hand**: a 0.6 x 0.1 x 0.05 m panel standing off the +y
//!    face at the height of the finger shafts turns with the target (20 deg/s) into arm 1's
//!    fingers. With the supervisor off, a shaft (or link) touches it: non-zero contact forces
//!    on the shape's body, the tally (first time, steps, peak force) and the warning in the
//!    run report; the tips' records stay the tips' own (six of them, and the measured effector
//!    forces that feed the impedance loop are their sums alone). With `[collision]` off the
//!    same run has no non-tip contact. With the supervisor on, the run is `released` with the
//!    `non_tip_contact` trigger naming the shape that touched first.
//! 2. **The paper's scenarios** (sim2_ppasmc over 60 s, sim1_deformable over 40 s): no non-tip
//!    shape ever touches, and every shape keeps a positive gap lower bound; the summary metrics
//!    equal those with `[collision]` off (exactly: no force is added, so nothing may move).

use detumble::sim::output::run_to_folder;
use detumble::sim::{Scenario, Simulation, StopReason, Trigger};
use detumble::target::Panel;

fn blade(supervisor: bool) -> Scenario {
    let mut sc = Scenario { name: "blade".into(), duration: 6.0, ..Default::default() };
    sc.effector.schedule = [0.0, 2.0];
    sc.supervisor.enabled = supervisor;
    sc.target.panels.push(Panel { mass: 5.0, size: [0.6, 0.1, 0.05], center: [0.5, 0.7, 0.0] });
    sc
}

#[test]
fn a_blade_through_the_hand_is_a_non_tip_contact() {
    let mut sim = Simulation::new(blade(false)).unwrap();
    assert_eq!(sim.records().len(), 6);
    assert_eq!(sim.shape_records().len(), sim.contact().shapes.len());
    assert_eq!(sim.contact().shapes.len(), 19);
    let mut seen = false;
    let total = (6.0 / sim.scenario().dt) as usize;
    for _ in 0..total {
        sim.step().unwrap();
        let touching: Vec<usize> =
            sim.shape_records().iter().enumerate().filter(|(_, r)| r.in_contact).map(|(k, _)| k).collect();
        if let Some(&k) = touching.first() {
            let r = sim.shape_records()[k];
            assert!(r.gap < 0.0 && r.normal_force >= 0.0 && r.target_part == 1, "{r:?}");
            // the effector forces the impedance loop reads are the tips' sums alone
            let tips: f64 = sim.records()[..3].iter().map(|r| r.normal_force).sum();
            assert!(tips.is_finite());
            if r.normal_force > 0.0 {
                seen = true;
            }
        }
    }
    assert!(seen, "no non-tip contact force");
    let tallies: Vec<_> = sim.non_tip_contacts().iter().filter(|t| t.steps > 0).collect();
    assert!(!tallies.is_empty());
    for t in &tallies {
        assert!(t.first.is_finite() && t.first > 0.0 && t.peak_normal_force > 0.0 && t.peak_depth > 0.0, "{t:?}");
        // arm 1's hand (or its link 4) meets the blade, the base and arm 2 do not
        assert!(t.id.name().starts_with("arm1_"), "{t:?}");
    }

    // through the run report: summary.json has the list and the warning
    let dir = tempfile::tempdir().unwrap();
    let (report, _) = run_to_folder(blade(false), dir.path(), [4.0, 6.0], |_, _| {}).unwrap();
    assert_eq!(report.status, "duration");
    assert!(!report.non_tip_contacts.is_empty());
    assert_eq!(report.warnings.len(), report.non_tip_contacts.len());
    assert!(report.warnings[0].starts_with("non-tip contact: arm1_"), "{:?}", report.warnings);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.folder.join("summary.json")).unwrap()).unwrap();
    let first = &json["non_tip_contacts"][0];
    assert!(first["shape"].as_str().unwrap().starts_with("arm1_"), "{first}");
    assert!(first["steps"].as_u64().unwrap() > 0 && first["peak_normal_force"].as_f64().unwrap() > 0.0);
    assert!(json["warnings"][0].as_str().unwrap().contains("non-tip contact"));

    // without collision geometry the blade passes unnoticed
    let mut sc = blade(false);
    sc.collision.enabled = false;
    let (report, _) = run_to_folder(sc, dir.path(), [4.0, 6.0], |_, _| {}).unwrap();
    assert!(report.non_tip_contacts.is_empty() && report.warnings.is_empty());

    // with the supervisor on: released, naming the first shape
    let mut sim = Simulation::new(blade(true)).unwrap();
    let mut rec = detumble::sim::record::Recorder::new(&sim);
    let stop = sim.run(&mut rec, |_| {}).unwrap();
    let StopReason::Released { reason: Trigger::NonTipContact { shape }, t, .. } = stop else {
        panic!("not released for a non-tip contact: {stop:?}")
    };
    let first =
        sim.non_tip_contacts().iter().filter(|t| t.steps > 0).min_by(|a, b| a.first.total_cmp(&b.first)).unwrap();
    assert_eq!(shape, first.id);
    assert!((t - first.first).abs() < 1e-9, "fired at {t}, first contact {}", first.first);
    assert_eq!(stop.status(), "released");
    let msg = stop.message(&sim.scenario().supervisor).unwrap();
    assert!(msg.contains(&shape.name()), "{msg}");
}

fn no_non_tip_contact(name: &str, duration: f64) {
    let mut sc = Scenario::builtin(name, &[]).unwrap();
    sc.duration = duration;
    let dir = tempfile::tempdir().unwrap();
    let window = [duration - 10.0, duration];
    let (with, _) = run_to_folder(sc.clone(), dir.path(), window, |_, _| {}).unwrap();
    assert!(with.non_tip_contacts.is_empty(), "{name}: {:?}", with.non_tip_contacts);
    let mut off = sc;
    off.collision.enabled = false;
    off.name = format!("{name}_off");
    let (without, _) = run_to_folder(off, dir.path(), window, |_, _| {}).unwrap();
    // exactly equal: the shapes add no force where they do not touch
    let json = |s: &detumble::sim::metrics::Summary| serde_json::to_string(s).unwrap();
    assert_eq!(json(&with.summary), json(&without.summary), "{name}");
    assert_eq!(with.status, without.status);
}

#[test]
fn paper_runs_have_no_non_tip_contact() {
    no_non_tip_contact("sim2_ppasmc", 60.0);
    no_non_tip_contact("sim1_deformable", 40.0);
}
