//! PPASMC's anti-windup and the actuator limits (`docs/control.md` §4, "Wind-up"): the
//! controller alone, driven by constructed error histories, against the same controller
//! without limits; and the located errors of a bad `[control.limits]`.

use detumble::control::{ActuatorLimits, BoundaryFn, Funnel, JointController, Ppasmc, PpasmcGains};
use detumble::sim::Scenario;

/// Table 4's arm gains on one DOF of inertia estimate 1 kg m^2, exponential funnel 0.2 -> 0.1 rad
/// (rate 5/s: settled to 1e-4 of its width by 2 s).
fn one_dof(limit: Option<f64>) -> Ppasmc {
    let b = BoundaryFn::Exponential { alpha0: 0.2, alpha_inf: 0.1, rate: 5.0 };
    let mut c = Ppasmc::new(vec![PpasmcGains::default()], vec![b], Funnel::default(), vec![1.0], "t").unwrap();
    if let Some(l) = limit {
        c.set_limits(&[l]);
    }
    c
}

const DT: f64 = 1e-3;

/// A persistent error `e` (inside the funnel, `h = e / alpha` <= 0.5) held for `n` control
/// periods from `t0`: returns the commands.
fn hold_error(c: &mut Ppasmc, t0: f64, n: usize, e: f64) -> Vec<f64> {
    let mut q = [0.0];
    (0..n)
        .map(|i| {
            c.update(t0 + i as f64 * DT, DT, &[e], &[0.0], &[0.0], &mut q);
            q[0]
        })
        .collect()
}

/// Projection: a constant error of one sign is a persistent excitation under which the
/// unprojected `f_hat_dot = -gamma_f C s` never changes sign, so `f_hat` grows linearly without
/// bound (checked: past 20 x the limit after 10 s); with the limit, `f_hat` stays in
/// `[-Q_max, Q_max]` and `beta_hat` in its projection set at every step (exact bounds: the
/// projection clamps).
#[test]
fn the_adaptation_stays_in_its_bounded_set_under_persistent_excitation() {
    let lim = 1.0;
    let mut free = one_dof(None);
    hold_error(&mut free, 0.0, 10_000, 0.05);
    assert!(free.f_hat[0] < -20.0 * lim, "the unprojected law must wind up here: f_hat = {}", free.f_hat[0]);

    let mut c = one_dof(Some(lim));
    let mut q = [0.0];
    for i in 0..10_000 {
        // alternate the sign every 2 s so both faces of the set are visited
        let e = if (i / 2000) % 2 == 0 { 0.05 } else { -0.05 };
        c.update(i as f64 * DT, DT, &[e], &[0.0], &[0.0], &mut q);
        assert!(c.f_hat[0].abs() <= lim, "step {i}: f_hat = {} outside [-{lim}, {lim}]", c.f_hat[0]);
        assert!((0.2..=5.0).contains(&c.beta_hat[0]), "step {i}: beta_hat = {}", c.beta_hat[0]);
        assert!(q[0].abs() <= lim, "step {i}: command {} beyond the limit", q[0]);
    }
}

/// Saturation: a command beyond the limit is clipped to exactly the limit, the integrator state
/// stops moving while saturated (its change over the last second of a 3 s saturation, with the
/// funnel settled, is below 1e-6 of the limit: the back-calculation's equilibrium is reached
/// at the rate 1 / T_t ~ 8/s; the free law moves by more than the limit in that second), and when the error reverses the
/// command leaves saturation within 0.1 s, where the free (plant-clipped) law stays pinned
/// for more than 1 s while it unwinds.
#[test]
fn a_saturated_command_is_clipped_its_integrator_stops_and_recovers() {
    let lim = 1.0;
    let (mut c, mut free) = (one_dof(Some(lim)), one_dof(None));
    let q = hold_error(&mut c, 0.0, 2000, 0.05);
    let f_mid = c.f_hat[0];
    let q2 = hold_error(&mut c, 2.0, 1000, 0.05);
    assert!(q.iter().chain(&q2).skip(10).all(|&x| x == lim), "the command must sit at the limit");
    assert!((c.f_hat[0] - f_mid).abs() < 1e-6 * lim, "f_hat still moves: {} -> {}", f_mid, c.f_hat[0]);
    hold_error(&mut free, 0.0, 2000, 0.05);
    let free_mid = free.f_hat[0];
    hold_error(&mut free, 2.0, 1000, 0.05);
    assert!(free_mid - free.f_hat[0] > lim, "the free law keeps winding: {free_mid} -> {}", free.f_hat[0]);
    assert!(free.f_hat[0] < -10.0 * lim, "the free law winds up: f_hat = {}", free.f_hat[0]);

    // the error reverses: count the periods until the (clipped) command leaves the limit
    let leave = |c: &mut Ppasmc| {
        let q = hold_error(c, 3.0, 3000, -0.01);
        q.iter().position(|&x| x.clamp(-lim, lim) < lim).unwrap_or(q.len())
    };
    let (n_aw, n_free) = (leave(&mut c), leave(&mut free));
    assert!((n_aw as f64) * DT < 0.1, "anti-windup: {} s to leave saturation", n_aw as f64 * DT);
    assert!((n_free as f64) * DT > 1.0, "free law: {} s to leave saturation", n_free as f64 * DT);
}

/// Without limits (`ActuatorLimits::NONE`) the law is the unprotected one to the bit.
#[test]
fn infinite_limits_leave_the_law_unchanged() {
    let (mut a, mut b) = (one_dof(Some(f64::INFINITY)), one_dof(None));
    let (qa, qb) = (hold_error(&mut a, 0.0, 3000, 0.05), hold_error(&mut b, 0.0, 3000, 0.05));
    assert_eq!(qa, qb);
    assert_eq!(a.f_hat, b.f_hat);
    assert!(ActuatorLimits::NONE.per_dof().iter().all(|x| x.is_infinite()));
}

/// A bad limit is a located error naming the field.
#[test]
fn a_bad_limit_names_its_field() {
    for (set, field) in [
        ("control.limits.joint_torque=[150, -1, 75, 35, 12, 12, 12]", "control.limits.joint_torque[1]"),
        ("control.limits.drive_force=0", "control.limits.drive_force"),
    ] {
        let e = Scenario::builtin("sim2_ppasmc", &[set]).and_then(|s| s.validate()).err();
        let msg = e.map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains(field), "{set}: {msg}");
    }
    // NaN cannot be written in TOML; the struct's check catches it
    let nan = ActuatorLimits { drive_force: f64::NAN, ..Default::default() };
    assert!(nan.validate("control.limits").unwrap_err().to_string().contains("control.limits.drive_force"));
    assert!(ActuatorLimits::default().validate("control.limits").is_ok());
}
