//! The paper's claims (`ANALYSIS.md` §6, B1-B11 and C1-C3) checked against four run summaries:
//! Simulation 2 (PPASMC and SMC) and Simulation 1 (deformable and undeformable effectors).
//!
//! The paper's numbers come from [`super::table5`]'s columns ([`PPASMC`], [`SMC`]).
//!
//! Every criterion is written so that a NaN input makes the claim fail: comparisons are
//! stated positively (`x <= bound`, never `!(x > bound)`), and NaN compares false.

use super::table5::{NUTATION_BOUND_DEG_S, PPASMC, SMC};
use crate::report::Table;
use crate::sim::metrics::Summary;
use serde::Serialize;
use std::fmt::Write as _;

/// One of the paper's claims, checked against our runs.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Claim {
    /// Identifier from `ANALYSIS.md` §6, e.g. `B2`.
    pub id: &'static str,
    /// The claim in words.
    pub claim: &'static str,
    /// The paper's values.
    pub paper: String,
    /// Our values that decided the claim.
    pub ours: String,
    /// The pass criterion applied.
    pub criterion: &'static str,
    /// Whether our runs satisfy the criterion.
    pub holds: bool,
}

/// The PPASMC omega_y slope the friction coefficient is calibrated to [deg/s^2].
pub const PAPER_SLOPE_PPASMC: f64 = PPASMC.angular_acceleration_y;

/// Formats `x` with about four significant digits (NaN and infinities spelled out).
fn num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

