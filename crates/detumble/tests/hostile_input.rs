//! Regression tests for the defects of issue 10 found by mutating inputs: each failed (panic,
//! abort, silent acceptance or a poor message) before the fix. Messages are checked for the
//! source, line and field, each named once.

use detumble::model::urdf::{parse_urdf, RootJoint};
use detumble::paper::envelope::analyze;
use detumble::sim::builtin::find;
use detumble::sim::metrics::summarize;
use detumble::sim::parse::{parse_scenario, parse_table};
use detumble::sim::record::Recorder;
use detumble::sim::Simulation;
use detumble::target::TargetParams;
use detumble::Error;

fn builtin(name: &str) -> &'static str {
    find(name).expect("built-in scenario").toml
}

/// Parses `text` as file `f.toml` (with `set` overrides); it must fail with a message holding
/// every one of `parts`, and name the source only once.
fn rejects(text: &str, set: &[&str], parts: &[&str]) -> String {
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let e = parse_scenario(text, "f.toml", &set).expect_err("must be rejected");
    let msg = e.to_string();
    assert!(matches!(e, Error::Scenario { .. }), "{msg}: not a located error: {e:?}");
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
    for once in ["f.toml", "--set"] {
        assert!(msg.matches(once).count() <= 1, "{msg:?} repeats {once:?}");
    }
    assert!(msg.len() < 400, "an over-long message: {msg}");
    msg
}

#[test]
fn a_run_that_records_nothing_still_has_a_summary() {
    // defect 2: summarize indexed the last record of an empty recorder
    let sc = parse_scenario(builtin("sim2_smc"), "sim2_smc", &["duration=0.02".into()]).unwrap();
    let sim = Simulation::new(sc).unwrap();
    let rec = Recorder::new(&sim);
    assert!(rec.is_empty());
    let s = summarize(&rec, [400.0, 500.0]).unwrap();
    assert!(s.final_omega.is_nan() && s.omega_y_final.is_nan() && s.first_contact.is_nan());
}

#[test]
fn the_envelope_refuses_a_target_at_rest_and_unbounded_work() {
    // defect 3: a target at rest asked for 1.2e17 bytes, --dt 1e-7 for 34 GB
    let at_rest = TargetParams { omega_deg: [0.0; 3], ..Default::default() }.build().unwrap();
    let e = analyze(&at_rest, 0.01).expect_err("no envelope at rest").to_string();
    assert!(e.contains("target.omega_deg") && e.contains("does not rotate"), "{e}");
    let slow = TargetParams { omega_deg: [0.0, 1e-6, 0.0], ..Default::default() }.build().unwrap();
    let e = analyze(&slow, 0.01).expect_err("too many steps").to_string();
    assert!(e.contains("target.omega_deg") && e.contains("steps"), "{e}");
    let paper = TargetParams::default().build().unwrap();
    for dt in [1e-7, 0.0, -1.0, f64::NAN, 2.0] {
        let e = analyze(&paper, dt).expect_err("bad --dt").to_string();
        assert!(e.contains("--dt"), "{e}");
    }
    assert!(analyze(&paper, 0.01).is_ok());
}

#[test]
fn deeply_nested_documents_are_refused_without_recursion() {
    // defect 4: a URDF nested 30,000 deep overflowed the stack
    let deep =
        format!("<robot name=\"x\"><link name=\"a\">{}{}</link></robot>", "<v>".repeat(30_000), "</v>".repeat(30_000));
    let e = parse_urdf(&deep, RootJoint::Free).expect_err("too deep").to_string();
    assert!(e.contains("nested") && e.contains("64"), "{e}");
    // tags inside comments, CDATA and attribute values do not count
    let fine = format!(
        "<robot name=\"x\"><!-- {} --><link name=\"a\" note=\"{}\"><inertial><mass value=\"1\"/>\
         <inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/></inertial></link></robot>",
        "<v>".repeat(100),
        "&gt;".repeat(10)
    );
    parse_urdf(&fine, RootJoint::Free).expect("a shallow document with a long comment");
    // the same for TOML: nested arrays and inline tables
    let toml = format!("duration = {}1{}\n", "[".repeat(5000), "]".repeat(5000));
    rejects(&toml, &[], &["f.toml", "nested deeper"]);
    let toml = format!("x = {}1{}\n", "{a = ".repeat(5000), "}".repeat(5000));
    rejects(&toml, &[], &["f.toml", "nested deeper"]);
}

