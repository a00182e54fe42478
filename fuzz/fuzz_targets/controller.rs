//! Fuzz target: arbitrary text read as a controller file
//! (`hoverlab_design::paper::ControllerConfig::from_toml`); an accepted one is designed on the
//! prototype (`hoverlab_sim::Designed::with_config`): an error or gains, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(c) = hoverlab_design::paper::ControllerConfig::from_toml(text) {
        let _ = hoverlab_sim::Designed::with_config(&hoverlab_model::Vehicle::default(), &c, 50.0);
    }
});
