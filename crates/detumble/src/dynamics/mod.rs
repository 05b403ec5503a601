//! Rigid-body dynamics algorithms, one per file, written against a preallocated [`Data`].
//!
//! | function | writes in `Data` |
//! |---|---|
//! | [`forward_kinematics`] | `parent_from_body`, `world_from_body`, `v`, `a` |
//! | [`rnea`](fn@rnea) | kinematics + `f`, `tau` |
//! | [`kinematics::joint_placements`] | `parent_from_body` of the bodies below a parent |
//! | [`crba`](fn@crba) | `parent_from_body` of the bodies below a parent, `ic`, `mass_matrix` |
//! | [`crba_upper`] | the same, `mass_matrix` on and above the diagonal only (Pinocchio's `crba`) |
//! | [`aba`](fn@aba) | kinematics + `ia`, `pa`, `c`, `ddq` |
//! | [`forward_dynamics_crba`] | `rnea` + `crba_upper` + `bias`, `chol`, `ddq` |
//! | [`reduced_dynamics`] | tree quantities + `mass_matrix_r`, `bias_r` |
//!
//! External forces `f_ext` are given per body as spatial forces **in world coordinates, about
//! the world origin** (so a force `F` at world point `p` is `Force { ang: p x F, lin: F }`).

/// Calls `$call` with `$o` the translation of `$link`'s placement as an
/// [`crate::math::Offset`]: along a coordinate axis when [`crate::model::Link::along`] says
/// so, else the vector.
macro_rules! by_offset {
    ($link:expr, $o:ident, $call:expr) => {
        match $link.along {
            Some(0) => {
                let $o = &$crate::math::Along::<0>($link.trans[0]);
                $call
            }
            Some(1) => {
                let $o = &$crate::math::Along::<1>($link.trans[1]);
                $call
            }
            Some(2) => {
                let $o = &$crate::math::Along::<2>($link.trans[2]);
                $call
            }
            _ => {
                let $o = &$link.trans;
                $call
            }
        }
    };
}

pub mod data;
pub mod kinematics;
pub mod rnea;
pub mod crba;
pub mod cholesky;
pub mod forward;
pub mod aba;
pub mod free_body;
pub mod jacobian;
pub mod momentum;
pub mod reduced;
pub mod rk4;

pub use aba::aba;
pub use crba::{crba, crba_upper, fill_lower_triangle};
pub use data::Data;
pub use forward::forward_dynamics_crba;
pub use free_body::FreeBody;
pub use jacobian::{body_jacobian, point_jacobian, Frame};
pub use kinematics::forward_kinematics;
pub use momentum::{center_of_mass, kinetic_energy, momentum};
pub use reduced::{
    reduced_dynamics, reduced_dynamics_on_kinematics, reduced_forward_dynamics, reduced_inverse_dynamics_on_kinematics,
    reduced_mass_matrix_on_kinematics,
};
pub use rk4::Rk4;
pub use rnea::{rnea, rnea_on_kinematics};
