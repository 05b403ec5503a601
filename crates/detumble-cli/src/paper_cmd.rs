//! The paper's studies: the kinematic ones, `detumble envelope`, `detumble effector`,
//! `detumble adjust` and `detumble robot` (Sec. 2.1-2.4, Tables 1 and 3, Fig. 2), and
//! `detumble paper` (Sec. 4, Table 5, the claims). The paper's values and runs are in
//! `detumble::paper`.

use crate::dynamics_cmd::write_stdout;
use crate::figures;
use crate::plot::{save, Chart, Series, Style};
use crate::sim_cmd::progress_bar;
use anyhow::{Context, Result};
use clap::Args;
use detumble::paper::envelope::analyze;
use detumble::paper::studies::{self, Outcome};
use detumble::paper::table3::{table3, TABLE3_Q0_DEG};
use detumble::robot::{EffectorGeometry, RobotParams};
use detumble::sim::output::{RunOptions, RunReport, TimeseriesFormat};
use detumble::sim::record::Recorder;
use detumble::sim::Scenario;
use detumble::target::TargetParams;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Reads a TOML file holding either the table `key` (as in a scenario file) or its fields at
/// the top level, checked by `validate`. Errors name the file, line and field once.
pub fn load_table<T>(path: Option<&Path>, key: &str, validate: impl FnOnce(&T) -> detumble::Result<()>) -> Result<T>
where
    T: serde::de::DeserializeOwned + serde::Serialize + Default,
{
    let Some(path) = path else { return Ok(T::default()) };
    let text = crate::sim_cmd::read_text(path)?;
    Ok(detumble::sim::parse::parse_table(&text, &path.display().to_string(), key, validate)?)
}

/// Arguments of `detumble envelope`.
#[derive(Args, Debug)]
pub struct EnvelopeArgs {
    /// Target parameters (TOML: a `[target]` table or its fields); paper defaults when omitted.
    target: Option<PathBuf>,
    /// Output folder for the figures and CSV files.
    #[arg(long, default_value = "out/envelope")]
    out: PathBuf,
    /// Sampling interval [s].
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
}

