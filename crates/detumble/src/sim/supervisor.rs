//! The grip supervisor (`[supervisor]`): watches the closed loop for the loss of a regular grip
//! and lets go safely. A small state machine evaluated after every plant step, allocating
//! nothing:
//!
//! - *watching* (from the first contact on, tip or not): each trigger's condition must hold
//!   without a break for its persistence time before it fires, so a single spike does not
//!   release; a non-tip contact (a shaft, link, palm, wheel or the base touching the target,
//!   `[collision]`) fires at once;
//! - *releasing*: the drive reference is driven to its open end (`x_c = xc_min`) along a
//!   quintic over `open_time`, and the palms back off along the hand axis (which the wrist
//!   following keeps along the pressed face's normal) by `backoff_distance` at a mean speed
//!   `backoff_speed` (a quintic too); the impedance adjustment is frozen at its value at the
//!   trigger. The phase lasts until nothing (tip or other shape) has touched for `settle_time`,
//!   or `max_release_time`;
//! - *released*: the run stops (at the next record) with
//!   [`super::StopReason::Released`].

use crate::contact::ShapeId;
use crate::error::{num, Error, Result};
use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Supervisor settings (`[supervisor]`): each trigger's threshold and persistence time, and
/// the release motion. A threshold set very large (e.g. 1e9) turns its trigger off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorParams {
    /// `true` (default): watch and release; `false`: runs end only as duration, detumbled or
    /// diverged.
    pub enabled: bool,
    /// Normal-force trigger: total normal force on one effector above this multiple of
    /// `impedance.force_ref` (`F_pr`) [-] (default 10, i.e. 4 N for the paper's 0.4 N; the
    /// paper's runs hold at most ~1.2 F_pr for 0.5 s).
    pub normal_force_factor: f64,
    /// Persistence of the normal-force trigger \[s\] (default 0.5).
    pub normal_force_time: f64,
    /// Impedance trigger: adjustment `dx` within this distance of either of
    /// `impedance.limits` \[m\] (default 1e-3).
    pub impedance_eps: f64,
    /// Persistence of the impedance trigger \[s\] (default 2).
    pub impedance_time: f64,
    /// Drive trigger: drive position `x_c` or its reference within this distance of either end
    /// of its range `[xc_min, xc_max]` \[m\] (default 1e-3).
    pub drive_eps: f64,
    /// Persistence of the drive trigger \[s\] (default 2).
    pub drive_time: f64,
    /// Funnel-clamp trigger (PPASMC): clamp events of one arm's controller per second of
    /// simulated time above this, averaged over `clamp_window` [1/s] (default 100, 1.25 % of the
    /// 8 DOFs' updates at 1 kHz; the paper's runs have none).
    pub clamp_rate: f64,
    /// The window over which the clamp rate is averaged, consecutive windows from first
    /// contact \[s\] (default 2).
    pub clamp_window: f64,
    /// Drift trigger: the target's position relative to the base (world) moved by more than
    /// this from where it was at first contact \[m\] (default 0.1).
    pub drift: f64,
    /// Persistence of the drift trigger \[s\] (default 1).
    pub drift_time: f64,
    /// Actuator trigger: one arm with a joint torque or drive force command at its actuator
    /// limit (`control.limits`; any of its DOFs) without a break for this long \[s\] (default
    /// 1e9: off, because SMC under full pose following works through seconds of bang-bang
    /// saturation on its way to contact; 0.5 is a useful setting otherwise). Watched from the
    /// start of the run, not only after first contact: an arm that cannot follow its references
    /// is aborted before its errors grow.
    pub saturation_time: f64,
    /// Release: how far the palms back off along the hand axis \[m\] (default 0.1).
    pub backoff_distance: f64,
    /// Release: mean back-off speed [m/s] (default 0.05; the motion is a quintic over
    /// `backoff_distance / backoff_speed`).
    pub backoff_speed: f64,
    /// Release: time to drive `x_c` from its reference at the trigger to `xc_min` \[s\]
    /// (default 2, a quintic).
    pub open_time: f64,
    /// Release: how long no tip may touch before the run stops \[s\] (default 1).
    pub settle_time: f64,
    /// Release: the longest release phase; the run stops then even if a tip still touches
    /// \[s\] (default 20).
    pub max_release_time: f64,
}

impl Default for SupervisorParams {
    fn default() -> Self {
        SupervisorParams {
            enabled: true,
            normal_force_factor: 10.0,
            normal_force_time: 0.5,
            impedance_eps: 1e-3,
            impedance_time: 2.0,
            drive_eps: 1e-3,
            drive_time: 2.0,
            clamp_rate: 100.0,
            clamp_window: 2.0,
            drift: 0.1,
            drift_time: 1.0,
            saturation_time: 1e9,
            backoff_distance: 0.1,
            backoff_speed: 0.05,
            open_time: 2.0,
            settle_time: 1.0,
            max_release_time: 20.0,
        }
    }
}

