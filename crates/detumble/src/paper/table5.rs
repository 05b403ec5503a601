//! Table 5 of the paper (Simulation 2, PPASMC against SMC): the paper's values, our rows beside
//! them, and the table as Markdown and CSV.
//!
//! The paper's numbers live here once, as numbers ([`PPASMC`], [`SMC`]); the claims
//! ([`super::claims`]) and the table's cells are computed from them.

use crate::sim::metrics::Summary;
use std::fmt::Write as _;

/// The paper's Table 5 values for one controller (Simulation 2; world axes, arm 1 unless a row
/// names both).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperColumn {
    /// Angular acceleration of the target, slope of `omega_y` [deg/s^2].
    pub angular_acceleration_y: f64,
    /// Variation range of the target displacement, world \[m\].
    pub displacement_range: f64,
    /// Mean in-contact normal force of effectors 1 and 2, world axes \[N\].
    pub normal_force_in_contact: [[f64; 3]; 2],
    /// Mean resultant in-contact force on the target, world axes \[N\].
    pub force_in_contact: [f64; 3],
    /// Mean resultant in-contact torque on the target about its CoM, world axes [N m].
    pub torque_in_contact: [f64; 3],
    /// Mean tracking error of arm 1's joints 1-7 over the metric window \[deg\].
    pub joint_error_mean_deg: [f64; 7],
    /// Variation range of the tip-to-face-centre distance over the metric window \[m\].
    pub tip_distance_range: f64,
}

/// The paper's PPASMC column of Table 5 (SI units as [`PaperColumn`]'s fields, angles in deg).
pub const PPASMC: PaperColumn = PaperColumn {
    angular_acceleration_y: -0.0177,
    displacement_range: 0.0083,
    normal_force_in_contact: [[0.061, 0.350, 0.010], [-0.063, -0.351, 0.031]],
    force_in_contact: [5e-4, 0.0, 6e-4],
    torque_in_contact: [-0.038, -0.070, 0.052],
    joint_error_mean_deg: [0.026, 0.022, 0.014, 0.007, 0.003, 0.093, 0.093],
    tip_distance_range: 0.062,
};

/// The paper's SMC column of Table 5 (SI units as [`PaperColumn`]'s fields, angles in deg).
pub const SMC: PaperColumn = PaperColumn {
    angular_acceleration_y: -0.0101,
    displacement_range: 0.0247,
    normal_force_in_contact: [[0.027, 0.177, 0.012], [-0.041, -0.177, 0.029]],
    force_in_contact: [7e-4, 0.0, 2e-3],
    torque_in_contact: [-0.030, -0.040, 0.025],
    joint_error_mean_deg: [0.183, 0.038, 0.090, 0.009, 0.006, 0.109, 0.109],
    tip_distance_range: 0.075,
};

/// The bound below which the paper calls the final nutation `sqrt(wx^2 + wz^2)` weakened
/// (`sqrt(2)`, the initial transverse rate, rounded as the paper does) [deg/s].
pub const NUTATION_BOUND_DEG_S: f64 = 1.414;

/// One row of the Table 5 comparison: the paper's cell and ours, (PPASMC, SMC).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The quantity with its unit.
    pub quantity: &'static str,
    /// The paper's cells (PPASMC, SMC), as printed (`-` where the paper gives none).
    pub paper: [String; 2],
    /// Our cells (PPASMC, SMC), at the paper's precision or finer.
    pub ours: [String; 2],
}

/// `[a, b, c]` with three decimals.
pub fn fmt3(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "))
}

/// The paper's force cells: shortest exponent form, zero as `0` (e.g. `[5e-4, 0, 6e-4]`).
fn fmt_exp(v: &[f64]) -> String {
    let cell = |x: &f64| if *x == 0.0 { "0".to_string() } else { format!("{x:e}") };
    format!("[{}]", v.iter().map(cell).collect::<Vec<_>>().join(", "))
}

/// `[a b c ...]` with `decimals` decimals, space separated (the paper's joint-error cells).
fn fmt_joints(v: &[f64], decimals: usize) -> String {
    format!("[{}]", v.iter().map(|x| format!("{x:.decimals$}")).collect::<Vec<_>>().join(" "))
}

