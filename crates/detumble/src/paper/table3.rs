//! Table 3 of the paper (Sec. 2.4, Fig. 8): retreating the tip-circle centre by 0.2 m along the
//! effector axis by the effector alone or by the arm joints alone; the paper's values and the
//! rows of `detumble adjust`.

use crate::math::Vec3;
pub use crate::robot::adjust::{table3, Adjustment, TABLE3_Q0_DEG};

/// Table 3's joint changes for the arm-only adjustment \[deg\].
pub const TABLE3_DQ_DEG: [f64; 7] = [1.9, -0.02, 0.06, 0.07, -0.27, -0.32, -1.93];
/// Table 3's initial tip-circle centre, world \[m\].
pub const CENTER0_M: [f64; 3] = [6.0, 1.5, 0.0];
/// Table 3's final tip-circle centre (either adjustment), world \[m\].
pub const CENTER1_M: [f64; 3] = [6.0, 1.7, 0.0];
/// Table 3's initial drive position x_c \[m\].
pub const XC0_M: f64 = 0.3464;
/// Table 3's initial finger angle theta_p0 \[deg\] (erratum E3b: [`THETA0_ERRATUM_DEG`]).
pub const THETA0_DEG: f64 = 30.29;
/// The initial finger angle the paper's geometry gives at [`XC0_M`] (erratum E3b) \[deg\].
pub const THETA0_ERRATUM_DEG: f64 = 30.0;
/// Table 3's drive change of the effector-only adjustment \[m\].
pub const DELTA_XC_M: f64 = -0.241;
/// Table 3's tip-circle radius change of the effector-only adjustment \[m\].
pub const DELTA_RC_M: f64 = 0.192;
/// The paper's bound on the largest joint change of the arm-only adjustment \[deg\].
pub const MAX_JOINT_CHANGE_DEG: f64 = 2.0;

/// One row of `detumble adjust`: the item, our value, the paper's (empty where it gives none).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The item with its unit.
    pub item: &'static str,
    /// Our value.
    pub ours: String,
    /// The paper's value.
    pub paper: String,
}

fn spaced(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "))
}

/// The rows of the Table 3 comparison for the adjustment `a` (from [`table3`] at
/// [`TABLE3_Q0_DEG`]).
pub fn rows(a: &Adjustment) -> Vec<Row> {
    let v = |x: &Vec3| format!("[{:.3} {:.3} {:.3}]", x.x, x.y, x.z);
    let row = |item, ours: String, paper: String| Row { item, ours, paper };
    let dq: Vec<String> = a.delta_q.iter().map(|x| format!("{:.2}", x.to_degrees())).collect();
    let maxdq = a.delta_q.iter().fold(0.0f64, |m, x| m.max(x.abs())).to_degrees();
    vec![
        row("initial tip-circle centre [m]", v(&a.center0), spaced(&CENTER0_M)),
        row("final centre, effector only [m]", v(&a.center_effector), spaced(&CENTER1_M)),
        row("final centre, arm joints only [m]", v(&a.center_arm), spaced(&CENTER1_M)),
        row("initial joints [deg]", format!("{:?}", TABLE3_Q0_DEG), spaced(&TABLE3_Q0_DEG)),
        row(
            "initial x_c [m] (theta_p0 [deg])",
            format!("{:.4} ({:.2})", a.xc0, a.theta0.to_degrees()),
            format!("{XC0_M} ({THETA0_DEG}; erratum E3b: {THETA0_ERRATUM_DEG:.2})"),
        ),
        row(
            "effector only: delta x_c [m] (delta r_c [m])",
            format!("{:.4} ({:.4})", a.xc1 - a.xc0, a.delta_rc),
            format!("{DELTA_XC_M} ({DELTA_RC_M})"),
        ),
        row("arm only: delta joints [deg]", format!("[{}]", dq.join(" ")), format!("{:?}", TABLE3_DQ_DEG)),
        row("arm only: largest joint change [deg]", format!("{maxdq:.2}"), format!("< {MAX_JOINT_CHANGE_DEG}")),
        row(
            "arm only: position error [m], hand rotation [deg]",
            format!("{:.1e}, {:.3}", a.ik.position_error, a.ik.rotation_error.to_degrees()),
            String::new(),
        ),
    ]
}