/// Runs `detumble envelope`.
pub fn run_envelope(args: EnvelopeArgs) -> Result<()> {
    let params: TargetParams = load_table(args.target.as_deref(), "target", |t: &TargetParams| t.build().map(|_| ()))?;
    let target = params.build()?;
    let r = analyze(&target, args.dt)?;
    let deg = f64::to_degrees;
    let axis = ["x", "y", "z"];
    let mut s = String::new();
    let _ = writeln!(s, "Target motion envelope (paper Sec. 2.1, Fig. 2)");
    let _ = writeln!(
        s,
        "  omega0 (body) [deg/s]       : [{:.3}, {:.3}, {:.3}], |omega| = {:.4} deg/s",
        deg(r.omega0.x),
        deg(r.omega0.y),
        deg(r.omega0.z),
        deg(r.omega0.norm())
    );
    let _ = writeln!(
        s,
        "  contact face                : body {}{} face; jumps measured along world {}",
        if r.face_axis.1 > 0.0 { "+" } else { "-" },
        axis[r.face_axis.0],
        axis[r.spin_axis]
    );
    let _ = writeln!(
        s,
        "  nutation ratio              : {:.2} % per component, {:.2} % total (paper: <= 5 %)",
        100.0 * r.nutation_ratio_component,
        100.0 * r.nutation_ratio_total
    );
    let _ = writeln!(
        s,
        "  cone half-angle [deg]       : {:.4} (range {:.4} .. {:.4})",
        deg(r.cone_half_angle),
        deg(r.cone_half_angle_range.0),
        deg(r.cone_half_angle_range.1)
    );
    let _ = writeln!(s, "  max face tilt [deg]         : {:.3} (paper: 'within 10 deg')", deg(r.max_tilt));
    let _ = writeln!(s, "  coning period [s]           : {:.3}", r.coning_period);
    let _ = writeln!(s, "  jump at face centre [cm]    : {:.2}", 100.0 * r.jump_center);
    let _ = writeln!(
        s,
        "  jump at face corners [cm]   : {}",
        r.jump_corners.map(|j| format!("{:.2}", 100.0 * j)).join(", ")
    );
    let _ = writeln!(
        s,
        "  jump / radius slope [-]     : {:.4} (2 cm at rho = {:.3} m, 8 cm at rho = {:.3} m; paper: 2 to 8 cm)",
        r.jump_slope,
        0.02 / r.jump_slope,
        0.08 / r.jump_slope
    );
    let _ = writeln!(
        s,
        "  envelope extents [m]        : X [{:.3}, {:.3}]  Y [{:.3}, {:.3}]  Z [{:.3}, {:.3}] (half-size {:.3})",
        r.extents[0][0],
        r.extents[0][1],
        r.extents[1][0],
        r.extents[1][1],
        r.extents[2][0],
        r.extents[2][1],
        target.half_size.max()
    );
    let out = detumble::files::OutDir::create(&args.out)?;
    // figures: envelope projected on X-Y, tilt against time, jump against radius
    let origin = detumble::math::Vec3::new(target.q0[0], target.q0[1], target.q0[2]);
    let window: Vec<_> =
        r.samples.iter().filter(|x| x.t <= r.coning_period + 1e-9 || !r.coning_period.is_finite()).collect();
    let corners = target.corners();
    let mut series: Vec<Series> = Vec::new();
    let mut all = Vec::new();
    for c in &corners {
        for smp in &window {
            let p = smp.pose.act_point(c) - origin;
            all.push((p.x, p.y));
        }
    }
    series.push(Series { label: "corners over one period".into(), points: all, style: Style::Points });
    let h = target.half_size;
    series.push(Series {
        label: "target at t = 0".into(),
        points: vec![(-h.x, -h.y), (h.x, -h.y), (h.x, h.y), (-h.x, h.y), (-h.x, -h.y)],
        style: Style::Line,
    });
    save(
        &Chart {
            title: "Motion envelope, projection on X-Y".into(),
            x_label: "X - X0 [m]".into(),
            y_label: "Y - Y0 [m]".into(),
            series,
            equal_aspect: true,
        },
        &out.path().join("envelope_xy"),
    )?;
    let n0 = |smp: &detumble::paper::envelope::Sample| {
        let mut a = detumble::math::Vec3::zeros();
        a[r.face_axis.0] = r.face_axis.1;
        smp.pose.rot * a
    };
    let first = n0(&r.samples[0]);
    let tilt: Vec<(f64, f64)> = r.samples.iter().map(|smp| (smp.t, deg(n0(smp).angle(&first)))).collect();
    save(
        &Chart {
            title: "Tilt of the contact face".into(),
            x_label: "time [s]".into(),
            y_label: "tilt [deg]".into(),
            series: vec![Series { label: String::new(), points: tilt.clone(), style: Style::Line }],
            equal_aspect: false,
        },
        &out.path().join("tilt"),
    )?;
    let jumps: Vec<(f64, f64)> = r.jumps.iter().map(|&(rho, j)| (rho, 100.0 * j)).collect();
    let rmax = r.jumps.iter().map(|x| x.0).fold(0.0, f64::max);
    save(
        &Chart {
            title: "Jump height of face points".into(),
            x_label: "distance from face centre [m]".into(),
            y_label: "peak-to-peak jump [cm]".into(),
            series: vec![
                Series { label: "face points".into(), points: jumps, style: Style::Points },
                Series {
                    label: format!("fit {:.4} rho", r.jump_slope),
                    points: vec![(0.0, 0.0), (rmax, 100.0 * r.jump_slope * rmax)],
                    style: Style::Line,
                },
            ],
            equal_aspect: false,
        },
        &out.path().join("jump"),
    )?;
    let mut csv = String::from("t_s,tilt_deg\n");
    tilt.iter().for_each(|(t, a)| {
        let _ = writeln!(csv, "{t},{a}");
    });
    out.write("tilt.csv", csv.as_bytes())?;
    let mut csv = String::from("rho_m,jump_m\n");
    r.jumps.iter().for_each(|(a, b)| {
        let _ = writeln!(csv, "{a},{b}");
    });
    out.write("jump.csv", csv.as_bytes())?;
    let _ = writeln!(s, "wrote {}/{{envelope_xy,tilt,jump}}.{{png,svg}}, tilt.csv, jump.csv", args.out.display());
    write_stdout(&s)
}

