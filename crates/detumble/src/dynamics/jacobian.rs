//! Body and point Jacobians (RBDA §4.7, Pinocchio's `getJointJacobian`).

use super::Data;
use crate::math::{Motion, Vec3};
use crate::model::Model;
use nalgebra::DMatrix;

/// Frame in which a body Jacobian is expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// World axes, about the world origin: `J v` is the body twist as seen at the world origin.
    World,
    /// Body axes, about the body origin: `J v` is the body twist in the body frame.
    Local,
}

/// The `6 x nv` Jacobian of body `body` (rows `[ang; lin]`), from placements already computed
/// by [`super::forward_kinematics`] (or any algorithm that writes `world_from_body`). Columns of
/// joints that do not move the body are zero.
pub fn body_jacobian(model: &Model, data: &Data, body: usize, frame: Frame, out: &mut DMatrix<f64>) {
    debug_assert_eq!(out.nrows(), 6);
    debug_assert_eq!(out.ncols(), model.nv());
    out.fill(0.0);
    let bodies = model.bodies();
    let world_from_target = &data.world_from_body[body];
    let mut j = Some(body);
    while let Some(jj) = j {
        let b = &bodies[jj];
        for k in 0..b.joint.nv() {
            let col_world = data.world_from_body[jj].act_motion(&b.joint.subspace_column(k));
            let col = match frame {
                Frame::World => col_world,
                Frame::Local => world_from_target.act_inv_motion(&col_world),
            };
            col.write_to(out.column_mut(model.v_index(jj) + k).as_mut_slice());
        }
        j = b.parent;
    }
}

/// The `3 x nv` Jacobian of the world-frame linear velocity of a point fixed on `body`, given
/// by its body-frame coordinates `point_body` \[m\]. Needs placements as for [`body_jacobian`].
pub fn point_jacobian(model: &Model, data: &Data, body: usize, point_body: &Vec3, out: &mut DMatrix<f64>) {
    debug_assert_eq!(out.nrows(), 3);
    debug_assert_eq!(out.ncols(), model.nv());
    out.fill(0.0);
    let p = data.world_from_body[body].act_point(point_body);
    let bodies = model.bodies();
    let mut j = Some(body);
    while let Some(jj) = j {
        let b = &bodies[jj];
        for k in 0..b.joint.nv() {
            let col: Motion = data.world_from_body[jj].act_motion(&b.joint.subspace_column(k));
            let vel = col.velocity_at(&p);
            out.column_mut(model.v_index(jj) + k).copy_from(&vel);
        }
        j = b.parent;
    }
}
