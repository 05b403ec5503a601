//! The figures of `detumble run` and `detumble paper` (PNG and SVG): one run's channels, the
//! paper's comparison figures (Figs. 15-22) and its boundary figures (Figs. 12-13).

use crate::plot::{save, Chart, Series, Style};
use anyhow::Result;
use detumble::paper::studies::SIM1_FIGURE_WINDOW;
use detumble::paper::{figure_window, RUNS};
use detumble::sim::record::Recorder;
use std::path::Path;

fn series(rec: &Recorder, name: &str, window: (f64, f64), scale: f64, label: &str) -> Series {
    let t = rec.column("t").unwrap_or_default();
    let y = rec.column(name).unwrap_or_default();
    Series {
        label: label.into(),
        points: t
            .iter()
            .zip(y.iter())
            .filter(|(t, _)| **t >= window.0 && **t <= window.1)
            .map(|(t, y)| (*t, y * scale))
            .collect(),
        style: Style::Line,
    }
}

/// The zoomed span of `rec`'s figures ([`figure_window`] of its last time) [s].
fn window_of(rec: &Recorder) -> (f64, f64) {
    figure_window(rec.column("t").and_then(|t| t.last().copied()).unwrap_or(0.0))
}

/// The figures of one run (PNG and SVG) into `folder`.
pub fn run_figures(rec: &Recorder, folder: &Path) -> Result<()> {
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

/// Counterparts of the paper's Figs. 12-22 into `out`, comparing the runs of each study; `recs`
/// in the order of [`RUNS`].
pub fn paper_figures(recs: &[Recorder], out: &Path) -> Result<()> {
    boundary_figures(out)?;
    let [p, s, d, u] = recs else {
        anyhow::bail!("the paper's figures need its four runs, got {}", recs.len());
    };
    let [lp, ls, ld, lu] = RUNS.map(|r| r.label);
    let (wp, ws) = (window_of(p), window_of(s));
    let w = (wp.0.max(ws.0), wp.1.min(ws.1));
    let all = (0.0, f64::INFINITY);
    let deg = 180.0 / std::f64::consts::PI;
    let sim1 = SIM1_FIGURE_WINDOW;
    compare(
        (d, ld),
        (u, lu),
        "tip1_Fn",
        1.0,
        sim1,
        "Fig. 15: contact force of one tip (Sim. 1, SMC)",
        "F_n [N]",
        &out.join("fig15_tip_force"),
    )?;
    compare(
        (d, ld),
        (u, lu),
        "torque_y",
        1.0,
        sim1,
        "Fig. 16a: contact torque on the target, y (Sim. 1)",
        "T_y [N m]",
        &out.join("fig16a_torque"),
    )?;
    compare(
        (d, ld),
        (u, lu),
        "force_y",
        1.0,
        sim1,
        "Fig. 16b: contact force on the target, y (Sim. 1)",
        "F_y [N]",
        &out.join("fig16b_force"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "arm1_e5",
        deg,
        w,
        "Fig. 17a: sphere-joint tracking error (joint 5, arm 1)",
        "error [deg]",
        &out.join("fig17a_sphere_error"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "arm1_Q5",
        1.0,
        w,
        "Fig. 17b: sphere-joint torque (joint 5, arm 1)",
        "torque [N m]",
        &out.join("fig17b_sphere_torque"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "arm1_e_xc",
        1000.0,
        w,
        "Fig. 18a: effector tracking error (arm 1)",
        "x_c error [mm]",
        &out.join("fig18a_effector_error"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "arm1_Q_xc",
        1.0,
        w,
        "Fig. 18b: effector drive force (arm 1)",
        "force [N]",
        &out.join("fig18b_effector_force"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "tip1_gap",
        1000.0,
        w,
        "Fig. 19: tip-to-surface distance, tip 1 (negative: contact)",
        "gap [mm]",
        &out.join("fig19_tip_gap"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "torque_y",
        1.0,
        w,
        "Fig. 20a: contact torque on the target, y",
        "T_y [N m]",
        &out.join("fig20a_torque"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "tip1_Fn",
        1.0,
        w,
        "Fig. 20b: contact force of one tip",
        "F_n [N]",
        &out.join("fig20b_tip_force"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "omega_y",
        1.0,
        all,
        "Fig. 21: target angular velocity, y",
        "omega_y [deg/s]",
        &out.join("fig21_omega_y"),
    )?;
    compare(
        (p, lp),
        (s, ls),
        "arm1_Q1",
        1.0,
        w,
        "Fig. 22: joint 1 torque, arm 1",
        "torque [N m]",
        &out.join("fig22_joint1_torque"),
    )?;
    Ok(())
}
