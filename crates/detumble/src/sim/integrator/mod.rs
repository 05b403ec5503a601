//! The fixed-step integrators of the closed loop, one file each, behind one enum. Each owns its
//! buffers; a step is split at the record point into [`Integrator::begin`] (the evaluation at
//! the step's start: contact records, control update) and [`Integrator::finish`] (the rest),
//! so that the state at the start of the step can be recorded in between.
//!
//! A new integrator is one file here plus one arm of [`Integrator`].

mod bdf;
mod euler;
mod linearly_implicit;
mod rk4;
mod rosenbrock2;
mod w_stage;

use super::arm::ArmControl;
use super::external::external_update;
use super::forward::{Forward, Rates};
use super::{finite, Contacts, IntegratorKind, Plant, SimError};
use crate::model::Joint;

/// What an integrator works on: the forward pass, the state, and the contact records of the
/// step (`step`: at the state at the step's start) and of the last stage (`stage`).
pub(crate) struct Parts<'a> {
    /// The forward pass (models, workspaces, controllers).
    pub(crate) fwd: Forward<'a>,
    /// The state carried from step to step.
    pub(crate) plant: &'a mut Plant,
    /// Contact records of the step.
    pub(crate) step: &'a mut Contacts,
    /// Contact records of the last stage evaluation.
    pub(crate) stage: &'a mut Contacts,
}

/// One integrator with its buffers.
pub(crate) enum Integrator {
    /// Semi-implicit (symplectic) Euler, sampled control.
    Euler(euler::Euler),
    /// Classical RK4, sampled control.
    Rk4(rk4::Rk4),
    /// Linearly implicit Euler, continuous control.
    LinearlyImplicit(linearly_implicit::LinearlyImplicit),
    /// The Rosenbrock-W method ROS2, continuous control.
    Rosenbrock2(rosenbrock2::Rosenbrock2),
    /// Linearly implicit BDF of order 2 to 4 (ROS2 at start-up and after contact events),
    /// continuous control.
    Bdf(Box<bdf::Bdf>),
}

impl Integrator {
    /// The integrator `kind` sized for `nq`, `nv` reduced coordinates and the arms' internal
    /// states (`refresh`: BDF2's steps between fresh mass matrices in `W`; `coarse`: whether
    /// the run allows `bdf_steady` its coarse steps at all).
    pub(crate) fn new(
        kind: IntegratorKind,
        coarse: bool,
        nq: usize,
        nv: usize,
        arms: &[ArmControl],
        refresh: usize,
    ) -> Self {
        match kind {
            IntegratorKind::SemiImplicitEuler => Integrator::Euler(euler::Euler::new(nq, nv)),
            IntegratorKind::Rk4 => Integrator::Rk4(rk4::Rk4::new(nq, nv)),
            IntegratorKind::LinearlyImplicit => {
                Integrator::LinearlyImplicit(linearly_implicit::LinearlyImplicit::new(nv))
            }
            IntegratorKind::Rosenbrock2 => Integrator::Rosenbrock2(rosenbrock2::Rosenbrock2::new(nq, nv, arms)),
            IntegratorKind::Bdf2 => Integrator::Bdf(Box::new(bdf::Bdf::new(2, false, nq, nv, arms, refresh))),
            IntegratorKind::Bdf3 => Integrator::Bdf(Box::new(bdf::Bdf::new(3, false, nq, nv, arms, refresh))),
            IntegratorKind::Bdf4 => Integrator::Bdf(Box::new(bdf::Bdf::new(4, false, nq, nv, arms, refresh))),
            IntegratorKind::BdfSteady => Integrator::Bdf(Box::new(bdf::Bdf::new(3, coarse, nq, nv, arms, refresh))),
        }
    }

    /// The step's first part, up to the record point (the state at the step's start, after
    /// its control update); `recording`: whether that state is recorded.
    pub(crate) fn begin(&mut self, p: &mut Parts, recording: bool) -> Result<(), SimError> {
        match self {
            Integrator::Euler(i) => i.begin(p),
            Integrator::Rk4(i) => i.begin(p),
            Integrator::LinearlyImplicit(i) => i.begin(p),
            Integrator::Rosenbrock2(i) => i.begin(p),
            Integrator::Bdf(i) => i.begin(p, recording),
        }
    }