/// Arguments of `detumble effector`.
#[derive(Args, Debug)]
pub struct EffectorArgs {
    /// Extra drive positions x_c [m] to tabulate.
    #[arg(long = "xc", allow_negative_numbers = true)]
    xc: Vec<f64>,
    /// Robot parameters (TOML: a `[robot]` table or its fields) for the effector geometry.
    #[arg(long)]
    robot: Option<PathBuf>,
}

/// Runs `detumble effector`.
pub fn run_effector(args: EffectorArgs) -> Result<()> {
    let params: RobotParams = load_table(args.robot.as_deref(), "robot", |p: &RobotParams| p.build().map(|_| ()))?;
    let eff: EffectorGeometry = params.hand.geometry();
    eff.validate().map_err(|(f, r)| anyhow::anyhow!("robot.hand.{f}: {r}"))?;
    for &x in &args.xc {
        anyhow::ensure!(x.is_finite(), "--xc: must be a finite number, got {}", detumble::error::num(x));
        eff.check_xc(x).map_err(|r| anyhow::anyhow!("--xc {}: {r}", detumble::error::num(x)))?;
    }
    for x in [eff.xc_min, eff.xc_max].iter().chain(&args.xc) {
        let row = [eff.theta(*x), eff.axial_reach(*x), eff.tip_circle_radius(*x), eff.reach_slope(*x)];
        anyhow::ensure!(
            row.iter().all(|v| v.is_finite()),
            "robot.hand: the effector's geometry at x_c = {} m is not finite (its numbers are out of range)",
            detumble::error::num(*x)
        );
    }
    let mut s = String::new();
    let _ = writeln!(s, "Deformation range of the end-effector (paper Table 1; closed state per erratum E3)");
    let _ = writeln!(
        s,
        "{:<10} {:>9} {:>10} {:>9} {:>9} {:>10}   paper (x_c, theta, L_c, r_c)",
        "state", "x_c [m]", "theta [°]", "L_c [m]", "r_c [m]", "dL_c/dx_c"
    );
    let row = |s: &mut String, name: &str, xc: f64, paper: &str| {
        let _ = writeln!(
            s,
            "{:<10} {:>9.4} {:>10.3} {:>9.4} {:>9.4} {:>10.4}   {}",
            name,
            xc,
            eff.theta(xc).to_degrees(),
            eff.axial_reach(xc),
            eff.tip_circle_radius(xc),
            eff.reach_slope(xc),
            paper
        );
    };
    row(&mut s, "closed", eff.xc_max, "0.350, 30.000, 0.433, 0.250");
    row(&mut s, "opened", eff.xc_min, "0.050, 75.964, 0.121, 0.485");
    for &x in &args.xc {
        row(&mut s, "asked", x, "");
    }
    let _ = writeln!(s, "The paper's closed x_c = 0.350 m gives theta = {:.3}°; its theta, L_c and r_c belong to x_c = 0.2*sqrt(3) = 0.3464 m.", eff.theta(0.35).to_degrees());
    write_stdout(&s)
}

