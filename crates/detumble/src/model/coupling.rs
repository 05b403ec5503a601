//! Coupled coordinates: several tree joints driven by one generalized coordinate through a
//! nonlinear map `q_tree = g(q)`.
//!
//! A [`Coupling`] makes the coordinate of a 1-DOF *follower* joint a function of the coordinate
//! `x` of a 1-DOF *driver* joint: `q_f = g(x)`. The reduced coordinates are the tree
//! coordinates without the followers'. With `G = d q_tree / d q_r` (exact, from `g'`) and the
//! velocity-product term `gamma = Gdot v_r` (from `g'' xdot^2`):
//!
//! ```text
//! v_tree = G v_r,   a_tree = G a_r + gamma,
//! M_r = G^T M G,    h_r = G^T (h + M gamma) = G^T RNEA(q, G v_r, gamma),
//! tau_r = G^T tau_tree   (actuation and external forces alike).
//! ```
//!
//! The paper's effector (eq. 4, corrected) is `theta = atan(R0 / x_c)`: three finger hinges
//! follow the drive slider through [`CouplingFn::Atan`].

use super::Model;
use crate::error::{Error, Result};

/// The map from a driver coordinate `x` to a follower coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CouplingFn {
    /// `q_f = multiplier * x + offset` (URDF `<mimic>`).
    Linear {
        /// Slope [follower unit / driver unit].
        multiplier: f64,
        /// Offset [follower unit].
        offset: f64,
    },
    /// `q_f = multiplier * atan2(r0, x) + offset`, i.e. `multiplier * atan(r0 / x) + offset` for
    /// `x > 0` (the deformable effector's finger angle, paper eq. 4).
    Atan {
        /// Wheel radius `R0` \[m\] (same unit as `x`).
        r0: f64,
        /// Gain on the angle [-].
        multiplier: f64,
        /// Offset \[rad\].
        offset: f64,
    },
}

impl CouplingFn {
    /// `(g(x), g'(x), g''(x))`.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        match *self {
            CouplingFn::Linear { multiplier, offset } => (multiplier * x + offset, multiplier, 0.0),
            CouplingFn::Atan { r0, multiplier, offset } => {
                let d = x * x + r0 * r0;
                (multiplier * r0.atan2(x) + offset, -multiplier * r0 / d, 2.0 * multiplier * r0 * x / (d * d))
            }
        }
    }

    /// `(g'(x), g''(x))` without evaluating `g`.
    #[inline]
    pub fn slopes(&self, x: f64) -> (f64, f64) {
        match *self {
            CouplingFn::Linear { multiplier, .. } => (multiplier, 0.0),
            CouplingFn::Atan { r0, multiplier, .. } => {
                let d = x * x + r0 * r0;
                (-multiplier * r0 / d, 2.0 * multiplier * r0 * x / (d * d))
            }
        }
    }

    fn check(&self) -> std::result::Result<(), String> {
        match *self {
            CouplingFn::Linear { multiplier, offset } => {
                if !multiplier.is_finite() || !offset.is_finite() {
                    return Err("multiplier and offset must be finite".into());
                }
            }
            CouplingFn::Atan { r0, multiplier, offset } => {
                if !(r0.is_finite() && r0 > 0.0) {
                    return Err(format!("r0 must be positive and finite, got {r0}"));
                }
                if !multiplier.is_finite() || !offset.is_finite() {
                    return Err("multiplier and offset must be finite".into());
                }
            }
        }
        Ok(())
    }
}

/// Declaration: the follower joint's coordinate is `function(driver's coordinate)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// Follower joint name (1-DOF).
    pub follower: String,
    /// Driver joint name (1-DOF, not itself a follower).
    pub driver: String,
    /// The map.
    pub function: CouplingFn,
}

#[derive(Clone, Debug)]
struct Follower {
    tree_q: usize,
    tree_v: usize,
    driver_red_q: usize,
    driver_red_v: usize,
    function: CouplingFn,
    /// Whether the previous follower has the same driver and function (its value is reused:
    /// the three fingers of a hand).
    repeats: bool,
}

