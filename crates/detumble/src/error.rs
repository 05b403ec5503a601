//! The library's error type: every variant names the body, joint, field or quantity at fault.

/// Errors raised while building models, parsing files or checking inputs.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// A body's inertia is not physically possible.
    #[error("body '{body}': non-physical inertia: {reason}")]
    InvalidInertia {
        /// Body name.
        body: String,
        /// What is wrong.
        reason: String,
    },
    /// A joint is ill-defined (zero axis, non-finite placement, ...).
    #[error("joint '{joint}': {reason}")]
    InvalidJoint {
        /// Joint name.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// The tree structure is invalid (missing parent, cycle, duplicate name, ...).
    #[error("model topology: {0}")]
    Topology(String),
    /// A coupled-coordinate declaration is invalid.
    #[error("coupling of joint '{joint}': {reason}")]
    InvalidCoupling {
        /// Name of the follower joint.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A URDF document could not be read or uses an unsupported feature.
    #[error("URDF {element}: {message}")]
    Urdf {
        /// The element at fault, e.g. `joint 'elbow'` or `line 12`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A vector has the wrong length.
    #[error("{quantity}: expected {expected} values, found {found}")]
    DimensionMismatch {
        /// Which quantity (e.g. `q`, `v`, `tau`).
        quantity: String,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("{quantity}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which quantity (e.g. `q`, `v`, `tau`).
        quantity: String,
        /// Index of the first offending entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A quaternion in a configuration is far from unit norm.
    #[error("{quantity}[{index}..{}]: quaternion of joint '{joint}' has norm {norm}, expected 1", index + 4)]
    NotUnitQuaternion {
        /// Which quantity (usually `q`).
        quantity: String,
        /// Index of the quaternion's first coordinate.
        index: usize,
        /// Joint name.
        joint: String,
        /// Its norm.
        norm: f64,
    },
    /// A parameter is outside its admissible range.
    #[error("{field}: {reason}")]
    InvalidParameter {
        /// The parameter, as a dotted path (e.g. `target.mass`, `effector.tip_radius`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A scenario value is invalid; the message names the source (file, built-in scenario or
    /// `--set`), the line where the value was given (if it was) and the field, once each.
    #[error("{}{}{reason}", location(origin, *line), if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Scenario {
        /// Where the scenario came from: a file path, `built-in scenario 'NAME'` or `--set KEY=VALUE`.
        origin: String,
        /// 1-based line of the value in `source`, if the value was written there.
        line: Option<usize>,
        /// The parameter, as a dotted path (e.g. `target.size[2]`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A file or folder could not be read or written, or writing there was refused.
    #[error("{path}: {reason}")]
    Io {
        /// The path at fault.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A matrix that must be positive definite is not (singular mass matrix).
    #[error("{what} is not positive definite (pivot {index} = {pivot:e})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Index of the failing pivot.
        index: usize,
        /// The pivot value.
        pivot: f64,
    },
}

fn location(source: &str, line: Option<usize>) -> String {
    match (source.is_empty(), line) {
        (true, _) => String::new(),
        (false, Some(l)) => format!("{source}:{l}: "),
        (false, None) => format!("{source}: "),
    }
}

/// Shortest round-trip text of a number for messages (`1e308`, not 309 digits).
pub fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