impl SupervisorParams {
    /// Checks every field (positive and finite, `settle_time < max_release_time`); the error
    /// names `prefix.field`.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let fields = [
            ("normal_force_factor", self.normal_force_factor),
            ("normal_force_time", self.normal_force_time),
            ("impedance_eps", self.impedance_eps),
            ("impedance_time", self.impedance_time),
            ("drive_eps", self.drive_eps),
            ("drive_time", self.drive_time),
            ("clamp_rate", self.clamp_rate),
            ("clamp_window", self.clamp_window),
            ("drift", self.drift),
            ("drift_time", self.drift_time),
            ("saturation_time", self.saturation_time),
            ("backoff_distance", self.backoff_distance),
            ("backoff_speed", self.backoff_speed),
            ("open_time", self.open_time),
            ("settle_time", self.settle_time),
            ("max_release_time", self.max_release_time),
        ];
        for (f, x) in fields {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::InvalidParameter {
                    field: format!("{prefix}.{f}"),
                    reason: format!("must be > 0 and finite, got {}", num(x)),
                });
            }
        }
        if self.settle_time >= self.max_release_time {
            return Err(Error::InvalidParameter {
                field: format!("{prefix}.settle_time"),
                reason: format!(
                    "must be less than max_release_time = {} s, got {} s",
                    num(self.max_release_time),
                    num(self.settle_time)
                ),
            });
        }
        Ok(())
    }
}

/// What made the supervisor release (effectors and arms numbered from 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Trigger {
    /// Total normal force on the effector above `normal_force_factor` F_pr for `normal_force_time`.
    NormalForce {
        /// Effector (1 or 2).
        effector: usize,
    },
    /// Impedance adjustment within `impedance_eps` of a limit for `impedance_time`.
    ImpedanceLimit {
        /// Effector (1 or 2).
        effector: usize,
    },
    /// Drive `x_c` (or its reference) within `drive_eps` of an end of its range for `drive_time`.
    DriveLimit {
        /// Effector (1 or 2).
        effector: usize,
    },
    /// Funnel clamp events faster than `clamp_rate` over a `clamp_window` (PPASMC).
    ClampRate {
        /// Arm (1 or 2).
        arm: usize,
    },
    /// The target drifted in the grasp by more than `drift` for `drift_time`.
    Drift,
    /// Commands of the arm at their actuator limits for `saturation_time`.
    ActuatorLimit {
        /// Arm (1 or 2).
        arm: usize,
        /// The arm's DOF at its limit when it fired (1-7: joints, 8: the drive).
        dof: usize,
    },
    /// A robot shape other than a tip (finger shaft, link, palm, wheel, base; `[collision]`)
    /// touched the target: fires at the first step that ends in such a contact.
    NonTipContact {
        /// The shape, e.g. `arm1_finger0_shaft` (serialized as its name).
        shape: ShapeId,
    },
}

impl Trigger {
    /// A one-line description with the thresholds of `p`, e.g. `normal force on effector 1
    /// above 10 F_pr for 0.5 s`.
    pub fn message(&self, p: &SupervisorParams) -> String {
        match *self {
            Trigger::NormalForce { effector } => format!(
                "normal force on effector {effector} above {} F_pr for {} s",
                num(p.normal_force_factor),
                num(p.normal_force_time)
            ),
            Trigger::ImpedanceLimit { effector } => format!(
                "impedance adjustment of effector {effector} within {} m of its limit for {} s",
                num(p.impedance_eps),
                num(p.impedance_time)
            ),
            Trigger::DriveLimit { effector } => format!(
                "drive x_c of effector {effector} within {} m of the end of its range for {} s",
                num(p.drive_eps),
                num(p.drive_time)
            ),
            Trigger::ClampRate { arm } => format!(
                "funnel clamp events of arm {arm} faster than {} per s over {} s",
                num(p.clamp_rate),
                num(p.clamp_window)
            ),
            Trigger::Drift => {
                format!("target drifted in the grasp by more than {} m for {} s", num(p.drift), num(p.drift_time))
            }
            Trigger::ActuatorLimit { arm, dof } => {
                let what = if dof == 8 { "drive force".to_string() } else { format!("joint {dof} torque") };
                format!(
                    "arm {arm} commands at their actuator limits for {} s ({what} at the end)",
                    num(p.saturation_time)
                )
            }
            Trigger::NonTipContact { shape } => format!("non-tip contact: {} touched the target", shape.name()),
        }
    }
}

