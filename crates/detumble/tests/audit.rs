//! The momentum audit from the written records alone: a short run with contact is written to a
//! temp folder (`timeseries.npz` at every record, 100 Hz, and `timeseries.csv`), read back, and
//! checked against physics with no library state:
//! * momentum balance: the base hold is the only external wrench on robot + target, so
//!   `P(t1) - P(t0) = int F_hold dt` and `L_o(t1) - L_o(t0) = int (p_base x F_hold + tau_hold) dt`,
//!   `L_o` about the world origin, `tau_hold` about the base frame's origin `p_base`
//!   (`base_{x,y,z}`), integrated with the trapezoid rule over the 100 Hz samples;
//! * the target's attitude quaternion stays unit and its finite-difference rate gives the
//!   recorded body rates;
//! * the npz holds the CSV's values: exactly for its float64 channels, rounded to the nearest
//!   f32 for the others, and `manifest.json` lists every channel with its unit and type.

use detumble::sim::output::{run_to_folder_with, RunOptions, TimeseriesFormat};
use detumble::sim::Scenario;
use std::collections::HashMap;
use std::path::Path;

/// A 3 s run of the default scenario (Simulation 2, base held) with the hands closing from
/// t = 0, so that the tips touch within the run; files in `dir`. At a 1 ms step: the balance
/// below bounds only the quadrature of the 100 Hz samples, so the integrator's own momentum
/// error must be below it. At the default 5 ms (BDF3) the residuals exceed it: 8.6e-5 N s
/// against 4.0e-5 for the linear balance, and the hands' impacts leave 6.8e-4 N m s (0.29 %
/// of the angular impulse) in the angular one, against 4.6e-5 at 1 ms and 3.3e-5 at 2.5 ms
/// (measured).
fn run(dir: &Path) -> std::path::PathBuf {
    let mut sc = Scenario { duration: 3.0, name: "audit".into(), dt: 1e-3, ..Default::default() };
    sc.effector.schedule = [0.0, 0.5];
    assert!(sc.base.hold, "the audit needs a base hold (the only external wrench)");
    let options = RunOptions { timeseries: TimeseriesFormat::Both, npz_dt: Some(sc.record_dt), ..Default::default() };
    let (report, _) = run_to_folder_with(sc, dir, [0.0, 3.0], &options, |_, _| {}).unwrap();
    assert_eq!(report.status, "duration");
    report.folder
}

fn load(folder: &Path) -> HashMap<String, Vec<f64>> {
    detumble::npz::read(&folder.join("timeseries.npz")).unwrap().into_iter().collect()
}

