//! The dynamics a controller asks for ([`JointController::needs_dynamics`], e.g. computed
//! torque): the reduced mass matrix and bias at the state of the control evaluation, evaluated
//! once per evaluation on a workspace of its own (the simulation's own dynamics buffers are not
//! touched), and one arm's block handed to its controller. Set up only when a controller needs
//! it, so the SMC and PPASMC paths compute nothing extra; allocates nothing after set-up.

use crate::control::{ArmDynamics, JointController};
use crate::dynamics::{reduced_dynamics, Data};
use crate::model::Model;

/// Workspace for [`ArmDynamics`]: a dynamics workspace and one arm's block and bias.
pub(crate) struct DynamicsProbe {
    data: Data,
    mass: Vec<f64>,
    bias: Vec<f64>,
}

impl DynamicsProbe {
    /// A probe for `model` when one of `controllers` needs dynamics, for arms of `n` DOFs.
    pub(crate) fn for_controllers<'a>(
        model: &Model,
        n: usize,
        mut controllers: impl Iterator<Item = &'a (dyn JointController + Send + 'a)>,
    ) -> Option<Self> {
        controllers.any(|c| c.needs_dynamics()).then(|| DynamicsProbe {
            data: Data::new(model),
            mass: vec![0.0; n * n],
            bias: vec![0.0; n],
        })
    }

    /// Evaluates `M(q)` and `h(q, v)` of the reduced dynamics (no contact forces) at the reduced
    /// state `(q, v)`.
    pub(crate) fn evaluate(&mut self, model: &Model, q: &[f64], v: &[f64]) {
        reduced_dynamics(model, &mut self.data, q, v, None);
    }

    /// Hands the block of the reduced velocity indices `dofs` to `controller` if it asks for it.
    pub(crate) fn hand_over(&mut self, dofs: &[usize], controller: &mut dyn JointController) {
        if !controller.needs_dynamics() {
            return;
        }
        let n = dofs.len();
        for (r, &i) in dofs.iter().enumerate() {
            self.bias[r] = self.data.bias_r[i];
            for (c, &j) in dofs.iter().enumerate() {
                self.mass[r * n + c] = self.data.mass_matrix_r[(i, j)];
            }
        }
        controller.set_dynamics(&ArmDynamics { mass: &self.mass[..n * n], bias: &self.bias[..n] });
    }
}
