//! Fuzz target: arbitrary text read as a scenario file (`hoverlab_sim::Scenario::from_toml`):
//! an error naming the field or a scenario, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = hoverlab_sim::Scenario::from_toml(text);
});
