//! Parameter sweeps and Monte Carlo over scenarios (`detumble sweep`, `docs/sweeps.md`).
//!
//! A [`SweepSpec`] names a base scenario, fixed overrides, grid axes and random dispersions;
//! [`Sweep`] checks it and every case's scenario before anything runs, and enumerates the
//! cases: case `id` is grid point `id / draws` (the first axis varying slowest), draw
//! `id % draws`, its random values drawn from a generator seeded by the sweep's seed and `id`
//! alone ([`random::Rng::for_case`]), so that a case is reproducible on its own. [`run`] runs
//! cases on a pool of threads into a sweep folder, resumably; results are one CSV row per case.

pub mod random;
pub mod spec;
pub mod figure;
pub mod run;

pub use run::{collect, run_case, run_cases, slurm_script, CaseOutcome, RunSettings, SweepFolder};
pub use spec::{Axis, Dispersion, Distribution, MapSpec, PlotSpec, Range, SweepSpec};

use crate::error::{Error, Result};
use crate::sim::metrics::Summary;
use crate::sim::parse::{parse_scenario, parse_table};
use crate::sim::Scenario;
use random::Rng;
use std::path::Path;

/// Longest accepted spec or base-scenario text \[bytes\] (as for scenarios).
pub const MAX_TEXT_LEN: usize = crate::sim::parse::MAX_TEXT_LEN;

/// A checked sweep: its specification, the base scenario's text and the columns of its tables.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The specification.
    pub spec: SweepSpec,
    /// Where the specification came from (a path, for messages).
    pub source: String,
    /// The specification's text (kept in the sweep folder, so that a resumed sweep is the same).
    pub spec_text: String,
    base_text: String,
    base_source: String,
    columns: Vec<String>,
    metrics: Vec<String>,
    window: [f64; 2],
    /// the kept metric columns, flattened (`contact_duty[0]`, ...)
    metric_header: Vec<String>,
}

/// One case: its id, the value of every axis and dispersion (in column order) and the
/// overrides that make its scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case id (0-based).
    pub id: u64,
    /// One value per axis, then per dispersion (a 3-vector for `unit_vector`).
    pub values: Vec<toml::Value>,
    /// `KEY=VALUE` overrides: the spec's `set`, the case's values, its name.
    pub overrides: Vec<String>,
}

/// The case's scenario name (`case_000042`).
pub fn case_name(id: u64) -> String {
    format!("case_{id:06}")
}

/// A TOML value as CSV cells (a vector fills one cell per element).
fn cells(v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Float(x) => out.push(format!("{x}")),
        toml::Value::Integer(x) => out.push(format!("{x}")),
        toml::Value::Boolean(x) => out.push(format!("{x}")),
        toml::Value::String(s) => out.push(csv_cell(s)),
        toml::Value::Array(a) => a.iter().for_each(|e| cells(e, out)),
        other => out.push(csv_cell(&other.to_string())),
    }
}