#[test]
fn unused_tables_and_every_number_are_checked() {
    // defect 5: NaN in a table the run does not use was accepted and written to the manifest
    let ppasmc = builtin("sim2_ppasmc");
    rejects(
        builtin("sim2_smc"),
        &["control.smc_arm.k=nan"],
        &["--set control.smc_arm.k=nan", "control.law.arm.k", "finite"],
    );
    // a scenario now holds the running law's gains only: another law's are refused, not ignored
    rejects(ppasmc, &["control.smc_arm.k=nan"], &["--set control.smc_arm.k=nan", "control.law.arm", "\"smc\""]);
    rejects(ppasmc, &["control.smc_claw.lambda=-1"], &["control.smc_claw", "control.law.claw"]);
    rejects(builtin("sim2_smc"), &["control.ppasmc_arm.gamma_f=0"], &["control.ppasmc_arm", "control.law.arm"]);
    rejects(builtin("sim2_smc"), &["control.law.claw.lambda=-1"], &["control.law.claw.lambda", "positive"]);
    let m = rejects(
        "[control.boundary_claw]\nkind = \"gaussian\"\np1 = inf\np2 = 0.2\np3 = 20.0\np4 = 0.1\n",
        &[],
        &["f.toml:3:", "p1", "finite"],
    );
    assert!(m.starts_with("f.toml:3: control.law.boundary_claw.p1:"), "{m}");
    // huge numbers are refused short (no 309-digit echo)
    let m = rejects("[target]\nposition = [1e308, 0, 0]\n", &[], &["f.toml:2:", "target.position[0]", "1e308"]);
    assert!(!m.contains("000000000000"), "{m}");
    rejects("[robot.base]\nmass = 1e308\n", &[], &["f.toml:2:", "robot.base.mass"]);
    rejects("[robot.hand]\nr0 = 1e308\n", &[], &["robot.hand.r0"]);
    rejects("dt = 1e-300\n", &[], &["f.toml:1: dt:"]);
    // sizes of what a run allocates
    rejects("duration = 1e9\n", &[], &["record_dt", "records"]);
}

#[test]
fn arrays_of_the_wrong_length_are_refused() {
    // defect 5: extra elements were silently dropped
    for (table, key, value) in [
        ("target", "size", "[1.0, 2.0, 3.0, 4.0]"),
        ("target", "velocity", "[0.0, 0.0, 0.0, 0.0]"),
        ("target", "omega_deg", "[1.0, 20.0, -1.0, 5.0]"),
        ("robot.arm", "shoulder", "[0.1, 2.0, 0.0, 9.0]"),
        ("robot.arm", "link_lengths", "[0.8, 2.5, 2.0, 1.0, 7.0]"),
        ("effector", "schedule", "[10.0, 30.0, 50.0]"),
    ] {
        let text = format!("# a comment\n[{table}]\n{key} = {value}\n");
        let m = rejects(&text, &[], &["f.toml:3:", &format!("{table}.{key}")]);
        assert!(m.contains("expected") || m.contains("length"), "{m}");
        let set = format!("{table}.{key}={value}");
        rejects(builtin("sim2_ppasmc"), &[&set], &["--set", &format!("{table}.{key}")]);
    }
    rejects("[target]\nsize = [1.0, 2.0]\n", &[], &["f.toml:2:", "target.size"]);
    // in [control.law], and written in the old flat spelling of [control]
    // (inside the tagged [control.law] serde buffers the table, so the error is located at the
    // table, not at the array)
    rejects(
        "[control.law]\nkind = \"ppasmc\"\narm = { beta_range = [0.2, 5.0, 9.0] }\n",
        &[],
        &["f.toml:1: control.law:", "length 3"],
    );
    rejects("# a comment\n[control.ppasmc_arm]\nbeta_range = [0.2, 5.0, 9.0]\n", &[], &["f.toml:3:", "beta_range"]);
    rejects(
        builtin("sim2_ppasmc"),
        &["control.ppasmc_arm.beta_range=[0.2, 5.0, 9.0]"],
        &["--set", "control.law.arm.beta_range"],
    );
}

