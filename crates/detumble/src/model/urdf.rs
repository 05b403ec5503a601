//! URDF import and export.
//!
//! Supported: `<link>` with `<inertial>` (origin xyz/rpy, mass, inertia), `<joint>` of type
//! `revolute`, `continuous` (both [`Joint::Revolute`]), `prismatic`, `fixed`, `floating`
//! ([`Joint::Free`]) and, as a detumble extension, `spherical` ([`Joint::Spherical`]);
//! `<mimic>` (a linear [`CouplingFn::Linear`] coupling); and the detumble extension element
//!
//! ```xml
//! <detumble_coupling follower="L_f0" driver="L_slide" function="atan" r0="0.2" multiplier="1" offset="0"/>
//! ```
//!
//! at the top level, which declares `q_follower = multiplier * atan2(r0, q_driver) + offset`
//! (`function="linear"` takes `multiplier` and `offset` only). Standard URDF tools ignore
//! unknown top-level elements, so such files still load elsewhere as plain trees.
//!
//! Ignored (no effect on dynamics): `<visual>`, `<collision>`, `<material>`, `<limit>`,
//! `<calibration>`, `<safety_controller>`, `<transmission>`, `<gazebo>`. Rejected with an
//! error naming the element: `planar` joints, non-zero `<dynamics damping/friction>`, links
//! with two parents, cycles, missing links and non-physical inertias.

use super::{Body, BodySpec, Coupling, CouplingFn, Joint, Model, ModelBuilder};
use crate::error::{num, Error, Result};
use crate::math::{Mat3, SpatialInertia, Transform, Vec3};
use std::fmt::Write as _;

/// How the URDF root link connects to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootJoint {
    /// A free (floating-base) joint named `root_joint`, as Pinocchio's `JointModelFreeFlyer`.
    Free,
    /// The root link is welded to the world.
    Fixed,
}

/// Largest magnitude accepted for a number of a URDF document (SI units).
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Deepest element nesting accepted (a URDF nests 4 levels: robot, joint, origin).
pub const MAX_DEPTH: usize = 64;

/// Longest URDF document accepted \[bytes\].
pub const MAX_TEXT_LEN: usize = 64 << 20;

/// Deepest element nesting of an XML text, by a linear scan (so a pathological document
/// cannot exhaust the XML parser's stack): comments, CDATA, declarations and processing
/// instructions are skipped; quoted attribute values may hold `>`.
fn xml_depth(text: &str) -> usize {
    let b = text.as_bytes();
    let (mut i, mut depth, mut max) = (0usize, 0usize, 0usize);
    let find = |from: usize, pat: &[u8]| b[from..].windows(pat.len()).position(|w| w == pat).map(|p| from + p);
    while let Some(p) = b[i..].iter().position(|&c| c == b'<').map(|p| i + p) {
        let rest = &b[p + 1..];
        if rest.starts_with(b"!--") {
            i = find(p + 4, b"-->").map_or(b.len(), |e| e + 3);
        } else if rest.starts_with(b"![CDATA[") {
            i = find(p + 9, b"]]>").map_or(b.len(), |e| e + 3);
        } else if rest.starts_with(b"?") || rest.starts_with(b"!") {
            i = find(p + 1, b">").map_or(b.len(), |e| e + 1);
        } else if rest.starts_with(b"/") {
            depth = depth.saturating_sub(1);
            i = find(p + 1, b">").map_or(b.len(), |e| e + 1);
        } else {
            // a start tag: find its end outside quotes
            let (mut j, mut quote) = (p + 1, 0u8);
            while j < b.len() {
                let c = b[j];
                if quote != 0 {
                    if c == quote {
                        quote = 0;
                    }
                } else if c == b'"' || c == b'\'' {
                    quote = c;
                } else if c == b'>' {
                    break;
                }
                j += 1;
            }
            if !(j > 0 && j < b.len() && b[j - 1] == b'/') {
                depth += 1;
                max = max.max(depth);
            }
            i = (j + 1).min(b.len());
        }
        if i >= b.len() {
            break;
        }
    }
    max
}

fn urdf_err(element: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Urdf { element: element.into(), message: message.into() }
}

fn describe(doc: &roxmltree::Document, node: roxmltree::Node, kind: &str, name: Option<&str>) -> String {
    let pos = doc.text_pos_at(node.range().start);
    match name {
        Some(n) => format!("{kind} '{n}' (line {})", pos.row),
        None => format!("<{kind}> (line {})", pos.row),
    }
}

