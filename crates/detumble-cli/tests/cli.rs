//! End-to-end tests of the `detumble` binary: `detumble dynamics URDF STATES` on valid input
//! (output shape, agreement with the library, `--out`, both file forms, coupled models) and
//! on bad input (exit code 2, nothing on stdout, and a stderr message that names the field,
//! file, joint or element at fault).
//!
//! Each test runs in its own directory under `std::env::temp_dir()`. Numeric checks compare
//! the JSON output with the library called directly on the same state: serde_json writes the
//! shortest representation that round-trips, so these are exact up to the algorithms'
//! determinism (tolerance 1e-12 relative); ABA against CRBA + LTDL uses the cross-check
//! tolerance of the library's own tests (1e-10 relative).

use detumble::dynamics::{crba, forward_kinematics, kinetic_energy, momentum, Data};
use detumble::model::random::{random_configuration, random_vector, Rng};
use detumble::model::urdf::{load_urdf, RootJoint};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dual_arm_urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/dual_arm.urdf")
}

/// A fresh, uniquely named working directory, removed when dropped.
struct Sandbox(PathBuf);

impl Sandbox {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("detumble-cli-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the test directory");
        Sandbox(dir)
    }
    fn write(&self, file: &str, text: &str) -> PathBuf {
        let p = self.0.join(file);
        std::fs::write(&p, text).expect("write test input");
        p
    }
    fn run(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_detumble")).args(args).current_dir(&self.0).output().expect("run detumble")
    }
}

