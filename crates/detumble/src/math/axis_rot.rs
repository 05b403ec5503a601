//! Rotations about a coordinate axis, the joint rotations of most robots: products with them
//! skip the matrix's zeros and ones (Pinocchio's `JointRevoluteX/Y/Z` specializations). The
//! rotation matrix itself is kept; [`AxisRot`] only says which of its entries can be non-zero,
//! so each function equals the general product it replaces.

use super::{Force, Mat3, Motion, Transform, Vec3};

/// Sparsity of a rotation matrix: general, or about the x, y or z axis (either sign: the
/// sine's sign is read from the matrix).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AxisRot {
    /// Any rotation.
    #[default]
    General,
    /// `[[1, 0, 0], [0, c, -s], [0, s, c]]`.
    X,
    /// `[[c, 0, s], [0, 1, 0], [-s, 0, c]]`.
    Y,
    /// `[[c, -s, 0], [s, c, 0], [0, 0, 1]]`.
    Z,
}

impl AxisRot {
    /// The sparsity of a revolute joint's rotation about the unit `axis` (body frame).
    pub fn of_axis(axis: &Vec3) -> AxisRot {
        if axis.x == 0.0 && axis.y == 0.0 && axis.z.abs() == 1.0 {
            AxisRot::Z
        } else if axis.x == 0.0 && axis.z == 0.0 && axis.y.abs() == 1.0 {
            AxisRot::Y
        } else if axis.y == 0.0 && axis.z == 0.0 && axis.x.abs() == 1.0 {
            AxisRot::X
        } else {
            AxisRot::General
        }
    }

    /// `r v` for a rotation `r` of this sparsity.
    #[inline(always)]
    pub fn mul(self, r: &Mat3, v: &Vec3) -> Vec3 {
        match self {
            AxisRot::General => r * v,
            AxisRot::X => {
                let (c, s) = (r[(1, 1)], r[(2, 1)]);
                Vec3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z)
            }
            AxisRot::Y => {
                let (c, s) = (r[(0, 0)], r[(0, 2)]);
                Vec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
            }
            AxisRot::Z => {
                let (c, s) = (r[(0, 0)], r[(1, 0)]);
                Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
            }
        }
    }

    /// `r^T v` for a rotation `r` of this sparsity.
    #[inline(always)]
    pub fn tr_mul(self, r: &Mat3, v: &Vec3) -> Vec3 {
        match self {
            AxisRot::General => r.tr_mul(v),
            AxisRot::X => {
                let (c, s) = (r[(1, 1)], r[(2, 1)]);
                Vec3::new(v.x, c * v.y + s * v.z, -s * v.y + c * v.z)
            }
            AxisRot::Y => {
                let (c, s) = (r[(0, 0)], r[(0, 2)]);
                Vec3::new(c * v.x - s * v.z, v.y, s * v.x + c * v.z)
            }
            AxisRot::Z => {
                let (c, s) = (r[(0, 0)], r[(1, 0)]);
                Vec3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
            }
        }
    }

    /// `a r` for any `a` and a rotation `r` of this sparsity.
    #[inline(always)]
    pub fn left_mul(self, a: &Mat3, r: &Mat3) -> Mat3 {
        let col = |k: usize| a.column(k).into_owned();
        match self {
            AxisRot::General => a * r,
            AxisRot::X => {
                let (c, s) = (r[(1, 1)], r[(2, 1)]);
                let (a1, a2) = (col(1), col(2));
                Mat3::from_columns(&[col(0), a1 * c + a2 * s, a2 * c - a1 * s])
            }
            AxisRot::Y => {
                let (c, s) = (r[(0, 0)], r[(0, 2)]);
                let (a0, a2) = (col(0), col(2));
                Mat3::from_columns(&[a0 * c - a2 * s, col(1), a0 * s + a2 * c])
            }
            AxisRot::Z => {
                let (c, s) = (r[(0, 0)], r[(1, 0)]);
                let (a0, a1) = (col(0), col(1));
                Mat3::from_columns(&[a0 * c + a1 * s, a1 * c - a0 * s, col(2)])
            }
        }
    }
}

impl Transform {
    /// [`Transform::compose`] for an `other` whose rotation has sparsity `k`.
    #[inline(always)]
    pub fn compose_axis(&self, other: &Transform, k: AxisRot) -> Transform {
        Transform { rot: k.left_mul(&self.rot, &other.rot), trans: self.trans + self.rot * other.trans }
    }

