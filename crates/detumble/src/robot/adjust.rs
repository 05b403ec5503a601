//! The motion-adjustment study (paper Sec. 2.4, Fig. 8, Table 3): retreat the tip-circle centre
//! by 0.2 m along the effector axis (a) by deforming the effector alone and (b) by the seven arm
//! joints alone, from the paper's initial configuration.

use super::ik::{solve_dls, IkGoal, IkReport};
use super::Robot;
use crate::dynamics::{forward_kinematics, Data};
use crate::error::{Error, Result};
use crate::math::Vec3;

/// Table 3's initial arm joint angles \[deg\].
pub const TABLE3_Q0_DEG: [f64; 7] = [16.95, 2.28, -37.15, -12.24, -5.07, 8.18, -64.26];

/// Results of both adjustments for arm 1.
#[derive(Clone, Debug)]
pub struct Adjustment {
    /// Retreat distance \[m\].
    pub retreat: f64,
    /// Initial tip-circle centre (geometric centre of the three tips), world \[m\].
    pub center0: Vec3,
    /// Effector axis `X_h` at the start, world.
    pub axis0: Vec3,
    /// Initial drive position \[m\] and finger angle \[rad\].
    pub xc0: f64,
    /// Initial finger angle \[rad\].
    pub theta0: f64,
    /// (a) drive position after the effector-only retreat \[m\].
    pub xc1: f64,
    /// (a) finger angle after it \[rad\].
    pub theta1: f64,
    /// (a) change of the tip-circle radius \[m\].
    pub delta_rc: f64,
    /// (a) tip-circle centre after it, from forward kinematics \[m\].
    pub center_effector: Vec3,
    /// (b) joint changes \[rad\].
    pub delta_q: [f64; 7],
    /// (b) tip-circle centre after it \[m\].
    pub center_arm: Vec3,
    /// (b) solver report.
    pub ik: IkReport,
}

/// Runs Table 3 for arm 1 of `robot`: joints `q0` \[rad\] (both arms), drive `xc0` \[m\], retreat
/// `retreat` \[m\] along `-X_h`.
pub fn table3(robot: &Robot, q0: [f64; 7], xc0: f64, retreat: f64) -> Result<Adjustment> {
    let eff = &robot.effector;
    eff.check_xc(xc0).map_err(|r| Error::InvalidParameter { field: "xc0".into(), reason: r })?;
    let model = &robot.model;
    let mut data = Data::new(model);
    let arm = &robot.arms[0];
    let mut q_tree = vec![0.0; model.nq()];
    let centre = |q_r: &[f64], data: &mut Data, q_tree: &mut Vec<f64>| -> (Vec3, Vec3) {
        model.reduction().expand_q(q_r, q_tree);
        forward_kinematics(model, data, q_tree, None, None);
        let c = arm
            .fingers
            .iter()
            .map(|&f| data.world_from_body[f].act_point(&Vec3::new(eff.finger_length, 0.0, 0.0)))
            .sum::<Vec3>()
            / 3.0;
        (c, data.world_from_body[arm.palm].rot.column(0).into_owned())
    };
    let q_r0 = robot.configuration([q0, q0], [xc0, xc0]);
    let (center0, axis0) = centre(&q_r0, &mut data, &mut q_tree);

    // (a) effector only: the reach shrinks by `retreat`
    let l1 = eff.axial_reach(xc0) - retreat;
    let xc1 = eff.xc_from_reach(l1).ok_or_else(|| Error::InvalidParameter {
        field: "retreat".into(),
        reason: format!("a reach of {l1} m is outside the effector's range"),
    })?;
    let mut q_a = q_r0.clone();
    q_a[arm.coords[7]] = xc1;
    let (center_effector, _) = centre(&q_a, &mut data, &mut q_tree);

    // (b) arm joints only: the same point on the palm moves by -retreat X_h, orientation held
    let palm0 = {
        model.reduction().expand_q(&q_r0, &mut q_tree);
        forward_kinematics(model, &mut data, &q_tree, None, None);
        data.world_from_body[arm.palm]
    };
    let point_body = Vec3::new(eff.axial_reach(xc0), 0.0, 0.0);
    // With the default planar arm (joints 1-4 about z) the wrist centre cannot leave its plane,
    // so a pure retreat along a slightly tilted X_h with the orientation frozen is not exactly
    // reachable: the position is the priority (orientation weight 0.01 m/rad) and the residual
    // hand rotation is reported.
    let goal = IkGoal {
        body: arm.palm,
        point_body,
        position: center0 - axis0 * retreat,
        rotation: Some(palm0.rot),
        rotation_weight: 0.01,
    };
    let mut q_b = q_r0.clone();
    let ik = solve_dls(model, &mut data, &mut q_b, &arm.coords[..7], &arm.dofs[..7], &goal, 1e-4, 1e-10, 500)?;
    let (center_arm, _) = centre(&q_b, &mut data, &mut q_tree);
    let delta_q = std::array::from_fn(|k| q_b[arm.coords[k]] - q_r0[arm.coords[k]]);
    Ok(Adjustment {
        retreat,
        center0,
        axis0,
        xc0,
        theta0: eff.theta(xc0),
        xc1,
        theta1: eff.theta(xc1),
        delta_rc: eff.tip_circle_radius(xc1) - eff.tip_circle_radius(xc0),
        center_effector,
        delta_q,
        center_arm,
        ik,
    })
}
