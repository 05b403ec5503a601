//! The self-contained HTML report (`report.html`): a 3-D replay of the recorded poses
//! ([`crate::sim::replay::Replay`]), the run's figures (interactive: hover values, drag to zoom, click to jump the
//! replay there), the summary metrics and, for `detumble paper`, the tables it is given (Table 5
//! and the claims, from `crate::paper`).
//!
//! One file, no network access: the viewer (three.js bundled and minified by
//! `tools/report/build.mjs`, with its licence) is embedded with `include_str!`, the poses are
//! `f32` little-endian in base64, the figures' samples JSON. See `docs/report.md`.

pub mod compare;

pub use crate::sim::replay::{self, Replay};

use crate::sim::metrics::Summary;
use crate::sim::output::RunReport;
use crate::sim::record::Recorder;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The viewer bundle (three.js + `tools/report/src/*.js`, minified).
const VIEWER_JS: &str = include_str!("../../assets/report/viewer.min.js");
/// three.js's licence, kept beside the bundle and in the page.
const THREE_LICENSE: &str = include_str!("../../assets/report/three-LICENSE.txt");
/// The page's style sheet.
const STYLE_CSS: &str = include_str!("../../assets/report/report.css");

/// Default replay rate \[Hz\].
pub const REPLAY_RATE: f64 = 20.0;
/// Most bytes of raw `f32` frames a run's page carries (base64 adds a third; a 900 s run at
/// 20 Hz has 8.6 MB); a page over its budget keeps every `k`-th frame.
pub const MAX_REPLAY_BYTES: usize = 10_000_000;
/// The same budget for the paper's page, which replays four runs.
pub const MAX_PAPER_REPLAY_BYTES: usize = 8_000_000;
/// Most samples a figure series keeps (per-bucket minimum and maximum, so peaks survive).
pub const MAX_SERIES_POINTS: usize = 3000;

/// One line of a figure.
#[derive(Clone, Debug, Serialize)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae (time \[s\] for time series).
    pub x: Vec<f32>,
    /// Ordinates, in the figure's unit.
    pub y: Vec<f32>,
}

/// One interactive figure.
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// Abscissa label with unit.
    pub x_label: String,
    /// Ordinate label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Whether the abscissa is the simulated time (the replay's time is marked and a click
    /// jumps the replay there).
    pub time_axis: bool,
}

/// A table rendered as HTML.
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// Heading above it.
    pub title: String,
    /// Column headings.
    pub header: Vec<String>,
    /// Cells, row by row.
    pub rows: Vec<Vec<String>>,
    /// A line of text below it.
    pub note: String,
}

/// A page: replays (one, or one per run with a selector), tables, figures.
pub struct Page<'a> {
    /// Title.
    pub title: String,
    /// A line under the title.
    pub subtitle: String,
    /// Runs to replay, `(name, replay)`.
    pub replays: Vec<(String, &'a Replay)>,
    /// Tables, in order.
    pub tables: Vec<Table>,
    /// Figures, in order.
    pub figures: Vec<Figure>,
    /// Budget of raw replay bytes ([`MAX_REPLAY_BYTES`]).
    pub max_replay_bytes: usize,
}

/// Keeps at most `n` points of `(x, y)`: each of `n / 2` buckets contributes its minimum and
/// its maximum in time order; shorter series are kept whole.
pub fn decimate(x: &[f64], y: &[f64], n: usize) -> (Vec<f32>, Vec<f32>) {
    let len = x.len().min(y.len());
    if len <= n || n < 2 {
        return (x[..len].iter().map(|v| *v as f32).collect(), y[..len].iter().map(|v| *v as f32).collect());
    }
    let buckets = n / 2;
    let (mut xo, mut yo) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for b in 0..buckets {
        let (s, e) = (b * len / buckets, ((b + 1) * len / buckets).max(b * len / buckets + 1));
        let (mut lo, mut hi) = (s, s);
        for k in s..e {
            if y[k] < y[lo] || y[lo].is_nan() {
                lo = k;
            }
            if y[k] > y[hi] || y[hi].is_nan() {
                hi = k;
            }
        }
        for k in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            xo.push(x[k] as f32);
            yo.push(y[k] as f32);
        }
    }
    (xo, yo)
}