/// What the supervisor reads after a step (effector/arm `a` at index `a`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Inputs {
    /// Simulated time \[s\].
    pub t: f64,
    /// Whether any tip or other robot shape touches [-].
    pub touching: bool,
    /// The first non-tip shape touching the target, if any.
    pub non_tip: Option<ShapeId>,
    /// Total normal force of each effector's tips \[N\].
    pub normal_force: [f64; 2],
    /// Impedance adjustment of each effector \[m\].
    pub dx: [f64; 2],
    /// Measured drive position of each effector \[m\].
    pub xc: [f64; 2],
    /// Drive reference of each effector \[m\].
    pub xc_ref: [f64; 2],
    /// Cumulative funnel clamp events of each arm's controller [-].
    pub clamp_events: [u64; 2],
    /// Target position relative to the base, world \[m\].
    pub relative_position: Vec3,
    /// Per arm: the first DOF (0-7) whose command is at its actuator limit, if any.
    pub saturated: [Option<usize>; 2],
}

/// Where the supervisor is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    /// Watching (before first contact: waiting for it).
    Watching,
    /// Releasing since `t` \[s\] because of `trigger`.
    Releasing {
        /// Why.
        trigger: Trigger,
        /// When it fired \[s\].
        t: f64,
    },
    /// Released: `separated` tells whether no tip touched for `settle_time` before
    /// `max_release_time` ran out.
    Released {
        /// Why.
        trigger: Trigger,
        /// When it fired \[s\].
        t: f64,
        /// Whether the tips separated (no tip touching for `settle_time`).
        separated: bool,
    },
}

/// Slack of the time comparisons \[s\], so that `n` steps of `dt` count as `n dt` despite
/// round-off.
const TIME_EPS: f64 = 1e-9;

/// The supervisor's state machine (fixed-size state: no allocation after set-up).
#[derive(Clone, Debug)]
pub struct Supervisor {
    /// Its settings.
    pub params: SupervisorParams,
    /// The effectors' force reference `F_pr` \[N\].
    force_ref: f64,
    /// Impedance adjustment limits \[m\].
    dx_limits: [f64; 2],
    /// Drive range `[xc_min, xc_max]` \[m\].
    xc_range: [f64; 2],
    phase: Phase,
    /// Since when each persistent condition has held (NaN: not holding): normal force,
    /// impedance, drive per effector; drift.
    since: [[f64; 2]; 3],
    drift_since: f64,
    /// Per arm: since when one of its commands has been at its limit (NaN: none is).
    saturated_since: [f64; 2],
    /// Relative target position at first contact \[m\] (None before it).
    grasp: Option<Vec3>,
    /// Start of the current clamp window \[s\] and each arm's count then.
    window: (f64, [u64; 2]),
    /// Since when no tip has touched during the release (NaN: a tip touches).
    clear_since: f64,
}

impl Supervisor {
    /// A supervisor watching with `params`, for effectors with force reference `force_ref`
    /// \[N\], impedance limits `dx_limits` \[m\] and drive range `xc_range` \[m\].
    pub fn new(params: SupervisorParams, force_ref: f64, dx_limits: [f64; 2], xc_range: [f64; 2]) -> Self {
        Supervisor {
            params,
            force_ref,
            dx_limits,
            xc_range,
            phase: Phase::Watching,
            since: [[f64::NAN; 2]; 3],
            drift_since: f64::NAN,
            saturated_since: [f64::NAN; 2],
            grasp: None,
            window: (f64::NAN, [0; 2]),
            clear_since: f64::NAN,
        }
    }

