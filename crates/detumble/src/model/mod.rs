//! The immutable, validated multibody tree (`Model`), built once with [`ModelBuilder`].
//!
//! Bodies are numbered so that every parent comes before its children (`parent(i) < i`), so
//! forward passes run `0..nb` and backward passes `(0..nb).rev()` (RBDA §4.1.2). Body 0..nb map
//! one-to-one to joints: body `i` hangs on joint `i` from its parent, or from the world when it
//! has none.

pub mod joint;
pub mod link;
pub mod coupling;
pub mod random;
pub mod urdf;

pub use coupling::{Coupling, CouplingFn};
pub use joint::Joint;
pub use link::{Link, LinkKind};

use crate::error::{Error, Result};
use crate::math::{SpatialInertia, Transform, Vec3};

/// One body of the tree, with the joint that connects it to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Body (link) name, unique in the model.
    pub name: String,
    /// Name of the joint that connects the body to its parent, unique in the model.
    pub joint_name: String,
    /// Parent body index, or `None` when the joint connects to the world.
    pub parent: Option<usize>,
    /// The joint model.
    pub joint: Joint,
    /// Placement of the joint's parent frame in the parent body frame (or world),
    /// `parent_from_joint` \[m\].
    pub placement: Transform,
    /// Spatial inertia of the body, in the body frame.
    pub inertia: SpatialInertia,
}

/// The expanded parent array over degrees of freedom (RBDA §6.5) with every DOF's ancestor
/// list precomputed, for the sparse factorization and the CRBA's ancestor walks.
#[derive(Clone, Debug, Default)]
pub struct DofTree {
    parent: Vec<Option<usize>>,
    ancestors: Vec<usize>,
    start: Vec<usize>,
    /// Each DOF's ancestors as runs of consecutive indices `lo..hi`, nearest run first (a
    /// chain of DOFs is one run: the solves work on contiguous slices).
    runs: Vec<std::ops::Range<usize>>,
    runs_start: Vec<usize>,
}

impl DofTree {
    /// Builds from a parent array (`parent[k] < k`).
    ///
    /// # Panics
    /// If a parent does not precede its child: every ancestor run of DOF `k` then lies in
    /// `0..k`, which the factorization's unchecked indexing relies on.
    pub fn new(parent: Vec<Option<usize>>) -> Self {
        for (k, p) in parent.iter().enumerate() {
            assert!(p.is_none_or(|i| i < k), "DofTree: the parent of DOF {k} does not precede it");
        }
        let mut ancestors = Vec::new();
        let mut start = Vec::with_capacity(parent.len() + 1);
        for k in 0..parent.len() {
            start.push(ancestors.len());
            let mut p = parent[k];
            while let Some(i) = p {
                ancestors.push(i);
                p = parent[i];
            }
        }
        start.push(ancestors.len());
        let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
        let mut runs_start = Vec::with_capacity(parent.len() + 1);
        for k in 0..parent.len() {
            runs_start.push(runs.len());
            let first = runs.len();
            for &i in &ancestors[start[k]..start[k + 1]] {
                // nearest first, so indices fall; extend the current run downwards
                let own = runs.len() > first;
                match runs.last_mut() {
                    Some(r) if own && r.start == i + 1 => r.start = i,
                    _ => runs.push(i..i + 1),
                }
            }
        }
        runs_start.push(runs.len());
        DofTree { parent, ancestors, start, runs, runs_start }
    }
    /// Number of DOFs.
    #[inline]
    pub fn len(&self) -> usize {
        self.parent.len()
    }
    /// Whether there are no DOFs.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }
    /// Parent DOF of each DOF.
    #[inline]
    pub fn parents(&self) -> &[Option<usize>] {
        &self.parent
    }
    /// Ancestors of DOF `k`, nearest first (the ancestors of `ancestors(k)[t]` are
    /// `ancestors(k)[t + 1..]`).
    #[inline]
    pub fn ancestors(&self, k: usize) -> &[usize] {
        &self.ancestors[self.start[k]..self.start[k + 1]]
    }
    /// The ancestors of DOF `k` as runs of consecutive indices, the nearest run first (their
    /// union is [`Self::ancestors`]).
    #[inline]
    pub fn ancestor_runs(&self, k: usize) -> &[std::ops::Range<usize>] {
        &self.runs[self.runs_start[k]..self.runs_start[k + 1]]
    }
}

