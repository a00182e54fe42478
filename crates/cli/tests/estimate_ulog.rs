//! `hoverlab estimate` on PX4 ULogs: the committed excerpt of pyulog's sample log, copies of it
//! without a topic, truncated and with flipped bytes.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;

fn excerpt() -> Vec<u8> {
    std::fs::read(data(ULOG_EXCERPT)).unwrap()
}

fn estimate_bytes(bytes: &[u8]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.ulg");
    std::fs::write(&path, bytes).unwrap();
    estimate_mekf(path.to_str().unwrap(), &["--json"])
}

#[test]
fn the_excerpt_is_compared_with_px4s_own_estimate_and_says_so() {
    let r = estimate_mekf(data(ULOG_EXCERPT).to_str().unwrap(), &["--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["format"], "ulog");
    assert!(
        j["reference"].as_str().unwrap().contains("not ground truth"),
        "{}",
        j["reference"]
    );
    assert_eq!(j["samples"], 2077);
    let m = filter(&j, "mekf");
    let inc = m["rmse_deg"]["inclination"].as_f64().unwrap();
    let total = m["rmse_deg"]["total"].as_f64().unwrap();
    println!("mekf vs PX4 attitude_estimator_q on the excerpt: total {total:.2}°, inclination {inc:.2}°");
    // Two estimators on the same sensors agree on the tilt to well under a degree.
    assert!(inc < 1.0, "inclination {inc}");
    // measured 0.73°; held to 1.3×
    assert!(total < 0.95, "total {total}");
    // The table version says it too.
    let t = estimate_mekf(data(ULOG_EXCERPT).to_str().unwrap(), &[]);
    assert!(t.stdout.contains("not ground truth"), "{}", t.stdout);
}

#[test]
fn a_log_without_the_attitude_topic_names_it() {
    let r = estimate_bytes(&ulog_without_topic(&excerpt(), "vehicle_attitude"));
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(r.stderr.contains("no topic `vehicle_attitude`"), "{}", r.stderr);
}

#[test]
fn a_log_without_sensor_combined_names_it() {
    let r = estimate_bytes(&ulog_without_topic(&excerpt(), "sensor_combined"));
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("no topic `sensor_combined`"), "{}", r.stderr);
}

#[test]
fn a_truncated_log_is_read_up_to_its_last_whole_record_and_says_so() {
    let bytes = excerpt();
    let records = ulog_records(&bytes);
    assert_eq!(
        imu_records_before(&bytes, bytes.len()),
        2077,
        "the count is the reader's on the whole log"
    );
    let whole = estimate_mekf(data(ULOG_EXCERPT).to_str().unwrap(), &["--json"]).json();
    // Cut inside data records: the samples of the whole records before the cut are recovered.
    let data_records: Vec<(usize, usize, u8)> = records.iter().copied().filter(|r| r.2 == b'D').collect();
    let m = data_records.len();
    for &(s, e, kind) in [data_records[m / 2], data_records[m - 3], data_records[m * 3 / 4]].iter() {
        assert_eq!(kind, b'D');
        let cut = s + (e - s) / 2;
        let r = estimate_bytes(&bytes[..cut]);
        assert!(r.ok(), "cut at {cut}: {}", r.stderr);
        let j = r.json();
        let n = imu_records_before(&bytes, cut);
        assert_eq!(j["samples"].as_u64().unwrap() as usize, n, "cut at {cut}");
        assert!(n < 2077);
        let note = j["notes"][0].as_str().unwrap();
        assert!(note.contains("ULog truncated"), "{note}");
        assert!(note.contains(&format!("ends at byte {s} of {cut}")), "{note}");
        assert!(note.contains(&format!("recovered {n} IMU samples")), "{note}");
        // The text output says it too.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cut.ulg");
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let t = estimate_mekf(path.to_str().unwrap(), &[]);
        assert!(t.stdout.contains("ULog truncated"), "{}", t.stdout);
        // What was recovered is the whole log's start: the same duration per sample.
        let per = |j: &serde_json::Value| j["duration_s"].as_f64().unwrap() / (j["samples"].as_f64().unwrap() - 1.0);
        assert!((per(&j) - per(&whole)).abs() < 0.1 * per(&whole));
    }
    // Cut inside the definitions: nothing to recover, an error.
    let (s, e, _) = records[5];
    let r = estimate_bytes(&bytes[..s + (e - s) / 2]);
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    // Cut on a record boundary it is a valid log (shorter), not a truncated one.
    let r = estimate_bytes(&bytes[..records[records.len() / 2].0]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(!r.stdout.contains("truncated"), "{}", r.stdout);
}

#[test]
fn corrupted_logs_are_errors_never_panics() {
    let bytes = excerpt();
    // Not a ULog at all.
    let mut b = bytes.clone();
    b[0] = b'X';
    let r = estimate_bytes(&b);
    assert_eq!(r.code, Some(1));
    // A data record shorter than its message format: the stream is misaligned after it.
    let records = ulog_records(&bytes);
    let (s, _, kind) = records[records.len() / 2];
    assert_eq!(kind, b'D');
    let mut b = bytes.clone();
    b[s] = 4;
    b[s + 1] = 0;
    let r = estimate_bytes(&b);
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(
        r.stderr.contains("corrupted") || r.stderr.contains("truncated"),
        "{}",
        r.stderr
    );
    // (A record of an unknown type is skipped, as the ULog specification requires of readers.)
    // A record size blown up past the end of the file.
    let mut b = bytes.clone();
    b[s] = 0xFF;
    b[s + 1] = 0xFF;
    let r = estimate_bytes(&b);
    assert_eq!(r.code, Some(1));
    // Flipped bytes anywhere: an answer or an error, never a panic or a crash.
    let n = bytes.len();
    for k in 0..60 {
        let pos = (k * 7919 + 13) % n;
        let mut b = bytes.clone();
        b[pos] ^= 0xA5;
        let r = estimate_bytes(&b);
        assert!(
            matches!(r.code, Some(0) | Some(1)),
            "byte {pos}: exit {:?}\n{}",
            r.code,
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "byte {pos}: {}", r.stderr);
    }
}

/// The bytes of `bytes` with one record (`kind`, `payload`) inserted before the first record of
/// type `before`.
fn with_record(bytes: &[u8], before: u8, kind: u8, payload: &[u8]) -> Vec<u8> {
    let (at, _, _) = *ulog_records(bytes).iter().find(|r| r.2 == before).unwrap();
    let mut b = bytes[..at].to_vec();
    b.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    b.push(kind);
    b.extend_from_slice(payload);
    b.extend_from_slice(&bytes[at..]);
    b
}

#[test]
fn records_that_panic_px4_ulog_are_one_clean_error_naming_the_byte() {
    let bytes = excerpt();
    // Each of these made px4-ulog 0.6.1 index out of bounds (found by fuzzing).
    for (what, before, kind, payload) in [
        ("P, key length 0xFF", b'F', b'P', &[0xFFu8, b'a', b'b'][..]),
        ("empty P", b'F', b'P', &[][..]),
        ("empty A", b'D', b'A', &[][..]),
        ("1-byte A", b'D', b'A', &[0u8][..]),
    ] {
        let r = estimate_bytes(&with_record(&bytes, before, kind, payload));
        assert_eq!(r.code, Some(1), "{what}: {}", r.stdout);
        assert!(
            !r.stderr.contains("panicked") && !r.stderr.contains("backtrace"),
            "{what}: {}",
            r.stderr
        );
        assert_eq!(r.stderr.trim().lines().count(), 1, "{what}: {}", r.stderr);
        assert!(
            r.stderr.contains("ULog is corrupted") && r.stderr.contains("at byte"),
            "{what}: {}",
            r.stderr
        );
    }
    // A well-formed parameter record inserted the same way is still read.
    let mut p = vec![b"float x".len() as u8];
    p.extend_from_slice(b"float x");
    p.extend_from_slice(&1.5f32.to_le_bytes());
    let r = estimate_bytes(&with_record(&bytes, b'F', b'P', &p));
    assert!(r.ok(), "{}", r.stderr);
}
