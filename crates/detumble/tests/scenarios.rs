//! Snapshots of the summary of a short run of every built-in scenario (insta): any change of
//! physics, control or metrics that moves a number shows up as a reviewed snapshot diff. Runs
//! are 30 s with the drive schedule moved to [0, 5] s (contact from ~5 s); values are rounded to
//! 6 significant digits so the snapshot records behaviour, not the last bits of round-off
//! (the runs themselves are bit-reproducible: `simulation.rs`).

use detumble::sim::builtin::BUILTIN;
use detumble::sim::output::parse_scenario;
use detumble::sim::record::Recorder;
use detumble::sim::{metrics, Simulation};

fn round(v: serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Number(n) => {
            let x = n.as_f64().unwrap_or(0.0);
            if x == 0.0 || !x.is_finite() {
                serde_json::json!(x)
            } else {
                let d = 6 - 1 - x.abs().log10().floor() as i32;
                let p = 10f64.powi(d);
                serde_json::json!((x * p).round() / p)
            }
        }
        serde_json::Value::Array(a) => serde_json::Value::Array(a.into_iter().map(round).collect()),
        serde_json::Value::Object(o) => serde_json::Value::Object(o.into_iter().map(|(k, v)| (k, round(v))).collect()),
        other => other,
    }
}

#[test]
fn builtin_scenarios_short_runs() {
    for b in BUILTIN {
        let sc =
            parse_scenario(b.toml, b.name, &["duration=30".into(), "effector.schedule=[0.0, 5.0]".into()]).unwrap();
        let mut sim = Simulation::new(sc).unwrap();
        let mut rec = Recorder::new(&sim);
        let r = sim.run(&mut rec, |_| {});
        assert!(r.is_ok(), "{}: {r:?}", b.name);
        let s = metrics::summarize(&rec, [20.0, 30.0]).unwrap();
        let v = round(serde_json::to_value(&s).unwrap());
        insta::assert_json_snapshot!(b.name, v);
    }
}
