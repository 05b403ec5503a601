//! The paper-claims check (`paper::claims`) on synthetic summaries: a set built to meet every
//! criterion passes them all, changing one input fails exactly the intended claim, NaN never
//! passes, and the Markdown/CSV tables have one row per claim. Also checks the summary fields
//! the claims use (`torque_y_peak`, `torque_y_mean_abs`, `force_in_contact_norm_mean`,
//! `omega_y_initial`, `omega_y_final`) against a short run's recorded columns, and that the
//! paper's values (`paper::table5`) print in Table 5 and the claims as the paper prints them.

use detumble::paper::claims::{claims_csv, claims_markdown, paper_claims, Claim};
use detumble::paper::table5;
use detumble::sim::metrics::Summary;

/// A summary with every field set to `x`.
fn filled(x: f64) -> Summary {
    Summary {
        duration: x,
        first_contact: x,
        angular_acceleration_y: x,
        angular_deceleration: x,
        time_to_stop: x,
        displacement_range: x,
        displacement_range_axes: [x; 3],
        displacement_range_relative: x,
        normal_force_in_contact: [[x; 3]; 2],
        normal_force_mean: [x; 2],
        force_in_contact: [x; 3],
        torque_in_contact: [x; 3],
        torque_y_peak: x,
        torque_y_mean_abs: x,
        force_in_contact_norm_mean: x,
        joint_error_mean_deg: [x; 7],
        xc_error_mean: [x; 2],
        xc_error_peak: [x; 2],
        tip_distance_range: x,
        contact_duty: [x; 2],
        tip_duty: vec![x; 6],
        normal_force_cv: [x; 2],
        clamp_events: [x; 2],
        peak_command: [x; 8],
        command_variation: [x; 4],
        final_omega: x,
        final_omega_vec: [x; 3],
        final_nutation: x,
        omega_y_initial: x,
        omega_y_final: x,
        window: [400.0, 500.0],
        grasp_end: x,
    }
}

/// Four summaries (PPASMC, SMC, deformable, undeformable) that meet every criterion, with the
/// paper's Table 5 values where it gives them.
fn passing() -> [Summary; 4] {
    let mut p = filled(0.0);
    p.duration = 900.0;
    p.first_contact = 5.0;
    p.angular_acceleration_y = -0.0177;
    p.displacement_range = 0.0083;
    p.normal_force_in_contact = [[0.061, 0.350, 0.010], [-0.063, -0.351, 0.031]];
    p.normal_force_cv = [0.2, 0.25];
    p.joint_error_mean_deg = [0.026, 0.022, 0.014, 0.007, 0.003, 0.093, 0.093];
    p.xc_error_peak = [0.001, 0.0012];
    p.tip_distance_range = 0.062;
    p.contact_duty = [0.4, 0.4];
    p.peak_command = [1.0, 0.8, 0.5, 0.2, 0.1, 0.1, 0.1, 1.0];
    p.command_variation = [1.0, 1.0, 0.5, 0.2];
    p.final_omega = 3.0;
    p.final_omega_vec = [0.5, 2.9, 0.5];
    p.final_nutation = 0.7;
    p.omega_y_initial = 5.0;
    p.omega_y_final = 2.9;

    let mut s = p.clone();
    s.angular_acceleration_y = -0.0101;
    s.displacement_range = 0.0247;
    s.normal_force_in_contact = [[0.027, 0.177, 0.012], [-0.041, -0.177, 0.029]];
    s.normal_force_cv = [0.5, 0.6];
    s.joint_error_mean_deg = [0.183, 0.038, 0.090, 0.009, 0.006, 0.109, 0.109];
    s.xc_error_peak = [0.003, 0.0031];
    s.tip_distance_range = 0.075;
    s.peak_command = [1.1, 0.9, 0.6, 0.2, 0.1, 0.1, 0.1, 1.0];
    s.command_variation = [2.0, 1.5, 0.8, 0.3];
    s.final_nutation = 0.9;
    s.omega_y_final = 3.5;

    let mut d = filled(0.0);
    d.duration = 150.0;
    d.contact_duty = [0.8, 0.7];
    d.normal_force_cv = [0.2, 0.3];
    d.torque_y_peak = 0.1;
    d.torque_y_mean_abs = 0.05;
    d.force_in_contact_norm_mean = 0.1;
    d.omega_y_initial = 5.0;
    d.omega_y_final = 4.0;

    let mut u = d.clone();
    u.contact_duty = [0.3, 0.2];
    u.normal_force_cv = [0.8, 0.9];
    u.torque_y_peak = 0.3;
    u.torque_y_mean_abs = 0.02;
    u.force_in_contact_norm_mean = 0.2;
    [p, s, d, u]
}

