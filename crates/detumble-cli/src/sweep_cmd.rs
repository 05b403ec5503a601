//! `detumble sweep`: parameter sweeps and Monte Carlo over a scenario (`docs/sweeps.md`).

use crate::plot::{save, save_map, Chart, MapChart, Series, Style};
use anyhow::{Context, Result};
use clap::Args;
use detumble::sweep::figure::{binned_means, FigureColumn};
use detumble::sweep::{collect, run_cases, slurm_script, RunSettings, Sweep, SweepFolder, SweepSpec};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Arguments of `detumble sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The sweep specification (TOML; docs/sweeps.md), or a built-in sweep's file in sweeps/.
    #[arg(required_unless_present = "collect")]
    spec: Option<PathBuf>,
    /// Output folder (the sweep writes into OUT/NAME/).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Worker threads (default: the number of cores).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Continue an interrupted sweep in OUT/NAME/ (the cases without a result).
    #[arg(long)]
    resume: bool,
    /// Run only case K (0-based), e.g. as one task of a Slurm array.
    #[arg(long, value_name = "K")]
    case: Option<u64>,
    /// Write OUT/NAME/sweep.sbatch, a Slurm job array of one task per case (at most --jobs at
    /// once), instead of running.
    #[arg(long, conflicts_with = "case")]
    slurm: bool,
    /// Keep every case's run folder (OUT/NAME/runs/case_NNNNNN/, with its time series).
    #[arg(long)]
    keep_runs: bool,
    /// Merge the per-case results of the sweep folder DIR into results.csv (after a Slurm array).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["spec", "case", "slurm", "resume", "keep_runs"])]
    collect: Option<PathBuf>,
    /// Do not draw figures.
    #[arg(long)]
    no_plots: bool,
}

/// Runs `detumble sweep`; returns the exit code (0: every case asked for has a result, whatever
/// its status; 1: `--collect` found cases missing; 2: error, before any case ran for a bad spec).
pub fn run_sweep(args: SweepArgs) -> Result<u8> {
    if let Some(dir) = &args.collect {
        let folder = SweepFolder::open(dir)?;
        let missing = collect(&folder)?;
        eprintln!("wrote {}", folder.path().join("results.csv").display());
        if !missing.is_empty() {
            let shown: Vec<String> = missing.iter().take(20).map(u64::to_string).collect();
            eprintln!(
                "{} cases have no result yet: {}{}",
                missing.len(),
                shown.join(", "),
                if missing.len() > 20 { ", ..." } else { "" }
            );
            return Ok(1);
        }
        if !args.no_plots {
            figures(&folder)?;
        }
        return Ok(0);
    }
    let spec_path = args.spec.as_deref().context("a sweep specification is required")?;
    let text = crate::sim_cmd::read_text(spec_path)?;
    let base_dir = spec_path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    // every case's scenario is built and checked here, before anything runs or is written
    let sweep = Sweep::parse(&text, &spec_path.display().to_string(), base_dir)?;
    let n = sweep.case_count();
    if let Some(k) = args.case {
        if k >= n {
            anyhow::bail!("--case {k}: the sweep has {n} cases (0 to {})", n - 1);
        }
    }
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        anyhow::bail!("--jobs must be at least 1");
    }
    let folder = SweepFolder::create(&args.out, &sweep, args.resume || args.case.is_some())?;
    if args.slurm {
        let exe = std::env::current_exe().context("locating the detumble binary")?;
        let spec_abs =
            std::fs::canonicalize(spec_path).with_context(|| format!("resolving {}", spec_path.display()))?;
        let out_abs = std::fs::canonicalize(&args.out).with_context(|| format!("resolving {}", args.out.display()))?;
        let logs = folder.path().join("slurm");
        std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
        let script = slurm_script(&folder, n, jobs, &exe, &spec_abs, &out_abs);
        detumble::files::write_file(folder.path(), "sweep.sbatch", script.as_bytes())?;
        println!("wrote {}", folder.path().join("sweep.sbatch").display());
        println!("submit it with `sbatch {}`;", folder.path().join("sweep.sbatch").display());
        println!("then merge with `detumble sweep --collect {}`", folder.path().display());
        return Ok(0);
    }
    let ids: Vec<u64> = match args.case {
        Some(k) => vec![k],
        None => folder.pending(n),
    };
    eprintln!(
        "sweep {}: {n} cases, {} to run on {} thread(s), results in {}",
        sweep.spec.name,
        ids.len(),
        jobs.min(ids.len().max(1)),
        folder.path().display()
    );
    let start = std::time::Instant::now();
    let done = Mutex::new(0usize);
    let total = ids.len();
    let settings = RunSettings { jobs, keep_runs: args.keep_runs };
    let outcomes = run_cases(&sweep, &folder, &ids, &settings, |o| {
        let mut k = done.lock().unwrap_or_else(|p| p.into_inner());
        *k += 1;
        let el = start.elapsed().as_secs_f64();
        let eta = el / *k as f64 * (total - *k) as f64;
        let msg = if o.message.is_empty() { String::new() } else { format!(": {}", o.message) };
        eprintln!(
            "[{k}/{total}] {} {} ({:.1} s wall; {el:.0} s elapsed, ~{eta:.0} s left){msg}",
            detumble::sweep::case_name(o.id),
            o.status,
            o.wall_time
        );
    })?;
    if args.case.is_some() {
        return Ok(0);
    }
    let missing = collect(&folder)?;
    let mut counts: Vec<(String, usize)> = Vec::new();
    for o in &outcomes {
        match counts.iter_mut().find(|(s, _)| *s == o.status) {
            Some(c) => c.1 += 1,
            None => counts.push((o.status.clone(), 1)),
        }
    }
    let counts: Vec<String> = counts.iter().map(|(s, c)| format!("{c} {s}")).collect();
    eprintln!(
        "ran {} cases in {:.1} s ({}); wrote {}",
        outcomes.len(),
        start.elapsed().as_secs_f64(),
        if counts.is_empty() { "none to run".to_string() } else { counts.join(", ") },
        folder.path().join("results.csv").display()
    );
    if !missing.is_empty() {
        eprintln!("{} cases have no result (their result files could not be written)", missing.len());
        return Ok(2);
    }
    if !args.no_plots {
        figures(&folder)?;
    }
    Ok(0)
}

/// A minimal CSV reader for the files detumble writes (quoted cells only in text columns).
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|line| {
            let mut cells = Vec::new();
            let mut cur = String::new();
            let mut quoted = false;
            let mut chars = line.chars().peekable();
            while let Some(c) = chars.next() {
                match c {
                    '"' if quoted && chars.peek() == Some(&'"') => {
                        cur.push('"');
                        chars.next();
                    }
                    '"' => quoted = !quoted,
                    ',' if !quoted => cells.push(std::mem::take(&mut cur)),
                    c => cur.push(c),
                }
            }
            cells.push(cur);
            cells
        })
        .collect()
}

/// The figures the spec asks for, from `results.csv`.
fn figures(folder: &SweepFolder) -> Result<()> {
    let spec_text = std::fs::read_to_string(folder.path().join("sweep.toml"))?;
    let spec: SweepSpec =
        detumble::sim::parse::parse_table(&spec_text, "sweep.toml", "sweep", |s: &SweepSpec| s.validate())?;
    let table = parse_csv(&std::fs::read_to_string(folder.path().join("results.csv"))?);
    let Some((header, rows)) = table.split_first() else { return Ok(()) };
    let col = |name: &str| -> Result<FigureColumn> {
        FigureColumn::resolve(header, name)
            .with_context(|| format!("figure: `{name}` is not a column of results.csv ({})", header.join(", ")))
    };
    let plain = |name: &str| -> Result<usize> {
        match col(name)? {
            FigureColumn::Plain(k) => Ok(k),
            _ => anyhow::bail!("figure: `{name}` groups lines and must be a plain column of results.csv"),
        }
    };
    let dir = folder.path().join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let on_grid = |path: &str| {
        spec.axis
            .iter()
            .any(|a| a.path == path || path.strip_prefix(a.path.as_str()).is_some_and(|r| r.starts_with('[')))
    };
    for (i, p) in spec.plot.iter().enumerate() {
        let (cx, cm) = (col(&p.x)?, col(&p.metric)?);
        let groups: Vec<(String, Vec<&Vec<String>>)> = match &p.lines {
            Some(l) => {
                let kl = plain(l)?;
                let mut g: Vec<(String, Vec<&Vec<String>>)> = Vec::new();
                for r in rows {
                    let key = r.get(kl).cloned().unwrap_or_default();
                    match g.iter_mut().find(|(k, _)| *k == key) {
                        Some(e) => e.1.push(r),
                        None => g.push((key, vec![r])),
                    }
                }
                g.into_iter().map(|(k, v)| (format!("{l} = {k}"), v)).collect()
            }
            None => vec![(String::new(), rows.iter().collect())],
        };
        let grid = on_grid(&p.x);
        let bins = if grid { None } else { p.bins };
        let style = if grid || bins.is_some() { Style::Line } else { Style::Points };
        let series = groups
            .into_iter()
            .map(|(label, rs)| {
                let pts: Vec<(f64, f64)> = rs.iter().map(|r| (cx.value(r), cm.value(r))).collect();
                // on a grid axis, the draws at one value are averaged into one point of the line;
                // a binned dispersion draws each bin's mean
                let mut points: Vec<(f64, f64)> = match bins {
                    Some(b) => binned_means(&pts, b as usize),
                    None if grid => mean_by(pts.into_iter().map(|(x, y)| ((x, 0.0), y)))
                        .into_iter()
                        .map(|((x, _), y)| (x, y))
                        .collect(),
                    None => pts,
                };
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Series { label, points, style }
            })
            .collect();
        let draws = match bins {
            Some(b) => format!(" (means in {b} bins)"),
            None if grid && spec.draws > 1 => format!(" (mean of {} draws)", spec.draws),
            None => String::new(),
        };
        let chart = Chart {
            title: format!("{}: {} against {}{draws}", spec.name, p.metric, p.x),
            x_label: p.x.clone(),
            y_label: p.metric.clone(),
            series,
            equal_aspect: false,
        };
        save(&chart, &dir.join(format!("plot{}_{}", i + 1, file_safe(&p.metric))))?;
    }
    for (i, m) in spec.map.iter().enumerate() {
        let (cx, cy, cm) = (col(&m.x)?, col(&m.y)?, col(&m.metric)?);
        let cells = on_grid(&m.x) && on_grid(&m.y);
        let raw = rows.iter().map(|r| ((cx.value(r), cy.value(r)), cm.value(r)));
        // a grid cell shows the mean of its draws
        let points = if cells { mean_by(raw) } else { raw.collect() };
        let draws = if cells && spec.draws > 1 { format!(" (mean of {} draws)", spec.draws) } else { String::new() };
        let chart = MapChart {
            title: format!("{}: {}{draws}", spec.name, m.metric),
            x_label: m.x.clone(),
            y_label: m.y.clone(),
            value_label: m.metric.clone(),
            points: points.into_iter().map(|((x, y), v)| (x, y, v)).collect(),
            cells,
        };
        save_map(&chart, &dir.join(format!("map{}_{}", i + 1, file_safe(&m.metric))))?;
    }
    Ok(())
}

/// The mean of the finite values at each distinct key, in first-seen order (NaN where none is
/// finite).
fn mean_by(items: impl Iterator<Item = ((f64, f64), f64)>) -> Vec<((f64, f64), f64)> {
    let mut acc: Vec<((f64, f64), f64, usize)> = Vec::new();
    for (k, v) in items {
        let e = match acc
            .iter_mut()
            .position(|(key, _, _)| key.0.to_bits() == k.0.to_bits() && key.1.to_bits() == k.1.to_bits())
        {
            Some(i) => &mut acc[i],
            None => {
                acc.push((k, 0.0, 0));
                acc.last_mut().expect("just pushed")
            }
        };
        if v.is_finite() {
            e.1 += v;
            e.2 += 1;
        }
    }
    acc.into_iter().map(|(k, s, n)| (k, if n > 0 { s / n as f64 } else { f64::NAN })).collect()
}

/// A file-name-safe form of a column name.
fn file_safe(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect()
}
