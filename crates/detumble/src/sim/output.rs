//! Running a scenario into an output folder: the time series as `timeseries.npz` (written at
//! the end, a diverged run's too) and/or `timeseries.csv` (streamed, so an interrupted run
//! leaves a valid file) as [`RunOptions::timeseries`] asks, a JSON summary, a manifest
//! (resolved scenario, library version, the commit the program was built from as its caller
//! tells it: [`RunOptions::commit`], the channels with their units and stored types), written
//! into `NAME.partial/` and renamed to `NAME/` at the end.

use super::metrics::{summarize_grasp, Summary};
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
    /// The robot shapes other than the tips that touched the target (`[collision]`), in
    /// the order of first contact (empty: none did).
    pub non_tip_contacts: Vec<NonTipContact>,
    /// Warnings for the reader, e.g. `non-tip contact: arm1_finger0_shaft touched the target
    /// (main body) first at t = 12.345 s, for 120 steps, peak normal force 3.2 N`.
    pub warnings: Vec<String>,
    /// Folder the files were written to.
    pub folder: PathBuf,
}

/// One robot shape other than a tip that touched the target during a run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NonTipContact {
    /// The shape, e.g. `arm1_finger0_shaft`, `arm2_link4`, `arm1_palm`, `arm1_wheel`, `base`.
    pub shape: String,
    /// The robot body carrying it.
    pub body: String,
    /// The target part of its deepest contact: `main body` or `panel N` (from 1).
    pub target_part: String,
    /// Time of the first step that ended with it touching \[s\].
    pub first_contact: f64,
    /// Plant steps that ended with it touching [-].
    pub steps: u64,
    /// `steps` times the plant step \[s\].
    pub time_in_contact: f64,
    /// Peak normal force on it \[N\].
    pub peak_normal_force: f64,
    /// Peak penetration depth \[m\].
    pub peak_depth: f64,
}

impl NonTipContact {
    /// The non-tip contacts of `sim` so far, by first contact.
    pub fn of(sim: &Simulation) -> Vec<NonTipContact> {
        let dt = sim.scenario().dt;
        let model = &sim.robot().model;
        let mut v: Vec<NonTipContact> = sim
            .non_tip_contacts()
            .iter()
            .zip(&sim.contact().shapes)
            .filter(|(t, _)| t.steps > 0)
            .map(|(t, s)| NonTipContact {
                shape: t.id.name(),
                body: model.bodies()[s.body].name.clone(),
                target_part: if t.target_part == 0 { "main body".into() } else { format!("panel {}", t.target_part) },
                first_contact: t.first,
                steps: t.steps,
                time_in_contact: t.steps as f64 * dt,
                peak_normal_force: t.peak_normal_force,
                peak_depth: t.peak_depth,
            })
            .collect();
        v.sort_by(|a, b| a.first_contact.total_cmp(&b.first_contact));
        v
    }

    /// The warning line, e.g. `non-tip contact: arm1_finger0_shaft touched the target (main
    /// body) first at t = 12.345 s, for 120 steps (0.12 s), peak normal force 3.2 N, peak depth
    /// 0.32 mm`.
    pub fn warning(&self) -> String {
        format!(
            "non-tip contact: {} touched the target ({}) first at t = {:.3} s, for {} steps ({:.3} s), peak normal \
             force {:.3} N, peak depth {:.3} mm",
            self.shape,
            self.target_part,
            self.first_contact,
            self.steps,
            self.time_in_contact,
            self.peak_normal_force,
            1e3 * self.peak_depth
        )
    }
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
    files: Vec<&'a str>,
    /// Sample period of `timeseries.npz` [s] (when written).
    npz_dt: Option<f64>,
    channels: Vec<ManifestChannel<'a>>,
}

/// One channel of the time series as the manifest lists it.
#[derive(Serialize)]
struct ManifestChannel<'a> {
    name: &'a str,
    unit: &'a str,
    /// The type `timeseries.npz` stores it as (`float64` or `float32`).
    npz_dtype: &'a str,
}

/// Which time-series files a run writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeseriesFormat {
    /// `timeseries.npz` (default): one `.npy` per channel, float32 except time and the
    /// system's momentum (float64), deflated; written at the end of the run (also when it diverges).
    #[default]
    Npz,
    /// `timeseries.csv`: every channel in full precision, one header row `name [unit]`,
    /// streamed as the run goes (about ten times the size of the npz).
    Csv,
    /// Both files.
    Both,
}

impl TimeseriesFormat {
    /// Whether `timeseries.npz` is written.
    pub fn npz(self) -> bool {
        matches!(self, TimeseriesFormat::Npz | TimeseriesFormat::Both)
    }

    /// Whether `timeseries.csv` is written.
    pub fn csv(self) -> bool {
        matches!(self, TimeseriesFormat::Csv | TimeseriesFormat::Both)
    }
}

