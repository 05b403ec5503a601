//! The command line under hostile and careless input (issue 10): every rejection exits 2 with
//! one located message, no input panics (exit 101) or aborts (a signal), and no computed
//! output is printed as NaN. Each test works in its own temporary directory.

#[path = "../../detumble/tests/common/mutate.rs"]
mod mutate;

use std::path::Path;
use std::process::{Command, Output};

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_detumble")).args(args).current_dir(dir).output().expect("run detumble")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Exit 2, and stderr is one `error: ...` message holding every one of `parts`.
fn refused(o: &Output, parts: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{}", text(o));
    assert!(err.starts_with("error: "), "{err}");
    for p in parts {
        assert!(err.contains(p), "{err:?} lacks {p:?}");
    }
    assert!(!err.contains("NaN") && !err.contains("panicked"), "{err}");
    err
}

fn dual_arm() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/dual_arm.urdf")).unwrap()
}

#[test]
fn non_finite_results_are_errors_not_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("m.urdf"), dual_arm()).unwrap();
    // dynamics with v = 1e308 wrote a `null` bias and exited 0
    let mut q = vec![0.0; 29];
    q[3] = 1.0;
    let mut v = vec![0.0; 28];
    v[6] = 1e308;
    std::fs::write(d.join("s.json"), serde_json::json!({"states": [{"q": q, "v": v}]}).to_string()).unwrap();
    refused(&run(d, &["dynamics", "m.urdf", "s.json"]), &["states[0]", "not finite"]);
    // a duplicate key
    std::fs::write(d.join("dup.json"), r#"{"states": [{"q": [0], "q": [1], "v": []}]}"#).unwrap();
    refused(&run(d, &["dynamics", "m.urdf", "dup.json"]), &["dup.json", "duplicate key `q`"]);
    // envelope with huge position / velocity printed NaN
    for (k, v) in [("position", "[1e308, 0, 0]"), ("velocity", "[0, 1e308, 0]")] {
        std::fs::write(d.join("t.toml"), format!("{k} = {v}\n")).unwrap();
        refused(&run(d, &["envelope", "t.toml", "--out", "env"]), &["t.toml:1:", &format!("target.{k}[")]);
    }
    std::fs::write(d.join("t.toml"), "omega_deg = [0, 0, 0]\n").unwrap();
    refused(&run(d, &["envelope", "t.toml", "--out", "env"]), &["target.omega_deg", "does not rotate"]);
    refused(&run(d, &["envelope", "--dt", "1e-7", "--out", "env"]), &["--dt"]);
    // effector with r0 = 1e308 printed NaN; robot with huge masses printed `mass = inf kg`
    std::fs::write(d.join("r.toml"), "[robot.hand]\nr0 = 1e308\n").unwrap();
    refused(&run(d, &["effector", "--robot", "r.toml"]), &["r.toml:2: robot.hand.r0:"]);
    std::fs::write(d.join("r.toml"), "[robot.base]\nmass = 1e308\n").unwrap();
    refused(&run(d, &["robot", "r.toml"]), &["r.toml:2: robot.base.mass:"]);
    let urdf = dual_arm();
    let at = urdf.find("<mass value=\"").unwrap() + "<mass value=\"".len();
    let end = at + urdf[at..].find('"').unwrap();
    let big = format!("{}1e308{}", &urdf[..at], &urdf[end..]);
    std::fs::write(d.join("big.urdf"), big).unwrap();
    refused(&run(d, &["model", "big.urdf"]), &["out of range"]);
}

#[test]
fn messages_are_located_once_and_negative_numbers_are_values() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // --set errors named the built-in scenario twice and a line of an internal document
    let e = refused(&run(d, &["run", "sim2_smc", "--set", "duration=-1"]), &["--set duration=-1: duration:"]);
    assert!(!e.contains("built-in scenario") && !e.contains("line"), "{e}");
    // a TOML syntax error named the file twice
    std::fs::write(d.join("bad.toml"), "duration = 10\n[target\n").unwrap();
    let e = refused(&run(d, &["run", "bad.toml"]), &["bad.toml:2:"]);
    assert_eq!(e.matches("bad.toml").count(), 1, "{e}");
    // value errors name the file and line
    std::fs::write(d.join("v.toml"), "name = \"v\"\n\n[impedance]\nstiffness = -3\n").unwrap();
    refused(&run(d, &["run", "v.toml"]), &["v.toml:4: impedance.stiffness:"]);
    // negative numbers are values, not flags
    refused(&run(d, &["effector", "--xc", "-1"]), &["--xc -1.0"]);
    let o = run(d, &["adjust", "--retreat", "-0.05"]);
    assert!(o.status.code() == Some(0) || o.status.code() == Some(2), "{}", text(&o));
    assert!(!text(&o).contains("unexpected argument"), "{}", text(&o));
    // names "." and ".." gave raw OS errors
    for n in [".", ".."] {
        let set = format!("name=\"{n}\"");
        let e = refused(&run(d, &["run", "sim2_smc", "--set", &set]), &["name:"]);
        assert!(!e.contains("os error"), "{e}");
    }
}

