//! The sweep specification (a TOML file, `docs/sweeps.md`): a base scenario, fixed overrides,
//! grid axes, random dispersions, the metrics to keep and the figures to draw. Parsed with
//! located errors (file, line, field), like scenarios.

use crate::error::{num, Error, Result};
use serde::{Deserialize, Serialize};

/// A sweep specification as written (see `docs/sweeps.md` for every field).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name of the sweep: its folder `OUT/NAME/` (the safe file-name alphabet).
    pub name: String,
    /// One line saying what the sweep asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a built-in name or a TOML file (relative to the spec's folder).
    pub base: String,
    /// Overrides applied to every case, `KEY=VALUE` as with `detumble run --set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// Seed of the random dispersions; with the case id it fixes each case's draws.
    #[serde(default)]
    pub seed: u64,
    /// Random draws per grid point (Monte Carlo); 1 for a pure grid.
    #[serde(default = "one")]
    pub draws: u64,
    /// Common random numbers: `true` gives draw `k` the same random values at every grid
    /// point (seeded by the seed and `k`), so that, e.g., two controllers meet the same targets
    /// and their difference is not masked by the draws; `false` (default): every case has
    /// draws of its own (seeded by the seed and the case id).
    #[serde(default)]
    pub common_draws: bool,
    /// Grid axes; the cases are their Cartesian product (the first axis varies slowest) times
    /// `draws`.
    #[serde(default)]
    pub axis: Vec<Axis>,
    /// Random dispersions, drawn per case in this order.
    #[serde(default)]
    pub dispersion: Vec<Dispersion>,
    /// Summary metrics kept as columns of `results.csv` (names of `summary.json`'s fields);
    /// empty: all of them.
    #[serde(default)]
    pub metrics: Vec<String>,
    /// Window of the windowed metrics (joint errors, tip distance) `[t0, t1]` \[s\]; default the
    /// last 100 s of the base scenario's duration (all of it if shorter).
    #[serde(default)]
    pub window: Option<[f64; 2]>,
    /// Figures: a metric against an axis, one line per value of a second axis.
    #[serde(default)]
    pub plot: Vec<PlotSpec>,
    /// Figures: a metric over two axes as a coloured map.
    #[serde(default)]
    pub map: Vec<MapSpec>,
}

fn one() -> u64 {
    1
}

/// One grid axis: a scenario path (as `--set` writes it) and its values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The scenario field as `--set` names it, e.g. `contact.friction.mu` or `control.kind`.
    pub path: String,
    /// The values (numbers, strings such as `"smc"`, arrays); or give `range`.
    #[serde(default)]
    pub values: Vec<toml::Value>,
    /// Evenly spaced numbers instead of `values`.
    #[serde(default)]
    pub range: Option<Range>,
}

/// `count` numbers from `start` to `stop` (both included), evenly or geometrically spaced.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// First value (unit of the path).
    pub start: f64,
    /// Last value (unit of the path).
    pub stop: f64,
    /// Number of values (>= 2; 1 gives `start`).
    pub count: u64,
    /// Geometric spacing (start and stop of one sign, non-zero).
    #[serde(default)]
    pub log: bool,
}

/// The distribution of a dispersion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform on `[low, high)`.
    Uniform,
    /// Normal with `mean` and `std`, optionally truncated to `[low, high]` (redrawn).
    Normal,
    /// `exp(uniform(ln low, ln high))`, `0 < low < high`.
    LogUniform,
    /// A 3-vector of uniformly random direction; its norm uniform on `[low, high]` (default 1).
    UnitVector,
}

