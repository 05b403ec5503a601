//! Scenario files: everything a run needs, as serde/TOML data with documented defaults.
//! Unknown keys are rejected; [`Scenario::validate`] names the field at fault.

pub use super::supervisor::SupervisorParams;
use crate::contact::{CollisionParams, ContactParams};
use crate::control::config::{old_spelling, OLD_SPELLINGS};
use crate::control::impedance::ImpedanceParams;
use crate::control::reference::Following;
use crate::control::{ActuatorLimits, BoundaryFn, ControlLaw, Funnel, PpasmcConfig, PpasmcGains, SmcConfig, SmcGains};
use crate::error::{num, Error, Result};
use crate::robot::RobotParams;
use crate::target::TargetParams;
use serde::{Deserialize, Serialize};

/// How the servicer's base is treated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BaseControl {
    /// `true`: an ideal attitude-and-position controller (a PD wrench on the base, e.g.
    /// reaction wheels and thrusters) holds the initial base pose, so the target's momentum
    /// leaves the system through it; `false`: the base floats freely.
    pub hold: bool,
    /// Natural frequency of the hold [rad/s] (default 0.5).
    pub omega_n: f64,
    /// Damping ratio of the hold (default 1).
    pub zeta: f64,
    /// `true` (default): the hold's position reference moves with the target's body origin (the box centre)
    /// (relative station keeping: the base keeps its initial offset from the target, so the
    /// hands stay centred on the faces); `false`: the base holds its initial inertial position.
    /// The attitude reference is the initial attitude either way.
    pub track_target: bool,
}

impl Default for BaseControl {
    fn default() -> Self {
        BaseControl { hold: true, omega_n: 0.5, zeta: 1.0, track_target: true }
    }
}

pub use crate::control::ControllerKind;

/// Which model estimate of each DOF's inertia the controllers start from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BetaEstimate {
    /// The apparent inertia `1 / (M^-1)_kk`: what DOF k's actuator drives when the other DOFs
    /// are free. Keeps the decentralized loops' coupled modes within ~3x their design bandwidth.
    Apparent,
    /// The diagonal element `M_kk` (the paper's wording, "principal elements of the mass
    /// matrix"). On this robot it makes one coupled mode ~570x faster than designed, which a
    /// 1 kHz sampled controller cannot stabilize (see docs/control.md).
    Diagonal,
}

/// Controller settings (paper Table 4): the control law with its gains, and the settings
/// every law shares. Reads the old flat spelling too (`control.kind`, `control.smc_arm`, ...;
/// see [`crate::control::config`]); writes the new one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawControl")]
pub struct ControlParams {
    /// Controller sample period \[s\] for the sampled integrators (zero-order hold; default
    /// 1e-3). The continuous integrators (the default `bdf3`, `bdf2`, `rosenbrock2`, ...)
    /// evaluate the controllers at every plant step instead and ignore it.
    pub dt: f64,
    /// How the wrist follows the coning face.
    pub following: Following,
    /// `true` (default): the wrist reference is computed from the measured orientation of
    /// link 4, so the wrist also takes out the tracking errors of arm joints 1-4 (which tilt the
    /// hand and unload a tip); `false`: from link 4's nominal (held) orientation.
    pub wrist_on_measured_arm: bool,
    /// Time constant of the first-order filter on the measured normal force fed to the
    /// impedance loop \[s\] (0: unfiltered; default 0.02).
    pub force_filter: f64,
    /// Initial inertia estimates (`beta_bar` of SMC, `beta_hat(0)` of PPASMC, computed torque's
    /// inertia before its first update); the paper's `diagonal` by default. With a sampled
    /// (zero-order-hold) integrator use `apparent`.
    pub beta_estimate: BetaEstimate,
    /// A blend of the two estimates instead of `beta_estimate`: `(1 - b) diagonal + b apparent`
    /// per DOF, `b` in [0, 1] (none by default). For studies between the two (the paper's SMC
    /// row sits between them; `sweeps/b2b4_transition.toml`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta_blend: Option<f64>,
    /// The control law and its gains (`[control.law]`, tagged by `kind`; default PPASMC with
    /// Table 4's gains).
    pub law: ControlLaw,
    /// Actuator limits of each arm (`[control.limits]`: joint torques \[N m\], drive force
    /// \[N\]); the defaults never bind in the paper's runs (`docs/control.md`).
    pub limits: ActuatorLimits,
}

