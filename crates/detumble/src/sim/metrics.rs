//! Run metrics as the paper's Table 5 defines them, plus contact duty, clamp events, peak
//! effort, final rate and nutation. Computed from a [`Recorder`]'s columns.

use super::record::Recorder;
use crate::error::Result;
use serde::Serialize;
use std::borrow::Cow;

/// Summary of one run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Simulated time \[s\].
    pub duration: f64,
    /// Time of the first tip contact \[s\] (NaN if none).
    pub first_contact: f64,
    /// Angular deceleration of the target: slope of a least-squares line through the world
    /// omega_y from first contact to the end [deg/s^2] (Table 5 row 1); with a stop threshold
    /// (`stop_omega_deg`), only over the samples after first contact whose |omega| is above it
    /// (the braking, not the rest after the target stopped).
    pub angular_acceleration_y: f64,
    /// Spin-axis-agnostic deceleration: slope of a least-squares line through the target's
    /// |omega| over the same samples as `angular_acceleration_y` [deg/s^2] (negative while
    /// braking; NaN with fewer than two samples).
    pub angular_deceleration: f64,
    /// First recorded time at which the target's |omega| is below the stop threshold
    /// (`stop_omega_deg`) \[s\] (NaN if it never is, or without a threshold).
    pub time_to_stop: f64,
    /// Variation range (max - min) of the target's displacement |r(t) - r(0)| \[m\] (row 2).
    pub displacement_range: f64,
    /// Per-axis variation ranges of the target position \[m\].
    pub displacement_range_axes: [f64; 3],
    /// Variation range of the target's displacement relative to the servicer's base,
    /// |(r(t) - r_b(t)) - (r(0) - r_b(0))| \[m\]: how far the target moves in the grasp.
    pub displacement_range_relative: f64,
    /// Mean normal-force vector on each effector's tips while that effector touches, world \[N\] (row 3).
    pub normal_force_in_contact: [[f64; 3]; 2],
    /// Mean total normal force of each effector over the whole contact phase \[N\].
    pub normal_force_mean: [f64; 2],
    /// Mean resultant contact force and torque (about its CoM) on the target while any tip
    /// touches, world \[N\], [N m] (row 4).
    pub force_in_contact: [f64; 3],
    /// See `force_in_contact`.
    pub torque_in_contact: [f64; 3],
    /// Peak |torque_y| on the target (about its CoM, world) from first contact to the end [N m]
    /// (NaN if no contact).
    pub torque_y_peak: f64,
    /// Mean |torque_y| on the target (about its CoM, world) over samples after first contact in
    /// which any tip touches [N m].
    pub torque_y_mean_abs: f64,
    /// Mean magnitude |(force_x, force_y, force_z)| of the resultant contact force on the target,
    /// world, over samples in which any tip touches \[N\].
    pub force_in_contact_norm_mean: f64,
    /// Mean |tracking error| of arm 1's seven joints over the metric window \[deg\] (row 5).
    pub joint_error_mean_deg: [f64; 7],
    /// Mean |x_c error| of each effector over the window \[m\].
    pub xc_error_mean: [f64; 2],
    /// Peak |x_c error| of each effector over the window \[m\] (Fig. 18).
    pub xc_error_peak: [f64; 2],
    /// Variation range of the tip-to-face-centre distance over the window, averaged over the
    /// six tips \[m\] (row 6).
    pub tip_distance_range: f64,
    /// Fraction of samples after first contact in which each effector touches [-].
    pub contact_duty: [f64; 2],
    /// Fraction of samples after first contact in which each tip touches [-].
    pub tip_duty: Vec<f64>,
    /// Coefficient of variation of each effector's total normal force while touching [-].
    pub normal_force_cv: [f64; 2],
    /// Funnel clamp events of each arm's controller (PPASMC; 0 for SMC) [-].
    pub clamp_events: [f64; 2],
    /// Peak |command| per controlled coordinate of arm 1 over the window [N m, N].
    pub peak_command: [f64; 8],
    /// Total variation sum |dQ| of arm 1's joint 1-4 commands over the window [N m].
    pub command_variation: [f64; 4],
    /// Target |omega| at the end [deg/s].
    pub final_omega: f64,
    /// Target world omega at the end [deg/s].
    pub final_omega_vec: [f64; 3],
    /// Transverse rate sqrt(omega_x^2 + omega_z^2) at the end [deg/s] (nutation).
    pub final_nutation: f64,
    /// Target world omega_y at the first sample [deg/s].
    pub omega_y_initial: f64,
    /// Target world omega_y at the last sample [deg/s].
    pub omega_y_final: f64,
    /// The window used for rows 5 and 6 \[s\].
    pub window: [f64; 2],
    /// End of the grasp phase the contact metrics cover \[s\]: the supervisor's trigger time
    /// for a released run, else the end of the run (`duration`).
    pub grasp_end: f64,
}