/// A text CSV cell, quoted when it needs to be.
pub fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The scalar fields of a summary, flattened in `summary.json`'s key order: `name` for a
/// number, `name[k]` (and `name[k][j]`) for arrays.
pub fn summary_columns(s: &Summary) -> Vec<(String, f64)> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, f64)>) {
        match v {
            serde_json::Value::Array(a) => {
                for (k, e) in a.iter().enumerate() {
                    walk(&format!("{prefix}[{k}]"), e, out);
                }
            }
            serde_json::Value::Number(n) => out.push((prefix.to_string(), n.as_f64().unwrap_or(f64::NAN))),
            // serde_json writes NaN and infinities as null
            serde_json::Value::Null => out.push((prefix.to_string(), f64::NAN)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(serde_json::Value::Object(m)) = serde_json::to_value(s) {
        for (k, v) in &m {
            walk(k, v, &mut out);
        }
    }
    out
}

/// The top-level metric names of a summary (`summary.json`'s fields).
pub fn metric_names(s: &Summary) -> Vec<String> {
    match serde_json::to_value(s) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// The summary of a run that recorded nothing, for the shape of the metric columns (which
/// depends on the scenario, e.g. one `tip_duty` per tip).
fn template_summary(scenario: Scenario, window: [f64; 2]) -> Result<Summary> {
    let sim = crate::sim::Simulation::new(scenario)?;
    crate::sim::metrics::summarize(&crate::sim::record::Recorder::new(&sim), window)
}

fn located(source: &str, field: String, reason: String) -> Error {
    Error::Scenario { origin: source.to_string(), line: None, field, reason }
}

impl Sweep {
    /// Parses and checks a specification named `source`, reading a base scenario file relative
    /// to `base_dir`; then builds and validates every case's scenario, so that a bad path or
    /// value is reported (with the axis or dispersion at fault) before any case runs.
    pub fn parse(text: &str, source: &str, base_dir: &Path) -> Result<Sweep> {
        Sweep::parse_with(text, source, base_dir, true)
    }

    /// [`Sweep::parse`], building every case's scenario only with `check_cases` (a worker that
    /// runs a few cases of a sweep its driver checked skips it; a bad case is then an error row).
    pub fn parse_with(text: &str, source: &str, base_dir: &Path, check_cases: bool) -> Result<Sweep> {
        let spec: SweepSpec = parse_table(text, source, "sweep", |s: &SweepSpec| s.validate())?;
        let (base_text, base_source) = match crate::sim::builtin::find(&spec.base) {
            Some(b) => (b.toml.to_string(), format!("built-in scenario '{}'", b.name)),
            None => {
                let path = base_dir.join(&spec.base);
                let meta = std::fs::metadata(&path).map_err(|e| {
                    located(
                        source,
                        "sweep.base".into(),
                        format!("`{}` is neither a built-in scenario nor a readable file ({e})", spec.base),
                    )
                })?;
                if !meta.is_file() || meta.len() > MAX_TEXT_LEN as u64 {
                    return Err(located(
                        source,
                        "sweep.base".into(),
                        format!("`{}` must be a scenario file of at most {MAX_TEXT_LEN} bytes", path.display()),
                    ));
                }
                let t = std::fs::read_to_string(&path).map_err(|e| crate::files::io_error(&path, e))?;
                (t, path.display().to_string())
            }
        };
        let mut columns = Vec::new();
        for a in &spec.axis {
            match a.width() {
                Some(n) => columns.extend((0..n).map(|k| format!("{}[{k}]", a.path))),
                None => columns.push(a.path.clone()),
            }
        }
        for d in &spec.dispersion {
            if d.width() == 1 {
                columns.push(d.path.clone());
            } else {
                columns.extend((0..d.width()).map(|k| format!("{}[{k}]", d.path)));
            }
        }
        let mut sweep = Sweep {
            spec,
            source: source.to_string(),
            spec_text: text.to_string(),
            base_text,
            base_source,
            columns,
            metrics: Vec::new(),
            window: [0.0, 0.0],
            metric_header: Vec::new(),
        };
        // the base with the fixed overrides: its errors belong to `set`
        let base = parse_scenario(&sweep.base_text, &sweep.base_source, &sweep.spec.set)?;
        sweep.window = sweep.spec.window.unwrap_or([(base.duration - 100.0).max(0.0), base.duration]);
        let template = template_summary(base, sweep.window)
            .or_else(|_| template_summary(sweep.scenario(&sweep.case(0))?, sweep.window))
            .map_err(|e| located(source, "sweep.base".into(), format!("the base scenario cannot be built: {e}")))?;
        let all = metric_names(&template);
        for (i, m) in sweep.spec.metrics.iter().enumerate() {
            if !all.contains(m) {
                return Err(located(
                    source,
                    format!("sweep.metrics[{i}]"),
                    format!("`{m}` is not a summary metric; the metrics are: {}", all.join(", ")),
                ));
            }
        }
        sweep.metrics = if sweep.spec.metrics.is_empty() { all } else { sweep.spec.metrics.clone() };
        sweep.metric_header =
            summary_columns(&template).into_iter().map(|(n, _)| n).filter(|n| sweep.keeps(n)).collect();
        if check_cases {
            for id in 0..sweep.case_count() {
                sweep.scenario(&sweep.case(id))?;
            }
        }
        // after the cases: a misspelled axis path is reported as such, not as a figure's column
        sweep.check_figures()?;
        Ok(sweep)
    }

    /// The columns of `results.csv`, as its header names them.
    pub fn result_columns(&self) -> Vec<String> {
        let mut h = vec!["id".to_string()];
        h.extend(self.columns.iter().cloned());
        h.extend(["status", "simulated_time", "message"].map(String::from));
        h.extend(self.metric_header.iter().cloned());
        h
    }

    /// Checks that every figure draws columns `results.csv` will have (before any case runs).
    fn check_figures(&self) -> Result<()> {
        let header = self.result_columns();
        let check = |field: String, name: &str, plain_only: bool| -> Result<()> {
            let ok = match figure::FigureColumn::resolve(&header, name) {
                Some(figure::FigureColumn::Plain(_)) => true,
                Some(_) => !plain_only,
                None => false,
            };
            if ok {
                return Ok(());
            }
            let forms = if plain_only { "" } else { ", a vector's `NAME|norm` or `status:VALUE`" };
            Err(located(
                &self.source,
                field,
                format!("`{name}` is not a column of results.csv{forms}; the columns are: {}", header.join(", ")),
            ))
        };
        for (i, p) in self.spec.plot.iter().enumerate() {
            check(format!("sweep.plot[{i}].metric"), &p.metric, false)?;
            check(format!("sweep.plot[{i}].x"), &p.x, false)?;
            if let Some(l) = &p.lines {
                check(format!("sweep.plot[{i}].lines"), l, true)?;
            }
        }
        for (i, m) in self.spec.map.iter().enumerate() {
            check(format!("sweep.map[{i}].metric"), &m.metric, false)?;
            check(format!("sweep.map[{i}].x"), &m.x, false)?;
            check(format!("sweep.map[{i}].y"), &m.y, false)?;
        }
        Ok(())
    }

    /// Number of cases.
    pub fn case_count(&self) -> u64 {
        self.spec.case_count()
    }

    /// The value columns of `cases.csv` and `results.csv` (axis paths, then dispersion paths;
    /// `path[k]` for a vector's elements).
    pub fn value_columns(&self) -> &[String] {
        &self.columns
    }

    /// The metrics kept (top-level summary fields).
    pub fn metrics(&self) -> &[String] {
        &self.metrics
    }

    /// The metric window `[t0, t1]` \[s\].
    pub fn window(&self) -> [f64; 2] {
        self.window
    }

    /// Case `id` (< [`Sweep::case_count`]): its grid values and random draws.
    pub fn case(&self, id: u64) -> Case {
        let spec = &self.spec;
        let mut values = Vec::new();
        // grid point: mixed-radix digits, the first axis most significant
        let mut point = id / spec.draws;
        let axes: Vec<Vec<toml::Value>> = spec.axis.iter().map(|a| a.resolved()).collect();
        let mut digits = vec![0usize; axes.len()];
        for (k, a) in axes.iter().enumerate().rev() {
            let n = a.len() as u64;
            digits[k] = (point % n) as usize;
            point /= n;
        }
        for (k, a) in axes.iter().enumerate() {
            values.push(a[digits[k]].clone());
        }
        // common random numbers: draw k is the same at every grid point
        let stream = if spec.common_draws { id % spec.draws } else { id };
        let mut rng = Rng::for_case(spec.seed, stream);
        for d in &spec.dispersion {
            values.push(draw(d, &mut rng));
        }
        let mut overrides = spec.set.clone();
        let paths = spec.axis.iter().map(|a| &a.path).chain(spec.dispersion.iter().map(|d| &d.path));
        for (p, v) in paths.zip(&values) {
            overrides.push(format!("{p}={v}"));
        }
        overrides.push(format!("name={}", case_name(id)));
        Case { id, values, overrides }
    }

    /// The scenario of `case`; an error names the axis or dispersion whose value it is.
    pub fn scenario(&self, case: &Case) -> Result<Scenario> {
        parse_scenario(&self.base_text, &self.base_source, &case.overrides).map_err(|e| match e {
            Error::Scenario { origin, field, reason, .. } if origin.starts_with("--set ") => {
                let set = &origin["--set ".len()..];
                let key = set.split('=').next().unwrap_or("");
                let what = match self.spec.axis.iter().position(|a| a.path == key) {
                    Some(i) => format!("sweep.axis[{i}]"),
                    None => match self.spec.dispersion.iter().position(|d| d.path == key) {
                        Some(i) => format!("sweep.dispersion[{i}]"),
                        None => match self.spec.set.iter().position(|s| s == set) {
                            Some(i) => format!("sweep.set[{i}]"),
                            None => "sweep".to_string(),
                        },
                    },
                };
                let at = if field.is_empty() || field == key { String::new() } else { format!(" (field {field})") };
                located(&self.source, what, format!("case {}: `{set}`{at}: {reason}", case.id))
            }
            other => other,
        })
    }

    /// `cases.csv`: a header, then the id and values of every case.
    pub fn cases_csv(&self) -> String {
        let mut s = String::from("id");
        for c in &self.columns {
            s.push(',');
            s.push_str(&csv_cell(c));
        }
        s.push('\n');
        for id in 0..self.case_count() {
            s.push_str(&self.case_row_prefix(&self.case(id)));
            s.push('\n');
        }
        s
    }

    /// The id and value cells of a case, joined.
    fn case_row_prefix(&self, case: &Case) -> String {
        let mut out = vec![case.id.to_string()];
        for (k, v) in case.values.iter().enumerate() {
            // an axis of arrays of unequal lengths keeps each value in one cell, as TOML
            let whole = self.spec.axis.get(k).is_some_and(|a| a.width().is_none()) && v.is_array();
            if whole {
                out.push(csv_cell(&v.to_string()));
            } else {
                cells(v, &mut out);
            }
        }
        out.join(",")
    }

    /// The header of `results.csv`.
    pub fn results_header(&self) -> String {
        self.result_columns().iter().map(|c| csv_cell(c)).collect::<Vec<_>>().join(",")
    }

    /// Whether a flattened summary column belongs to a kept metric.
    fn keeps(&self, column: &str) -> bool {
        let top = column.split('[').next().unwrap_or(column);
        self.metrics.iter().any(|m| m == top)
    }

    /// A case's row of `results.csv`: values, status, simulated time, message, metrics (empty
    /// cells when the case did not run).
    pub fn result_row(
        &self,
        case: &Case,
        status: &str,
        simulated: f64,
        message: &str,
        summary: Option<&Summary>,
    ) -> String {
        let mut row = self.case_row_prefix(case);
        row.push(',');
        row.push_str(status);
        row.push(',');
        row.push_str(&format!("{simulated}"));
        row.push(',');
        // one line per row: a message's line breaks become spaces
        row.push_str(&csv_cell(&message.replace(['\n', '\r'], " ")));
        let values: Vec<f64> = summary
            .map(|s| summary_columns(s).into_iter().filter(|(n, _)| self.keeps(n)).map(|(_, v)| v).collect())
            .unwrap_or_default();
        // one cell per header column whatever the summary held (empty when the case did not run)
        for k in 0..self.metric_header.len() {
            row.push(',');
            if let Some(v) = values.get(k) {
                row.push_str(&format!("{v}"));
            }
        }
        row
    }
}

/// One random draw of a dispersion.
fn draw(d: &Dispersion, rng: &mut Rng) -> toml::Value {
    let (lo, hi) = (d.low.unwrap_or(f64::NEG_INFINITY), d.high.unwrap_or(f64::INFINITY));
    match d.kind {
        Distribution::Uniform => toml::Value::Float(lo + (hi - lo) * rng.uniform()),
        Distribution::LogUniform => toml::Value::Float((lo.ln() + (hi.ln() - lo.ln()) * rng.uniform()).exp()),
        Distribution::Normal => {
            let (m, s) = (d.mean.unwrap_or(0.0), d.std.unwrap_or(1.0));
            // truncated by redrawing; validation keeps the kept share reasonable, and the cap
            // makes a pathological case end (at the nearer bound) rather than loop
            for _ in 0..10_000 {
                let x = m + s * rng.normal();
                if x >= lo && x <= hi {
                    return toml::Value::Float(x);
                }
            }
            toml::Value::Float(m.clamp(lo, hi))
        }
        Distribution::UnitVector => {
            let lo = d.low.unwrap_or(1.0);
            let hi = d.high.unwrap_or(lo);
            let norm = lo + (hi - lo) * rng.uniform();
            let u = match (d.cone_axis, d.cone_half_angle_deg) {
                (Some(axis), Some(half)) => rng.unit_vector_in_cone(axis, half.to_radians()),
                _ => rng.unit_vector(),
            };
            toml::Value::Array(u.iter().map(|x| toml::Value::Float(x * norm)).collect())
        }
    }
}
