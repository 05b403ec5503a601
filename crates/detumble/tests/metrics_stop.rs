//! The braking metrics with a stop threshold (`metrics::summarize_stopping`), on a synthetic
//! record whose |omega| is piecewise linear along a fixed, non-y spin axis: before contact
//! constant, then braking at a known slope, then a slow tail below the threshold. The fit over
//! the samples above the threshold must return the braking slope exactly (to 1e-12, a few
//! hundred times the round-off of a least-squares sum over ~400 samples of magnitude ~100).

use detumble::sim::metrics::{summarize, summarize_grasp, summarize_stopping};
use detumble::sim::record::{Recorder, Samples};
use detumble::sim::{Scenario, Simulation};

/// Braking slope of |omega| [deg/s^2], its start [s] and start value [deg/s].
const SLOPE: f64 = -0.4;
const T_CONTACT: f64 = 10.0;
const W0: f64 = 20.0;
/// The spin axis (unit, not y): omega_y = 6/7 |omega|.
const AXIS: [f64; 3] = [2.0 / 7.0, 6.0 / 7.0, -3.0 / 7.0];

/// |omega|(t): W0 until contact, W0 + SLOPE (t - T_CONTACT) down to 4 deg/s at t = 50 s, then
/// a slower fall (-0.06 deg/s^2) to 1 deg/s at 100 s.
fn omega_norm(t: f64) -> f64 {
    if t < T_CONTACT {
        W0
    } else if t <= 50.0 {
        W0 + SLOPE * (t - T_CONTACT)
    } else {
        4.0 - 0.06 * (t - 50.0)
    }
}

/// A record of 1001 samples over [0, 100] s with the channels of a real run (zeros), a tip
/// touching from `T_CONTACT` and omega along `AXIS` with |omega| = `omega_norm`.
fn synthetic() -> Recorder {
    let sim = Simulation::new(Scenario::builtin("sim2_ppasmc", &["duration=1"]).unwrap()).unwrap();
    let mut r = Recorder::new(&sim);
    let idx = |r: &Recorder, name: &str| r.index(name).unwrap();
    let (it, ig) = (idx(&r, "t"), idx(&r, "tip1_gap"));
    let iw = [idx(&r, "omega_x"), idx(&r, "omega_y"), idx(&r, "omega_z")];
    let others: Vec<usize> = (2..=6).map(|k| idx(&r, &format!("tip{k}_gap"))).collect();
    // every column at f64 (a recorder keeps most as f32; the metrics read either), so that the
    // synthetic record is exact and the fits can be checked to round-off
    for c in &mut r.columns {
        *c = Samples::F64(Vec::new());
    }
    for i in 0..=1000 {
        let t = i as f64 * 0.1;
        for (k, c) in r.columns.iter_mut().enumerate() {
            let v = if k == it {
                t
            } else if k == ig {
                if t >= T_CONTACT {
                    -1e-3
                } else {
                    1e-2
                }
            } else if others.contains(&k) {
                1e-2
            } else if let Some(a) = iw.iter().position(|&j| j == k) {
                AXIS[a] * omega_norm(t)
            } else {
                0.0
            };
            c.push(v);
        }
    }
    r
}

#[test]
fn fits_only_the_braking_above_the_stop_threshold() {
    let r = synthetic();
    let threshold = 5.02;
    let s = summarize_stopping(&r, [80.0, 100.0], Some(threshold)).unwrap();
    assert!((s.angular_deceleration - SLOPE).abs() < 1e-12, "{}", s.angular_deceleration);
    assert!((s.angular_acceleration_y - SLOPE * AXIS[1]).abs() < 1e-12, "{}", s.angular_acceleration_y);
    // the first sample below 5.02 deg/s: |omega| = 5.02 at t = 47.45 s, between two samples
    // (47.4 s: 5.04 deg/s, 47.5 s: 5.0 deg/s), so t[475]
    let t = r.require("t").unwrap();
    assert_eq!(s.time_to_stop, t[475]);
    assert!(omega_norm(t[475]) < threshold && omega_norm(t[474]) > threshold);
    // the whole-run fit mixes in the tail and so reports a slower braking
    let all = summarize(&r, [80.0, 100.0]).unwrap();
    assert!(all.angular_deceleration > SLOPE + 0.05, "{}", all.angular_deceleration);
}

#[test]
fn without_a_threshold_nothing_changes() {
    let r = synthetic();
    let a = summarize(&r, [80.0, 100.0]).unwrap();
    let b = summarize_stopping(&r, [80.0, 100.0], None).unwrap();
    // bit for bit (NaN fields compared through their JSON form)
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
    assert!(a.time_to_stop.is_nan());
    // the omega_y fit over every sample after first contact, recomputed here independently
    let t = r.require("t").unwrap();
    let wy = r.require("omega_y").unwrap();
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= T_CONTACT).collect();
    let m = idx.len() as f64;
    let (st, sy) = (idx.iter().map(|&i| t[i]).sum::<f64>() / m, idx.iter().map(|&i| wy[i]).sum::<f64>() / m);
    let num: f64 = idx.iter().map(|&i| (t[i] - st) * (wy[i] - sy)).sum();
    let den: f64 = idx.iter().map(|&i| (t[i] - st).powi(2)).sum();
    assert!((a.angular_acceleration_y - num / den).abs() < 1e-12 * (num / den).abs());
    // the axis is fixed, so |omega|'s slope is omega_y's over its share of the axis
    assert!((a.angular_deceleration - a.angular_acceleration_y / AXIS[1]).abs() < 1e-12);
    // a threshold only moves the three braking fields
    let mut c = summarize_stopping(&r, [80.0, 100.0], Some(5.0)).unwrap();
    c.angular_acceleration_y = a.angular_acceleration_y;
    c.angular_deceleration = a.angular_deceleration;
    c.time_to_stop = a.time_to_stop;
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&c).unwrap());
}

/// A released run's metrics cover the grasp only: with `grasp_end` = 30 s they equal, field
/// for field, those of the same record cut after its 30 s sample, except the run's `duration`
/// and end states (`final_*`, `omega_y_final`), which stay those of the whole record.
#[test]
fn a_grasp_end_cuts_the_contact_metrics_at_the_trigger() {
    let r = synthetic();
    let te = 30.0;
    let g = summarize_grasp(&r, [80.0, 100.0], None, Some(te)).unwrap();
    let mut cut = synthetic();
    for c in &mut cut.columns {
        c.truncate(301);
    }
    assert_eq!(cut.require("t").unwrap().last().copied(), Some(30.0));
    let mut c = summarize(&cut, [80.0, 100.0]).unwrap();
    assert_eq!(g.grasp_end, 30.0);
    assert_eq!(g.duration, 100.0);
    assert!((g.final_omega - omega_norm(100.0)).abs() < 1e-12, "{}", g.final_omega);
    // the fit now sees only the linear braking between 10 and 30 s
    assert!((g.angular_deceleration - SLOPE).abs() < 1e-12, "{}", g.angular_deceleration);
    c.duration = g.duration;
    c.final_omega = g.final_omega;
    c.final_omega_vec = g.final_omega_vec;
    c.final_nutation = g.final_nutation;
    c.omega_y_final = g.omega_y_final;
    assert_eq!(serde_json::to_string(&g).unwrap(), serde_json::to_string(&c).unwrap());
    // without a grasp end, the grasp is the run
    let whole = summarize_grasp(&r, [80.0, 100.0], None, None).unwrap();
    assert_eq!(whole.grasp_end, whole.duration);
}