/// The Table 5 comparison (PPASMC, SMC) with the paper's values beside ours.
pub fn rows(ppasmc: &Summary, smc: &Summary) -> Vec<Row> {
    let (a, b) = (ppasmc, smc);
    let ours = |f: &dyn Fn(&Summary) -> String| [f(a), f(b)];
    let paper = |f: &dyn Fn(&PaperColumn) -> String| [f(&PPASMC), f(&SMC)];
    let none = || ["-".to_string(), "-".to_string()];
    vec![
        Row {
            quantity: "Angular acceleration of target, omega_y slope [deg/s^2]",
            paper: paper(&|c| format!("{:.4}", c.angular_acceleration_y)),
            ours: ours(&|m| format!("{:.4}", m.angular_acceleration_y)),
        },
        Row {
            quantity: "Variation range of the target displacement [m]",
            paper: paper(&|c| format!("{:.4}", c.displacement_range)),
            ours: ours(&|m| format!("{:.4}", m.displacement_range)),
        },
        Row {
            quantity: "Variation range of the target displacement relative to the base [m]",
            paper: none(),
            ours: ours(&|m| format!("{:.4}", m.displacement_range_relative)),
        },
        Row {
            quantity: "Mean normal force of effector 1, in contact [N]",
            paper: paper(&|c| fmt3(&c.normal_force_in_contact[0])),
            ours: ours(&|m| fmt3(&m.normal_force_in_contact[0])),
        },
        Row {
            quantity: "Mean normal force of effector 2, in contact [N]",
            paper: paper(&|c| fmt3(&c.normal_force_in_contact[1])),
            ours: ours(&|m| fmt3(&m.normal_force_in_contact[1])),
        },
        Row {
            quantity: "Mean resultant force on the target, in contact [N]",
            paper: paper(&|c| fmt_exp(&c.force_in_contact)),
            ours: ours(&|m| {
                format!("[{:.1e}, {:.1e}, {:.1e}]", m.force_in_contact[0], m.force_in_contact[1], m.force_in_contact[2])
            }),
        },
        Row {
            quantity: "Mean resultant torque on the target, in contact [N m]",
            paper: paper(&|c| fmt3(&c.torque_in_contact)),
            ours: ours(&|m| fmt3(&m.torque_in_contact)),
        },
        Row {
            quantity: "Mean tracking error of arm-1 joints 1-7, 400-500 s [deg]",
            paper: paper(&|c| fmt_joints(&c.joint_error_mean_deg, 3)),
            ours: ours(&|m| fmt_joints(&m.joint_error_mean_deg, 4)),
        },
        Row {
            quantity: "Variation range of tip-to-face-centre distance, 400-500 s [m]",
            paper: paper(&|c| format!("{:.3}", c.tip_distance_range)),
            ours: ours(&|m| format!("{:.4}", m.tip_distance_range)),
        },
        Row {
            quantity: "Contact duty of effectors 1, 2 [-]",
            paper: none(),
            ours: ours(&|m| format!("{:.3}, {:.3}", m.contact_duty[0], m.contact_duty[1])),
        },
        Row {
            quantity: "Funnel clamp events (arm 1, arm 2) [-]",
            paper: ["0 (claimed)".to_string(), "-".to_string()],
            ours: ours(&|m| format!("{}, {}", m.clamp_events[0], m.clamp_events[1])),
        },
        Row {
            quantity: "Peak |Q| of arm-1 joints 1-4, 400-500 s [N m]",
            paper: none(),
            ours: ours(&|m| fmt3(&m.peak_command[..4])),
        },
        Row { quantity: "Final |omega| [deg/s]", paper: none(), ours: ours(&|m| format!("{:.3}", m.final_omega)) },
        Row {
            quantity: "Final nutation sqrt(wx^2 + wz^2) [deg/s]",
            paper: paper(&|_| format!("< {NUTATION_BOUND_DEG_S} (weakened)")),
            ours: ours(&|m| format!("{:.3}", m.final_nutation)),
        },
    ]
}

/// The header and rows as a Markdown table: quantity | paper PPASMC | detumble PPASMC | paper
/// SMC | detumble SMC.
pub fn markdown(rows: &[Row]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "| quantity | paper PPASMC | detumble PPASMC | paper SMC | detumble SMC |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for r in rows {
        let _ = writeln!(md, "| {} | {} | {} | {} | {} |", r.quantity, r.paper[0], r.ours[0], r.paper[1], r.ours[1]);
    }
    md
}

/// The rows as CSV with header `quantity,paper_ppasmc,detumble_ppasmc,paper_smc,detumble_smc`;
/// every field quoted (a `"` inside written as `'`).
pub fn csv(rows: &[Row]) -> String {
    let mut csv = String::from("quantity,paper_ppasmc,detumble_ppasmc,paper_smc,detumble_smc\n");
    let q = |x: &str| format!("\"{}\"", x.replace('"', "'"));
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{}",
            q(r.quantity),
            q(&r.paper[0]),
            q(&r.ours[0]),
            q(&r.paper[1]),
            q(&r.ours[1])
        );
    }
    csv
}

/// The header of the report's Table 5.
pub const HEADER: [&str; 5] = ["quantity", "paper PPASMC", "detumble PPASMC", "paper SMC", "detumble SMC"];