/// The channels that [`paper_page`] and the CLI's paper figures (Figs. 15-22) read from the
/// four runs' records, `t` besides: a caller may drop the others
/// ([`Recorder::retain_channels`]) once each run's own files and figures are written.
pub const PAPER_FIGURE_CHANNELS: [&str; 12] = [
    "tip1_Fn",
    "torque_y",
    "force_y",
    "arm1_e5",
    "arm1_Q5",
    "arm1_e_xc",
    "arm1_Q_xc",
    "tip1_gap",
    "omega_x",
    "omega_y",
    "omega_z",
    "arm1_Q1",
];

/// The series of channel `name` of `rec` against time, times `scale`.
pub fn series(rec: &Recorder, name: &str, scale: f64, label: &str) -> Series {
    let t = rec.column("t").unwrap_or_default();
    let y: Vec<f64> = rec.column(name).unwrap_or_default().iter().map(|v| v * scale).collect();
    let (x, y) = decimate(&t, &y, MAX_SERIES_POINTS);
    Series { label: label.into(), x, y }
}

fn time_figure(title: &str, y_label: &str, series: Vec<Series>) -> Figure {
    Figure { title: title.into(), x_label: "time [s]".into(), y_label: y_label.into(), series, time_axis: true }
}

/// The figures of one run (those `detumble run` draws as PNG/SVG), over the whole run.
pub fn run_figures(rec: &Recorder) -> Vec<Figure> {
    let deg = 180.0 / std::f64::consts::PI;
    let xyz = ["x", "y", "z"];
    vec![
        time_figure(
            "Target angular velocity (world)",
            "omega [deg/s]",
            xyz.iter().map(|a| series(rec, &format!("omega_{a}"), 1.0, &format!("omega_{a}"))).collect(),
        ),
        time_figure(
            "Normal force of each effector",
            "F_p [N]",
            (1..=2).map(|a| series(rec, &format!("arm{a}_Fp"), 1.0, &format!("effector {a}"))).collect(),
        ),
        time_figure(
            "Tip-to-surface distance (negative: contact)",
            "gap [mm]",
            (1..=6).map(|k| series(rec, &format!("tip{k}_gap"), 1000.0, &format!("tip {k}"))).collect(),
        ),
        time_figure(
            "Contact torque on the target (about its CoM)",
            "torque [N m]",
            xyz.iter().map(|a| series(rec, &format!("torque_{a}"), 1.0, &format!("T_{a}"))).collect(),
        ),
        time_figure(
            "Contact force on the target (world)",
            "force [N]",
            xyz.iter().map(|a| series(rec, &format!("force_{a}"), 1.0, &format!("F_{a}"))).collect(),
        ),
        time_figure(
            "Sphere-joint tracking error, arm 1",
            "error [deg]",
            (5..=7).map(|k| series(rec, &format!("arm1_e{k}"), deg, &format!("joint {k}"))).collect(),
        ),
        time_figure(
            "Sphere-joint torques, arm 1",
            "torque [N m]",
            (5..=7).map(|k| series(rec, &format!("arm1_Q{k}"), 1.0, &format!("joint {k}"))).collect(),
        ),
        time_figure(
            "Effector drive error",
            "x_c error [mm]",
            (1..=2).map(|a| series(rec, &format!("arm{a}_e_xc"), 1000.0, &format!("effector {a}"))).collect(),
        ),
        time_figure(
            "Joint 1-4 torques, arm 1",
            "torque [N m]",
            (1..=4).map(|k| series(rec, &format!("arm1_Q{k}"), 1.0, &format!("joint {k}"))).collect(),
        ),
    ]
}