/// One random dispersion of a scenario path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dispersion {
    /// The scenario field (a `--set` path; a 3-vector for `unit_vector`).
    pub path: String,
    /// Its distribution.
    pub kind: Distribution,
    /// Lower bound (uniform, log-uniform, truncated normal, vector norm).
    #[serde(default)]
    pub low: Option<f64>,
    /// Upper bound (uniform, log-uniform, truncated normal, vector norm).
    #[serde(default)]
    pub high: Option<f64>,
    /// Mean of a normal.
    #[serde(default)]
    pub mean: Option<f64>,
    /// Standard deviation of a normal.
    #[serde(default)]
    pub std: Option<f64>,
    /// `unit_vector`: draw the direction uniformly on the cap of half-angle `cone_half_angle_deg`
    /// about this axis (the scenario field's frame; none: the whole sphere).
    #[serde(default)]
    pub cone_axis: Option<[f64; 3]>,
    /// `unit_vector`: the cap's half-angle about `cone_axis` \[deg\] (0 < angle <= 180).
    #[serde(default)]
    pub cone_half_angle_deg: Option<f64>,
}

/// A line figure: `metric` against `x`, one line per value of `lines`. `metric` and `x` may
/// also be a vector's norm (`target.omega_deg|norm`) or an outcome indicator
/// (`status:detumbled`), see [`super::figure`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// A column of `results.csv` (a metric, e.g. `final_omega`, or `contact_duty[0]`).
    pub metric: String,
    /// An axis or dispersion path (horizontal axis).
    pub x: String,
    /// An axis path: one line per value (none: one line).
    #[serde(default)]
    pub lines: Option<String>,
    /// Bin a dispersed (continuous) `x` into this many equal-width bins and draw each bin's
    /// mean (1 to 1,000; none: every case a point). With `metric = "status:detumbled"` a bin's
    /// mean is the share of its cases that detumbled.
    #[serde(default)]
    pub bins: Option<u64>,
}

/// A map figure: `metric` coloured over `x` and `y`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// A column of `results.csv`.
    pub metric: String,
    /// Horizontal: an axis or dispersion column.
    pub x: String,
    /// Vertical: an axis or dispersion column.
    pub y: String,
}

/// Most cases one sweep may hold.
pub const MAX_CASES: u64 = 1_000_000;

/// Most bins one figure may draw.
pub const MAX_BINS: u64 = 1_000;

/// Most values one axis may hold.
pub const MAX_AXIS_VALUES: u64 = 100_000;

fn bad(field: String, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { field, reason: reason.into() }
}

impl Range {
    /// The values [unit of the path].
    pub fn values(&self) -> Vec<f64> {
        let n = self.count.max(1) as usize;
        (0..n)
            .map(|k| {
                if n == 1 {
                    return self.start;
                }
                let s = k as f64 / (n - 1) as f64;
                if k == n - 1 {
                    self.stop
                } else if self.log {
                    self.start * (self.stop / self.start).powf(s)
                } else {
                    self.start + (self.stop - self.start) * s
                }
            })
            .collect()
    }
}

impl Axis {
    /// When every value is an array of `n` scalars: `Some(n)`, and the axis takes the columns
    /// `path[0]` to `path[n-1]` in the tables; otherwise `None` (one column).
    pub fn width(&self) -> Option<usize> {
        let values = self.resolved();
        let n = values.first()?.as_array()?.len();
        let scalar = |v: &toml::Value| !(v.is_array() || v.is_table());
        values.iter().all(|v| v.as_array().is_some_and(|a| a.len() == n && a.iter().all(scalar))).then_some(n)
    }

    /// The axis' values as TOML values.
    pub fn resolved(&self) -> Vec<toml::Value> {
        match &self.range {
            Some(r) => r.values().into_iter().map(toml::Value::Float).collect(),
            None => self.values.clone(),
        }
    }
}

impl Dispersion {
    /// How many columns its draw fills (3 for a vector).
    pub fn width(&self) -> usize {
        if self.kind == Distribution::UnitVector {
            3
        } else {
            1
        }
    }

