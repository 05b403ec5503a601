//! Scenario files: everything a run needs, as serde/TOML data with documented defaults.
//! Unknown keys are rejected; [`Scenario::validate`] names the field at fault.

use crate::contact::ContactParams;
use crate::control::impedance::ImpedanceParams;
use crate::control::reference::Following;
use crate::control::{BoundaryFn, Funnel, PpasmcGains, SmcGains};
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

/// Which tracking controller drives the arms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The sliding-mode baseline.
    Smc,
    /// Prescribed-performance adaptive sliding-mode control.
    Ppasmc,
}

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

/// Controller settings (paper Table 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// `smc` or `ppasmc`.
    pub kind: ControllerKind,
    /// Controller sample period [s] for the sampled integrators (zero-order hold; default
    /// 1e-3). The continuous integrators (the default `bdf2`, `rosenbrock2`, `linearly_implicit`)
    /// evaluate the controllers at every plant step instead and ignore it.
    pub dt: f64,
    /// SMC gains of the seven arm joints.
    pub smc_arm: SmcGains,
    /// SMC gains of the effector drive `x_c`.
    pub smc_claw: SmcGains,
    /// PPASMC gains of the seven arm joints.
    pub ppasmc_arm: PpasmcGains,
    /// PPASMC gains of the effector drive.
    pub ppasmc_claw: PpasmcGains,
    /// Performance boundary of the arm joints [rad] (Table 4 `p_arm`).
    pub boundary_arm: BoundaryFn,
    /// Performance boundary of the effector drive [m] (Table 4 `p_claw`).
    pub boundary_claw: BoundaryFn,
    /// Funnel scales and clamp margin.
    pub funnel: Funnel,
    /// How the wrist follows the coning face.
    pub following: Following,
    /// `true` (default): the wrist reference is computed from the measured orientation of
    /// link 4, so the wrist also takes out the tracking errors of arm joints 1-4 (which tilt the
    /// hand and unload a tip); `false`: from link 4's nominal (held) orientation.
    pub wrist_on_measured_arm: bool,
    /// Time constant of the first-order filter on the measured normal force fed to the
    /// impedance loop [s] (0: unfiltered; default 0.02).
    pub force_filter: f64,
    /// Initial inertia estimates (`beta_bar` of SMC, `beta_hat(0)` of PPASMC); the paper's
    /// `diagonal` by default. With a sampled (zero-order-hold) integrator use `apparent`.
    pub beta_estimate: BetaEstimate,
}

impl Default for ControlParams {
    fn default() -> Self {
        ControlParams {
            kind: ControllerKind::Ppasmc,
            dt: 1e-3,
            smc_arm: SmcGains::default(),
            smc_claw: SmcGains::default(),
            ppasmc_arm: PpasmcGains::default(),
            ppasmc_claw: PpasmcGains::paper_claw(),
            boundary_arm: BoundaryFn::PAPER_ARM,
            boundary_claw: BoundaryFn::PAPER_CLAW,
            funnel: Funnel::default(),
            following: Following::Orientation,
            wrist_on_measured_arm: true,
            force_filter: 0.02,
            beta_estimate: BetaEstimate::Diagonal,
        }
    }
}

/// The effector's plan (Table 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffectorPlan {
    /// `false`: the undeformable effector of Simulation 1 (drive locked at `xc_desired`, the
    /// impedance adjustment made by arm joints 1-4).
    pub deformable: bool,
    /// Initial drive position [m] (Table 4: 0.1).
    pub xc_initial: f64,
    /// Desired drive position [m] (Table 4: 0.17).
    pub xc_desired: f64,
    /// Quintic schedule from `xc_initial` to `xc_desired` over `[t0, t1]` [s] (default [10, 30]).
    pub schedule: [f64; 2],
    /// Initial distance of the palm from the face along the hand axis, beyond the tips'
    /// reach at `xc_desired` plus the tip radius [m]: 0 puts the tips on the face once the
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
    /// Classical fourth-order Runge-Kutta (contact and dynamics re-evaluated at each stage).
    Rk4,
    /// Semi-implicit (symplectic) Euler: one evaluation per step, first order.
    SemiImplicitEuler,
}

impl IntegratorKind {
    /// Whether the controllers run in continuous time (evaluated at every plant step and
    /// integrated with the plant) rather than sampled with a zero-order hold.
    pub fn is_continuous(self) -> bool {
        matches!(self, IntegratorKind::LinearlyImplicit | IntegratorKind::Rosenbrock2 | IntegratorKind::Bdf2)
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
    /// Simulated time [s].
    pub duration: f64,
    /// Plant integration step [s] (default 1e-3; with a sampled integrator it must divide
    /// `control.dt`).
    pub dt: f64,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Recording interval [s] (a multiple of `dt`, or of `control.dt` with a sampled integrator).
    pub record_dt: f64,
    /// Stop early once the target's |omega| falls below this [deg/s] (none by default).
    pub stop_omega_deg: Option<f64>,
    /// The robot.
    pub robot: RobotParams,
    /// The target.
    pub target: TargetParams,
    /// Contact laws.
    pub contact: ContactParams,
    /// Base treatment.
    pub base: BaseControl,
    /// Controllers.
    pub control: ControlParams,
    /// Effector plan.
    pub effector: EffectorPlan,
    /// Impedance loop.
    pub impedance: ImpedanceParams,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "ppasmc".into(),
            description: "Simulation 2: PPASMC, deformable effectors, 900 s".into(),
            duration: 900.0,
            dt: 1e-3,
            integrator: IntegratorKind::Bdf2,
            record_dt: 0.01,
            stop_omega_deg: None,
            robot: RobotParams::default(),
            target: TargetParams::default(),
            contact: ContactParams::default(),
            base: BaseControl::default(),
            control: ControlParams::default(),
            effector: EffectorPlan::default(),
            impedance: ImpedanceParams::default(),
        }
    }
}

/// Most records a run keeps in memory (one row of every channel per `record_dt`).
pub const MAX_RECORDS: f64 = 1e6;

/// Smallest plant step accepted [s].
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
        if let Some(w) = self.stop_omega_deg {
            pos("stop_omega_deg", w)?;
        }
        pos("base.omega_n", self.base.omega_n)?;
        pos("base.zeta", self.base.zeta)?;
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
        self.impedance.validate("impedance")?;
        // every table is checked, used by this run or not, so that a file never carries a bad
        // value silently (e.g. SMC gains in a PPASMC run)
        let c = &self.control;
        c.smc_arm.validate("control.smc_arm")?;
        c.smc_claw.validate("control.smc_claw")?;
        c.ppasmc_arm.validate("control.ppasmc_arm")?;
        c.ppasmc_claw.validate("control.ppasmc_claw")?;
        for (name, b) in [("control.boundary_arm", &c.boundary_arm), ("control.boundary_claw", &c.boundary_claw)] {
            b.validate().map_err(|(f, r)| bad(&format!("{name}.{f}"), r))?;
        }
        c.funnel.validate().map_err(|(f, r)| bad(&format!("control.funnel.{f}"), r))?;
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
