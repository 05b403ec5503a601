//! `detumble sweep` end to end: a killed sweep resumed gives the uninterrupted results.csv, as
//! does a Slurm-style run of single cases merged with --collect; a bad spec is exit code 2 with
//! the field named and nothing written. Every file is inside the test's own temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_detumble"))
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-sweep-{name}-{}", std::process::id()));
    if d.exists() {
        std::fs::remove_dir_all(&d).unwrap();
    }
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Eight cases of 3 s (about 0.05 s of work each), with a figure of each kind.
const SPEC: &str = r#"
name = "cli"
base = "sim2_smc"
set = ["duration=3.0", "effector.schedule=[0.0, 0.5]", "record_dt=0.05"]
seed = 9
draws = 2
window = [2.0, 3.0]
metrics = ["final_omega", "contact_duty", "first_contact"]

[[axis]]
path = "contact.friction.mu"
values = [0.05, 0.3]

[[axis]]
path = "impedance.force_ref"
values = [0.4, 0.8]

[[dispersion]]
path = "target.omega_deg"
kind = "unit_vector"
low = 5.0
high = 10.0

[[plot]]
metric = "final_omega"
x = "contact.friction.mu"
lines = "impedance.force_ref"

[[map]]
metric = "final_omega"
x = "contact.friction.mu"
y = "impedance.force_ref"
"#;

fn sweep(dir: &Path, args: &[&str]) -> std::process::Output {
    let spec = dir.join("spec.toml");
    if !spec.exists() {
        std::fs::write(&spec, SPEC).unwrap();
    }
    let mut c = exe();
    c.arg("sweep").arg(&spec).arg("--out").arg(dir.join("out")).args(args);
    c.output().unwrap()
}

fn results(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("out/cli/results.csv")).unwrap()
}

#[test]
fn killed_and_resumed_gives_the_same_results() {
    let full = tmp("full");
    let o = sweep(&full, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reference = results(&full);
    assert_eq!(reference.lines().count(), 9);
    for f in ["cases.csv", "timings.csv", "figures/plot1_final_omega.png", "figures/map1_final_omega.svg"] {
        assert!(full.join("out/cli").join(f).is_file(), "{f}");
    }

    // kill the sweep once some but not all cases are done
    let killed = tmp("killed");
    std::fs::write(killed.join("spec.toml"), SPEC).unwrap();
    let mut child = exe()
        .arg("sweep")
        .arg(killed.join("spec.toml"))
        .args(["--jobs", "1", "--no-plots", "--out"])
        .arg(killed.join("out"))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let res = killed.join("out/cli/results");
    let t0 = std::time::Instant::now();
    loop {
        let n = std::fs::read_dir(&res)
            .map(|d| d.filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().ends_with(".csv")).count())
            .unwrap_or(0);
        if n >= 2 || t0.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    let done = std::fs::read_dir(&res)
        .unwrap()
        .filter(|e| {
            e.as_ref().unwrap().file_name().to_string_lossy().starts_with("case_")
                && e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".csv")
        })
        .count();
    assert!(!status.success() || done == 8, "the sweep was killed ({status:?}) or had finished");
    // without --resume the folder is refused
    let o = sweep(&killed, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = sweep(&killed, &["--resume", "--jobs", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&killed), reference);
}

#[test]
fn slurm_tasks_merged_with_collect_give_the_same_results() {
    let full = tmp("ref");
    assert!(sweep(&full, &["--no-plots"]).status.success());
    let d = tmp("slurm");
    let o = sweep(&d, &["--slurm", "--jobs", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let script = std::fs::read_to_string(d.join("out/cli/sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-7%3"), "{script}");
    assert!(script.contains("--case \"$SLURM_ARRAY_TASK_ID\""), "{script}");
    // the array's tasks, out of order; --collect before the last one reports it missing
    for k in [5, 0, 7, 1, 2, 6, 3] {
        let o = sweep(&d, &["--case", &k.to_string()]);
        assert!(o.status.success(), "case {k}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let folder = d.join("out/cli");
    let o = exe().arg("sweep").arg("--collect").arg(&folder).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("1 cases have no result yet: 4"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(sweep(&d, &["--case", "4"]).status.success());
    let o = exe().arg("sweep").arg("--collect").arg(&folder).arg("--no-plots").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&d), results(&full));
    // a case out of range is an error
    let o = sweep(&d, &["--case", "8"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_bad_spec_is_exit_2_with_the_field_and_nothing_written() {
    for (bad, field) in [
        (SPEC.replace("path = \"impedance.force_ref\"", "path = \"impedance.force_rf\""), "sweep.axis[1]"),
        (SPEC.replace("values = [0.4, 0.8]", "values = []"), "sweep.axis[1].values"),
        (SPEC.replace("high = 10.0", "high = 1.0"), "sweep.dispersion[0].high"),
        (SPEC.replace("kind = \"unit_vector\"", "kind = \"gamma\""), "kind"),
    ] {
        let d = tmp("bad");
        std::fs::write(d.join("spec.toml"), &bad).unwrap();
        let o = sweep(&d, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(field), "{field}: {err}");
        assert!(err.contains("spec.toml"), "{err}");
        assert!(!d.join("out/cli").exists(), "nothing is written for a bad spec");
    }
    // a folder detumble did not make is refused and left alone
    let d = tmp("foreign");
    std::fs::create_dir_all(d.join("out/cli")).unwrap();
    std::fs::write(d.join("out/cli/sentinel"), "mine").unwrap();
    let o = sweep(&d, &["--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(d.join("out/cli/sentinel")).unwrap(), "mine");
}
