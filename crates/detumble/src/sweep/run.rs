//! Running a sweep: the sweep folder, the worker pool, resuming, Slurm array scripts and the
//! merge of per-case results.
//!
//! The folder `OUT/NAME/` holds detumble's marker, `sweep.toml` (the spec as given),
//! `sweep.json` (case count and table header), `cases.csv` (written before any case runs),
//! `results/case_NNNNNN.csv` (one finished case: header and row, written through a temporary
//! file and a rename, so that a killed sweep never leaves half a row) with its wall time in
//! `results/case_NNNNNN.time`, and at the end `results.csv` (every row, in id order) and
//! `timings.csv`. A case whose result file exists is done: `--resume` runs the others, and the
//! merged `results.csv` is the same bytes whatever the order, the number of workers or the
//! interruptions.

use super::{case_name, Sweep};
use crate::error::{Error, Result};
use crate::files::{io_error, is_detumble_folder, write_file, OutDir, MARKER};
use crate::sim::metrics::summarize_grasp;
use crate::sim::output::{is_divergence, run_to_folder_with, RunOptions};
use crate::sim::record::Recorder;
use crate::sim::{Simulation, StopReason};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// How to run the cases.
#[derive(Clone, Debug)]
pub struct RunSettings {
    /// Worker threads (>= 1).
    pub jobs: usize,
    /// Keep each case's run folder (`OUT/NAME/runs/case_NNNNNN/`, with its time series).
    pub keep_runs: bool,
}

/// What became of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseOutcome {
    /// Case id.
    pub id: u64,
    /// `duration`, `detumbled`, `diverged` or `error` (it could not be set up or run).
    pub status: String,
    /// The divergence or error message (empty otherwise).
    pub message: String,
    /// Wall-clock time of the case \[s\].
    pub wall_time: f64,
    /// Its row of `results.csv`.
    pub row: String,
}

const SPEC_FILE: &str = "sweep.toml";
const INFO_FILE: &str = "sweep.json";
const RESULTS_DIR: &str = "results";

/// A sweep folder `OUT/NAME/`.
#[derive(Clone, Debug)]
pub struct SweepFolder {
    path: PathBuf,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Info {
    generator: String,
    name: String,
    cases: u64,
    header: String,
}

fn result_file(id: u64) -> String {
    format!("{}.csv", case_name(id))
}

impl SweepFolder {
    /// Creates (or, with `resume`, reopens) the folder of `sweep` under `out` and writes
    /// `cases.csv`. A folder that exists is continued only with `resume` and only if it holds
    /// the same specification; anything detumble did not make is refused and left alone.
    pub fn create(out: &Path, sweep: &Sweep, resume: bool) -> Result<SweepFolder> {
        let out = OutDir::create(out)?;
        crate::files::check_run_name("sweep.name", &sweep.spec.name)?;
        let path = out.path().join(&sweep.spec.name);
        let exists = std::fs::symlink_metadata(&path).is_ok();
        if exists {
            if !is_detumble_folder(&path) {
                return Err(io_error(
                    &path,
                    "exists and was not made by detumble (no marker file); it is left alone: move it away or \
                     choose another --out",
                ));
            }
            let folder = SweepFolder { path };
            let old = std::fs::read_to_string(folder.path.join(SPEC_FILE)).ok();
            if old.as_deref() != Some(sweep.spec_text.as_str()) {
                return Err(io_error(
                    &folder.path,
                    "holds a different sweep (its sweep.toml differs from this spec); choose another --out",
                ));
            }
            if !resume {
                return Err(io_error(
                    &folder.path,
                    "holds this sweep already: --resume continues it, or choose another --out",
                ));
            }
            return Ok(folder);
        }
        // several Slurm tasks may race to create it: whoever loses finds it made
        if let Err(e) = std::fs::create_dir(&path) {
            if e.kind() == std::io::ErrorKind::AlreadyExists && resume {
                return SweepFolder::create(out.path(), sweep, resume);
            }
            return Err(io_error(&path, format!("cannot create the sweep folder: {e}")));
        }
        write_file(&path, MARKER, b"made by detumble (sweep)\n")?;
        write_file(&path, SPEC_FILE, sweep.spec_text.as_bytes())?;
        let info = Info {
            generator: "detumble".into(),
            name: sweep.spec.name.clone(),
            cases: sweep.case_count(),
            header: sweep.results_header(),
        };
        write_file(&path, INFO_FILE, serde_json::to_string_pretty(&info).unwrap_or_default().as_bytes())?;
        write_file(&path, "cases.csv", sweep.cases_csv().as_bytes())?;
        std::fs::create_dir_all(path.join(RESULTS_DIR)).map_err(|e| io_error(&path.join(RESULTS_DIR), e))?;
        Ok(SweepFolder { path })
    }

