//! Motion envelope of a tumbling target and what it asks of the effectors (paper Sec. 2.1,
//! Fig. 2).
//!
//! The target is propagated torque-free (RK4 on its one-body model) and sampled. For the
//! paper's isotropic cube the body axes cone about the fixed angular velocity: the face normal
//! `n` (the body axis nearest `omega`) keeps the half-angle `beta = angle(n, H)` to the
//! angular momentum `H`, its tilt from its initial direction is `cos tau = cos^2 beta +
//! sin^2 beta cos(|omega| t)` (so at most `2 beta`), and a face point at distance `rho` from the
//! face centre "jumps" along the spin axis by roughly `2 rho sin beta` peak to peak.

use crate::dynamics::{forward_kinematics, momentum, Data, Rk4};
use crate::math::{Transform, Vec3};
use crate::target::Target;

/// One sampled instant of the target's torque-free motion.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Time \[s\].
    pub t: f64,
    /// `world_from_body` pose of the target.
    pub pose: Transform,
    /// Angular velocity, body frame [rad/s].
    pub omega_body: Vec3,
}

/// Torque-free samples of the target from its initial state: `n + 1` instants `k * dt_sample`,
/// integrated with RK4 at `dt` (`dt_sample` must be a multiple of `dt`).
pub fn propagate(target: &Target, duration: f64, dt: f64, dt_sample: f64) -> Vec<Sample> {
    let model = &target.model;
    let mut data = Data::new(model);
    let mut rk = Rk4::new(model);
    let (mut q, mut v) = (target.q0.to_vec(), target.v0.to_vec());
    let tau = [0.0; 6];
    let sub = (dt_sample / dt).round().max(1.0) as usize;
    let n = (duration / dt_sample).round() as usize;
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        forward_kinematics(model, &mut data, &q, None, None);
        out.push(Sample {
            t: k as f64 * dt_sample,
            pose: data.world_from_body[0],
            omega_body: Vec3::new(v[0], v[1], v[2]),
        });
        if k < n {
            for _ in 0..sub {
                rk.step(model, &mut data, &mut q, &mut v, &tau, None, dt_sample / sub as f64);
            }
        }
    }
    out
}

/// The envelope and contact-face figures of merit.
#[derive(Clone, Debug)]
pub struct EnvelopeReport {
    /// Initial angular velocity, body frame [rad/s].
    pub omega0: Vec3,
    /// Body axis (0, 1, 2 = x, y, z) whose face is the prospective contact face (nearest
    /// `omega`), and its sign.
    pub face_axis: (usize, f64),
    /// World axis (0, 1, 2) nearest the spin, along which jumps are measured.
    pub spin_axis: usize,
    /// Cone half-angle: mean angle between the face normal and the angular momentum \[rad\].
    pub cone_half_angle: f64,
    /// Its range over the window (min, max) \[rad\]: constant for an isotropic body.
    pub cone_half_angle_range: (f64, f64),
    /// Maximum angle between the face normal and its initial direction \[rad\].
    pub max_tilt: f64,
    /// Coning period of the face normal (time for the tilt to return to its minimum) \[s\].
    pub coning_period: f64,
    /// Largest transverse-to-spin ratio of the initial rate, per component [-] (paper: 5 %).
    pub nutation_ratio_component: f64,
    /// Total transverse-to-spin ratio `|omega_perp| / |omega_spin|` [-].
    pub nutation_ratio_total: f64,
    /// Envelope extents of all corners relative to the initial body origin, world axes:
    /// `[[min_x, max_x], [min_y, max_y], [min_z, max_z]]` \[m\].
    pub extents: [[f64; 2]; 3],
    /// Face points as (distance from the face centre \[m\], peak-to-peak jump along the spin
    /// axis \[m\]) on a 41 x 41 grid of the contact face.
    pub jumps: Vec<(f64, f64)>,
    /// Jump of the face centre \[m\].
    pub jump_center: f64,
    /// Jump of each face corner \[m\].
    pub jump_corners: [f64; 4],
    /// Least-squares slope of jump against radius through the origin [-].
    pub jump_slope: f64,
    /// The samples the report was computed from (one coning period and a margin).
    pub samples: Vec<Sample>,
}

