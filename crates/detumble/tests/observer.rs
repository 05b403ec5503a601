//! The observer seam of the simulation: a custom [`Observer`] passed to `Simulation::run` sees
//! every record point (the times a [`Recorder`] records, bit for bit), and the metrics report a
//! missing channel as a typed error that names it instead of panicking.

use detumble::sim::record::Recorder;
use detumble::sim::{metrics, Observer, Scenario, Simulation};
use detumble::Error;

/// Counts its calls and keeps the simulated time [s] of each.
#[derive(Default)]
struct Times {
    calls: usize,
    t: Vec<f64>,
}

impl Observer for Times {
    fn observe(&mut self, sim: &Simulation) {
        self.calls += 1;
        self.t.push(sim.t());
    }
}

/// Forwards to a recorder and counts, to show observers compose.
struct Both<'a> {
    rec: &'a mut Recorder,
    times: Times,
}

impl Observer for Both<'_> {
    fn observe(&mut self, sim: &Simulation) {
        self.times.observe(sim);
        self.rec.observe(sim);
    }
}

fn short() -> Scenario {
    let mut sc = Scenario { duration: 1.0, ..Default::default() };
    sc.effector.schedule = [0.0, 0.5];
    sc
}

#[test]
fn a_custom_observer_sees_every_record_time() {
    let mut sim = Simulation::new(short()).unwrap();
    let mut times = Times::default();
    let mut progress = Vec::new();
    sim.run(&mut times, |t| progress.push(t)).unwrap();
    let record_dt = sim.scenario().record_dt;
    let expected = (sim.scenario().duration / record_dt).round() as usize;
    assert!(expected >= 10, "the run covers several records ({expected})");
    assert_eq!(times.calls, expected, "one call per record_dt");
    assert_eq!(times.t.len(), times.calls);
    for (k, t) in times.t.iter().enumerate() {
        assert!((t - k as f64 * record_dt).abs() < 1e-9, "record {k} at t = {t}");
    }
    // progress is called once per record, after it, with the time after the recorded step
    assert_eq!(progress.len(), times.calls);

    // the same run through a recorder records exactly those times
    let mut sim = Simulation::new(short()).unwrap();
    let mut rec = Recorder::new(&sim);
    let mut both = Both { rec: &mut rec, times: Times::default() };
    sim.run(&mut both, |_| {}).unwrap();
    let seen = both.times.t;
    let recorded = rec.column("t").unwrap();
    assert_eq!(recorded.len(), times.calls);
    assert!(recorded.iter().zip(&times.t).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(seen.iter().zip(&times.t).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn channels_are_a_table_of_names_and_units() {
    let sim = Simulation::new(short()).unwrap();
    let rec = Recorder::new(&sim);
    assert_eq!(rec.channels.len(), rec.columns.len());
    let w = rec.channels.iter().find(|c| c.name == "omega_y").unwrap();
    assert_eq!((w.unit, w.heading().as_str()), ("deg/s", "omega_y [deg/s]"));
    assert_eq!(rec.channels[0].heading(), "t [s]");
    // a channel is found by its name or its heading, not by a wrong unit
    assert_eq!(rec.index("torque_y"), rec.index("torque_y [N m]"));
    assert!(rec.index("torque_y").is_some());
    assert_eq!(rec.index("torque_y [N]"), None);
    assert_eq!(rec.index("torque"), None);
}

#[test]
fn summarize_names_a_missing_channel() {
    let mut sim = Simulation::new(short()).unwrap();
    let mut rec = Recorder::new(&sim);
    sim.run(&mut rec, |_| {}).unwrap();
    assert!(metrics::summarize(&rec, [0.5, 1.0]).is_ok());
    for missing in ["torque_y", "tip1_center_distance", "arm2_clamp_events"] {
        let mut r = Recorder::new(&sim);
        let k = r.index(missing).unwrap();
        r.channels.remove(k);
        r.columns.remove(k);
        match metrics::summarize(&r, [0.5, 1.0]) {
            Err(e @ Error::InvalidParameter { .. }) => {
                assert!(e.to_string().contains(&format!("'{missing}'")), "{missing}: {e}");
            }
            other => panic!("{missing}: expected a missing-channel error, got {other:?}"),
        }
    }
}