fn col<'a>(r: &'a Recorder, name: &str) -> Result<Cow<'a, [f64]>> {
    r.require(name)
}

/// An array of `N` values from a fallible `f(k)`.
fn try_array<const N: usize>(mut f: impl FnMut(usize) -> Result<f64>) -> Result<[f64; N]> {
    let mut a = [0.0; N];
    for (k, x) in a.iter_mut().enumerate() {
        *x = f(k)?;
    }
    Ok(a)
}

fn mean(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// Computes the summary without a stop threshold ([`summarize_stopping`] with `None`).
pub fn summarize(r: &Recorder, window: [f64; 2]) -> Result<Summary> {
    summarize_stopping(r, window, None)
}

/// Least-squares slope of `y` against `t` over the samples `idx` (NaN with fewer than two).
fn slope(t: &[f64], y: impl Fn(usize) -> f64, idx: &[usize]) -> f64 {
    if idx.len() < 2 {
        return f64::NAN;
    }
    let tm = mean(idx.iter().map(|&i| t[i]));
    let ym = mean(idx.iter().map(|&i| y(i)));
    let num: f64 = idx.iter().map(|&i| (t[i] - tm) * (y(i) - ym)).sum();
    let den: f64 = idx.iter().map(|&i| (t[i] - tm).powi(2)).sum();
    num / den
}

/// Computes the summary of a whole run ([`summarize_grasp`] without a grasp end).
pub fn summarize_stopping(r: &Recorder, window: [f64; 2], stop_omega_deg: Option<f64>) -> Result<Summary> {
    summarize_grasp(r, window, stop_omega_deg, None)
}

/// Computes the summary; `window` is the metric window \[s\] for tracking errors and tip
/// distances (the paper's 400-500 s; clipped to the grasp); `stop_omega_deg` the run's stop
/// threshold [deg/s], when it has one (the deceleration fits then cover only the samples above
/// it, and `time_to_stop` is set); `grasp_end` the supervisor's trigger time \[s\] of a
/// released run: every metric but `duration` and the `final_*` states then covers only the
/// samples up to it, the grasp, not the release that follows (a hand backing off from a
/// tumbling target). A channel missing from `r` is an [`crate::Error::InvalidParameter`] that
/// names it.
pub fn summarize_grasp(
    r: &Recorder,
    window: [f64; 2],
    stop_omega_deg: Option<f64>,
    grasp_end: Option<f64>,
) -> Result<Summary> {
    let t_run = col(r, "t")?;
    let duration = t_run.last().copied().unwrap_or(0.0);
    // the samples of the grasp: all of them, or those up to the trigger (within half a record
    // step's rounding of the recorded times)
    let n = match grasp_end {
        Some(te) => t_run.partition_point(|&ti| ti <= te + 1e-9 * te.abs().max(1.0)),
        None => t_run.len(),
    };
    let t = &t_run[..n];
    let tend = t.last().copied().unwrap_or(0.0);
    let window = if window[0] < tend { [window[0], window[1].min(tend)] } else { [0.8 * tend, tend] };
    let in_win: Vec<usize> = (0..n).filter(|&i| t[i] >= window[0] && t[i] <= window[1]).collect();
    let n_tips = (0..).take_while(|k| r.index(&format!("tip{}_gap", k + 1)).is_some()).count();
    let gaps: Vec<Cow<[f64]>> = (0..n_tips).map(|k| col(r, &format!("tip{}_gap", k + 1))).collect::<Result<_>>()?;
    let tip_fn: Vec<Cow<[f64]>> = (0..n_tips).map(|k| col(r, &format!("tip{}_Fn", k + 1))).collect::<Result<_>>()?;
    let touching = |k: usize, i: usize| gaps[k][i] < 0.0;
    let first = (0..n).find(|&i| (0..n_tips).any(|k| touching(k, i)));
    let first_contact = first.map(|i| t[i]).unwrap_or(f64::NAN);
    let after: Vec<usize> = match first {
        Some(f) => (f..n).collect(),
        None => Vec::new(),
    };
    // row 1: slope of omega_y after first contact (above the stop threshold, when set)
    let wy = col(r, "omega_y")?;
    let w: Vec<Cow<[f64]>> = ["omega_x", "omega_y", "omega_z"].iter().map(|c| col(r, c)).collect::<Result<_>>()?;
    let w_norm = |i: usize| (w[0][i] * w[0][i] + w[1][i] * w[1][i] + w[2][i] * w[2][i]).sqrt();
    let braking: Vec<usize> = match stop_omega_deg {
        Some(s) => after.iter().copied().filter(|&i| w_norm(i) >= s).collect(),
        None => after.clone(),
    };
    let angular_acceleration_y = slope(t, |i| wy[i], &braking);
    let angular_deceleration = slope(t, w_norm, &braking);
    let time_to_stop = stop_omega_deg.and_then(|s| (0..n).find(|&i| w_norm(i) < s)).map(|i| t[i]).unwrap_or(f64::NAN);
    // row 2: displacement range
    let pos: Vec<Cow<[f64]>> = ["target_x", "target_y", "target_z"].iter().map(|c| col(r, c)).collect::<Result<_>>()?;
    let disp: Vec<f64> = (0..n)
        .map(|i| {
            ((pos[0][i] - pos[0][0]).powi(2) + (pos[1][i] - pos[1][0]).powi(2) + (pos[2][i] - pos[2][0]).powi(2)).sqrt()
        })
        .collect();
    let range = |x: &mut dyn Iterator<Item = f64>| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in x {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if hi >= lo {
            hi - lo
        } else {
            f64::NAN
        }
    };
    let displacement_range = range(&mut disp.iter().copied());
    let base: Vec<Cow<[f64]>> = ["base_x", "base_y", "base_z"].iter().map(|c| col(r, c)).collect::<Result<_>>()?;
    let rel = |i: usize, a: usize| (pos[a][i] - base[a][i]) - (pos[a][0] - base[a][0]);
    let displacement_range_relative =
        range(&mut (0..n).map(|i| (rel(i, 0).powi(2) + rel(i, 1).powi(2) + rel(i, 2).powi(2)).sqrt()));
    let displacement_range_axes = std::array::from_fn(|a| range(&mut pos[a][..n].iter().copied()));
    // rows 3, 4: in-contact means
    let arm_touch = |a: usize, i: usize| (3 * a..3 * a + 3).any(|k| touching(k, i));
    let mut normal_force_in_contact = [[f64::NAN; 3]; 2];
    let mut normal_force_mean = [f64::NAN; 2];
    let mut contact_duty = [f64::NAN; 2];
    let mut normal_force_cv = [f64::NAN; 2];
    for a in 0..2 {
        let idx: Vec<usize> = after.iter().copied().filter(|&i| arm_touch(a, i)).collect();
        for (d, ax) in ["x", "y", "z"].iter().enumerate() {
            let c = col(r, &format!("arm{}_Fn_{ax}", a + 1))?;
            normal_force_in_contact[a][d] = mean(idx.iter().map(|&i| c[i]));
        }
        let tips_fn = |i: usize| (3 * a..3 * a + 3).map(|k| tip_fn[k][i]).sum::<f64>();
        normal_force_mean[a] = mean(after.iter().map(|&i| tips_fn(i)));
        contact_duty[a] = if after.is_empty() { f64::NAN } else { idx.len() as f64 / after.len() as f64 };
        let m = mean(idx.iter().map(|&i| tips_fn(i)));
        let var = mean(idx.iter().map(|&i| (tips_fn(i) - m).powi(2)));
        normal_force_cv[a] = var.sqrt() / m;
    }
    let any: Vec<usize> = after.iter().copied().filter(|&i| (0..n_tips).any(|k| touching(k, i))).collect();
    let mean_of = |name: &str, idx: &[usize]| -> Result<f64> {
        let c = col(r, name)?;
        Ok(mean(idx.iter().map(|&i| c[i])))
    };
    let mean_abs_of = |name: &str, idx: &[usize]| -> Result<f64> {
        let c = col(r, name)?;
        Ok(mean(idx.iter().map(|&i| c[i].abs())))
    };
    let force_in_contact = try_array(|d| mean_of(["force_x", "force_y", "force_z"][d], &any))?;
    let torque_in_contact = try_array(|d| mean_of(["torque_x", "torque_y", "torque_z"][d], &any))?;
    let torque_y_peak = if after.is_empty() {
        f64::NAN
    } else {
        let c = col(r, "torque_y")?;
        after.iter().map(|&i| c[i].abs()).fold(0.0, f64::max)
    };
    let torque_y_mean_abs = mean_abs_of("torque_y", &any)?;
    let force_in_contact_norm_mean = {
        let f: Vec<Cow<[f64]>> = ["force_x", "force_y", "force_z"].iter().map(|c| col(r, c)).collect::<Result<_>>()?;
        mean(any.iter().map(|&i| (f[0][i] * f[0][i] + f[1][i] * f[1][i] + f[2][i] * f[2][i]).sqrt()))
    };
    // rows 5, 6 over the window
    let joint_error_mean_deg = try_array(|k| Ok(mean_abs_of(&format!("arm1_e{}", k + 1), &in_win)?.to_degrees()))?;
    let xc_error_mean = try_array(|a| mean_abs_of(&format!("arm{}_e_xc", a + 1), &in_win))?;
    let xc_error_peak = try_array(|a| {
        let c = col(r, &format!("arm{}_e_xc", a + 1))?;
        Ok(in_win.iter().map(|&i| c[i].abs()).fold(0.0, f64::max))
    })?;
    let tip_distance_range = {
        let ranges = (0..n_tips).map(|k| {
            let c = col(r, &format!("tip{}_center_distance", k + 1))?;
            Ok(range(&mut in_win.iter().map(|&i| c[i])))
        });
        mean(ranges.collect::<Result<Vec<f64>>>()?.into_iter())
    };
    let tip_duty = (0..n_tips)
        .map(|k| {
            if after.is_empty() {
                f64::NAN
            } else {
                after.iter().filter(|&&i| touching(k, i)).count() as f64 / after.len() as f64
            }
        })
        .collect();
    let clamp_events =
        try_array(|a| Ok(col(r, &format!("arm{}_clamp_events", a + 1))?[..n].last().copied().unwrap_or(0.0)))?;
    let qname = |k: usize| if k < 7 { format!("arm1_Q{}", k + 1) } else { "arm1_Q_xc".to_string() };
    let peak_command = try_array(|k| {
        let c = col(r, &qname(k))?;
        Ok(in_win.iter().map(|&i| c[i].abs()).fold(0.0, f64::max))
    })?;
    let command_variation = try_array(|k| {
        let c = col(r, &qname(k))?;
        Ok(in_win.windows(2).map(|w| (c[w[1]] - c[w[0]]).abs()).sum())
    })?;
    // the last record (NaN when the run recorded nothing, e.g. it failed on its first step)
    let last = |c: &[f64]| c.last().copied().unwrap_or(f64::NAN);
    let w_end = [last(&col(r, "omega_x")?), last(&wy), last(&col(r, "omega_z")?)];
    Ok(Summary {
        duration,
        first_contact,
        angular_acceleration_y,
        angular_deceleration,
        time_to_stop,
        displacement_range,
        displacement_range_axes,
        displacement_range_relative,
        normal_force_in_contact,
        normal_force_mean,
        force_in_contact,
        torque_in_contact,
        torque_y_peak,
        torque_y_mean_abs,
        force_in_contact_norm_mean,
        joint_error_mean_deg,
        xc_error_mean,
        xc_error_peak,
        tip_distance_range,
        contact_duty,
        tip_duty,
        normal_force_cv,
        clamp_events,
        peak_command,
        command_variation,
        final_omega: (w_end[0] * w_end[0] + w_end[1] * w_end[1] + w_end[2] * w_end[2]).sqrt(),
        final_omega_vec: w_end,
        final_nutation: (w_end[0] * w_end[0] + w_end[2] * w_end[2]).sqrt(),
        omega_y_initial: wy.first().copied().unwrap_or(f64::NAN),
        omega_y_final: last(&wy),
        window,
        grasp_end: tend,
    })
}

/// The Table 5 metrics of a summary as `(name, value)` pairs, in the units of [`Summary`]: the
/// deceleration, the displacement range, both effectors' in-contact normal-force magnitudes,
/// the in-contact torque (magnitude and y), the tip-distance range, the resultant force on
/// the target on the scale of effector 1's normal force (a difference of two squeezes that is
/// ideally zero) and the joint-error means.
pub fn table5(m: &Summary) -> Vec<(String, f64)> {
    let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let f_scale = norm(&m.normal_force_in_contact[0]);
    let mut out = vec![
        ("omega_y slope".to_string(), m.angular_acceleration_y),
        ("displacement range".to_string(), m.displacement_range),
        ("|F_n| effector 1".to_string(), f_scale),
        ("|F_n| effector 2".to_string(), norm(&m.normal_force_in_contact[1])),
        ("|torque| in contact".to_string(), norm(&m.torque_in_contact)),
        ("torque_y in contact".to_string(), m.torque_in_contact[1]),
        ("tip-distance range".to_string(), m.tip_distance_range),
    ];
    for k in 0..3 {
        out.push((format!("resultant force {k} / |F_n|"), m.force_in_contact[k] / f_scale));
    }
    for (k, e) in m.joint_error_mean_deg.iter().enumerate() {
        out.push((format!("mean |e| joint {}", k + 1), *e));
    }
    out
}

/// The largest change of a [`table5`] metric from `b` to `a` [-], with its name: relative to
/// `b`, except the resultant force, whose change on the normal-force scale is taken as it is.
pub fn table5_change(a: &Summary, b: &Summary) -> (f64, String) {
    let mut worst = (0.0, String::new());
    for ((n, x), (_, y)) in table5(a).into_iter().zip(table5(b)) {
        let change = if n.starts_with("resultant force") { (x - y).abs() } else { (x - y).abs() / y.abs().max(1e-300) };
        if change > worst.0 {
            worst = (change, n);
        }
    }
    worst
}