    fn validate(&self, f: &str) -> Result<()> {
        let need =
            |name: &str, v: Option<f64>| v.ok_or_else(|| bad(format!("{f}.{name}"), "is required for this kind"));
        let refuse = |name: &str, v: Option<f64>| match v {
            Some(_) => Err(bad(format!("{f}.{name}"), format!("does not apply to kind = {:?}", self.kind))),
            None => Ok(()),
        };
        match self.kind {
            Distribution::Uniform | Distribution::LogUniform => {
                let (lo, hi) = (need("low", self.low)?, need("high", self.high)?);
                if lo >= hi {
                    return Err(bad(format!("{f}.high"), format!("must exceed low = {}, got {}", num(lo), num(hi))));
                }
                if self.kind == Distribution::LogUniform && lo <= 0.0 {
                    return Err(bad(format!("{f}.low"), format!("must be positive for log_uniform, got {}", num(lo))));
                }
                refuse("mean", self.mean)?;
                refuse("std", self.std)?;
            }
            Distribution::Normal => {
                need("mean", self.mean)?;
                let s = need("std", self.std)?;
                if s <= 0.0 {
                    return Err(bad(format!("{f}.std"), format!("must be positive, got {}", num(s))));
                }
                if let (Some(lo), Some(hi)) = (self.low, self.high) {
                    if lo >= hi {
                        return Err(bad(
                            format!("{f}.high"),
                            format!("must exceed low = {}, got {}", num(lo), num(hi)),
                        ));
                    }
                }
                // a truncation far out in the tail would redraw (almost) forever
                let m = self.mean.unwrap_or(0.0);
                let (lo, hi) = (self.low.unwrap_or(f64::NEG_INFINITY), self.high.unwrap_or(f64::INFINITY));
                if (hi - m) / s < -4.0 || (lo - m) / s > 4.0 || (hi - lo) / s < 0.1 {
                    return Err(bad(
                        format!("{f}.low"),
                        "the truncation [low, high] must keep a reasonable share of the normal (within 4 std of \
                         the mean and at least 0.1 std wide)",
                    ));
                }
            }
            Distribution::UnitVector => {
                let lo = self.low.unwrap_or(1.0);
                let hi = self.high.unwrap_or(lo);
                if !(lo >= 0.0 && hi >= lo) {
                    return Err(bad(
                        format!("{f}.high"),
                        format!("the norm range needs 0 <= low <= high, got [{}, {}]", num(lo), num(hi)),
                    ));
                }
                refuse("mean", self.mean)?;
                refuse("std", self.std)?;
                match (self.cone_axis, self.cone_half_angle_deg) {
                    (None, None) => {}
                    (Some(a), Some(h)) => {
                        if a.iter().map(|x| x * x).sum::<f64>().sqrt() <= 1e-12 || a.iter().any(|x| !x.is_finite()) {
                            return Err(bad(format!("{f}.cone_axis"), "must be a nonzero 3-vector"));
                        }
                        if !(h > 0.0 && h <= 180.0) {
                            return Err(bad(
                                format!("{f}.cone_half_angle_deg"),
                                format!("must be in (0, 180] deg, got {}", num(h)),
                            ));
                        }
                    }
                    (Some(_), None) => {
                        return Err(bad(format!("{f}.cone_half_angle_deg"), "is required with cone_axis"))
                    }
                    (None, Some(_)) => {
                        return Err(bad(format!("{f}.cone_axis"), "is required with cone_half_angle_deg"))
                    }
                }
            }
        }
        if self.kind != Distribution::UnitVector {
            if self.cone_axis.is_some() {
                return Err(bad(format!("{f}.cone_axis"), format!("does not apply to kind = {:?}", self.kind)));
            }
            if self.cone_half_angle_deg.is_some() {
                return Err(bad(
                    format!("{f}.cone_half_angle_deg"),
                    format!("does not apply to kind = {:?}", self.kind),
                ));
            }
        }
        Ok(())
    }
}

