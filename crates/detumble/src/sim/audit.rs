//! What a user needs to audit a run's momentum: the spatial momentum of the robot and of the
//! target (world axes, about the world origin) at a simulation's current state, evaluated on
//! workspaces of its own, so that it can be called at any point of a run. (The recorder reads
//! the same quantities from the kinematics of the record point instead;
//! `tests/audit.rs` checks that both agree bit for bit.)

use super::Simulation;
use crate::dynamics::{forward_kinematics, momentum, Data};
use crate::math::Force;

/// Workspaces for the momentum of a simulation's two bodies, sized at set-up (no allocation
/// per evaluation).
pub struct MomentumProbe {
    rdata: Data,
    tdata: Data,
    q_tree: Vec<f64>,
    v_tree: Vec<f64>,
}

impl MomentumProbe {
    /// Workspaces sized for `sim`'s robot and target.
    pub fn new(sim: &Simulation) -> Self {
        let model = &sim.robot().model;
        MomentumProbe {
            rdata: Data::new(model),
            tdata: Data::new(&sim.target().model),
            q_tree: vec![0.0; model.nq()],
            v_tree: vec![0.0; model.nv()],
        }
    }

    /// The robot's and the target's spatial momentum at `sim`'s current state, world axes about
    /// the world origin: `lin` linear momentum \[N s\], `ang` angular momentum \[N m s\].
    pub fn evaluate(&mut self, sim: &Simulation) -> (Force, Force) {
        let model = &sim.robot().model;
        let red = model.reduction();
        red.expand_q(sim.q(), &mut self.q_tree);
        red.expand_v(sim.q(), sim.v(), &mut self.v_tree);
        forward_kinematics(model, &mut self.rdata, &self.q_tree, Some(&self.v_tree), None);
        let target = &sim.target().model;
        forward_kinematics(target, &mut self.tdata, sim.target_q(), Some(sim.target_v()), None);
        (momentum(model, &self.rdata), momentum(target, &self.tdata))
    }
}