/// The resolved reduction from tree coordinates to reduced (independent) coordinates.
#[derive(Clone, Debug)]
pub struct Reduction {
    couplings: Vec<Coupling>,
    followers: Vec<Follower>,
    nq_tree: usize,
    nv_tree: usize,
    red_q_to_tree: Vec<usize>,
    red_v_to_tree: Vec<usize>,
    /// followers driven by each reduced velocity index
    driven_by: Vec<Vec<usize>>,
    red_dof_tree: super::DofTree,
}

impl Reduction {
    pub(crate) fn identity(nq: usize, nv: usize) -> Self {
        Reduction {
            couplings: Vec::new(),
            followers: Vec::new(),
            nq_tree: nq,
            nv_tree: nv,
            red_q_to_tree: (0..nq).collect(),
            red_v_to_tree: (0..nv).collect(),
            driven_by: vec![Vec::new(); nv],
            red_dof_tree: super::DofTree::default(),
        }
    }

    pub(crate) fn new(model: &Model, couplings: Vec<Coupling>) -> Result<Self> {
        let (nq, nv) = (model.nq(), model.nv());
        let mut is_follower_q = vec![false; nq];
        let mut is_follower_v = vec![false; nv];
        let mut resolved = Vec::new();
        for c in &couplings {
            let err = |reason: String| Error::InvalidCoupling { joint: c.follower.clone(), reason };
            c.function.check().map_err(err)?;
            let f = model.joint_index(&c.follower).ok_or_else(|| err("no such joint".into()))?;
            let d = model
                .joint_index(&c.driver)
                .ok_or_else(|| err(format!("driver joint '{}' does not exist", c.driver)))?;
            if model.bodies()[f].joint.nv() != 1 || model.bodies()[f].joint.nq() != 1 {
                return Err(err("the follower must be a 1-DOF joint".into()));
            }
            if model.bodies()[d].joint.nv() != 1 || model.bodies()[d].joint.nq() != 1 {
                return Err(err(format!("driver joint '{}' must be a 1-DOF joint", c.driver)));
            }
            if f == d {
                return Err(err("a joint cannot drive itself".into()));
            }
            let fq = model.q_index(f);
            if is_follower_q[fq] {
                return Err(err("the joint is declared as a follower twice".into()));
            }
            is_follower_q[fq] = true;
            is_follower_v[model.v_index(f)] = true;
            resolved.push((f, d, c.function));
        }
        for &(_, d, _) in &resolved {
            if is_follower_q[model.q_index(d)] {
                let name = &model.bodies()[d].joint_name;
                return Err(Error::InvalidCoupling {
                    joint: name.clone(),
                    reason: "a follower cannot also drive another joint".into(),
                });
            }
        }
        let red_q_to_tree: Vec<usize> = (0..nq).filter(|&k| !is_follower_q[k]).collect();
        let red_v_to_tree: Vec<usize> = (0..nv).filter(|&k| !is_follower_v[k]).collect();
        let mut tree_q_to_red = vec![usize::MAX; nq];
        red_q_to_tree.iter().enumerate().for_each(|(r, &t)| tree_q_to_red[t] = r);
        let mut tree_v_to_red = vec![usize::MAX; nv];
        red_v_to_tree.iter().enumerate().for_each(|(r, &t)| tree_v_to_red[t] = r);
        let mut driven_by = vec![Vec::new(); red_v_to_tree.len()];
        let mut followers = Vec::new();
        for (k, &(f, d, function)) in resolved.iter().enumerate() {
            let dr = tree_v_to_red[model.v_index(d)];
            driven_by[dr].push(k);
            let driver_red_q = tree_q_to_red[model.q_index(d)];
            let repeats =
                followers.last().is_some_and(|p: &Follower| p.driver_red_q == driver_red_q && p.function == function);
            followers.push(Follower {
                tree_q: model.q_index(f),
                tree_v: model.v_index(f),
                driver_red_q,
                driver_red_v: dr,
                function,
                repeats,
            });
        }
        // branch-induced sparsity survives the reduction when each driver is an ancestor of its
        // followers, or when a follower is a leaf whose parent is an ancestor of the driver;
        // otherwise the reduced mass matrix is factorized densely
        let sparse = resolved.iter().all(|&(f, d, _)| {
            let leaf_beside =
                model.subtree_end(f) == f + 1 && model.bodies()[f].parent.is_some_and(|p| model.is_ancestor(p, d));
            model.is_ancestor(d, f) || leaf_beside
        });
        let red_dof_parent: Vec<Option<usize>> = (0..red_v_to_tree.len())
            .map(|r| {
                if !sparse {
                    return r.checked_sub(1);
                }
                let mut p = model.dof_parent()[red_v_to_tree[r]];
                while let Some(k) = p {
                    if !is_follower_v[k] {
                        return Some(tree_v_to_red[k]);
                    }
                    p = model.dof_parent()[k];
                }
                None
            })
            .collect();
        Ok(Reduction {
            couplings,
            followers,
            nq_tree: nq,
            nv_tree: nv,
            red_q_to_tree,
            red_v_to_tree,
            driven_by,
            red_dof_tree: super::DofTree::new(red_dof_parent),
        })
    }