fn check(sums: &[Summary; 4]) -> Vec<Claim> {
    paper_claims(&sums[0], &sums[1], &sums[2], &sums[3])
}

fn failing(claims: &[Claim]) -> Vec<&'static str> {
    claims.iter().filter(|c| !c.holds).map(|c| c.id).collect()
}

const IDS: [&str; 15] = ["B1", "B2", "B3", "B4", "B4b", "B5", "B6", "B7", "B8", "B9", "B10", "B11", "C1", "C2", "C3"];

#[test]
fn passing_set_meets_every_claim() {
    let claims = check(&passing());
    assert_eq!(claims.iter().map(|c| c.id).collect::<Vec<_>>(), IDS);
    assert!(failing(&claims).is_empty(), "{:#?}", claims.iter().filter(|c| !c.holds).collect::<Vec<_>>());
    for c in &claims {
        assert!(!c.paper.is_empty() && !c.ours.is_empty() && !c.criterion.is_empty() && !c.claim.is_empty(), "{c:?}");
    }
    // the calibration claim says so, and the numbers that decided B2 are shown
    assert!(claims[0].claim.contains("calibration target"));
    assert!(claims[1].ours.contains("-0.0177") && claims[1].ours.contains("-0.0101"), "{}", claims[1].ours);
    assert!(claims[1].ours.contains("ratio 1.75"), "{}", claims[1].ours);
}

type Edit = fn(&mut [Summary; 4]);

