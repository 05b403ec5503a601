//! `detumble`: the command-line front end of the detumble library.
//!
//! Exit codes: 0 success; 1 ran, but a stop rule or a paper claim was not met (or a run diverged);
//! 2 error (bad input or failure), following ripgrep's convention.

mod compare_cmd;
mod dynamics_cmd;
mod figures;
mod paper_cmd;
mod plot;
mod sim_cmd;
mod sweep_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// The commit this program was built from (`build.rs`; `unknown` outside a git checkout),
/// recorded in every run's `manifest.json`.
pub const COMMIT: &str = env!("DETUMBLE_GIT_COMMIT");

/// Contact detumbling of tumbling space debris: dynamics, contact and control.
#[derive(Parser, Debug)]
#[command(name = "detumble", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Mass matrix, bias forces, ABA and CRBA accelerations, momentum and kinetic energy of a
    /// URDF model for each state in a JSON file.
    Dynamics(dynamics_cmd::DynamicsArgs),
    /// Summarize a URDF model: bodies, joints, coordinates, couplings.
    Model(dynamics_cmd::ModelArgs),
    /// Write a seeded random tree as URDF (for cross-checks and benchmarks).
    RandomTree(dynamics_cmd::RandomTreeArgs),
    /// Motion envelope of the tumbling target: coning, face tilt, jump heights (paper Fig. 2).
    Envelope(paper_cmd::EnvelopeArgs),
    /// Deformation range of the effector (paper Table 1) and any x_c asked for.
    Effector(paper_cmd::EffectorArgs),
    /// Retreat the tips by deformation or by the arm joints (paper Table 3).
    Adjust(paper_cmd::AdjustArgs),
    /// Summarize the paper's dual-arm robot and optionally export it as URDF.
    Robot(paper_cmd::RobotArgs),
    /// Run a detumbling scenario (built-in name or TOML file): CSV, JSON summary, manifest, figures.
    Run(sim_cmd::RunArgs),
    /// List the built-in scenarios (or print one with every default filled in).
    Scenarios(sim_cmd::ScenariosArgs),
    /// Run both of the paper's studies and write the Table 5 comparison, data and figures.
    Paper(paper_cmd::PaperArgs),
    /// Compare the metrics of two or more runs side by side (Markdown and CSV).
    Compare(compare_cmd::CompareArgs),
    /// Run a parameter sweep or Monte Carlo over a scenario (docs/sweeps.md): cases.csv,
    /// results.csv, figures; resumable, on threads or as a Slurm job array.
    Sweep(sweep_cmd::SweepArgs),
}

/// Maps a command's result to the process exit code (errors: message on stderr, code 2).
fn exit_code(r: anyhow::Result<u8>) -> ExitCode {
    match r {
        Ok(code) => ExitCode::from(code),
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Paper(a) => return exit_code(paper_cmd::run_paper(a)),
        Command::Run(a) => return exit_code(sim_cmd::run_run(a)),
        Command::Sweep(a) => return exit_code(sweep_cmd::run_sweep(a)),
        Command::Dynamics(a) => dynamics_cmd::run_dynamics(a),
        Command::Model(a) => dynamics_cmd::run_model(a),
        Command::RandomTree(a) => dynamics_cmd::run_random_tree(a),
        Command::Envelope(a) => paper_cmd::run_envelope(a),
        Command::Effector(a) => paper_cmd::run_effector(a),
        Command::Adjust(a) => paper_cmd::run_adjust(a),
        Command::Robot(a) => paper_cmd::run_robot(a),
        Command::Scenarios(a) => sim_cmd::run_scenarios(a),
        Command::Compare(a) => compare_cmd::run_compare(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