fn parse_floats<const N: usize>(text: &str, what: &str, element: &str) -> Result<[f64; N]> {
    let vals: Vec<&str> = text.split_whitespace().collect();
    if vals.len() != N {
        return Err(urdf_err(element, format!("attribute '{what}' needs {N} numbers, found {}", vals.len())));
    }
    let mut out = [0.0; N];
    for (k, s) in vals.iter().enumerate() {
        out[k] =
            s.parse::<f64>().map_err(|_| urdf_err(element, format!("attribute '{what}': '{s}' is not a number")))?;
        if !out[k].is_finite() {
            return Err(urdf_err(element, format!("attribute '{what}': '{s}' is not finite")));
        }
        if out[k].abs() > MAX_MAGNITUDE {
            return Err(urdf_err(
                element,
                format!("attribute '{what}': {} is out of range (at most {MAX_MAGNITUDE:e} in magnitude)", num(out[k])),
            ));
        }
    }
    Ok(out)
}

fn attr_f64(node: roxmltree::Node, name: &str, default: Option<f64>, element: &str) -> Result<f64> {
    match node.attribute(name) {
        Some(s) => {
            let x = s
                .trim()
                .parse::<f64>()
                .map_err(|_| urdf_err(element, format!("attribute '{name}': '{s}' is not a number")))?;
            if !x.is_finite() {
                return Err(urdf_err(element, format!("attribute '{name}' is not finite")));
            }
            if x.abs() > MAX_MAGNITUDE {
                return Err(urdf_err(
                    element,
                    format!("attribute '{name}': {} is out of range (at most {MAX_MAGNITUDE:e} in magnitude)", num(x)),
                ));
            }
            Ok(x)
        }
        None => default.ok_or_else(|| urdf_err(element, format!("missing attribute '{name}'"))),
    }
}

/// Rotation `Rz(yaw) Ry(pitch) Rx(roll)` (URDF convention).
pub fn rpy_to_matrix(rpy: &[f64; 3]) -> Mat3 {
    let rx = nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), rpy[0]);
    let ry = nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), rpy[1]);
    let rz = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), rpy[2]);
    (rz * ry * rx).into_inner()
}

/// Roll, pitch, yaw of a rotation matrix (inverse of [`rpy_to_matrix`]).
pub fn matrix_to_rpy(r: &Mat3) -> [f64; 3] {
    let pitch = (-r[(2, 0)]).atan2((r[(2, 1)] * r[(2, 1)] + r[(2, 2)] * r[(2, 2)]).sqrt());
    if r[(2, 1)].abs() < 1e-12 && r[(2, 2)].abs() < 1e-12 {
        // gimbal lock: put everything in yaw
        return [0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)])];
    }
    [r[(2, 1)].atan2(r[(2, 2)]), pitch, r[(1, 0)].atan2(r[(0, 0)])]
}