#[test]
fn messages_name_source_line_and_field_once() {
    // defect 6
    let m = rejects("duration = 10\n\n[target]\nmass = -5\n", &[], &["f.toml:4: target.mass:", "positive"]);
    assert_eq!(m.matches("target.mass").count(), 1, "{m}");
    let m = rejects("duration = 10\n[target\n", &[], &["f.toml:2:"]);
    assert_eq!(m.matches("f.toml").count(), 1, "{m}");
    let m = rejects("durration = 10\n", &[], &["f.toml:1:", "durration"]);
    assert!(m.contains("unknown field"), "{m}");
    let m = rejects(builtin("sim2_ppasmc"), &["duration=-3"], &["--set duration=-3: duration:"]);
    assert!(!m.contains("line"), "no line of an internal document: {m}");
    rejects(builtin("sim2_ppasmc"), &["duration=\"abc\""], &["--set duration=\"abc\"", "duration"]);
    rejects(builtin("sim2_ppasmc"), &["no_such.field=1"], &["--set no_such.field=1"]);
    rejects(builtin("sim2_ppasmc"), &["justakey"], &["--set justakey", "KEY=VALUE"]);
    // a default value is reported as such
    let m = rejects("dt = 0.003\n", &[], &["f.toml: record_dt:", "(a default value)"]);
    assert!(!m.contains("f.toml:1"), "{m}");
    // name: "." and ".." are refused where the scenario is validated, naming the field
    for n in [".", "..", "a/b", "/abs", ""] {
        let m = rejects(&format!("name = \"{n}\"\n"), &[], &["f.toml:1: name:"]);
        assert!(!m.contains("os error"), "{m}");
    }
    // a table file (envelope, effector, adjust, robot): the same located errors
    let e = parse_table::<TargetParams>("mass = 5\nsize = [1.0, 1.0, 1.0, 1.0]\n", "t.toml", "target", |t| {
        t.build().map(|_| ())
    })
    .expect_err("extra element")
    .to_string();
    assert!(e.starts_with("t.toml:2: target.size"), "{e}");
    let e = parse_table::<TargetParams>("[target]\nmass = -1\n", "t.toml", "target", |t| t.build().map(|_| ()))
        .expect_err("negative mass")
        .to_string();
    assert!(e.starts_with("t.toml:2: target.mass:"), "{e}");
}

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>"#;

#[test]
fn a_missing_principal_moment_is_reported_as_missing() {
    let text = format!(
        "<robot name=\"r\"><link name=\"a\">{INERTIAL}</link><link name=\"b\"><inertial><mass value=\"1\"/>\
         <inertia ixx=\"0.1\" izz=\"0.1\"/></inertial></link><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/>\
         <child link=\"b\"/><axis xyz=\"0 0 1\"/></joint></robot>"
    );
    let e = parse_urdf(&text, RootJoint::Free).expect_err("iyy missing").to_string();
    assert!(e.contains("missing attribute 'iyy'") && e.contains("link 'b'"), "{e}");
    assert!(!e.contains("negative"), "{e}");
}

#[test]
fn a_spherical_joint_with_a_bad_axis_is_refused() {
    for axis in ["nan 0 0", "0 0 0", "1 inf 0"] {
        let text = format!(
            "<robot name=\"r\"><link name=\"a\">{INERTIAL}</link><link name=\"b\">{INERTIAL}</link>\
             <joint name=\"s\" type=\"spherical\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"{axis}\"/></joint></robot>"
        );
        let e = parse_urdf(&text, RootJoint::Free).expect_err(axis).to_string();
        assert!(e.contains("joint 's'") && e.contains("axis"), "{axis}: {e}");
    }
}