impl Default for ControlParams {
    fn default() -> Self {
        ControlParams {
            dt: 1e-3,
            following: Following::Orientation,
            wrist_on_measured_arm: true,
            force_filter: 0.02,
            beta_estimate: BetaEstimate::Diagonal,
            beta_blend: None,
            law: ControlLaw::default(),
            limits: ActuatorLimits::default(),
        }
    }
}

/// `[control]` as written: the new fields and the old flat ones (all optional).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    law: Option<ControlLaw>,
    dt: Option<f64>,
    following: Option<Following>,
    wrist_on_measured_arm: Option<bool>,
    force_filter: Option<f64>,
    beta_estimate: Option<BetaEstimate>,
    beta_blend: Option<f64>,
    limits: Option<ActuatorLimits>,
    // the old spelling
    kind: Option<ControllerKind>,
    smc_arm: Option<SmcGains>,
    smc_claw: Option<SmcGains>,
    ppasmc_arm: Option<PpasmcGains>,
    ppasmc_claw: Option<PpasmcGains>,
    boundary_arm: Option<BoundaryFn>,
    boundary_claw: Option<BoundaryFn>,
    funnel: Option<Funnel>,
}

impl TryFrom<RawControl> for ControlParams {
    type Error = String;

    fn try_from(r: RawControl) -> std::result::Result<Self, String> {
        let d = ControlParams::default();
        let old = [
            r.kind.is_some(),
            r.smc_arm.is_some(),
            r.smc_claw.is_some(),
            r.ppasmc_arm.is_some(),
            r.ppasmc_claw.is_some(),
            r.boundary_arm.is_some(),
            r.boundary_claw.is_some(),
            r.funnel.is_some(),
        ];
        let law = match (r.law, old.iter().position(|&x| x)) {
            (Some(law), None) => law,
            (None, None) => d.law,
            (Some(_), Some(i)) => {
                let (o, n, _) = OLD_SPELLINGS[i];
                return Err(format!(
                    "control.{o} (the old spelling of control.law.{n}) beside [control.law]: write only \
                     [control.law]"
                ));
            }
            (None, Some(_)) => {
                // the old spelling: every given table must belong to the chosen kind
                let kind = r.kind.unwrap_or(ControllerKind::Ppasmc);
                for (i, _) in old.iter().enumerate().filter(|(_, &x)| x) {
                    old_spelling(&format!("control.{}", OLD_SPELLINGS[i].0), kind)?;
                }
                match ControlLaw::default_for(kind) {
                    ControlLaw::Smc(c) => ControlLaw::Smc(SmcConfig {
                        arm: r.smc_arm.unwrap_or(c.arm),
                        claw: r.smc_claw.unwrap_or(c.claw),
                    }),
                    ControlLaw::Ppasmc(c) => ControlLaw::Ppasmc(PpasmcConfig {
                        arm: r.ppasmc_arm.unwrap_or(c.arm),
                        claw: r.ppasmc_claw.unwrap_or(c.claw),
                        boundary_arm: r.boundary_arm.unwrap_or(c.boundary_arm),
                        boundary_claw: r.boundary_claw.unwrap_or(c.boundary_claw),
                        funnel: r.funnel.unwrap_or(c.funnel),
                    }),
                    other => other,
                }
            }
        };
        Ok(ControlParams {
            law,
            dt: r.dt.unwrap_or(d.dt),
            following: r.following.unwrap_or(d.following),
            wrist_on_measured_arm: r.wrist_on_measured_arm.unwrap_or(d.wrist_on_measured_arm),
            force_filter: r.force_filter.unwrap_or(d.force_filter),
            beta_estimate: r.beta_estimate.unwrap_or(d.beta_estimate),
            beta_blend: r.beta_blend,
            limits: r.limits.unwrap_or(d.limits),
        })
    }
}