/// Immutable description of a multibody tree, validated at construction.
#[derive(Clone, Debug)]
pub struct Model {
    name: String,
    bodies: Vec<Body>,
    gravity: Vec3,
    nq: usize,
    nv: usize,
    dof_tree: DofTree,
    dof_body: Vec<usize>,
    placement_translation_only: Vec<bool>,
    massless: Vec<bool>,
    links: Vec<Link>,
    subtree_end: Vec<usize>,
    couplings: coupling::Reduction,
}

impl Model {
    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The bodies, parents before children.
    #[inline]
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Number of bodies.
    #[inline]
    pub fn nb(&self) -> usize {
        self.bodies.len()
    }
    /// Number of configuration coordinates of the tree.
    #[inline]
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Number of velocity coordinates (degrees of freedom) of the tree.
    #[inline]
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// Gravity acceleration, world frame [m/s^2] (zero by default: orbital free fall).
    #[inline]
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// First configuration index of body `i`'s joint.
    #[inline]
    pub fn q_index(&self, i: usize) -> usize {
        self.links[i].q
    }
    /// First velocity index of body `i`'s joint.
    #[inline]
    pub fn v_index(&self, i: usize) -> usize {
        self.links[i].v
    }
    /// Configuration index range of body `i`'s joint.
    #[inline]
    pub fn q_range(&self, i: usize) -> std::ops::Range<usize> {
        self.links[i].q..self.links[i].q + self.bodies[i].joint.nq()
    }
    /// Velocity index range of body `i`'s joint.
    #[inline]
    pub fn v_range(&self, i: usize) -> std::ops::Range<usize> {
        self.links[i].v..self.links[i].v + self.links[i].nv
    }
    /// Parent degree of freedom of each DOF (the expanded parent array of RBDA §6.5).
    #[inline]
    pub fn dof_parent(&self) -> &[Option<usize>] {
        self.dof_tree.parents()
    }
    /// The expanded parent array with ancestor lists.
    #[inline]
    pub fn dof_tree(&self) -> &DofTree {
        &self.dof_tree
    }
    /// Body owning each DOF.
    #[inline]
    pub fn dof_body(&self) -> &[usize] {
        &self.dof_body
    }
    /// One past the last body of the subtree rooted at body `i` (bodies `i..subtree_end(i)`).
    #[inline]
    pub fn subtree_end(&self, i: usize) -> usize {
        self.subtree_end[i]
    }
    /// `parent_from_body = placement * X_J(q_joint)` of body `i` for its joint coordinates
    /// `q_joint` (fast paths for translation-only placements and axis-aligned revolutes).
    #[inline]
    pub fn parent_from_body(&self, i: usize, q_joint: &[f64]) -> Transform {
        let body = &self.bodies[i];
        if self.placement_translation_only[i] {
            match body.joint {
                Joint::Revolute { axis } => {
                    return Transform::new(joint::revolute_rotation(&axis, q_joint[0]), body.placement.trans);
                }
                Joint::Prismatic { axis } => {
                    return Transform::from_translation(body.placement.trans + axis * q_joint[0]);
                }
                _ => {}
            }
        }
        body.placement.compose(&body.joint.transform(q_joint))
    }

    /// Whether body `i`'s joint placement is a pure translation (its rotation exactly the
    /// identity).
    #[inline]
    pub fn placement_is_translation(&self, i: usize) -> bool {
        self.placement_translation_only[i]
    }

    /// Whether body `i` carries no inertia at all (a massless frame between joints, such as
    /// the paper robot's first two wrist bodies): its own inertial forces are zero.
    #[inline]
    pub fn is_massless(&self, i: usize) -> bool {
        self.massless[i]
    }