#[test]
fn a_floating_joint_under_a_world_link_is_the_free_base() {
    // defect 7: the usual ROS pattern was refused in every form
    let body = format!(
        "<link name=\"base\">{INERTIAL}</link><link name=\"arm\">{INERTIAL}</link>\
         <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/>\
         <origin xyz=\"0.3 0 0\"/><axis xyz=\"0 0 1\"/></joint>"
    );
    let plain = parse_urdf(&format!("<robot name=\"r\">{body}</robot>"), RootJoint::Free).unwrap();
    let world = parse_urdf(
        &format!(
            "<robot name=\"r\"><link name=\"world\"/><joint name=\"float\" type=\"floating\"><parent link=\"world\"/>\
             <child link=\"base\"/></joint>{body}</robot>"
        ),
        RootJoint::Free,
    )
    .expect("world + floating");
    assert_eq!((world.nq(), world.nv(), world.nb()), (plain.nq(), plain.nv(), plain.nb()));
    assert_eq!(world.bodies()[0].joint_name, "float");
    // same dynamics at a random state
    let q: Vec<f64> = vec![0.1, -0.2, 0.3, 0.9, 0.1, -0.3, 0.2, 0.7];
    let mut q = q;
    let n = (q[3..7].iter().map(|x| x * x).sum::<f64>()).sqrt();
    q[3..7].iter_mut().for_each(|x| *x /= n);
    let v = [0.3, -0.1, 0.2, 0.5, 0.4, -0.6, 1.1];
    let tau = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7];
    let mut d1 = detumble::dynamics::Data::new(&plain);
    let mut d2 = detumble::dynamics::Data::new(&world);
    let a1 = detumble::dynamics::aba(&plain, &mut d1, &q, &v, &tau, None).clone();
    let a2 = detumble::dynamics::aba(&world, &mut d2, &q, &v, &tau, None).clone();
    assert!((a1 - a2).norm() < 1e-12);
    // a floating base cannot be fixed; a floating joint elsewhere is still refused
    let e = parse_urdf(
        &format!(
            "<robot name=\"r\"><link name=\"world\"/><joint name=\"float\" type=\"floating\"><parent link=\"world\"/>\
             <child link=\"base\"/></joint>{body}</robot>"
        ),
        RootJoint::Fixed,
    )
    .expect_err("fixed")
    .to_string();
    assert!(e.contains("joint 'float'"), "{e}");
    let e = parse_urdf(
        &format!(
            "<robot name=\"r\"><link name=\"base\">{INERTIAL}</link><link name=\"arm\">{INERTIAL}</link>\
             <joint name=\"f\" type=\"floating\"><parent link=\"base\"/><child link=\"arm\"/></joint></robot>"
        ),
        RootJoint::Free,
    )
    .expect_err("floating below a massive link")
    .to_string();
    assert!(e.contains("joint 'f'") && e.contains("floating"), "{e}");
}

#[test]
fn states_files_are_parsed_strictly() {
    use detumble::states::parse_states;
    let ok = parse_states("s.json", r#"{"states": [{"q": [1, 2], "v": [3]}]}"#).unwrap();
    assert_eq!(ok[0].q, vec![1.0, 2.0]);
    for (text, part) in [
        (r#"{"states": [{"q": [1], "q": [2], "v": []}]}"#, "duplicate key `q`"),
        (r#"{"states": [{"q": [1], "v": [], "w": []}]}"#, "states[0].w"),
        (r#"{"states": [{"q": [null], "v": []}]}"#, "states[0].q[0]"),
        (r#"{"states": [{"q": ["1"], "v": []}]}"#, "states[0].q[0]"),
        (r#"{"states": [{"v": []}]}"#, "states[0].q"),
        (r#"{"states": {}}"#, "states"),
        (r#"{"states": [], "extra": 1}"#, "extra"),
        ("[", "not valid JSON"),
        (r#"{"states": [{"q": [1e999], "v": []}]}"#, "s.json"),
    ] {
        let e = parse_states("s.json", text).expect_err(text).to_string();
        assert!(e.contains(part) && e.starts_with("s.json"), "{text}: {e}");
    }
    // serde_json's recursion limit turns a deep document into an error, not a stack overflow
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(parse_states("s.json", &deep).is_err());
}
