//! Reproducible random numbers for dispersions: each case gets its own generator, seeded from
//! the sweep's seed and the case id, so that any case can be drawn again alone (Slurm array
//! tasks, `--case K`) and the draws do not depend on how many workers ran or in which order.
//!
//! The generator is xoshiro256** (Blackman and Vigna, 2018) seeded through SplitMix64, as its
//! authors recommend; normals by the Box-Muller transform; directions uniform on the sphere from
//! normalized Gaussian triples. Written here (a few lines) so that the sequence is fixed by this
//! file and not by a dependency's version.

/// SplitMix64: one step of the seeding generator (Steele, Lea and Flood, 2014).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A xoshiro256** generator.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// The generator of case `case` of a sweep with seed `seed`.
    pub fn for_case(seed: u64, case: u64) -> Rng {
        // mix the two words through SplitMix64 so that neighbouring ids give unrelated streams
        let mut c = case;
        let mut sm = seed ^ splitmix64(&mut c);
        Rng { s: std::array::from_fn(|_| splitmix64(&mut sm)) }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform on `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on `(0, 1]` (safe under a logarithm).
    fn uniform_open0(&mut self) -> f64 {
        1.0 - self.uniform()
    }

    /// Standard normal (Box-Muller; one of the pair is used, so that every draw consumes the
    /// same number of words).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform_open0(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A direction uniform on the unit sphere.
    pub fn unit_vector(&mut self) -> [f64; 3] {
        loop {
            let v = [self.normal(), self.normal(), self.normal()];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            // a Gaussian triple this short has probability ~1e-30; draw again rather than divide
            if n > 1e-12 {
                return v.map(|x| x / n);
            }
        }
    }
    /// A direction uniform (in solid angle) on the cap of half-angle `half` \[rad\] about
    /// `axis` (nonzero; its frame): `cos` of the angle to the axis uniform on `[cos half, 1]`,
    /// the azimuth uniform.
    pub fn unit_vector_in_cone(&mut self, axis: [f64; 3], half: f64) -> [f64; 3] {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let a = axis.map(|x| x / n);
        let c = 1.0 - self.uniform() * (1.0 - half.cos());
        let s = (1.0 - c * c).max(0.0).sqrt();
        let phi = std::f64::consts::TAU * self.uniform();
        // an orthonormal pair (e1, e2) perpendicular to the axis
        let pick = if a[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let cross = |u: [f64; 3], v: [f64; 3]| {
            [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        };
        let e1 = cross(a, pick);
        let m = (e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]).sqrt();
        let e1 = e1.map(|x| x / m);
        let e2 = cross(a, e1);
        std::array::from_fn(|k| c * a[k] + s * (phi.cos() * e1[k] + phi.sin() * e2[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_matches_the_reference_sequence() {
        // reference outputs of xoshiro256** from the state {1, 2, 3, 4} (the authors' C code)
        let mut r = Rng { s: [1, 2, 3, 4] };
        let expected = [11520u64, 0, 1509978240, 1215971899390074240];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn cone_directions_fill_their_cap_uniformly() {
        // 100,000 draws on the 40 deg cap about (1, 2, 2)/3: every one inside it (to round-off),
        // cos of the angle to the axis uniform on [cos 40 deg, 1] (mean (1 + cos 40 deg) / 2,
        // standard error 0.0002; bound 0.001, about 5 of them) and the azimuth balanced (each
        // component of the mean perpendicular part is 0; standard error about 0.001, bound 0.01)
        let mut r = Rng::for_case(3, 11);
        let (axis, half) = ([1.0, 2.0, 2.0], 40f64.to_radians());
        let a = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
        let n = 100_000;
        let (mut sc, mut sp) = (0.0, [0.0; 3]);
        for _ in 0..n {
            let v = r.unit_vector_in_cone(axis, half);
            assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-12);
            let c = v[0] * a[0] + v[1] * a[1] + v[2] * a[2];
            assert!(c >= half.cos() - 1e-12, "outside the cap: cos {c}");
            sc += c;
            for k in 0..3 {
                sp[k] += v[k] - c * a[k];
            }
        }
        let nf = n as f64;
        assert!((sc / nf - (1.0 + half.cos()) / 2.0).abs() < 0.001, "mean cos {}", sc / nf);
        for p in sp {
            assert!((p / nf).abs() < 0.01, "perpendicular mean {}", p / nf);
        }
    }

    #[test]
    fn moments_of_the_distributions() {
        // 200,000 draws: standard errors of the mean ~ 0.0013 (uniform) and 0.0022 (normal);
        // the bounds below are ~5 standard errors
        let mut r = Rng::for_case(7, 3);
        let n = 200_000;
        let (mut su, mut sn, mut sn2) = (0.0, 0.0, 0.0);
        let mut sv = [0.0; 3];
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            su += u;
            let g = r.normal();
            sn += g;
            sn2 += g * g;
            let v = r.unit_vector();
            assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-12);
            for k in 0..3 {
                sv[k] += v[k];
            }
        }
        let nf = n as f64;
        assert!((su / nf - 0.5).abs() < 0.0033, "uniform mean {}", su / nf);
        assert!((sn / nf).abs() < 0.011, "normal mean {}", sn / nf);
        assert!((sn2 / nf - 1.0).abs() < 0.016, "normal variance {}", sn2 / nf);
        // a uniform direction has mean 0 and per-axis standard deviation 1/sqrt(3)
        for s in sv {
            assert!((s / nf).abs() < 0.0065, "direction mean {}", s / nf);
        }
    }

    #[test]
    fn cases_have_their_own_reproducible_streams() {
        let a: Vec<u64> = (0..4).map(|_| Rng::for_case(1, 5).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]), "same case, same stream");
        let b = Rng::for_case(1, 6).next_u64();
        let c = Rng::for_case(2, 5).next_u64();
        assert_ne!(a[0], b);
        assert_ne!(a[0], c);
    }
}
