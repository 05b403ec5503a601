//! Shared helpers for the integration tests.
#![allow(dead_code)]

use detumble::model::random::{random_tree, TreeOptions};
use detumble::model::urdf::{parse_urdf, RootJoint};
use detumble::Model;

/// The 28-coordinate representative dual-arm tree (23 moving bodies + free base).
pub fn dual_arm() -> Model {
    let text = include_str!("../../../../models/dual_arm.urdf");
    parse_urdf(text, RootJoint::Free).expect("dual_arm.urdf parses")
}

/// The seeded random trees of the cross-checks: 24 trees of 2 to 40 bodies, mixed joints,
/// half with a free base.
pub fn random_trees() -> Vec<Model> {
    (0..24u64)
        .map(|seed| {
            let bodies = 2 + (seed as usize * 37) % 39;
            random_tree(seed, TreeOptions { bodies, free_base: seed % 2 == 0, ..Default::default() })
        })
        .collect()
}

/// Max-norm relative error `|a - b|_inf / max(|b|_inf, floor)`.
pub fn rel_err(a: &[f64], b: &[f64], floor: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let d = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let s = b.iter().map(|x| x.abs()).fold(0.0, f64::max).max(floor);
    d / s
}