fn vec3(ts: &HashMap<String, Vec<f64>>, stem: &str, k: usize) -> [f64; 3] {
    ["x", "y", "z"].map(|a| ts[&format!("{stem}_{a}")][k])
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// `(int f dt by the trapezoid rule over samples 0..=m, an estimate of its error)` with `m`
/// the last even index: the error estimate is `|I_h - I_2h|`, the difference from the rule on
/// every other sample, which is 3 times the `h^2` leading error term of `I_h` (Richardson), so
/// a generous bound of it; `f(k)` is sample `k`'s value.
fn trapezoid(t: &[f64], m: usize, f: impl Fn(usize) -> [f64; 3]) -> ([f64; 3], f64) {
    let rule = |step: usize| {
        let mut sum = [0.0; 3];
        for k in (step..=m).step_by(step) {
            let (a, b) = (f(k - step), f(k));
            for i in 0..3 {
                sum[i] += 0.5 * (t[k] - t[k - step]) * (a[i] + b[i]);
            }
        }
        sum
    };
    let (fine, coarse) = (rule(1), rule(2));
    (fine, norm([0, 1, 2].map(|i| fine[i] - coarse[i])))
}

#[test]
fn momentum_changes_by_the_base_holds_impulse_in_the_written_records() {
    let dir = tempfile::tempdir().unwrap();
    let folder = run(dir.path());
    let ts = load(&folder);
    let t = &ts["t"];
    let n = t.len();
    assert_eq!(n, 300, "100 Hz over 3 s");
    let in_contact = (1..=6).any(|k| ts[&format!("tip{k}_Fn")].iter().any(|&f| f > 0.0));
    assert!(in_contact, "no contact: the audit would not cover contact forces");
    let (first, last) = (0, (n - 1) / 2 * 2);

    // linear: dP/dt = F_hold
    let (impulse, trunc) = trapezoid(t, last, |k| vec3(&ts, "hold_force_world", k));
    let (p0, p1) = (vec3(&ts, "momentum_world", first), vec3(&ts, "momentum_world", last));
    let dp = [0, 1, 2].map(|i| p1[i] - p0[i]);
    // the hold force is float32 in the file: each sample off by <= 2^-24 relative, so the sum
    // by <= T max|F| 2^-24; the library's own balance holds to about 4e-7 of the impulse
    let fmax = (0..n).map(|k| norm(vec3(&ts, "hold_force_world", k))).fold(0.0, f64::max);
    let tol = trunc + 3.0 * fmax * 2f64.powi(-24) + 1e-6 * norm(impulse);
    let err = norm([0, 1, 2].map(|i| dp[i] - impulse[i]));
    eprintln!(
        "linear: |dP| {:.4e} N s, |impulse| {:.4e}, residual {err:.3e}, bound {tol:.3e}",
        norm(dp),
        norm(impulse)
    );
    assert!(norm(impulse) > 10.0 * tol, "the impulse ({:e}) is too small to audit", norm(impulse));
    assert!(err <= tol, "dP - int F = {err:e} N s > {tol:e}");

    // angular about the world origin: dL_o/dt = p_base x F_hold + tau_hold (about p_base)
    let moment = |k| {
        let m = cross(vec3(&ts, "base", k), vec3(&ts, "hold_force_world", k));
        let tau = vec3(&ts, "hold_torque_at_base_world", k);
        [m[0] + tau[0], m[1] + tau[1], m[2] + tau[2]]
    };
    let (ang_impulse, trunc) = trapezoid(t, last, moment);
    let (l0, l1) =
        (vec3(&ts, "angular_momentum_at_origin_world", first), vec3(&ts, "angular_momentum_at_origin_world", last));
    let dl = [0, 1, 2].map(|i| l1[i] - l0[i]);
    let mmax = (0..n).map(|k| norm(moment(k))).fold(0.0, f64::max);
    let tol = trunc + 3.0 * 3.0 * mmax * 2f64.powi(-24) + 1e-6 * norm(ang_impulse);
    let err = norm([0, 1, 2].map(|i| dl[i] - ang_impulse[i]));
    eprintln!(
        "angular: |dL| {:.4e} N m s, |impulse| {:.4e}, residual {err:.3e}, bound {tol:.3e}",
        norm(dl),
        norm(ang_impulse)
    );
    assert!(norm(ang_impulse) > 10.0 * tol, "the angular impulse ({:e}) is too small to audit", norm(ang_impulse));
    assert!(err <= tol, "dL - int M = {err:e} N m s > {tol:e}");

    // and the parts add up to the system (robot and target float32: 2^-24 of the largest part)
    for (sys, parts) in
        [("momentum_world", "momentum_world"), ("angular_momentum_at_origin_world", "angular_momentum_at_origin_world")]
    {
        for k in 0..n {
            let (s, r, g) =
                (vec3(&ts, sys, k), vec3(&ts, &format!("robot_{parts}"), k), vec3(&ts, &format!("target_{parts}"), k));
            let scale = norm(r).max(norm(g));
            assert!(norm([0, 1, 2].map(|i| s[i] - r[i] - g[i])) <= 2.0 * scale * 2f64.powi(-23), "{sys} at sample {k}");
        }
    }
}

/// Hamilton product `a b` of `(w, x, y, z)` quaternions.
fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

#[test]
fn the_target_quaternion_is_unit_and_its_rate_gives_the_body_rates() {
    let dir = tempfile::tempdir().unwrap();
    let ts = load(&run(dir.path()));
    let t = &ts["t"];
    let q = |k: usize| ["w", "x", "y", "z"].map(|c| ts[&format!("q_world_from_target_{c}")][k]);
    let w = |k: usize| vec3(&ts, "omega_target_body", k).map(f64::to_radians);
    let n = t.len();
    for k in 0..n {
        let qk = q(k);
        let len = qk.iter().map(|x| x * x).sum::<f64>().sqrt();
        // four float32 components, each within half an ulp (2^-25) of a unit quaternion's
        assert!((len - 1.0).abs() <= 4.0 * 2f64.powi(-25), "|q| = {len} at t = {}", t[k]);
    }
    // q' = q (0, omega_body) / 2, so omega_body = 2 conj(q) q'; q' by central differences
    let h = t[1] - t[0];
    // truncation: the central difference errs by h^2/6 |q'''| (|q'''| <= |omega''| / 2 + ...);
    // estimated from the recorded rates' second differences and |omega|^3; rounding: the
    // components' half-ulps over 2h, times 2 and 2 for the four components
    let mut worst: f64 = 0.0;
    let mut bound: f64 = 0.0;
    for k in 1..n - 1 {
        let (a, b) = (q(k - 1), q(k + 1));
        let qd = [0, 1, 2, 3].map(|i| (b[i] - a[i]) / (t[k + 1] - t[k - 1]));
        let qc = q(k);
        let conj = [qc[0], -qc[1], -qc[2], -qc[3]];
        let fd = qmul(conj, qd).map(|x| 2.0 * x);
        let rec = w(k);
        let err = norm([fd[1] - rec[0], fd[2] - rec[1], fd[3] - rec[2]]);
        let (wa, wb) = (w(k - 1), w(k + 1));
        let wdd = norm([0, 1, 2].map(|i| (wa[i] - 2.0 * rec[i] + wb[i]) / (h * h)));
        let trunc = h * h / 6.0 * (3.0 * wdd + norm(rec).powi(3));
        let round = 4.0 * 2f64.powi(-25) / (2.0 * h) * 2.0 + 1e-6 * norm(rec);
        worst = worst.max(err);
        bound = bound.max(trunc + round);
        assert!(err <= trunc + round, "t = {}: |omega_fd - omega| = {err:e} rad/s > {:e}", t[k], trunc + round);
    }
    eprintln!("quaternion rate: worst {worst:.3e} rad/s, bound up to {bound:.3e}");
}

#[test]
fn the_npz_holds_the_csv_values_and_the_manifest_lists_the_channels() {
    let dir = tempfile::tempdir().unwrap();
    let folder = run(dir.path());
    let npz = detumble::npz::read(&folder.join("timeseries.npz")).unwrap();
    let csv = std::fs::read_to_string(folder.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(header.len(), npz.len(), "one npz member per CSV column");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("manifest.json")).unwrap()).unwrap();
    let channels = manifest["channels"].as_array().unwrap();
    assert_eq!(channels.len(), npz.len());
    for (k, ((name, values), ch)) in npz.iter().zip(channels).enumerate() {
        let unit = ch["unit"].as_str().unwrap();
        assert_eq!(header[k], format!("{name} [{unit}]"), "the same channels in the same order");
        assert_eq!(ch["name"].as_str().unwrap(), name);
        assert_eq!(values.len(), rows.len(), "{name}");
        let wide = ch["npz_dtype"] == "float64";
        for (v, row) in values.iter().zip(&rows) {
            let exact = if wide { row[k] } else { row[k] as f32 as f64 };
            assert_eq!(*v, exact, "{name}");
        }
    }
    assert_eq!(channels[0]["npz_dtype"], "float64", "time is float64");
}

