//! `hoverlab estimate`, `evaluate` and `tune` on the committed ROS 2 bag (MCAP) and ArduPilot
//! DataFlash log: every filter scored against the log's own reference, labelled as agreement, the
//! frame conversion in the notes; topics by flag; bad input named.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;

const BAG: &str = "ros2/broad07_excerpt.mcap";
const BIN: &str = "ardupilot/broad07_excerpt.bin";

fn estimate_all(rel: &str, extra: &[&str]) -> serde_json::Value {
    let path = data(rel);
    let mut args = vec![
        "estimate",
        "--input",
        path.to_str().unwrap(),
        "--filter",
        "all",
        "--skip-s",
        "8.5",
        "--json",
    ];
    args.extend_from_slice(extra);
    let r = hoverlab(&args);
    assert!(r.ok(), "{}", r.stderr);
    r.json()
}

/// Every filter that ran has a finite RMSE; prints them.
fn every_filter_scored(j: &serde_json::Value, what: &str) {
    let filters = j["filters"].as_array().unwrap();
    assert!(filters.len() >= 8, "{what}: {} filters", filters.len());
    for f in filters {
        let total = f["rmse_deg"]["total"].as_f64();
        assert!(total.is_some_and(f64::is_finite), "{what}: {} has no RMSE", f["name"]);
        println!(
            "{what}: {:28} total {:6.2}°",
            f["name"].as_str().unwrap(),
            total.unwrap()
        );
    }
}

#[test]
fn estimate_on_the_bag_scores_every_filter_and_says_how_the_frames_were_converted() {
    let j = estimate_all(BAG, &[]);
    assert_eq!(j["format"], "mcap");
    assert_eq!(j["samples"], 6286);
    assert!(
        j["reference"].as_str().unwrap().contains("agreement"),
        "{}",
        j["reference"]
    );
    let notes = j["notes"].to_string();
    assert!(notes.contains("REP 103") && notes.contains("NED / FRD"), "{notes}");
    every_filter_scored(&j, "bag");
    let mekf = filter(&j, "mekf")["rmse_deg"]["total"].as_f64().unwrap();
    // The same samples scored from BROAD's CSV give mekf 1.75° (README): the bag reproduces them.
    assert!(mekf < 2.5, "mekf {mekf}");
}

#[test]
fn estimate_on_the_bin_scores_every_filter_against_ardupilots_attitude_as_agreement() {
    let j = estimate_all(BIN, &[]);
    assert_eq!(j["format"], "dataflash");
    let reference = j["reference"].as_str().unwrap();
    assert!(
        reference.contains("not ground truth") && reference.contains("agreement"),
        "{reference}"
    );
    assert!(j["notes"].to_string().contains("FRD / NED"), "{}", j["notes"]);
    every_filter_scored(&j, "bin");
}

#[test]
fn the_format_flag_and_the_topic_flags_reach_the_reader() {
    let j = estimate_all(
        BAG,
        &[
            "--format",
            "mcap",
            "--topic-imu",
            "/imu/data",
            "--topic-mag",
            "/imu/mag",
            "--topic-ref",
            "/mocap/pose",
        ],
    );
    assert_eq!(j["samples"], 6286);
    let path = data(BAG);
    let r = hoverlab(&[
        "estimate",
        "--input",
        path.to_str().unwrap(),
        "--topic-imu",
        "/imu",
        "--json",
    ]);
    assert_eq!(r.code, Some(1));
    assert!(
        r.stderr.contains("--topic-imu /imu: the bag has no such topic")
            && r.stderr.contains("/imu/data (sensor_msgs/msg/Imu"),
        "{}",
        r.stderr
    );
    // A DataFlash log read as MCAP is refused, not misread.
    let bin = data(BIN);
    let r = hoverlab(&["estimate", "--input", bin.to_str().unwrap(), "--format", "mcap"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("not an MCAP file"), "{}", r.stderr);
}

#[test]
fn evaluate_and_tune_read_both_formats() {
    let dir = tempfile::tempdir().unwrap();
    for rel in [BAG, BIN] {
        std::fs::copy(
            data(rel),
            dir.path().join(std::path::Path::new(rel).file_name().unwrap()),
        )
        .unwrap();
    }
    let d = dir.path().to_str().unwrap();
    let r = hoverlab(&["evaluate", d, "--filter", "mekf", "--skip-s", "8.5", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["recordings"].as_array().unwrap().len(), 2);
    assert_eq!(j["mean"]["mekf"]["recordings"], 2);
    let bag = data(BAG);
    let r = hoverlab(&[
        "tune",
        "--input",
        bag.to_str().unwrap(),
        "--filter",
        "madgwick",
        "--max-evals",
        "4",
        "--skip-s",
        "8.5",
        "--topic-imu",
        "/imu/data",
        "--json",
    ]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(r.json()["best_mean_total_rmse_deg"].as_f64().unwrap().is_finite());
}