/// (what is changed, the change, the claims that must then fail)
const FLIPS: &[(&str, Edit, &[&str])] = &[
    ("PPASMC slope 20 % steeper", |x| x[0].angular_acceleration_y = -0.0177 * 1.2, &["B1"]),
    ("PPASMC slope 20 % shallower", |x| x[0].angular_acceleration_y = -0.0177 * 0.8, &["B1"]),
    ("PPASMC slope NaN", |x| x[0].angular_acceleration_y = f64::NAN, &["B1", "B2"]),
    ("SMC decelerates faster than PPASMC", |x| x[1].angular_acceleration_y = -0.02, &["B2"]),
    ("SMC decelerates far slower (ratio > 2.5)", |x| x[1].angular_acceleration_y = -0.005, &["B2"]),
    ("SMC accelerates", |x| x[1].angular_acceleration_y = 0.01, &["B2"]),
    ("SMC slope NaN", |x| x[1].angular_acceleration_y = f64::NAN, &["B2"]),
    (
        "both slopes positive, ratio 1.75",
        |x| {
            x[0].angular_acceleration_y = 0.0177;
            x[1].angular_acceleration_y = 0.0101;
        },
        &["B1", "B2"],
    ),
    ("SMC displacement small (ratio 0.69)", |x| x[1].displacement_range = 0.012, &["B3"]),
    (
        "PPASMC displacement 0.035 m",
        |x| {
            x[0].displacement_range = 0.035;
            x[1].displacement_range = 0.1;
        },
        &["B3"],
    ),
    ("PPASMC displacement NaN", |x| x[0].displacement_range = f64::NAN, &["B3"]),
    ("PPASMC normal force 0.5 N", |x| x[0].normal_force_in_contact[0] = [0.0, 0.5, 0.0], &["B4"]),
    (
        "PPASMC normal force 0.2 N",
        |x| {
            x[0].normal_force_in_contact[0] = [0.0, 0.2, 0.0];
            x[1].normal_force_in_contact[0] = [0.0, 0.1, 0.0];
        },
        &["B4"],
    ),
    ("SMC normal force 0.3 N (ratio 1.18)", |x| x[1].normal_force_in_contact[0] = [0.0, 0.3, 0.0], &["B4"]),
    ("PPASMC normal force NaN", |x| x[0].normal_force_in_contact[0][2] = f64::NAN, &["B4"]),
    ("PPASMC force less steady", |x| x[0].normal_force_cv = [0.6, 0.6], &["B4b"]),
    ("PPASMC force cv NaN", |x| x[0].normal_force_cv[1] = f64::NAN, &["B4b"]),
    ("PPASMC joint 2 error > 1.1 x SMC", |x| x[0].joint_error_mean_deg[1] = 0.045, &["B5"]),
    (
        "SMC joints 1-4 only 1.3x worse",
        |x| {
            for k in 0..4 {
                x[1].joint_error_mean_deg[k] = 1.3 * x[0].joint_error_mean_deg[k];
            }
        },
        &["B5"],
    ),
    ("PPASMC joint 3 error NaN", |x| x[0].joint_error_mean_deg[2] = f64::NAN, &["B5"]),
    ("PPASMC joint 5 ratio 1.09", |x| x[0].joint_error_mean_deg[4] = 0.0055, &["B6"]),
    (
        "sphere-joint ratios all 1.2 (mean < 1.3)",
        |x| {
            for k in 4..7 {
                x[1].joint_error_mean_deg[k] = 1.2 * x[0].joint_error_mean_deg[k];
            }
        },
        &["B6"],
    ),
    ("SMC joint 7 error NaN", |x| x[1].joint_error_mean_deg[6] = f64::NAN, &["B6"]),
    ("x_c peak ratio 1.4", |x| x[1].xc_error_peak = [0.0015, 0.00158], &["B7"]),
    ("PPASMC x_c peak NaN", |x| x[0].xc_error_peak[0] = f64::NAN, &["B7"]),
    ("PPASMC joint 3 peak command 1.3 x SMC", |x| x[0].peak_command[2] = 1.3 * 0.6, &["B8"]),
    ("PPASMC commands not smoother", |x| x[0].command_variation = x[1].command_variation, &["B8"]),
    ("PPASMC peak command NaN", |x| x[0].peak_command[3] = f64::NAN, &["B8"]),
    ("PPASMC joint 8 peak command large (not judged)", |x| x[0].peak_command[7] = 10.0, &[]),
    ("tip-distance ratio 0.99", |x| x[0].tip_distance_range = 0.074, &["B9"]),
    ("SMC tip distance NaN", |x| x[1].tip_distance_range = f64::NAN, &["B9"]),
    ("PPASMC nutation 1.5 deg/s", |x| x[0].final_nutation = 1.5, &["B10"]),
    ("SMC omega_y grows", |x| x[1].omega_y_final = 6.0, &["B10"]),
    ("PPASMC omega_y final NaN", |x| x[0].omega_y_final = f64::NAN, &["B10"]),
    ("PPASMC clamp event on arm 2", |x| x[0].clamp_events[1] = 1.0, &["B11"]),
    ("PPASMC final omega NaN", |x| x[0].final_omega = f64::NAN, &["B11"]),
    ("PPASMC clamp events NaN", |x| x[0].clamp_events[0] = f64::NAN, &["B11"]),
    ("SMC clamp events (not judged)", |x| x[1].clamp_events = [3.0, 4.0], &[]),
    ("undeformable duty higher", |x| x[3].contact_duty = [0.9, 0.9], &["C1"]),
    ("undeformable force steadier", |x| x[3].normal_force_cv = [0.1, 0.1], &["C1"]),
    ("deformable duty NaN", |x| x[2].contact_duty[0] = f64::NAN, &["C1"]),
    ("undeformable torque peak lower", |x| x[3].torque_y_peak = 0.05, &["C2"]),
    ("undeformable torque maintained", |x| x[3].torque_y_mean_abs = 0.06, &["C2"]),
    ("undeformable torque peak NaN", |x| x[3].torque_y_peak = f64::NAN, &["C2"]),
    ("undeformable force lower", |x| x[3].force_in_contact_norm_mean = 0.05, &["C3"]),
    ("deformable force NaN", |x| x[2].force_in_contact_norm_mean = f64::NAN, &["C3"]),
];

