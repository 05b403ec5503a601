//! `--set` overrides (one per line) on the paper's main scenario: never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let sets: Vec<String> = text.lines().take(8).map(str::to_string).collect();
        let base = detumble::sim::builtin::find("sim2_ppasmc").expect("built-in").toml;
        if let Ok(sc) = detumble::sim::parse::parse_scenario(base, "sim2_ppasmc", &sets) {
            let _ = detumble::sim::Simulation::new(sc);
        }
    }
});
