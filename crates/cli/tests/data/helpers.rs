//! Helpers shared by the `hoverlab` integration tests (included with `#[path]`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The output of one `hoverlab` run.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("not JSON ({e}):\n{}\n{}", self.stdout, self.stderr))
    }
}

/// Run the built `hoverlab` binary.
pub fn hoverlab<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_hoverlab"))
        .args(args)
        .output()
        .expect("cannot run hoverlab");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A file of the committed test data.
pub fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(rel)
}

pub const BROAD_EXCERPT: &str = "broad/07_undisturbed_fast_rotation_B_excerpt_std.csv";
pub const ULOG_EXCERPT: &str = "px4/sample_excerpt.ulg";

/// The developer data set (full recordings): `$HOVERLAB_DATA`, else `../shared/data` beside the checkout.
pub fn shared_data() -> PathBuf {
    match std::env::var_os("HOVERLAB_DATA") {
        Some(p) => PathBuf::from(p),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    }
}

/// The filter entry `name` of a report's `filters`.
pub fn filter<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["filters"]
        .as_array()
        .and_then(|a| a.iter().find(|f| f["name"] == name))
        .unwrap_or_else(|| panic!("no filter {name} in {report}"))
}

/// One ULog record: (start, end, type) byte positions.
pub fn ulog_records(buf: &[u8]) -> Vec<(usize, usize, u8)> {
    let mut out = Vec::new();
    let mut pos = 16;
    while pos + 3 <= buf.len() {
        let size = u16::from_le_bytes([buf[pos], buf[pos + 1]]) as usize;
        let end = pos + 3 + size;
        assert!(end <= buf.len(), "test ULog is itself truncated");
        out.push((pos, end, buf[pos + 2]));
        pos = end;
    }
    out
}

/// The ULog without topic `name`: its subscription and data records removed (still a valid ULog).
pub fn ulog_without_topic(buf: &[u8], name: &str) -> Vec<u8> {
    let mut out = buf[..16].to_vec();
    let mut ids = Vec::new();
    for (s, e, kind) in ulog_records(buf) {
        let payload = &buf[s + 3..e];
        match kind {
            b'A' if &payload[3..] == name.as_bytes() => {
                ids.push(u16::from_le_bytes([payload[1], payload[2]]));
                continue;
            }
            b'D' if ids.contains(&u16::from_le_bytes([payload[0], payload[1]])) => continue,
            _ => {}
        }
        out.extend_from_slice(&buf[s..e]);
    }
    out
}
