//! The control layer (paper Sec. 3, eqs. 8-30, Table 4), corrected: prescribed-performance
//! boundaries and error transformation, the SMC baseline, PPASMC with adaptation, impedance
//! force regulation with the exact map to the effector drive, reference generation, a
//! computed-torque baseline, and the controllers' configuration with the factory
//! [`build`]. Final equations and their derivation: `docs/control.md`.
//!
//! Controllers act per DOF on errors `e = x_r - x` and run at their own sample rate with a
//! zero-order hold ([`JointController::update`] is called once per control period); their
//! internal state (adaptive estimates) stays inside them and is public for logging.

pub mod boundary;
pub mod ppc;
pub mod smc;
pub mod ppasmc;
pub mod impedance;
pub mod jet;
pub mod reference;
pub mod computed_torque;
pub mod config;
pub mod base_hold;

pub use boundary::{Boundary, BoundaryFn};
pub use computed_torque::{ComputedTorque, CtGains};
pub use config::{build, ActuatorLimits, ComputedTorqueConfig, ControlLaw, ControllerKind, PpasmcConfig, SmcConfig};
pub use ppasmc::{Ppasmc, PpasmcGains};
pub use ppc::Funnel;
pub use smc::{Smc, SmcGains};

use serde::{Deserialize, Serialize};

/// The switching function of the reaching law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Switching {
    /// `sgn(s)`, as printed in the paper (chatters under a sampled controller).
    Sign,
    /// `sat(s / layer)`: linear inside the boundary layer `|s| < layer`, `sgn` outside.
    Saturation {
        /// Boundary-layer half-width (unit of `s`).
        layer: f64,
    },
}

impl Switching {
    /// `sw(s)`.
    #[inline]
    pub fn apply(&self, s: f64) -> f64 {
        match *self {
            Switching::Sign => {
                if s > 0.0 {
                    1.0
                } else if s < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Switching::Saturation { layer } => (s / layer).clamp(-1.0, 1.0),
        }
    }

    /// `d sw / d s`: `1 / layer` inside the saturation's layer, 0 elsewhere (and for `sgn`).
    #[inline]
    pub fn slope(&self, s: f64) -> f64 {
        match *self {
            Switching::Saturation { layer } if s.abs() < layer => 1.0 / layer,
            _ => 0.0,
        }
    }

    /// Slopes `(dQ/de, dQ/de_dot)` of a reaching law `beta (x_r_ddot + lambda e_dot + k s +
    /// epsilon sw(s))` with `s = lambda e + e_dot` at sliding value `s` (also the small-error
    /// limit of PPASMC's law).
    #[inline]
    pub fn reaching_slopes(&self, beta: f64, lambda: f64, k: f64, epsilon: f64, s: f64) -> (f64, f64) {
        let reach = k + epsilon * self.slope(s);
        (beta * reach * lambda, beta * (lambda + reach))
    }

    /// Checks the layer width.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        match *self {
            Switching::Sign => Ok(()),
            Switching::Saturation { layer } if layer.is_finite() && layer > 0.0 => Ok(()),
            Switching::Saturation { layer } => Err(("layer", format!("must be positive, got {layer}"))),
        }
    }
}

/// One arm's rigid-body dynamics at the state of a control update, for the controllers that
/// ask for it ([`JointController::needs_dynamics`]): with `a` this arm's DOFs (joints, then
/// the effector drive), the block `M_aa` of the reduced mass matrix and the bias `h_a` (the
/// velocity-product forces `C(q, v) v`, no contact) of the reduced dynamics `M v_dot + h = tau`.
#[derive(Clone, Copy, Debug)]
pub struct ArmDynamics<'a> {
    /// `M_aa`, row-major `n x n` [kg m^2 between joints, kg m joint-drive, kg on the drive].
    pub mass: &'a [f64],
    /// `h_a`, `n` values [N m on the joints; N on the drive].
    pub bias: &'a [f64],
}

