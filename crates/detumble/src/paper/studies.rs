//! The paper's two studies as `detumble paper` runs them: the four runs (Simulation 2, PPASMC
//! and SMC; Simulation 1, deformable and undeformable effectors), their metric window, the
//! runs on worker threads, and the outcome (Table 5, Simulation 1's table, the claims) as
//! Markdown and CSV.

use super::claims::{claims_csv, claims_markdown, paper_claims, Claim};
use super::table5;
use crate::error::{Error, Result};
use crate::files::OutDir;
use crate::report::Table;
use crate::sim::builtin::find;
use crate::sim::output::{parse_scenario, run_to_folder_with, RunOptions, RunReport};
use crate::sim::record::Recorder;
use crate::sim::Scenario;
use std::fmt::Write as _;
use std::path::Path;

/// The metric window of Table 5's tracking-error and tip-distance rows (Simulation 2) \[s\].
pub const METRIC_WINDOW: [f64; 2] = [400.0, 500.0];

/// The time span of Simulation 1's comparison figures (Figs. 15-16) \[s\].
pub const SIM1_FIGURE_WINDOW: (f64, f64) = (0.0, 120.0);

/// One run of the paper's studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StudyRun {
    /// The built-in scenario (and the run's folder name).
    pub scenario: &'static str,
    /// Its label in the comparison figures.
    pub label: &'static str,
}

/// The four runs of `detumble paper`, in the order every list of runs and reports follows:
/// Simulation 2 with PPASMC and SMC (Table 5), Simulation 1 with deformable and undeformable
/// effectors.
pub const RUNS: [StudyRun; 4] = [
    StudyRun { scenario: "sim2_ppasmc", label: "PPASMC" },
    StudyRun { scenario: "sim2_smc", label: "SMC" },
    StudyRun { scenario: "sim1_deformable", label: "deformable" },
    StudyRun { scenario: "sim1_undeformable", label: "undeformable" },
];

/// How many runs go at once (one per core of the machines the paper's runs are sized for).
pub const WORKERS: usize = 2;

/// The time span of a run's figures that zoom in (gaps, torques, errors) \[s\]: the
/// [`METRIC_WINDOW`] when the run (ending at `t_end` \[s\]) reaches its end, else the whole run.
pub fn figure_window(t_end: f64) -> (f64, f64) {
    if t_end >= METRIC_WINDOW[1] {
        (METRIC_WINDOW[0], METRIC_WINDOW[1])
    } else {
        (0.0, t_end)
    }
}

/// The four runs' built-in scenarios with the overrides `set` (`KEY=VALUE`, as for
/// `detumble run --set`) applied to each; `name` cannot be set (the runs name themselves).
pub fn scenarios(set: &[String]) -> Result<Vec<Scenario>> {
    if let Some(o) = set.iter().find(|o| o.split('=').next().map(str::trim) == Some("name")) {
        let names: Vec<&str> = RUNS.iter().map(|r| r.scenario).collect();
        return Err(Error::InvalidParameter {
            field: format!("--set {o}"),
            reason: format!("`paper` names its four runs itself ({}); `name` cannot be set", names.join(", ")),
        });
    }
    RUNS.iter()
        .map(|r| {
            let b = find(r.scenario).ok_or_else(|| Error::InvalidParameter {
                field: "scenario".into(),
                reason: format!("no built-in scenario '{}'", r.scenario),
            })?;
            parse_scenario(b.toml, &format!("built-in scenario '{}'", b.name), set)
        })
        .collect()
}

/// Creates the output folder `out` and checks that every run's destination in it can be
/// written, before any run starts.
pub fn prepare(out: &Path, scenarios: &[Scenario]) -> Result<OutDir> {
    let dir = OutDir::create(out)?;
    for s in scenarios {
        dir.check_run_destination(&s.name)?;
    }
    Ok(dir)
}

/// Watches the runs of [`run_all`] from its worker threads (progress display, log lines).
pub trait RunObserver: Sync {
    /// A run's progress callback, `(t, duration)` \[s\], called at every record.
    type Progress: FnMut(f64, f64);
    /// A run starts; returns its progress callback.
    fn start(&self, scenario: &Scenario) -> Self::Progress;
    /// A run ended and its files are written.
    fn done(&self, report: &RunReport);
    /// Then, on the same worker thread, the run's records before [`run_all`] returns them: the
    /// place to draw per-run figures and to drop channels nothing later reads
    /// ([`Recorder::retain_channels`]), so that the four records are not all held in full. A
    /// message is an error of that run. Does nothing by default.
    fn finished(&self, _report: &RunReport, _records: &mut Recorder) -> std::result::Result<(), String> {
        Ok(())
    }
}

/// Runs `scenarios` into `out/NAME/` (each with the metric window [`METRIC_WINDOW`]),
/// [`WORKERS`] at a time, the longest first, one per worker; returns each run's result in the
/// order of `scenarios`.
pub fn run_all<O: RunObserver>(
    scenarios: &[Scenario],
    out: &Path,
    options: &RunOptions,
    observer: &O,
) -> Vec<Result<(RunReport, Recorder)>> {
    let mut order: Vec<usize> = (0..scenarios.len()).collect();
    order.sort_by(|&a, &b| scenarios[b].duration.total_cmp(&scenarios[a].duration));
    let mut results: Vec<Option<Result<(RunReport, Recorder)>>> = scenarios.iter().map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..WORKERS)
            .map(|w| {
                let jobs: Vec<usize> = order.iter().copied().skip(w).step_by(WORKERS).collect();
                scope.spawn(move || {
                    jobs.into_iter()
                        .map(|k| {
                            let sc = scenarios[k].clone();
                            let progress = observer.start(&sc);
                            let mut r = run_to_folder_with(sc, out, METRIC_WINDOW, options, progress);
                            if let Ok((rep, rec)) = &mut r {
                                observer.done(rep);
                                if let Err(reason) = observer.finished(rep, rec) {
                                    r = Err(Error::Io { path: rep.folder.display().to_string(), reason });
                                }
                            }
                            (k, r)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            // a worker only panics on a bug: hand the panic on unchanged
            for (k, r) in h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)) {
                results[k] = Some(r);
            }
        }
    });
    results
        .into_iter()
        .map(|r| {
            r.unwrap_or_else(|| {
                Err(Error::InvalidParameter { field: "paper".into(), reason: "a run did not report".into() })
            })
        })
        .collect()
}

