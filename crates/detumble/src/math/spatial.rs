//! Spatial motion and force vectors (RBDA §2.2-2.9) and their cross operators.

use super::{Vec3, Vec6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Spatial motion vector (twist or spatial acceleration) in some frame `F`, about `F`'s origin.
///
/// `ang` is the angular part [rad/s or rad/s^2], `lin` the linear velocity (or spatial
/// acceleration) of the point of the body at `F`'s origin [m/s or m/s^2].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Angular part, expressed in the frame of the vector [rad/s].
    pub ang: Vec3,
    /// Linear part at the frame origin, expressed in the frame of the vector [m/s].
    pub lin: Vec3,
}

/// Spatial force vector (wrench or momentum) in some frame `F`, about `F`'s origin.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// Moment about the frame origin, expressed in the frame of the vector [N m].
    pub ang: Vec3,
    /// Force, expressed in the frame of the vector \[N\].
    pub lin: Vec3,
}

macro_rules! spatial_common {
    ($t:ident) => {
        impl $t {
            /// The zero vector.
            pub const ZERO: $t = $t { ang: Vec3::new(0.0, 0.0, 0.0), lin: Vec3::new(0.0, 0.0, 0.0) };

            /// Builds a vector from its angular and linear parts.
            #[inline]
            pub fn new(ang: Vec3, lin: Vec3) -> Self {
                Self { ang, lin }
            }

            /// The `[ang; lin]` 6-vector.
            #[inline]
            pub fn to_vector(&self) -> Vec6 {
                Vec6::new(self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z)
            }

            /// Builds from an `[ang; lin]` 6-vector.
            #[inline]
            pub fn from_vector(v: &Vec6) -> Self {
                Self { ang: Vec3::new(v[0], v[1], v[2]), lin: Vec3::new(v[3], v[4], v[5]) }
            }

            /// Builds from a slice of 6 values in `[ang; lin]` order.
            #[inline]
            pub fn from_slice(v: &[f64]) -> Self {
                Self { ang: Vec3::new(v[0], v[1], v[2]), lin: Vec3::new(v[3], v[4], v[5]) }
            }

            /// Writes the `[ang; lin]` components into a slice of length 6.
            #[inline]
            pub fn write_to(&self, out: &mut [f64]) {
                out[..3].copy_from_slice(self.ang.as_slice());
                out[3..6].copy_from_slice(self.lin.as_slice());
            }

            /// Largest absolute component.
            #[inline]
            pub fn amax(&self) -> f64 {
                self.ang.amax().max(self.lin.amax())
            }
        }

        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t { ang: self.ang + o.ang, lin: self.lin + o.lin }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t { ang: self.ang - o.ang, lin: self.lin - o.lin }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.ang += o.ang;
                self.lin += o.lin;
            }
        }
        impl SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.ang -= o.ang;
                self.lin -= o.lin;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t { ang: -self.ang, lin: -self.lin }
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                $t { ang: self.ang * s, lin: self.lin * s }
            }
        }
    };
}
spatial_common!(Motion);
spatial_common!(Force);

impl Motion {
    /// Motion cross product `self x m` (RBDA eq. 2.31, `crm(self) * m`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { ang: self.ang.cross(&m.ang), lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang) }
    }

    /// Force cross product `self x* f` (RBDA eq. 2.32, `crf(self) * f`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin), lin: self.ang.cross(&f.lin) }
    }

    /// Power pairing `<self, f>` = f . m \[W\].
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    /// Linear velocity of the point `p` (same frame as `self`): `lin + ang x p`.
    #[inline]
    pub fn velocity_at(&self, p: &Vec3) -> Vec3 {
        self.lin + self.ang.cross(p)
    }
}

impl Force {
    /// Power pairing `<m, self>` \[W\].
    #[inline]
    pub fn dot(&self, m: &Motion) -> f64 {
        m.dot(self)
    }

    /// Wrench of a pure force `f` applied at point `p` (both in this vector's frame).
    #[inline]
    pub fn from_point_force(p: &Vec3, f: &Vec3) -> Force {
        Force { ang: p.cross(f), lin: *f }
    }
}
