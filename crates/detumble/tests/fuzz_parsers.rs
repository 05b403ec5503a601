//! Property tests over the parsers with structured mutations of valid inputs (issue 10):
//! 10,000 generated inputs in all (scenario TOML 3,000, `--set` 3,000, URDF 2,500, states
//! JSON 1,500). Properties: no input panics; a rejected input is a located error that names
//! its source; an accepted scenario builds a simulation and takes steps without panicking
//! (it may diverge, with a typed error); an accepted URDF runs the dynamics.
//! Failure persistence is off, so the tests write no files.

#[path = "common/mutate.rs"]
mod mutate;

use detumble::configuration::{check_configuration, check_vector, neutral};
use detumble::dynamics::{aba, Data};
use detumble::model::urdf::{parse_urdf, RootJoint};
use detumble::sim::builtin::BUILTIN;
use detumble::sim::parse::parse_scenario;
use detumble::sim::Simulation;
use detumble::Error;
use mutate::{mutate, SPECIAL};
use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig { cases, failure_persistence: None, max_shrink_iters: 200, ..ProptestConfig::default() }
}

/// A parsed scenario is either a located error naming `source`, or a scenario that builds a
/// simulation that can step (or report divergence) without panicking.
fn check_scenario(result: detumble::Result<detumble::sim::Scenario>, source: &str) -> Result<(), TestCaseError> {
    match result {
        Err(e) => {
            prop_assert!(matches!(e, Error::Scenario { .. }), "not a located error: {e:?}");
            let msg = e.to_string();
            prop_assert!(msg.starts_with(source) || msg.starts_with("--set"), "unlocated: {msg}");
            prop_assert!(msg.len() < 600, "over-long message: {msg}");
        }
        Ok(sc) => {
            prop_assert!(sc.validate().is_ok());
            if let Ok(mut sim) = Simulation::new(sc) {
                for _ in 0..5 {
                    if sim.step().is_err() {
                        break;
                    }
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(3000))]

    #[test]
    fn mutated_scenario_files_never_panic(which in 0usize..16, op in any::<u8>(), a in any::<usize>(), b in any::<usize>()) {
        let base = BUILTIN[which % BUILTIN.len()].toml;
        let text = mutate(base, op, a, b);
        let r = catch_unwind(AssertUnwindSafe(|| {
            let r = parse_scenario(&text, "mutated.toml", &[]);
            check_scenario(r, "mutated.toml")
        }));
        prop_assert!(r.is_ok(), "panicked on:\n{text}");
        r.unwrap()?;
    }
}

/// Every leaf path of a resolved scenario (`a.b.c`), for `--set` keys.
fn leaf_paths() -> Vec<String> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(t) => walk(&p, t, out),
                _ => out.push(p),
            }
        }
    }
    let sc = parse_scenario(BUILTIN[0].toml, "b", &[]).unwrap();
    let mut out = Vec::new();
    walk("", &toml::Table::try_from(&sc).unwrap(), &mut out);
    out
}

proptest! {
    #![proptest_config(config(3000))]

    #[test]
    fn hostile_overrides_never_panic(
        which in 0usize..16,
        keys in proptest::collection::vec((any::<usize>(), any::<usize>(), any::<u8>()), 1..4),
    ) {
        let paths = leaf_paths();
        let base = &BUILTIN[which % BUILTIN.len()];
        let sets: Vec<String> = keys
            .iter()
            .map(|&(k, v, how)| {
                let key = match how % 8 {
                    0 => format!("{}.extra", paths[k % paths.len()]),
                    1 => "a..b".to_string(),
                    2 => String::new(),
                    _ => paths[k % paths.len()].clone(),
                };
                let value = match how % 5 {
                    0 => "rk4".to_string(),
                    1 => format!("[{}]", SPECIAL[v % SPECIAL.len()]),
                    _ => SPECIAL[v % SPECIAL.len()].to_string(),
                };
                if how % 13 == 0 { key } else { format!("{key}={value}") }
            })
            .collect();
        let source = format!("built-in scenario '{}'", base.name);
        let r = catch_unwind(AssertUnwindSafe(|| check_scenario(parse_scenario(base.toml, &source, &sets), &source)));
        prop_assert!(r.is_ok(), "panicked on --set {sets:?}");
        r.unwrap()?;
    }
}