/// Arguments of `detumble adjust`.
#[derive(Args, Debug)]
pub struct AdjustArgs {
    /// Robot parameters (TOML: a `[robot]` table or its fields); paper defaults when omitted.
    robot: Option<PathBuf>,
    /// Retreat of the tip-circle centre along the effector axis [m].
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    retreat: f64,
}

/// Runs `detumble adjust`.
pub fn run_adjust(args: AdjustArgs) -> Result<()> {
    let params: RobotParams = load_table(args.robot.as_deref(), "robot", |p: &RobotParams| p.build().map(|_| ()))?;
    let robot = params.build()?;
    anyhow::ensure!(
        args.retreat.is_finite() && args.retreat.abs() <= 1.0,
        "--retreat: must be a finite distance of at most 1 m, got {} m",
        detumble::error::num(args.retreat)
    );
    let q0 = TABLE3_Q0_DEG.map(f64::to_radians);
    let xc0 = robot.effector.xc_max;
    let a = table3(&robot, q0, xc0, args.retreat)?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Motion adjustment: retreat the tip-circle centre by {} m along the effector axis (paper Sec. 2.4, Table 3)",
        args.retreat
    );
    line3(&mut s, "item", "detumble", "paper");
    for r in detumble::paper::table3::rows(&a) {
        line3(&mut s, r.item, r.ours, r.paper);
    }
    let _ = writeln!(s, "The arm solution is the damped least-squares one nearest q0 (7 joints, position first, hand orientation held in the least-squares sense); the paper's distributes the motion differently but shows the same point: joint changes under 2° need far finer control than a {:.0} mm drive stroke.", 1000.0 * (a.xc1 - a.xc0).abs());
    write_stdout(&s)
}

/// Arguments of `detumble robot`.
#[derive(Args, Debug)]
pub struct RobotArgs {
    /// Robot parameters (TOML: a `[robot]` table or its fields); paper defaults when omitted.
    robot: Option<PathBuf>,
    /// Write the robot as URDF (with the detumble coupling extension) to this file.
    #[arg(long)]
    urdf: Option<PathBuf>,
}

/// Runs `detumble robot`.
pub fn run_robot(args: RobotArgs) -> Result<()> {
    let params: RobotParams = load_table(args.robot.as_deref(), "robot", |p: &RobotParams| p.build().map(|_| ()))?;
    let robot = params.build()?;
    let m = &robot.model;
    anyhow::ensure!(m.total_mass().is_finite(), "robot: the total mass is not finite (its numbers are out of range)");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "dual-arm robot: {} bodies, tree nq = {}, nv = {}; reduced nq = {}, nv = {} (paper: 22 DOF); mass {:.2} kg",
        m.nb(),
        m.nq(),
        m.nv(),
        m.reduction().nq(),
        m.reduction().nv(),
        m.total_mass()
    );
    for (k, arm) in robot.arms.iter().enumerate() {
        let _ = writeln!(s, "  arm {}: reduced DOF indices {:?} (joints 1-7, x_c)", k + 1, arm.dofs);
    }
    if let Some(p) = &args.urdf {
        detumble::files::write_user_file(p, detumble::model::urdf::to_urdf(m)?.as_bytes())?;
        let _ = writeln!(s, "wrote {}", p.display());
    }
    write_stdout(&s)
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
    /// Which time-series files each run writes: `npz` (default, `timeseries.npz`, about a
    /// tenth of the CSV), `csv` (`timeseries.csv`, streamed, full precision) or `both`
    /// (docs/outputs.md).
    #[arg(long, value_name = "npz|csv|both", default_value = "npz")]
    timeseries: TimeseriesFormat,
    /// Sample period of timeseries.npz [s], a whole number of record_dt (default 0.04 s, 25 Hz;
    /// `--npz-dt 0.01` keeps every record of the default record_dt).
    #[arg(long, value_name = "SECONDS")]
    npz_dt: Option<f64>,
}

