//! Time-series recording: named channels with units, kept in memory at full rate (each column
//! at the precision `timeseries.npz` stores it, float64 or float32: [`Samples`]),
//! written at the end as `timeseries.npz` ([`Recorder::write_npz`]) and/or streamed to CSV as
//! the run goes ([`Recorder::with_csv`], so an interrupted run leaves a valid file).

use super::{Observer, Simulation};
use crate::error::{Error, Result};
use crate::math::Vec3;
use std::borrow::Cow;
use std::io::Write;

/// One channel's samples in memory, at the precision `timeseries.npz` stores them (so a 900 s
/// run at 100 Hz keeps about half the bytes it would as float64 throughout).
#[derive(Clone, Debug, PartialEq)]
pub enum Samples {
    /// Kept exactly (time and the momentum audit's totals).
    F64(Vec<f64>),
    /// Kept rounded to the nearest f32 (about 7 significant digits).
    F32(Vec<f32>),
}

impl Samples {
    /// Empty samples of the given precision with room for `capacity` values.
    pub fn with_capacity(f64_precision: bool, capacity: usize) -> Self {
        if f64_precision {
            Samples::F64(Vec::with_capacity(capacity))
        } else {
            Samples::F32(Vec::with_capacity(capacity))
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            Samples::F64(v) => v.len(),
            Samples::F32(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends `x` (rounded to f32 for a float32 column).
    pub fn push(&mut self, x: f64) {
        match self {
            Samples::F64(v) => v.push(x),
            Samples::F32(v) => v.push(x as f32),
        }
    }

    /// The samples as f64: borrowed for a float64 column, widened (allocated) for a float32 one.
    pub fn to_f64(&self) -> Cow<'_, [f64]> {
        match self {
            Samples::F64(v) => Cow::Borrowed(v.as_slice()),
            Samples::F32(v) => Cow::Owned(v.iter().map(|&x| f64::from(x)).collect()),
        }
    }

    /// The samples as an owned f64 vector (no copy for a float64 column).
    pub fn into_f64(self) -> Vec<f64> {
        match self {
            Samples::F64(v) => v,
            Samples::F32(v) => v.into_iter().map(f64::from).collect(),
        }
    }

    /// The samples as a column of `timeseries.npz`, at their own precision.
    pub fn as_column(&self) -> crate::npz::Column<'_> {
        match self {
            Samples::F64(v) => crate::npz::Column::F64(v),
            Samples::F32(v) => crate::npz::Column::F32(v),
        }
    }

    /// Removes every sample.
    pub fn clear(&mut self) {
        match self {
            Samples::F64(v) => v.clear(),
            Samples::F32(v) => v.clear(),
        }
    }

    /// Keeps the first `n` samples.
    pub fn truncate(&mut self, n: usize) {
        match self {
            Samples::F64(v) => v.truncate(n),
            Samples::F32(v) => v.truncate(n),
        }
    }
}

/// Columnar time series of a run.
pub struct Recorder {
    /// The channels, one per column, in CSV order (e.g. `omega_y` in `deg/s`).
    pub channels: Vec<Channel>,
    /// One column per channel, at its channel's precision ([`Channel::stored_f64`]).
    pub columns: Vec<Samples>,
    row: Vec<f64>,
    line: String,
    csv: Option<std::io::BufWriter<std::fs::File>>,
    /// Poses for the report's 3-D replay, when built [`Recorder::with_replay`].
    pub replay: Option<super::replay::Replay>,
    /// Set by [`Recorder::retain_channels`]: the records are final, `push` adds nothing.
    thinned: bool,
}

/// One recorded channel: its name and its unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Name without the unit, e.g. `omega_y` (world frame unless the name says otherwise).
    pub name: String,
    /// Unit, e.g. `deg/s` (`-` for a count).
    pub unit: &'static str,
    /// Whether it is kept, and `timeseries.npz` stores it, as float64 (time, the target and
    /// base positions, and the system's momentum for the momentum audit); the others are
    /// float32 (7 significant digits).
    pub stored_f64: bool,
}

impl Channel {
    /// A channel `name` [`unit`], stored as float32 in `timeseries.npz`.
    fn new(name: String, unit: &'static str) -> Self {
        Channel { name, unit, stored_f64: false }
    }

