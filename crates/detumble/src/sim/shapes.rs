//! The contact model of a run: the tips, and with `[collision]` the robot's other shapes
//! (`docs/contact.md`, "Robot collision shapes").

use super::Scenario;
use crate::contact::collision::Core;
use crate::contact::{ContactModel, Shape, ShapeId, Tip};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::robot::Robot;
use crate::target::Target;

/// The contact model: three tips per arm against the target's parts (body and panels), and,
/// with `[collision]` enabled, the robot's other shapes ([`robot_shapes`]).
pub(crate) fn contact_model(scenario: &Scenario, robot: &Robot, target: &Target) -> Result<ContactModel> {
    let eff = &robot.effector;
    let mut tips = Vec::new();
    for arm in &robot.arms {
        for &f in &arm.fingers {
            tips.push(Tip { body: f, center_body: Vec3::new(eff.finger_length, 0.0, 0.0), radius: eff.tip_radius });
        }
    }
    let shapes = if scenario.collision.enabled { robot_shapes(robot, &scenario.collision) } else { Vec::new() };
    let model = ContactModel::new(scenario.contact, tips, target.parts())?.with_shapes(shapes);
    // the integrators' contact-event mask has one bit per record
    if model.n_records() > 64 {
        return Err(Error::InvalidParameter {
            field: "collision".into(),
            reason: format!("{} contact records, at most 64", model.n_records()),
        });
    }
    Ok(model)
}

/// The robot's non-tip collision shapes (`docs/contact.md`, "Robot collision shapes"): per arm
/// the four links (capsules joint to joint, link 4 to the wrist centre), the palm and the drive
/// wheel (rounded discs normal to the hand axis, at the finger hinges and at `x_c`), the three
/// finger shafts (capsules hinge to tip centre); then the base box.
pub(crate) fn robot_shapes(robot: &Robot, c: &crate::contact::CollisionParams) -> Vec<Shape> {
    let (ap, hp) = (&robot.params.arm, &robot.params.hand);
    let mut shapes = Vec::new();
    for (a, idx) in robot.arms.iter().enumerate() {
        let arm = a as u8 + 1;
        for k in 0..4 {
            let l = ap.link_lengths[k] + if k == 3 { ap.wrist_offset } else { 0.0 };
            let core = Core::Segment { a: Vec3::zeros(), b: Vec3::new(l, 0.0, 0.0) };
            shapes.push(Shape::new(ShapeId::Link { arm, link: k as u8 + 1 }, idx.joint_bodies[k], core, c.link_radius));
        }
        let (r, rp) = (0.5 * c.palm_thickness, c.palm_radius);
        shapes.push(Shape::new(ShapeId::Palm { arm }, idx.palm, Shape::disc_core(Vec3::zeros(), Vec3::x(), rp - r), r));
        let (r, rw) = (0.5 * c.wheel_thickness, hp.r0);
        shapes.push(Shape::new(
            ShapeId::Wheel { arm },
            idx.wheel,
            Shape::disc_core(Vec3::zeros(), Vec3::x(), rw - r),
            r,
        ));
        for (p, &f) in idx.fingers.iter().enumerate() {
            let core = Core::Segment { a: Vec3::zeros(), b: Vec3::new(hp.finger_length, 0.0, 0.0) };
            shapes.push(Shape::new(ShapeId::FingerShaft { arm, finger: p as u8 }, f, core, c.finger_radius));
        }
    }
    let base = robot.model.body_index("base").expect("the base body");
    let half = Vec3::from(robot.params.base.size) * 0.5;
    shapes.push(Shape::new(ShapeId::Base, base, Core::Cuboid { center: Vec3::zeros(), half }, 0.0));
    shapes
}
