//! `detumble run` and `detumble scenarios` end to end: files written, exit codes, errors that
//! name the file, line and field, and partial output kept on divergence.

use std::path::PathBuf;
use std::process::Command;

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_detumble"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("detumble-run-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn scenarios_lists_the_builtins() {
    let out = exe().arg("scenarios").output().unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for name in ["sim2_ppasmc", "sim2_smc", "sim1_deformable", "sim1_undeformable"] {
        assert!(s.contains(name), "{s}");
    }
    let out = exe().args(["scenarios", "--show", "sim2_smc"]).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("kind = \"smc\""));
}

#[test]
fn a_short_run_writes_its_files() {
    let dir = tmp("short");
    let out = exe()
        .args([
            "run",
            "sim1_deformable",
            "--set",
            "duration=4",
            "--set",
            "effector.schedule=[0.0, 2.0]",
            "--no-plots",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = dir.join("sim1_deformable");
    for f in ["timeseries.npz", "summary.json", "manifest.json"] {
        assert!(run.join(f).exists(), "{f} missing");
    }
    assert!(!run.join("timeseries.csv").exists(), "the CSV is written only when asked for");
    assert!(!dir.join("sim1_deformable.partial").exists());
    // the npz: every channel at 25 Hz (4 s: 100 samples), time first, all finite
    let npz = detumble::npz::read(&run.join("timeseries.npz")).unwrap();
    assert_eq!(npz[0].0, "t");
    assert_eq!(npz[1].0, "omega_x");
    assert!(npz.iter().all(|(_, v)| v.len() == 100 && v.iter().all(|x| x.is_finite())));
    // with --timeseries csv: the CSV, the same channels at every record_dt (4 s: 400 rows)
    let out = exe()
        .args(["run", "sim1_deformable", "--set", "duration=4", "--set", "effector.schedule=[0.0, 2.0]"])
        .args(["--no-plots", "--timeseries", "csv", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!run.join("timeseries.npz").exists(), "csv only");
    let csv = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t [s],omega_x [deg/s]"));
    let cols = header.split(',').count();
    assert_eq!(cols, npz.len());
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() >= 400);
    assert!(rows.iter().all(|r| r.split(',').count() == cols && r.split(',').all(|x| x.parse::<f64>().is_ok())));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "duration");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("manifest.json")).unwrap()).unwrap();
    assert!(manifest["scenario_toml"].as_str().unwrap().contains("duration = 4.0"));
}

