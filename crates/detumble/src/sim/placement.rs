//! The initial placement: the arms at the pre-contact pose, by inverse kinematics from
//! Table 3's configuration (palm on the face normal, hand axis into the face).

use super::Scenario;
use crate::dynamics::{forward_kinematics, Data};
use crate::error::{Error, Result};
use crate::math::{Mat3, Transform, Vec3};
use crate::robot::ik::{solve_dls, IkGoal};
use crate::robot::Robot;
use crate::target::Target;

/// The target's pose at t = 0 (`world_from_target`).
pub(crate) fn target_pose0(target: &Target) -> Transform {
    let mut d = Data::new(&target.model);
    forward_kinematics(&target.model, &mut d, &target.q0, None, None);
    d.world_from_body[0]
}

/// The robot's reduced configuration at the pre-contact pose: Table 3's joint angles, then
/// each arm's joints 1-7 by IK so that its palm faces its contact face at the standoff
/// (`rdata`: a workspace for the robot's model). Fails when a pose is unreachable.
pub(crate) fn initial_configuration(
    scenario: &Scenario,
    robot: &Robot,
    target: &Target,
    world_from_target0: &Transform,
    rdata: &mut Data,
) -> Result<Vec<f64>> {
    let eff = &robot.effector;
    let model = &robot.model;
    let red = model.reduction();
    let plan = scenario.effector;
    let xc0 = if plan.deformable { plan.xc_initial } else { plan.xc_desired };
    let q0 = crate::robot::adjust::TABLE3_Q0_DEG.map(f64::to_radians);
    let mut q = robot.configuration([q0, q0], [xc0, xc0]);
    let mut q_tree = vec![0.0; model.nq()];
    for (a, arm) in robot.arms.iter().enumerate() {
        let patch = target.patch(a, world_from_target0, &target.v0);
        let (n_face, face_center) = (patch.normal, patch.point);
        // the undeformable effector starts as far from the face as the deformable one (its
        // tips at the reach of x_c = xc_initial) and approaches with the arm
        let approach =
            if plan.deformable { 0.0 } else { eff.axial_reach(plan.xc_desired) - eff.axial_reach(plan.xc_initial) };
        let reach = eff.axial_reach(plan.xc_desired) + eff.tip_radius + plan.standoff + approach;
        red.expand_q(&q, &mut q_tree);
        forward_kinematics(model, rdata, &q_tree, None, None);
        let r_now = rdata.world_from_body[arm.palm].rot;
        let x_now: Vec3 = r_now.column(0).into_owned();
        let goal_rot = rotation_between(&x_now, &(-n_face)) * r_now;
        let goal = IkGoal {
            body: arm.palm,
            point_body: Vec3::zeros(),
            position: face_center + n_face * reach,
            rotation: Some(goal_rot),
            rotation_weight: 1.0,
        };
        let rep = solve_dls(model, rdata, &mut q, &arm.coords[..7], &arm.dofs[..7], &goal, 1e-3, 1e-10, 500)?;
        if rep.position_error > 1e-6 || rep.rotation_error > 1e-6 {
            return Err(Error::InvalidParameter {
                field: format!("initial placement of arm {}", a + 1),
                reason: format!(
                    "unreachable: position error {:.2e} m, orientation error {:.2e} rad",
                    rep.position_error, rep.rotation_error
                ),
            });
        }
    }
    Ok(q)
}

/// The minimal rotation taking unit vector `a` to unit vector `b`.
fn rotation_between(a: &Vec3, b: &Vec3) -> Mat3 {
    let v = a.cross(b);
    let c = a.dot(b);
    let vx = crate::math::skew(&v);
    Mat3::identity() + vx + vx * vx / (1.0 + c)
}