/// The paper's comparison figures (counterparts of Figs. 15-22) from the runs `sim2_ppasmc`,
/// `sim2_smc`, `sim1_deformable` and `sim1_undeformable`, whole runs (zoom in the page).
pub fn paper_figures(ppasmc: &Recorder, smc: &Recorder, deformable: &Recorder, undeformable: &Recorder) -> Vec<Figure> {
    let deg = 180.0 / std::f64::consts::PI;
    let pair = |a: (&Recorder, &str), b: (&Recorder, &str), ch: &str, scale: f64, title: &str, y: &str| {
        time_figure(title, y, vec![series(a.0, ch, scale, a.1), series(b.0, ch, scale, b.1)])
    };
    let (d, u) = ((deformable, "deformable"), (undeformable, "undeformable"));
    let (p, s) = ((ppasmc, "PPASMC"), (smc, "SMC"));
    vec![
        pair(d, u, "tip1_Fn", 1.0, "Fig. 15: contact force of one tip (Sim. 1, SMC)", "F_n [N]"),
        pair(d, u, "torque_y", 1.0, "Fig. 16a: contact torque on the target, y (Sim. 1)", "T_y [N m]"),
        pair(d, u, "force_y", 1.0, "Fig. 16b: contact force on the target, y (Sim. 1)", "F_y [N]"),
        pair(p, s, "arm1_e5", deg, "Fig. 17a: sphere-joint tracking error (joint 5, arm 1)", "error [deg]"),
        pair(p, s, "arm1_Q5", 1.0, "Fig. 17b: sphere-joint torque (joint 5, arm 1)", "torque [N m]"),
        pair(p, s, "arm1_e_xc", 1000.0, "Fig. 18a: effector tracking error (arm 1)", "x_c error [mm]"),
        pair(p, s, "arm1_Q_xc", 1.0, "Fig. 18b: effector drive force (arm 1)", "force [N]"),
        pair(p, s, "tip1_gap", 1000.0, "Fig. 19: tip-to-surface distance, tip 1 (negative: contact)", "gap [mm]"),
        pair(p, s, "torque_y", 1.0, "Fig. 20a: contact torque on the target, y", "T_y [N m]"),
        pair(p, s, "tip1_Fn", 1.0, "Fig. 20b: contact force of one tip", "F_n [N]"),
        pair(p, s, "omega_y", 1.0, "Fig. 21: target angular velocity, y", "omega_y [deg/s]"),
        pair(p, s, "arm1_Q1", 1.0, "Fig. 22: joint 1 torque, arm 1", "torque [N m]"),
    ]
}

/// Walks a JSON value depth first and calls `leaf(name, value)` for each number and boolean
/// (strings and nulls are skipped): object fields are named `a.b`, array elements `a[i]`
/// (nested `a[i][j]`), except that with `fold_numbers` an array of numbers is one leaf.
pub fn flatten_json(
    prefix: &str,
    v: &serde_json::Value,
    fold_numbers: bool,
    leaf: &mut dyn FnMut(&str, &serde_json::Value),
) {
    match v {
        serde_json::Value::Number(_) | serde_json::Value::Bool(_) => leaf(prefix, v),
        serde_json::Value::Array(a) if fold_numbers && a.iter().all(|x| x.is_number()) => leaf(prefix, v),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten_json(&format!("{prefix}[{i}]"), x, fold_numbers, leaf);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten_json(&name, x, fold_numbers, leaf);
            }
        }
        _ => {}
    }
}

/// The report's cells of a summary: numbers with four significant digits, an array of numbers
/// in one cell (`[a, b, c]`).
fn flatten(v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    let num = |x: &serde_json::Value| short(x.as_f64().unwrap_or(f64::NAN));
    flatten_json("", v, true, &mut |name, x| {
        let cell = match x {
            serde_json::Value::Array(a) => format!("[{}]", a.iter().map(num).collect::<Vec<_>>().join(", ")),
            serde_json::Value::Bool(b) => b.to_string(),
            _ => num(x),
        };
        out.push((name.to_string(), cell));
    });
}

