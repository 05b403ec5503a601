//! Spatial algebra on nalgebra fixed-size types (RBDA ch. 2).
//!
//! Spatial vectors are stored with named parts, `ang` and `lin`; where a 6-vector is
//! unavoidable the order is `[ang; lin]` (Featherstone). Transforms follow Pinocchio's SE(3)
//! semantics: `a_from_b` maps coordinates expressed in frame `b` to frame `a`.

pub mod sincos;
pub mod so3;
pub mod spatial;
pub mod transform;
pub mod axis_rot;
pub mod inertia;

pub use axis_rot::{coordinate_axis, Along, Offset, Planar};
pub use inertia::SpatialInertia;
pub use spatial::{Force, Motion};
pub use transform::Transform;

/// 3-vector of `f64`.
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3 x 3 matrix of `f64`.
pub type Mat3 = nalgebra::Matrix3<f64>;
/// 6 x 6 matrix of `f64`, spatial operators in `[ang; lin]` block order.
pub type Mat6 = nalgebra::Matrix6<f64>;
/// 6-vector of `f64` in `[ang; lin]` order.
pub type Vec6 = nalgebra::Vector6<f64>;

/// Skew-symmetric cross-product matrix: `skew(a) * b == a.cross(&b)`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