fn angle(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Most samples [`analyze`] keeps (1.5 spin periods at `dt_sample`).
pub const MAX_SAMPLES: f64 = 1e6;

/// Most RK4 steps [`analyze`] takes (1.5 spin periods at `min(dt_sample, 1 ms)`).
pub const MAX_STEPS: f64 = 5e7;

/// Analyses the target's torque-free motion over about 1.5 spin periods, sampled at
/// `dt_sample` \[s\] (integration at 1 ms or finer). A target at rest has no envelope, and the
/// work is bounded: at most [`MAX_SAMPLES`] samples and [`MAX_STEPS`] steps, else an error
/// naming the field to change. Every number of the report is checked finite.
pub fn analyze(target: &Target, dt_sample: f64) -> crate::Result<EnvelopeReport> {
    use crate::error::num;
    let bad = |field: &str, reason: String| crate::Error::InvalidParameter { field: field.into(), reason };
    if !(dt_sample.is_finite() && dt_sample > 0.0 && dt_sample <= 1.0) {
        return Err(bad("--dt", format!("must be in (0, 1] s, got {}", num(dt_sample))));
    }
    let w0 = Vec3::new(target.v0[0], target.v0[1], target.v0[2]);
    let wn = w0.norm();
    if wn.is_nan() || wn <= 0.0 {
        return Err(bad("target.omega_deg", "the target does not rotate: its motion envelope is a point".into()));
    }
    let t_spin = std::f64::consts::TAU / wn;
    let dt = (dt_sample).min(1e-3);
    let (n_samples, n_steps) = (1.5 * t_spin / dt_sample, 1.5 * t_spin / dt);
    if dt_sample < 1e-3 && n_samples > MAX_SAMPLES {
        return Err(bad(
            "--dt",
            format!(
                "{} s over 1.5 spin periods ({} s) is {n_samples:.3e} samples, more than {MAX_SAMPLES:e}",
                num(dt_sample),
                num(1.5 * t_spin)
            ),
        ));
    }
    if n_steps > MAX_STEPS {
        return Err(bad(
            "target.omega_deg",
            format!(
                "|omega| = {} deg/s spins once in {} s: 1.5 spins at {} s steps is {n_steps:.3e} steps, more than \
                 {MAX_STEPS:e}",
                num(wn.to_degrees()),
                num(t_spin),
                num(dt)
            ),
        ));
    }
    if n_samples > MAX_SAMPLES {
        return Err(bad(
            "--dt",
            format!("{} s over 1.5 spin periods is {n_samples:.3e} samples, more than {MAX_SAMPLES:e}", num(dt_sample)),
        ));
    }
    let samples = propagate(target, 1.5 * t_spin, dt, dt_sample);
    // contact face: the body axis nearest omega (in the body frame at t = 0)
    let k = (0..3).max_by(|&a, &b| w0[a].abs().total_cmp(&w0[b].abs())).unwrap_or(1);
    let sign = if w0[k] >= 0.0 { 1.0 } else { -1.0 };
    let mut axis = Vec3::zeros();
    axis[k] = sign;
    let w_world0 = samples[0].pose.rot * w0;
    let spin_axis = (0..3).max_by(|&a, &b| w_world0[a].abs().total_cmp(&w_world0[b].abs())).unwrap_or(1);
    // angular momentum direction (constant, world)
    let model = &target.model;
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &target.q0, Some(&target.v0), None);
    let h = momentum(model, &data);
    let com = crate::dynamics::center_of_mass(model, &data);
    let h_com = h.ang - com.cross(&h.lin);
    let n0 = samples[0].pose.rot * axis;
    let normals: Vec<Vec3> = samples.iter().map(|s| s.pose.rot * axis).collect();
    let cones: Vec<f64> = normals.iter().map(|n| angle(n, &h_com)).collect();
    let tilts: Vec<f64> = normals.iter().map(|n| angle(n, &n0)).collect();
    // coning period: first minimum of the tilt after its first maximum (parabolic refinement)
    let imax = (1..tilts.len())
        .find(|&i| i + 1 < tilts.len() && tilts[i] >= tilts[i - 1] && tilts[i] > tilts[i + 1])
        .unwrap_or(0);
    let imin = (imax + 1..tilts.len() - 1).find(|&i| tilts[i] <= tilts[i - 1] && tilts[i] < tilts[i + 1]);
    let coning_period = match imin {
        Some(i) => {
            // the tilt has a kink-free minimum of cos: refine on cos(tilt), which is smooth
            let (a, b, c) = (tilts[i - 1].cos(), tilts[i].cos(), tilts[i + 1].cos());
            let denom = a - 2.0 * b + c;
            let off = if denom.abs() > 1e-300 { 0.5 * (a - c) / denom } else { 0.0 };
            (i as f64 + off) * dt_sample
        }
        None => f64::NAN,
    };
    let n_window = if coning_period.is_finite() {
        ((coning_period / dt_sample).ceil() as usize + 1).min(samples.len())
    } else {
        samples.len()
    };
    let window = &samples[..n_window];
    let max_tilt = tilts[..n_window].iter().copied().fold(0.0, f64::max);
    let cmin = cones[..n_window].iter().copied().fold(f64::INFINITY, f64::min);
    let cmax = cones[..n_window].iter().copied().fold(0.0, f64::max);
    let cmean = cones[..n_window].iter().sum::<f64>() / n_window as f64;
    // nutation ratios
    let spin = w0[k].abs();
    let comp = (0..3).filter(|&j| j != k).map(|j| w0[j].abs() / spin).fold(0.0, f64::max);
    let total = (w0.norm_squared() - spin * spin).max(0.0).sqrt() / spin;
    // envelope extents of all corners
    let origin = Vec3::new(target.q0[0], target.q0[1], target.q0[2]);
    let corners = target.corners();
    let mut extents = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for s in window {
        for c in &corners {
            let p = s.pose.act_point(c) - origin;
            for d in 0..3 {
                extents[d][0] = extents[d][0].min(p[d]);
                extents[d][1] = extents[d][1].max(p[d]);
            }
        }
    }
    // jumps of face points along the spin axis
    let hs = target.half_size;
    let (u, w) = ((k + 1) % 3, (k + 2) % 3);
    let face_point = |a: f64, b: f64| {
        let mut p = Vec3::zeros();
        p[k] = sign * hs[k];
        p[u] = a;
        p[w] = b;
        p
    };
    let jump = |p: &Vec3| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in window {
            let y = s.pose.act_point(p)[spin_axis];
            lo = lo.min(y);
            hi = hi.max(y);
        }
        hi - lo
    };
    let mut jumps = Vec::with_capacity(41 * 41);
    for i in 0..41 {
        for j in 0..41 {
            let a = -hs[u] + 2.0 * hs[u] * i as f64 / 40.0;
            let b = -hs[w] + 2.0 * hs[w] * j as f64 / 40.0;
            jumps.push(((a * a + b * b).sqrt(), jump(&face_point(a, b))));
        }
    }
    let num_rj: f64 = jumps.iter().map(|(r, j)| r * j).sum();
    let den: f64 = jumps.iter().map(|(r, _)| r * r).sum();
    let jump_corners =
        [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].map(|(a, b)| jump(&face_point(a * hs[u], b * hs[w])));
    let report = EnvelopeReport {
        omega0: w0,
        face_axis: (k, sign),
        spin_axis,
        cone_half_angle: cmean,
        cone_half_angle_range: (cmin, cmax),
        max_tilt,
        coning_period,
        nutation_ratio_component: comp,
        nutation_ratio_total: total,
        extents,
        jump_center: jump(&face_point(0.0, 0.0)),
        jump_corners,
        jump_slope: num_rj / den,
        jumps,
        samples,
    };
    // every computed number finite (the coning period is NaN when no coning was found)
    let r = &report;
    let mut values = vec![
        ("cone half-angle", r.cone_half_angle),
        ("max tilt", r.max_tilt),
        ("nutation ratio", r.nutation_ratio_total),
        ("jump at the face centre", r.jump_center),
        ("jump slope", r.jump_slope),
    ];
    values.extend(r.extents.iter().flatten().map(|&x| ("envelope extents", x)));
    values.extend(r.jump_corners.iter().map(|&x| ("corner jumps", x)));
    values.extend(r.jumps.iter().map(|&(_, j)| ("face-point jumps", j)));
    if let Some((what, x)) = values.into_iter().find(|(_, x)| !x.is_finite()) {
        return Err(bad(
            "target",
            format!("the envelope's {what} is not finite ({}): the target's numbers are out of range", num(x)),
        ));
    }
    Ok(report)
}