/// Four significant digits (`1.235e-4` below 1e-3 and from 1e5 on; zero as `0`).
pub fn short(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    if x.abs() < 1e-3 || x.abs() >= 1e5 {
        return format!("{x:.3e}");
    }
    format!("{x:.*}", (3 - x.abs().log10().floor() as i32).max(0) as usize)
}

/// The summary metrics of one or more runs side by side (units and definitions:
/// [`Summary`]'s fields).
pub fn summary_table(title: &str, runs: &[(&str, &Summary)]) -> Table {
    let flat: Vec<Vec<(String, String)>> = runs
        .iter()
        .map(|(_, s)| {
            let mut rows = Vec::new();
            flatten(&serde_json::to_value(s).unwrap_or_default(), &mut rows);
            rows
        })
        .collect();
    let mut header = vec!["metric".to_string()];
    header.extend(runs.iter().map(|(n, _)| n.to_string()));
    let rows = flat
        .first()
        .map(|first| {
            first
                .iter()
                .map(|(k, _)| {
                    let mut row = vec![k.clone()];
                    for f in &flat {
                        row.push(f.iter().find(|(kk, _)| kk == k).map(|(_, v)| v.clone()).unwrap_or("-".into()));
                    }
                    row
                })
                .collect()
        })
        .unwrap_or_default();
    Table {
        title: title.into(),
        header,
        rows,
        note: "Definitions and units: docs/scenarios.md and detumble::sim::metrics::Summary.".into(),
    }
}

/// HTML-escapes text.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// Standard base64 (RFC 4648, padded).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        o.push(A[(n >> 18) as usize & 63] as char);
        o.push(A[(n >> 12) as usize & 63] as char);
        o.push(if c.len() > 1 { A[(n >> 6) as usize & 63] as char } else { '=' });
        o.push(if c.len() > 2 { A[n as usize & 63] as char } else { '=' });
    }
    o
}

#[derive(Serialize)]
struct RunMeta<'a> {
    name: &'a str,
    scene: &'a replay::Scene,
    layout: &'a replay::Layout,
    /// frames in the page (every `stride`-th recorded one)
    frames: usize,
    rate: f64,
    stride: usize,
    /// largest tip force in the run [N]
    force_max: f64,
    /// 95th percentile of the tip forces in contact [N] (sets the arrow scale)
    force_p95: f64,
    data_id: String,
}

#[derive(Serialize)]
struct Meta<'a> {
    title: &'a str,
    runs: Vec<RunMeta<'a>>,
    figures: &'a [Figure],
}

/// JSON safe inside `<script>`: `</` written as `<\/`.
fn script_json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into()).replace("</", "<\\/")
}

