//! Second-order jets `(x, x_dot, x_ddot)`: values carried with their first two time
//! derivatives through arithmetic and elementary functions, so references computed from a
//! smooth input get exact rates by the chain rule.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value with its first and second time derivatives.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Jet {
    /// Value.
    pub v: f64,
    /// First time derivative.
    pub d: f64,
    /// Second time derivative.
    pub dd: f64,
}

impl Jet {
    /// A jet from its parts.
    pub const fn new(v: f64, d: f64, dd: f64) -> Self {
        Jet { v, d, dd }
    }
    /// A constant.
    pub const fn constant(v: f64) -> Self {
        Jet { v, d: 0.0, dd: 0.0 }
    }
    /// `sqrt(x)`.
    pub fn sqrt(self) -> Jet {
        let s = self.v.sqrt();
        let d = self.d / (2.0 * s);
        Jet { v: s, d, dd: (self.dd - 2.0 * d * d) / (2.0 * s) }
    }
    /// `asin(x)`.
    pub fn asin(self) -> Jet {
        let w = 1.0 - self.v * self.v;
        let rs = 1.0 / w.sqrt();
        Jet { v: self.v.asin(), d: self.d * rs, dd: self.dd * rs + self.v * self.d * self.d * rs / w }
    }
    /// `atan2(y, x)`.
    pub fn atan2(y: Jet, x: Jet) -> Jet {
        let n = x.v * y.d - y.v * x.d;
        let nd = x.v * y.dd - y.v * x.dd;
        let den = x.v * x.v + y.v * y.v;
        let dend = 2.0 * (x.v * x.d + y.v * y.d);
        Jet { v: y.v.atan2(x.v), d: n / den, dd: (nd * den - n * dend) / (den * den) }
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet { v: self.v + o.v, d: self.d + o.d, dd: self.dd + o.dd }
    }
}
impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet { v: self.v - o.v, d: self.d - o.d, dd: self.dd - o.dd }
    }
}
impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet { v: -self.v, d: -self.d, dd: -self.dd }
    }
}
impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        Jet { v: self.v * o.v, d: self.d * o.v + self.v * o.d, dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd }
    }
}
impl Mul<f64> for Jet {
    type Output = Jet;
    fn mul(self, s: f64) -> Jet {
        Jet { v: self.v * s, d: self.d * s, dd: self.dd * s }
    }
}
impl Div for Jet {
    type Output = Jet;
    fn div(self, o: Jet) -> Jet {
        let q = self.v / o.v;
        let qd = (self.d - q * o.d) / o.v;
        Jet { v: q, d: qd, dd: (self.dd - 2.0 * qd * o.d - q * o.dd) / o.v }
    }
}

/// A 3-vector of jets.
pub type JetVec3 = [Jet; 3];
/// A 3 x 3 matrix of jets, row-major.
pub type JetMat3 = [[Jet; 3]; 3];

/// Cross product.
pub fn cross(a: &JetVec3, b: &JetVec3) -> JetVec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Dot product.
pub fn dot(a: &JetVec3, b: &JetVec3) -> Jet {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a b` for a jet matrix `a` and a constant matrix `b` (no products of derivatives).
pub fn matmul_const(a: &JetMat3, b: &crate::math::Mat3) -> JetMat3 {
    let mut c = [[Jet::default(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[(0, j)] + a[i][1] * b[(1, j)] + a[i][2] * b[(2, j)];
        }
    }
    c
}

/// The minimal rotation taking unit vector `a` to unit vector `b`:
/// `S = 1 + [v x] + [v x]^2 / (1 + c)` with `v = a x b`, `c = a . b` (undefined for `b = -a`).
pub fn minimal_rotation(a: &JetVec3, b: &JetVec3) -> JetMat3 {
    let v = cross(a, b);
    let c = dot(a, b);
    let k = Jet::constant(1.0) / (Jet::constant(1.0) + c);
    // [v x]^2 written out: each entry is the one non-zero product (two on the diagonal) of
    // the 3 x 3 product, in the same order, so the result is that of the matrix product
    let vx2 = [
        [-v[2] * v[2] + v[1] * -v[1], v[1] * v[0], -v[2] * -v[0]],
        [-v[0] * -v[1], v[2] * -v[2] + -v[0] * v[0], v[2] * v[1]],
        [v[0] * v[2], -v[1] * -v[2], -v[1] * v[1] + v[0] * -v[0]],
    ];
    let vx = [[Jet::default(), -v[2], v[1]], [v[2], Jet::default(), -v[0]], [-v[1], v[0], Jet::default()]];
    let mut s = [[Jet::default(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            s[i][j] = vx[i][j] + vx2[i][j] * k;
        }
        s[i][i] = s[i][i] + Jet::constant(1.0);
    }
    s
}
