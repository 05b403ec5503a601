//! Controller configuration and the factory: which law drives the arms, with its own gains, as
//! one tagged scenario table `[control.law]` (`kind = "smc" | "ppasmc" | "computed_torque"`),
//! and [`build`], which turns it into a running [`JointController`].
//!
//! Adding a controller: its file in `control/`, one variant of [`ControlLaw`] (and of
//! [`ControllerKind`]) with its gains, one arm in [`ControlLaw::validate`] and [`build`].
//!
//! The flat fields of earlier versions (`control.kind`, `control.smc_arm`, `control.smc_claw`,
//! `control.ppasmc_arm`, `control.ppasmc_claw`, `control.boundary_arm`,
//! `control.boundary_claw`, `control.funnel`) stay readable: [`old_spelling`] maps each to its
//! place in `[control.law]` (`docs/scenarios.md`).

use super::boundary::BoundaryFn;
use super::computed_torque::{ComputedTorque, CtGains};
use super::ppasmc::{Ppasmc, PpasmcGains};
use super::ppc::Funnel;
use super::smc::{Smc, SmcGains};
use super::JointController;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Which tracking controller drives the arms (the tag `kind` of `[control.law]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The sliding-mode baseline.
    Smc,
    /// Prescribed-performance adaptive sliding-mode control.
    Ppasmc,
    /// Computed torque: inverse-dynamics feed-forward with PD on the same errors.
    ComputedTorque,
}

impl ControllerKind {
    /// The scenario spelling (`smc`, `ppasmc`, `computed_torque`).
    pub fn as_str(self) -> &'static str {
        match self {
            ControllerKind::Smc => "smc",
            ControllerKind::Ppasmc => "ppasmc",
            ControllerKind::ComputedTorque => "computed_torque",
        }
    }
}

/// SMC gains (paper Table 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SmcConfig {
    /// Gains of the seven arm joints (unit of `s`: rad/s).
    pub arm: SmcGains,
    /// Gains of the effector drive `x_c` (unit of `s`: m/s).
    pub claw: SmcGains,
}

/// PPASMC gains and funnels (paper Table 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpasmcConfig {
    /// Gains of the seven arm joints.
    pub arm: PpasmcGains,
    /// Gains of the effector drive.
    pub claw: PpasmcGains,
    /// Performance boundary of the arm joints \[rad\] (Table 4 `p_arm`).
    pub boundary_arm: BoundaryFn,
    /// Performance boundary of the effector drive \[m\] (Table 4 `p_claw`).
    pub boundary_claw: BoundaryFn,
    /// Funnel scales and clamp margin [-].
    pub funnel: Funnel,
}

impl Default for PpasmcConfig {
    fn default() -> Self {
        PpasmcConfig {
            arm: PpasmcGains::default(),
            claw: PpasmcGains::paper_claw(),
            boundary_arm: BoundaryFn::PAPER_ARM,
            boundary_claw: BoundaryFn::PAPER_CLAW,
            funnel: Funnel::default(),
        }
    }
}

/// Actuator limits of one arm (`[control.limits]`): the most torque each joint's drive and the
/// most force the effector drive can deliver. Applied where the command reaches the plant
/// (`|Q| <= limit`) and handed to the controllers ([`JointController::set_limits`]), whose
/// anti-windup works on the saturated command.
///
/// Defaults (`docs/control.md`, "Actuator limits"): sized so that each joint can hold a design
/// tip force of 20 N at its lever to the fingertips with the arm stretched (links 0.8, 2.5,
/// 2.0, 1.0 m plus about 0.6 m of wrist and hand), rounded up; the effector drive so that it
/// can press with 20 N of total normal force (`Q = F_n dL/dx_c`, 1.1 to 1.8 N of drive per N
/// of normal force at `x_c` = 0.17 to 0.1 m) with margin. The paper's four runs peak at 2.7 N m on joint 1 and
/// 0.52 N on the drive, so the defaults never bind there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorLimits {
    /// Peak torque of arm joints 1-7 \[N m\] (default `[150, 125, 75, 35, 12, 12, 12]`;
    /// `inf` (not writable in TOML: use a large number) lifts a limit).
    pub joint_torque: [f64; 7],
    /// Peak force of the effector drive `x_c` \[N\] (default 40).
    pub drive_force: f64,
}

impl Default for ActuatorLimits {
    fn default() -> Self {
        ActuatorLimits { joint_torque: [150.0, 125.0, 75.0, 35.0, 12.0, 12.0, 12.0], drive_force: 40.0 }
    }
}

impl ActuatorLimits {
    /// No limits (every entry `+inf`): the unsaturated laws.
    pub const NONE: ActuatorLimits = ActuatorLimits { joint_torque: [f64::INFINITY; 7], drive_force: f64::INFINITY };

    /// The limits per controlled DOF of one arm: joints 1-7 \[N m\], then the drive \[N\].
    pub fn per_dof(&self) -> [f64; 8] {
        let mut out = [self.drive_force; 8];
        out[..7].copy_from_slice(&self.joint_torque);
        out
    }

    /// Checks that every limit is positive (`+inf` allowed, NaN not); errors name the field
    /// under `prefix` (e.g. `control.limits.joint_torque[2]`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let ok = |x: f64| x > 0.0 && !x.is_nan();
        if let Some(k) = self.joint_torque.iter().position(|&x| !ok(x)) {
            return Err(Error::InvalidParameter {
                field: format!("{prefix}.joint_torque[{k}]"),
                reason: format!("must be > 0 N m, got {}", self.joint_torque[k]),
            });
        }
        if !ok(self.drive_force) {
            return Err(Error::InvalidParameter {
                field: format!("{prefix}.drive_force"),
                reason: format!("must be > 0 N, got {}", self.drive_force),
            });
        }
        Ok(())
    }
}

/// Computed-torque gains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ComputedTorqueConfig {
    /// Gains of the seven arm joints.
    pub arm: CtGains,
    /// Gains of the effector drive.
    pub claw: CtGains,
}

/// The control law with its gains: the scenario table `[control.law]`, tagged by `kind`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControlLaw {
    /// The sliding-mode baseline ([`Smc`]).
    Smc(SmcConfig),
    /// Prescribed-performance adaptive sliding-mode control ([`Ppasmc`]).
    Ppasmc(PpasmcConfig),
    /// Computed torque ([`ComputedTorque`]).
    ComputedTorque(ComputedTorqueConfig),
}

impl Default for ControlLaw {
    fn default() -> Self {
        ControlLaw::Ppasmc(PpasmcConfig::default())
    }
}

impl ControlLaw {
    /// The law of `kind` with its documented default gains.
    pub fn default_for(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::Smc => ControlLaw::Smc(SmcConfig::default()),
            ControllerKind::Ppasmc => ControlLaw::Ppasmc(PpasmcConfig::default()),
            ControllerKind::ComputedTorque => ControlLaw::ComputedTorque(ComputedTorqueConfig::default()),
        }
    }

    /// Its tag.
    pub fn kind(&self) -> ControllerKind {
        match self {
            ControlLaw::Smc(_) => ControllerKind::Smc,
            ControlLaw::Ppasmc(_) => ControllerKind::Ppasmc,
            ControlLaw::ComputedTorque(_) => ControllerKind::ComputedTorque,
        }
    }

    /// Checks every gain; errors name the field under `prefix` (e.g. `control.law.arm.k`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let bad = |f: String, r: String| Error::InvalidParameter { field: f, reason: r };
        match self {
            ControlLaw::Smc(c) => {
                c.arm.validate(&format!("{prefix}.arm"))?;
                c.claw.validate(&format!("{prefix}.claw"))
            }
            ControlLaw::Ppasmc(c) => {
                c.arm.validate(&format!("{prefix}.arm"))?;
                c.claw.validate(&format!("{prefix}.claw"))?;
                for (name, b) in [("boundary_arm", &c.boundary_arm), ("boundary_claw", &c.boundary_claw)] {
                    b.validate().map_err(|(f, r)| bad(format!("{prefix}.{name}.{f}"), r))?;
                }
                c.funnel.validate().map_err(|(f, r)| bad(format!("{prefix}.funnel.{f}"), r))
            }
            ControlLaw::ComputedTorque(c) => {
                c.arm.validate(&format!("{prefix}.arm"))?;
                c.claw.validate(&format!("{prefix}.claw"))
            }
        }
    }
}

/// Builds the controller of one arm: `beta` holds the model estimates of its DOFs (the joints,
/// then the effector drive last; [kg m^2] and \[kg\]), which SMC uses as `beta_bar`, PPASMC as
/// `beta_hat(0)` and computed torque as its inertia until the first dynamics update; `prefix`
/// names the arm in errors (e.g. `control (arm 1)`).
pub fn build(law: &ControlLaw, beta: &[f64], prefix: &str) -> Result<Box<dyn JointController + Send>> {
    let n = beta.len();
    if n == 0 {
        return Err(Error::DimensionMismatch { quantity: format!("{prefix}.beta"), expected: 1, found: 0 });
    }
    // the arm's gains for the joints, the claw's for the drive
    fn per_dof<T: Copy>(n: usize, arm: T, claw: T) -> Vec<T> {
        let mut g = vec![arm; n - 1];
        g.push(claw);
        g
    }
    Ok(match law {
        ControlLaw::Smc(c) => Box::new(Smc::new(per_dof(n, c.arm, c.claw), beta.to_vec(), prefix)?),
        ControlLaw::Ppasmc(c) => {
            let b = per_dof(n, c.boundary_arm, c.boundary_claw);
            let ctl = Ppasmc::new(per_dof(n, c.arm, c.claw), b, c.funnel, beta.to_vec(), prefix)?;
            ctl.check_initial(0.0, &vec![0.0; n], prefix)?;
            Box::new(ctl)
        }
        ControlLaw::ComputedTorque(c) => Box::new(ComputedTorque::new(per_dof(n, c.arm, c.claw), beta, prefix)?),
    })
}

/// The old flat spellings of `[control]` that moved into `[control.law]`: (old key, new key
/// under `control.law`, the kind they belong to; `None`: the tag itself).
pub const OLD_SPELLINGS: [(&str, &str, Option<ControllerKind>); 8] = [
    ("kind", "kind", None),
    ("smc_arm", "arm", Some(ControllerKind::Smc)),
    ("smc_claw", "claw", Some(ControllerKind::Smc)),
    ("ppasmc_arm", "arm", Some(ControllerKind::Ppasmc)),
    ("ppasmc_claw", "claw", Some(ControllerKind::Ppasmc)),
    ("boundary_arm", "boundary_arm", Some(ControllerKind::Ppasmc)),
    ("boundary_claw", "boundary_claw", Some(ControllerKind::Ppasmc)),
    ("funnel", "funnel", Some(ControllerKind::Ppasmc)),
];

/// Maps a dotted scenario path in the old flat spelling (`control.kind`, `control.smc_arm.k`,
/// ...) to the new one (`control.law.kind`, `control.law.arm.k`, ...) for a run whose law is
/// `current`: `Ok(None)` when `path` is not an old spelling, an error naming the new
/// spelling when it belongs to another controller than `current`.
pub fn old_spelling(path: &str, current: ControllerKind) -> std::result::Result<Option<String>, String> {
    let Some(rest) = path.strip_prefix("control.") else { return Ok(None) };
    let (head, tail) = match rest.find(['.', '[']) {
        Some(i) => (&rest[..i], &rest[i..]),
        None => (rest, ""),
    };
    let Some(&(old, new, kind)) = OLD_SPELLINGS.iter().find(|(o, _, _)| *o == head) else { return Ok(None) };
    match kind {
        Some(k) if k != current => Err(format!(
            "control.{old} is the old spelling of control.law.{new} of an {} controller, but this run's \
             controller is control.law.kind = \"{}\" (switch it first with control.law.kind = \"{}\")",
            k.as_str(),
            current.as_str(),
            k.as_str()
        )),
        _ => Ok(Some(format!("control.law.{new}{tail}"))),
    }
}