#[test]
fn each_change_fails_exactly_the_intended_claim() {
    for (what, edit, expect) in FLIPS {
        let mut sums = passing();
        edit(&mut sums);
        let claims = check(&sums);
        assert_eq!(failing(&claims), *expect, "{what}: {claims:#?}");
    }
}

#[test]
fn b1_band_is_ten_percent() {
    for (slope, holds) in
        [(-0.0177 * 1.09, true), (-0.0177 * 0.91, true), (-0.0177 * 1.11, false), (-0.0177 * 0.89, false)]
    {
        let mut sums = passing();
        sums[0].angular_acceleration_y = slope;
        sums[1].angular_acceleration_y = slope / 1.75;
        let claims = check(&sums);
        assert_eq!(claims[0].holds, holds, "slope {slope}: {:?}", claims[0]);
        assert!(claims[1].holds, "slope {slope}: {:?}", claims[1]);
    }
}

#[test]
fn nan_or_identical_summaries_pass_nothing() {
    let nan = filled(f64::NAN);
    let claims = paper_claims(&nan, &nan, &nan, &nan);
    assert_eq!(claims.len(), IDS.len());
    assert_eq!(failing(&claims), IDS, "{claims:#?}");
    for c in &claims {
        assert!(c.ours.contains("NaN"), "{c:?}");
    }
    // identical runs support no comparative claim either
    let [p, ..] = passing();
    let claims = paper_claims(&p, &p, &p, &p);
    let f = failing(&claims);
    for id in ["B2", "B3", "B4", "B4b", "B5", "B6", "B7", "B8", "B9", "C1", "C2", "C3"] {
        assert!(f.contains(&id), "{id} holds for identical runs: {claims:#?}");
    }
}

fn split_markdown_row(line: &str) -> Vec<String> {
    let inner = line.strip_prefix("| ").and_then(|l| l.strip_suffix(" |")).expect("row framed by pipes");
    let mut cells = vec![String::new()];
    let mut chars = inner.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cells.last_mut().unwrap().push('|');
                chars.next();
            }
            '|' => cells.push(String::new()),
            _ => cells.last_mut().unwrap().push(c),
        }
    }
    cells.iter().map(|c| c.trim().to_string()).collect()
}

#[test]
fn markdown_has_header_and_one_row_per_claim() {
    let mut sums = passing();
    sums[0].clamp_events[0] = 2.0;
    let claims = check(&sums);
    let md = claims_markdown(&claims);
    let lines: Vec<&str> = md.lines().collect();
    assert_eq!(lines[0], "| id | claim | paper | ours | criterion | holds |");
    assert_eq!(lines[1], "|---|---|---|---|---|---|");
    assert_eq!(lines.len(), 2 + claims.len(), "{md}");
    for (line, c) in lines[2..].iter().zip(&claims) {
        let cells = split_markdown_row(line);
        assert_eq!(cells.len(), 6, "{line}");
        assert_eq!(cells[0], c.id);
        assert_eq!(cells[1], c.claim);
        assert_eq!(cells[2], c.paper);
        assert_eq!(cells[3], c.ours);
        assert_eq!(cells[4], c.criterion);
        assert_eq!(cells[5], if c.holds { "yes" } else { "**no**" }, "{line}");
    }
    assert_eq!(md.matches("**no**").count(), 1, "{md}");
    assert!(lines.iter().any(|l| l.starts_with("| B11 |") && l.ends_with("| **no** |")), "{md}");
}