#[test]
fn bad_scenario_files_exit_2_and_name_the_field() {
    let dir = tmp("bad");
    let cases = [
        ("unknown.toml", "name = \"x\"\nduraton = 5.0\n", "duraton"),
        ("type.toml", "name = \"x\"\n\nduration = \"long\"\n", "type.toml:3: duration:"),
        ("dt.toml", "dt = -1.0\n", "dt"),
        ("xc.toml", "[effector]\nxc_desired = 0.9\n", "effector.xc_desired"),
        ("nan.toml", "duration = nan\n", "duration"),
    ];
    for (file, text, needle) in cases {
        let p = dir.join(file);
        std::fs::write(&p, text).unwrap();
        let out = exe().arg("run").arg(&p).arg("--out").arg(&dir).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{file}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{file}: {err}");
        assert!(err.contains(file), "{file}: the message should name the file: {err}");
    }
    let out = exe().args(["run", "no_such_scenario"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_diverging_run_exits_2_and_keeps_its_files() {
    let dir = tmp("diverge");
    let out = exe()
        .args([
            "run",
            "sim1_deformable",
            "--set",
            "duration=10",
            "--set",
            "effector.schedule=[0.0, 2.0]",
            "--set",
            "contact.normal={law = \"linear\", stiffness = 1e12, damping = 0.0}",
            "--no-plots",
            "--timeseries",
            "both",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("at t ="), "{err}");
    let run = dir.join("sim1_deformable");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "diverged");
    let csv = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 100, "partial time series kept");
    // the npz is written at the end of a diverged run too: every 4th of the CSV's rows
    let npz = detumble::npz::read(&run.join("timeseries.npz")).unwrap();
    assert_eq!(npz[0].1.len(), rows.div_ceil(4), "{rows} CSV rows");
}

#[test]
fn paper_writes_the_tables_and_its_exit_code_follows_the_claims() {
    let dir = tmp("paper");
    let out = exe().args(["paper", "--set", "duration=30", "--no-plots", "--out"]).arg(&dir).output().unwrap();
    let code = out.status.code().unwrap();
    assert!(code == 0 || code == 1, "exit {code}: {}", String::from_utf8_lossy(&out.stderr));
    for f in ["table5.md", "table5.csv", "claims.csv"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    for run in ["sim2_ppasmc", "sim2_smc", "sim1_deformable", "sim1_undeformable"] {
        assert!(dir.join(run).join("summary.json").is_file(), "{run}");
    }
    // one row per claim, and exit code 1 exactly when one of them does not hold
    let claims = std::fs::read_to_string(dir.join("claims.csv")).unwrap();
    let rows: Vec<&str> = claims.lines().skip(1).collect();
    assert_eq!(rows.len(), 15, "{claims}");
    let failing = rows.iter().filter(|r| r.ends_with("\"no\"") || r.ends_with(",no")).count();
    let holding = rows.iter().filter(|r| r.ends_with("\"yes\"") || r.ends_with(",yes")).count();
    assert_eq!(failing + holding, 15, "{claims}");
    assert_eq!(code == 1, failing > 0, "exit {code} with {failing} failing claims");
    // the Markdown has the same verdicts
    let md = std::fs::read_to_string(dir.join("table5.md")).unwrap();
    assert!(md.contains(&format!("({} of 15 hold)", holding)), "{md}");
}

#[test]
fn compare_puts_runs_side_by_side() {
    let dir = tmp("compare");
    for (name, set) in [("a", "control.kind=\"smc\""), ("b", "control.kind=\"ppasmc\"")] {
        let out = exe()
            .args(["run", "sim1_deformable", "--set", "duration=3", "--no-plots", "--set"])
            .arg(format!("name=\"{name}\""))
            .args(["--set", set, "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(out.status.code().unwrap() <= 1, "{}", String::from_utf8_lossy(&out.stderr));
    }
    let out = exe()
        .arg("compare")
        .arg(dir.join("a"))
        .arg(dir.join("b").join("summary.json"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.starts_with("| metric | a (duration) | b (duration) |"), "{md}");
    // every metric row of the CSV has a value per run, and the values are the summaries' own
    let csv = std::fs::read_to_string(dir.join("compare.csv")).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("a").join("summary.json")).unwrap()).unwrap();
    let final_omega = summary["summary"]["final_omega"].as_f64().unwrap();
    let row = csv.lines().find(|l| l.starts_with("\"final_omega\",")).expect("final_omega row");
    let cells: Vec<&str> = row.split(',').collect();
    assert_eq!(cells.len(), 3, "{row}");
    assert_eq!(cells[1].parse::<f64>().unwrap(), final_omega);
    // one run is not a comparison; a missing file is an error naming it
    let out = exe().args(["compare"]).arg(dir.join("a")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = exe().args(["compare"]).arg(dir.join("a")).arg(dir.join("missing")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
}

#[test]
fn a_released_run_says_why() {
    // a normal-force threshold of 0.5 F_pr (0.2 N) held for 0.5 s: reached right after the
    // first contact (~2.7 s with the hands closing over [0, 5] s)
    let dir = tmp("released");
    let out = exe()
        .args([
            "run",
            "sim2_ppasmc",
            "--set",
            "duration=10",
            "--set",
            "effector.schedule=[0.0, 5.0]",
            "--set",
            "supervisor.normal_force_factor=0.5",
            "--no-plots",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("sim2_ppasmc: released after"), "{stdout}");
    assert!(stdout.contains("normal force on effector"), "{stdout}");
    let run = dir.join("sim2_ppasmc");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "released");
    let rel = &summary["release"];
    assert_eq!(rel["reason"]["kind"], "normal_force");
    assert!(rel["message"].as_str().unwrap().contains("above 0.5 F_pr for 0.5 s"), "{rel}");
    assert_eq!(rel["separated"], true);
    let (t, first, end) = (
        rel["t"].as_f64().unwrap(),
        summary["summary"]["first_contact"].as_f64().unwrap(),
        summary["simulated_time"].as_f64().unwrap(),
    );
    // fired at least the persistence time after first contact, and the run ended after it
    assert!(t >= first + 0.5 - 1e-9 && end > t && end < 10.0, "{t} {first} {end}");
}