    /// Parent array of the reduced DOFs for the sparse factorization of `M_r` (a chain when
    /// the sparsity pattern is not preserved).
    pub fn dof_parent(&self) -> &[Option<usize>] {
        self.red_dof_tree.parents()
    }

    /// The reduced DOF tree with ancestor lists.
    pub fn dof_tree(&self) -> &super::DofTree {
        &self.red_dof_tree
    }

    /// The declarations this reduction was built from.
    pub fn couplings(&self) -> &[Coupling] {
        &self.couplings
    }
    /// Whether there are no couplings (reduced = tree coordinates).
    pub fn is_identity(&self) -> bool {
        self.followers.is_empty()
    }
    /// Number of reduced configuration coordinates.
    pub fn nq(&self) -> usize {
        self.red_q_to_tree.len()
    }
    /// Number of reduced velocity coordinates (degrees of freedom).
    pub fn nv(&self) -> usize {
        self.red_v_to_tree.len()
    }
    /// Tree configuration index of each reduced configuration coordinate.
    pub fn reduced_q_to_tree(&self) -> &[usize] {
        &self.red_q_to_tree
    }
    /// Tree velocity index of each reduced velocity coordinate.
    pub fn reduced_v_to_tree(&self) -> &[usize] {
        &self.red_v_to_tree
    }

    /// Tree configuration `q_tree = g(q_r)`.
    pub fn expand_q(&self, q_r: &[f64], q_tree: &mut [f64]) {
        debug_assert_eq!(q_tree.len(), self.nq_tree);
        for (r, &t) in self.red_q_to_tree.iter().enumerate() {
            q_tree[t] = q_r[r];
        }
        let mut g = 0.0;
        for f in &self.followers {
            if !f.repeats {
                g = f.function.eval(q_r[f.driver_red_q]).0;
            }
            q_tree[f.tree_q] = g;
        }
    }

    /// Tree velocity `v_tree = G(q_r) v_r`.
    pub fn expand_v(&self, q_r: &[f64], v_r: &[f64], v_tree: &mut [f64]) {
        debug_assert_eq!(v_tree.len(), self.nv_tree);
        for (r, &t) in self.red_v_to_tree.iter().enumerate() {
            v_tree[t] = v_r[r];
        }
        let mut g1 = 0.0;
        for f in &self.followers {
            if !f.repeats {
                g1 = f.function.slopes(q_r[f.driver_red_q]).0;
            }
            v_tree[f.tree_v] = g1 * v_r[f.driver_red_v];
        }
    }