/// A per-DOF tracking controller.
///
/// Two ways to run it: sampled, [`JointController::update`] once per control period (zero-order
/// hold); or continuous, [`JointController::linearize`] at every integrator step (the command
/// and its slopes, for a linearly implicit integrator) followed by
/// [`JointController::advance`].
pub trait JointController {
    /// Short name (`smc`, `ppasmc`, ...).
    fn name(&self) -> &'static str;
    /// Number of DOFs it drives.
    fn dofs(&self) -> usize;
    /// The commands `q` for errors `e`, rates `e_dot` and reference accelerations `xr_ddot`
    /// at time `t`, with their slopes `dq_de = dQ/de` and `dq_dedot = dQ/de_dot` (diagonal);
    /// changes no internal state except the logged sliding variables.
    #[allow(clippy::too_many_arguments)]
    fn linearize(
        &mut self,
        t: f64,
        e: &[f64],
        e_dot: &[f64],
        xr_ddot: &[f64],
        q: &mut [f64],
        dq_de: &mut [f64],
        dq_dedot: &mut [f64],
    );
    /// Advances the internal state (adaptive estimates) over `dt` \[s\] from the last
    /// `linearize` call.
    fn advance(&mut self, dt: f64);
    /// One control period starting at time `t` \[s\] and lasting `dt` \[s\]: from errors `e`,
    /// their rates `e_dot` and the reference accelerations `xr_ddot`, writes the commands `q`
    /// (held over the period) and advances any internal state over `dt`: the commands of
    /// `linearize` followed by `advance(dt)`, without the slopes.
    fn update(&mut self, t: f64, dt: f64, e: &[f64], e_dot: &[f64], xr_ddot: &[f64], q: &mut [f64]);
    /// Whether the simulation must hand over this arm's dynamics
    /// ([`JointController::set_dynamics`]) before every `linearize` / `update` (default
    /// `false`: the simulation computes nothing extra).
    fn needs_dynamics(&self) -> bool {
        false
    }
    /// This arm's dynamics at the state of the coming `linearize` / `update` (only called when
    /// [`JointController::needs_dynamics`]).
    fn set_dynamics(&mut self, _dynamics: &ArmDynamics<'_>) {}
    /// Number of internal states (adaptive estimates) that a multi-stage integrator carries
    /// as part of the ODE state (0 for memoryless laws).
    fn internal_len(&self) -> usize {
        0
    }
    /// Writes the internal states into `x` (`internal_len` values).
    fn internal_state(&self, _x: &mut [f64]) {}
    /// Writes the internal states' time derivatives at the last `linearize` into `r`.
    fn internal_rate(&self, _r: &mut [f64]) {}
    /// Sets the internal states from `x`, projected onto their admissible set.
    fn set_internal_state(&mut self, _x: &[f64]) {}
    /// For DOF `k`, an internal state `z` that enters the command as `Q = ... - z` (an
    /// integral action), as `(its index in the internal states, dz_dot/de, dz_dot/de_dot)` at
    /// the last `linearize` (small-error slopes), so that an implicit integrator can hold the
    /// integral loop's stiffness; `None` if there is none.
    fn integral_feedback(&self, _k: usize) -> Option<(usize, f64, f64)> {
        None
    }
    /// For DOF `k`, gains `(K_p [1/s^2], K_d [1/s])` if the feedback goes through the arm's
    /// inertia, `dQ/de = M_aa K_p`, `dQ/de_dot = M_aa K_d` (computed torque), so that an
    /// implicit integrator holds the whole block rather than its diagonal; `None` (the
    /// default) if the slopes of `linearize` are the feedback.
    fn inertia_feedback(&self, _k: usize) -> Option<(f64, f64)> {
        None
    }
    /// Resets the clamp-event counter to `n` (a multi-stage integrator counts each step once).
    fn set_clamp_events(&mut self, _n: u64) {}
    /// Hands over the actuator limits `|Q_k| <= q_max[k]` of its DOFs (joints \[N m\], drive
    /// \[N\]; `+inf`: none), called once at set-up. A controller with integral or adaptive
    /// states clips its commands to them and keeps its states from winding up against them
    /// (default: ignored; the simulation clips every command where it reaches the plant).
    fn set_limits(&mut self, _q_max: &[f64]) {}
    /// Conditional integration of DOF `k`, set before an update by an outer loop that has
    /// saturated: `direction = 1.0` stops the integral action from raising the command,
    /// `-1.0` from lowering it, `0.0` releases it (default: ignored, for laws without one).
    fn hold_integral(&mut self, _k: usize, _direction: f64) {}
    /// Sliding variables of the last update.
    fn sliding(&self) -> &[f64];
    /// How many (DOF, update) pairs had their error clamped at the funnel margin (0 for
    /// controllers without a funnel).
    fn clamp_events(&self) -> u64 {
        0
    }
}