    /// The rest of the step over `dt` [s].
    pub(crate) fn finish(&mut self, p: &mut Parts, dt: f64) -> Result<(), SimError> {
        match self {
            Integrator::Euler(i) => i.finish(p, dt),
            Integrator::Rk4(i) => i.finish(p, dt),
            Integrator::LinearlyImplicit(i) => i.finish(p, dt),
            Integrator::Rosenbrock2(i) => i.finish(p, dt),
            Integrator::Bdf(i) => i.finish(p, dt),
        }
    }

    /// Caps a multistep method's order at 2 while `rough` (BDF3, BDF4; the others ignore it).
    pub(crate) fn set_rough(&mut self, rough: bool) {
        if let Integrator::Bdf(i) = self {
            i.set_rough(rough);
        }
    }

    /// Whether coarse steps can happen in this run at all (`bdf_steady`, and what `new` was
    /// told), so that a caller can skip deciding about each.
    pub(crate) fn coarse_capable(&self) -> bool {
        matches!(self, Integrator::Bdf(i) if i.coarse_capable())
    }

    /// Whether the next step may span two steps of `dt` (`bdf_steady` with its history in
    /// place and the grip not rough; the caller checks the rest).
    pub(crate) fn coarse_ready(&mut self) -> bool {
        match self {
            Integrator::Bdf(i) => i.coarse_ready(),
            _ => false,
        }
    }

    /// The next step's length in steps of `dt` (2 only after [`Integrator::coarse_ready`]).
    pub(crate) fn set_span(&mut self, span: usize) {
        if let Integrator::Bdf(i) = self {
            i.set_span(span);
        }
    }

    /// Forgets any multistep history (the next step starts the method afresh).
    pub(crate) fn restart(&mut self) {
        if let Integrator::Bdf(i) = self {
            i.restart();
        }
    }
}

/// The start of a sampled step: the rates at the current state (which also yield the step's
/// contact records), then, when a control period starts, the control update (built-in or
/// external) and the rates again with the new commands.
fn sampled_begin(
    p: &mut Parts,
    kq: &mut [f64],
    kv: &mut [f64],
    kqt: &mut [f64; 7],
    kvt: &mut [f64; 6],
) -> Result<(), SimError> {
    let t = p.plant.t;
    let x = p.plant.stage();
    p.fwd.rates(&x, &p.plant.memory, p.step, t, Rates { q: &mut *kq, v: &mut *kv, qt: &mut *kqt, vt: &mut *kvt })?;
    if p.plant.steps.is_multiple_of(p.fwd.setup.control_every) {
        p.fwd.control(&x, &p.step.records, t, false);
        external_update(p.fwd.ctl, p.fwd.setup, p.plant, &p.step.records)?;
        for a in &p.fwd.ctl.arms {
            finite("robot.command", &a.command, t)?;
        }
        // the new commands change the stage-1 rates
        p.fwd.rates(
            &x,
            &p.plant.memory,
            p.step,
            t,
            Rates { q: &mut *kq, v: &mut *kv, qt: &mut *kqt, vt: &mut *kvt },
        )?;
    }
    Ok(())
}

/// `out = q (+) dq` on the reduced coordinates: the base (coordinates 0-6) by the free joint's
/// SE(3) exponential of `dq[0..6]`, every other coordinate (1-DOF, velocity index k - 1)
/// additively.
fn integrate_reduced(q: &[f64], dq: &[f64], out: &mut [f64]) {
    Joint::Free.integrate(&q[..7], &dq[..6], &mut out[..7]);
    for k in 7..q.len() {
        out[k] = q[k] + dq[k - 1];
    }
}

/// [`integrate_reduced`] in place.
fn integrate_reduced_in_place(q: &mut [f64], dq: &[f64]) {
    let qb: [f64; 7] = std::array::from_fn(|k| q[k]);
    Joint::Free.integrate(&qb, &dq[..6], &mut q[..7]);
    for k in 7..q.len() {
        q[k] += dq[k - 1];
    }
}
