//! Fuzz target: arbitrary bytes read as a Dataflash recording (the whole pipeline of
//! `hoverlab estimate --format dataflash`, `hoverlab_replay::io::load_bytes`): an error or a
//! recording, never a panic.
#![no_main]
use hoverlab_replay::io::{Format, LoadOptions, load_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let opts = LoadOptions {
        format: Some(Format::Dataflash),
        ..LoadOptions::default()
    };
    let _ = load_bytes(data.to_vec(), std::path::Path::new("fuzz.input"), opts);
});