fn parse_csv_line(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        assert_eq!(chars.next(), Some('"'), "quoted field in {line}");
        let mut f = String::new();
        loop {
            match chars.next().expect("closing quote") {
                '"' if chars.peek() == Some(&'"') => {
                    f.push('"');
                    chars.next();
                }
                '"' => break,
                c => f.push(c),
            }
        }
        fields.push(f);
        match chars.next() {
            Some(',') => continue,
            None => break,
            Some(c) => panic!("unexpected {c:?} after a field in {line}"),
        }
    }
    fields
}

#[test]
fn csv_has_header_and_one_quoted_row_per_claim() {
    let mut sums = passing();
    sums[3].force_in_contact_norm_mean = 0.0;
    let claims = check(&sums);
    let csv = claims_csv(&claims);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "id,claim,paper,ours,criterion,holds");
    assert_eq!(lines.len(), 1 + claims.len(), "{csv}");
    for (line, c) in lines[1..].iter().zip(&claims) {
        let f = parse_csv_line(line);
        assert_eq!(f, [c.id, c.claim, &c.paper, &c.ours, c.criterion, if c.holds { "yes" } else { "no" }], "{line}");
    }
    assert!(lines.last().unwrap().starts_with("\"C3\"") && lines.last().unwrap().ends_with(",\"no\""), "{csv}");
}

