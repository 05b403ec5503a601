//! Seeded random trees, inertias and states for cross-checks, benchmarks and fuzzing
//! (spatial_v2's `autoTree`, Pinocchio's `humanoidRandom`). Deterministic for a seed.

use super::{Joint, Model, ModelBuilder};
use crate::math::so3::{axis_angle, quat_to_matrix};
use crate::math::{Mat3, SpatialInertia, Transform, Vec3};

/// A small deterministic PRNG (SplitMix64), so tests need no external crate.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize % n.max(1)
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    /// Random unit vector.
    pub fn unit_vector(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.normal(), self.normal(), self.normal());
            let n = v.norm();
            if n > 1e-6 {
                return v / n;
            }
        }
    }
    /// Random unit quaternion `[w, x, y, z]` (uniform on SO(3)).
    pub fn quaternion(&mut self) -> [f64; 4] {
        loop {
            let q = [self.normal(), self.normal(), self.normal(), self.normal()];
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n > 1e-6 {
                return [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
            }
        }
    }
    /// Random rotation matrix.
    pub fn rotation(&mut self) -> Mat3 {
        quat_to_matrix(&self.quaternion())
    }
    /// Random physically valid inertia: mass in [0.5, 5] kg, centre of mass within 0.3 m,
    /// principal moments satisfying the triangle inequality, random principal axes.
    pub fn inertia(&mut self) -> SpatialInertia {
        let m = self.range(0.5, 5.0);
        let c = Vec3::new(self.range(-0.3, 0.3), self.range(-0.3, 0.3), self.range(-0.3, 0.3));
        // principal moments from a random mass distribution: I1 = b + c, I2 = a + c, I3 = a + b
        let (a, b, cc) = (self.range(0.01, 0.2), self.range(0.01, 0.2), self.range(0.01, 0.2));
        let d = Mat3::from_diagonal(&Vec3::new(b + cc, a + cc, a + b)) * m;
        let r = self.rotation();
        SpatialInertia::from_com(m, c, r * d * r.transpose())
    }
}

/// Joint mix for [`random_tree`].
#[derive(Clone, Copy, Debug)]
pub struct TreeOptions {
    /// Number of bodies, including the base.
    pub bodies: usize,
    /// Whether body 0 has a free joint (floating base) or is fixed to the world.
    pub free_base: bool,
    /// Allow spherical joints.
    pub spherical: bool,
    /// Allow prismatic joints.
    pub prismatic: bool,
    /// Allow fixed joints below the base.
    pub fixed: bool,
}

impl Default for TreeOptions {
    fn default() -> Self {
        TreeOptions { bodies: 12, free_base: true, spherical: true, prismatic: true, fixed: true }
    }
}

/// A random tree: body 0 is the base; each later body picks a random earlier parent (biased
/// towards recent ones so that chains and branches both occur), a random joint type from
/// the allowed mix, a random placement and a random inertia.
pub fn random_tree(seed: u64, opts: TreeOptions) -> Model {
    let mut rng = Rng::new(seed);
    let mut b = ModelBuilder::new(format!("random_tree_{seed}"));
    let base_joint = if opts.free_base { Joint::Free } else { Joint::Fixed };
    let base_inertia = rng.inertia();
    b.add_body("body0", None, "joint0", base_joint, Transform::IDENTITY, base_inertia);
    for i in 1..opts.bodies.max(1) {
        // parent: mostly the previous body (chains), sometimes any earlier one (branches)
        let parent = if rng.uniform() < 0.6 { i - 1 } else { rng.below(i) };
        let mut kinds = vec![0usize, 0, 0];
        if opts.prismatic {
            kinds.push(1);
        }
        if opts.spherical {
            kinds.push(2);
        }
        if opts.fixed {
            kinds.push(3);
        }
        let joint = match kinds[rng.below(kinds.len())] {
            0 => Joint::Revolute { axis: rng.unit_vector() },
            1 => Joint::Prismatic { axis: rng.unit_vector() },
            2 => Joint::Spherical,
            _ => Joint::Fixed,
        };
        let placement = Transform::new(
            axis_angle(&rng.unit_vector(), rng.range(-1.0, 1.0)),
            Vec3::new(rng.range(-0.8, 0.8), rng.range(-0.8, 0.8), rng.range(-0.8, 0.8)),
        );
        let inertia = rng.inertia();
        b.add_body(format!("body{i}"), Some(parent), format!("joint{i}"), joint, placement, inertia);
    }
    b.build().expect("random trees are valid by construction")
}

/// Random configuration: angles and slides in [-1.5, 1.5], random unit quaternions, free-base
/// positions in [-1, 1]^3.
pub fn random_configuration(model: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut q = vec![0.0; model.nq()];
    for (i, b) in model.bodies().iter().enumerate() {
        let qi = &mut q[model.q_range(i)];
        match b.joint {
            Joint::Revolute { .. } | Joint::Prismatic { .. } => qi[0] = rng.range(-1.5, 1.5),
            Joint::Spherical => qi.copy_from_slice(&rng.quaternion()),
            Joint::Fixed => {}
            Joint::Free => {
                for x in qi.iter_mut().take(3) {
                    *x = rng.range(-1.0, 1.0);
                }
                qi[3..7].copy_from_slice(&rng.quaternion());
            }
        }
    }
    q
}

/// Random vector of length `n` with entries in [-scale, scale].
pub fn random_vector(n: usize, scale: f64, rng: &mut Rng) -> Vec<f64> {
    (0..n).map(|_| rng.range(-scale, scale)).collect()
}