#[test]
fn the_default_npz_thins_to_its_period_and_bad_periods_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = Scenario { duration: 1.0, name: "thin".into(), ..Default::default() };
    sc.effector.schedule = [0.0, 0.5];
    let (report, rec) =
        run_to_folder_with(sc.clone(), dir.path(), [0.0, 1.0], &RunOptions::default(), |_, _| {}).unwrap();
    assert!(!report.folder.join("timeseries.csv").exists(), "the CSV is an option");
    let ts = load(&report.folder);
    let every = (detumble::sim::output::DEFAULT_NPZ_DT / sc.record_dt).round() as usize;
    assert!(every > 1);
    let t = rec.column("t").unwrap();
    assert_eq!(ts["t"], t.iter().step_by(every).copied().collect::<Vec<_>>(), "every {every}th record from the first");
    for bad in [0.0, -1.0, f64::NAN] {
        let o = RunOptions { npz_dt: Some(bad), ..Default::default() };
        let Err(e) = run_to_folder_with(sc.clone(), dir.path(), [0.0, 1.0], &o, |_, _| {}) else {
            panic!("npz_dt = {bad} was accepted")
        };
        let e = e.to_string();
        assert!(e.contains("npz_dt") && e.contains("must be > 0"), "{e}");
    }
}

/// The recorder reads the momentum from the kinematics the record point leaves in the
/// simulation's workspaces; a `MomentumProbe` recomputes it from the state on workspaces of its
/// own. At every record of a run with contact, under the default BDF3 and under BDF2 (whose
/// record points are an extra evaluation) and ROS2, each at its own default step, both must
/// give the same totals bit for bit.
#[test]
fn recorded_momentum_is_the_probes_at_every_record() {
    use detumble::sim::audit::MomentumProbe;
    use detumble::sim::record::Recorder;
    use detumble::sim::{IntegratorKind, Observer, Simulation};
    struct Both {
        rec: Recorder,
        probe: MomentumProbe,
        checked: usize,
    }
    impl Observer for Both {
        fn observe(&mut self, sim: &Simulation) {
            self.rec.observe(sim);
            let (r, t) = self.probe.evaluate(sim);
            for (stem, total) in
                [("momentum_world", r.lin + t.lin), ("angular_momentum_at_origin_world", r.ang + t.ang)]
            {
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    let col = self.rec.column(&format!("{stem}_{axis}")).unwrap();
                    assert_eq!(col.last().copied(), Some(total[k]), "{stem}_{axis} at t = {}", sim.t());
                }
            }
            self.checked += 1;
        }
    }
    for integrator in [IntegratorKind::Bdf3, IntegratorKind::Bdf2, IntegratorKind::Rosenbrock2] {
        let mut sc = Scenario { duration: 1.5, integrator, ..Default::default() };
        sc.dt = integrator.default_dt(sc.control.dt);
        sc.effector.schedule = [0.0, 0.5];
        let mut sim = Simulation::new(sc).unwrap();
        let mut both = Both { rec: Recorder::new(&sim), probe: MomentumProbe::new(&sim), checked: 0 };
        sim.run(&mut both, |_| {}).unwrap();
        let touched = both.rec.column("tip1_Fn").unwrap().iter().any(|&f| f > 0.0);
        assert!(both.checked > 100 && touched, "{integrator:?}: {} records, contact {touched}", both.checked);
    }
}
