//! The braking metrics with a stop threshold (`metrics::summarize_stopping`), on a synthetic
//! record whose |omega| is piecewise linear along a fixed, non-y spin axis: before contact
//! constant, then braking at a known slope, then a slow tail below the threshold. The fit over
//! the samples above the threshold must return the braking slope exactly (to 1e-12, a few
//! hundred times the round-off of a least-squares sum over ~400 samples of magnitude ~100).

use detumble::sim::metrics::{summarize, summarize_stopping};
use detumble::sim::record::Recorder;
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
    for c in &mut r.columns {
        c.clear();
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
