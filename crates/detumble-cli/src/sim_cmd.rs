//! `detumble run` and `detumble scenarios`: one detumbling run (the paper's Section 4) and the
//! built-in scenarios.

use crate::dynamics_cmd::write_stdout;
use crate::figures::run_figures;
use anyhow::{Context, Result};
use clap::Args;
use detumble::paper::METRIC_WINDOW;
use detumble::sim::builtin::{find, BUILTIN};
use detumble::sim::output::{parse_scenario, run_to_folder_with, RunOptions, RunReport, TimeseriesFormat};
use detumble::sim::Scenario;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `detumble run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// A built-in scenario name (see `detumble scenarios`) or a TOML file; `sim2_ppasmc` when
    /// omitted.
    scenario: Option<String>,
    /// Output folder (the run writes into OUT/NAME/).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Override a scenario field, e.g. `--set duration=60 --set contact.friction.mu=0.2`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Do not draw figures.
    #[arg(long)]
    no_plots: bool,
    /// Also write OUT/NAME/report.html: a 3-D replay, the figures and the metrics in one
    /// self-contained page (docs/report.md).
    #[arg(long)]
    report: bool,
    /// Which time-series files each run writes: `npz` (default, `timeseries.npz`, about a
    /// tenth of the CSV), `csv` (`timeseries.csv`, streamed, full precision) or `both`
    /// (docs/outputs.md).
    #[arg(long, value_name = "npz|csv|both", default_value = "npz")]
    timeseries: TimeseriesFormat,
    /// Sample period of timeseries.npz [s], a whole number of record_dt (default 0.04 s, 25 Hz;
    /// `--npz-dt 0.01` keeps every record of the default record_dt).
    #[arg(long, value_name = "SECONDS")]
    npz_dt: Option<f64>,
    /// Keep the record points on the simulation's thread. By default, on a machine with two
    /// cores or more, they are evaluated and recorded on a second thread; the records are the
    /// same, bit for bit (docs/performance.md).
    #[arg(long)]
    one_thread: bool,
}

/// Loads a scenario by built-in name or file path, with overrides. Errors name the source,
/// line and field once (the library's located errors, without a second prefix).
pub fn load_scenario(spec: &str, set: &[String]) -> Result<Scenario> {
    if let Some(b) = find(spec) {
        return Ok(parse_scenario(b.toml, &format!("built-in scenario '{}'", b.name), set)?);
    }
    let path = Path::new(spec);
    if !path.is_file() {
        let names: Vec<&str> = BUILTIN.iter().map(|b| b.name).collect();
        anyhow::bail!("'{spec}' is neither a built-in scenario ({}) nor a file", names.join(", "));
    }
    let text = read_text(path)?;
    Ok(parse_scenario(&text, &path.display().to_string(), set)?)
}

/// Reads a UTF-8 text input of at most 64 MiB; errors name the path.
pub fn read_text(path: &Path) -> Result<String> {
    const MAX: u64 = 64 << 20;
    let meta = std::fs::metadata(path).map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    if !meta.is_file() {
        anyhow::bail!("{}: not a file", path.display());
    }
    if meta.len() > MAX {
        anyhow::bail!("{}: {} bytes; inputs of at most {MAX} bytes are read", path.display(), meta.len());
    }
    std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))
}

/// Progress of a run on stderr: a redrawn bar on a terminal, a line per 10 % otherwise (logs,
/// CI) and for runs in parallel (`lines = true`).
pub fn progress_bar(name: String, lines: bool) -> impl FnMut(f64, f64) {
    use std::io::IsTerminal as _;
    let lines = lines || !std::io::stderr().is_terminal();
    let mut last = std::time::Instant::now();
    let start = last;
    let mut next_decile = 1;
    move |t, total| {
        if lines {
            let frac = (t / total).clamp(0.0, 1.0);
            if frac * 10.0 >= next_decile as f64 - 1e-9 {
                next_decile = (frac * 10.0).floor() as i32 + 1;
                let el = start.elapsed().as_secs_f64();
                eprintln!("{name:<18} {:3.0}%  t = {t:6.1} s of {total:.0} s  ({el:5.1} s elapsed)", 100.0 * frac);
            }
            return;
        }
        if last.elapsed().as_secs_f64() > 0.5 || t >= total {
            last = std::time::Instant::now();
            let frac = (t / total).clamp(0.0, 1.0);
            let filled = (frac * 30.0) as usize;
            let el = start.elapsed().as_secs_f64();
            let eta = if frac > 0.0 { el * (1.0 - frac) / frac } else { 0.0 };
            let mut err = std::io::stderr().lock();
            let _ = write!(
                err,
                "\r{name:<18} [{}{}] {:5.1}% t = {t:6.1} s  ({el:4.1} s elapsed, ~{eta:4.1} s left) ",
                "#".repeat(filled),
                ".".repeat(30 - filled),
                100.0 * frac
            );
            if t >= total {
                let _ = writeln!(err);
            }
        }
    }
}

/// Runs `detumble run`; returns the process exit code (0 ran, 1 stop rule not met or released
/// by the supervisor, 2 error).
pub fn run_run(args: RunArgs) -> Result<u8> {
    let spec = args.scenario.as_deref().unwrap_or("sim2_ppasmc");
    let scenario = load_scenario(spec, &args.set)?;
    let stop_rule = scenario.stop_omega_deg.is_some();
    let name = scenario.name.clone();
    let options = RunOptions {
        replay_rate: args.report.then_some(detumble::report::REPLAY_RATE),
        commit: Some(crate::COMMIT.into()),
        timeseries: args.timeseries,
        npz_dt: args.npz_dt,
        record_thread: !args.one_thread,
    };
    let (report, rec) = run_to_folder_with(scenario, &args.out, METRIC_WINDOW, &options, progress_bar(name, false))?;
    if !args.no_plots {
        run_figures(&rec, &report.folder)?;
    }
    if args.report {
        let path = detumble::report::write_run_report(&rec, &report).context("writing report.html")?;
        eprintln!("wrote {}", path.display());
    }
    let mut s = String::new();
    print_summary(&mut s, &report);
    write_stdout(&s)?;
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(e) = &report.error {
        eprintln!("error: {e} (the files up to the failure are in {})", report.folder.display());
        return Ok(2);
    }
    Ok(if (stop_rule && report.status != "detumbled") || report.release.is_some() { 1 } else { 0 })
}

fn print_summary(s: &mut String, r: &RunReport) {
    let m = &r.summary;
    let _ = writeln!(
        s,
        "{}: {} after {:.1} s simulated in {:.2} s wall (real-time factor {:.0})",
        r.name,
        r.status,
        r.simulated_time,
        r.wall_time,
        r.simulated_time / r.wall_time.max(1e-9)
    );
    if let Some(rel) = &r.release {
        let how = if rel.separated { "tips separated" } else { "a tip still touched at max_release_time" };
        let _ = writeln!(s, "  released                 at t = {:.3} s: {} ({how})", rel.t, rel.message);
    }
    let _ = writeln!(s, "  first contact            {:.2} s", m.first_contact);
    let _ = writeln!(s, "  omega_y slope            {:.5} deg/s^2", m.angular_acceleration_y);
    let _ = writeln!(s, "  |omega| slope            {:.5} deg/s^2", m.angular_deceleration);
    if m.time_to_stop.is_finite() {
        let _ = writeln!(s, "  time to stop             {:.2} s", m.time_to_stop);
    }
    let _ =
        writeln!(s, "  final |omega|            {:.3} deg/s (nutation {:.3} deg/s)", m.final_omega, m.final_nutation);
    let _ = writeln!(s, "  displacement range       {:.4} m", m.displacement_range);
    let _ = writeln!(s, "  contact duty             {:.3}, {:.3}", m.contact_duty[0], m.contact_duty[1]);
    let _ = writeln!(
        s,
        "  mean normal force        {:.3}, {:.3} N (in contact: y {:.3}, {:.3} N)",
        m.normal_force_mean[0],
        m.normal_force_mean[1],
        m.normal_force_in_contact[0][1],
        m.normal_force_in_contact[1][1]
    );
    let _ = writeln!(
        s,
        "  arm-1 joint errors       {:?} deg (window {:?} s)",
        m.joint_error_mean_deg.map(|x| (x * 1e4).round() / 1e4),
        m.window
    );
    let _ = writeln!(s, "  tip distance range       {:.4} m", m.tip_distance_range);
    let _ = writeln!(s, "  clamp events             {}, {}", m.clamp_events[0], m.clamp_events[1]);
    if !r.non_tip_contacts.is_empty() {
        let names: Vec<&str> = r.non_tip_contacts.iter().map(|c| c.shape.as_str()).collect();
        let _ = writeln!(s, "  NON-TIP CONTACT          {} (see the warnings)", names.join(", "));
    }
    let _ = writeln!(s, "  files                    {}", r.folder.display());
}

/// Arguments of `detumble scenarios`.
#[derive(Args, Debug)]
pub struct ScenariosArgs {
    /// Print this scenario's TOML (with every default filled in).
    #[arg(long)]
    show: Option<String>,
}

/// Runs `detumble scenarios`.
pub fn run_scenarios(args: ScenariosArgs) -> Result<()> {
    if let Some(name) = args.show {
        let sc = load_scenario(&name, &[])?;
        return write_stdout(&toml::to_string(&sc)?);
    }
    let mut s = String::new();
    for b in BUILTIN {
        let _ = writeln!(s, "{:<20} {}", b.name, b.description);
    }
    write_stdout(&s)
}
