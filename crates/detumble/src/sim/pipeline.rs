//! Records on a second thread: [`Simulation::run_while_pipelined`].
//!
//! A multistep (`bdf*`) step at a record point evaluates the closed loop twice: at the state
//! itself, only for the record (`Bdf::begin`), and at the extrapolated state, for the step. The
//! first leaves nothing behind that the run goes on with (the clamp counters are put back), so
//! it can be done elsewhere. The main thread copies the state at the record point into a job
//! and steps on without that evaluation; a second thread loads the job into a shadow
//! simulation built from the same scenario, evaluates the closed loop there, and shows the
//! shadow to the observer. The observer sees what [`Simulation::run_while`] shows it, bit for
//! bit (`tests/pipeline.rs`), and the main thread skips the record evaluations, about a fifth
//! of a default run's work (`docs/performance.md`).
//!
//! Jobs are boxed buffers made at set-up that go round two bounded queues (main -> worker
//! full, worker -> main empty), each a mutex and a condition variable, so a running pipeline
//! allocates nothing. The worker runs at most [`IN_FLIGHT`] records behind.

use super::integrator::Integrator;
use super::state::SimState;
use super::supervisor::{ReleasePlan, Supervisor};
use super::{Observer, SimError, Simulation, StopReason};
use crate::contact::collision::ShapeTally;
use crate::control::reference::Following;
use std::collections::VecDeque;
use std::sync::{Condvar, Mutex};

/// Record points the worker may run behind the main thread [-].
const IN_FLIGHT: usize = 64;

/// Records that wake the worker [-].
const BATCH: usize = 16;

/// Everything an observer can see of a simulation at a record point that the closed loop
/// there does not compute itself.
struct Job {
    /// The state at the step's start.
    state: SimState,
    /// The non-tip contact tallies so far.
    non_tip: Vec<ShapeTally>,
    /// The supervisor's release motion, once fixed.
    release: Option<ReleasePlan>,
    /// The supervisor.
    supervisor: Supervisor,
    /// The coarse steps taken so far (`Simulation::coarse_steps`).
    coarse: u64,
}

/// A bounded queue of jobs from one thread to the other, which either side can close. A
/// waiting consumer is woken only once `batch` jobs are there (or on closing): a wake-up costs
/// a system call on each side, which one per record would make dearer than the records.
struct Queue {
    /// The jobs, whether the queue is closed, whether its consumer waits.
    state: Mutex<QueueState>,
    /// Signalled when a waiting consumer has `batch` jobs, and on closing.
    ready: Condvar,
    /// Jobs that wake a waiting consumer [-].
    batch: usize,
}

struct QueueState {
    jobs: VecDeque<Box<Job>>,
    closed: bool,
    waiting: bool,
}

