//! Running a scenario into an output folder: the time series as CSV (streamed, so an
//! interrupted run leaves a valid file), a JSON summary, a manifest (resolved scenario,
//! library version, the commit the program was built from as its caller tells it:
//! [`RunOptions::commit`]), written into `NAME.partial/` and renamed to `NAME/` at the end.

use super::metrics::{summarize_stopping, Summary};
use super::record::Recorder;
use super::{Scenario, SimError, Simulation, StopReason, SupervisorParams, Trigger};
use crate::error::Result;
use crate::files::{write_file, OutDir};
use serde::Serialize;
use std::path::{Path, PathBuf};

pub use super::parse::parse_scenario;

/// How a run ended.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunReport {
    /// Scenario name.
    pub name: String,
    /// `duration`, `detumbled`, `released` or `diverged`.
    pub status: String,
    /// The divergence message, if any.
    pub error: Option<String>,
    /// The supervisor's release (status `released` only; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release: Option<Release>,
    /// Wall-clock time of the simulation \[s\].
    pub wall_time: f64,
    /// Simulated time \[s\].
    pub simulated_time: f64,
    /// Metrics.
    pub summary: Summary,
    /// Folder the files were written to.
    pub folder: PathBuf,
}

/// A supervisor's release, as `summary.json` tells it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Release {
    /// The trigger (`kind` and its effector or arm).
    pub reason: Trigger,
    /// The trigger's description with its thresholds, e.g. `normal force on effector 1 above
    /// 10 F_pr for 0.5 s`.
    pub message: String,
    /// When the trigger fired \[s\].
    pub t: f64,
    /// Whether the tips separated (no tip touching for `supervisor.settle_time`) before
    /// `supervisor.max_release_time` ran out.
    pub separated: bool,
}

impl Release {
    /// The release of a run that stopped with `stop` under supervisor settings `p` (`None` for
    /// any other stop).
    pub fn of(stop: &StopReason, p: &SupervisorParams) -> Option<Release> {
        match *stop {
            StopReason::Released { reason, t, separated } => {
                Some(Release { reason, message: reason.message(p), t, separated })
            }
            _ => None,
        }
    }
}

#[derive(Serialize)]
struct Manifest<'a> {
    name: &'a str,
    generator: &'a str,
    detumble_version: &'a str,
    git: &'a str,
    scenario_toml: String,
    files: [&'a str; 3],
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
    /// Also record the poses of the report's 3-D replay at this rate \[Hz\] (`Recorder::replay`).
    pub replay_rate: Option<f64>,
    /// The commit the running program was built from (e.g. captured by its build script),
    /// written to `manifest.json` as `git`; `unknown` when `None`.
    pub commit: Option<String>,
}

/// [`run_to_folder`] with options.
pub fn run_to_folder_with(
    scenario: Scenario,
    out: &Path,
    window: [f64; 2],
    options: &RunOptions,
    mut progress: impl FnMut(f64, f64),
) -> Result<(RunReport, Recorder)> {
    let io = |e: std::io::Error, what: &Path| crate::files::io_error(what, e);
    let name = scenario.name.clone();
    let out = OutDir::create(out)?;
    // refuse a destination that is not detumble's before any work is done
    out.check_run_destination(&name)?;
    let scenario_toml = toml::to_string(&scenario).unwrap_or_default();
    let duration = scenario.duration;
    let (supervisor, stop_omega) = (scenario.supervisor, scenario.stop_omega_deg);
    let mut sim = Simulation::new(scenario)?;
    let folder = out.start_run(&name)?;
    let partial = folder.path().to_path_buf();
    let csv_path = partial.join("timeseries.csv");
    let mut rec = Recorder::new(&sim).with_csv(&csv_path).map_err(|e| io(e, &csv_path))?;
    if let Some(rate) = options.replay_rate {
        rec = rec.with_replay(&sim, rate);
    }
    let t0 = std::time::Instant::now();
    let result = sim.run(&mut rec, |t| progress(t, duration));
    let wall = t0.elapsed().as_secs_f64();
    rec.flush().map_err(|e| io(e, &csv_path))?;
    let (status, error) = match &result {
        Ok(stop) => (stop.status(), None),
        Err(e) => ("diverged", Some(e.to_string())),
    };
    let release = result.as_ref().ok().and_then(|s| Release::of(s, &supervisor));
    let summary = summarize_stopping(&rec, window, stop_omega)?;
    let mut report = RunReport {
        name: name.clone(),
        status: status.into(),
        error,
        release,
        wall_time: wall,
        simulated_time: sim.t(),
        summary,
        folder: folder.final_path().to_path_buf(),
    };
    write_file(&partial, "summary.json", serde_json::to_string_pretty(&report).unwrap_or_default().as_bytes())?;
    let manifest = Manifest {
        name: &name,
        generator: "detumble",
        detumble_version: env!("CARGO_PKG_VERSION"),
        git: options.commit.as_deref().unwrap_or("unknown"),
        scenario_toml,
        files: ["timeseries.csv", "summary.json", "manifest.json"],
    };
    write_file(&partial, "manifest.json", serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes())?;
    report.folder = folder.finish()?;
    Ok((report, rec))
}

/// Whether a run error is a divergence (as opposed to a set-up error).
pub fn is_divergence(e: &SimError) -> bool {
    matches!(e, SimError::NonFinite { .. } | SimError::Dynamics { .. })
}
