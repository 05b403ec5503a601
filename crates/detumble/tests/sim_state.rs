//! The simulation state as one value (`Simulation::state` / `set_state`) and the external
//! controller hook (`Simulation::set_external_controller`).
//!
//! Every comparison is bitwise: the same arithmetic in the same order must give the same
//! numbers, so there is no tolerance to justify. Runs are short (drive schedule moved to
//! [0, 2] s: contact from about 2.5 s), and every one checks that contact happened, so the
//! contact memory and the impedance loop are part of what is restored.

use detumble::control::SmcGains;
use detumble::sim::scenario::BetaEstimate;
use detumble::sim::{
    ControllerKind, ExternalController, IntegratorKind, Observation, Scenario, SimError, SimState, Simulation,
};

fn short(kind: ControllerKind, integrator: IntegratorKind) -> Scenario {
    let mut sc = Scenario::default();
    sc.control.law = detumble::control::ControlLaw::default_for(kind);
    sc.integrator = integrator;
    // the step a scenario file that names this integrator gets
    sc.dt = integrator.default_dt(sc.control.dt);
    if !integrator.is_continuous() {
        // a sampled (zero-order-hold) controller needs the apparent-inertia estimate
        sc.control.beta_estimate = BetaEstimate::Apparent;
    }
    sc.duration = 6.0;
    sc.effector.schedule = [0.0, 2.0];
    sc
}