    /// Whether it is watching with no persistent condition holding (no trigger's time running):
    /// then a step of `2 dt` (`bdf_steady`) delays a release by at most `dt`, the time a
    /// condition that begins within it is seen late.
    pub fn quiet(&self) -> bool {
        matches!(self.phase, Phase::Watching)
            && self.since.iter().flatten().all(|s| s.is_nan())
            && self.drift_since.is_nan()
            && self.saturated_since.iter().all(|s| s.is_nan())
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Whether it is releasing.
    pub fn releasing(&self) -> bool {
        matches!(self.phase, Phase::Releasing { .. })
    }

    /// One evaluation after a step: returns the trigger when one fires now (the phase then
    /// becomes [`Phase::Releasing`]); during a release, ends it when due.
    pub fn update(&mut self, x: &Inputs) -> Option<Trigger> {
        if !self.params.enabled {
            return None;
        }
        match self.phase {
            Phase::Watching => {
                let fired = self.watch(x);
                if let Some(trigger) = fired {
                    self.phase = Phase::Releasing { trigger, t: x.t };
                }
                fired
            }
            Phase::Releasing { trigger, t } => {
                if x.touching {
                    self.clear_since = f64::NAN;
                } else if self.clear_since.is_nan() {
                    self.clear_since = x.t;
                }
                let p = &self.params;
                let separated = !self.clear_since.is_nan() && x.t - self.clear_since >= p.settle_time - TIME_EPS;
                if separated || x.t - t >= p.max_release_time - TIME_EPS {
                    self.phase = Phase::Released { trigger, t, separated };
                }
                None
            }
            Phase::Released { .. } => None,
        }
    }

    /// The watching phase: persistence timers and the clamp window.
    fn watch(&mut self, x: &Inputs) -> Option<Trigger> {
        let p = self.params;
        let t = x.t;
        // `since` is the start of an unbroken run of `cond`; fires after `time`
        let persist = |since: &mut f64, cond: bool, time: f64| {
            if !cond {
                *since = f64::NAN;
                return false;
            }
            if since.is_nan() {
                *since = t;
            }
            t - *since >= time - TIME_EPS
        };
        // actuator saturation (any command of the arm at its limit, whichever DOF), from the
        // start of the run
        for a in 0..2 {
            if persist(&mut self.saturated_since[a], x.saturated[a].is_some(), p.saturation_time) {
                return Some(Trigger::ActuatorLimit { arm: a + 1, dof: x.saturated[a].map_or(0, |k| k + 1) });
            }
        }
        let grasp = match self.grasp {
            Some(g) => g,
            None if x.touching => {
                self.grasp = Some(x.relative_position);
                self.window = (x.t, x.clamp_events);
                x.relative_position
            }
            // nothing to watch before the first contact
            None => return None,
        };
        if let Some(shape) = x.non_tip {
            return Some(Trigger::NonTipContact { shape });
        }
        let near = |v: f64, [lo, hi]: [f64; 2], eps: f64| v <= lo + eps || v >= hi - eps;
        for a in 0..2 {
            let effector = a + 1;
            let force = x.normal_force[a] > p.normal_force_factor * self.force_ref;
            if persist(&mut self.since[0][a], force, p.normal_force_time) {
                return Some(Trigger::NormalForce { effector });
            }
            let imp = near(x.dx[a], self.dx_limits, p.impedance_eps);
            if persist(&mut self.since[1][a], imp, p.impedance_time) {
                return Some(Trigger::ImpedanceLimit { effector });
            }
            let drive = near(x.xc[a], self.xc_range, p.drive_eps) || near(x.xc_ref[a], self.xc_range, p.drive_eps);
            if persist(&mut self.since[2][a], drive, p.drive_time) {
                return Some(Trigger::DriveLimit { effector });
            }
        }
        if persist(&mut self.drift_since, (x.relative_position - grasp).norm() > p.drift, p.drift_time) {
            return Some(Trigger::Drift);
        }
        let (t0, counts) = self.window;
        if t - t0 >= p.clamp_window - TIME_EPS {
            let span = t - t0;
            self.window = (t, x.clamp_events);
            for a in 0..2 {
                let rate = x.clamp_events[a].saturating_sub(counts[a]) as f64 / span;
                if rate > p.clamp_rate {
                    return Some(Trigger::ClampRate { arm: a + 1 });
                }
            }
        }
        None
    }
}

/// The release motion, fixed at the trigger (per arm `a` at index `a`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ReleasePlan {
    /// Time of the trigger \[s\].
    pub(crate) t0: f64,
    /// The axial palm offset of each arm's joints 1-4 references at the trigger \[m\].
    pub(crate) axial0: [f64; 2],
    /// Each drive's reference at the trigger \[m\].
    pub(crate) xc0: [f64; 2],
    /// The open end of the drive `xc_min` \[m\].
    pub(crate) xc_open: f64,
    /// Back-off distance \[m\] and duration \[s\].
    pub(crate) backoff: (f64, f64),
    /// Time to open the drive \[s\].
    pub(crate) open_time: f64,
}

impl ReleasePlan {
    /// The palm's axial offset jet of arm `a` at `t` (frozen offset minus the back-off) [m, m/s, m/s^2].
    pub(crate) fn axial(&self, a: usize, t: f64) -> (f64, f64, f64) {
        let q = crate::control::reference::Quintic {
            t0: self.t0,
            t1: self.t0 + self.backoff.1,
            x0: self.axial0[a],
            x1: self.axial0[a] - self.backoff.0,
        };
        q.eval(t)
    }

