//! Forward dynamics of one free rigid body: the Newton-Euler equations in body coordinates
//! (RBDA §2.15), `f = I a + v x* I v`, with the body's spatial inertia inverted once. For a
//! one-body tree with a free root joint this is what [`super::aba()`] computes, without its
//! per-call 6 x 6 factorization.

use crate::math::{Force, Mat6, Motion, SpatialInertia, Vec6};
use crate::model::{Joint, Model};

/// A free body's constants: its spatial inertia (body frame, about the body origin), its
/// inverse, and the world-frame gravity.
#[derive(Clone, Debug)]
pub struct FreeBody {
    inertia: SpatialInertia,
    inertia_inv: Mat6,
    gravity: crate::math::Vec3,
}

impl FreeBody {
    /// The constants of a model that is one body on a free joint with the identity placement;
    /// `None` for any other model (or a singular inertia).
    pub fn of(model: &Model) -> Option<FreeBody> {
        let [body] = model.bodies() else { return None };
        if body.joint != Joint::Free || body.parent.is_some() || body.placement != crate::math::Transform::IDENTITY {
            return None;
        }
        let inertia_inv = body.inertia.to_matrix().cholesky()?.inverse();
        Some(FreeBody { inertia: body.inertia, inertia_inv, gravity: model.gravity() })
    }

    /// Body acceleration `[alpha; a]` (body frame [rad/s^2, m/s^2], the free joint's `dv/dt`) at
    /// configuration `q = [x y z qw qx qy qz]` and body twist `v = [omega; v]` under the
    /// world-frame force `f` (about the world origin).
    pub fn acceleration(&self, q: &[f64; 7], v: &[f64; 6], f: &Force) -> [f64; 6] {
        let world_from_body = Joint::Free.transform(q);
        let vb = Motion::from_slice(v);
        let f_body = world_from_body.act_inv_force(f);
        let rhs = f_body - vb.cross_force(&self.inertia.mul_motion(&vb));
        let mut a: Vec6 = self.inertia_inv * rhs.to_vector();
        // gravity: the body's acceleration without the `-g` that RNEA puts at the root
        let g = world_from_body.rot.transpose() * self.gravity;
        for k in 0..3 {
            a[3 + k] += g[k];
        }
        std::array::from_fn(|k| a[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{aba, Data};
    use crate::math::{Mat3, Vec3};
    use crate::model::ModelBuilder;

    #[test]
    fn matches_aba_on_random_states() {
        // a 500 kg box-like body with an off-centre COM under gravity; ABA is the reference,
        // agreement to 1e-12 relative (both solve the same 6 x 6 system, different round-off)
        let inertia = SpatialInertia::from_com(
            500.0,
            Vec3::new(0.1, -0.05, 0.02),
            Mat3::new(80.0, 1.0, -2.0, 1.0, 90.0, 0.5, -2.0, 0.5, 70.0),
        );
        let mut b = ModelBuilder::new("free").gravity(Vec3::new(0.0, 0.0, -9.81));
        b.add_body("b", None, "j", Joint::Free, crate::math::Transform::IDENTITY, inertia);
        let model = b.build().unwrap();
        let fb = FreeBody::of(&model).unwrap();
        let mut data = Data::new(&model);
        let mut s = 0.3f64;
        let mut rnd = || {
            s = (s * 9301.0 + 49297.0) % 233280.0;
            s / 233280.0 - 0.5
        };
        for _ in 0..20 {
            let quat: [f64; 4] = std::array::from_fn(|_| rnd());
            let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
            let q = [rnd(), rnd(), rnd(), quat[0] / n, quat[1] / n, quat[2] / n, quat[3] / n];
            let v: [f64; 6] = std::array::from_fn(|_| 2.0 * rnd());
            let f = Force::new(Vec3::new(rnd(), rnd(), rnd()) * 100.0, Vec3::new(rnd(), rnd(), rnd()) * 100.0);
            let a_ref = aba(&model, &mut data, &q, &v, &[0.0; 6], Some(std::slice::from_ref(&f))).clone();
            let a = fb.acceleration(&q, &v, &f);
            let scale = a_ref.amax().max(1.0);
            for k in 0..6 {
                assert!((a[k] - a_ref[k]).abs() < 1e-12 * scale, "component {k}: {} vs {}", a[k], a_ref[k]);
            }
        }
    }
}