    /// A channel `name` [`unit`] stored as float64 in `timeseries.npz`.
    fn wide(name: String, unit: &'static str) -> Self {
        Channel { name, unit, stored_f64: true }
    }

    /// The CSV heading `name [unit]`, e.g. `omega_y [deg/s]`.
    pub fn heading(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Deflate level of `timeseries.npz` (miniz 0-10): 1, as floats compress no better at 6 and
/// level 6 takes several times as long.
const NPZ_LEVEL: u8 = 1;

impl Recorder {
    /// A recorder with the channels of `sim` (2 arms x 8 DOF, 6 tips).
    pub fn new(sim: &Simulation) -> Self {
        let mut names: Vec<Channel> = vec![Channel::wide("t".into(), "s")];
        for a in AXES {
            names.push(Channel::new(format!("omega_{a}"), "deg/s"));
        }
        // positions in f64: Table 5's displacement ranges are sub-millimetre changes of
        // coordinates of order 1 m, which float32 (6e-8 relative) would resolve only to ~1e-4
        for a in AXES {
            names.push(Channel::wide(format!("target_{a}"), "m"));
        }
        for a in AXES {
            names.push(Channel::new(format!("force_{a}"), "N"));
        }
        for a in AXES {
            names.push(Channel::new(format!("torque_{a}"), "N m"));
        }
        names.push(Channel::new("base_attitude_error".into(), "rad"));
        for a in AXES {
            names.push(Channel::wide(format!("base_{a}"), "m"));
        }
        for arm in 1..=2 {
            for k in 1..=7 {
                names.push(Channel::new(format!("arm{arm}_e{k}"), "rad"));
            }
            names.push(Channel::new(format!("arm{arm}_e_xc"), "m"));
            for k in 1..=7 {
                names.push(Channel::new(format!("arm{arm}_Q{k}"), "N m"));
            }
            names.push(Channel::new(format!("arm{arm}_Q_xc"), "N"));
            names.push(Channel::new(format!("arm{arm}_xc"), "m"));
            names.push(Channel::new(format!("arm{arm}_xc_ref"), "m"));
            names.push(Channel::new(format!("arm{arm}_Fp"), "N"));
            names.push(Channel::new(format!("arm{arm}_dx"), "m"));
            for a in AXES {
                names.push(Channel::new(format!("arm{arm}_Fn_{a}"), "N"));
            }
            names.push(Channel::new(format!("arm{arm}_clamp_events"), "-"));
        }
        let n_tips = sim.contact().tips.len();
        for k in 1..=n_tips {
            names.push(Channel::new(format!("tip{k}_gap"), "m"));
            names.push(Channel::new(format!("tip{k}_Fn"), "N"));
            names.push(Channel::new(format!("tip{k}_Ft"), "N"));
            names.push(Channel::new(format!("tip{k}_center_distance"), "m"));
        }
        // the momentum audit (docs/outputs.md): appended, so the columns above keep their places
        for c in ["w", "x", "y", "z"] {
            names.push(Channel::new(format!("q_world_from_target_{c}"), "-"));
        }
        let per_axis = |names: &mut Vec<Channel>, stem: &str, unit: &'static str, wide: bool| {
            for a in AXES {
                let name = format!("{stem}_{a}");
                names.push(if wide { Channel::wide(name, unit) } else { Channel::new(name, unit) });
            }
        };
        per_axis(&mut names, "omega_target_body", "deg/s", false);
        per_axis(&mut names, "base_v_world", "m/s", false);
        per_axis(&mut names, "base_omega_world", "deg/s", false);
        per_axis(&mut names, "hold_force_world", "N", false);
        per_axis(&mut names, "hold_torque_at_base_world", "N m", false);
        per_axis(&mut names, "momentum_world", "N s", true);
        per_axis(&mut names, "angular_momentum_at_origin_world", "N m s", true);
        for part in ["robot", "target"] {
            per_axis(&mut names, &format!("{part}_momentum_world"), "N s", false);
            per_axis(&mut names, &format!("{part}_angular_momentum_at_origin_world"), "N m s", false);
        }
        let n = names.len();
        // preallocate for the whole run so recording does not allocate while it runs
        let samples = (sim.scenario().duration / sim.scenario().record_dt).ceil() as usize + 2;
        Recorder {
            columns: names.iter().map(|c| Samples::with_capacity(c.stored_f64, samples)).collect(),
            channels: names,
            row: Vec::with_capacity(n),
            line: String::with_capacity(24 * n),
            csv: None,
            replay: None,
            thinned: false,
        }
    }

    /// Also records the poses of the report's 3-D replay at `rate` \[Hz\] (preallocated).
    pub fn with_replay(mut self, sim: &Simulation, rate: f64) -> Self {
        self.replay = Some(super::replay::Replay::new(sim, rate));
        self
    }

    /// Also streams rows to a CSV file at `path` (header first).
    pub fn with_csv(mut self, path: &std::path::Path) -> std::io::Result<Self> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        let header: Vec<String> = self.channels.iter().map(Channel::heading).collect();
        writeln!(w, "{}", header.join(","))?;
        self.csv = Some(w);
        Ok(self)
    }