/// Progress of the paper's runs on stderr, a line per 10 % of each (they run in parallel), and
/// each run's figures when it ends.
struct PaperProgress {
    /// Whether to draw each run's figures.
    plots: bool,
}

impl detumble::paper::RunObserver for PaperProgress {
    type Progress = Box<dyn FnMut(f64, f64)>;

    fn start(&self, sc: &Scenario) -> Self::Progress {
        eprintln!("running {} ({} s simulated)", sc.name, sc.duration);
        Box::new(progress_bar(sc.name.clone(), true))
    }

    fn done(&self, rep: &RunReport) {
        eprintln!("{:<18} done: {} ({:.1} s wall)", rep.name, rep.status, rep.wall_time);
    }

    /// Draws the run's own figures on its worker, then keeps only the channels the paper's
    /// figures and report read, so that the four runs' records are not held in full to the end.
    fn finished(&self, rep: &RunReport, rec: &mut Recorder) -> std::result::Result<(), String> {
        if self.plots {
            figures::run_figures(rec, &rep.folder).map_err(|e| format!("drawing the run's figures: {e:#}"))?;
        }
        rec.retain_channels(|name| detumble::report::PAPER_FIGURE_CHANNELS.contains(&name));
        Ok(())
    }
}

/// Runs `detumble paper`: both studies (four runs, two at a time), the Table 5 comparison and
/// the check of the paper's claims as Markdown and CSV, and every run's files and figures
/// (`detumble::paper`). Returns the exit code (0: all ran and every claim holds; 1: a run
/// diverged or a claim is not met; errors are 2).
pub fn run_paper(args: PaperArgs) -> Result<u8> {
    let scenarios = studies::scenarios(&args.set)?;
    let out_dir = studies::prepare(&args.out, &scenarios)?;
    let t0 = std::time::Instant::now();
    let options = RunOptions {
        replay_rate: (!args.no_report).then_some(detumble::report::REPLAY_RATE),
        commit: Some(crate::COMMIT.into()),
        timeseries: args.timeseries,
        npz_dt: args.npz_dt,
        // each run already has a core of its own (`studies::WORKERS` at a time): a record
        // thread per run was no faster (5.07 and 5.41 s against 5.03 and 5.19 s)
        record_thread: false,
    };
    let results = studies::run_all(&scenarios, &args.out, &options, &PaperProgress { plots: !args.no_plots });
    let mut reports = Vec::new();
    let mut recs = Vec::new();
    for (r, sc) in results.into_iter().zip(&scenarios) {
        let (rep, rec) = r.with_context(|| format!("running {}", sc.name))?;
        reports.push(rep);
        recs.push(rec);
    }
    if !args.no_plots {
        figures::paper_figures(&recs, &args.out)?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let outcome = Outcome::new(&reports)?;
    let md = outcome.markdown(&reports, wall);
    outcome.write(&out_dir, &md)?;
    if !args.no_report {
        let path = detumble::report::write_paper_report(&args.out, &reports, &recs, outcome.report_tables())
            .context("writing report.html")?;
        eprintln!("wrote {}", path.display());
    }
    write_stdout(&md)?;
    eprintln!("wrote {}/table5.md, table5.csv, claims.csv and one folder per run", args.out.display());
    let diverged = reports.iter().any(|r| r.error.is_some());
    if diverged || !outcome.all_hold() {
        eprintln!(
            "exit code 1: {}{} of the paper's {} claims not met (see table5.md and docs/reproduction.md)",
            if diverged { "a run diverged; " } else { "" },
            outcome.claims.len() - outcome.held(),
            outcome.claims.len()
        );
        return Ok(1);
    }
    Ok(0)
}

fn line3(s: &mut String, item: &str, ours: impl AsRef<str>, paper: impl AsRef<str>) {
    let _ = writeln!(s, "{:<48} {:<42} {}", item, ours.as_ref(), paper.as_ref());
}