impl std::str::FromStr for TimeseriesFormat {
    type Err = String;
    /// `npz`, `csv` or `both`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "npz" => Ok(TimeseriesFormat::Npz),
            "csv" => Ok(TimeseriesFormat::Csv),
            "both" => Ok(TimeseriesFormat::Both),
            _ => Err(format!("timeseries: must be npz, csv or both, not '{s}'")),
        }
    }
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
    /// Which time-series files to write (default `timeseries.npz` only).
    pub timeseries: TimeseriesFormat,
    /// Sample period of `timeseries.npz` \[s\], rounded to a whole number (at least 1) of the
    /// scenario's `record_dt`; `None`: [`DEFAULT_NPZ_DT`]. The CSV and the in-memory recorder
    /// (figures, metrics) always have every `record_dt`.
    pub npz_dt: Option<f64>,
    /// Evaluate the record points and record them on a second thread
    /// ([`Simulation::run_while_pipelined`]: the same records, bit for bit, and about a fifth
    /// less work on the simulation's thread) where the run and the machine allow it; off by default, for
    /// callers that already run one simulation per core (sweeps, `paper`).
    pub record_thread: bool,
}

/// Default sample period of `timeseries.npz` \[s\] (25 Hz: a 900 s run in about 10 MB).
pub const DEFAULT_NPZ_DT: f64 = 0.04;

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
    let npz_dt = options.npz_dt.unwrap_or(DEFAULT_NPZ_DT);
    if !(npz_dt.is_finite() && npz_dt > 0.0) {
        return Err(crate::Error::InvalidParameter {
            field: "npz_dt".into(),
            reason: format!("must be > 0, not {npz_dt}"),
        });
    }
    let npz_every = ((npz_dt / scenario.record_dt).round() as usize).max(1);
    let out = OutDir::create(out)?;
    // refuse a destination that is not detumble's before any work is done
    out.check_run_destination(&name)?;
    let scenario_toml = toml::to_string(&scenario).unwrap_or_default();
    let duration = scenario.duration;
    let (supervisor, stop_omega) = (scenario.supervisor, scenario.stop_omega_deg);
    let record_dt = scenario.record_dt;
    let mut sim = Simulation::new(scenario)?;
    let folder = out.start_run(&name)?;
    let partial = folder.path().to_path_buf();
    let csv_path = partial.join("timeseries.csv");
    let format = options.timeseries;
    let mut rec = Recorder::new(&sim);
    if format.csv() {
        rec = rec.with_csv(&csv_path).map_err(|e| io(e, &csv_path))?;
    }
    if let Some(rate) = options.replay_rate {
        rec = rec.with_replay(&sim, rate);
    }
    let t0 = std::time::Instant::now();
    let progress = |t| {
        progress(t, duration);
        true
    };
    let result = if options.record_thread {
        sim.run_while_pipelined(&mut rec, progress)
    } else {
        sim.run_while(&mut rec, progress)
    }
    // (progress never stops the run)
    .map(|stop| stop.unwrap_or(StopReason::Duration));
    let wall = t0.elapsed().as_secs_f64();
    rec.flush().map_err(|e| io(e, &csv_path))?;
    if format.npz() {
        rec.write_npz(&partial.join("timeseries.npz"), npz_every)?;
    }
    let (status, error) = match &result {
        Ok(stop) => (stop.status(), None),
        Err(e) => ("diverged", Some(e.to_string())),
    };
    let release = result.as_ref().ok().and_then(|s| Release::of(s, &supervisor));
    let grasp_end = result.as_ref().ok().and_then(StopReason::release_time);
    let summary = summarize_grasp(&rec, window, stop_omega, grasp_end)?;
    let non_tip_contacts = NonTipContact::of(&sim);
    let warnings = non_tip_contacts.iter().map(NonTipContact::warning).collect();
    let mut report = RunReport {
        name: name.clone(),
        status: status.into(),
        error,
        release,
        wall_time: wall,
        simulated_time: sim.t(),
        summary,
        non_tip_contacts,
        warnings,
        folder: folder.final_path().to_path_buf(),
    };
    write_file(&partial, "summary.json", serde_json::to_string_pretty(&report).unwrap_or_default().as_bytes())?;
    let manifest = Manifest {
        name: &name,
        generator: "detumble",
        detumble_version: env!("CARGO_PKG_VERSION"),
        git: options.commit.as_deref().unwrap_or("unknown"),
        scenario_toml,
        files: [
            (format.npz(), "timeseries.npz"),
            (format.csv(), "timeseries.csv"),
            (true, "summary.json"),
            (true, "manifest.json"),
        ]
        .into_iter()
        .filter_map(|(on, f)| on.then_some(f))
        .collect(),
        npz_dt: format.npz().then_some(npz_every as f64 * record_dt),
        channels: rec
            .channels
            .iter()
            .map(|c| ManifestChannel {
                name: &c.name,
                unit: c.unit,
                npz_dtype: if c.stored_f64 { "float64" } else { "float32" },
            })
            .collect(),
    };
    write_file(&partial, "manifest.json", serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes())?;
    report.folder = folder.finish()?;
    Ok((report, rec))
}

/// Whether a run error is a divergence (as opposed to a set-up error).
pub fn is_divergence(e: &SimError) -> bool {
    matches!(e, SimError::NonFinite { .. } | SimError::Dynamics { .. })
}
