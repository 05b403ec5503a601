//! Bad input is rejected with the right `detumble::Error` variant, a message that names the
//! body, joint, element or field at fault, and never a panic.
//!
//! Covers URDF parsing (malformed XML, structure, unsupported features, non-physical or
//! non-finite numbers, including a sweep that corrupts every dynamics-relevant number of the
//! dual-arm model in turn), `ModelBuilder::build`/`from_specs` (topology, joints, inertias),
//! and `configuration::check_configuration`/`check_vector` (lengths, NaN, quaternions).
//! Assertions are on the variant and on substrings of `Display`; there are no numeric
//! tolerances except the quaternion-norm threshold of `check_configuration` (1e-6), which is
//! probed on both sides.

mod common;

use detumble::configuration::{check_configuration, check_vector, neutral};
use detumble::math::so3::axis_angle;
use detumble::math::{Mat3, SpatialInertia, Transform, Vec3};
use detumble::model::random::{random_configuration, random_tree, Rng, TreeOptions};
use detumble::model::urdf::{load_urdf, parse_urdf, RootJoint};
use detumble::model::Joint;
use detumble::{Error, Model, ModelBuilder};
use std::panic::{catch_unwind, AssertUnwindSafe};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Urdf,
    Inertia,
    Joint,
    Topology,
    Coupling,
    Dimension,
    NonFinite,
    Quaternion,
}

fn kind(e: &Error) -> Kind {
    match e {
        Error::Urdf { .. } => Kind::Urdf,
        Error::InvalidInertia { .. } => Kind::Inertia,
        Error::InvalidJoint { .. } => Kind::Joint,
        Error::Topology(_) => Kind::Topology,
        Error::InvalidCoupling { .. } => Kind::Coupling,
        Error::DimensionMismatch { .. } => Kind::Dimension,
        Error::NonFinite { .. } => Kind::NonFinite,
        Error::NotUnitQuaternion { .. } => Kind::Quaternion,
        other => panic!("unexpected error variant {other:?}"),
    }
}

/// Parses `text`; it must fail without panicking, with `expected` and every substring in its
/// message.
fn urdf_fails(what: &str, text: &str, expected: Kind, substrings: &[&str]) -> Error {
    let r = catch_unwind(AssertUnwindSafe(|| parse_urdf(text, RootJoint::Free)));
    let e = match r {
        Err(_) => panic!("{what}: parse_urdf panicked"),
        Ok(Ok(_)) => panic!("{what}: parse_urdf accepted the document"),
        Ok(Err(e)) => e,
    };
    let msg = e.to_string();
    assert_eq!(kind(&e), expected, "{what}: wrong variant: {msg}");
    for s in substrings {
        assert!(msg.contains(s), "{what}: message {msg:?} lacks {s:?}");
    }
    e
}

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>"#;

fn link(name: &str) -> String {
    format!("  <link name=\"{name}\">{INERTIAL}</link>\n")
}

fn link_with(name: &str, inertial: &str) -> String {
    format!("  <link name=\"{name}\"><inertial>{inertial}</inertial></link>\n")
}

fn joint(name: &str, ty: &str, parent: &str, child: &str, inner: &str) -> String {
    format!(
        "  <joint name=\"{name}\" type=\"{ty}\"><parent link=\"{parent}\"/><child link=\"{child}\"/>{inner}</joint>\n"
    )
}

fn robot(body: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<robot name=\"t\">\n{body}</robot>\n")
}

/// A valid two-link robot with the joint built from `ty` and `inner`.
fn two_links(ty: &str, inner: &str) -> String {
    robot(&(link("a") + &link("b") + &joint("j1", ty, "a", "b", inner)))
}

