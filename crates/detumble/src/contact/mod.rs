//! Frictional contact between the finger-tip spheres and the target's parts (main body, a box
//! or a cylinder, and the panel boxes): detection, normal law, friction, wrenches, per-tip
//! records.
//!
//! Pipeline per tip: [`detect::sphere_solid`] against every target part (the deepest, or
//! nearest, wins) -> penetration `delta = -gap` and its rate from the relative velocity of the two
//! material points at the contact point -> [`normal::NormalLaw`] -> [`friction::FrictionLaw`] ->
//! [`wrench::action_reaction`] into the robot's and the target's external-force arrays (world
//! frame, about the world origin, as every algorithm of [`crate::dynamics`] expects).
//!
//! History (the Hunt-Crossley impact speed, the stick-slip deflection) lives in
//! [`ContactMemory`], owned by the caller and advanced once per step by
//! [`ContactModel::advance_memory`], so force evaluations inside integrator stages are pure.

pub mod detect;
pub mod collision;
pub mod normal;
pub mod friction;
pub mod wrench;

pub use collision::{CollisionParams, Shape, ShapeId};
pub use friction::FrictionLaw;
pub use normal::NormalLaw;

use crate::error::{Error, Result};
use crate::math::{Force, Motion, Transform, Vec3};
use crate::target::Part;
use serde::{Deserialize, Serialize};

/// Contact parameters (the scenario file's `[contact]` table).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// Normal law (default: linear, k = 1e4 N/m, c = 50 N s/m).
    pub normal: NormalLaw,
    /// Friction law (default: regularized Coulomb, mu = 0.08, v_s = 1e-3 m/s).
    pub friction: FrictionLaw,
}

impl ContactParams {
    /// Checks every parameter; the error names the field (`contact.normal.stiffness`, ...).
    pub fn validate(&self) -> Result<()> {
        self.normal
            .validate()
            .map_err(|(f, r)| Error::InvalidParameter { field: format!("contact.normal.{f}"), reason: r })?;
        self.friction
            .validate()
            .map_err(|(f, r)| Error::InvalidParameter { field: format!("contact.friction.{f}"), reason: r })
    }
}

/// A sphere fixed on a robot body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tip {
    /// Robot body carrying the tip.
    pub body: usize,
    /// Sphere centre in the body frame \[m\].
    pub center_body: Vec3,
    /// Sphere radius \[m\].
    pub radius: f64,
}

/// What happened at one tip in the last evaluation (for outputs and the impedance loop).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactRecord {
    /// Signed gap between the tip sphere and the nearest target part \[m\] (negative: contact).
    pub gap: f64,
    /// Whether the tip touches (gap < 0).
    pub in_contact: bool,
    /// Index of the nearest target part (0: main body, 1..: panels).
    pub target_part: usize,
    /// Contact point on the target surface, world \[m\].
    pub point: Vec3,
    /// Surface normal at the point (target to tip), world.
    pub normal: Vec3,
    /// Penetration rate `d delta / dt` [m/s] (positive: approaching).
    pub penetration_rate: f64,
    /// Sliding velocity of the tip relative to the surface, world [m/s].
    pub slip_velocity: Vec3,
    /// Normal force magnitude on the tip \[N\] (>= 0).
    pub normal_force: f64,
    /// Friction force on the tip, world \[N\].
    pub friction_force: Vec3,
    /// Whether the tip slips (always true for regularized friction while sliding).
    pub slipping: bool,
}

impl ContactRecord {
    /// Total force on the tip (or shape), world \[N\]; the target receives its opposite at `point`.
    pub fn force_on_tip(&self) -> Vec3 {
        self.normal * self.normal_force + self.friction_force
    }
}

/// Per-tip contact history, owned by the caller.
#[derive(Debug, PartialEq, Default)]
pub struct ContactMemory {
    /// Approach speed at the start of the current contact [m/s] (0 when separated).
    pub impact_speed: Vec<f64>,
    /// Stick-slip bristle deflection, world \[m\].
    pub deflection: Vec<Vec3>,
    /// Rate of the deflection from the last evaluation, world [m/s].
    pub deflection_rate: Vec<Vec3>,
    /// Whether each tip was slipping at the last step (stick-slip law).
    pub slipping: Vec<bool>,
}

impl Clone for ContactMemory {
    fn clone(&self) -> Self {
        ContactMemory {
            impact_speed: self.impact_speed.clone(),
            deflection: self.deflection.clone(),
            deflection_rate: self.deflection_rate.clone(),
            slipping: self.slipping.clone(),
        }
    }

    /// Field by field, so that a copy into memory of the same size allocates nothing.
    fn clone_from(&mut self, source: &Self) {
        self.impact_speed.clone_from(&source.impact_speed);
        self.deflection.clone_from(&source.deflection);
        self.deflection_rate.clone_from(&source.deflection_rate);
        self.slipping.clone_from(&source.slipping);
    }
}