    /// Opens an existing sweep folder (for `--collect`).
    pub fn open(path: &Path) -> Result<SweepFolder> {
        if !is_detumble_folder(path) || !path.join(INFO_FILE).is_file() {
            return Err(io_error(path, "is not a detumble sweep folder (no marker and sweep.json)"));
        }
        Ok(SweepFolder { path: path.to_path_buf() })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Ids of the cases without a result yet, in order.
    pub fn pending(&self, cases: u64) -> Vec<u64> {
        let dir = self.path.join(RESULTS_DIR);
        (0..cases).filter(|&id| !dir.join(result_file(id)).is_file()).collect()
    }
}

/// Runs case `id` of `sweep` (into `runs` when given, keeping its run folder); never fails:
/// a case that cannot be set up or that diverges is an outcome with its status and message.
pub fn run_case(sweep: &Sweep, id: u64, runs: Option<&Path>) -> CaseOutcome {
    let t0 = std::time::Instant::now();
    let case = sweep.case(id);
    let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<(String, String, f64, _)> {
        let scenario = sweep.scenario(&case)?;
        let window = sweep.window();
        let (supervisor, stop_omega) = (scenario.supervisor, scenario.stop_omega_deg);
        if let Some(dir) = runs {
            let (rep, _) = run_to_folder_with(scenario, dir, window, &RunOptions::default(), |_, _| {})?;
            let released =
                rep.release.map(|r| StopReason::Released { reason: r.reason, t: r.t, separated: r.separated });
            let message = rep.error.or(released.and_then(|s| s.message(&supervisor)));
            return Ok((rep.status, message.unwrap_or_default(), rep.simulated_time, Some(rep.summary)));
        }
        let mut sim = Simulation::new(scenario)?;
        let mut rec = Recorder::new(&sim);
        let result = sim.run(&mut rec, |_| {});
        let (status, message) = match &result {
            Ok(stop) => (stop.status(), stop.message(&supervisor).unwrap_or_default()),
            Err(e) if is_divergence(e) => ("diverged", e.to_string()),
            Err(e) => ("error", e.to_string()),
        };
        let grasp_end = result.as_ref().ok().and_then(StopReason::release_time);
        Ok((status.to_string(), message, sim.t(), Some(summarize_grasp(&rec, window, stop_omega, grasp_end)?)))
    }));
    let (status, message, simulated, summary) = match attempt {
        Ok(Ok(x)) => x,
        Ok(Err(e)) => ("error".to_string(), e.to_string(), 0.0, None),
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            ("error".to_string(), format!("internal error (a bug: please report it): {what}"), 0.0, None)
        }
    };
    let row = sweep.result_row(&case, &status, simulated, &message, summary.as_ref());
    CaseOutcome { id, status, message, wall_time: t0.elapsed().as_secs_f64(), row }
}