fn nums(v: &[f64]) -> String {
    format!("[{}]", v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", "))
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The paper's PPASMC and SMC values of one row and their ratio: `a vs b UNIT, ratio r`.
fn paper_pair(a: f64, b: f64, unit: &str) -> String {
    format!("{a} vs {b} {unit}, ratio {:.2}", a / b)
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Checks B1-B11 (with B4b, steadier contact force) on Simulation 2 (`ppasmc`, `smc`) and
/// C1-C3 on Simulation 1 (`deformable`, `undeformable`); C2 uses the whole-run torque peak and
/// in-contact mean. Returns the claims in that order.
pub fn paper_claims(ppasmc: &Summary, smc: &Summary, deformable: &Summary, undeformable: &Summary) -> Vec<Claim> {
    let (p, s, d, u) = (ppasmc, smc, deformable, undeformable);
    let mut out = Vec::new();

    // B1: calibration target
    {
        let x = p.angular_acceleration_y;
        let dev = (x - PAPER_SLOPE_PPASMC) / PAPER_SLOPE_PPASMC.abs();
        out.push(Claim {
            id: "B1",
            claim: "PPASMC angular deceleration of the target (calibration target: mu is fitted to it)",
            paper: format!("{PAPER_SLOPE_PPASMC} deg/s^2"),
            ours: format!("{} deg/s^2 ({:+.1} % of the paper's magnitude)", num(x), 100.0 * dev),
            criterion: "PPASMC omega_y slope within +-10 % of -0.0177 deg/s^2",
            holds: (x - PAPER_SLOPE_PPASMC).abs() <= 0.1 * PAPER_SLOPE_PPASMC.abs(),
        });
    }
    // B2: slope ratio
    {
        let (a, b) = (p.angular_acceleration_y, s.angular_acceleration_y);
        let r = a / b;
        out.push(Claim {
            id: "B2",
            claim: "PPASMC decelerates the target faster than SMC",
            paper: paper_pair(PPASMC.angular_acceleration_y, SMC.angular_acceleration_y, "deg/s^2"),
            ours: format!("{} vs {} deg/s^2, ratio {}", num(a), num(b), num(r)),
            criterion: "omega_y slope ratio PPASMC/SMC in [1.3, 2.5], PPASMC slope < 0",
            holds: a < 0.0 && (1.3..=2.5).contains(&r),
        });
    }
    // B3: displacement range
    {
        let (a, b) = (p.displacement_range, s.displacement_range);
        let r = a / b;
        out.push(Claim {
            id: "B3",
            claim: "PPASMC moves the target less",
            paper: paper_pair(PPASMC.displacement_range, SMC.displacement_range, "m"),
            ours: format!("{} vs {} m, ratio {}", num(a), num(b), num(r)),
            criterion: "displacement range (world) ratio PPASMC/SMC <= 0.6 and PPASMC <= 0.03 m",
            holds: r <= 0.6 && a <= 0.03,
        });
    }
    // B4: in-contact normal force of effector 1
    {
        let (a, b) = (norm(&p.normal_force_in_contact[0]), norm(&s.normal_force_in_contact[0]));
        let r = a / b;
        out.push(Claim {
            id: "B4",
            claim: "PPASMC presses effector 1 harder on the target while in contact",
            paper: {
                let (fp, fs) = (PPASMC.normal_force_in_contact[0], SMC.normal_force_in_contact[0]);
                let (np, ns) = (norm(&fp), norm(&fs));
                format!("|F_n| {np:.3} vs {ns:.3} N (y: {:.3} vs {:.3}), ratio {:.2}", fp[1], fs[1], np / ns)
            },
            ours: format!("|F_n| {} vs {} N, ratio {}", num(a), num(b), num(r)),
            criterion: "PPASMC |mean in-contact F_n of effector 1| in [0.25, 0.45] N and ratio PPASMC/SMC >= 1.3",
            holds: (0.25..=0.45).contains(&a) && r >= 1.3,
        });
    }
    // B4b: steadier contact force
    {
        let (a, b) = (mean(&p.normal_force_cv), mean(&s.normal_force_cv));
        out.push(Claim {
            id: "B4b",
            claim: "PPASMC keeps a steadier contact force",
            paper: "steadier contact force (Figs. 19-20), qualitative".into(),
            ours: format!("coefficient of variation {} vs {}", num(a), num(b)),
            criterion: "mean over both effectors of the in-contact F_n coefficient of variation: PPASMC < SMC",
            holds: a < b,
        });
    }
    // B5: arm joint errors, joints 1-4
    {
        let (a, b) = (mean(&p.joint_error_mean_deg[..4]), mean(&s.joint_error_mean_deg[..4]));
        let r = b / a;
        let per_joint_ok = (0..4).all(|k| p.joint_error_mean_deg[k] <= 1.1 * s.joint_error_mean_deg[k]);
        out.push(Claim {
            id: "B5",
            claim: "PPASMC tracks the arm joints better",
            paper: {
                let (ep, es) = (&PPASMC.joint_error_mean_deg, &SMC.joint_error_mean_deg);
                let (mp, ms) = (mean(&ep[..4]), mean(&es[..4]));
                format!(
                    "{:.1}x smaller over all 7 joints; joints 1-4: {mp:.4} vs {ms:.3} deg, ratio {:.1}",
                    mean(es) / mean(ep),
                    ms / mp
                )
            },
            ours: format!(
                "joints 1-4 mean {} vs {} deg, ratio SMC/PPASMC {}; PPASMC {} vs SMC {} deg",
                num(a),
                num(b),
                num(r),
                nums(&p.joint_error_mean_deg[..4]),
                nums(&s.joint_error_mean_deg[..4])
            ),
            criterion: "ratio of means over joints 1-4 SMC/PPASMC >= 1.5 and every joint 1-4 PPASMC <= 1.1 x SMC",
            holds: r >= 1.5 && per_joint_ok,
        });
    }
    // B6: sphere joints 5-7
    {
        let ratios: Vec<f64> = (4..7).map(|k| s.joint_error_mean_deg[k] / p.joint_error_mean_deg[k]).collect();
        let m = mean(&ratios);
        out.push(Claim {
            id: "B6",
            claim: "PPASMC tracks the effector's sphere joints better",
            paper: {
                let r = |k: usize| SMC.joint_error_mean_deg[k] / PPASMC.joint_error_mean_deg[k];
                format!("~2x smaller (Fig. 17); Table 5 ratios {:.1}, {:.2}, {:.2}", r(4), r(5), r(6))
            },
            ours: format!("ratios SMC/PPASMC {}, mean {}", nums(&ratios), num(m)),
            criterion: "per-joint ratio SMC/PPASMC >= 1.15 for each of joints 5-7 and mean of the three ratios >= 1.3",
            holds: ratios.iter().all(|&x| x >= 1.15) && m >= 1.3,
        });
    }
    // B7: x_c peak error
    {
        let (a, b) = (mean(&p.xc_error_peak), mean(&s.xc_error_peak));
        let r = b / a;
        out.push(Claim {
            id: "B7",
            claim: "PPASMC tracks the effector opening x_c better",
            paper: "peak x_c error > 2x smaller (Fig. 18)".into(),
            ours: format!("peak |e_xc| {} vs {} m, ratio SMC/PPASMC {}", num(a), num(b), num(r)),
            criterion: "peak |e_xc| over the window, mean of both effectors: ratio SMC/PPASMC >= 1.5",
            holds: r >= 1.5,
        });
    }
    // B8: control effort
    {
        let peaks_ok = (0..4).all(|k| p.peak_command[k] <= 1.25 * s.peak_command[k]);
        let (a, b) = (p.command_variation.iter().sum::<f64>(), s.command_variation.iter().sum::<f64>());
        out.push(Claim {
            id: "B8",
            claim: "PPASMC does not multiply the control effort and is smoother",
            paper: "effort not multiplied, PPASMC smoother (Figs. 17b, 22), qualitative".into(),
            ours: format!(
                "peak |Q| joints 1-4 {} vs {} N m; total variation {} vs {} N m",
                nums(&p.peak_command[..4]),
                nums(&s.peak_command[..4]),
                num(a),
                num(b)
            ),
            criterion: "peak |Q| PPASMC <= 1.25 x SMC on each of joints 1-4 and sum over joints 1-4 of sum |dQ| lower for PPASMC",
            holds: peaks_ok && a < b,
        });
    }
    // B9: tip-distance range
    {
        let (a, b) = (p.tip_distance_range, s.tip_distance_range);
        let r = a / b;
        out.push(Claim {
            id: "B9",
            claim: "PPASMC keeps the tips closer to the face centres",
            paper: paper_pair(PPASMC.tip_distance_range, SMC.tip_distance_range, "m"),
            ours: format!("{} vs {} m, ratio {}", num(a), num(b), num(r)),
            criterion: "tip-to-face-centre distance range ratio PPASMC/SMC <= 0.95",
            holds: r <= 0.95,
        });
    }
    // B10: nutation weakened
    {
        let ok = |m: &Summary| m.final_nutation < NUTATION_BOUND_DEG_S && m.omega_y_final < m.omega_y_initial;
        out.push(Claim {
            id: "B10",
            claim: "The nutation is weakened in both runs",
            paper: "nutation weakened in both runs (Fig. 21)".into(),
            ours: format!(
                "final nutation {} vs {} deg/s; omega_y {} -> {} vs {} -> {} deg/s",
                num(p.final_nutation),
                num(s.final_nutation),
                num(p.omega_y_initial),
                num(p.omega_y_final),
                num(s.omega_y_initial),
                num(s.omega_y_final)
            ),
            criterion: "final sqrt(omega_x^2 + omega_z^2) < 1.414 deg/s and final omega_y < initial omega_y, both runs",
            holds: ok(p) && ok(s),
        });
    }
    // B11: prescribed performance
    {
        out.push(Claim {
            id: "B11",
            claim: "The prescribed performance is never violated",
            paper: "never violated (Theorem 1)".into(),
            ours: format!(
                "PPASMC clamp events {}, {}; final |omega| {} deg/s",
                num(p.clamp_events[0]),
                num(p.clamp_events[1]),
                num(p.final_omega)
            ),
            criterion: "PPASMC: 0 funnel clamp events on both arms and a finite final |omega|",
            holds: p.clamp_events.iter().all(|&c| c == 0.0) && p.final_omega.is_finite(),
        });
    }
    // C1: short-term contact, quickly changing strength
    {
        let (dd, ud) = (mean(&d.contact_duty), mean(&u.contact_duty));
        let (dc, uc) = (mean(&d.normal_force_cv), mean(&u.normal_force_cv));
        out.push(Claim {
            id: "C1",
            claim: "Contact with the undeformable effector is short-term and its strength changes quickly",
            paper: "qualitative (Fig. 15)".into(),
            ours: format!(
                "contact duty {} vs {}; coefficient of variation {} vs {} (undeformable vs deformable)",
                num(ud),
                num(dd),
                num(uc),
                num(dc)
            ),
            criterion:
                "undeformable: lower mean contact duty and higher mean F_n coefficient of variation than deformable",
            holds: ud < dd && uc > dc,
        });
    }
    // C2: higher but unsustained torque
    {
        let (dp, up) = (d.torque_y_peak, u.torque_y_peak);
        let (dm, um) = (d.torque_y_mean_abs, u.torque_y_mean_abs);
        out.push(Claim {
            id: "C2",
            claim: "Undeformable torques peak higher but are not maintained",
            paper: "qualitative (Fig. 16a)".into(),
            ours: format!(
                "peak |T_y| {} vs {} N m; in-contact mean |T_y| {} vs {} N m (undeformable vs deformable)",
                num(up),
                num(dp),
                num(um),
                num(dm)
            ),
            criterion: "undeformable: higher peak |T_y| after first contact and lower in-contact mean |T_y|, whole run (not the first three cycles)",
            holds: up > dp && um < dm,
        });
    }
    // C3: more force
    {
        let (df, uf) = (d.force_in_contact_norm_mean, u.force_in_contact_norm_mean);
        out.push(Claim {
            id: "C3",
            claim: "The undeformable effector generates more force on the target",
            paper: "qualitative (Fig. 16b)".into(),
            ours: format!("in-contact mean |F| {} vs {} N (undeformable vs deformable)", num(uf), num(df)),
            criterion: "undeformable in-contact mean |F_net on target| > deformable",
            holds: uf > df,
        });
    }
    out
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The claims as a Markdown table: id | claim | paper | ours | criterion | holds (yes/**no**).
pub fn claims_markdown(claims: &[Claim]) -> String {
    let mut md = String::new();
    md.push_str("| id | claim | paper | ours | criterion | holds |\n");
    md.push_str("|---|---|---|---|---|---|\n");
    for c in claims {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            md_cell(c.id),
            md_cell(c.claim),
            md_cell(&c.paper),
            md_cell(&c.ours),
            md_cell(c.criterion),
            if c.holds { "yes" } else { "**no**" }
        );
    }
    md
}

fn csv_field(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// The claims as CSV with header `id,claim,paper,ours,criterion,holds`; every field quoted.
pub fn claims_csv(claims: &[Claim]) -> String {
    let mut csv = String::from("id,claim,paper,ours,criterion,holds\n");
    for c in claims {
        let fields = [c.id, c.claim, c.paper.as_str(), c.ours.as_str(), c.criterion, yes(c.holds)];
        let _ = writeln!(csv, "{}", fields.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
    }
    csv
}

/// The claims as a report table (`crate::report::Table`): id, claim, paper, ours, criterion,
/// holds (yes/no).
pub fn claims_table(claims: &[Claim]) -> Table {
    let held = claims.iter().filter(|c| c.holds).count();
    Table {
        title: format!("The paper's claims ({held} of {} hold)", claims.len()),
        header: ["id", "claim", "paper", "ours", "criterion", "holds"].map(String::from).to_vec(),
        rows: claims
            .iter()
            .map(|c| {
                vec![
                    c.id.to_string(),
                    c.claim.to_string(),
                    c.paper.clone(),
                    c.ours.clone(),
                    c.criterion.to_string(),
                    if c.holds { "yes" } else { "no" }.to_string(),
                ]
            })
            .collect(),
        note: "Why a claim does not hold: docs/reproduction.md.".into(),
    }
}