impl ContactMemory {
    /// Fresh memory for `n` tips.
    pub fn new(n: usize) -> Self {
        ContactMemory {
            impact_speed: vec![0.0; n],
            deflection: vec![Vec3::zeros(); n],
            deflection_rate: vec![Vec3::zeros(); n],
            slipping: vec![false; n],
        }
    }
}

/// Contact model: the tips, the robot's other collision shapes, the target's parts and the
/// laws.
#[derive(Clone, Debug)]
pub struct ContactModel {
    /// Parameters.
    pub params: ContactParams,
    /// Finger-tip spheres.
    pub tips: Vec<Tip>,
    /// The robot's non-tip collision shapes (shafts, links, palms, wheels, base; empty without
    /// `[collision]`); their records and memory follow the tips'.
    pub shapes: Vec<Shape>,
    /// Target parts (body frame): the main body first, then the panels.
    pub parts: Vec<Part>,
    /// Bounding radius of each part about its centre \[m\].
    part_bounds: Vec<f64>,
    /// Hunt-Crossley damping factor `a(e)`, solved once.
    hc_factor: f64,
}

impl ContactModel {
    /// A validated contact model.
    pub fn new(params: ContactParams, tips: Vec<Tip>, parts: Vec<Part>) -> Result<Self> {
        params.validate()?;
        for (k, t) in tips.iter().enumerate() {
            if !(t.radius.is_finite() && t.radius > 0.0) {
                return Err(Error::InvalidParameter {
                    field: format!("tips[{k}].radius"),
                    reason: format!("must be positive, got {}", t.radius),
                });
            }
        }
        let hc_factor = params.normal.damping_factor();
        let part_bounds = parts.iter().map(|p| collision::solid_bound(&p.solid)).collect();
        Ok(ContactModel { params, tips, shapes: Vec::new(), parts, part_bounds, hc_factor })
    }

    /// This model with the robot's non-tip collision `shapes` (evaluated after the tips: records
    /// and memory entries `tips.len()..`).
    pub fn with_shapes(mut self, shapes: Vec<Shape>) -> Self {
        self.shapes = shapes;
        self
    }

    /// Number of contact records and memory entries: the tips, then the shapes.
    pub fn n_records(&self) -> usize {
        self.tips.len() + self.shapes.len()
    }

