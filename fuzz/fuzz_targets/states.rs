//! States JSON of `detumble dynamics`: parsing never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = detumble::states::parse_states("fuzz.json", text);
    }
});
