//! Running a scenario into an output folder: the time series as CSV (streamed, so an
//! interrupted run leaves a valid file), a JSON summary, a manifest (resolved scenario,
//! version, git hash), written into `NAME.partial/` and renamed to `NAME/` at the end.

use super::metrics::{summarize, Summary};
use super::record::Recorder;
use super::{Scenario, SimError, Simulation, StopReason};
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Parses a scenario from TOML text, applying `key = value` overrides (dotted keys, TOML
/// values) first. Errors name the source, line and field.
pub fn parse_scenario(text: &str, source: &str, overrides: &[String]) -> Result<Scenario> {
    // parse the file on its own first, so its errors point at its own lines, then apply the
    // overrides to the fully resolved scenario (every default filled in, so that one field of a
    // tagged table such as `contact.friction.mu` can be set alone)
    let base: Scenario =
        toml::from_str(text).map_err(|e| Error::InvalidParameter { field: source.into(), reason: e.to_string() })?;
    if overrides.is_empty() {
        base.validate()?;
        return Ok(base);
    }
    let mut table: toml::Table = toml::Table::try_from(&base)
        .map_err(|e| Error::InvalidParameter { field: source.into(), reason: e.to_string() })?;
    for o in overrides {
        let (key, value) = o.split_once('=').ok_or_else(|| Error::InvalidParameter {
            field: format!("--set {o}"),
            reason: "expected key=value".into(),
        })?;
        let (key, value) = (key.trim(), value.trim());
        let parsed: toml::Table = toml::from_str(&format!("v = {value}"))
            .or_else(|_| toml::from_str(&format!("v = \"{value}\"")))
            .map_err(|e| Error::InvalidParameter { field: format!("--set {key}"), reason: e.to_string() })?;
        let v = parsed.get("v").cloned().unwrap_or(toml::Value::Boolean(false));
        let mut node = &mut table;
        let parts: Vec<&str> = key.split('.').collect();
        for p in &parts[..parts.len() - 1] {
            node = node
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(Default::default()))
                .as_table_mut()
                .ok_or_else(|| Error::InvalidParameter {
                field: format!("--set {key}"),
                reason: format!("'{p}' is not a table"),
            })?;
        }
        node.insert(parts[parts.len() - 1].to_string(), v);
    }
    let resolved =
        toml::to_string(&table).map_err(|e| Error::InvalidParameter { field: source.into(), reason: e.to_string() })?;
    let sc: Scenario = toml::from_str(&resolved).map_err(|e| Error::InvalidParameter {
        field: source.into(),
        reason: format!("(after --set overrides) {e}"),
    })?;
    sc.validate()?;
    Ok(sc)
}

/// How a run ended.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunReport {
    /// Scenario name.
    pub name: String,
    /// `duration`, `detumbled` or `diverged`.
    pub status: String,
    /// The divergence message, if any.
    pub error: Option<String>,
    /// Wall-clock time of the simulation [s].
    pub wall_time: f64,
    /// Simulated time [s].
    pub simulated_time: f64,
    /// Metrics.
    pub summary: Summary,
    /// Folder the files were written to.
    pub folder: PathBuf,
}

#[derive(Serialize)]
struct Manifest<'a> {
    name: &'a str,
    detumble_version: &'a str,
    git: String,
    scenario_toml: String,
    files: [&'a str; 3],
}

fn git_hash() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// Runs `scenario`, writing into `out/NAME/` (via `out/NAME.partial/`); `progress(t, duration)`
/// is called at every record. A diverging run still writes its files (status `diverged`).
pub fn run_to_folder(
    scenario: Scenario,
    out: &Path,
    window: [f64; 2],
    progress: impl FnMut(f64, f64),
) -> Result<(RunReport, Recorder)> {
    run_to_folder_with(scenario, out, window, &RunOptions::default(), progress)
}

/// What [`run_to_folder_with`] records besides the time series.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Also record the poses of the report's 3-D replay at this rate [Hz] (`Recorder::replay`).
    pub replay_rate: Option<f64>,
}

/// [`run_to_folder`] with options.
pub fn run_to_folder_with(
    scenario: Scenario,
    out: &Path,
    window: [f64; 2],
    options: &RunOptions,
    mut progress: impl FnMut(f64, f64),
) -> Result<(RunReport, Recorder)> {
    let io = |e: std::io::Error, what: &Path| Error::InvalidParameter {
        field: what.display().to_string(),
        reason: e.to_string(),
    };
    let name = scenario.name.clone();
    let partial = out.join(format!("{name}.partial"));
    let final_dir = out.join(&name);
    std::fs::create_dir_all(&partial).map_err(|e| io(e, &partial))?;
    let scenario_toml = toml::to_string(&scenario).unwrap_or_default();
    let duration = scenario.duration;
    let mut sim = Simulation::new(scenario)?;
    let mut rec = Recorder::new(&sim).with_csv(&partial.join("timeseries.csv")).map_err(|e| io(e, &partial))?;
    if let Some(rate) = options.replay_rate {
        rec = rec.with_replay(&sim, rate);
    }
    let t0 = std::time::Instant::now();
    let result = sim.run(&mut rec, |t| progress(t, duration));
    let wall = t0.elapsed().as_secs_f64();
    rec.flush().map_err(|e| io(e, &partial))?;
    let (status, error) = match &result {
        Ok(StopReason::Duration) => ("duration", None),
        Ok(StopReason::Detumbled) => ("detumbled", None),
        Err(e) => ("diverged", Some(e.to_string())),
    };
    let summary = summarize(&rec, window);
    let report = RunReport {
        name: name.clone(),
        status: status.into(),
        error,
        wall_time: wall,
        simulated_time: sim.t,
        summary,
        folder: final_dir.clone(),
    };
    let write =
        |file: &str, text: String| std::fs::write(partial.join(file), text).map_err(|e| io(e, &partial.join(file)));
    write("summary.json", serde_json::to_string_pretty(&report).unwrap_or_default())?;
    let manifest = Manifest {
        name: &name,
        detumble_version: env!("CARGO_PKG_VERSION"),
        git: git_hash(),
        scenario_toml,
        files: ["timeseries.csv", "summary.json", "manifest.json"],
    };
    write("manifest.json", serde_json::to_string_pretty(&manifest).unwrap_or_default())?;
    if final_dir.exists() {
        std::fs::remove_dir_all(&final_dir).map_err(|e| io(e, &final_dir))?;
    }
    std::fs::rename(&partial, &final_dir).map_err(|e| io(e, &final_dir))?;
    Ok((report, rec))
}

/// Whether a run error is a divergence (as opposed to a set-up error).
pub fn is_divergence(e: &SimError) -> bool {
    matches!(e, SimError::NonFinite { .. } | SimError::Dynamics { .. })
}
