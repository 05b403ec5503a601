//! `detumble dynamics`, `detumble model` and `detumble random-tree`.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use detumble::configuration::{check_configuration, check_vector};
use detumble::dynamics::{
    aba, center_of_mass, forward_dynamics_crba, forward_kinematics, kinetic_energy, momentum, reduced_forward_dynamics,
    Data,
};
use detumble::model::random::{random_tree, TreeOptions};
use detumble::model::urdf::{load_urdf, to_urdf, RootJoint};
use detumble::Model;
use serde::Serialize;
use std::path::PathBuf;

/// How the URDF root link is attached.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Base {
    /// Free-floating base (6-DOF free joint, as Pinocchio's JointModelFreeFlyer).
    Free,
    /// Root link welded to the world.
    Fixed,
}

impl From<Base> for RootJoint {
    fn from(b: Base) -> RootJoint {
        match b {
            Base::Free => RootJoint::Free,
            Base::Fixed => RootJoint::Fixed,
        }
    }
}

/// Arguments of `detumble dynamics`.
#[derive(Args, Debug)]
pub struct DynamicsArgs {
    /// URDF model file.
    urdf: PathBuf,
    /// JSON file of states: {"states": [{"q": [...], "v": [...], "tau": [...]}, ...]} in the
    /// tree coordinates of docs/conventions.md (`tau` may be omitted: zero).
    states: PathBuf,
    /// How the root link is attached.
    #[arg(long, value_enum, default_value = "free")]
    base: Base,
    /// Output file (JSON); standard output when omitted.
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// Arguments of `detumble model`.
#[derive(Args, Debug)]
pub struct ModelArgs {
    /// URDF model file.
    urdf: PathBuf,
    /// How the root link is attached.
    #[arg(long, value_enum, default_value = "free")]
    base: Base,
    /// Print the model re-exported as URDF instead of the summary.
    #[arg(long)]
    export: bool,
}

/// Arguments of `detumble random-tree`.
#[derive(Args, Debug)]
pub struct RandomTreeArgs {
    /// Seed of the generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of bodies (including the base).
    #[arg(long, default_value_t = 12)]
    bodies: usize,
    /// Allow spherical joints (a detumble URDF extension; standard parsers reject it).
    #[arg(long)]
    spherical: bool,
    /// Forbid prismatic joints.
    #[arg(long)]
    no_prismatic: bool,
    /// Forbid fixed joints.
    #[arg(long)]
    no_fixed: bool,
}

/// One input state; `None` entries are JSON `null` (what serializers write for NaN).
#[derive(Debug)]
struct StateIn {
    q: Vec<Option<f64>>,
    v: Vec<Option<f64>>,
    tau: Option<Vec<Option<f64>>>,
}

const STATES_FORMAT: &str =
    r#"expected {"states": [{"q": [...], "v": [...], "tau": [...]}]} or a bare array of states"#;

fn json_kind(v: &serde_json::Value) -> &'static str {
    use serde_json::Value;
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Parses a states file; every error names the offending field (e.g. `states[2].tau[5]`).
/// (Hand-rolled rather than `serde(untagged)`, whose errors name no field.)
fn parse_states(file: &str, text: &str) -> Result<Vec<StateIn>> {
    use serde_json::Value;
    let value: Value = serde_json::from_str(text).map_err(|e| {
        anyhow::anyhow!("{file}: not valid JSON ({e}); {STATES_FORMAT} (NaN and Infinity are not valid JSON)")
    })?;
    let list = match value {
        Value::Array(a) => a,
        Value::Object(mut o) => {
            if let Some(k) = o.keys().find(|k| *k != "states") {
                anyhow::bail!("{file}: unknown top-level field `{k}`; {STATES_FORMAT}");
            }
            match o.remove("states") {
                Some(Value::Array(a)) => a,
                Some(other) => anyhow::bail!("{file}: states must be an array, found {}", json_kind(&other)),
                None => anyhow::bail!("{file}: missing field `states`; {STATES_FORMAT}"),
            }
        }
        other => anyhow::bail!("{file}: found {} at the top level; {STATES_FORMAT}", json_kind(&other)),
    };
    let mut states = Vec::with_capacity(list.len());
    for (k, s) in list.into_iter().enumerate() {
        let Value::Object(fields) = s else {
            anyhow::bail!("{file}: states[{k}] must be an object, found {}; {STATES_FORMAT}", json_kind(&s));
        };
        let (mut q, mut v, mut tau) = (None, None, None);
        for (name, val) in fields {
            let slot = match name.as_str() {
                "q" => &mut q,
                "v" => &mut v,
                "tau" => &mut tau,
                _ => anyhow::bail!("{file}: states[{k}].{name}: unknown field (expected `q`, `v` or `tau`)"),
            };
            let Value::Array(items) = val else {
                anyhow::bail!("{file}: states[{k}].{name} must be an array of numbers, found {}", json_kind(&val));
            };
            let nums = items
                .iter()
                .enumerate()
                .map(|(i, x)| match x {
                    Value::Null => Ok(None),
                    Value::Number(n) => Ok(n.as_f64()),
                    other => Err(anyhow::anyhow!(
                        "{file}: states[{k}].{name}[{i}] must be a number, found {}",
                        json_kind(other)
                    )),
                })
                .collect::<Result<Vec<_>>>()?;
            *slot = Some(nums);
        }
        let missing = |n: &str| anyhow::anyhow!("{file}: states[{k}].{n}: missing field");
        states.push(StateIn { q: q.ok_or_else(|| missing("q"))?, v: v.ok_or_else(|| missing("v"))?, tau });
    }
    Ok(states)
}

#[derive(Serialize)]
struct Momentum {
    /// linear momentum, world frame [kg m/s]
    linear: [f64; 3],
    /// angular momentum about the world origin, world frame [kg m^2/s]
    angular_origin: [f64; 3],
    /// angular momentum about the centre of mass, world frame [kg m^2/s]
    angular_com: [f64; 3],
}

#[derive(Serialize)]
struct Reduced {
    nq: usize,
    nv: usize,
    mass_matrix: Vec<Vec<f64>>,
    bias: Vec<f64>,
    ddq: Vec<f64>,
}

#[derive(Serialize)]
struct StateOut {
    mass_matrix: Vec<Vec<f64>>,
    bias: Vec<f64>,
    ddq_aba: Vec<f64>,
    ddq_crba: Vec<f64>,
    momentum: Momentum,
    center_of_mass: [f64; 3],
    kinetic_energy: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    reduced: Option<Reduced>,
}

#[derive(Serialize)]
struct Output {
    model: String,
    nq: usize,
    nv: usize,
    conventions: &'static str,
    states: Vec<StateOut>,
}

fn to_values(field: &str, vals: &[Option<f64>]) -> Result<Vec<f64>> {
    vals.iter()
        .enumerate()
        .map(|(k, x)| {
            x.ok_or_else(|| {
                anyhow::anyhow!("{field}[{k}] is null (NaN or infinity?); every entry must be a finite number")
            })
        })
        .collect()
}

/// Adds the joint and body of a failing mass-matrix pivot to the error (`to_tree` maps the
/// pivot's index to a tree DOF); other errors pass through.
fn name_pivot(model: &Model, err: detumble::Error, to_tree: impl Fn(usize) -> usize) -> anyhow::Error {
    if let detumble::Error::NotPositiveDefinite { index, .. } = err {
        let body = &model.bodies()[model.dof_body()[to_tree(index)]];
        return anyhow::Error::new(err).context(format!(
            "joint '{}' (body '{}'): the bodies it moves have no inertia along it (a massless link?)",
            body.joint_name, body.name
        ));
    }
    err.into()
}

fn rows(m: &detumble::nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

fn v3(v: &detumble::math::Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Runs `detumble dynamics`.
pub fn run_dynamics(args: DynamicsArgs) -> Result<()> {
    let model = load_urdf(&args.urdf, args.base.into()).with_context(|| format!("loading {}", args.urdf.display()))?;
    let text = std::fs::read_to_string(&args.states).with_context(|| format!("reading {}", args.states.display()))?;
    let states = parse_states(&args.states.display().to_string(), &text)?;
    let (nq, nv) = (model.nq(), model.nv());
    let mut data = Data::new(&model);
    let mut out = Vec::with_capacity(states.len());
    for (k, s) in states.iter().enumerate() {
        let field = |name: &str| format!("states[{k}].{name}");
        let q = to_values(&field("q"), &s.q)?;
        let v = to_values(&field("v"), &s.v)?;
        let tau = match &s.tau {
            Some(t) => to_values(&field("tau"), t)?,
            None => vec![0.0; nv],
        };
        check_configuration(&model, &field("q"), &q)?;
        check_vector(&field("v"), &v, nv)?;
        check_vector(&field("tau"), &tau, nv)?;
        debug_assert_eq!(q.len(), nq);
        let ddq_crba = forward_dynamics_crba(&model, &mut data, &q, &v, &tau, None)
            .map_err(|e| name_pivot(&model, e, |k| k))
            .with_context(|| field("q"))?
            .as_slice()
            .to_vec();
        let mass_matrix = rows(&data.mass_matrix);
        let bias = data.bias.as_slice().to_vec();
        let ddq_aba = aba(&model, &mut data, &q, &v, &tau, None).as_slice().to_vec();
        forward_kinematics(&model, &mut data, &q, Some(&v), None);
        let h = momentum(&model, &data);
        let com = center_of_mass(&model, &data);
        let ke = kinetic_energy(&model, &data);
        let reduced = if model.reduction().is_identity() {
            None
        } else {
            let red = model.reduction();
            let mut q_r = vec![0.0; red.nq()];
            red.reduce_q(&q, &mut q_r);
            let v_r: Vec<f64> = red.reduced_v_to_tree().iter().map(|&t| v[t]).collect();
            let tau_r: Vec<f64> = red.reduced_v_to_tree().iter().map(|&t| tau[t]).collect();
            let ddq = reduced_forward_dynamics(&model, &mut data, &q_r, &v_r, &tau_r, None)
                .map_err(|e| name_pivot(&model, e, |k| red.reduced_v_to_tree()[k]))
                .with_context(|| field("q"))?
                .as_slice()
                .to_vec();
            Some(Reduced {
                nq: red.nq(),
                nv: red.nv(),
                mass_matrix: rows(&data.mass_matrix_r),
                bias: data.bias_r.as_slice().to_vec(),
                ddq,
            })
        };
        out.push(StateOut {
            mass_matrix,
            bias,
            ddq_aba,
            ddq_crba,
            momentum: Momentum {
                linear: v3(&h.lin),
                angular_origin: v3(&h.ang),
                angular_com: v3(&(h.ang - com.cross(&h.lin))),
            },
            center_of_mass: v3(&com),
            kinetic_energy: ke,
            reduced,
        });
    }
    let output = Output {
        model: model.name().to_string(),
        nq,
        nv,
        conventions: "free joint q = [x y z qw qx qy qz] (position in world, quaternion world_from_body), v = [omega_body, v_body]; \
                      spherical q = [qw qx qy qz], v = omega_child; gravity zero; see docs/conventions.md",
        states: out,
    };
    let json = serde_json::to_string(&output)?;
    match args.out {
        Some(p) => std::fs::write(&p, json).with_context(|| format!("writing {}", p.display()))?,
        None => write_stdout(&json)?,
    }
    Ok(())
}

/// Runs `detumble model`.
pub fn run_model(args: ModelArgs) -> Result<()> {
    let model: Model =
        load_urdf(&args.urdf, args.base.into()).with_context(|| format!("loading {}", args.urdf.display()))?;
    if args.export {
        return write_stdout(&to_urdf(&model)?);
    }
    println!(
        "model '{}': {} bodies, nq = {}, nv = {}, mass = {} kg",
        model.name(),
        model.nb(),
        model.nq(),
        model.nv(),
        model.total_mass()
    );
    let red = model.reduction();
    if !red.is_identity() {
        println!("coupled: {} independent coordinates (nq_r = {}, nv_r = {})", red.nv(), red.nq(), red.nv());
    }
    println!("{:>4}  {:<20} {:<20} {:<10} {:>4} {:>4}  parent", "#", "body", "joint", "type", "q", "v");
    for (i, b) in model.bodies().iter().enumerate() {
        let parent = b.parent.map(|p| model.bodies()[p].name.as_str()).unwrap_or("(world)");
        println!(
            "{:>4}  {:<20} {:<20} {:<10} {:>4} {:>4}  {}",
            i,
            b.name,
            b.joint_name,
            b.joint.type_name(),
            model.q_index(i),
            model.v_index(i),
            parent
        );
    }
    for c in red.couplings() {
        println!("coupling: {} = {:?} of {}", c.follower, c.function, c.driver);
    }
    Ok(())
}

/// Runs `detumble random-tree`.
pub fn run_random_tree(args: RandomTreeArgs) -> Result<()> {
    anyhow::ensure!(args.bodies >= 1, "--bodies must be at least 1");
    let opts = TreeOptions {
        bodies: args.bodies,
        free_base: true,
        spherical: args.spherical,
        prismatic: !args.no_prismatic,
        fixed: !args.no_fixed,
    };
    let model = random_tree(args.seed, opts);
    write_stdout(&to_urdf(&model)?)
}

/// Writes `text` (plus a newline if missing) to standard output; a closed pipe (`| head`) is
/// not an error.
pub fn write_stdout(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let r = out
        .write_all(text.as_bytes())
        .and_then(|_| if text.ends_with('\n') { Ok(()) } else { out.write_all(b"\n") })
        .and_then(|_| out.flush());
    match r {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}