impl Page<'_> {
    /// The page as one HTML string.
    pub fn render(&self) -> String {
        let total: usize = self.replays.iter().map(|(_, r)| r.data.len() * 4).sum();
        // one stride for every run of the page: keeps their playback rates equal
        let stride = total.div_ceil(self.max_replay_bytes.max(1)).max(1);
        let mut blobs = Vec::new();
        let mut runs = Vec::new();
        for (k, (name, r)) in self.replays.iter().enumerate() {
            let n = r.layout.frame_len;
            let mut bytes = Vec::with_capacity(r.data.len() * 4 / stride + 4 * n);
            let mut frames = 0;
            for f in (0..r.len()).step_by(stride) {
                for x in r.frame(f) {
                    bytes.extend_from_slice(&x.to_le_bytes());
                }
                frames += 1;
            }
            let mut forces: Vec<f64> = Vec::new();
            for f in 0..r.len() {
                let fr = r.frame(f);
                for tip in 0..r.scene.tips {
                    let o = r.layout.tips + replay::TIP_LEN * tip;
                    let m = (fr[o] as f64).hypot(fr[o + 1] as f64).hypot(fr[o + 2] as f64);
                    if m.is_finite() && m > 0.0 {
                        forces.push(m);
                    }
                }
            }
            forces.sort_by(f64::total_cmp);
            let force_max = forces.last().copied().unwrap_or(0.0);
            let force_p95 = forces.get((forces.len() as f64 * 0.95) as usize).copied().unwrap_or(force_max);
            let data_id = format!("detumble-frames-{k}");
            blobs.push((data_id.clone(), base64(&bytes)));
            runs.push(RunMeta {
                name,
                scene: &r.scene,
                layout: &r.layout,
                frames,
                rate: r.rate / stride as f64,
                stride,
                force_max,
                force_p95,
                data_id,
            });
        }
        let meta = Meta { title: &self.title, runs, figures: &self.figures };
        let mut h = String::with_capacity(blobs.iter().map(|b| b.1.len()).sum::<usize>() + VIEWER_JS.len() + (1 << 20));
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; \
             style-src 'unsafe-inline'; img-src data: blob:\">\n<title>{}</title>\n<style>\n{}</style>\n</head>\n<body>\n",
            escape(&self.title),
            STYLE_CSS
        );
        let _ = writeln!(h, "<header><h1>{}</h1><p>{}</p></header>", escape(&self.title), escape(&self.subtitle));
        h.push_str(
            "<section id=\"replay\"><h2>3-D replay</h2>\n<div id=\"viewer\"><canvas id=\"view3d\"></canvas>\
             <div id=\"hud\"></div><div id=\"legend\"></div></div>\n<div id=\"controls\"></div>\n\
             <p class=\"note\">Drag to orbit, wheel to zoom, right-drag to pan. The recorded poses are drawn as they \
             are (no re-simulation). Open <code>report.html#t=123.4</code> to start at t = 123.4 s.</p>\n</section>\n",
        );
        for t in &self.tables {
            let _ = writeln!(h, "<section class=\"table\"><h2>{}</h2>\n<table>", escape(&t.title));
            let _ = write!(h, "<thead><tr>");
            for c in &t.header {
                let _ = write!(h, "<th>{}</th>", escape(c));
            }
            let _ = writeln!(h, "</tr></thead><tbody>");
            for r in &t.rows {
                let _ = write!(h, "<tr>");
                for c in r {
                    let _ = write!(h, "<td>{}</td>", escape(c));
                }
                let _ = writeln!(h, "</tr>");
            }
            let _ = writeln!(h, "</tbody></table>");
            if !t.note.is_empty() {
                let _ = writeln!(h, "<p class=\"note\">{}</p>", escape(&t.note));
            }
            let _ = writeln!(h, "</section>");
        }
        let _ = writeln!(
            h,
            "<section id=\"figures\"><h2>Figures</h2><p class=\"note\">Hover for values, drag to zoom in time, \
             double-click to zoom out, click to move the replay to that time.</p><div id=\"figure-list\"></div>\
             </section>"
        );
        let _ = writeln!(
            h,
            "<footer><p>Written by detumble {}. The page embeds three.js (MIT licence, below).</p>\
             <details><summary>three.js licence</summary><pre>{}</pre></details></footer>",
            env!("CARGO_PKG_VERSION"),
            escape(THREE_LICENSE)
        );
        let _ = writeln!(h, "<script type=\"application/json\" id=\"detumble-meta\">{}</script>", script_json(&meta));
        for (id, b) in &blobs {
            let _ = writeln!(h, "<script type=\"application/octet-stream\" id=\"{id}\">{b}</script>");
        }
        let _ = writeln!(h, "<script>\n{}\n</script>\n</body>\n</html>", VIEWER_JS.replace("</script", "<\\/script"));
        h
    }

    /// Writes the page to `path` (through a temporary file and a rename: a symlink there is
    /// replaced, never written through; see `crate::files`).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        crate::files::write_user_file(path, self.render().as_bytes())
            .map(|_| ())
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}