/// Runs the cases `ids` of `sweep` in `folder` on `settings.jobs` threads, writing each result
/// as it finishes and calling `done` (from the worker) with each outcome. Returns the outcomes
/// in id order. Only writing a result can fail; the other cases still run.
pub fn run_cases(
    sweep: &Sweep,
    folder: &SweepFolder,
    ids: &[u64],
    settings: &RunSettings,
    done: impl Fn(&CaseOutcome) + Sync,
) -> Result<Vec<CaseOutcome>> {
    let results = folder.path.join(RESULTS_DIR);
    let runs = folder.path.join("runs");
    if settings.keep_runs {
        std::fs::create_dir_all(&runs).map_err(|e| io_error(&runs, e))?;
    }
    let header = sweep.results_header();
    let next = AtomicUsize::new(0);
    let outcomes = Mutex::new(Vec::with_capacity(ids.len()));
    let first_error: Mutex<Option<Error>> = Mutex::new(None);
    let workers = settings.jobs.clamp(1, ids.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&id) = ids.get(k) else { break };
                let o = run_case(sweep, id, settings.keep_runs.then_some(runs.as_path()));
                let text = format!("{header}\n{}\n", o.row);
                // the time first: a result file means the case is complete
                let wrote =
                    write_file(&results, &format!("{}.time", case_name(id)), format!("{}\n", o.wall_time).as_bytes())
                        .and_then(|_| write_file(&results, &result_file(id), text.as_bytes()));
                if let Err(e) = wrote {
                    first_error.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
                }
                done(&o);
                outcomes.lock().unwrap_or_else(|p| p.into_inner()).push(o);
            });
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut v = outcomes.into_inner().unwrap_or_else(|p| p.into_inner());
    v.sort_by_key(|o| o.id);
    Ok(v)
}

/// Merges the per-case results of `folder` into `results.csv` and `timings.csv` (rows in id
/// order) and returns the ids still missing. With cases missing, the files hold the finished
/// ones.
pub fn collect(folder: &SweepFolder) -> Result<Vec<u64>> {
    let info_path = folder.path.join(INFO_FILE);
    let info: Info = std::fs::read_to_string(&info_path)
        .map_err(|e| io_error(&info_path, e))
        .and_then(|s| serde_json::from_str(&s).map_err(|e| io_error(&info_path, format!("is not a sweep's: {e}"))))?;
    let dir = folder.path.join(RESULTS_DIR);
    let mut results = format!("{}\n", info.header);
    let mut timings = String::from("id,wall_time [s]\n");
    let mut missing = Vec::new();
    for id in 0..info.cases {
        let p = dir.join(result_file(id));
        let Ok(text) = std::fs::read_to_string(&p) else {
            missing.push(id);
            continue;
        };
        let mut lines = text.lines();
        if lines.next() != Some(info.header.as_str()) {
            return Err(io_error(&p, "was written for another table layout (its header differs from sweep.json's)"));
        }
        let row = lines.next().ok_or_else(|| io_error(&p, "holds no row"))?;
        results.push_str(row);
        results.push('\n');
        let time = std::fs::read_to_string(dir.join(format!("{}.time", case_name(id)))).unwrap_or_default();
        timings.push_str(&format!("{id},{}\n", time.trim()));
    }
    write_file(&folder.path, "results.csv", results.as_bytes())?;
    write_file(&folder.path, "timings.csv", timings.as_bytes())?;
    Ok(missing)
}

/// An sbatch script that runs every case of the sweep in `folder` as a Slurm job array (at
/// most `parallel` at once), each task `detumble sweep SPEC --out OUT --case $SLURM_ARRAY_TASK_ID`;
/// `exe` is the detumble binary, `spec` the specification's absolute path, `out` the `--out` folder.
pub fn slurm_script(folder: &SweepFolder, cases: u64, parallel: usize, exe: &Path, spec: &Path, out: &Path) -> String {
    let q = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
    let name = folder.path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    format!(
        "#!/bin/bash\n\
         # A Slurm job array for detumble sweep '{name}': one task per case. Submit with\n\
         #   sbatch {script}\n\
         # and when every task has ended, merge the results with\n\
         #   {exe} sweep --collect {folder}\n\
         #SBATCH --job-name=detumble-{name}\n\
         #SBATCH --array=0-{last}%{parallel}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --mem=1G\n\
         #SBATCH --time=01:00:00\n\
         #SBATCH --output={logs}/%A_%a.out\n\
         set -euo pipefail\n\
         exec {exe} sweep {spec} --out {out} --case \"$SLURM_ARRAY_TASK_ID\"\n",
        script = q(&folder.path.join("sweep.sbatch")),
        exe = q(exe),
        folder = q(&folder.path),
        last = cases.saturating_sub(1),
        parallel = parallel.max(1),
        logs = folder.path.join("slurm").display(),
        spec = q(spec),
        out = q(out),
    )
}