#[test]
fn forces_at_mimic_followers_act_through_the_coupling() {
    // tau_r = G^T tau (docs/conventions.md): a force at a follower with multiplier m acts on
    // the driver as m times that force; it used to be dropped
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let inertial = r#"<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.2" izz="0.3"/></inertial>"#;
    let urdf = format!(
        "<robot name=\"m\"><link name=\"a\">{inertial}</link><link name=\"b\">{inertial}</link><link name=\"c\">{inertial}</link>\
         <joint name=\"drv\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0.5 0 0\"/><axis xyz=\"0 0 1\"/></joint>\
         <joint name=\"fol\" type=\"revolute\"><parent link=\"b\"/><child link=\"c\"/><origin xyz=\"0.5 0 0\"/><axis xyz=\"0 1 0\"/>\
         <mimic joint=\"drv\" multiplier=\"-2.0\" offset=\"0.1\"/></joint></robot>"
    );
    std::fs::write(d.join("m.urdf"), urdf).unwrap();
    let q = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.3, -0.5];
    let v = [0.0; 8];
    let reduced = |tau: [f64; 8]| -> Vec<f64> {
        let s = serde_json::json!({"states": [{"q": q, "v": v, "tau": tau}]}).to_string();
        std::fs::write(d.join("s.json"), s).unwrap();
        let o = run(d, &["dynamics", "m.urdf", "s.json"]);
        assert!(o.status.success(), "{}", text(&o));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        j["states"][0]["reduced"]["ddq"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let mut at_follower = [0.0; 8];
    at_follower[7] = 1.5;
    let mut at_driver = [0.0; 8];
    at_driver[6] = -2.0 * 1.5;
    let (a, b) = (reduced(at_follower), reduced(at_driver));
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs())), "{a:?} vs {b:?}");
    assert!(a.iter().any(|x| x.abs() > 1e-6), "the follower's force moves something: {a:?}");
}

/// Every exit of the binary on a mutated input is 0 or 2 (never 101 or a signal), and a
/// rejection names the file. 300 scenario files (through `scenarios --show`, which parses and
/// validates without running) and 200 URDF files (through `model`), seeded for reproducibility.
#[test]
fn mutated_files_exit_0_or_2_with_a_located_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut rng = detumble::model::random::Rng::new(20261216);
    let scenarios: Vec<&str> = detumble::sim::builtin::BUILTIN.iter().map(|b| b.toml).collect();
    let pick = |rng: &mut detumble::model::random::Rng| (rng.below(1 << 30), rng.below(1 << 30), rng.below(256) as u8);
    for case in 0..300 {
        let (a, b, op) = pick(&mut rng);
        let t = mutate::mutate(scenarios[case % scenarios.len()], op, a, b);
        std::fs::write(d.join("case.toml"), &t).unwrap();
        let o = run(d, &["scenarios", "--show", "case.toml"]);
        match o.status.code() {
            Some(0) => {}
            Some(2) => {
                let err = String::from_utf8_lossy(&o.stderr);
                assert!(err.starts_with("error: case.toml"), "case {case}: unlocated: {err}\n{t}");
            }
            other => panic!("case {case}: exit {other:?}: {}\n{t}", text(&o)),
        }
    }
    let urdf = dual_arm();
    for case in 0..200 {
        let (a, b, op) = pick(&mut rng);
        std::fs::write(d.join("case.urdf"), mutate::mutate(&urdf, op, a, b)).unwrap();
        let o = run(d, &["model", "case.urdf"]);
        match o.status.code() {
            Some(0) => {}
            Some(2) => {
                let err = String::from_utf8_lossy(&o.stderr);
                assert!(err.starts_with("error: loading case.urdf"), "case {case}: {err}");
            }
            other => panic!("case {case}: exit {other:?}: {}", text(&o)),
        }
    }
}