fn steps(sim: &mut Simulation, n: u64) {
    for _ in 0..n {
        sim.step().expect("no divergence");
    }
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The parts of a state compared bitwise (NaN-safe).
fn fingerprint(s: &SimState) -> Vec<u64> {
    let mut out = bits(&s.q);
    out.extend(bits(&s.v));
    out.extend(bits(&s.qt));
    out.extend(bits(&s.vt));
    for a in &s.arms {
        out.extend(bits(&a.impedance));
        out.extend(bits(&[a.force_filtered, a.force_rate]));
        out.extend(bits(&a.controller));
        out.extend(bits(&a.command));
        out.extend(bits(a.reference.as_flattened()));
        out.extend(bits(&a.error));
        out.extend(bits(&a.full_ref));
        out.push(a.clamp_events);
    }
    out.extend(bits(&s.memory.impact_speed));
    for d in s.memory.deflection.iter().chain(&s.memory.deflection_rate) {
        out.extend(bits(d.as_slice()));
    }
    out.push(s.contact_mask);
    out.push(s.steps);
    out
}

#[test]
fn state_round_trips_and_restored_runs_are_identical() {
    for integrator in [IntegratorKind::Rk4, IntegratorKind::Bdf2] {
        for kind in [ControllerKind::Smc, ControllerKind::Ppasmc] {
            let sc = short(kind, integrator);
            let mut a = Simulation::new(sc.clone()).unwrap();
            // 3 s: contact made, with contact memory and impedance adjustment under way
            let mut touched = false;
            for _ in 0..3000 {
                a.step().unwrap();
                touched |= a.records().iter().any(|r| r.in_contact);
            }
            assert!(touched, "{integrator:?} {kind:?}: no contact by 3 s");
            let s = a.state();
            // state -> set_state -> state is exact
            let mut b = Simulation::new(sc.clone()).unwrap();
            b.set_state(&s).unwrap();
            assert_eq!(b.state(), s);
            // run on from the taken state ...
            steps(&mut a, 500);
            let a1 = a.state();
            // ... and from the restored one
            steps(&mut b, 500);
            let b1 = b.state();
            if !integrator.is_continuous() {
                // no multistep history: the restored run is the original one
                assert_eq!(fingerprint(&a1), fingerprint(&b1), "{integrator:?} {kind:?}");
            } else {
                // bdf2 restarts its history: close, not identical (second-order error per restart)
                let dv = a1.v.iter().zip(&b1.v).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                assert!(dv < 1e-3, "{integrator:?} {kind:?}: restored run drifted by {dv}");
            }
            // restore the original sim to the taken state and run again: identical to `b`
            a.set_state(&s).unwrap();
            steps(&mut a, 500);
            assert_eq!(fingerprint(&a.state()), fingerprint(&b1), "{integrator:?} {kind:?}: restore not repeatable");
        }
    }
}

#[test]
fn bad_states_are_rejected_and_leave_the_simulation_unchanged() {
    let mut sim = Simulation::new(short(ControllerKind::Ppasmc, IntegratorKind::Rk4)).unwrap();
    steps(&mut sim, 10);
    let good = sim.state();
    let mut s = good.clone();
    s.q.pop();
    assert!(matches!(sim.set_state(&s), Err(detumble::Error::DimensionMismatch { .. })));
    let mut s = good.clone();
    s.vt[2] = f64::NAN;
    assert!(matches!(sim.set_state(&s), Err(detumble::Error::NonFinite { .. })));
    let mut s = good.clone();
    s.arms[1].controller.push(1.0);
    assert!(sim.set_state(&s).is_err());
    let mut s = good.clone();
    s.t += 1.0;
    assert!(matches!(sim.set_state(&s), Err(detumble::Error::InvalidParameter { .. })));
    assert_eq!(sim.state(), good);
}

/// The built-in SMC's law, applied by the external hook to what it observes.
struct SmcAgain {
    arm: SmcGains,
    claw: SmcGains,
    calls: usize,
}

impl ExternalController for SmcAgain {
    fn command(&mut self, obs: &Observation, out: &mut [[f64; 8]; 2]) -> Result<(), String> {
        self.calls += 1;
        for a in 0..2 {
            for k in 0..8 {
                let g = if k < 7 { &self.arm } else { &self.claw };
                let (e, ed, xrdd) = (obs.error[a][k], obs.error_rate[a][k], obs.reference[a][k][2]);
                // what the built-in gets: e = x_r - x, e_dot = x_r_dot - x_dot
                assert_eq!(e.to_bits(), (obs.reference[a][k][0] - obs.q[a][k]).to_bits());
                out[a][k] = g.law(obs.beta[a][k], e, ed, xrdd).0;
            }
        }
        Ok(())
    }
}

#[test]
fn an_external_smc_reproduces_the_built_in_one() {
    for integrator in [IntegratorKind::Rk4, IntegratorKind::SemiImplicitEuler] {
        let mut sc = short(ControllerKind::Smc, integrator);
        sc.duration = 4.0;
        sc.control.dt = 2e-3; // two plant steps per control period: the hold is exercised
        let detumble::control::ControlLaw::Smc(smc) = sc.control.law else { panic!("not smc") };
        let (arm, claw) = (smc.arm, smc.claw);
        let mut builtin = Simulation::new(sc.clone()).unwrap();
        let mut ext = Simulation::new(sc).unwrap();
        ext.set_external_controller(Some(Box::new(SmcAgain { arm, claw, calls: 0 }))).unwrap();
        assert!(ext.has_external_controller());
        let mut ra = detumble::sim::record::Recorder::new(&builtin);
        let mut rb = detumble::sim::record::Recorder::new(&ext);
        builtin.run(&mut ra, |_| {}).unwrap();
        ext.run(&mut rb, |_| {}).unwrap();
        assert!(ra.column("tip1_gap").unwrap().iter().any(|g| *g < 0.0), "no contact");
        for (k, (ca, cb)) in ra.columns.iter().zip(&rb.columns).enumerate() {
            assert_eq!(bits(&ca.to_f64()), bits(&cb.to_f64()), "{integrator:?}: channel {}", ra.channels[k].name);
        }
        // the records are float32 in part: the full-precision states must agree too
        assert_eq!(bits(builtin.q()), bits(ext.q()), "{integrator:?}: robot q");
        assert_eq!(bits(builtin.v()), bits(ext.v()), "{integrator:?}: robot v");
        assert_eq!(bits(&builtin.target_v()[..]), bits(&ext.target_v()[..]), "{integrator:?}: target v");
        let last = ext.observation().t;
        assert!((last - (ext.t() - 2e-3)).abs() < 1e-12, "last update at {last} s, one control period before the end");
    }
}

struct Failing;

impl ExternalController for Failing {
    fn command(&mut self, obs: &Observation, _out: &mut [[f64; 8]; 2]) -> Result<(), String> {
        if obs.t > 0.01 {
            Err("stop".into())
        } else {
            Ok(())
        }
    }
}

#[test]
fn external_controllers_need_a_sampled_integrator_and_their_errors_stop_the_step() {
    let mut sim = Simulation::new(short(ControllerKind::Smc, IntegratorKind::Bdf2)).unwrap();
    assert!(matches!(
        sim.set_external_controller(Some(Box::new(Failing))),
        Err(detumble::Error::InvalidParameter { ref field, .. }) if field == "integrator"
    ));
    let mut sim = Simulation::new(short(ControllerKind::Smc, IntegratorKind::Rk4)).unwrap();
    sim.set_external_controller(Some(Box::new(Failing))).unwrap();
    let err = (0..100).map(|_| sim.step()).find_map(|r| r.err()).expect("the controller's error");
    assert!(matches!(err, SimError::Controller { ref message, .. } if message == "stop"));
}
