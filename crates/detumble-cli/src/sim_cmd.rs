//! `detumble run`, `detumble scenarios` and `detumble paper`: the paper's Section 4.

use crate::dynamics_cmd::write_stdout;
use crate::plot::{save, Chart, Series, Style};
use anyhow::{Context, Result};
use clap::Args;
use detumble::files::OutDir;
use detumble::sim::builtin::{find, BUILTIN};
use detumble::sim::output::{parse_scenario, run_to_folder_with, RunOptions, RunReport};
use detumble::sim::record::Recorder;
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
fn progress_bar(name: &str, lines: bool) -> impl FnMut(f64, f64) + '_ {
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

/// Runs `detumble run`; returns the process exit code (0 ran, 1 stop rule not met, 2 error).
pub fn run_run(args: RunArgs) -> Result<u8> {
    let spec = args.scenario.as_deref().unwrap_or("sim2_ppasmc");
    let scenario = load_scenario(spec, &args.set)?;
    let stop_rule = scenario.stop_omega_deg.is_some();
    let name = scenario.name.clone();
    let options = RunOptions { replay_rate: args.report.then_some(detumble::report::REPLAY_RATE) };
    let (report, rec) = run_to_folder_with(scenario, &args.out, [400.0, 500.0], &options, progress_bar(&name, false))?;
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
    if let Some(e) = &report.error {
        eprintln!("error: {e} (the files up to the failure are in {})", report.folder.display());
        return Ok(2);
    }
    Ok(if stop_rule && report.status != "detumbled" { 1 } else { 0 })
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
    let _ = writeln!(s, "  first contact            {:.2} s", m.first_contact);
    let _ = writeln!(s, "  omega_y slope            {:.5} deg/s^2", m.angular_acceleration_y);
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

fn series(rec: &Recorder, name: &str, window: (f64, f64), scale: f64, label: &str) -> Series {
    let t = rec.column("t").unwrap_or(&[]);
    let y = rec.column(name).unwrap_or(&[]);
    Series {
        label: label.into(),
        points: t
            .iter()
            .zip(y)
            .filter(|(t, _)| **t >= window.0 && **t <= window.1)
            .map(|(t, y)| (*t, y * scale))
            .collect(),
        style: Style::Line,
    }
}

fn window_of(rec: &Recorder) -> (f64, f64) {
    let tend = rec.column("t").and_then(|t| t.last().copied()).unwrap_or(0.0);
    if tend >= 500.0 {
        (400.0, 500.0)
    } else {
        (0.0, tend)
    }
}

/// The figures of one run (PNG and SVG) into `folder`.
fn run_figures(rec: &Recorder, folder: &Path) -> Result<()> {
    let all = (0.0, f64::INFINITY);
    let w = window_of(rec);
    let chart = |title: &str, y: &str, s: Vec<Series>| Chart {
        title: title.into(),
        x_label: "time [s]".into(),
        y_label: y.into(),
        series: s,
        equal_aspect: false,
    };
    save(
        &chart(
            "Target angular velocity (world)",
            "omega [deg/s]",
            ["x", "y", "z"]
                .iter()
                .map(|a| series(rec, &format!("omega_{a}"), all, 1.0, &format!("omega_{a}")))
                .collect(),
        ),
        &folder.join("omega"),
    )?;
    save(
        &chart(
            "Tip-to-surface distance (negative: contact)",
            "gap [mm]",
            (1..=6).map(|k| series(rec, &format!("tip{k}_gap"), w, 1000.0, &format!("tip {k}"))).collect(),
        ),
        &folder.join("tip_gaps"),
    )?;
    save(
        &chart(
            "Normal force of each effector",
            "F_p [N]",
            (1..=2).map(|a| series(rec, &format!("arm{a}_Fp"), all, 1.0, &format!("effector {a}"))).collect(),
        ),
        &folder.join("effector_force"),
    )?;
    save(
        &chart(
            "Contact torque on the target (about its CoM)",
            "torque [N m]",
            ["x", "y", "z"].iter().map(|a| series(rec, &format!("torque_{a}"), w, 1.0, &format!("T_{a}"))).collect(),
        ),
        &folder.join("contact_torque"),
    )?;
    save(
        &chart(
            "Sphere-joint tracking error, arm 1",
            "error [deg]",
            (5..=7)
                .map(|k| series(rec, &format!("arm1_e{k}"), w, 180.0 / std::f64::consts::PI, &format!("joint {k}")))
                .collect(),
        ),
        &folder.join("sphere_joint_error"),
    )?;
    save(
        &chart(
            "Sphere-joint torques, arm 1",
            "torque [N m]",
            (5..=7).map(|k| series(rec, &format!("arm1_Q{k}"), w, 1.0, &format!("joint {k}"))).collect(),
        ),
        &folder.join("sphere_joint_torque"),
    )?;
    save(
        &chart(
            "Effector drive error",
            "x_c error [mm]",
            (1..=2).map(|a| series(rec, &format!("arm{a}_e_xc"), w, 1000.0, &format!("effector {a}"))).collect(),
        ),
        &folder.join("effector_error"),
    )?;
    save(
        &chart(
            "Joint 1-4 torques, arm 1",
            "torque [N m]",
            (1..=4).map(|k| series(rec, &format!("arm1_Q{k}"), w, 1.0, &format!("joint {k}"))).collect(),
        ),
        &folder.join("joint_torques"),
    )?;
    save(
        &chart(
            "Contact force on the target (world)",
            "force [N]",
            ["x", "y", "z"].iter().map(|a| series(rec, &format!("force_{a}"), w, 1.0, &format!("F_{a}"))).collect(),
        ),
        &folder.join("target_force"),
    )?;
    save(
        &chart("Normal force of tip 1", "F_n [N]", vec![series(rec, "tip1_Fn", w, 1.0, "tip 1")]),
        &folder.join("tip1_force"),
    )?;
    Ok(())
}

/// The paper's comparison figures: one channel of two runs overlaid, over `window` [s].
#[allow(clippy::too_many_arguments)]
fn compare(
    a: (&Recorder, &str),
    b: (&Recorder, &str),
    channel: &str,
    scale: f64,
    window: (f64, f64),
    title: &str,
    y: &str,
    path: &Path,
) -> Result<()> {
    let s = vec![series(a.0, channel, window, scale, a.1), series(b.0, channel, window, scale, b.1)];
    save(
        &Chart { title: title.into(), x_label: "time [s]".into(), y_label: y.into(), series: s, equal_aspect: false },
        path,
    )
}

/// Counterparts of the paper's Figs. 15-22, comparing the runs of each study.
/// Figs. 12 and 13: the performance boundaries over time (the paper's two examples and Table
/// 4's) and the error transformation `theta(e)` at several widths.
fn boundary_figures(out: &Path) -> Result<()> {
    use detumble::control::{Boundary, BoundaryFn, Funnel};
    let traditional = BoundaryFn::Exponential { alpha0: 0.71, alpha_inf: 0.01, rate: 0.5 };
    let proposed = BoundaryFn::Gaussian { p1: 0.7, p2: 0.05, p3: 0.1, p4: 0.01 };
    let curve = |b: &BoundaryFn, label: &str| Series {
        label: label.into(),
        points: (0..=600).map(|k| 0.05 * k as f64).map(|t| (t, b.eval(t).0)).collect(),
        style: Style::Line,
    };
    save(
        &Chart {
            title: "Fig. 12: performance boundaries".into(),
            x_label: "time [s]".into(),
            y_label: "alpha [rad or m]".into(),
            series: vec![
                curve(&traditional, "traditional 0.7 exp(-0.5 t) + 0.01"),
                curve(&proposed, "proposed 0.7 exp(-0.05 (t - 0.1)^2) + 0.01"),
                curve(&BoundaryFn::PAPER_ARM, "Table 4 p_arm [rad]"),
                curve(&BoundaryFn::PAPER_CLAW, "Table 4 p_claw [m]"),
            ],
            equal_aspect: false,
        },
        &out.join("fig12_boundaries"),
    )?;
    let funnel = Funnel::default();
    let series: Vec<Series> = [0.0, 1.0, 2.0, 4.0]
        .iter()
        .map(|&t| {
            let a = traditional.eval(t);
            Series {
                label: format!("t = {t} s (alpha = {:.3})", a.0),
                points: (-99..=99)
                    .map(|k| 0.0099 * k as f64 * a.0)
                    .map(|e| (e, funnel.transform(e, 0.0, a).theta))
                    .collect(),
                style: Style::Line,
            }
        })
        .collect();
    save(
        &Chart {
            title: "Fig. 13: transformed error under the traditional boundary".into(),
            x_label: "error e [rad]".into(),
            y_label: "transformed error theta [-]".into(),
            series,
            equal_aspect: false,
        },
        &out.join("fig13_transformation"),
    )
}

fn paper_figures(recs: &[Recorder], out: &Path) -> Result<()> {
    boundary_figures(out)?;
    let (p, s, d, u) = (&recs[0], &recs[1], &recs[2], &recs[3]);
    let (wp, ws) = (window_of(p), window_of(s));
    let w = (wp.0.max(ws.0), wp.1.min(ws.1));
    let all = (0.0, f64::INFINITY);
    let deg = 180.0 / std::f64::consts::PI;
    let sim1 = (0.0, 120.0);
    compare(
        (d, "deformable"),
        (u, "undeformable"),
        "tip1_Fn",
        1.0,
        sim1,
        "Fig. 15: contact force of one tip (Sim. 1, SMC)",
        "F_n [N]",
        &out.join("fig15_tip_force"),
    )?;
    compare(
        (d, "deformable"),
        (u, "undeformable"),
        "torque_y",
        1.0,
        sim1,
        "Fig. 16a: contact torque on the target, y (Sim. 1)",
        "T_y [N m]",
        &out.join("fig16a_torque"),
    )?;
    compare(
        (d, "deformable"),
        (u, "undeformable"),
        "force_y",
        1.0,
        sim1,
        "Fig. 16b: contact force on the target, y (Sim. 1)",
        "F_y [N]",
        &out.join("fig16b_force"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "arm1_e5",
        deg,
        w,
        "Fig. 17a: sphere-joint tracking error (joint 5, arm 1)",
        "error [deg]",
        &out.join("fig17a_sphere_error"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "arm1_Q5",
        1.0,
        w,
        "Fig. 17b: sphere-joint torque (joint 5, arm 1)",
        "torque [N m]",
        &out.join("fig17b_sphere_torque"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "arm1_e_xc",
        1000.0,
        w,
        "Fig. 18a: effector tracking error (arm 1)",
        "x_c error [mm]",
        &out.join("fig18a_effector_error"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "arm1_Q_xc",
        1.0,
        w,
        "Fig. 18b: effector drive force (arm 1)",
        "force [N]",
        &out.join("fig18b_effector_force"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "tip1_gap",
        1000.0,
        w,
        "Fig. 19: tip-to-surface distance, tip 1 (negative: contact)",
        "gap [mm]",
        &out.join("fig19_tip_gap"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "torque_y",
        1.0,
        w,
        "Fig. 20a: contact torque on the target, y",
        "T_y [N m]",
        &out.join("fig20a_torque"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "tip1_Fn",
        1.0,
        w,
        "Fig. 20b: contact force of one tip",
        "F_n [N]",
        &out.join("fig20b_tip_force"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "omega_y",
        1.0,
        all,
        "Fig. 21: target angular velocity, y",
        "omega_y [deg/s]",
        &out.join("fig21_omega_y"),
    )?;
    compare(
        (p, "PPASMC"),
        (s, "SMC"),
        "arm1_Q1",
        1.0,
        w,
        "Fig. 22: joint 1 torque, arm 1",
        "torque [N m]",
        &out.join("fig22_joint1_torque"),
    )?;
    Ok(())
}

/// Arguments of `detumble paper`.
#[derive(Args, Debug)]
pub struct PaperArgs {
    /// Output folder.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
    /// Override a field of every scenario, e.g. `--set duration=60`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Do not draw figures.
    #[arg(long)]
    no_plots: bool,
    /// Do not write report.html (the 3-D replay of the four runs, Table 5, claims, figures).
    #[arg(long)]
    no_report: bool,
}

struct Row {
    name: &'static str,
    paper: [&'static str; 2],
    ours: [String; 2],
}

fn fmt3(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "))
}

/// The Table 5 comparison (PPASMC, SMC) with the paper's values beside ours.
fn table5(p: &RunReport, s: &RunReport) -> Vec<Row> {
    let (a, b) = (&p.summary, &s.summary);
    let both = |f: &dyn Fn(&detumble::sim::metrics::Summary) -> String| [f(a), f(b)];
    vec![
        Row {
            name: "Angular acceleration of target, omega_y slope [deg/s^2]",
            paper: ["-0.0177", "-0.0101"],
            ours: both(&|m| format!("{:.4}", m.angular_acceleration_y)),
        },
        Row {
            name: "Variation range of the target displacement [m]",
            paper: ["0.0083", "0.0247"],
            ours: both(&|m| format!("{:.4}", m.displacement_range)),
        },
        Row {
            name: "Variation range of the target displacement relative to the base [m]",
            paper: ["-", "-"],
            ours: both(&|m| format!("{:.4}", m.displacement_range_relative)),
        },
        Row {
            name: "Mean normal force of effector 1, in contact [N]",
            paper: ["[0.061, 0.350, 0.010]", "[0.027, 0.177, 0.012]"],
            ours: both(&|m| fmt3(&m.normal_force_in_contact[0])),
        },
        Row {
            name: "Mean normal force of effector 2, in contact [N]",
            paper: ["[-0.063, -0.351, 0.031]", "[-0.041, -0.177, 0.029]"],
            ours: both(&|m| fmt3(&m.normal_force_in_contact[1])),
        },
        Row {
            name: "Mean resultant force on the target, in contact [N]",
            paper: ["[5e-4, 0, 6e-4]", "[7e-4, 0, 2e-3]"],
            ours: both(&|m| {
                format!("[{:.1e}, {:.1e}, {:.1e}]", m.force_in_contact[0], m.force_in_contact[1], m.force_in_contact[2])
            }),
        },
        Row {
            name: "Mean resultant torque on the target, in contact [N m]",
            paper: ["[-0.038, -0.070, 0.052]", "[-0.030, -0.040, 0.025]"],
            ours: both(&|m| fmt3(&m.torque_in_contact)),
        },
        Row {
            name: "Mean tracking error of arm-1 joints 1-7, 400-500 s [deg]",
            paper: ["[0.026 0.022 0.014 0.007 0.003 0.093 0.093]", "[0.183 0.038 0.090 0.009 0.006 0.109 0.109]"],
            ours: both(&|m| {
                format!("[{}]", m.joint_error_mean_deg.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(" "))
            }),
        },
        Row {
            name: "Variation range of tip-to-face-centre distance, 400-500 s [m]",
            paper: ["0.062", "0.075"],
            ours: both(&|m| format!("{:.4}", m.tip_distance_range)),
        },
        Row {
            name: "Contact duty of effectors 1, 2 [-]",
            paper: ["-", "-"],
            ours: both(&|m| format!("{:.3}, {:.3}", m.contact_duty[0], m.contact_duty[1])),
        },
        Row {
            name: "Funnel clamp events (arm 1, arm 2) [-]",
            paper: ["0 (claimed)", "-"],
            ours: both(&|m| format!("{}, {}", m.clamp_events[0], m.clamp_events[1])),
        },
        Row {
            name: "Peak |Q| of arm-1 joints 1-4, 400-500 s [N m]",
            paper: ["-", "-"],
            ours: both(&|m| fmt3(&m.peak_command[..4])),
        },
        Row { name: "Final |omega| [deg/s]", paper: ["-", "-"], ours: both(&|m| format!("{:.3}", m.final_omega)) },
        Row {
            name: "Final nutation sqrt(wx^2 + wz^2) [deg/s]",
            paper: ["< 1.414 (weakened)", "< 1.414 (weakened)"],
            ours: both(&|m| format!("{:.3}", m.final_nutation)),
        },
    ]
}

/// Runs `detumble paper`: both studies (four runs, two at a time), the Table 5 comparison and
/// the check of the paper's claims as Markdown and CSV, and every run's files and figures.
/// Returns the exit code (0: all ran and every claim holds; 1: a run diverged or a claim is not
/// met; errors are 2).
pub fn run_paper(args: PaperArgs) -> Result<u8> {
    let names = ["sim2_ppasmc", "sim2_smc", "sim1_deformable", "sim1_undeformable"];
    if let Some(o) = args.set.iter().find(|o| o.split('=').next().map(str::trim) == Some("name")) {
        anyhow::bail!("--set {o}: `paper` names its four runs itself ({}); `name` cannot be set", names.join(", "));
    }
    let scenarios: Vec<Scenario> = names.iter().map(|n| load_scenario(n, &args.set)).collect::<Result<_>>()?;
    let out_dir = OutDir::create(&args.out)?;
    for n in names {
        out_dir.check_run_destination(n)?;
    }
    let t0 = std::time::Instant::now();
    // two workers (2 cores): the two long runs first, one per worker
    let order = [[0usize, 2], [1, 3]];
    let mut results: Vec<Option<Result<(RunReport, Recorder)>>> = (0..4).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = order
            .iter()
            .map(|pair| {
                let jobs: Vec<(usize, Scenario)> = pair.iter().map(|&k| (k, scenarios[k].clone())).collect();
                let out = args.out.clone();
                let options = RunOptions { replay_rate: (!args.no_report).then_some(detumble::report::REPLAY_RATE) };
                scope.spawn(move || {
                    jobs.into_iter()
                        .map(|(k, sc)| {
                            let name = sc.name.clone();
                            eprintln!("running {name} ({} s simulated)", sc.duration);
                            let r = run_to_folder_with(sc, &out, [400.0, 500.0], &options, progress_bar(&name, true))
                                .map_err(anyhow::Error::from);
                            if let Ok((rep, _)) = &r {
                                eprintln!("{name:<18} done: {} ({:.1} s wall)", rep.status, rep.wall_time);
                            }
                            (k, r)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, r) in h.join().expect("worker thread") {
                results[k] = Some(r);
            }
        }
    });
    let mut reports = Vec::new();
    let mut recs = Vec::new();
    for (k, r) in results.into_iter().enumerate() {
        let (rep, rec) = r.expect("every run reported").with_context(|| format!("running {}", names[k]))?;
        if !args.no_plots {
            run_figures(&rec, &rep.folder)?;
        }
        reports.push(rep);
        recs.push(rec);
    }
    if !args.no_plots {
        paper_figures(&recs, &args.out)?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let rows = table5(&reports[0], &reports[1]);
    let mut md = String::new();
    let _ = writeln!(md, "# Reproduction of Table 5 (Simulation 2, 900 s): detumble against the paper\n");
    let _ = writeln!(md, "| quantity | paper PPASMC | detumble PPASMC | paper SMC | detumble SMC |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(md, "| {} | {} | {} | {} | {} |", r.name, r.paper[0], r.ours[0], r.paper[1], r.ours[1]);
    }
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
    let (d, u) = (&reports[2].summary, &reports[3].summary);
    let _ = writeln!(
        md,
        "\n## Simulation 1 (SMC, {:.0} s): deformable against undeformable effectors\n",
        reports[2].simulated_time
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
        fmt3(&d.torque_in_contact),
        fmt3(&u.torque_in_contact)
    );
    let _ = writeln!(
        md,
        "| mean force on the target, in contact [N] | {} | {} |",
        fmt3(&d.force_in_contact),
        fmt3(&u.force_in_contact)
    );
    let claims = detumble::sim::claims::paper_claims(
        &reports[0].summary,
        &reports[1].summary,
        &reports[2].summary,
        &reports[3].summary,
    );
    let held = claims.iter().filter(|c| c.holds).count();
    let _ = writeln!(md, "\n## The paper's claims ({held} of {} hold)\n", claims.len());
    md.push_str(&detumble::sim::claims::claims_markdown(&claims));
    let _ = writeln!(md, "\nAll four runs in {wall:.1} s wall.");
    out_dir.write("table5.md", md.as_bytes())?;
    let mut csv = String::from("quantity,paper_ppasmc,detumble_ppasmc,paper_smc,detumble_smc\n");
    for r in &rows {
        let q = |x: &str| format!("\"{}\"", x.replace('"', "'"));
        let _ = writeln!(csv, "{},{},{},{},{}", q(r.name), q(r.paper[0]), q(&r.ours[0]), q(r.paper[1]), q(&r.ours[1]));
    }
    out_dir.write("table5.csv", csv.as_bytes())?;
    out_dir.write("claims.csv", detumble::sim::claims::claims_csv(&claims).as_bytes())?;
    if !args.no_report {
        let table = detumble::report::Table {
            title: "Table 5 (Simulation 2, 900 s): the paper against detumble".into(),
            header: ["quantity", "paper PPASMC", "detumble PPASMC", "paper SMC", "detumble SMC"]
                .map(String::from)
                .to_vec(),
            rows: rows
                .iter()
                .map(|r| {
                    vec![r.name.to_string(), r.paper[0].into(), r.ours[0].clone(), r.paper[1].into(), r.ours[1].clone()]
                })
                .collect(),
            note: "Departures and their reasons: docs/reproduction.md.".into(),
        };
        let path = detumble::report::write_paper_report(&args.out, &reports, &recs, table, &claims)
            .context("writing report.html")?;
        eprintln!("wrote {}", path.display());
    }
    write_stdout(&md)?;
    eprintln!("wrote {}/table5.md, table5.csv, claims.csv and one folder per run", args.out.display());
    let diverged = reports.iter().any(|r| r.error.is_some());
    if diverged || held < claims.len() {
        eprintln!(
            "exit code 1: {}{} of the paper's {} claims not met (see table5.md and docs/reproduction.md)",
            if diverged { "a run diverged; " } else { "" },
            claims.len() - held,
            claims.len()
        );
        return Ok(1);
    }
    Ok(0)
}

/// Arguments of `detumble compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Two or more run folders (as written by `detumble run` or `paper`) or `summary.json` files.
    #[arg(required = true, num_args = 2..)]
    runs: Vec<PathBuf>,
    /// Also write `compare.md` and `compare.csv` into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Flattens a summary's JSON value into `(name, value)` rows: arrays become `name[i]` (nested:
/// `name[i][j]`); strings and nulls are skipped.
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Number(n) => out.push((prefix.to_string(), n.to_string())),
        serde_json::Value::Bool(b) => out.push((prefix.to_string(), b.to_string())),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, out);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&name, x, out);
            }
        }
        _ => {}
    }
}

/// Runs `detumble compare`: the metrics of two or more runs side by side (units and
/// definitions: `detumble::sim::metrics::Summary`), as Markdown on stdout and, with `--out`,
/// as `compare.md` and `compare.csv`.
pub fn run_compare(args: CompareArgs) -> Result<()> {
    let mut names = Vec::new();
    let mut tables: Vec<Vec<(String, String)>> = Vec::new();
    for p in &args.runs {
        let file = if p.is_dir() { p.join("summary.json") } else { p.clone() };
        let text = read_text(&file)?;
        let v: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not a JSON run summary", file.display()))?;
        let summary = v
            .get("summary")
            .with_context(|| format!("{}: no \"summary\" field (not written by detumble?)", file.display()))?;
        let name = v.get("name").and_then(|n| n.as_str()).unwrap_or("run");
        let status = v.get("status").and_then(|n| n.as_str()).unwrap_or("?");
        names.push(format!("{name} ({status})"));
        let mut rows = Vec::new();
        flatten("", summary, &mut rows);
        tables.push(rows);
    }
    // rows in the order of the first run; a metric missing from a run shows as "-"
    let lookup: Vec<std::collections::HashMap<&str, &str>> =
        tables.iter().map(|t| t.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect()).collect();
    let mut md = format!("| metric | {} |\n|---|{}\n", names.join(" | "), "---|".repeat(names.len()));
    let q = |x: &str| format!("\"{}\"", x.replace('"', "'"));
    let mut csv = format!("metric,{}\n", names.iter().map(|n| q(n)).collect::<Vec<_>>().join(","));
    // Markdown with four significant digits, CSV with every digit (numbers unquoted, missing
    // values empty)
    let short = |v: &str| match v.parse::<f64>() {
        Ok(x) if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) => format!("{x:.3e}"),
        Ok(0.0) => "0".to_string(),
        Ok(x) => format!("{x:.*}", (3 - x.abs().log10().floor() as i32).max(0) as usize),
        Err(_) => v.to_string(),
    };
    for (key, _) in &tables[0] {
        let vals: Vec<&str> = lookup.iter().map(|l| l.get(key.as_str()).copied().unwrap_or("-")).collect();
        let _ = writeln!(md, "| {key} | {} |", vals.iter().map(|v| short(v)).collect::<Vec<_>>().join(" | "));
        let cells: Vec<&str> = vals.iter().map(|v| if *v == "-" { "" } else { v }).collect();
        let _ = writeln!(csv, "{},{}", q(key), cells.join(","));
    }
    write_stdout(&md)?;
    if let Some(out) = &args.out {
        let out = OutDir::create(out)?;
        out.write("compare.md", md.as_bytes())?;
        out.write("compare.csv", csv.as_bytes())?;
    }
    Ok(())
}
