//! Fuzz target: arbitrary text read as a vehicle file (`hoverlab_model::Vehicle::from_toml`);
//! an accepted vehicle must print as TOML that loads back unchanged (the README's promise).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(v) = hoverlab_model::Vehicle::from_toml(text) {
        let again = hoverlab_model::Vehicle::from_toml(&v.to_toml()).expect("a printed vehicle loads back");
        assert_eq!(again.to_toml(), v.to_toml());
    }
});