#[test]
fn the_templates_are_valid() {
    // so that each failure below is caused by the one thing changed
    for (ty, inner) in [
        ("revolute", r#"<axis xyz="0 0 1"/>"#),
        ("continuous", ""),
        ("prismatic", r#"<origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><axis xyz="1 0 0"/>"#),
        ("fixed", ""),
        ("spherical", ""),
        ("revolute", r#"<dynamics damping="0" friction="0"/>"#),
    ] {
        let m = parse_urdf(&two_links(ty, inner), RootJoint::Free).unwrap_or_else(|e| panic!("{ty}: {e}"));
        assert_eq!(m.nb(), 2);
    }
}

#[test]
fn malformed_documents() {
    urdf_fails(
        "unclosed tag",
        "<robot name=\"x\"><link name=\"a\"></robot>",
        Kind::Urdf,
        &["document", "malformed XML"],
    );
    urdf_fails("empty document", "", Kind::Urdf, &["malformed XML"]);
    urdf_fails("not XML", "robot: {links: []}", Kind::Urdf, &["malformed XML"]);
    urdf_fails(
        "wrong root element",
        "<model name=\"x\"><link name=\"a\"/></model>",
        Kind::Urdf,
        &["<model>", "<robot>"],
    );
    urdf_fails("no links", &robot(""), Kind::Urdf, &["no <link>"]);
    urdf_fails("link without name", &robot("<link/>"), Kind::Urdf, &["<link>", "line 3", "'name'"]);
    urdf_fails("duplicate link", &robot(&(link("a") + &link("a"))), Kind::Urdf, &["link 'a'", "duplicate"]);
}

#[test]
fn unsupported_or_unknown_joints() {
    urdf_fails(
        "planar joint",
        &two_links("planar", ""),
        Kind::Urdf,
        &["joint 'j1'", "line 5", "planar", "not supported"],
    );
    urdf_fails("unknown type", &two_links("screw", ""), Kind::Urdf, &["joint 'j1'", "unknown joint type 'screw'"]);
    let no_type = robot(&(link("a") + &link("b") + r#"<joint name="j1"><parent link="a"/><child link="b"/></joint>"#));
    urdf_fails("joint without type", &no_type, Kind::Urdf, &["joint 'j1'", "'type'"]);
    let no_name =
        robot(&(link("a") + &link("b") + r#"<joint type="fixed"><parent link="a"/><child link="b"/></joint>"#));
    urdf_fails("joint without name", &no_name, Kind::Urdf, &["<joint>", "'name'"]);
    urdf_fails(
        "floating joint below the root",
        &two_links("floating", ""),
        Kind::Urdf,
        &["joint 'j1'", "only allowed as the one joint under a massless root link"],
    );
    urdf_fails(
        "damping",
        &two_links("revolute", r#"<dynamics damping="0.5"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "damping"],
    );
    urdf_fails(
        "friction",
        &two_links("revolute", r#"<dynamics friction="1"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "friction"],
    );
    urdf_fails(
        "zero axis",
        &two_links("revolute", r#"<axis xyz="0 0 0"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "zero vector"],
    );
    urdf_fails("tiny axis", &two_links("prismatic", r#"<axis xyz="0 1e-13 0"/>"#), Kind::Urdf, &["joint 'j1'", "zero"]);
}

#[test]
fn broken_structure() {
    let missing_child = robot(&(link("a") + &joint("j1", "fixed", "a", "ghost", "")));
    urdf_fails("missing child link", &missing_child, Kind::Urdf, &["joint 'j1'", "missing link 'ghost'"]);
    let missing_parent = robot(&(link("a") + &joint("j1", "fixed", "ghost", "a", "")));
    urdf_fails("missing parent link", &missing_parent, Kind::Urdf, &["joint 'j1'", "missing link 'ghost'"]);
    let no_parent_tag = robot(&(link("a") + &link("b") + r#"<joint name="j1" type="fixed"><child link="b"/></joint>"#));
    urdf_fails("joint without <parent>", &no_parent_tag, Kind::Urdf, &["joint 'j1'", "<parent>"]);
    let two_parents = robot(
        &(link("a")
            + &link("b")
            + &link("c")
            + &joint("j1", "fixed", "a", "c", "")
            + &joint("j2", "fixed", "b", "c", "")),
    );
    urdf_fails("two parents", &two_parents, Kind::Urdf, &["joint 'j2'", "link 'c'", "'j1'"]);
    let cycle =
        robot(&(link("a") + &link("b") + &joint("j1", "fixed", "a", "b", "") + &joint("j2", "fixed", "b", "a", "")));
    urdf_fails("cycle", &cycle, Kind::Urdf, &["cycle", "'j1'", "'j2'"]);
    let self_loop = robot(&(link("a") + &joint("j1", "fixed", "a", "a", "")));
    urdf_fails("self loop", &self_loop, Kind::Urdf, &["cycle", "'j1'"]);
    // a cycle beside a proper root: the tree builder finds the unreachable links
    let side_cycle = robot(
        &(link("r")
            + &link("a")
            + &link("b")
            + &link("c")
            + &joint("j0", "fixed", "r", "c", "")
            + &joint("j1", "fixed", "a", "b", "")
            + &joint("j2", "fixed", "b", "a", "")),
    );
    let e = urdf_fails("cycle beside a root", &side_cycle, Kind::Topology, &["cycle"]);
    assert!(e.to_string().contains("'a'") || e.to_string().contains("'b'"), "{e}");
    let forest = robot(&(link("a") + &link("b") + &link("c") + &joint("j1", "fixed", "a", "c", "")));
    urdf_fails("several roots", &forest, Kind::Urdf, &["several root links", "a", "b"]);
}

#[test]
fn non_physical_or_non_finite_numbers() {
    let a = |inertial: &str| robot(&link_with("a", inertial));
    urdf_fails(
        "negative mass",
        &a(r#"<mass value="-1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/>"#),
        Kind::Inertia,
        &["body 'a'", "negative mass"],
    );
    urdf_fails(
        "triangle inequality",
        &a(r#"<mass value="1"/><inertia ixx="1" iyy="1" izz="3"/>"#),
        Kind::Inertia,
        &["body 'a'", "triangle inequality"],
    );
    urdf_fails(
        "negative principal moment",
        &a(r#"<mass value="1"/><inertia ixx="-0.1" iyy="0.1" izz="0.1"/>"#),
        Kind::Inertia,
        &["body 'a'", "negative"],
    );
    urdf_fails(
        "indefinite tensor",
        &a(r#"<mass value="1"/><inertia ixx="1" ixy="2" iyy="1" izz="1"/>"#),
        Kind::Inertia,
        &["body 'a'", "negative"],
    );
    urdf_fails(
        "rotated indefinite tensor",
        &a(r#"<origin xyz="0.1 0 0" rpy="0.3 -0.2 1"/><mass value="2"/><inertia ixx="1" ixz="-1.5" iyy="1" izz="1"/>"#),
        Kind::Inertia,
        &["body 'a'"],
    );
    urdf_fails(
        "a mass beyond the accepted range (its moment would overflow)",
        &a(r#"<origin xyz="10 0 0"/><mass value="1e308"/><inertia ixx="1" iyy="1" izz="1"/>"#),
        Kind::Urdf,
        &["link 'a'", "out of range"],
    );
    urdf_fails("no mass", &a(r#"<inertia ixx="0.1" iyy="0.1" izz="0.1"/>"#), Kind::Urdf, &["link 'a'", "<mass>"]);
    urdf_fails("NaN mass", &a(r#"<mass value="NaN"/>"#), Kind::Urdf, &["link 'a'", "'value'", "not finite"]);
    urdf_fails("text mass", &a(r#"<mass value="heavy"/>"#), Kind::Urdf, &["link 'a'", "'heavy' is not a number"]);
    urdf_fails(
        "infinite inertia",
        &a(r#"<mass value="1"/><inertia ixx="inf" iyy="0.1" izz="0.1"/>"#),
        Kind::Urdf,
        &["link 'a'", "'ixx'", "not finite"],
    );
    urdf_fails(
        "NaN in inertial origin",
        &a(r#"<origin xyz="0 NaN 0"/><mass value="1"/>"#),
        Kind::Urdf,
        &["link 'a'", "xyz", "not finite"],
    );
    urdf_fails(
        "NaN in a joint origin",
        &two_links("revolute", r#"<origin xyz="0.1 NaN 0"/><axis xyz="0 0 1"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "xyz", "'NaN' is not finite"],
    );
    urdf_fails(
        "overflowing rpy",
        &two_links("fixed", r#"<origin rpy="0 1e999 0"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "rpy", "not finite"],
    );
    urdf_fails(
        "short xyz",
        &two_links("fixed", r#"<origin xyz="1 2"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "'xyz' needs 3 numbers, found 2"],
    );
    urdf_fails(
        "NaN axis",
        &two_links("revolute", r#"<axis xyz="0 nan 1"/>"#),
        Kind::Urdf,
        &["joint 'j1'", "axis", "not finite"],
    );
}

/// Every number that matters for the dynamics in `models/dual_arm.urdf` (origins, masses,
/// inertias, axes), corrupted in turn: NaN, infinity, overflow, text, wrong count, and for
/// masses and principal moments a negative value. Each must be rejected, naming the link or
/// joint that holds it, without a panic.
#[test]
fn every_corrupted_number_in_the_dual_arm_is_rejected() {
    let text = include_str!("../../../models/dual_arm.urdf");
    parse_urdf(text, RootJoint::Free).expect("the pristine model parses");
    let attrs = ["xyz", "rpy", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz"];
    let mut checked = 0;
    for attr in attrs {
        let pat = format!(" {attr}=\"");
        let mut from = 0;
        while let Some(off) = text[from..].find(&pat) {
            let start = from + off + pat.len();
            let end = start + text[start..].find('"').unwrap();
            from = end;
            let before = &text[..start];
            // the enclosing element and its name
            let (lpos, jpos) = (before.rfind("<link name=\""), before.rfind("<joint name=\""));
            let (tag, pos) = match (lpos, jpos) {
                (Some(l), Some(j)) if j > l => ("joint", j),
                (Some(l), _) => ("link", l),
                (None, Some(j)) => ("joint", j),
                (None, None) => unreachable!(),
            };
            let name_start = pos + tag.len() + 8;
            let name = &text[name_start..name_start + text[name_start..].find('"').unwrap()];
            // which inner element is it in? limits are ignored by design and not corrupted
            let elem_start = before.rfind('<').unwrap();
            let elem = &text[elem_start + 1..start].split_whitespace().next().unwrap();
            assert_ne!(*elem, "limit");
            let original = &text[start..end];
            let n = original.split_whitespace().count();
            let first_rest = |x: &str| {
                let mut v: Vec<&str> = original.split_whitespace().collect();
                v[0] = x;
                v.join(" ")
            };
            let mut bad =
                vec![first_rest("NaN"), first_rest("inf"), first_rest("1e999"), first_rest("abc"), String::new()];
            if n == 3 {
                bad.push(original.split_whitespace().take(2).collect::<Vec<_>>().join(" "));
            }
            let negative_is_bad = attr == "value" || ["ixx", "iyy", "izz"].contains(&attr);
            if negative_is_bad {
                bad.push(format!("-{original}"));
            }
            for b in bad {
                let mutated = format!("{}{}{}", &text[..start], b, &text[end..]);
                let what = format!("{tag} '{name}' <{elem} {attr}=\"{b}\">");
                let r = catch_unwind(AssertUnwindSafe(|| parse_urdf(&mutated, RootJoint::Free)));
                let e = match r {
                    Err(_) => panic!("{what}: panicked"),
                    Ok(Ok(_)) => panic!("{what}: accepted"),
                    Ok(Err(e)) => e,
                };
                let msg = e.to_string();
                let names_it = msg.contains(&format!("{tag} '{name}'"))
                    || (tag == "link" && msg.contains(&format!("body '{name}'")));
                assert!(names_it, "{what}: message {msg:?} does not name the {tag}");
                if tag == "link" && b.starts_with('-') {
                    assert_eq!(kind(&e), Kind::Inertia, "{what}: {msg}");
                } else {
                    assert_eq!(kind(&e), Kind::Urdf, "{what}: {msg}");
                }
                checked += 1;
            }
        }
    }
    // 23 links x (xyz, rpy, value, 6 inertia entries) + 22 joints x (xyz, rpy, axis xyz)
    assert!(checked > 1500, "corrupted {checked} numbers");
    println!("rejected {checked} corrupted documents");
}

#[test]
fn missing_file_names_the_path() {
    let path = std::env::temp_dir().join(format!("detumble-no-such-file-{}.urdf", std::process::id()));
    let e = load_urdf(&path, RootJoint::Free).unwrap_err();
    assert_eq!(kind(&e), Kind::Urdf);
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
}

// ---------------------------------------------------------------------------------------------
// ModelBuilder

fn unit_inertia() -> SpatialInertia {
    SpatialInertia::from_com(1.0, Vec3::new(0.1, 0.0, 0.0), Mat3::identity() * 0.1)
}

fn builder_fails(what: &str, b: ModelBuilder, expected: Kind, substrings: &[&str]) {
    let r = catch_unwind(AssertUnwindSafe(|| b.build()));
    let e = match r {
        Err(_) => panic!("{what}: build panicked"),
        Ok(Ok(_)) => panic!("{what}: build accepted the model"),
        Ok(Err(e)) => e,
    };
    let msg = e.to_string();
    assert_eq!(kind(&e), expected, "{what}: wrong variant: {msg}");
    for s in substrings {
        assert!(msg.contains(s), "{what}: message {msg:?} lacks {s:?}");
    }
}

/// base (free) -> arm (revolute) -> hand (`joint`, placement `x`, inertia `inertia`)
fn chain(joint: Joint, x: Transform, inertia: SpatialInertia) -> ModelBuilder {
    let mut b = ModelBuilder::new("chain");
    let base = b.add_body("base", None, "root", Joint::Free, Transform::IDENTITY, unit_inertia());
    let arm = b.add_body(
        "arm",
        Some(base),
        "shoulder",
        Joint::Revolute { axis: Vec3::z() },
        Transform::IDENTITY,
        unit_inertia(),
    );
    b.add_body("hand", Some(arm), "wrist", joint, x, inertia);
    b
}

#[test]
fn builder_rejects_bad_trees() {
    let ok = || chain(Joint::Revolute { axis: Vec3::y() }, Transform::from_translation(Vec3::x()), unit_inertia());
    assert!(ok().build().is_ok());

    let mut b = ok();
    b.add_body("stray", Some(17), "stray_joint", Joint::Fixed, Transform::IDENTITY, unit_inertia());
    builder_fails(
        "missing parent index",
        b,
        Kind::Topology,
        &["body 'stray'", "joint 'stray_joint'", "missing parent"],
    );

    let mut b = ok();
    b.add_body("arm", Some(0), "other", Joint::Fixed, Transform::IDENTITY, unit_inertia());
    builder_fails("duplicate body name", b, Kind::Topology, &["duplicate body name 'arm'"]);

    let mut b = ok();
    b.add_body("other", Some(0), "shoulder", Joint::Fixed, Transform::IDENTITY, unit_inertia());
    builder_fails("duplicate joint name", b, Kind::Topology, &["duplicate joint name 'shoulder'"]);

    let mut b = ModelBuilder::new("loop");
    b.add_body("root", None, "j0", Joint::Free, Transform::IDENTITY, unit_inertia());
    b.add_body("p", Some(2), "j1", Joint::Fixed, Transform::IDENTITY, unit_inertia());
    b.add_body("q", Some(1), "j2", Joint::Fixed, Transform::IDENTITY, unit_inertia());
    builder_fails("cycle", b, Kind::Topology, &["cycle", "body 'p'"]);

    let mut b = ModelBuilder::new("self");
    b.add_body("me", Some(0), "j0", Joint::Fixed, Transform::IDENTITY, unit_inertia());
    builder_fails("own parent", b, Kind::Topology, &["body 'me'", "cycle"]);
}

#[test]
fn builder_rejects_bad_joints_and_inertias() {
    let x = Transform::from_translation(Vec3::x());
    let i = unit_inertia();
    builder_fails(
        "zero axis",
        chain(Joint::Revolute { axis: Vec3::zeros() }, x, i),
        Kind::Joint,
        &["joint 'wrist'", "unit"],
    );
    builder_fails(
        "long axis",
        chain(Joint::Prismatic { axis: Vec3::new(2.0, 0.0, 0.0) }, x, i),
        Kind::Joint,
        &["joint 'wrist'", "unit"],
    );
    builder_fails(
        "NaN axis",
        chain(Joint::Revolute { axis: Vec3::new(f64::NAN, 0.0, 1.0) }, x, i),
        Kind::Joint,
        &["joint 'wrist'", "unit"],
    );
    let nan_x = Transform::from_translation(Vec3::new(0.0, f64::NAN, 0.0));
    builder_fails("NaN placement", chain(Joint::Fixed, nan_x, i), Kind::Joint, &["joint 'wrist'", "non-finite"]);
    let scaled = Transform::new(axis_angle(&Vec3::z(), 0.3) * 1.5, Vec3::x());
    builder_fails("scaled rotation", chain(Joint::Fixed, scaled, i), Kind::Joint, &["joint 'wrist'", "not a rotation"]);
    let mirror = Transform::new(Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -1.0)), Vec3::x());
    builder_fails("reflection", chain(Joint::Fixed, mirror, i), Kind::Joint, &["joint 'wrist'", "not a rotation"]);
    builder_fails("free joint below the root", chain(Joint::Free, x, i), Kind::Joint, &["joint 'wrist'", "world"]);
    let negative = SpatialInertia::from_com(-2.0, Vec3::zeros(), Mat3::identity());
    builder_fails("negative mass", chain(Joint::Fixed, x, negative), Kind::Inertia, &["body 'hand'", "negative mass"]);
    let triangle = SpatialInertia::from_com(1.0, Vec3::zeros(), Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 2.5)));
    builder_fails("triangle inequality", chain(Joint::Fixed, x, triangle), Kind::Inertia, &["body 'hand'", "triangle"]);
    let mut asym = unit_inertia();
    asym.i_o[(0, 1)] += 0.05;
    builder_fails("asymmetric inertia", chain(Joint::Fixed, x, asym), Kind::Inertia, &["body 'hand'", "symmetric"]);
    let mut nan_i = unit_inertia();
    nan_i.h.y = f64::NAN;
    builder_fails("NaN inertia", chain(Joint::Fixed, x, nan_i), Kind::Inertia, &["body 'hand'", "non-finite"]);
}

#[test]
fn from_specs_rejects_bad_names() {
    use detumble::model::BodySpec;
    let spec = |name: &str, parent: Option<&str>, joint_name: &str| BodySpec {
        name: name.into(),
        joint_name: joint_name.into(),
        parent: parent.map(Into::into),
        joint: if parent.is_some() { Joint::Revolute { axis: Vec3::z() } } else { Joint::Free },
        placement: Transform::IDENTITY,
        inertia: unit_inertia(),
    };
    let ok = vec![spec("base", None, "root"), spec("arm", Some("base"), "shoulder")];
    assert!(ModelBuilder::from_specs("ok", ok, Vec3::zeros(), Vec::new()).is_ok());
    let e = ModelBuilder::from_specs(
        "missing",
        vec![spec("base", None, "root"), spec("arm", Some("ghost"), "shoulder")],
        Vec3::zeros(),
        Vec::new(),
    )
    .unwrap_err();
    assert_eq!(kind(&e), Kind::Topology);
    assert!(e.to_string().contains("body 'arm'") && e.to_string().contains("missing parent 'ghost'"), "{e}");
    let e = ModelBuilder::from_specs(
        "dup",
        vec![spec("base", None, "root"), spec("base", Some("base"), "shoulder")],
        Vec3::zeros(),
        Vec::new(),
    )
    .unwrap_err();
    assert_eq!(kind(&e), Kind::Topology);
    assert!(e.to_string().contains("duplicate body name 'base'"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// configuration checks

fn check_fails(what: &str, r: detumble::Result<()>, expected: Kind, substrings: &[&str]) {
    let e = r.expect_err(what);
    let msg = e.to_string();
    assert_eq!(kind(&e), expected, "{what}: wrong variant: {msg}");
    for s in substrings {
        assert!(msg.contains(s), "{what}: message {msg:?} lacks {s:?}");
    }
}

fn spherical_tree() -> Model {
    let m = random_tree(4, TreeOptions { bodies: 12, free_base: true, ..Default::default() });
    assert!(m.bodies().iter().any(|b| matches!(b.joint, Joint::Spherical)), "tree has a spherical joint");
    m
}

#[test]
fn configuration_checks() {
    let model = common::dual_arm();
    let q = neutral(&model);
    check_configuration(&model, "states[0].q", &q).expect("neutral is valid");
    check_fails(
        "short q",
        check_configuration(&model, "states[0].q", &q[..28]),
        Kind::Dimension,
        &["states[0].q", "expected 29", "found 28"],
    );
    let mut long = q.clone();
    long.push(0.0);
    check_fails(
        "long q",
        check_configuration(&model, "q", &long),
        Kind::Dimension,
        &["q: expected 29 values, found 30"],
    );
    let mut nan = q.clone();
    nan[12] = f64::NAN;
    check_fails("NaN in q", check_configuration(&model, "q", &nan), Kind::NonFinite, &["q[12]", "not finite", "NaN"]);
    let mut inf = q.clone();
    inf[0] = f64::NEG_INFINITY;
    check_fails("-inf in q", check_configuration(&model, "q", &inf), Kind::NonFinite, &["q[0]", "inf"]);
    // the free base's quaternion is q[3..7]
    let mut big = q.clone();
    big[3] = 2.0;
    check_fails(
        "non-unit base quaternion",
        check_configuration(&model, "q", &big),
        Kind::Quaternion,
        &["q[3..7]", "joint 'root_joint'", "norm 2"],
    );
    let mut zero = q.clone();
    zero[3] = 0.0;
    check_fails("zero quaternion", check_configuration(&model, "q", &zero), Kind::Quaternion, &["norm 0"]);
    // the threshold is 1e-6 on the norm: just inside passes, just outside fails
    let mut near = q.clone();
    near[3] = 1.0 + 0.5e-6;
    check_configuration(&model, "q", &near).expect("within 1e-6 of unit norm");
    near[3] = 1.0 + 2e-6;
    check_fails("slightly non-unit", check_configuration(&model, "q", &near), Kind::Quaternion, &["root_joint"]);

    // a spherical joint's quaternion, named by its joint
    let tree = spherical_tree();
    let mut rng = Rng::new(9);
    let mut q = random_configuration(&tree, &mut rng);
    check_configuration(&tree, "q", &q).unwrap();
    let (i, b) = tree.bodies().iter().enumerate().find(|(_, b)| matches!(b.joint, Joint::Spherical)).unwrap();
    let s = tree.q_index(i);
    q[s..s + 4].iter_mut().for_each(|x| *x *= 0.5);
    check_fails(
        "non-unit spherical quaternion",
        check_configuration(&tree, "q", &q),
        Kind::Quaternion,
        &[&format!("q[{s}..{}]", s + 4), &format!("joint '{}'", b.joint_name), "norm 0.5"],
    );

    // plain vectors
    check_vector("tau", &[0.0; 28], 28).unwrap();
    check_fails(
        "short v",
        check_vector("states[3].v", &[0.0; 27], 28),
        Kind::Dimension,
        &["states[3].v", "expected 28", "found 27"],
    );
    check_fails("empty tau", check_vector("tau", &[], 28), Kind::Dimension, &["found 0"]);
    let mut v = vec![0.0; 28];
    v[27] = f64::INFINITY;
    check_fails("inf in v", check_vector("v", &v, 28), Kind::NonFinite, &["v[27]", "inf"]);
}