/// The effector's plan (Table 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffectorPlan {
    /// `false`: the undeformable effector of Simulation 1 (drive locked at `xc_desired`, the
    /// impedance adjustment made by arm joints 1-4).
    pub deformable: bool,
    /// Initial drive position \[m\] (Table 4: 0.1).
    pub xc_initial: f64,
    /// Desired drive position \[m\] (Table 4: 0.17).
    pub xc_desired: f64,
    /// Quintic schedule from `xc_initial` to `xc_desired` over `[t0, t1]` \[s\] (default [10, 30]).
    pub schedule: [f64; 2],
    /// Initial distance of the palm from the face along the hand axis, beyond the tips'
    /// reach at `xc_desired` plus the tip radius \[m\]: 0 puts the tips on the face once the
    /// fingers reach `xc_desired` (default 0).
    pub standoff: f64,
}

impl Default for EffectorPlan {
    fn default() -> Self {
        EffectorPlan { deformable: true, xc_initial: 0.1, xc_desired: 0.17, schedule: [10.0, 30.0], standoff: 0.0 }
    }
}

/// Integrator choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Linearly implicit Euler with the controllers evaluated at every step (continuous-time
    /// control, as in the paper's Simulink model): the controllers' stiff feedback enters the
    /// step implicitly through its slopes, so Table 4's gains on the mass-matrix diagonal stay
    /// stable; contact and base hold are explicit. First order.
    LinearlyImplicit,
    /// Two-stage Rosenbrock-W method ROS2 with the controllers evaluated at both stages
    /// (continuous-time control): the controllers' stiff feedback is in the method's matrix,
    /// contact, dynamics, filters and adaptive estimates are explicit. Second order, two
    /// evaluations per step.
    Rosenbrock2,
    /// Linearly implicit two-step BDF2 (a W-method evaluated at the extrapolated state), with
    /// the controllers continuous and their feedback in its matrix like `rosenbrock2`; one
    /// evaluation per step, second order; the first step and the step after a contact event
    /// are taken by ROS2, and a recorded step also evaluates the loop at the state itself (so
    /// records are of the state, not of the extrapolation).
    Bdf2,
    /// Linearly implicit three-step BDF3, otherwise as `bdf2`: third order, one evaluation per
    /// step; the order rises from ROS2's through BDF2's in the two steps after a start.
    Bdf3,
    /// Linearly implicit four-step BDF4, otherwise as `bdf3`: fourth order.
    Bdf4,
    /// `bdf3` at `dt`, and while the grip is steady steps of `2 dt` by BDF3 on every other
    /// state of the history: no non-tip shape and no free tip within
    /// [`crate::sim::COARSE_CLEARANCE`] (plus its closing) of the target, the supervisor quiet,
    /// no funnel clamp in the last step, no rough grip, no restart in the last four steps
    /// (`docs/control.md` §7). Third order; a coarse step crosses no record point, and only
    /// the run loop takes one ([`crate::sim::Simulation::step`] is `bdf3`'s).
    BdfSteady,
    /// Classical fourth-order Runge-Kutta (contact and dynamics re-evaluated at each stage).
    Rk4,
    /// Semi-implicit (symplectic) Euler: one evaluation per step, first order.
    SemiImplicitEuler,
}

