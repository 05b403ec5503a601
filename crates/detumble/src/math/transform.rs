//! Rigid transforms acting on spatial vectors (Plücker transforms, RBDA §2.8).

use super::{skew, Force, Mat3, Mat6, Motion, Vec3};

/// Rigid transform `a_from_b`: maps coordinates expressed in frame `b` into frame `a`.
///
/// `rot` is the rotation matrix `R_ab` (columns: `b`'s axes in `a`), `trans` the position
/// of `b`'s origin expressed in `a` \[m\]. A point maps as `p_a = rot * p_b + trans`.
/// This is Pinocchio's `SE3` (`aMb`); RBDA's `X` from `a` to `b` is `act_inv` here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation `R_ab` (coordinates in `b` to coordinates in `a`).
    pub rot: Mat3,
    /// Origin of `b` expressed in `a` \[m\].
    pub trans: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform =
        Transform { rot: Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), trans: Vec3::new(0.0, 0.0, 0.0) };

    /// Builds from rotation and translation.
    #[inline]
    pub fn new(rot: Mat3, trans: Vec3) -> Self {
        Self { rot, trans }
    }

    /// Pure translation by `trans` \[m\].
    #[inline]
    pub fn from_translation(trans: Vec3) -> Self {
        Self { rot: Mat3::identity(), trans }
    }

    /// Pure rotation.
    #[inline]
    pub fn from_rotation(rot: Mat3) -> Self {
        Self { rot, trans: Vec3::zeros() }
    }

    /// Composition `self * other`: (`a_from_b`) * (`b_from_c`) = `a_from_c`.
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform { rot: self.rot * other.rot, trans: self.trans + self.rot * other.trans }
    }

    /// Inverse: `b_from_a`.
    #[inline]
    pub fn inverse(&self) -> Transform {
        let rt = self.rot.transpose();
        Transform { rot: rt, trans: -(rt * self.trans) }
    }

    /// `self.inverse() * other` without forming the inverse.
    #[inline]
    pub fn inv_compose(&self, other: &Transform) -> Transform {
        let rt = self.rot.transpose();
        Transform { rot: rt * other.rot, trans: rt * (other.trans - self.trans) }
    }

    /// Maps a point from `b` to `a` \[m\].
    #[inline]
    pub fn act_point(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.trans
    }

    /// Maps a point from `a` to `b` \[m\].
    #[inline]
    pub fn act_inv_point(&self, p: &Vec3) -> Vec3 {
        self.rot.tr_mul(&(p - self.trans))
    }

    /// Motion expressed in `b` to motion expressed in `a` (about `a`'s origin).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion { ang, lin: self.rot * m.lin + self.trans.cross(&ang) }
    }

    /// Motion expressed in `a` to motion expressed in `b`.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        Motion { ang: self.rot.tr_mul(&m.ang), lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))) }
    }

    /// Force expressed in `b` to force expressed in `a` (moment about `a`'s origin).
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force { ang: self.rot * f.ang + self.trans.cross(&lin), lin }
    }

    /// Force expressed in `a` to force expressed in `b`.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        Force { ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))), lin: self.rot.tr_mul(&f.lin) }
    }

    /// 6 x 6 matrix of `act_motion` in `[ang; lin]` order.
    pub fn motion_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(skew(&self.trans) * self.rot));
        x
    }

    /// 6 x 6 matrix of `act_force` in `[ang; lin]` order (the inverse transpose of
    /// [`Transform::motion_matrix`]).
    pub fn force_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(skew(&self.trans) * self.rot));
        x
    }

    /// [`Transform::act_mat6`] for a rotation about the coordinate axis `K` (cosine and sine
    /// in `r`): the three blocks turn by congruences that touch one plane.
    #[inline]
    pub fn act_mat6_planar<const K: usize>(&self, r: &super::Planar<K>, i_b: &Mat6) -> Mat6 {
        Self::act_mat6_planar_by(r, &self.trans, i_b)
    }

    /// [`Transform::act_mat6_planar`] for the transform `(r, trans)`, the translation as an
    /// [`Offset`](super::Offset) (along one axis, the shift skips the zero products).
    #[inline]
    pub fn act_mat6_planar_by<const K: usize>(r: &super::Planar<K>, trans: &impl super::Offset, i_b: &Mat6) -> Mat6 {
        let a = i_b.fixed_view::<3, 3>(0, 0).into_owned();
        let b = i_b.fixed_view::<3, 3>(0, 3).into_owned();
        let c = i_b.fixed_view::<3, 3>(3, 3).into_owned();
        Self::shift_blocks(trans, &r.congruence(&a), &r.congruence(&b), &r.congruence(&c))
    }

    /// The blocks of a symmetric spatial operator rotated into `a`'s axes, moved to `a`'s
    /// origin `trans` away (the second half of RBDA eq. 2.66, `P = [trans x]`).
    #[inline(always)]
    fn shift_blocks(trans: &impl super::Offset, ar: &Mat3, br: &Mat3, cr: &Mat3) -> Mat6 {
        // products with P = [trans x] as cross products (P has six non-zeros), and
        // (P C) P = -(P (P C)^T)^T since P^T = -P
        let cross_cols = |m: &Mat3| {
            Mat3::from_columns(&[
                trans.cross(&m.column(0).into_owned()),
                trans.cross(&m.column(1).into_owned()),
                trans.cross(&m.column(2).into_owned()),
            ])
        };
        let pbt = cross_cols(&br.transpose());
        let pc = cross_cols(cr);
        let pcp = -cross_cols(&pc.transpose()).transpose();
        let b_new = br + pc;
        let a_new = ar + pbt + pbt.transpose() - pcp;
        let mut out = Mat6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a_new);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b_new);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b_new.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(cr);
        out
    }

    /// [`Transform::act_mat6`] for a transform whose rotation is the identity (a pure
    /// translation by `trans`): only the shift of the reference point.
    #[inline]
    pub fn act_mat6_translation(&self, i_b: &Mat6) -> Mat6 {
        let a = i_b.fixed_view::<3, 3>(0, 0).into_owned();
        let b = i_b.fixed_view::<3, 3>(0, 3).into_owned();
        let c = i_b.fixed_view::<3, 3>(3, 3).into_owned();
        Self::shift_blocks(&self.trans, &a, &b, &c)
    }

    /// Expresses a general symmetric 6 x 6 spatial operator (e.g. an articulated-body
    /// inertia) given in `b` in frame `a`: `Xf * I * Xm^-1` (RBDA eq. 2.66).
    pub fn act_mat6(&self, i_b: &Mat6) -> Mat6 {
        let r = &self.rot;
        let a = i_b.fixed_view::<3, 3>(0, 0);
        let b = i_b.fixed_view::<3, 3>(0, 3);
        let c = i_b.fixed_view::<3, 3>(3, 3);
        // rotate the three blocks
        let ar = r * a * r.transpose();
        let br = r * b * r.transpose();
        let cr = r * c * r.transpose();
        // shift the reference point by trans
        Self::shift_blocks(&self.trans, &ar, &br, &cr)
    }
}

impl std::ops::Mul for Transform {
    type Output = Transform;
    #[inline]
    fn mul(self, o: Transform) -> Transform {
        self.compose(&o)
    }
}