    /// [`Transform::act_inv_motion`] for a rotation of sparsity `k`.
    #[inline(always)]
    pub fn act_inv_motion_axis(&self, m: &Motion, k: AxisRot) -> Motion {
        Motion { ang: k.tr_mul(&self.rot, &m.ang), lin: k.tr_mul(&self.rot, &(m.lin - self.trans.cross(&m.ang))) }
    }

    /// [`Transform::act_force`] for a rotation of sparsity `k`.
    #[inline(always)]
    pub fn act_force_axis(&self, f: &Force, k: AxisRot) -> Force {
        let lin = k.mul(&self.rot, &f.lin);
        Force { ang: k.mul(&self.rot, &f.ang) + self.trans.cross(&lin), lin }
    }
}

/// Rotation about the coordinate axis `K` (0 x, 1 y, 2 z) by its cosine `c` and sine `s`, for
/// passes specialized at compile time: each product touches only the plane `(I, J)` of
/// `I = K + 1`, `J = K + 2` (mod 3), as [`AxisRot`] does at run time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planar<const K: usize> {
    /// Cosine of the angle.
    pub c: f64,
    /// Sine of the angle (the axis sign folded in).
    pub s: f64,
}

impl<const K: usize> Planar<K> {
    const I: usize = (K + 1) % 3;
    const J: usize = (K + 2) % 3;

    /// The rotation of a revolute joint about `sign * e_K` by `angle` \[rad\].
    #[inline(always)]
    pub fn of_angle(angle: f64, sign: f64) -> Self {
        let (s, c) = super::sincos::sin_cos(angle);
        Planar { c, s: s * sign }
    }

    /// Reads the cosine and sine back from a rotation matrix of this sparsity.
    #[inline(always)]
    pub fn of_matrix(r: &Mat3) -> Self {
        Planar { c: r[(Self::I, Self::I)], s: r[(Self::J, Self::I)] }
    }

    /// The 3 x 3 matrix.
    #[inline(always)]
    pub fn matrix(&self) -> Mat3 {
        let mut m = Mat3::identity();
        m[(Self::I, Self::I)] = self.c;
        m[(Self::I, Self::J)] = -self.s;
        m[(Self::J, Self::I)] = self.s;
        m[(Self::J, Self::J)] = self.c;
        m
    }

    /// `r v`.
    #[inline(always)]
    pub fn mul(&self, v: &Vec3) -> Vec3 {
        let (i, j) = (v[Self::I], v[Self::J]);
        let mut o = *v;
        o[Self::I] = self.c * i - self.s * j;
        o[Self::J] = self.s * i + self.c * j;
        o
    }

    /// `r^T v`.
    #[inline(always)]
    pub fn tr_mul(&self, v: &Vec3) -> Vec3 {
        let (i, j) = (v[Self::I], v[Self::J]);
        let mut o = *v;
        o[Self::I] = self.c * i + self.s * j;
        o[Self::J] = self.c * j - self.s * i;
        o
    }

    /// `a r` for any `a`.
    #[inline(always)]
    pub fn left_mul(&self, a: &Mat3) -> Mat3 {
        let (ai, aj) = (a.column(Self::I).into_owned(), a.column(Self::J).into_owned());
        let mut o = *a;
        o.set_column(Self::I, &(ai * self.c + aj * self.s));
        o.set_column(Self::J, &(aj * self.c - ai * self.s));
        o
    }

    /// `r m r^T` for any `m` (a 3 x 3 block of a spatial operator turned by the rotation).
    #[inline(always)]
    pub fn congruence(&self, m: &Mat3) -> Mat3 {
        let rm = Mat3::from_columns(&[
            self.mul(&m.column(0).into_owned()),
            self.mul(&m.column(1).into_owned()),
            self.mul(&m.column(2).into_owned()),
        ]);
        // (r m) r^T: columns I and J mix
        let (ci, cj) = (rm.column(Self::I).into_owned(), rm.column(Self::J).into_owned());
        let mut o = rm;
        o.set_column(Self::I, &(ci * self.c - cj * self.s));
        o.set_column(Self::J, &(ci * self.s + cj * self.c));
        o
    }

