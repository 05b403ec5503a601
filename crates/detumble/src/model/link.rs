//! The per-body data that the dynamics passes read in their loops ([`Link`]), and how they
//! specialize each joint ([`LinkKind`]), decided once when the model is built.

use super::{Body, Joint};
use crate::math::Vec3;

/// How the dynamics passes specialize a body's joint, decided once at build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkKind {
    /// Revolute about `sign * e_axis` (`axis` 0, 1 or 2 for x, y, z) behind a translation-only
    /// placement: `parent_from_body = (R_axis(sign q), placement translation)`.
    RevAxis {
        /// Index of the coordinate axis (0 x, 1 y, 2 z).
        axis: usize,
        /// Sign of the axis, +1 or -1.
        sign: f64,
    },
    /// Any other joint or placement: the general `placement * X_J(q)`.
    General,
}

/// The hot per-body data of the dynamics passes, flat in body order (Pinocchio keeps the same
/// per-joint indices in its `JointModel`s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// Parent body index (`None` for a root).
    pub parent: Option<usize>,
    /// First configuration coordinate of the joint.
    pub q: usize,
    /// First velocity coordinate (DOF) of the joint.
    pub v: usize,
    /// Number of DOFs of the joint.
    pub nv: usize,
    /// One past the last DOF of the subtree rooted at this body (its DOFs are `v..v_end`,
    /// contiguous in the depth-first order).
    pub v_end: usize,
    /// Joint specialization.
    pub kind: LinkKind,
    /// Translation of the placement, parent body frame \[m\].
    pub trans: Vec3,
    /// For a [`LinkKind::RevAxis`] link whose placement translation lies along one coordinate
    /// axis (zero in the other two components, as most arm links' offsets are), that axis (0
    /// x, 1 y, 2 z): the shifts by it skip the zero products. `None` otherwise.
    pub along: Option<usize>,
    /// Whether a child other than the next body (`i + 1`) hangs from this body: backward
    /// passes that hand a body's result straight to the next one must gather such children's
    /// in memory.
    pub side_children: bool,
    /// Whether `parent_from_body` never rotates (a prismatic or fixed joint behind a
    /// translation-only placement): the two frames keep their axes.
    pub fixed_axes: bool,
}

impl Link {
    pub(super) fn new(body: &Body, q: usize, v: usize, translation_only: bool) -> Link {
        let kind = match body.joint {
            Joint::Revolute { axis } if translation_only => match crate::math::coordinate_axis(&axis) {
                Some((axis, sign)) => LinkKind::RevAxis { axis, sign },
                None => LinkKind::General,
            },
            _ => LinkKind::General,
        };
        let trans = body.placement.trans;
        let zeros = |a: usize| (0..3).all(|b| b == a || trans[b] == 0.0);
        let along = match kind {
            LinkKind::RevAxis { .. } => (0..3).find(|&a| zeros(a)),
            LinkKind::General => None,
        };
        let fixed_axes = translation_only && matches!(body.joint, Joint::Prismatic { .. } | Joint::Fixed);
        // (`v_end` and `side_children` are set by the model once it knows the subtrees)
        Link {
            parent: body.parent,
            q,
            v,
            nv: body.joint.nv(),
            v_end: v,
            kind,
            trans,
            along,
            side_children: false,
            fixed_axes,
        }
    }
}