    /// Index of a channel by name (without the unit, or as its heading `name [unit]`).
    pub fn index(&self, name: &str) -> Option<usize> {
        let heading = |c: &Channel| {
            let unit = name.strip_prefix(c.name.as_str()).and_then(|r| r.strip_prefix(" [")?.strip_suffix(']'));
            unit == Some(c.unit)
        };
        self.channels.iter().position(|c| c.name == name || heading(c))
    }

    /// A channel's samples as f64 (a widened copy for a float32 channel: see [`Samples::to_f64`]).
    pub fn column(&self, name: &str) -> Option<Cow<'_, [f64]>> {
        self.index(name).map(|i| self.columns[i].to_f64())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns[0].len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.columns[0].is_empty()
    }

    /// Keeps only `t` and the channels whose name `keep` accepts, and frees the samples of the
    /// others (for holding a finished run's records for a few figures). The records are final
    /// afterwards: [`Recorder::push`] adds nothing more.
    pub fn retain_channels(&mut self, keep: impl Fn(&str) -> bool) {
        let mut k = 0;
        self.columns.retain(|_| {
            let c = &self.channels[k];
            k += 1;
            c.name == "t" || keep(&c.name)
        });
        self.channels.retain(|c| c.name == "t" || keep(&c.name));
        self.thinned = true;
    }

    /// Appends the current state of `sim` (nothing after [`Recorder::retain_channels`]). Call it
    /// where `sim` has just evaluated its current state, as from [`Observer::observe`] during
    /// [`Simulation::run`]: tip positions and momenta are read from the kinematics workspaces
    /// ([`Simulation::robot_data`], [`Simulation::target_data`]), which hold that state only at
    /// the record point of a step.
    pub fn push(&mut self, sim: &Simulation) {
        if self.thinned {
            return;
        }
        let r = &mut self.row;
        r.clear();
        r.push(sim.t());
        let w = sim.target_omega_world();
        r.extend(w.iter().map(|x| x.to_degrees()));
        r.extend_from_slice(&sim.target_q()[..3]);
        let f = sim.target_wrench();
        r.extend_from_slice(f.lin.as_slice());
        // torque about the target's centre of mass
        let td = sim.target_data();
        let com = td.world_from_body[0].act_point(&sim.target().inertia().com());
        let torque = f.ang - com.cross(&f.lin);
        r.extend_from_slice(torque.as_slice());
        let rq = crate::math::so3::quat_to_matrix(&sim.q()[3..7]);
        r.push(((rq.trace() - 1.0) * 0.5).clamp(-1.0, 1.0).acos());
        r.extend_from_slice(&sim.q()[..3]);
        for arm in 0..2 {
            r.extend_from_slice(sim.errors(arm));
            r.extend_from_slice(sim.commands(arm));
            r.push(sim.q()[sim.robot().arms[arm].coords[7]]);
            r.push(sim.references(arm)[7].0);
            let (dx, fp) = sim.impedance(arm);
            r.push(fp);
            r.push(dx);
            let fnv: Vec3 = sim.records()[3 * arm..3 * arm + 3].iter().map(|c| c.normal * c.normal_force).sum();
            r.extend_from_slice(fnv.as_slice());
            r.push(sim.controller(arm).clamp_events() as f64);
        }
        let rd = sim.robot_data();
        for (k, (c, tip)) in sim.records().iter().zip(&sim.contact().tips).enumerate() {
            r.push(c.gap);
            r.push(c.normal_force);
            r.push(c.friction_force.norm());
            let face_center = sim.face_center(k / 3);
            let p = rd.world_from_body[tip.body].act_point(&tip.center_body);
            r.push((p - face_center).norm());
        }
        let qt = sim.target_q();
        r.extend_from_slice(&qt[3..7]);
        r.extend(sim.target_v()[..3].iter().map(|x| x.to_degrees()));
        let (w_base, v_base) = sim.base_velocity_world();
        r.extend_from_slice(v_base.as_slice());
        r.extend(w_base.iter().map(|x| x.to_degrees()));
        let (f_hold, tau_hold) = sim.base_hold_wrench_world();
        r.extend_from_slice(f_hold.as_slice());
        r.extend_from_slice(tau_hold.as_slice());
        // momentum from the kinematics of the evaluation at the current state, as the tip
        // positions above (what `sim::audit::MomentumProbe` computes on its own workspaces)
        let h_robot = crate::dynamics::momentum(&sim.robot().model, rd);
        let h_target = crate::dynamics::momentum(&sim.target().model, td);
        r.extend_from_slice((h_robot.lin + h_target.lin).as_slice());
        r.extend_from_slice((h_robot.ang + h_target.ang).as_slice());
        for h in [h_robot, h_target] {
            r.extend_from_slice(h.lin.as_slice());
            r.extend_from_slice(h.ang.as_slice());
        }
        for (col, x) in self.columns.iter_mut().zip(r.iter()) {
            col.push(*x);
        }
        if let Some(replay) = &mut self.replay {
            replay.push(sim);
        }
        if let Some(w) = &mut self.csv {
            let line = &mut self.line;
            line.clear();
            for (k, x) in r.iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                use std::fmt::Write as _;
                let _ = write!(line, "{x}");
            }
            line.push('\n');
            let _ = w.write_all(line.as_bytes());
            // complete lines reach the file regularly, so an interrupted run leaves valid CSV
            if self.columns[0].len().is_multiple_of(100) {
                let _ = w.flush();
            }
        }
    }

    /// The channel `name`'s samples as f64 ([`Recorder::column`]), or
    /// [`Error::InvalidParameter`] naming the missing channel.
    pub fn require(&self, name: &str) -> Result<Cow<'_, [f64]>> {
        self.column(name).ok_or_else(|| Error::InvalidParameter {
            field: format!("recorder.{name}"),
            reason: format!("the recorder has no channel '{name}'"),
        })
    }

    /// Writes every `every`-th sample recorded so far (from the first; `every` >= 1) to `path`
    /// as a NumPy `.npz` archive: one member `NAME.npy` per channel, in channel order, float64
    /// or float32 as [`Channel::stored_f64`], deflated; the units are in the run's
    /// `manifest.json`. Allocates (call it after the run).
    pub fn write_npz(&self, path: &std::path::Path, every: usize) -> Result<()> {
        use crate::npz::Column;
        let columns: Vec<(&str, Column)> =
            self.channels.iter().zip(&self.columns).map(|(c, v)| (c.name.as_str(), v.as_column())).collect();
        let bytes = crate::npz::to_bytes_every(&columns, every, NPZ_LEVEL, path)?;
        let (dir, file) = match (path.parent(), path.file_name().and_then(|f| f.to_str())) {
            (Some(d), Some(f)) => (d, f),
            _ => return Err(crate::files::io_error(path, "not a file path")),
        };
        crate::files::write_file(dir, file, &bytes)?;
        Ok(())
    }

    /// Flushes the CSV stream.
    pub fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.csv {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl Observer for Recorder {
    /// Appends the state of `sim` ([`Recorder::push`]).
    fn observe(&mut self, sim: &Simulation) {
        self.push(sim);
    }
}
