//! The paper's concrete systems: the deformable three-finger effector and the dual-arm robot.

pub mod effector;
pub mod dual_arm;
pub mod ik;
pub mod adjust;

pub use dual_arm::{Robot, RobotParams};
pub use effector::EffectorGeometry;
