//! Running a simulation to its end: the loop of record points, stop rules and progress
//! reports around [`Simulation::step`], shared by the serial run and the one with its records
//! on a second thread (`pipeline.rs`).

use super::{supervisor, Observer, SimError, Simulation, StopReason};

impl Simulation {
    /// Runs to the scenario's end (or its stop rule), showing the state every `record_dt` to
    /// `observer` and calling `progress(t)` at each record. On divergence the observer has seen
    /// everything up to the failure and the error is returned.
    pub fn run(
        &mut self,
        observer: &mut dyn Observer,
        mut progress: impl FnMut(f64),
    ) -> std::result::Result<StopReason, SimError> {
        let stop = self.run_while(observer, |t| {
            progress(t);
            true
        })?;
        Ok(stop.unwrap_or(StopReason::Duration))
    }

    /// [`Simulation::run`] that can be stopped: after each record `progress(t)` returns whether
    /// to go on; `Ok(None)` when it stopped the run (e.g. on an interrupt).
    pub fn run_while(
        &mut self,
        observer: &mut dyn Observer,
        progress: impl FnMut(f64) -> bool,
    ) -> std::result::Result<Option<StopReason>, SimError> {
        self.run_loop(|sim| sim.step_recording(Some(&mut *observer)).map(|()| true), progress)
    }

    /// The loop of [`Simulation::run_while`] with the record steps taken by `record_step`
    /// (`Ok(false)`: stop, as if `progress` had said so).
    pub(super) fn run_loop(
        &mut self,
        mut record_step: impl FnMut(&mut Self) -> std::result::Result<bool, SimError>,
        mut progress: impl FnMut(f64) -> bool,
    ) -> std::result::Result<Option<StopReason>, SimError> {
        let sc = &self.setup.scenario;
        let total = (sc.duration / sc.dt).round() as u64;
        let per_record = self.setup.control_every * self.setup.record_every;
        while self.plant.steps < total {
            if self.plant.steps.is_multiple_of(per_record) {
                if !record_step(self)? || !progress(self.plant.t) {
                    return Ok(None);
                }
                // the supervisor acts at every step; a finished release stops at a record
                match self.supervisor.phase() {
                    supervisor::Phase::Released { trigger, t, separated } => {
                        return Ok(Some(StopReason::Released { reason: trigger, t, separated }));
                    }
                    supervisor::Phase::Releasing { .. } => continue,
                    supervisor::Phase::Watching => {}
                }
                if let Some(w) = self.setup.scenario.stop_omega_deg {
                    if self.target_omega_world().norm().to_degrees() < w {
                        return Ok(Some(StopReason::Detumbled));
                    }
                }
            } else {
                self.step()?;
            }
        }
        // the duration ran out during a release: a release all the same
        Ok(Some(match self.supervisor.phase() {
            supervisor::Phase::Releasing { trigger, t } => {
                StopReason::Released { reason: trigger, t, separated: false }
            }
            _ => StopReason::Duration,
        }))
    }
}
