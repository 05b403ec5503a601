//! The simulation's hot loop allocates nothing after set-up: a counting global allocator around
//! `Simulation::step` (the three controllers, contact active, all three following modes) and
//! `Recorder::push` (columns and the report's replay frames preallocated for the run), and a
//! run with its records on a second thread. One test per binary: the counter is global.

use detumble::control::reference::Following;
use detumble::sim::record::Recorder;
use detumble::sim::{ControllerKind, Scenario, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_and_recording_allocate_nothing() {
    for (kind, following) in [
        (ControllerKind::Smc, Following::Orientation),
        (ControllerKind::Ppasmc, Following::Orientation),
        (ControllerKind::Smc, Following::Full),
        (ControllerKind::Ppasmc, Following::None),
        (ControllerKind::ComputedTorque, Following::Orientation),
    ] {
        let mut sc = Scenario::default();
        sc.control.law = detumble::control::ControlLaw::default_for(kind);
        sc.control.following = following;
        sc.duration = 30.0;
        sc.effector.schedule = [0.0, 2.0];
        let steps_per_s = (1.0 / sc.dt).round() as usize;
        let mut sim = Simulation::new(sc).unwrap();
        // with the report's replay poses too (preallocated for the run like the columns)
        let mut rec = Recorder::new(&sim).with_replay(&sim, 40.0);
        // warm up to contact: 6 s, then on to the next step with a tip touching (the tips
        // bounce under full following, whose bounce times move with the last bit of the
        // arithmetic: a 1e-9 change of the target's spin moves the first touch by 2 s)
        for _ in 0..6 * steps_per_s {
            sim.step().unwrap();
        }
        for _ in 0..20 * steps_per_s {
            if sim.records().iter().any(|r| r.in_contact) {
                break;
            }
            sim.step().unwrap();
        }
        assert!(sim.records().iter().any(|r| r.in_contact), "{kind:?}/{following:?}: no contact within 26 s");
        let before = ALLOCS.load(Ordering::SeqCst);
        for k in 0..500 {
            if k % 10 == 0 {
                sim.step_recording(Some(&mut rec)).unwrap();
            } else {
                sim.step().unwrap();
            }
        }
        let n = ALLOCS.load(Ordering::SeqCst) - before;
        assert_eq!(n, 0, "{kind:?}/{following:?}: {n} allocations in 500 steps");
        assert!(rec.replay.as_ref().is_some_and(|r| r.len() >= 2), "replay frames were recorded");
    }
    // the supervisor's trigger and release phase: a 0.5 F_pr threshold held for 0.5 s fires
    // within 2 s of first contact; measured from first contact through the trigger into the
    // release (both effectors, the full-pose and the joint-space back-off)
    for (following, deformable) in
        [(Following::Orientation, true), (Following::Full, true), (Following::Orientation, false)]
    {
        let mut sc = Scenario::default();
        sc.control.following = following;
        sc.effector.deformable = deformable;
        sc.duration = 20.0;
        sc.effector.schedule = [0.0, 2.0];
        sc.supervisor.normal_force_factor = 0.5;
        let mut sim = Simulation::new(sc).unwrap();
        let mut rec = Recorder::new(&sim);
        while !sim.records().iter().any(|r| r.gap < 0.0) {
            sim.step().unwrap();
        }
        let before = ALLOCS.load(Ordering::SeqCst);
        for k in 0..3000 {
            if k % 10 == 0 {
                sim.step_recording(Some(&mut rec)).unwrap();
            } else {
                sim.step().unwrap();
            }
        }
        let n = ALLOCS.load(Ordering::SeqCst) - before;
        assert!(
            !matches!(sim.supervisor().phase(), detumble::sim::supervisor::Phase::Watching),
            "{following:?}/{deformable}: the supervisor did not fire"
        );
        assert_eq!(n, 0, "{following:?}/{deformable}: {n} allocations through the trigger and release");
    }
    // non-tip contact (`[collision]`): a blade on the target sweeps through arm 1's fingers
    // (tests/non_tip_contact.rs); measured through the shapes' narrow phase, their forces and
    // tallies, and the supervisor's non-tip trigger and release
    for supervisor in [false, true] {
        let mut sc = Scenario { duration: 6.0, ..Default::default() };
        sc.effector.schedule = [0.0, 2.0];
        sc.supervisor.enabled = supervisor;
        sc.target.panels.push(detumble::target::Panel { mass: 5.0, size: [0.6, 0.1, 0.05], center: [0.5, 0.7, 0.0] });
        let mut sim = Simulation::new(sc).unwrap();
        let mut rec = Recorder::new(&sim);
        for _ in 0..1500 {
            sim.step().unwrap();
        }
        let before = ALLOCS.load(Ordering::SeqCst);
        for k in 0..2000 {
            if k % 10 == 0 {
                sim.step_recording(Some(&mut rec)).unwrap();
            } else {
                sim.step().unwrap();
            }
        }
        let n = ALLOCS.load(Ordering::SeqCst) - before;
        assert!(sim.non_tip_contacts().iter().any(|t| t.steps > 0), "supervisor {supervisor}: no non-tip contact");
        if supervisor {
            assert!(
                !matches!(sim.supervisor().phase(), detumble::sim::supervisor::Phase::Watching),
                "the non-tip trigger did not fire"
            );
        }
        assert_eq!(n, 0, "non-tip contact (supervisor {supervisor}): {n} allocations");
    }
    // records on a second thread (`Simulation::run_while_pipelined`), with the run loop's
    // coarse steps: counted on both threads (the counter is global) between the records at 6 s
    // and 16 s, with contact from ~2.5 s (the threads' set-up and their first waits come before)
    for kind in [ControllerKind::Ppasmc, ControllerKind::ComputedTorque] {
        let mut sc = Scenario::default();
        sc.control.law = detumble::control::ControlLaw::default_for(kind);
        sc.duration = 18.0;
        sc.effector.schedule = [0.0, 2.0];
        let mut sim = Simulation::new(sc).unwrap();
        assert!(sim.records_pipelined());
        let mut rec = Recorder::new(&sim).with_replay(&sim, 40.0);
        let (mut before, mut after) = (None, None);
        sim.run_while_pipelined(&mut rec, |t| {
            if t >= 6.0 && before.is_none() {
                before = Some(ALLOCS.load(Ordering::SeqCst));
            }
            if t >= 16.0 && after.is_none() {
                after = Some(ALLOCS.load(Ordering::SeqCst));
            }
            true
        })
        .unwrap();
        let n = after.unwrap() - before.unwrap();
        assert!(rec.column("tip1_gap").unwrap().iter().any(|g| *g < 0.0), "{kind:?}: no contact");
        // the default `bdf_steady` took its coarse steps in the grip (10 ms each: > 5 of 10 s)
        assert!(sim.coarse_steps() > 500, "{kind:?}: {} coarse steps", sim.coarse_steps());
        assert_eq!(n, 0, "{kind:?}, records pipelined: {n} allocations in 10 s");
    }
}