fn parse_origin(node: Option<roxmltree::Node>, element: &str) -> Result<Transform> {
    let Some(o) = node else {
        return Ok(Transform::IDENTITY);
    };
    let xyz = match o.attribute("xyz") {
        Some(s) => parse_floats::<3>(s, "xyz", element)?,
        None => [0.0; 3],
    };
    let rpy = match o.attribute("rpy") {
        Some(s) => parse_floats::<3>(s, "rpy", element)?,
        None => [0.0; 3],
    };
    Ok(Transform::new(rpy_to_matrix(&rpy), Vec3::new(xyz[0], xyz[1], xyz[2])))
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn parse_inertial(doc: &roxmltree::Document, link: roxmltree::Node, name: &str) -> Result<SpatialInertia> {
    let Some(inertial) = child(link, "inertial") else {
        return Ok(SpatialInertia::ZERO);
    };
    let element = describe(doc, inertial, "link", Some(name));
    let origin = parse_origin(child(inertial, "origin"), &element)?;
    let mass_node = child(inertial, "mass").ok_or_else(|| urdf_err(&element, "<inertial> has no <mass>"))?;
    let mass = attr_f64(mass_node, "value", None, &element)?;
    let i = child(inertial, "inertia");
    // the principal moments must be given; products of inertia default to 0
    let get = |a: &str| -> Result<f64> {
        match i {
            Some(n) => attr_f64(n, a, if matches!(a, "ixx" | "iyy" | "izz") { None } else { Some(0.0) }, &element)
                .map_err(|e| match e {
                    Error::Urdf { element, message } => {
                        Error::Urdf { element, message: format!("<inertia>: {message}") }
                    }
                    other => other,
                }),
            None => Ok(0.0),
        }
    };
    let (ixx, ixy, ixz, iyy, iyz, izz) = (get("ixx")?, get("ixy")?, get("ixz")?, get("iyy")?, get("iyz")?, get("izz")?);
    let i_frame = Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    // the inertia tensor is given about the CoM in the inertial frame's axes
    let i_link = origin.rot * i_frame * origin.rot.transpose();
    let inertia = SpatialInertia::from_com(mass, origin.trans, i_link);
    inertia.check_physical().map_err(|reason| Error::InvalidInertia { body: name.to_string(), reason })?;
    Ok(inertia)
}

/// Parses a URDF document into a [`Model`]; the root link connects to the world by `root`.
pub fn parse_urdf(text: &str, root_kind: RootJoint) -> Result<Model> {
    if text.len() > MAX_TEXT_LEN {
        return Err(urdf_err("document", format!("{} bytes; at most {MAX_TEXT_LEN} are read", text.len())));
    }
    let depth = xml_depth(text);
    if depth > MAX_DEPTH {
        return Err(urdf_err(
            "document",
            format!("elements nested {depth} deep; at most {MAX_DEPTH} levels are read (URDF uses 4)"),
        ));
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| urdf_err("document", format!("malformed XML: {e}")))?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(urdf_err(describe(&doc, robot, robot.tag_name().name(), None), "the root element must be <robot>"));
    }
    let robot_name = robot.attribute("name").unwrap_or("robot").to_string();

    // links
    let mut links: Vec<(String, SpatialInertia)> = Vec::new();
    let mut link_index = std::collections::HashMap::new();
    for l in robot.children().filter(|c| c.is_element() && c.tag_name().name() == "link") {
        let name =
            l.attribute("name").ok_or_else(|| urdf_err(describe(&doc, l, "link", None), "missing attribute 'name'"))?;
        if link_index.insert(name.to_string(), links.len()).is_some() {
            return Err(urdf_err(describe(&doc, l, "link", Some(name)), "duplicate link name"));
        }
        links.push((name.to_string(), parse_inertial(&doc, l, name)?));
    }
    if links.is_empty() {
        return Err(urdf_err("<robot>", "no <link> elements"));
    }

    // joints
    struct J {
        name: String,
        joint: Joint,
        parent: usize,
        child: usize,
        placement: Transform,
    }
    let mut joints: Vec<J> = Vec::new();
    let mut couplings = Vec::new();
    let mut parent_joint_of: Vec<Option<usize>> = vec![None; links.len()];
    for jn in robot.children().filter(|c| c.is_element() && c.tag_name().name() == "joint") {
        let name = jn
            .attribute("name")
            .ok_or_else(|| urdf_err(describe(&doc, jn, "joint", None), "missing attribute 'name'"))?;
        let element = describe(&doc, jn, "joint", Some(name));
        let ty = jn.attribute("type").ok_or_else(|| urdf_err(&element, "missing attribute 'type'"))?;
        let link_of = |tag: &str| -> Result<usize> {
            let n = child(jn, tag).ok_or_else(|| urdf_err(&element, format!("missing <{tag}>")))?;
            let l =
                n.attribute("link").ok_or_else(|| urdf_err(&element, format!("<{tag}> has no 'link' attribute")))?;
            link_index.get(l).copied().ok_or_else(|| urdf_err(&element, format!("<{tag}> names a missing link '{l}'")))
        };
        let parent = link_of("parent")?;
        let child_link = link_of("child")?;
        let placement = parse_origin(child(jn, "origin"), &element)?;
        let axis = match child(jn, "axis").and_then(|a| a.attribute("xyz")) {
            Some(s) => {
                let a = parse_floats::<3>(s, "axis xyz", &element)?;
                let v = Vec3::new(a[0], a[1], a[2]);
                let n = v.norm();
                if n < 1e-12 {
                    return Err(urdf_err(&element, "<axis> is the zero vector"));
                }
                v / n
            }
            None => Vec3::x(),
        };
        let joint = match ty {
            "revolute" | "continuous" => Joint::Revolute { axis },
            "prismatic" => Joint::Prismatic { axis },
            "fixed" => Joint::Fixed,
            "floating" => Joint::Free,
            "spherical" => Joint::Spherical,
            "planar" => return Err(urdf_err(&element, "joint type 'planar' is not supported")),
            other => return Err(urdf_err(&element, format!("unknown joint type '{other}'"))),
        };
        if let Some(dynamics) = child(jn, "dynamics") {
            for a in ["damping", "friction"] {
                if attr_f64(dynamics, a, Some(0.0), &element)? != 0.0 {
                    return Err(urdf_err(
                        &element,
                        format!("<dynamics {a}=...> (joint {a}) is not supported; remove it or set it to 0"),
                    ));
                }
            }
        }
        if let Some(m) = child(jn, "mimic") {
            let driver = m.attribute("joint").ok_or_else(|| urdf_err(&element, "<mimic> has no 'joint' attribute"))?;
            let multiplier = attr_f64(m, "multiplier", Some(1.0), &element)?;
            let offset = attr_f64(m, "offset", Some(0.0), &element)?;
            couplings.push(Coupling {
                follower: name.into(),
                driver: driver.into(),
                function: CouplingFn::Linear { multiplier, offset },
            });
        }
        if let Some(prev) = parent_joint_of[child_link] {
            return Err(urdf_err(
                &element,
                format!(
                    "link '{}' already has parent joint '{}' (a link may have one parent)",
                    links[child_link].0, joints[prev].name
                ),
            ));
        }
        parent_joint_of[child_link] = Some(joints.len());
        joints.push(J { name: name.into(), joint, parent, child: child_link, placement });
    }

    // detumble couplings
    for c in robot.children().filter(|c| c.is_element() && c.tag_name().name() == "detumble_coupling") {
        let element = describe(&doc, c, "detumble_coupling", None);
        let follower = c.attribute("follower").ok_or_else(|| urdf_err(&element, "missing attribute 'follower'"))?;
        let driver = c.attribute("driver").ok_or_else(|| urdf_err(&element, "missing attribute 'driver'"))?;
        let multiplier = attr_f64(c, "multiplier", Some(1.0), &element)?;
        let offset = attr_f64(c, "offset", Some(0.0), &element)?;
        let function = match c.attribute("function").unwrap_or("linear") {
            "linear" => CouplingFn::Linear { multiplier, offset },
            "atan" => CouplingFn::Atan { r0: attr_f64(c, "r0", None, &element)?, multiplier, offset },
            other => {
                return Err(urdf_err(
                    &element,
                    format!("unknown coupling function '{other}' (expected 'linear' or 'atan')"),
                ))
            }
        };
        couplings.push(Coupling { follower: follower.into(), driver: driver.into(), function });
    }

    // root link: the one link without a parent joint
    let roots: Vec<usize> = (0..links.len()).filter(|&l| parent_joint_of[l].is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            // walk up the parents from the first link until a link repeats: that is a cycle
            let mut seen = vec![false; links.len()];
            let mut l = 0;
            while !seen[l] {
                seen[l] = true;
                l = joints[parent_joint_of[l].expect("every link has a parent")].parent;
            }
            let (start, mut cycle) = (l, Vec::new());
            loop {
                let j = &joints[parent_joint_of[l].expect("every link has a parent")];
                cycle.push(format!("'{}'", j.name));
                l = j.parent;
                if l == start {
                    break;
                }
            }
            return Err(urdf_err(
                "<robot>",
                format!("every link has a parent joint: the joints {} form a cycle (no root link)", cycle.join(", ")),
            ));
        }
        many => {
            let names: Vec<&str> = many.iter().map(|&l| links[l].0.as_str()).collect();
            return Err(urdf_err(
                "<robot>",
                format!("several root links (not connected to each other): {}", names.join(", ")),
            ));
        }
    };
    let mut specs = Vec::with_capacity(links.len());
    let root_joint = match root_kind {
        RootJoint::Free => Joint::Free,
        RootJoint::Fixed => Joint::Fixed,
    };
    // the ROS free-base pattern: a massless root link (the world frame) whose one child joint
    // is `floating`; that joint becomes the model's root joint (its origin the reference pose)
    let world_floating = {
        let children: Vec<usize> = (0..joints.len()).filter(|&j| joints[j].parent == root).collect();
        match children.as_slice() {
            [j] if joints[*j].joint == Joint::Free && links[root].1.mass == 0.0 => Some(*j),
            _ => None,
        }
    };
    if let Some(jf) = world_floating {
        let j = &joints[jf];
        if let RootJoint::Fixed = root_kind {
            return Err(urdf_err(
                format!("joint '{}'", j.name),
                "the document declares a floating base under the massless root link; it cannot be fixed (use --base free)",
            ));
        }
        specs.push(BodySpec {
            name: links[j.child].0.clone(),
            joint_name: j.name.clone(),
            parent: None,
            joint: Joint::Free,
            placement: j.placement,
            inertia: links[j.child].1,
        });
    } else {
        specs.push(BodySpec {
            name: links[root].0.clone(),
            joint_name: "root_joint".into(),
            parent: None,
            joint: root_joint,
            placement: Transform::IDENTITY,
            inertia: links[root].1,
        });
    }
    for (k, j) in joints.iter().enumerate() {
        if Some(k) == world_floating {
            continue;
        }
        if let Joint::Free = j.joint {
            return Err(urdf_err(
                format!("joint '{}'", j.name),
                "a 'floating' joint is only allowed as the one joint under a massless root link (the ROS \
                 'world' pattern), or use the root-joint option",
            ));
        }
        specs.push(BodySpec {
            name: links[j.child].0.clone(),
            joint_name: j.name.clone(),
            parent: Some(links[j.parent].0.clone()),
            joint: j.joint,
            placement: j.placement,
            inertia: links[j.child].1,
        });
    }
    ModelBuilder::from_specs(robot_name, specs, Vec3::zeros(), couplings)
}

