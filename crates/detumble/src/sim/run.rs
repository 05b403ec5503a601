//! Running a simulation to its end: the loop of record points, stop rules and progress
//! reports around [`Simulation::step`], shared by the serial run and the one with its records
//! on a second thread (`pipeline.rs`); and the coarse steps of `bdf_steady`, which only the
//! run loop takes.

use super::{supervisor, Observer, SimError, Simulation, StopReason};

/// Under `bdf_steady`, the least distance \[m\] between the target and every non-tip shape, and
/// every tip not in contact, for a step of `2 dt`, beyond twice the distance it closed at its
/// last speed over that step (the speed from the gaps at the last two steps).
pub const COARSE_CLEARANCE: f64 = 0.005;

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
        self.run_loop(|sim| sim.run_step(Some(&mut *observer)).map(|()| true), progress)
    }

    /// The loop of [`Simulation::run_while`] with the record steps taken by `record_step`
    /// (`Ok(false)`: stop, as if `progress` had said so).
    pub(super) fn run_loop(
        &mut self,
        mut record_step: impl FnMut(&mut Self) -> std::result::Result<bool, SimError>,
        mut progress: impl FnMut(f64) -> bool,
    ) -> std::result::Result<Option<StopReason>, SimError> {
        let (total, per_record) = (self.setup.total_steps(), self.setup.per_record());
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
                self.run_step(None)?;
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

    /// The step of the run loop: [`Simulation::step_recording`] over `dt`, or under
    /// `bdf_steady` over `2 dt` where `coarse_span` allows it.
    pub(crate) fn run_step(&mut self, observer: Option<&mut dyn Observer>) -> std::result::Result<(), SimError> {
        let span = self.coarse_span();
        self.step_spanning(observer, span)?;
        // (counted after the step: an observer of this step sees the steps before it)
        self.coarse_taken += u64::from(span == 2);
        Ok(())
    }

    /// 2 if the next step may span `2 dt`: the run allowing coarse steps at all
    /// (`Integrator::coarse_capable`: `bdf_steady`, records every even number of steps, no
    /// stick-slip friction), the integrator ready for one (`Integrator::coarse_ready`: the
    /// history in place, the grip not rough), the step starting on an even step and ending
    /// within the duration, the supervisor quiet ([`supervisor::Supervisor::quiet`]), no funnel
    /// clamp in the last step, and every non-tip shape and every tip not in contact farther
    /// from the target than [`COARSE_CLEARANCE`] plus twice what it would close over the step
    /// at its last speed; 1 otherwise.
    fn coarse_span(&mut self) -> usize {
        if !self.integrator.coarse_capable() {
            return 1;
        }
        let (sc, p) = (&self.setup.scenario, &self.plant);
        let on_grid = p.steps.is_multiple_of(2) && p.steps + 2 <= self.setup.total_steps();
        // closing speeds from the gaps at the last call, one or two steps of `dt` before (0
        // otherwise; counted in steps, since `t` differences are off by an ulp)
        let (steps_seen, seen) = (&mut self.gaps_seen.0, &mut self.gaps_seen.1);
        let since = match p.steps.checked_sub(*steps_seen) {
            Some(n @ 1..=2) => n as f64 * sc.dt,
            _ => 0.0,
        };
        let h = 2.0 * sc.dt;
        let n_tips = self.setup.contact.tips.len();
        let mut clear = true;
        for (k, (r, g)) in self.contacts.records.iter().zip(seen.iter_mut()).enumerate() {
            let closing = if since > 0.0 { ((*g - r.gap) / since).max(0.0) } else { 0.0 };
            clear &= if r.in_contact { k < n_tips } else { r.gap > COARSE_CLEARANCE + 2.0 * closing * h };
            *g = r.gap;
        }
        *steps_seen = p.steps;
        let clamps = self.ctl.arms.iter().map(|a| a.controller.clamp_events()).sum::<u64>();
        let unclamped = std::mem::replace(&mut self.clamps_seen, clamps) == clamps;
        if !on_grid || !clear || !unclamped || !self.supervisor.quiet() {
            return 1;
        }
        if self.integrator.coarse_ready() {
            2
        } else {
            1
        }
    }
}