impl SweepSpec {
    /// Checks the specification itself (not yet the scenario paths; see [`super::Sweep::parse`]). Its
    /// numbers are finite (the parser checks every number), so plain comparisons suffice.
    pub fn validate(&self) -> Result<()> {
        crate::files::check_run_name("sweep.name", &self.name)?;
        if self.base.trim().is_empty() {
            return Err(bad("sweep.base".into(), "must name a built-in scenario or a file"));
        }
        if self.draws == 0 {
            return Err(bad("sweep.draws".into(), "must be at least 1"));
        }
        if self.draws > 1 && self.dispersion.is_empty() {
            return Err(bad("sweep.draws".into(), "more than one draw needs at least one [[dispersion]]"));
        }
        for (i, o) in self.set.iter().enumerate() {
            if o.split('=').next().map(str::trim) == Some("name") {
                return Err(bad(format!("sweep.set[{i}]"), "a sweep names its cases itself; `name` cannot be set"));
            }
        }
        let mut paths: Vec<&str> = Vec::new();
        let mut points: u64 = 1;
        for (i, a) in self.axis.iter().enumerate() {
            let f = format!("sweep.axis[{i}]");
            check_path(&format!("{f}.path"), &a.path)?;
            match (&a.range, a.values.is_empty()) {
                (Some(_), false) => return Err(bad(format!("{f}.range"), "give values or range, not both")),
                (None, true) => return Err(bad(format!("{f}.values"), "is empty: an axis needs values or a range")),
                (Some(r), true) => {
                    if r.count == 0 || r.count > MAX_AXIS_VALUES {
                        return Err(bad(
                            format!("{f}.range.count"),
                            format!("must be 1 to {MAX_AXIS_VALUES}, got {}", r.count),
                        ));
                    }
                    if r.log && r.start * r.stop <= 0.0 {
                        return Err(bad(
                            format!("{f}.range.start"),
                            "a log range needs start and stop of one sign, both non-zero",
                        ));
                    }
                }
                (None, false) => {
                    if a.values.len() as u64 > MAX_AXIS_VALUES {
                        return Err(bad(format!("{f}.values"), format!("at most {MAX_AXIS_VALUES} values")));
                    }
                }
            }
            paths.push(&a.path);
            points = points.saturating_mul(a.resolved().len() as u64);
        }
        for (i, d) in self.dispersion.iter().enumerate() {
            let f = format!("sweep.dispersion[{i}]");
            check_path(&format!("{f}.path"), &d.path)?;
            d.validate(&f)?;
            paths.push(&d.path);
        }
        for (i, p) in paths.iter().enumerate() {
            if paths[..i].contains(p) {
                return Err(bad("sweep.axis".into(), format!("`{p}` is swept twice")));
            }
        }
        let cases = points.saturating_mul(self.draws);
        if cases > MAX_CASES {
            return Err(bad("sweep.draws".into(), format!("{cases} cases; at most {MAX_CASES} in one sweep")));
        }
        for (i, p) in self.plot.iter().enumerate() {
            if let Some(b) = p.bins {
                if !(1..=MAX_BINS).contains(&b) {
                    return Err(bad(format!("sweep.plot[{i}].bins"), format!("must be 1 to {MAX_BINS}, got {b}")));
                }
            }
        }
        if let Some([t0, t1]) = self.window {
            if !(t0 >= 0.0 && t1 > t0) {
                return Err(bad("sweep.window".into(), format!("must satisfy 0 <= t0 < t1, got [{t0}, {t1}]")));
            }
        }
        Ok(())
    }

    /// Number of grid points (the product of the axes' lengths).
    pub fn grid_points(&self) -> u64 {
        self.axis.iter().map(|a| a.resolved().len() as u64).product()
    }

    /// Number of cases.
    pub fn case_count(&self) -> u64 {
        self.grid_points() * self.draws
    }
}

/// A `--set` path: dotted field names (arrays are set whole, e.g. `target.omega_deg`).
fn check_path(field: &str, p: &str) -> Result<()> {
    let ok = !p.is_empty()
        && p.split('.').all(|part| !part.is_empty() && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if !ok {
        return Err(bad(
            field.into(),
            format!("`{p}` is not a scenario path (dotted field names, e.g. contact.friction.mu, target.omega_deg)"),
        ));
    }
    if p == "name" {
        return Err(bad(field.into(), "a sweep names its cases itself; `name` cannot be swept"));
    }
    Ok(())
}