impl Drop for Sandbox {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A valid state of the dual arm (nq = 29, nv = 28).
fn valid_state(seed: u64, with_tau: bool) -> Value {
    let model = load_urdf(&dual_arm_urdf(), RootJoint::Free).unwrap();
    let mut rng = Rng::new(seed);
    let q = random_configuration(&model, &mut rng);
    let v = random_vector(model.nv(), 0.5, &mut rng);
    let tau = random_vector(model.nv(), 2.0, &mut rng);
    if with_tau {
        json!({"q": q, "v": v, "tau": tau})
    } else {
        json!({"q": q, "v": v})
    }
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let d = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    d / b.iter().map(|x| x.abs()).fold(1.0, f64::max)
}

fn stdout_json(out: &Output) -> Value {
    assert!(out.status.success(), "exit {:?}, stderr: {}", out.status.code(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Checks one output state against the library on the same input.
fn check_state(out: &Value, input: &Value) {
    let model = load_urdf(&dual_arm_urdf(), RootJoint::Free).unwrap();
    let nv = model.nv();
    let (q, v) = (floats(&input["q"]), floats(&input["v"]));
    let m = out["mass_matrix"].as_array().expect("mass_matrix is an array");
    assert_eq!(m.len(), nv, "mass_matrix has nv rows");
    let rows: Vec<Vec<f64>> = m.iter().map(floats).collect();
    assert!(rows.iter().all(|r| r.len() == nv), "mass_matrix is {nv} x {nv}");
    let mut data = Data::new(&model);
    let m_lib = crba(&model, &mut data, &q).clone();
    for (i, r) in rows.iter().enumerate() {
        let lib: Vec<f64> = m_lib.row(i).iter().copied().collect();
        assert!(rel(r, &lib) < 1e-12, "mass_matrix row {i} differs from the library");
        for (j, x) in r.iter().enumerate() {
            assert_eq!(*x, rows[j][i], "mass_matrix is symmetric");
        }
        assert!(r[i] > 0.0);
    }
    for key in ["bias", "ddq_aba", "ddq_crba"] {
        assert_eq!(floats(&out[key]).len(), nv, "{key} has nv entries");
    }
    let e = rel(&floats(&out["ddq_aba"]), &floats(&out["ddq_crba"]));
    assert!(e < 1e-10, "ABA and CRBA accelerations agree ({e:e})");
    forward_kinematics(&model, &mut data, &q, Some(&v), None);
    let h = momentum(&model, &data);
    assert!(rel(&floats(&out["momentum"]["linear"]), h.lin.as_slice()) < 1e-12);
    assert!(rel(&floats(&out["momentum"]["angular_origin"]), h.ang.as_slice()) < 1e-12);
    assert_eq!(floats(&out["momentum"]["angular_com"]).len(), 3);
    assert_eq!(floats(&out["center_of_mass"]).len(), 3);
    let ke = out["kinetic_energy"].as_f64().unwrap();
    assert!((ke - kinetic_energy(&model, &data)).abs() <= 1e-12 * ke, "kinetic energy");
    assert!(out.get("reduced").is_none(), "no couplings: no reduced block");
}

#[test]
fn dynamics_on_valid_states() {
    let sb = Sandbox::new("valid");
    let states = json!({"states": [valid_state(1, true), valid_state(2, false)]});
    sb.write("states.json", &states.to_string());
    let urdf = dual_arm_urdf();
    let out = sb.run(&["dynamics", urdf.to_str().unwrap(), "states.json"]);
    let doc = stdout_json(&out);
    assert_eq!(doc["nq"], 29);
    assert_eq!(doc["nv"], 28);
    assert_eq!(doc["model"], "dual_arm_freeflyer");
    let outs = doc["states"].as_array().unwrap();
    assert_eq!(outs.len(), 2);
    check_state(&outs[0], &states["states"][0]);
    check_state(&outs[1], &states["states"][1]);
    // without tau the torques are zero, so the accelerations differ from the first state's
    assert_ne!(outs[0]["ddq_aba"], outs[1]["ddq_aba"]);

    // the bare-array form gives the same numbers
    sb.write("bare.json", &json!([states["states"][0]]).to_string());
    let bare = stdout_json(&sb.run(&["dynamics", urdf.to_str().unwrap(), "bare.json"]));
    assert_eq!(bare["states"][0], outs[0]);

    // --out writes the file and nothing to stdout
    let out = sb.run(&["dynamics", urdf.to_str().unwrap(), "states.json", "--out", "result.json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty());
    let file: Value = serde_json::from_str(&std::fs::read_to_string(sb.0.join("result.json")).unwrap()).unwrap();
    assert_eq!(file, doc);

    // an empty list is valid
    sb.write("empty.json", r#"{"states": []}"#);
    let empty = stdout_json(&sb.run(&["dynamics", urdf.to_str().unwrap(), "empty.json"]));
    assert_eq!(empty["states"].as_array().unwrap().len(), 0);
}

#[test]
fn dynamics_reports_the_reduced_model_of_a_coupled_urdf() {
    let sb = Sandbox::new("coupled");
    let mut text = std::fs::read_to_string(dual_arm_urdf()).unwrap();
    let mut decl = String::new();
    for side in ["L", "R"] {
        for f in 0..3 {
            decl += &format!(
                "  <detumble_coupling follower=\"{side}_f{f}\" driver=\"{side}_slide\" function=\"atan\" r0=\"0.2\"/>\n"
            );
        }
    }
    text = text.replace("</robot>", &format!("{decl}</robot>"));
    sb.write("coupled.urdf", &text);
    // a tree state consistent with the couplings: fingers at atan(0.2 / x) of their slider
    let model = detumble::model::urdf::parse_urdf(&text, RootJoint::Free).unwrap();
    let mut st = valid_state(3, true);
    let mut q = floats(&st["q"]);
    for side in ["L", "R"] {
        let x = 0.1;
        q[model.q_index(model.joint_index(&format!("{side}_slide")).unwrap())] = x;
        for f in 0..3 {
            q[model.q_index(model.joint_index(&format!("{side}_f{f}")).unwrap())] = (0.2f64 / x).atan();
        }
    }
    st["q"] = json!(q);
    sb.write("states.json", &json!({"states": [st]}).to_string());
    let doc = stdout_json(&sb.run(&["dynamics", "coupled.urdf", "states.json"]));
    let red = &doc["states"][0]["reduced"];
    assert_eq!(red["nv"], 22, "28 tree DOFs less 6 finger followers");
    assert_eq!(red["nq"], 23);
    let m = red["mass_matrix"].as_array().unwrap();
    assert_eq!(m.len(), 22);
    assert!(m.iter().all(|r| r.as_array().unwrap().len() == 22));
    assert_eq!(floats(&red["ddq"]).len(), 22);
    assert_eq!(floats(&red["bias"]).len(), 22);
}

/// Runs `detumble dynamics` expecting failure: exit code 2, empty stdout, and every substring
/// in stderr. Returns stderr.
fn fails(sb: &Sandbox, args: &[&str], substrings: &[&str]) -> String {
    let out = sb.run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: exit status {:?}, stderr {stderr}", out.status);
    assert!(out.stdout.is_empty(), "{args:?}: stdout not empty: {}", String::from_utf8_lossy(&out.stdout));
    for s in substrings {
        assert!(stderr.contains(s), "{args:?}: stderr {stderr:?} lacks {s:?}");
    }
    stderr
}

#[test]
fn bad_states_exit_2_naming_the_field() {
    let sb = Sandbox::new("bad-states");
    let urdf = dual_arm_urdf();
    let urdf = urdf.to_str().unwrap();
    let good = valid_state(4, true);
    let with = |f: &dyn Fn(&mut Value)| {
        let mut s = good.clone();
        f(&mut s);
        json!({"states": [good.clone(), s]}).to_string()
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "short q",
            with(&|s| {
                s["q"].as_array_mut().unwrap().pop();
            }),
            vec!["states[1].q", "expected 29", "found 28"],
        ),
        (
            "long v",
            with(&|s| s["v"].as_array_mut().unwrap().push(json!(0.0))),
            vec!["states[1].v", "expected 28", "found 29"],
        ),
        ("short tau", with(&|s| s["tau"] = json!([1.0, 2.0, 3.0])), vec!["states[1].tau", "expected 28", "found 3"]),
        ("null (NaN) in v", with(&|s| s["v"][3] = Value::Null), vec!["states[1].v[3]", "null"]),
        ("null in tau", with(&|s| s["tau"][27] = Value::Null), vec!["states[1].tau[27]", "null"]),
        ("string in q", with(&|s| s["q"][2] = json!("0.5")), vec!["states[1].q[2]", "number", "string"]),
        ("q not an array", with(&|s| s["q"] = json!(1.0)), vec!["states[1].q", "array"]),
        ("unknown field", with(&|s| s["qdot"] = json!([])), vec!["states[1].qdot", "unknown field"]),
        (
            "missing v",
            with(&|s| {
                s.as_object_mut().unwrap().remove("v");
            }),
            vec!["states[1].v", "missing"],
        ),
        ("non-unit quaternion", with(&|s| s["q"][3] = json!(3.0)), vec!["states[1].q[3..7]", "root_joint", "norm"]),
        ("state not an object", json!({"states": [good.clone(), [1, 2]]}).to_string(), vec!["states[1]", "object"]),
        (
            "unknown top-level field",
            json!({"states": [good.clone()], "gravity": [0, 0, -9.81]}).to_string(),
            vec!["gravity", "unknown top-level field"],
        ),
        ("states not an array", r#"{"states": {"q": []}}"#.into(), vec!["states", "array"]),
        ("literal NaN", r#"{"states": [{"q": [NaN], "v": []}]}"#.into(), vec!["states.json", "not valid JSON", "NaN"]),
        ("literal Infinity", r#"[{"q": [Infinity], "v": []}]"#.into(), vec!["not valid JSON", "line 1"]),
        ("truncated JSON", r#"{"states": [{"q": [1, 2"#.into(), vec!["states.json", "not valid JSON"]),
        ("empty file", String::new(), vec!["states.json", "not valid JSON"]),
    ];
    for (what, text, substrings) in cases {
        sb.write("states.json", &text);
        let stderr = fails(&sb, &["dynamics", urdf, "states.json"], &substrings);
        assert!(stderr.starts_with("error: "), "{what}: {stderr}");
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    }
}

#[test]
fn bad_files_exit_2_naming_the_file_or_element() {
    let sb = Sandbox::new("bad-files");
    let urdf = dual_arm_urdf();
    let urdf = urdf.to_str().unwrap();
    sb.write("states.json", &json!({"states": [valid_state(5, false)]}).to_string());
    fails(&sb, &["dynamics", urdf, "no_such_states.json"], &["no_such_states.json"]);
    fails(&sb, &["dynamics", "no_such_model.urdf", "states.json"], &["no_such_model.urdf"]);
    let text = std::fs::read_to_string(dual_arm_urdf()).unwrap();
    // unsupported joint type
    sb.write("planar.urdf", &text.replacen(r#"name="L_j2" type="revolute""#, r#"name="L_j2" type="planar""#, 1));
    fails(&sb, &["dynamics", "planar.urdf", "states.json"], &["planar.urdf", "joint 'L_j2'", "planar"]);
    // malformed XML
    sb.write("broken.urdf", &text[..text.len() / 2]);
    fails(&sb, &["dynamics", "broken.urdf", "states.json"], &["broken.urdf", "malformed XML"]);
    // non-physical inertia
    sb.write("negative.urdf", &text.replacen(r#"<mass value="12.5"/>"#, r#"<mass value="-12.5"/>"#, 1));
    fails(&sb, &["dynamics", "negative.urdf", "states.json"], &["body 'L_link2'", "negative mass"]);
    // a NaN in an origin
    sb.write("nan.urdf", &text.replacen(r#"<origin xyz="1 0.6 0""#, r#"<origin xyz="1 NaN 0""#, 1));
    fails(&sb, &["dynamics", "nan.urdf", "states.json"], &["joint 'L_j1'", "not finite"]);
    // a massless link at the end of a moving joint: singular mass matrix, named by its joint
    let massless = massless_link(&text, "L_finger0");
    sb.write("massless.urdf", &massless);
    fails(
        &sb,
        &["dynamics", "massless.urdf", "states.json"],
        &["states[0].q", "joint 'L_f0'", "not positive definite"],
    );
    // the states file is a URDF: not JSON
    fails(&sb, &["dynamics", urdf, urdf], &["not valid JSON"]);
}

/// `text` with link `name`'s `<inertial>` removed (a massless link).
fn massless_link(text: &str, name: &str) -> String {
    let open = format!("<link name=\"{name}\">");
    let start = text.find(&open).expect("link present");
    let end = start + text[start..].find("</link>").expect("link closed") + "</link>".len();
    format!("{}<link name=\"{name}\"/>{}", &text[..start], &text[end..])
}

#[test]
fn usage_errors_exit_2() {
    let sb = Sandbox::new("usage");
    let out = sb.run(&["dynamics"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Usage"));
    let out = sb.run(&["no-such-command"]);
    assert_eq!(out.status.code(), Some(2));
    let out = sb.run(&["dynamics", "a.urdf", "b.json", "--base", "wobbly"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("wobbly"));
}