    /// Evaluates every tip against the target.
    ///
    /// * `robot_world_from_body`, `robot_twist_body`: robot body poses and body-frame twists
    ///   (from the dynamics `Data`);
    /// * `world_from_target`, `target_twist_body`: the target's pose and body-frame twist;
    /// * writes `records` (one per tip, then one per shape: [`Self::n_records`]; a shape's
    ///   record is that of its deepest target part, its gap exact when the shape touches and
    ///   otherwise a positive lower bound) and **adds** the contact wrenches to `f_robot` (one
    ///   per robot body) and `f_target` (world frame, about the world origin).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        robot_world_from_body: &[Transform],
        robot_twist_body: &[Motion],
        world_from_target: &Transform,
        target_twist_body: &Motion,
        memory: &ContactMemory,
        records: &mut [ContactRecord],
        f_robot: &mut [Force],
        f_target: &mut Force,
    ) {
        let target_twist = world_from_target.act_motion(target_twist_body);
        for (k, tip) in self.tips.iter().enumerate() {
            let x = &robot_world_from_body[tip.body];
            // the tip centre in the target frame, each part's query in its own (shifted) frame,
            // and only the nearest part's result back in the world (deepest penetration wins)
            let c_target = world_from_target.act_inv_point(&x.act_point(&tip.center_body));
            let mut best = detect::Proximity { gap: f64::INFINITY, point: Vec3::zeros(), normal: Vec3::zeros() };
            let mut best_part = 0;
            for (b, part) in self.parts.iter().enumerate() {
                let p = detect::solid_local(&(c_target - part.center), tip.radius, &part.solid);
                if p.gap < best.gap {
                    best = p;
                    best_part = b;
                }
            }
            best.point += self.parts[best_part].center;
            let best = best.to_world(world_from_target);
            let rec = &mut records[k];
            *rec = ContactRecord {
                gap: best.gap,
                target_part: best_part,
                point: best.point,
                normal: best.normal,
                ..Default::default()
            };
            // relative velocity of the tip's and the target's material points at the contact point
            let tip_twist = x.act_motion(&robot_twist_body[tip.body]);
            let v_rel = tip_twist.velocity_at(&best.point) - target_twist.velocity_at(&best.point);
            let vn = v_rel.dot(&best.normal);
            rec.penetration_rate = -vn;
            rec.slip_velocity = v_rel - best.normal * vn;
            if best.gap >= 0.0 {
                continue;
            }
            rec.in_contact = true;
            self.press(k, rec, memory, &mut f_robot[tip.body], f_target);
        }
        let n_tips = self.tips.len();
        for (s, shape) in self.shapes.iter().enumerate() {
            let k = n_tips + s;
            let x = &robot_world_from_body[shape.body];
            let c_target = world_from_target.act_inv_point(&x.act_point(&shape.bound_center));
            // the world core only once a part may touch
            let mut core: Option<collision::WorldCore> = None;
            // broad phase, then the exact gap of each part that may touch; the deepest wins
            let mut best = detect::Proximity { gap: f64::INFINITY, point: Vec3::zeros(), normal: Vec3::zeros() };
            let mut best_part = 0;
            let mut lower = f64::INFINITY;
            for (b, part) in self.parts.iter().enumerate() {
                if let Err(lb) =
                    collision::broad_phase(shape, &c_target, &world_from_target.rot, &x.rot, part, self.part_bounds[b])
                {
                    lower = lower.min(lb);
                    continue;
                }
                let core = core.get_or_insert_with(|| shape.core.to_world(x));
                let world_from_part = world_from_target.compose(&Transform::from_translation(part.center));
                let p = collision::shape_solid(core, shape.radius, &world_from_part, &part.solid);
                if p.gap < best.gap {
                    best = p;
                    best_part = b;
                }
            }
            let rec = &mut records[k];
            if best.gap >= 0.0 || best.gap.is_nan() {
                *rec = ContactRecord { gap: best.gap.min(lower), ..Default::default() };
                continue;
            }
            *rec = ContactRecord {
                gap: best.gap,
                in_contact: true,
                target_part: best_part,
                point: best.point,
                normal: best.normal,
                ..Default::default()
            };
            let body_twist = x.act_motion(&robot_twist_body[shape.body]);
            let v_rel = body_twist.velocity_at(&best.point) - target_twist.velocity_at(&best.point);
            let vn = v_rel.dot(&best.normal);
            rec.penetration_rate = -vn;
            rec.slip_velocity = v_rel - best.normal * vn;
            self.press(k, rec, memory, &mut f_robot[shape.body], f_target);
        }
    }

    /// The forces of the touching record `rec` (record `k` of `memory`; its gap, point,
    /// penetration rate and slip velocity set): the normal law, friction, and the pair of
    /// wrenches (world, about the origin) added to its body's `f_body` and to `f_target`.
    fn press(
        &self,
        k: usize,
        rec: &mut ContactRecord,
        memory: &ContactMemory,
        f_body: &mut Force,
        f_target: &mut Force,
    ) {
        let v0 = if memory.impact_speed[k] > 0.0 { memory.impact_speed[k] } else { rec.penetration_rate.max(0.0) };
        rec.normal_force = self.params.normal.force_with(-rec.gap, rec.penetration_rate, v0, self.hc_factor);
        let (ft, _, slipping) =
            self.params.friction.force(rec.normal_force, &rec.slip_velocity, &memory.deflection[k], memory.slipping[k]);
        rec.friction_force = ft;
        rec.slipping = slipping;
        let (on_body, on_target) = wrench::action_reaction(&rec.point, &rec.force_on_tip());
        *f_body += on_body;
        *f_target += on_target;
    }

    /// Advances the history by one step of `dt` \[s\] from the records of the state at the end of
    /// the step: impact speeds are latched when a contact begins and cleared when it ends; the
    /// stick-slip deflection integrates the slip velocity while sticking and is projected onto
    /// the kinetic cone while slipping.
    pub fn advance_memory(&self, records: &[ContactRecord], memory: &mut ContactMemory, dt: f64) {
        for (k, rec) in records.iter().enumerate() {
            if !rec.in_contact {
                memory.impact_speed[k] = 0.0;
                memory.deflection[k] = Vec3::zeros();
                memory.deflection_rate[k] = Vec3::zeros();
                memory.slipping[k] = false;
                continue;
            }
            if memory.impact_speed[k] == 0.0 {
                memory.impact_speed[k] = rec.penetration_rate.max(1e-12);
            }
            if let FrictionLaw::StickSlip { .. } = self.params.friction {
                let (_, zdot, slipping) = self.params.friction.force(
                    rec.normal_force,
                    &rec.slip_velocity,
                    &memory.deflection[k],
                    memory.slipping[k],
                );
                memory.slipping[k] = slipping;
                // keep the deflection tangent to the current surface
                let n = rec.normal;
                let mut z = memory.deflection[k] + zdot * dt;
                z -= n * z.dot(&n);
                if slipping {
                    z = self.params.friction.project_deflection(rec.normal_force, &z);
                }
                memory.deflection[k] = z;
                memory.deflection_rate[k] = zdot;
            }
        }
    }
}