    /// The back-off jet alone (from 0 to `-distance`) at `t` [m, m/s, m/s^2].
    pub(crate) fn backoff(&self, t: f64) -> (f64, f64, f64) {
        let (x, v, a) = self.axial(0, t);
        (x - self.axial0[0], v, a)
    }

    /// The drive reference jet of arm `a` at `t` [m, m/s, m/s^2].
    pub(crate) fn drive(&self, a: usize, t: f64) -> (f64, f64, f64) {
        let q = crate::control::reference::Quintic {
            t0: self.t0,
            t1: self.t0 + self.open_time,
            x0: self.xc0[a],
            x1: self.xc_open,
        };
        q.eval(t)
    }
}

impl super::Simulation {
    /// The grip supervisor.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// Evaluates the supervisor after a step; on a trigger, fixes the release motion.
    pub(crate) fn supervise(&mut self) {
        // a rough grip (a non-tip shape touching, or a release under way) is stepped finer by
        // the multistep integrators (`Bdf::set_rough`)
        let n_tips = self.setup.contact.tips.len();
        let rough = !matches!(self.supervisor.phase(), Phase::Watching)
            || self.contacts.records[n_tips..].iter().any(|r| r.in_contact);
        self.integrator.set_rough(rough);
        if !self.supervisor.params.enabled {
            return;
        }
        let (q, qt, records) = (&self.plant.q, &self.plant.qt, &self.contacts.records);
        let robot = &self.setup.robot;
        let arms = &self.ctl.arms;
        let sc_limits = self.setup.scenario.control.limits.per_dof();
        let normal = |a: usize| records[3 * a..3 * a + 3].iter().map(|r| r.normal_force).sum::<f64>();
        let contact = &self.setup.contact;
        let shapes = &records[contact.tips.len()..];
        let x = Inputs {
            t: self.plant.t,
            touching: records.iter().any(|r| r.gap < 0.0),
            non_tip: shapes.iter().position(|r| r.in_contact).map(|s| contact.shapes[s].id),
            normal_force: [normal(0), normal(1)],
            dx: [arms[0].impedance.dx, arms[1].impedance.dx],
            xc: [q[robot.arms[0].coords[7]], q[robot.arms[1].coords[7]]],
            xc_ref: [arms[0].reference[7].0, arms[1].reference[7].0],
            clamp_events: [arms[0].controller.clamp_events(), arms[1].controller.clamp_events()],
            relative_position: Vec3::new(qt[0] - q[0], qt[1] - q[1], qt[2] - q[2]),
            saturated: std::array::from_fn(|a| (0..8).find(|&k| arms[a].command[k].abs() >= sc_limits[k])),
        };
        if self.supervisor.update(&x).is_none() {
            return;
        }
        // the release motion starts from the references in force now
        let sc = &self.setup.scenario;
        let eff = &robot.effector;
        let p = self.supervisor.params;
        let axial = |a: usize| {
            if sc.effector.deformable {
                0.0
            } else {
                eff.axial_reach(self.setup.xc_schedule.eval(x.t).0) - eff.axial_reach(sc.effector.xc_initial)
                    + arms[a].impedance.dx
            }
        };
        self.ctl.release = Some(ReleasePlan {
            t0: x.t,
            axial0: [axial(0), axial(1)],
            xc0: x.xc_ref,
            xc_open: eff.xc_min,
            backoff: (p.backoff_distance, p.backoff_distance / p.backoff_speed),
            open_time: p.open_time,
        });
    }
}

impl super::StopReason {
    /// The supervisor's trigger time \[s\] of a released run (the end of its grasp), else None.
    pub fn release_time(&self) -> Option<f64> {
        match *self {
            super::StopReason::Released { t, .. } => Some(t),
            _ => None,
        }
    }

    /// The status word of run outputs: `duration`, `detumbled` or `released`.
    pub fn status(&self) -> &'static str {
        match self {
            super::StopReason::Duration => "duration",
            super::StopReason::Detumbled => "detumbled",
            super::StopReason::Released { .. } => "released",
        }
    }

    /// For a release, its message with the thresholds of `p`, e.g. `released at t = 61.230 s:
    /// normal force on effector 1 above 10 F_pr for 0.5 s (tips separated)`.
    pub fn message(&self, p: &SupervisorParams) -> Option<String> {
        match self {
            super::StopReason::Released { reason, t, separated } => Some(format!(
                "released at t = {t:.3} s: {} ({})",
                reason.message(p),
                if *separated { "tips separated" } else { "a tip still touched at max_release_time" }
            )),
            _ => None,
        }
    }
}
