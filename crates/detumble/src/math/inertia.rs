//! Rigid-body spatial inertia (RBDA §2.13), stored compactly about the frame origin.

use super::{skew, Force, Mat3, Mat6, Motion, Planar, Transform, Vec3};

/// Spatial inertia of a rigid body expressed in some frame `F`, about `F`'s origin.
///
/// Stored as the mass, the first mass moment `h = m c` and the rotational inertia about the
/// origin `i_o = I_c - m [c x]^2`; the 6 x 6 form is `[[i_o, [h x]], [[h x]^T, m 1]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    /// Mass \[kg\].
    pub mass: f64,
    /// First mass moment `m c` in frame `F` [kg m].
    pub h: Vec3,
    /// Rotational inertia about `F`'s origin, in `F`'s axes [kg m^2].
    pub i_o: Mat3,
}

impl Default for SpatialInertia {
    fn default() -> Self {
        Self::ZERO
    }
}

impl SpatialInertia {
    /// The zero (massless) inertia.
    pub const ZERO: SpatialInertia = SpatialInertia {
        mass: 0.0,
        h: Vec3::new(0.0, 0.0, 0.0),
        i_o: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass \[kg\], centre of mass `com` in `F` \[m\] and rotational inertia about the centre
    /// of mass in `F`'s axes [kg m^2] (`mcI` in spatial_v2).
    pub fn from_com(mass: f64, com: Vec3, inertia_com: Mat3) -> Self {
        let cx = skew(&com);
        Self { mass, h: com * mass, i_o: inertia_com - cx * cx * mass }
    }

    /// Centre of mass in `F` \[m\] (zero for a massless body).
    pub fn com(&self) -> Vec3 {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vec3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass, in `F`'s axes [kg m^2].
    pub fn inertia_com(&self) -> Mat3 {
        if self.mass > 0.0 {
            let c = self.h / self.mass;
            let cx = skew(&c);
            self.i_o + cx * cx * self.mass
        } else {
            self.i_o
        }
    }

    /// Momentum `I v` of a body moving with twist `v` (both in `F`).
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force { ang: self.i_o * v.ang + self.h.cross(&v.lin), lin: v.lin * self.mass - self.h.cross(&v.ang) }
    }

    /// The same inertia expressed in frame `a`, given `a_from_f` (RBDA eq. 2.66 for rigid bodies).
    #[inline]
    pub fn transformed(&self, a_from_f: &Transform) -> SpatialInertia {
        let r = &a_from_f.rot;
        let p = &a_from_f.trans;
        let hr = r * self.h;
        let irot = r * self.i_o * r.transpose();
        // [h x][p x] + [p x][h x] = p h^T + h p^T - 2 (h.p) 1 and [p x]^2 = p p^T - |p|^2 1
        let hp = hr.dot(p);
        let cross_terms = p * hr.transpose() + hr * p.transpose() + p * p.transpose() * self.mass;
        let mut i_o = irot - cross_terms;
        let diag = 2.0 * hp + self.mass * p.norm_squared();
        i_o[(0, 0)] += diag;
        i_o[(1, 1)] += diag;
        i_o[(2, 2)] += diag;
        SpatialInertia { mass: self.mass, h: hr + p * self.mass, i_o }
    }

    /// The same inertia in axes rotated by `rot` (`a_from_f` a pure rotation).
    #[inline]
    pub fn rotated(&self, rot: &Mat3) -> SpatialInertia {
        // r i r^T is symmetric: its six distinct entries, rows of (r i) against rows of r
        let ri = rot * self.i_o;
        let e = |a: usize, b: usize| ri[(a, 0)] * rot[(b, 0)] + ri[(a, 1)] * rot[(b, 1)] + ri[(a, 2)] * rot[(b, 2)];
        let (xx, yy, zz, xy, xz, yz) = (e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2));
        SpatialInertia { mass: self.mass, h: rot * self.h, i_o: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) }
    }

    /// The same inertia in axes turned by the rotation `r` about the coordinate axis `K`
    /// ([`SpatialInertia::rotated`] by `r`'s matrix, the same products less its zeros and ones,
    /// so the two agree exactly): the congruence touches the plane `(I, J)` only, five
    /// distinct entries of `i_o` and two of `h`.
    #[inline]
    pub fn rotated_planar<const K: usize>(&self, r: &Planar<K>) -> SpatialInertia {
        let (i, j) = ((K + 1) % 3, (K + 2) % 3);
        let (c, s) = (r.c, r.s);
        let o = &self.i_o;
        // rows I and J of r i_o (row K is i_o's own)
        let ro = |b: usize| (c * o[(i, b)] - s * o[(j, b)], s * o[(i, b)] + c * o[(j, b)]);
        let ((ri_i, rj_i), (ri_j, rj_j), (ri_k, rj_k)) = (ro(i), ro(j), ro(K));
        // then (r i_o) r^T, each off-diagonal entry from the row of its lower index as
        // `rotated` takes it
        let nii = c * ri_i - s * ri_j;
        let njj = s * rj_i + c * rj_j;
        let nij = if i < j { s * ri_i + c * ri_j } else { c * rj_i - s * rj_j };
        let nik = if i < K { ri_k } else { c * o[(K, i)] - s * o[(K, j)] };
        let njk = if j < K { rj_k } else { s * o[(K, i)] + c * o[(K, j)] };
        let mut out = Mat3::zeros();
        out[(K, K)] = o[(K, K)];
        out[(i, i)] = nii;
        out[(j, j)] = njj;
        (out[(i, j)], out[(j, i)]) = (nij, nij);
        (out[(i, K)], out[(K, i)]) = (nik, nik);
        (out[(j, K)], out[(K, j)]) = (njk, njk);
        SpatialInertia { mass: self.mass, h: r.mul(&self.h), i_o: out }
    }

    /// The same inertia about a point at `-d` in this frame's axes (`a_from_f` a pure
    /// translation by `d`: the frame's origin sits at `d` in `a`).
    #[inline]
    pub fn translated(&self, d: &Vec3) -> SpatialInertia {
        // with g = h + m d (the new first moment): d h^T + h d^T + m d d^T = d g^T + h d^T,
        // symmetric, and 2 h.d + m |d|^2 = d.(h + g); six distinct entries
        let (h, g) = (&self.h, self.h + d * self.mass);
        let diag = d.dot(&(h + g));
        let o = &self.i_o;
        let e = |a: usize, b: usize| o[(a, b)] - (d[a] * g[b] + h[a] * d[b]);
        let (xx, yy, zz) = (e(0, 0) + diag, e(1, 1) + diag, e(2, 2) + diag);
        let (xy, xz, yz) = (e(0, 1), e(0, 2), e(1, 2));
        SpatialInertia { mass: self.mass, h: g, i_o: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) }
    }

    /// [`SpatialInertia::translated`] by `d = dist e_A` \[m\], a translation along the
    /// coordinate axis `A`: the same sums less their zero products, so the two agree exactly
    /// (up to the sign of a zero).
    #[inline(always)]
    pub fn translated_along<const A: usize>(&self, dist: f64) -> SpatialInertia {
        let (i, j) = ((A + 1) % 3, (A + 2) % 3);
        let (h, o) = (&self.h, &self.i_o);
        let ga = h[A] + dist * self.mass;
        let diag = dist * (h[A] + ga);
        // e(a, b) = o(a, b) - (d_a g_b + h_a d_b): only row and column A are corrected, each
        // off-diagonal entry as the general form takes it (from the row of its lower index)
        let off = |b: usize| if A < b { o[(A, b)] - dist * h[b] } else { o[(b, A)] - h[b] * dist };
        let (ai, aj) = (off(i), off(j));
        let mut i_o = Mat3::zeros();
        i_o[(A, A)] = o[(A, A)] - (dist * ga + h[A] * dist) + diag;
        i_o[(i, i)] = o[(i, i)] + diag;
        i_o[(j, j)] = o[(j, j)] + diag;
        (i_o[(A, i)], i_o[(i, A)]) = (ai, ai);
        (i_o[(A, j)], i_o[(j, A)]) = (aj, aj);
        let ij = if i < j { o[(i, j)] } else { o[(j, i)] };
        (i_o[(i, j)], i_o[(j, i)]) = (ij, ij);
        let mut g = *h;
        g[A] = ga;
        SpatialInertia { mass: self.mass, h: g, i_o }
    }

    /// The 6 x 6 matrix in `[ang; lin]` order.
    #[inline]
    pub fn to_matrix(&self) -> Mat6 {
        let (o, [x, y, z], m) = (&self.i_o, [self.h.x, self.h.y, self.h.z], self.mass);
        // column-major: [[i_o, [h x]], [[h x]^T, m 1]], [h x] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
        Mat6::from_column_slice(&[
            o[(0, 0)],
            o[(1, 0)],
            o[(2, 0)],
            0.0,
            -z,
            y, //
            o[(0, 1)],
            o[(1, 1)],
            o[(2, 1)],
            z,
            0.0,
            -x, //
            o[(0, 2)],
            o[(1, 2)],
            o[(2, 2)],
            -y,
            x,
            0.0, //
            0.0,
            z,
            -y,
            m,
            0.0,
            0.0, //
            -z,
            0.0,
            x,
            0.0,
            m,
            0.0, //
            y,
            -x,
            0.0,
            0.0,
            0.0,
            m,
        ])
    }

    /// Kinetic energy of a body moving with twist `v` \[J\].
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }

    /// Checks physical consistency: finite, mass >= 0, symmetric inertia at the centre of mass
    /// with non-negative principal moments that satisfy the triangle inequalities.
    /// Returns a description of the first violation.
    pub fn check_physical(&self) -> Result<(), String> {
        if !self.mass.is_finite() || self.h.iter().any(|x| !x.is_finite()) || self.i_o.iter().any(|x| !x.is_finite()) {
            return Err("inertia has a non-finite entry".into());
        }
        if self.mass < 0.0 {
            return Err(format!("negative mass {} kg", self.mass));
        }
        let ic = self.inertia_com();
        let scale = ic.amax().max(1e-300);
        let asym = (ic - ic.transpose()).amax();
        if asym > 1e-9 * scale {
            return Err(format!("rotational inertia is not symmetric (asymmetry {asym:e})"));
        }
        let eig = nalgebra::SymmetricEigen::new(ic).eigenvalues;
        let tol = 1e-9 * scale;
        let mut e = [eig[0], eig[1], eig[2]];
        e.sort_by(f64::total_cmp);
        if e[0] < -tol {
            return Err(format!("principal moment {:e} kg m^2 is negative", e[0]));
        }
        if e[0] + e[1] < e[2] - tol {
            return Err(format!(
                "principal moments {:e}, {:e}, {:e} kg m^2 violate the triangle inequality",
                e[0], e[1], e[2]
            ));
        }
        Ok(())
    }
}

impl std::ops::Add for SpatialInertia {
    type Output = SpatialInertia;
    #[inline]
    fn add(self, o: SpatialInertia) -> SpatialInertia {
        SpatialInertia { mass: self.mass + o.mass, h: self.h + o.h, i_o: self.i_o + o.i_o }
    }
}

impl std::ops::AddAssign for SpatialInertia {
    #[inline]
    fn add_assign(&mut self, o: SpatialInertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.i_o += o.i_o;
    }
}
