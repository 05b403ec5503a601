//! The change of the Table 5 metrics between two runs of a built-in scenario, in a window of
//! the caller's choosing, as `tests/simulation.rs` measures step-size and method changes
//! (`detumble::sim::metrics::table5_change`); with `--all`, every number of the summary too
//! (the median and the largest relative changes, as the snapshots of `tests/scenarios.rs`).
//!
//! ```text
//! cargo run --release -p detumble --example table5_change -- SCENARIO SETS_A SETS_B LO HI [--all]
//! ```
//!
//! `SETS_A`, `SETS_B`: `--set` overrides separated by `;` (empty: the scenario as built in);
//! `LO HI`: the window [s]. The change is of A against B (B the reference). For example the
//! default against BDF3 at half its step over 400-500 s of Simulation 2:
//! `... -- sim2_ppasmc '' 'integrator="bdf3";dt=2.5e-3' 400 500`.

use detumble::sim::metrics::{self, table5_change, Summary};
use detumble::sim::output::parse_scenario;
use detumble::sim::record::Recorder;
use detumble::sim::Simulation;

fn summary(name: &str, sets: &str, window: [f64; 2]) -> Result<Summary, String> {
    let b = detumble::sim::builtin::find(name).ok_or(format!("no built-in scenario {name}"))?;
    let sets: Vec<String> = sets.split(';').filter(|s| !s.trim().is_empty()).map(String::from).collect();
    let sc = parse_scenario(b.toml, name, &sets).map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(sc).map_err(|e| e.to_string())?;
    let mut rec = Recorder::new(&sim);
    let t0 = std::time::Instant::now();
    sim.run_while_pipelined(&mut rec, |_| true).map_err(|e| e.to_string())?;
    eprintln!(
        "{name} {sets:?}: {:.2} s wall, {} coarse steps of {} steps",
        t0.elapsed().as_secs_f64(),
        sim.coarse_steps(),
        sim.steps()
    );
    metrics::summarize(&rec, window).map_err(|e| e.to_string())
}

/// Every number of a JSON value, by path.
fn numbers(v: &serde_json::Value, path: String, out: &mut Vec<(String, f64)>) {
    match v {
        serde_json::Value::Number(n) => out.extend(n.as_f64().map(|x| (path, x))),
        serde_json::Value::Array(a) => a.iter().enumerate().for_each(|(k, x)| numbers(x, format!("{path}[{k}]"), out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| numbers(x, format!("{path}.{k}"), out)),
        _ => {}
    }
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 5 {
        return Err("usage: table5_change SCENARIO SETS_A SETS_B LO HI [--all]".into());
    }
    let window = [
        args[3].parse().map_err(|_| format!("LO: not a number: {}", args[3]))?,
        args[4].parse().map_err(|_| format!("HI: not a number: {}", args[4]))?,
    ];
    let (a, b) = (summary(&args[0], &args[1], window)?, summary(&args[0], &args[2], window)?);
    let (c, n) = table5_change(&a, &b);
    println!("largest Table 5 change over {window:?} s: {:.3} % ({n})", 100.0 * c);
    if args.get(5).is_some_and(|s| s == "--all") {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        numbers(&serde_json::to_value(&a).map_err(|e| e.to_string())?, String::new(), &mut x);
        numbers(&serde_json::to_value(&b).map_err(|e| e.to_string())?, String::new(), &mut y);
        let mut changes: Vec<(f64, String)> = (x.iter().zip(&y))
            .filter(|((_, _), (_, v))| *v != 0.0)
            .map(|((k, u), (_, v))| ((u - v).abs() / v.abs(), k.clone()))
            .filter(|(c, _)| c.is_finite())
            .collect();
        changes.sort_by(|p, q| q.0.total_cmp(&p.0));
        let median = changes.get(changes.len() / 2).map_or(f64::NAN, |c| c.0);
        println!("all {} summary numbers: median relative change {median:.1e}; largest:", changes.len());
        for (c, k) in changes.iter().take(4) {
            println!("  {k}: {:.2} %", 100.0 * c);
        }
    }
    Ok(())
}
