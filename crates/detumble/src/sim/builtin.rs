//! The built-in scenarios (the paper's studies), shipped as TOML in `crates/detumble/scenarios/` (inside the crate, so that `cargo package` carries them).

/// A built-in scenario: name, one-line description, TOML text.
pub struct Builtin {
    /// Name (`detumble run NAME`).
    pub name: &'static str,
    /// One line.
    pub description: &'static str,
    /// The TOML source.
    pub toml: &'static str,
}

/// All built-in scenarios.
pub const BUILTIN: &[Builtin] = &[
    Builtin {
        name: "sim2_ppasmc",
        description: "Simulation 2: PPASMC with the deformable effectors, 900 s",
        toml: include_str!("../../scenarios/sim2_ppasmc.toml"),
    },
    Builtin {
        name: "sim2_smc",
        description: "Simulation 2: SMC with the deformable effectors, 900 s",
        toml: include_str!("../../scenarios/sim2_smc.toml"),
    },
    Builtin {
        name: "sim2_smc_apparent",
        description: "Simulation 2 variant: SMC with the apparent-inertia estimate (the paper's SMC row), 900 s",
        toml: include_str!("../../scenarios/sim2_smc_apparent.toml"),
    },
    Builtin {
        name: "sim1_deformable",
        description: "Simulation 1: SMC, deformable effectors, 120 s",
        toml: include_str!("../../scenarios/sim1_deformable.toml"),
    },
    Builtin {
        name: "sim1_undeformable",
        description: "Simulation 1: SMC, undeformable effectors (drive locked), 120 s",
        toml: include_str!("../../scenarios/sim1_undeformable.toml"),
    },
    Builtin {
        name: "cylinder",
        description:
            "Rocket body: a 3 m x 1 m, 1500 kg cylinder spinning about its long axis, pressed on its side, 900 s",
        toml: include_str!("../../scenarios/cylinder.toml"),
    },
];

/// The built-in scenario called `name`.
pub fn find(name: &str) -> Option<&'static Builtin> {
    BUILTIN.iter().find(|b| b.name == name)
}

impl super::Scenario {
    /// The built-in scenario `name` (see [`BUILTIN`]) with `KEY=VALUE` overrides applied, as
    /// `detumble run NAME --set KEY=VALUE` reads it; an unknown name is an error that lists the
    /// built-in ones.
    pub fn builtin(name: &str, overrides: &[&str]) -> crate::error::Result<super::Scenario> {
        let b = find(name).ok_or_else(|| crate::error::Error::InvalidParameter {
            field: "scenario".into(),
            reason: format!(
                "'{name}' is not a built-in scenario ({})",
                BUILTIN.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
            ),
        })?;
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        super::parse::parse_scenario(b.toml, &format!("built-in scenario '{}'", b.name), &overrides)
    }
}
