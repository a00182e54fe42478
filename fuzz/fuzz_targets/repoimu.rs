//! Fuzz target: arbitrary bytes read as a Repoimu recording (the whole pipeline of
//! `hoverlab estimate --format repoimu`, `hoverlab_replay::io::load_bytes`): an error or a
//! recording, never a panic.
#![no_main]
use hoverlab_replay::io::{Format, LoadOptions, load_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = LoadOptions {
        format: Some(Format::Repoimu),
        ..LoadOptions::default()
    };
    let _ = load_bytes(data.to_vec(), std::path::Path::new("fuzz.input"), opts);
});
