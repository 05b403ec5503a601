//! Configuration-space operations on the tree's manifold (R^n x SO(3) x SE(3) pieces), and
//! input checks.

use crate::error::{Error, Result};
use crate::model::{Joint, Model};

/// Neutral configuration (zero angles, identity quaternions), length `nq`.
pub fn neutral(model: &Model) -> Vec<f64> {
    let mut q = vec![0.0; model.nq()];
    for (i, b) in model.bodies().iter().enumerate() {
        b.joint.neutral(&mut q[model.q_range(i)]);
    }
    q
}

/// `out = q (+) v dt`: moves from `q` with constant joint velocity `v` for `dt` seconds along
/// each joint's exponential map.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    let mut vd = [0.0; 6];
    for (i, b) in model.bodies().iter().enumerate() {
        let vr = model.v_range(i);
        let n = vr.len();
        for k in 0..n {
            vd[k] = v[vr.start + k] * dt;
        }
        b.joint.integrate(&q[model.q_range(i)], &vd[..n], &mut out[model.q_range(i)]);
    }
}

/// `out = q1 (-) q0`: the joint velocity that moves `q0` to `q1` in unit time.
pub fn difference(model: &Model, q0: &[f64], q1: &[f64], out: &mut [f64]) {
    for (i, b) in model.bodies().iter().enumerate() {
        b.joint.difference(&q0[model.q_range(i)], &q1[model.q_range(i)], &mut out[model.v_range(i)]);
    }
}

/// Time derivative of the configuration coordinates, `dq/dt` (length `nq`), for velocity `v`.
pub fn configuration_rate(model: &Model, q: &[f64], v: &[f64], qdot: &mut [f64]) {
    for (i, b) in model.bodies().iter().enumerate() {
        b.joint.configuration_rate(&q[model.q_range(i)], &v[model.v_range(i)], &mut qdot[model.q_range(i)]);
    }
}

/// Renormalizes every quaternion in `q`.
pub fn normalize(model: &Model, q: &mut [f64]) {
    for (i, b) in model.bodies().iter().enumerate() {
        b.joint.normalize(&mut q[model.q_range(i)]);
    }
}

/// Checks that `values` has `expected` finite entries; `quantity` names it in the error.
pub fn check_vector(quantity: &str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(Error::DimensionMismatch { quantity: quantity.into(), expected, found: values.len() });
    }
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(Error::NonFinite { quantity: quantity.into(), index, value });
    }
    Ok(())
}

/// Checks a tree configuration: length `nq`, finite, and unit quaternions (to 1e-6).
pub fn check_configuration(model: &Model, quantity: &str, q: &[f64]) -> Result<()> {
    check_vector(quantity, q, model.nq())?;
    for (i, b) in model.bodies().iter().enumerate() {
        let start = match b.joint {
            Joint::Spherical => model.q_index(i),
            Joint::Free => model.q_index(i) + 3,
            _ => continue,
        };
        let norm = q[start..start + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(Error::NotUnitQuaternion {
                quantity: quantity.into(),
                index: start,
                joint: b.joint_name.clone(),
                norm,
            });
        }
    }
    Ok(())
}