impl Queue {
    fn new(batch: usize) -> Self {
        let state = QueueState { jobs: VecDeque::with_capacity(IN_FLIGHT), closed: false, waiting: false };
        Queue { state: Mutex::new(state), ready: Condvar::new(), batch }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, QueueState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Appends `job` (never beyond the capacity: only IN_FLIGHT jobs exist); `false` when
    /// the queue is closed.
    fn push(&self, job: Box<Job>) -> bool {
        let mut q = self.lock();
        if q.closed {
            return false;
        }
        q.jobs.push_back(job);
        if q.waiting && q.jobs.len() >= self.batch {
            q.waiting = false;
            self.ready.notify_one();
        }
        true
    }

    /// The next job, waiting for one; `None` once the queue is closed and empty.
    fn pop(&self) -> Option<Box<Job>> {
        let mut q = self.lock();
        loop {
            if let Some(job) = q.jobs.pop_front() {
                return Some(job);
            }
            if q.closed {
                return None;
            }
            q.waiting = true;
            q = self.ready.wait(q).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn close(&self) {
        self.lock().closed = true;
        self.ready.notify_all();
    }
}

/// Closes both queues when dropped, also on a panic, so that neither thread waits for ever
/// on the other.
struct Hangup<'a>(&'a Queue, &'a Queue);

impl Drop for Hangup<'_> {
    fn drop(&mut self) {
        self.0.close();
        self.1.close();
    }
}

impl Simulation {
    /// Whether [`Simulation::run_while_pipelined`] moves the record evaluations to a second
    /// thread: with a multistep integrator (`bdf2` to `bdf4`, whose record evaluation is an
    /// extra one), no external controller, and no full-pose following (whose inverse
    /// kinematics warm-starts from every evaluation, the record's included, so that the
    /// record evaluation is part of the trajectory).
    pub fn records_pipelined(&self) -> bool {
        matches!(self.integrator, Integrator::Bdf(_))
            && self.ctl.external.is_none()
            && self.ctl.arms.iter().all(|a| a.wrist.mode != Following::Full)
    }

    /// [`Simulation::run_while`] with the evaluations at the record points and `observer` on a
    /// second thread, when [`Simulation::records_pipelined`] and the machine has two cores or
    /// more (otherwise it is `run_while`). The
    /// observer sees the same states, bit for bit, in the same order; `progress` runs on the
    /// calling thread after each record step. The returned result is `run_while`'s: an error
    /// of the evaluation at a record point (a non-finite command) comes before any later one
    /// of the main thread, which may have stepped on a few record points past it meanwhile
    /// (the simulation's own state is then later than the error's time; the records end where
    /// `run_while`'s would).
    pub fn run_while_pipelined<O: Observer + Send>(
        &mut self,
        observer: &mut O,
        progress: impl FnMut(f64) -> bool,
    ) -> Result<Option<StopReason>, SimError> {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        if !self.records_pipelined() || cores < 2 {
            return self.run_while(observer, progress);
        }
        let Ok(mut shadow) = Simulation::new(self.setup.scenario.clone()) else {
            return self.run_while(observer, progress);
        };
        // the worker wakes for a batch of records; the main thread, which waits only when the
        // worker holds every buffer, for the first one back (no deadlock: a sleeping worker
        // leaves at least IN_FLIGHT - BATCH buffers to the main thread)
        let (full, empty) = (Queue::new(BATCH), Queue::new(1));
        for _ in 0..IN_FLIGHT {
            let job = Job {
                state: self.state(),
                non_tip: self.non_tip.clone(),
                release: self.ctl.release,
                coarse: self.coarse_taken,
                supervisor: self.supervisor.clone(),
            };
            empty.push(Box::new(job));
        }
        std::thread::scope(|scope| {
            let (full, empty) = (&full, &empty);
            let worker = scope.spawn(move || {
                let _hangup = Hangup(full, empty);
                shadow.observe_jobs(full, empty, observer)
            });
            let main = {
                let _hangup = Hangup(full, empty);
                self.run_loop(
                    |sim| {
                        if !sim.send_job(empty, full) {
                            return Ok(false);
                        }
                        sim.run_step(None)?;
                        Ok(true)
                    },
                    progress,
                )
            };
            // (the main thread has hung up: the worker finishes the jobs sent and stops)
            let worker = worker.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
            worker.and(main)
        })
    }

    /// The main thread's side of a record step: copies the state into a free job and sends it;
    /// `false` when the worker has stopped (on an error, which the run returns).
    fn send_job(&self, empty: &Queue, full: &Queue) -> bool {
        let Some(mut job) = empty.pop() else { return false };
        self.state_into(&mut job.state);
        job.non_tip.copy_from_slice(&self.non_tip);
        job.release = self.ctl.release;
        job.coarse = self.coarse_taken;
        job.supervisor.clone_from(&self.supervisor);
        full.push(job)
    }

    /// The worker: for each job, loads it, evaluates the closed loop at its state (what
    /// `Bdf::begin` does for a record) and shows the result to `observer`; stops at the first
    /// error or when the main thread hangs up.
    fn observe_jobs(&mut self, full: &Queue, empty: &Queue, observer: &mut dyn Observer) -> Result<(), SimError> {
        while let Some(job) = full.pop() {
            self.load_state(&job.state);
            self.non_tip.copy_from_slice(&job.non_tip);
            self.ctl.release = job.release;
            self.coarse_taken = job.coarse;
            self.supervisor.clone_from(&job.supervisor);
            let (mut parts, _) = self.parts();
            let (t, x) = (parts.plant.t, parts.plant.stage());
            parts.fwd.closed_loop(&x, &parts.plant.memory, parts.step, t)?;
            observer.observe(self);
            empty.push(job);
        }
        Ok(())
    }
}
