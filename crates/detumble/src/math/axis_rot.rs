//! Rotations about a coordinate axis, the joint rotations of most robots: products with them
//! skip the matrix's zeros and ones (Pinocchio's `JointRevoluteX/Y/Z` specializations), the axis
//! fixed at compile time ([`Planar`]) so that a pass specialized for it has no branch inside.

use super::{Force, Mat3, Motion, Vec3};

/// The coordinate axis `K` (0 x, 1 y, 2 z) and the sign of a unit `axis` that is exactly
/// `+-e_K`, or `None` for any other axis.
pub fn coordinate_axis(axis: &Vec3) -> Option<(usize, f64)> {
    (0..3).find(|&k| axis[k].abs() == 1.0 && (0..3).all(|j| j == k || axis[j] == 0.0)).map(|k| (k, axis[k]))
}

/// Rotation about the coordinate axis `K` (0 x, 1 y, 2 z) by its cosine `c` and sine `s`, for
/// passes specialized at compile time: each product touches only the plane `(I, J)` of
/// `I = K + 1`, `J = K + 2` (mod 3).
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

    /// `X^-1 m`: a motion in the parent's frame expressed in the body's, for
    /// `parent_from_body = (r, trans)`.
    #[inline(always)]
    pub fn inv_motion(&self, trans: &impl Offset, m: &Motion) -> Motion {
        Motion::new(self.tr_mul(&m.ang), self.tr_mul(&(m.lin - trans.cross(&m.ang))))
    }

    /// `X f`: a force in the body's frame expressed in the parent's, for
    /// `parent_from_body = (r, trans)`.
    #[inline(always)]
    pub fn force_to_parent(&self, trans: &impl Offset, f: &Force) -> Force {
        let lin = self.mul(&f.lin);
        Force::new(self.mul(&f.ang) + trans.cross(&lin), lin)
    }

    /// `m x (w e_K)`: the velocity product of a twist `m` with a joint rate `w` about `e_K`.
    #[inline(always)]
    pub fn cross_rate(m: &Motion, w: f64) -> Motion {
        Motion::new(Self::cross_axis(&m.ang) * w, Self::cross_axis(&m.lin) * w)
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

/// A placement's translation `p` \[m\] as the products `p x v` take it: any vector, or a
/// distance along a coordinate axis ([`Along`]), whose products skip the zeros.
pub trait Offset {
    /// `p x v`.
    fn cross(&self, v: &Vec3) -> Vec3;
    /// `r p`, the offset in the axes that `r` turns it into.
    fn turned(&self, r: &Mat3) -> Vec3;
}

impl Offset for Vec3 {
    #[inline(always)]
    fn cross(&self, v: &Vec3) -> Vec3 {
        Vec3::cross(self, v)
    }
    #[inline(always)]
    fn turned(&self, r: &Mat3) -> Vec3 {
        r * self
    }
}

/// The translation `d e_A` \[m\] along the coordinate axis `A` (0 x, 1 y, 2 z): `p x v` is
/// `d (e_A x v)`, two products (the general cross product less its zero products, so the two
/// agree exactly up to the sign of a zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Along<const A: usize>(pub f64);

impl<const A: usize> Offset for Along<A> {
    #[inline(always)]
    fn cross(&self, v: &Vec3) -> Vec3 {
        let (i, j) = ((A + 1) % 3, (A + 2) % 3);
        let mut o = Vec3::zeros();
        o[i] = -(self.0 * v[j]);
        o[j] = self.0 * v[i];
        o
    }
    #[inline(always)]
    fn turned(&self, r: &Mat3) -> Vec3 {
        r.column(A) * self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
                    let x = crate::math::Transform::new(r, Vec3::new(0.5, 0.1, -0.2));
                    let m = Motion::new(*v, Vec3::new(2.0, -0.3, 0.9));
                    let f = Force::new(*v, Vec3::new(-1.3, 0.45, 0.05));
                    assert!(close(
                        p.inv_motion(&x.trans, &m).to_vector().as_slice(),
                        x.act_inv_motion(&m).to_vector().as_slice()
                    ));
                    assert!(close(
                        p.force_to_parent(&x.trans, &f).to_vector().as_slice(),
                        x.act_force(&f).to_vector().as_slice()
                    ));
                    let vj = Motion::new(e * 0.7, Vec3::zeros());
                    assert!(close(
                        Planar::<K>::cross_rate(&m, 0.7).to_vector().as_slice(),
                        m.cross_motion(&vj).to_vector().as_slice()
                    ));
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