/// Reads and parses a URDF file.
pub fn load_urdf(path: &std::path::Path, root: RootJoint) -> Result<Model> {
    let text =
        std::fs::read_to_string(path).map_err(|e| urdf_err(format!("file '{}'", path.display()), e.to_string()))?;
    parse_urdf(&text, root)
}

fn fmt3(v: &[f64]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// Writes `model` as URDF. The root body's joint is not written (URDF has none; choose it
/// again with [`RootJoint`] on import); linear couplings become `<mimic>`, others
/// `<detumble_coupling>`; spherical joints use the `spherical` extension type.
pub fn to_urdf(model: &Model) -> Result<String> {
    let roots: Vec<&Body> = model.bodies().iter().filter(|b| b.parent.is_none()).collect();
    if roots.len() != 1 {
        return Err(urdf_err("<robot>", format!("URDF needs exactly one root body, the model has {}", roots.len())));
    }
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(model.name()));
    for b in model.bodies() {
        let com = b.inertia.com();
        let ic = b.inertia.inertia_com();
        let _ = writeln!(
            s,
            "  <link name=\"{}\"><inertial><origin xyz=\"{}\" rpy=\"0 0 0\"/><mass value=\"{}\"/>\
             <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial></link>",
            xml_escape(&b.name),
            fmt3(com.as_slice()),
            b.inertia.mass,
            ic[(0, 0)],
            ic[(0, 1)],
            ic[(0, 2)],
            ic[(1, 1)],
            ic[(1, 2)],
            ic[(2, 2)]
        );
    }
    let mimic_of = |joint: &str| {
        model
            .reduction()
            .couplings()
            .iter()
            .find(|c| c.follower == joint && matches!(c.function, CouplingFn::Linear { .. }))
    };
    for b in model.bodies() {
        let Some(p) = b.parent else { continue };
        let (ty, axis) = match b.joint {
            Joint::Revolute { axis } => ("revolute", Some(axis)),
            Joint::Prismatic { axis } => ("prismatic", Some(axis)),
            Joint::Spherical => ("spherical", None),
            Joint::Fixed => ("fixed", None),
            Joint::Free => ("floating", None),
        };
        let rpy = matrix_to_rpy(&b.placement.rot);
        let _ = write!(
            s,
            "  <joint name=\"{}\" type=\"{}\"><parent link=\"{}\"/><child link=\"{}\"/><origin xyz=\"{}\" rpy=\"{}\"/>",
            xml_escape(&b.joint_name),
            ty,
            xml_escape(&model.bodies()[p].name),
            xml_escape(&b.name),
            fmt3(b.placement.trans.as_slice()),
            fmt3(&rpy)
        );
        if let Some(a) = axis {
            let _ = write!(s, "<axis xyz=\"{}\"/>", fmt3(a.as_slice()));
            // unbounded: URDF requires <limit> for revolute and prismatic joints
            let _ = write!(s, "<limit lower=\"-1e9\" upper=\"1e9\" effort=\"1e9\" velocity=\"1e9\"/>");
        }
        if let Some(c) = mimic_of(&b.joint_name) {
            if let CouplingFn::Linear { multiplier, offset } = c.function {
                let _ = write!(
                    s,
                    "<mimic joint=\"{}\" multiplier=\"{}\" offset=\"{}\"/>",
                    xml_escape(&c.driver),
                    multiplier,
                    offset
                );
            }
        }
        let _ = writeln!(s, "</joint>");
    }
    for c in model.reduction().couplings() {
        if let CouplingFn::Atan { r0, multiplier, offset } = c.function {
            let _ = writeln!(
                s,
                "  <detumble_coupling follower=\"{}\" driver=\"{}\" function=\"atan\" r0=\"{}\" multiplier=\"{}\" offset=\"{}\"/>",
                xml_escape(&c.follower),
                xml_escape(&c.driver),
                r0,
                multiplier,
                offset
            );
        }
    }
    let _ = writeln!(s, "</robot>");
    Ok(s)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