fn run_subtitle(r: &RunReport) -> String {
    let status = match r.status.as_str() {
        "duration" => "ran its full duration",
        "detumbled" => "detumbled (stop rule met)",
        "released" => "released by the supervisor",
        s => s,
    };
    format!("{}: {status}, {:.1} s simulated in {:.1} s wall.", r.name, r.simulated_time, r.wall_time)
        + &r.error.as_ref().map(|e| format!(" Error: {e}")).unwrap_or_default()
        + &r.release.as_ref().map(|e| format!(" Released at t = {:.3} s: {}.", e.t, e.message)).unwrap_or_default()
}

/// The page of one run: its replay, summary metrics and figures; `None` when the recorder
/// carries no replay ([`Recorder::with_replay`], `RunOptions::replay_rate`).
pub fn run_page<'a>(rec: &'a Recorder, report: &RunReport) -> Option<Page<'a>> {
    let replay = rec.replay.as_ref()?;
    Some(Page {
        title: format!("detumble run {}", report.name),
        subtitle: run_subtitle(report),
        replays: vec![(report.name.clone(), replay)],
        tables: vec![summary_table("Summary metrics", &[(&report.name, &report.summary)])],
        figures: run_figures(rec),
        max_replay_bytes: MAX_REPLAY_BYTES,
    })
}

/// Writes [`run_page`] to `report.html` in the run's folder (`report.folder`) and returns the
/// file's path.
pub fn write_run_report(rec: &Recorder, report: &RunReport) -> std::io::Result<std::path::PathBuf> {
    let page = run_page(rec, report)
        .ok_or_else(|| std::io::Error::other("the run recorded no replay (RunOptions::replay_rate)"))?;
    let path = report.folder.join("report.html");
    page.write(&path)?;
    Ok(path)
}

/// The page of `detumble paper`: the runs' replays (a selector), the paper's `tables` (Table 5
/// side by side, the claims), the four runs' metrics and the comparison figures. `reports` and
/// `recs` are in the order `sim2_ppasmc`, `sim2_smc`, `sim1_deformable`, `sim1_undeformable`;
/// `None` unless there are four.
pub fn paper_page<'a>(reports: &[RunReport], recs: &'a [Recorder], mut tables: Vec<Table>) -> Option<Page<'a>> {
    if reports.len() != 4 || recs.len() != 4 {
        return None;
    }
    let replays =
        reports.iter().zip(recs).filter_map(|(r, rec)| rec.replay.as_ref().map(|rp| (r.name.clone(), rp))).collect();
    let summaries: Vec<(&str, &Summary)> = reports.iter().map(|r| (r.name.as_str(), &r.summary)).collect();
    let mut figures = paper_figures(&recs[0], &recs[1], &recs[2], &recs[3]);
    figures.extend(run_figures(&recs[0]).into_iter().take(1).map(|mut f| {
        f.title = format!("{} ({})", f.title, reports[0].name);
        f
    }));
    Some(Page {
        title: "detumble paper: the paper's two studies".into(),
        subtitle: reports.iter().map(run_subtitle).collect::<Vec<_>>().join(" "),
        replays,
        tables: {
            tables.push(summary_table("Metrics of the four runs", &summaries));
            tables
        },
        figures,
        max_replay_bytes: MAX_PAPER_REPLAY_BYTES,
    })
}

/// Writes [`paper_page`] to `out/report.html` and returns the file's path.
pub fn write_paper_report(
    out: &Path,
    reports: &[RunReport],
    recs: &[Recorder],
    tables: Vec<Table>,
) -> std::io::Result<std::path::PathBuf> {
    let page = paper_page(reports, recs, tables)
        .ok_or_else(|| std::io::Error::other("the paper's report needs its four runs"))?;
    let path = out.join("report.html");
    page.write(&path)?;
    Ok(path)
}
