//! The paper as a layer above the simulation (Zhang et al., contact detumbling by a dual-arm
//! space robot): its kinematic studies (the target's motion envelope, Sec. 2.1; the Table 3
//! motion adjustment, Sec. 2.4), its values (Table 3, Table 5), its claims checked against our
//! runs, and `detumble paper`'s studies (the four runs, their metric window, the tables).
//!
//! Nothing below this layer (`sim`, `robot`, ...) uses it: the simulation knows no paper values
//! except the initial arm pose ([`table3::TABLE3_Q0_DEG`], owned by `robot::adjust`).

pub mod envelope;
pub mod table3;
pub mod table5;
pub mod claims;
pub mod studies;

pub use claims::{paper_claims, Claim};
pub use studies::{figure_window, Outcome, RunObserver, StudyRun, METRIC_WINDOW, RUNS};