fn dual_arm() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/dual_arm.urdf")).unwrap()
}

fn random_urdf(seed: u64) -> String {
    use detumble::model::random::{random_tree, TreeOptions};
    let opts = TreeOptions { bodies: 6, free_base: true, spherical: true, prismatic: true, fixed: true };
    detumble::model::urdf::to_urdf(&random_tree(seed, opts)).unwrap()
}

proptest! {
    #![proptest_config(config(2500))]

    #[test]
    fn mutated_urdf_never_panics(
        which in 0u64..4, op in any::<u8>(), a in any::<usize>(), b in any::<usize>(), op2 in any::<u8>(), fixed in any::<bool>(),
    ) {
        let base = if which == 0 { dual_arm() } else { random_urdf(which) };
        let once = mutate(&base, op, a, b);
        let text = if op2 % 3 == 0 { mutate(&once, op2, b, a) } else { once };
        let root = if fixed { RootJoint::Fixed } else { RootJoint::Free };
        let r = catch_unwind(AssertUnwindSafe(|| match parse_urdf(&text, root) {
            Err(e) => {
                let msg = e.to_string();
                assert!(!msg.is_empty());
                assert!(
                    matches!(e, Error::Urdf { .. } | Error::InvalidInertia { .. } | Error::InvalidJoint { .. }
                        | Error::Topology(_) | Error::InvalidCoupling { .. }),
                    "unexpected variant {e:?}"
                );
            }
            Ok(model) => {
                let mut data = Data::new(&model);
                let q = neutral(&model);
                let v = vec![0.1; model.nv()];
                let tau = vec![1.0; model.nv()];
                let _ = aba(&model, &mut data, &q, &v, &tau, None);
            }
        }));
        prop_assert!(r.is_ok(), "panicked on:\n{text}");
    }
}

fn valid_states() -> String {
    let model = parse_urdf(&dual_arm(), RootJoint::Free).unwrap();
    let q = neutral(&model);
    let v: Vec<f64> = (0..model.nv()).map(|k| 0.01 * k as f64).collect();
    serde_json::json!({"states": [{"q": q, "v": v, "tau": vec![0.5; model.nv()]}, {"q": q, "v": v}]}).to_string()
}

proptest! {
    #![proptest_config(config(1500))]

    #[test]
    fn mutated_states_never_panic(op in any::<u8>(), a in any::<usize>(), b in any::<usize>()) {
        let model = parse_urdf(&dual_arm(), RootJoint::Free).unwrap();
        // one state per line, so line mutations hit single entries
        let text = mutate(&valid_states().replace(',', ",\n"), op, a, b);
        let r = catch_unwind(AssertUnwindSafe(|| match detumble::states::parse_states("s.json", &text) {
            Err(e) => assert!(e.to_string().starts_with("s.json"), "{e}"),
            Ok(states) => {
                let mut data = Data::new(&model);
                for (k, s) in states.iter().enumerate() {
                    let f = |n: &str| format!("states[{k}].{n}");
                    let tau = s.tau.clone().unwrap_or_else(|| vec![0.0; model.nv()]);
                    if check_configuration(&model, &f("q"), &s.q).is_ok()
                        && check_vector(&f("v"), &s.v, model.nv()).is_ok()
                        && check_vector(&f("tau"), &tau, model.nv()).is_ok()
                    {
                        let _ = aba(&model, &mut data, &s.q, &s.v, &tau, None);
                    }
                }
            }
        }));
        prop_assert!(r.is_ok(), "panicked on:\n{text}");
    }
}