/// What the paper's studies came to: Table 5 beside the paper and the claims checked.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Table 5's rows (paper and ours).
    pub rows: Vec<table5::Row>,
    /// The claims, in the order of [`paper_claims`].
    pub claims: Vec<Claim>,
}

impl Outcome {
    /// Table 5 and the claims from the four runs' reports, in the order of [`RUNS`]; an error
    /// unless there are four.
    pub fn new(reports: &[RunReport]) -> Result<Outcome> {
        let [p, s, d, u] = reports else {
            return Err(Error::InvalidParameter {
                field: "paper".into(),
                reason: format!("the paper's outcome needs its four runs, got {}", reports.len()),
            });
        };
        Ok(Outcome {
            rows: table5::rows(&p.summary, &s.summary),
            claims: paper_claims(&p.summary, &s.summary, &d.summary, &u.summary),
        })
    }

    /// How many of the claims hold.
    pub fn held(&self) -> usize {
        self.claims.iter().filter(|c| c.holds).count()
    }

    /// Whether every claim holds.
    pub fn all_hold(&self) -> bool {
        self.held() == self.claims.len()
    }

    /// `table5.md`: Table 5 beside the paper, the runs' status, Simulation 1's comparison, the
    /// claims, and the wall time `wall` \[s\] of the whole study. `reports` as for [`Outcome::new`].
    pub fn markdown(&self, reports: &[RunReport], wall: f64) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "# Reproduction of Table 5 (Simulation 2, 900 s): detumble against the paper\n");
        md.push_str(&table5::markdown(&self.rows));
        let _ = writeln!(
            md,
            "\nRun status: {}",
            reports
                .iter()
                .map(|r| format!(
                    "{} {} ({:.1} s simulated, {:.1} s wall)",
                    r.name, r.status, r.simulated_time, r.wall_time
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
        if let [_, _, dr, ur] = reports {
            let (d, u) = (&dr.summary, &ur.summary);
            let _ = writeln!(
                md,
                "\n## Simulation 1 (SMC, {:.0} s): deformable against undeformable effectors\n",
                dr.simulated_time
            );
            let _ = writeln!(md, "| quantity | deformable | undeformable |");
            let _ = writeln!(md, "|---|---|---|");
            let _ = writeln!(
                md,
                "| contact duty (effector 1, 2) | {:.3}, {:.3} | {:.3}, {:.3} |",
                d.contact_duty[0], d.contact_duty[1], u.contact_duty[0], u.contact_duty[1]
            );
            let _ = writeln!(
                md,
                "| coefficient of variation of the normal force (1, 2) | {:.3}, {:.3} | {:.3}, {:.3} |",
                d.normal_force_cv[0], d.normal_force_cv[1], u.normal_force_cv[0], u.normal_force_cv[1]
            );
            let _ = writeln!(
                md,
                "| mean torque on the target, in contact [N m] | {} | {} |",
                table5::fmt3(&d.torque_in_contact),
                table5::fmt3(&u.torque_in_contact)
            );
            let _ = writeln!(
                md,
                "| mean force on the target, in contact [N] | {} | {} |",
                table5::fmt3(&d.force_in_contact),
                table5::fmt3(&u.force_in_contact)
            );
        }
        let _ = writeln!(md, "\n## The paper's claims ({} of {} hold)\n", self.held(), self.claims.len());
        md.push_str(&claims_markdown(&self.claims));
        let _ = writeln!(md, "\nAll four runs in {wall:.1} s wall.");
        md
    }

    /// Writes `table5.md` (the text `markdown`, from [`Outcome::markdown`]), `table5.csv` and
    /// `claims.csv` into `out`.
    pub fn write(&self, out: &OutDir, markdown: &str) -> Result<()> {
        out.write("table5.md", markdown.as_bytes())?;
        out.write("table5.csv", table5::csv(&self.rows).as_bytes())?;
        out.write("claims.csv", claims_csv(&self.claims).as_bytes())?;
        Ok(())
    }

    /// The report's tables: Table 5 and the claims (`report::write_paper_report`).
    pub fn report_tables(&self) -> Vec<Table> {
        let table5 = Table {
            title: "Table 5 (Simulation 2, 900 s): the paper against detumble".into(),
            header: table5::HEADER.map(String::from).to_vec(),
            rows: self
                .rows
                .iter()
                .map(|r| {
                    vec![
                        r.quantity.to_string(),
                        r.paper[0].clone(),
                        r.ours[0].clone(),
                        r.paper[1].clone(),
                        r.ours[1].clone(),
                    ]
                })
                .collect(),
            note: "Departures and their reasons: docs/reproduction.md.".into(),
        };
        vec![table5, super::claims::claims_table(&self.claims)]
    }
}