    /// Tree acceleration `a_tree = G a_r + gamma(q_r, v_r)`; with `a_r = 0` this is `gamma`.
    pub fn expand_a(&self, q_r: &[f64], v_r: &[f64], a_r: &[f64], a_tree: &mut [f64]) {
        for (r, &t) in self.red_v_to_tree.iter().enumerate() {
            a_tree[t] = a_r[r];
        }
        let (mut g1, mut g2) = (0.0, 0.0);
        for f in &self.followers {
            if !f.repeats {
                (g1, g2) = f.function.slopes(q_r[f.driver_red_q]);
            }
            let xd = v_r[f.driver_red_v];
            a_tree[f.tree_v] = g1 * a_r[f.driver_red_v] + g2 * xd * xd;
        }
    }

    /// Reduced generalized force `tau_r = G^T tau_tree`.
    pub fn reduce_force(&self, q_r: &[f64], tau_tree: &[f64], tau_r: &mut [f64]) {
        for (r, &t) in self.red_v_to_tree.iter().enumerate() {
            tau_r[r] = tau_tree[t];
        }
        let mut g1 = 0.0;
        for f in &self.followers {
            if !f.repeats {
                g1 = f.function.slopes(q_r[f.driver_red_q]).0;
            }
            tau_r[f.driver_red_v] += g1 * tau_tree[f.tree_v];
        }
    }

    /// Reduced mass matrix `M_r = G^T M G` (only the upper triangle of `m_tree` is read, as the
    /// CRBA fills it; the full symmetric `m_r` is written).
    pub fn reduce_matrix(&self, q_r: &[f64], m_tree: &nalgebra::DMatrix<f64>, m_r: &mut nalgebra::DMatrix<f64>) {
        let nt = m_tree.nrows();
        let mt = m_tree.as_slice();
        // upper triangle of the column-major tree matrix (all that the CRBA fills)
        let sym = |i: usize, j: usize| if i <= j { mt[j * nt + i] } else { mt[i * nt + j] };
        // each follower's slope g'(x) once (no allocation: a stack buffer for up to 32
        // followers, evaluated on demand beyond)
        const BUF: usize = 32;
        let mut buf = [0.0; BUF];
        for (k, f) in self.followers.iter().enumerate().take(BUF) {
            buf[k] = if f.repeats { buf[k - 1] } else { f.function.slopes(q_r[f.driver_red_q]).0 };
        }
        let slope = |k: usize| {
            if k < BUF {
                buf[k]
            } else {
                self.followers[k].function.slopes(q_r[self.followers[k].driver_red_q]).0
            }
        };
        let n = self.nv();
        let out = m_r.as_mut_slice();
        for b in 0..n {
            let tb = self.red_v_to_tree[b];
            let fb = &self.driven_by[b];
            for a in b..n {
                let ta = self.red_v_to_tree[a];
                let fa = &self.driven_by[a];
                let mut s = sym(ta, tb);
                if !fa.is_empty() || !fb.is_empty() {
                    for &k in fa {
                        let (wa, ia) = (slope(k), self.followers[k].tree_v);
                        s += wa * sym(ia, tb);
                        for &l in fb {
                            s += wa * slope(l) * sym(ia, self.followers[l].tree_v);
                        }
                    }
                    for &l in fb {
                        s += slope(l) * sym(ta, self.followers[l].tree_v);
                    }
                }
                out[b * n + a] = s;
                out[a * n + b] = s;
            }
        }
    }

    /// The dense `nv_tree x nv_r` Jacobian `G = d q_tree / d q_r` (for tests and analysis).
    pub fn g_matrix(&self, q_r: &[f64]) -> nalgebra::DMatrix<f64> {
        let mut g = nalgebra::DMatrix::zeros(self.nv_tree, self.nv());
        for (r, &t) in self.red_v_to_tree.iter().enumerate() {
            g[(t, r)] = 1.0;
        }
        for f in &self.followers {
            g[(f.tree_v, f.driver_red_v)] = f.function.eval(q_r[f.driver_red_q]).1;
        }
        g
    }

    /// Reduced configuration of a tree configuration (drops the follower coordinates).
    pub fn reduce_q(&self, q_tree: &[f64], q_r: &mut [f64]) {
        for (r, &t) in self.red_q_to_tree.iter().enumerate() {
            q_r[r] = q_tree[t];
        }
    }
}