impl IntegratorKind {
    /// The plant step \[s\] a scenario that does not set `dt` gets with this integrator: 5 ms
    /// for `bdf_steady`, `bdf3` and `bdf4`, 1 ms for `bdf2`, `rosenbrock2` and
    /// `linearly_implicit` (the steps their accuracy was measured at, `docs/control.md` §7),
    /// and the controller's period `control_dt` \[s\] for the sampled ones.
    pub fn default_dt(self, control_dt: f64) -> f64 {
        match self {
            IntegratorKind::Bdf3 | IntegratorKind::Bdf4 | IntegratorKind::BdfSteady => 5e-3,
            IntegratorKind::Bdf2 | IntegratorKind::Rosenbrock2 | IntegratorKind::LinearlyImplicit => 1e-3,
            IntegratorKind::Rk4 | IntegratorKind::SemiImplicitEuler => control_dt,
        }
    }

    /// Whether the controllers run in continuous time (evaluated at every plant step and
    /// integrated with the plant) rather than sampled with a zero-order hold.
    pub fn is_continuous(self) -> bool {
        matches!(
            self,
            IntegratorKind::LinearlyImplicit
                | IntegratorKind::Rosenbrock2
                | IntegratorKind::Bdf2
                | IntegratorKind::Bdf3
                | IntegratorKind::Bdf4
                | IntegratorKind::BdfSteady
        )
    }
}

/// A complete run description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Short name (used for output folders).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Plant integration step \[s\]: 5e-3 by default, for the default `bdf_steady` (which also
    /// takes steps of `2 dt` while the grip is steady). A scenario file
    /// that does not set it gets [`IntegratorKind::default_dt`] of its integrator (1e-3 for
    /// `bdf2`, `control.dt` for a sampled one). With a sampled integrator it must divide
    /// `control.dt`.
    pub dt: f64,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Recording interval \[s\] (a multiple of `dt`, or of `control.dt` with a sampled integrator).
    pub record_dt: f64,
    /// `bdf2`, `bdf3`, `bdf4`, `bdf_steady`: steps between fresh mass matrices in the iteration
    /// matrix `W` (default 20; 1: every step). The step's right-hand side always uses the exact dynamics; a
    /// W-method keeps its order with an approximate `W` (`docs/control.md` §7).
    pub mass_matrix_refresh: u32,
    /// Stop early once the target's |omega| falls below this [deg/s] (none by default).
    pub stop_omega_deg: Option<f64>,
    /// The robot.
    pub robot: RobotParams,
    /// The target.
    pub target: TargetParams,
    /// Contact laws.
    pub contact: ContactParams,
    /// Collision geometry of the shafts, links, palms, wheels and base (`[collision]`; on by
    /// default).
    pub collision: CollisionParams,
    /// Base treatment.
    pub base: BaseControl,
    /// Controllers.
    pub control: ControlParams,
    /// Effector plan.
    pub effector: EffectorPlan,
    /// Impedance loop.
    pub impedance: ImpedanceParams,
    /// The grip supervisor (`[supervisor]`: triggers, persistence times, release motion; on by
    /// default with thresholds the paper's runs never reach).
    pub supervisor: SupervisorParams,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "ppasmc".into(),
            description: "Simulation 2: PPASMC, deformable effectors, 900 s".into(),
            duration: 900.0,
            dt: 5e-3,
            integrator: IntegratorKind::BdfSteady,
            record_dt: 0.01,
            mass_matrix_refresh: 20,
            stop_omega_deg: None,
            robot: RobotParams::default(),
            target: TargetParams::default(),
            contact: ContactParams::default(),
            collision: CollisionParams::default(),
            base: BaseControl::default(),
            control: ControlParams::default(),
            effector: EffectorPlan::default(),
            impedance: ImpedanceParams::default(),
            supervisor: SupervisorParams::default(),
        }
    }
}

/// Most records a run keeps in memory (one row of every channel per `record_dt`).
pub const MAX_RECORDS: f64 = 1e6;

/// Smallest plant step accepted \[s\].
pub const MIN_DT: f64 = 1e-7;

/// Most plant steps a run may take.
pub const MAX_STEPS: f64 = 1e10;

fn bad(field: &str, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { field: field.into(), reason: reason.into() }
}