    /// `x cross e_K` for any `x` (the cross product with the rotation axis).
    #[inline(always)]
    pub fn cross_axis(x: &Vec3) -> Vec3 {
        let mut o = Vec3::zeros();
        o[Self::I] = x[Self::J];
        o[Self::J] = -x[Self::I];
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every specialized product against the general one, for both signs of each axis and
    /// angles in all four quadrants: equal to within a few ulps (the sums skip the zero terms).
    #[test]
    fn the_specialized_products_are_the_general_ones() {
        let a = Mat3::new(0.3, -1.2, 0.7, 2.1, 0.4, -0.9, -0.5, 1.6, 0.8);
        let v = Vec3::new(0.37, -1.91, 2.53);
        let m = Motion::new(Vec3::new(-0.4, 1.1, 0.25), Vec3::new(2.0, -0.3, 0.9));
        let f = Force::new(Vec3::new(0.6, -2.2, 1.4), Vec3::new(-1.3, 0.45, 0.05));
        let p = Transform::new(a, Vec3::new(0.2, -0.7, 1.3));
        let close =
            |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(x, y)| (x - y).abs() <= 4.0 * f64::EPSILON * (1.0 + y.abs()));
        let mut checked = 0;
        for axis in [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y(), Vec3::z(), -Vec3::z(), Vec3::new(0.6, 0.0, 0.8)] {
            let k = AxisRot::of_axis(&axis);
            assert_eq!(k == AxisRot::General, axis.x != 0.0 && axis.z != 0.0);
            for q in [0.3, 2.0, -2.5, -0.8] {
                let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q).into_inner();
                let x = Transform::new(r, Vec3::new(0.5, 0.1, -0.2));
                assert!(close(k.mul(&r, &v).as_slice(), (r * v).as_slice()));
                assert!(close(k.tr_mul(&r, &v).as_slice(), r.tr_mul(&v).as_slice()));
                assert!(close(k.left_mul(&a, &r).as_slice(), (a * r).as_slice()));
                let c = p.compose_axis(&x, k);
                let g = p.compose(&x);
                assert!(close(c.rot.as_slice(), g.rot.as_slice()) && close(c.trans.as_slice(), g.trans.as_slice()));
                assert!(close(
                    x.act_inv_motion_axis(&m, k).to_vector().as_slice(),
                    x.act_inv_motion(&m).to_vector().as_slice()
                ));
                assert!(close(x.act_force_axis(&f, k).to_vector().as_slice(), x.act_force(&f).to_vector().as_slice()));
                checked += 1;
            }
        }
        assert_eq!(checked, 28);
    }

    /// The compile-time planar products against the general ones, both signs of each axis, all
    /// four quadrants: equal to a few ulps, and the matrix equal to the joint's.
    #[test]
    fn the_planar_products_are_the_general_ones() {
        fn check<const K: usize>(a: &Mat3, v: &Vec3) -> usize {
            let close = |x: &[f64], y: &[f64]| {
                x.iter().zip(y).all(|(x, y)| (x - y).abs() <= 4.0 * f64::EPSILON * (1.0 + y.abs()))
            };
            let mut n = 0;
            for sign in [1.0, -1.0] {
                let mut axis = Vec3::zeros();
                axis[K] = sign;
                for q in [0.3, 2.0, -2.5, -0.8] {
                    let p = Planar::<K>::of_angle(q, sign);
                    let r = p.matrix();
                    let exact = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q);
                    assert!(close(r.as_slice(), exact.matrix().as_slice()));
                    assert_eq!(Planar::<K>::of_matrix(&r), p);
                    assert!(close(p.mul(v).as_slice(), (r * v).as_slice()));
                    assert!(close(p.tr_mul(v).as_slice(), r.tr_mul(v).as_slice()));
                    assert!(close(p.left_mul(a).as_slice(), (a * r).as_slice()));
                    assert!(close(p.congruence(a).as_slice(), (r * a * r.transpose()).as_slice()));
                    let mut e = Vec3::zeros();
                    e[K] = 1.0;
                    assert_eq!(Planar::<K>::cross_axis(v), v.cross(&e));
                    n += 1;
                }
            }
            n
        }
        let a = Mat3::new(0.3, -1.2, 0.7, 2.1, 0.4, -0.9, -0.5, 1.6, 0.8);
        let v = Vec3::new(0.37, -1.91, 2.53);
        assert_eq!(check::<0>(&a, &v) + check::<1>(&a, &v) + check::<2>(&a, &v), 24);
    }
}
