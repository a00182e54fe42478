//! The crashes `tools/fuzz-all` found (issue 16), kept as regression tests: each file in
//! `fuzz/regressions/` gets a clean error naming the problem, exit 1, and no panic text.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn regression(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(name)
}

/// `hoverlab estimate FILE`: (exit code, stderr).
fn estimate(file: &PathBuf) -> (Option<i32>, String) {
    estimate_limited(file, None)
}

/// `hoverlab estimate FILE`, under `ulimit -v KIB` when given: (exit code, stderr). A run still
/// going after 20 s is killed and the test fails (an endless loop is a finding too).
fn estimate_limited(file: &PathBuf, address_space_kib: Option<u64>) -> (Option<i32>, String) {
    let mut cmd = match address_space_kib {
        Some(kib) => {
            let mut c = Command::new("sh");
            c.arg("-c")
                .arg(format!(r#"ulimit -v {kib} && exec "$0" estimate "$1""#))
                .arg(env!("CARGO_BIN_EXE_hoverlab"));
            c
        }
        None => {
            let mut c = Command::new(env!("CARGO_BIN_EXE_hoverlab"));
            c.arg("estimate");
            c
        }
    };
    let mut child = cmd
        .arg(file)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run hoverlab");
    // stderr drained on its own thread, so a long error text cannot block the child
    let mut stderr = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut err = String::new();
        stderr.read_to_string(&mut err).expect("read stderr");
        err
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for hoverlab") {
            break s;
        }
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("hoverlab estimate {} still running after 20 s", file.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (status.code(), reader.join().expect("stderr thread"))
}

#[test]
fn a_dataflash_fmt_record_shorter_than_its_header_is_an_error_not_a_panic() {
    // found by the dataflash target: a mutated FMT gives a type a length below 3, which
    // ardupilot-binlog 0.2 turns into `msg_len - 3` (capacity overflow)
    let (code, err) = estimate(&regression("dataflash-capacity-overflow.bin"));
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("DataFlash log is corrupted at byte"), "{err}");
}

#[test]
fn an_mcap_summary_record_of_4_gb_is_an_error_not_an_abort() {
    // found by the mcap target: a 478-byte file whose summary declares a 4 GB record, which
    // `mcap::Summary::read` (no record length limit) tried to allocate
    let (code, err) = estimate(&regression("mcap-oom-4GB-alloc.mcap"));
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked") && !err.contains("memory allocation"), "{err}");
    assert!(err.contains("MCAP is truncated or corrupted"), "{err}");
}

#[test]
fn an_mcap_string_longer_than_its_record_is_an_error_without_a_2_gb_allocation() {
    // found by the mcap target: a 53-byte Header record whose profile string declares
    // 0x89000004 bytes; binrw 0.15.2 reserved them all before reading (vendor/README.md).
    // Run under a 1 GiB address-space limit, where that reservation is an abort.
    let (code, err) = estimate_limited(&regression("mcap-oom-2GB-header-string.mcap"), Some(1 << 20));
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked") && !err.contains("memory allocation"), "{err}");
    assert!(err.contains("MCAP is truncated or corrupted"), "{err}");
}

#[test]
fn an_mcap_attachment_shorter_than_its_crc_is_an_error_not_a_panic() {
    // found by the mcap target: a 35-byte Attachment record whose header leaves fewer than the
    // 4 CRC bytes; mcap 0.26.0 sliced `body[header_len..body.len() - 4]` (vendor/README.md)
    let (code, err) = estimate(&regression("mcap-attachment-shorter-than-crc.mcap"));
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("MCAP is truncated or corrupted: Attachment length"),
        "{err}"
    );
}

#[test]
fn an_mcap_footer_pointing_past_the_end_is_an_error_not_an_endless_loop() {
    // found by the mcap target (a timeout): a 59-byte file whose footer's summary_start lies
    // beyond the file; the summary reader, told its seek landed at the end, asked for the same
    // seek for ever. Killed after 20 s, and then the test fails.
    let (code, err) = estimate(&regression("mcap-summary-read-loop.mcap"));
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("not an MCAP file"), "{err}");
}
