//! Scenario TOML text: parsing and validation never panic; an accepted scenario builds.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(sc) = detumble::sim::parse::parse_scenario(text, "fuzz.toml", &[]) {
            let _ = detumble::sim::Simulation::new(sc);
        }
    }
});