impl Scenario {
    /// Checks the run parameters (the parameter structs are checked when built); errors name
    /// the field.
    pub fn validate(&self) -> Result<()> {
        let pos = |f: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(bad(f, format!("must be positive and finite, got {x}")))
            }
        };
        pos("duration", self.duration)?;
        pos("dt", self.dt)?;
        pos("record_dt", self.record_dt)?;
        pos("control.dt", self.control.dt)?;
        // sampled control: dt | control.dt | record_dt; continuous control: dt | record_dt
        let period = if self.integrator.is_continuous() {
            self.dt
        } else {
            let ratio = self.control.dt / self.dt;
            if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
                return Err(bad("dt", format!("must divide control.dt = {} s, got {} s", self.control.dt, self.dt)));
            }
            self.control.dt
        };
        let (what, ratio) =
            (if self.integrator.is_continuous() { "dt" } else { "control.dt" }, self.record_dt / period);
        if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
            return Err(bad(
                "record_dt",
                format!("must be a multiple of {what} = {period} s, got {} s", self.record_dt),
            ));
        }
        if !(1..=1_000_000).contains(&self.mass_matrix_refresh) {
            return Err(bad(
                "mass_matrix_refresh",
                format!("must be between 1 and 1000000 steps, got {}", self.mass_matrix_refresh),
            ));
        }
        if let Some(w) = self.stop_omega_deg {
            pos("stop_omega_deg", w)?;
        }
        pos("base.omega_n", self.base.omega_n)?;
        pos("base.zeta", self.base.zeta)?;
        if let Some(b) = self.control.beta_blend {
            if !(0.0..=1.0).contains(&b) {
                return Err(bad("control.beta_blend", format!("must be in [0, 1], got {}", num(b))));
            }
        }
        if !(self.control.force_filter.is_finite() && self.control.force_filter >= 0.0) {
            return Err(bad("control.force_filter", format!("must be >= 0, got {}", self.control.force_filter)));
        }
        let eff = self.robot.hand.geometry();
        for (f, x) in
            [("effector.xc_initial", self.effector.xc_initial), ("effector.xc_desired", self.effector.xc_desired)]
        {
            eff.check_xc(x).map_err(|r| bad(f, r))?;
        }
        let [t0, t1] = self.effector.schedule;
        if !(t0.is_finite() && t1.is_finite() && t0 >= 0.0 && t1 > t0) {
            return Err(bad("effector.schedule", format!("must satisfy 0 <= t0 < t1, got [{t0}, {t1}]")));
        }
        if !(self.effector.standoff.is_finite() && self.effector.standoff >= 0.0) {
            return Err(bad("effector.standoff", format!("must be >= 0, got {}", self.effector.standoff)));
        }
        self.contact.validate()?;
        self.collision.validate(self.robot.hand.tip_radius, self.robot.hand.r0)?;
        self.impedance.validate("impedance")?;
        self.supervisor.validate("supervisor")?;
        self.control.law.validate("control.law")?;
        self.control.limits.validate("control.limits")?;
        crate::files::check_run_name("name", &self.name)?;
        if self.description.chars().count() > 1000 {
            return Err(bad("description", "must be at most 1000 characters"));
        }
        // sizes of what a run allocates and steps through, from validated inputs
        let records = self.duration / self.record_dt;
        if records > MAX_RECORDS {
            return Err(bad(
                "record_dt",
                format!(
                    "{} s over duration = {} s gives {records:.3e} records; at most {MAX_RECORDS:e} are kept in \
                     memory: raise record_dt or shorten the run",
                    num(self.record_dt),
                    num(self.duration)
                ),
            ));
        }
        if self.dt < MIN_DT {
            return Err(bad("dt", format!("must be at least {MIN_DT:e} s, got {} s", num(self.dt))));
        }
        if self.duration / self.dt > MAX_STEPS {
            return Err(bad(
                "duration",
                format!("{} s at dt = {} s is more than {MAX_STEPS:e} steps", num(self.duration), num(self.dt)),
            ));
        }
        self.target.build()?;
        self.robot.build()?;
        Ok(())
    }
}