    /// The bodies' hot data for the dynamics passes, in body order (see [`Link`]).
    #[inline]
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Index of the body called `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    /// Index of the body whose joint is called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.joint_name == name)
    }
    /// Whether body `a` is body `b` or one of its ancestors.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.bodies[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        }
    }
    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }
    /// The coupled-coordinate reduction (identity when no couplings are declared).
    #[inline]
    pub fn reduction(&self) -> &coupling::Reduction {
        &self.couplings
    }
    /// A builder seeded with this model's bodies and couplings, for making variants.
    pub fn to_builder(&self) -> ModelBuilder {
        ModelBuilder {
            name: self.name.clone(),
            bodies: self.bodies.clone(),
            gravity: self.gravity,
            couplings: self.couplings.couplings().to_vec(),
        }
    }
}

/// Builds a [`Model`]; bodies may be added in any order as long as each parent exists when
/// [`ModelBuilder::build`] runs (they are re-sorted parents-first).
#[derive(Clone, Debug, Default)]
pub struct ModelBuilder {
    name: String,
    bodies: Vec<Body>,
    gravity: Vec3,
    couplings: Vec<Coupling>,
}

/// A body to add, with its parent given by name (`None` for the world).
#[derive(Clone, Debug)]
pub struct BodySpec {
    /// Body name.
    pub name: String,
    /// Joint name.
    pub joint_name: String,
    /// Parent body name, `None` for the world.
    pub parent: Option<String>,
    /// Joint model.
    pub joint: Joint,
    /// `parent_from_joint` placement.
    pub placement: Transform,
    /// Inertia in the body frame.
    pub inertia: SpatialInertia,
}

impl ModelBuilder {
    /// A new empty builder.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), ..Default::default() }
    }

    /// Sets the world-frame gravity [m/s^2].
    pub fn gravity(mut self, g: Vec3) -> Self {
        self.gravity = g;
        self
    }

    /// Adds a body hanging from body `parent` (an index returned earlier, or `None` for the
    /// world) and returns its index in insertion order.
    pub fn add_body(
        &mut self,
        name: impl Into<String>,
        parent: Option<usize>,
        joint_name: impl Into<String>,
        joint: Joint,
        placement: Transform,
        inertia: SpatialInertia,
    ) -> usize {
        self.bodies.push(Body { name: name.into(), joint_name: joint_name.into(), parent, joint, placement, inertia });
        self.bodies.len() - 1
    }

    /// Declares that `follower`'s joint coordinate is `function(driver's coordinate)`; both are
    /// joint names of 1-DOF joints.
    pub fn couple(&mut self, follower: impl Into<String>, driver: impl Into<String>, function: CouplingFn) {
        self.couplings.push(Coupling { follower: follower.into(), driver: driver.into(), function });
    }

    /// Builds a model from body specs given in any order (parents by name).
    pub fn from_specs(
        name: impl Into<String>,
        specs: Vec<BodySpec>,
        gravity: Vec3,
        couplings: Vec<Coupling>,
    ) -> Result<Model> {
        let mut names = std::collections::HashMap::new();
        for (k, s) in specs.iter().enumerate() {
            if names.insert(s.name.clone(), k).is_some() {
                return Err(Error::Topology(format!("duplicate body name '{}'", s.name)));
            }
        }
        let mut parent = Vec::with_capacity(specs.len());
        for s in &specs {
            parent.push(match &s.parent {
                None => None,
                Some(p) => Some(*names.get(p).ok_or_else(|| {
                    Error::Topology(format!(
                        "body '{}' (joint '{}') names a missing parent '{}'",
                        s.name, s.joint_name, p
                    ))
                })?),
            });
        }
        let bodies: Vec<Body> = specs
            .into_iter()
            .zip(parent)
            .map(|(s, parent)| Body {
                name: s.name,
                joint_name: s.joint_name,
                parent,
                joint: s.joint,
                placement: s.placement,
                inertia: s.inertia,
            })
            .collect();
        ModelBuilder { name: name.into(), bodies, gravity, couplings }.build()
    }

    /// Validates and builds the model: parents exist and form a tree, names are unique,
    /// axes are unit, placements finite, inertias physical, couplings well-formed.
    pub fn build(self) -> Result<Model> {
        let n = self.bodies.len();
        // names unique
        let mut seen = std::collections::HashSet::new();
        for b in &self.bodies {
            if !seen.insert(("b", b.name.as_str())) {
                return Err(Error::Topology(format!("duplicate body name '{}'", b.name)));
            }
            if !seen.insert(("j", b.joint_name.as_str())) {
                return Err(Error::Topology(format!("duplicate joint name '{}'", b.joint_name)));
            }
        }
        // parents exist
        for b in &self.bodies {
            if let Some(p) = b.parent {
                if p >= n {
                    return Err(Error::Topology(format!(
                        "body '{}' (joint '{}') has a missing parent",
                        b.name, b.joint_name
                    )));
                }
            }
        }
        // topological order (parents first), detecting cycles
        let mut children = vec![Vec::new(); n];
        let mut roots = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            match b.parent {
                Some(p) => children[p].push(i),
                None => roots.push(i),
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<usize> = roots.iter().rev().copied().collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            for &c in children[i].iter().rev() {
                stack.push(c);
            }
        }
        if order.len() != n {
            let mut reached = vec![false; n];
            order.iter().for_each(|&i| reached[i] = true);
            let bad = (0..n).find(|&i| !reached[i]).unwrap_or(0);
            return Err(Error::Topology(format!(
                "body '{}' is part of a kinematic cycle (no path to the world)",
                self.bodies[bad].name
            )));
        }
        let mut new_index = vec![0; n];
        for (k, &i) in order.iter().enumerate() {
            new_index[i] = k;
        }
        let bodies: Vec<Body> = order
            .iter()
            .map(|&i| {
                let mut b = self.bodies[i].clone();
                b.parent = b.parent.map(|p| new_index[p]);
                b
            })
            .collect();

        // per-body checks
        for b in &bodies {
            let t = &b.placement;
            if t.rot.iter().chain(t.trans.iter()).any(|x| !x.is_finite()) {
                return Err(Error::InvalidJoint {
                    joint: b.joint_name.clone(),
                    reason: "placement has a non-finite entry".into(),
                });
            }
            let orth = (t.rot.transpose() * t.rot - crate::math::Mat3::identity()).amax();
            if orth > 1e-9 || t.rot.determinant() < 0.0 {
                return Err(Error::InvalidJoint {
                    joint: b.joint_name.clone(),
                    reason: "placement rotation is not a rotation matrix".into(),
                });
            }
            match b.joint {
                Joint::Revolute { axis } | Joint::Prismatic { axis }
                    if !axis.iter().all(|x| x.is_finite()) || (axis.norm() - 1.0).abs() > 1e-9 =>
                {
                    return Err(Error::InvalidJoint {
                        joint: b.joint_name.clone(),
                        reason: format!("axis {:?} is not a unit vector", axis.as_slice()),
                    });
                }
                Joint::Free if b.parent.is_some() => {
                    return Err(Error::InvalidJoint {
                        joint: b.joint_name.clone(),
                        reason: "a free joint must connect to the world".into(),
                    });
                }
                _ => {}
            }
            b.inertia.check_physical().map_err(|reason| Error::InvalidInertia { body: b.name.clone(), reason })?;
        }

        // indices
        let (mut nq, mut nv) = (0, 0);
        let mut q_idx = Vec::with_capacity(n);
        let mut v_idx = Vec::with_capacity(n);
        for b in &bodies {
            q_idx.push(nq);
            v_idx.push(nv);
            nq += b.joint.nq();
            nv += b.joint.nv();
        }
        // expanded parent array over DOFs (skipping zero-DOF ancestors)
        let mut last_dof: Vec<Option<usize>> = vec![None; n];
        let mut dof_parent = Vec::with_capacity(nv);
        let mut dof_body = Vec::with_capacity(nv);
        for (i, b) in bodies.iter().enumerate() {
            let inherited = b.parent.and_then(|p| last_dof[p]);
            let mut prev = inherited;
            for k in 0..b.joint.nv() {
                dof_parent.push(prev);
                dof_body.push(i);
                prev = Some(v_idx[i] + k);
            }
            last_dof[i] = prev;
        }
        // subtree ends (contiguous because of the depth-first order)
        let mut subtree_end: Vec<usize> = (1..=n).collect();
        for i in (0..n).rev() {
            if let Some(p) = bodies[i].parent {
                subtree_end[p] = subtree_end[p].max(subtree_end[i]);
            }
        }
        let placement_translation_only: Vec<bool> =
            bodies.iter().map(|b| b.placement.rot == crate::math::Mat3::identity()).collect();
        let massless = bodies.iter().map(|b| b.inertia == crate::math::SpatialInertia::ZERO).collect();
        let mut links: Vec<Link> = bodies
            .iter()
            .enumerate()
            .map(|(i, b)| Link::new(b, q_idx[i], v_idx[i], placement_translation_only[i]))
            .collect();
        for i in 0..n {
            links[i].v_end = links.get(subtree_end[i]).map_or(nv, |l| l.v);
            if let Some(p) = links[i].parent.filter(|&p| p + 1 != i) {
                links[p].side_children = true;
            }
        }
        let mut model = Model {
            name: self.name,
            bodies,
            gravity: self.gravity,
            nq,
            nv,
            dof_tree: DofTree::new(dof_parent),
            dof_body,
            placement_translation_only,
            massless,
            links,
            subtree_end,
            couplings: coupling::Reduction::identity(0, 0),
        };
        model.couplings = coupling::Reduction::new(&model, self.couplings)?;
        Ok(model)
    }
}
