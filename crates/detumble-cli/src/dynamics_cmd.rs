//! `detumble dynamics`, `detumble model` and `detumble random-tree`.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use detumble::configuration::{check_configuration, check_vector};
use detumble::dynamics::{
    aba, center_of_mass, fill_lower_triangle, forward_dynamics_crba, forward_kinematics, kinetic_energy, momentum,
    reduced_forward_dynamics, Data,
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
    let text = crate::sim_cmd::read_text(&args.states)?;
    let states = detumble::states::parse_states(&args.states.display().to_string(), &text)?;
    let (nq, nv) = (model.nq(), model.nv());
    let mut data = Data::new(&model);
    let mut out = Vec::with_capacity(states.len());
    for (k, s) in states.iter().enumerate() {
        let field = |name: &str| format!("states[{k}].{name}");
        let (q, v) = (s.q.clone(), s.v.clone());
        let tau = s.tau.clone().unwrap_or_else(|| vec![0.0; nv]);
        check_configuration(&model, &field("q"), &q)?;
        check_vector(&field("v"), &v, nv)?;
        check_vector(&field("tau"), &tau, nv)?;
        debug_assert_eq!(q.len(), nq);
        let ddq_crba = forward_dynamics_crba(&model, &mut data, &q, &v, &tau, None)
            .map_err(|e| name_pivot(&model, e, |k| k))
            .with_context(|| field("q"))?
            .as_slice()
            .to_vec();
        fill_lower_triangle(&model, &mut data);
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
            // tau_r = G^T tau: a force at a follower acts on its driver through the coupling
            let mut tau_r = vec![0.0; red.nv()];
            red.reduce_force(&q_r, &tau, &mut tau_r);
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
        let finite = |what: &str, x: &[f64]| -> Result<()> {
            match x.iter().position(|v| !v.is_finite()) {
                Some(i) => anyhow::bail!(
                    "{}: the {what} is not finite at index {i} (the state's numbers are out of range)",
                    field("q")
                ),
                None => Ok(()),
            }
        };
        finite("mass matrix", &mass_matrix.concat())?;
        finite("bias force", &bias)?;
        finite("ABA acceleration", &ddq_aba)?;
        finite("CRBA acceleration", &ddq_crba)?;
        finite("momentum", &[h.lin.x, h.lin.y, h.lin.z, h.ang.x, h.ang.y, h.ang.z])?;
        finite("centre of mass", &[com.x, com.y, com.z, ke])?;
        if let Some(r) = &reduced {
            finite("reduced bias force", &r.bias)?;
            finite("reduced acceleration", &r.ddq)?;
        }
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
        Some(p) => {
            detumble::files::write_user_file(&p, json.as_bytes())?;
        }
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