#[test]
fn new_summary_fields_follow_the_recorded_columns() {
    use detumble::sim::builtin::BUILTIN;
    use detumble::sim::output::parse_scenario;
    use detumble::sim::record::Recorder;
    use detumble::sim::{metrics, Simulation};
    let b = BUILTIN.iter().find(|b| b.name == "sim1_undeformable").expect("built-in scenario");
    let sc = parse_scenario(b.toml, b.name, &["duration=12".into(), "effector.schedule=[0.0, 5.0]".into()]).unwrap();
    let mut sim = Simulation::new(sc).unwrap();
    let mut rec = Recorder::new(&sim);
    sim.run(&mut rec, |_| {}).unwrap();
    let s = metrics::summarize(&rec, [8.0, 12.0]).unwrap();
    let col = |n: &str| rec.column(n).unwrap();
    let (t, wy, ty) = (col("t"), col("omega_y"), col("torque_y"));
    let (fx, fy, fz) = (col("force_x"), col("force_y"), col("force_z"));
    let n = t.len();
    assert_eq!(s.omega_y_initial, wy[0]);
    assert_eq!(s.omega_y_final, wy[n - 1]);
    assert!(s.first_contact.is_finite(), "the short run reaches contact");
    let touching = |i: usize| (1..=6).any(|k| col(&format!("tip{k}_gap"))[i] < 0.0);
    let after: Vec<usize> = (0..n).filter(|&i| t[i] >= s.first_contact).collect();
    let any: Vec<usize> = after.iter().copied().filter(|&i| touching(i)).collect();
    assert!(!any.is_empty());
    let peak = after.iter().map(|&i| ty[i].abs()).fold(0.0, f64::max);
    let mean_abs = any.iter().map(|&i| ty[i].abs()).sum::<f64>() / any.len() as f64;
    let fnorm =
        any.iter().map(|&i| (fx[i].powi(2) + fy[i].powi(2) + fz[i].powi(2)).sqrt()).sum::<f64>() / any.len() as f64;
    assert_eq!(s.torque_y_peak, peak);
    assert!(
        (s.torque_y_mean_abs - mean_abs).abs() <= 1e-12 * mean_abs.max(1e-300),
        "{} vs {mean_abs}",
        s.torque_y_mean_abs
    );
    assert!((s.force_in_contact_norm_mean - fnorm).abs() <= 1e-12 * fnorm.max(1e-300));
    // mean of magnitudes bounds the magnitude of the mean; a peak bounds the mean
    let f = s.force_in_contact;
    assert!(s.force_in_contact_norm_mean >= (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() * (1.0 - 1e-12));
    assert!(s.torque_y_peak >= s.torque_y_mean_abs);
    assert!(s.torque_y_mean_abs >= s.torque_in_contact[1].abs() * (1.0 - 1e-12));
    assert!(s.torque_y_peak > 0.0 && s.force_in_contact_norm_mean > 0.0);
}

/// The paper's cells of Table 5 as the paper prints them (transcribed from the paper, not computed
/// from `table5::PPASMC` / `table5::SMC`), whatever our runs give.
#[test]
fn table5_prints_the_papers_values_as_the_paper_does() {
    for ours in [filled(0.0), filled(f64::NAN)] {
        let rows = table5::rows(&ours, &ours);
        let paper: Vec<[&str; 2]> = rows.iter().map(|r| [r.paper[0].as_str(), r.paper[1].as_str()]).collect();
        let expected = [
            ["-0.0177", "-0.0101"],
            ["0.0083", "0.0247"],
            ["-", "-"],
            ["[0.061, 0.350, 0.010]", "[0.027, 0.177, 0.012]"],
            ["[-0.063, -0.351, 0.031]", "[-0.041, -0.177, 0.029]"],
            ["[5e-4, 0, 6e-4]", "[7e-4, 0, 2e-3]"],
            ["[-0.038, -0.070, 0.052]", "[-0.030, -0.040, 0.025]"],
            ["[0.026 0.022 0.014 0.007 0.003 0.093 0.093]", "[0.183 0.038 0.090 0.009 0.006 0.109 0.109]"],
            ["0.062", "0.075"],
            ["-", "-"],
            ["0 (claimed)", "-"],
            ["-", "-"],
            ["-", "-"],
            ["< 1.414 (weakened)", "< 1.414 (weakened)"],
        ];
        assert_eq!(paper, expected);
        // Markdown: header, rule, one line per row; CSV: header and five quoted fields a row
        let md = table5::markdown(&rows);
        assert_eq!(md.lines().count(), 2 + rows.len(), "{md}");
        assert!(md
            .lines()
            .nth(2)
            .unwrap()
            .starts_with("| Angular acceleration of target, omega_y slope [deg/s^2] | -0.0177 |"));
        let csv = table5::csv(&rows);
        assert_eq!(csv.lines().count(), 1 + rows.len(), "{csv}");
        for line in csv.lines().skip(1) {
            assert_eq!(line.matches('"').count(), 10, "{line}");
        }
    }
}

/// The claims' "paper" column, computed from Table 5's values, reads as the paper's figures
/// (ratios at the paper's precision, transcribed from ANALYSIS.md §6).
#[test]
fn the_claims_quote_the_papers_values() {
    let claims = check(&passing());
    let paper = |id: &str| claims.iter().find(|c| c.id == id).map(|c| c.paper.clone()).unwrap();
    assert_eq!(paper("B1"), "-0.0177 deg/s^2");
    assert_eq!(paper("B2"), "-0.0177 vs -0.0101 deg/s^2, ratio 1.75");
    assert_eq!(paper("B3"), "0.0083 vs 0.0247 m, ratio 0.34");
    assert_eq!(paper("B4"), "|F_n| 0.355 vs 0.179 N (y: 0.350 vs 0.177), ratio 1.98");
    assert_eq!(paper("B5"), "2.1x smaller over all 7 joints; joints 1-4: 0.0173 vs 0.080 deg, ratio 4.6");
    assert_eq!(paper("B6"), "~2x smaller (Fig. 17); Table 5 ratios 2.0, 1.17, 1.17");
    assert_eq!(paper("B9"), "0.062 vs 0.075 m, ratio 0.83");
    // the criteria name the same values
    let criterion = |id: &str| claims.iter().find(|c| c.id == id).map(|c| c.criterion).unwrap();
    assert!(criterion("B1").contains(&format!("{} deg/s^2", table5::PPASMC.angular_acceleration_y)));
    assert!(criterion("B10").contains(&format!("< {} deg/s", table5::NUTATION_BOUND_DEG_S)));
}
