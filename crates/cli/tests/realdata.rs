//! The full recordings of the developer data set (`../shared/data`, or `$HOVERLAB_DATA`):
//! BROAD trials 07 and 16, the two RepoIMU T-stick trials, and pyulog's PX4 sample log.
//! They are not in the repository, so these tests are `#[ignore]`d and `.ci/real-data` runs them
//! (`--include-ignored`); every test prints its table.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;
use serde_json::Value;

fn evaluate(paths: &[&str]) -> Value {
    let root = shared_data();
    let mut args: Vec<String> = vec!["evaluate".into(), "--json".into()];
    for p in paths {
        let full = root.join(p);
        assert!(full.exists(), "{} missing (set HOVERLAB_DATA)", full.display());
        args.push(full.to_str().unwrap().into());
    }
    let r = hoverlab(&args);
    assert!(r.ok(), "{}", r.stderr);
    r.json()
}

fn rmse(f: &Value, key: &str) -> f64 {
    f["rmse_deg"][key].as_f64().unwrap_or(f64::NAN)
}

fn print_table(rec: &Value) {
    println!("{}", rec["input"].as_str().unwrap());
    println!("  {:<27} {:>7} {:>7} {:>7}", "RMSE (deg)", "total", "incl.", "head.");
    for f in rec["filters"].as_array().unwrap() {
        println!(
            "  {:<27} {:>7.2} {:>7.2} {:>7.2}",
            f["name"].as_str().unwrap(),
            rmse(f, "total"),
            rmse(f, "inclination"),
            rmse(f, "heading")
        );
    }
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn broad_07_and_16_score_every_filter_over_the_movement_phase() {
    let j = evaluate(&[
        "broad/07_undisturbed_fast_rotation_B_std.csv",
        "broad/16_undisturbed_fast_translation_B_std.csv",
    ]);
    let recs = j["recordings"].as_array().unwrap();
    // The movement phases of BROAD's README: 33617 and 32073 samples, all with a reference.
    for (rec, (n, moving)) in recs.iter().zip([(52518, 33617), (53392, 32073)]) {
        print_table(rec);
        assert_eq!(rec["samples"], n);
        for f in rec["filters"].as_array().unwrap() {
            assert_eq!(f["scored_samples"], moving, "{}", f["name"]);
            assert_eq!(f["skipped_samples"], 0);
            assert!(rmse(f, "total").is_finite(), "{}", f["name"]);
        }
    }
    // The reference NaNs (3 % / 6 %, outside the movement phase) are counted.
    assert_eq!(recs[0]["reference_nan_samples"], 1594);
    assert_eq!(recs[1]["reference_nan_samples"], 3268);
    // Published baseline (BROAD repo, Madgwick β = 0.12 at TAGP): 5.00° / 4.82° total. Ours, with its
    // own defaults, within 1.3× of it — a frame or sign error gives tens of degrees.
    for (rec, published) in recs.iter().zip([5.00, 4.82]) {
        let m = rmse(filter(rec, "madgwick"), "total");
        assert!(
            m < 1.3 * published,
            "madgwick {m} against BROAD's published {published}"
        );
    }
    // Every filter held to 1.3× its total RMSE measured on 2026-12-22 (issue 19: a bound a
    // regression crosses). The paper's filters are tuned for the prototype's 2-axis compass and
    // noise (paper eq. 26), not BROAD's IMU: their large errors are theirs, and a bound keeps them
    // from growing unnoticed. mekf and madgwick have the peer references above and below.
    let measured: [(&str, [f64; 2]); 8] = [
        ("dcm-complementary", [28.03, 62.90]),
        ("passive-complementary", [4.60, 17.56]),
        ("passive-complementary-bias", [15.10, 44.02]),
        ("ekf", [57.34, 93.74]),
        ("ekf-bias", [12.27, 100.08]),
        ("mekf", [1.55, 0.71]),
        ("madgwick", [5.23, 5.03]),
        ("mahony", [11.62, 45.93]),
    ];
    for (name, totals) in measured {
        for (rec, was) in recs.iter().zip(totals) {
            let now = rmse(filter(rec, name), "total");
            assert!(now < 1.3 * was, "{name}: {now:.2}° against {was:.2}° measured");
        }
    }
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn broad_hdf5_originals_score_as_their_std_csv() {
    // The HDF5 originals hold the full doubles, the _std.csv 7 significant digits of them; a
    // _std.csv written at full precision from the HDF5 file is the same recording to the bit.
    let dir = tempfile::tempdir().unwrap();
    let mut paths = Vec::new();
    for trial in ["07_undisturbed_fast_rotation_B", "16_undisturbed_fast_translation_B"] {
        let full = dir.path().join(format!("{trial}_full_std.csv"));
        Broad::read(&shared_data().join(format!("broad/{trial}.hdf5"))).write_std_csv(&full);
        paths.push(format!("broad/{trial}.hdf5"));
        paths.push(format!("broad/{trial}_std.csv"));
        paths.push(full.to_str().unwrap().to_string());
    }
    let j = evaluate(&paths.iter().map(String::as_str).collect::<Vec<_>>());
    let recs = j["recordings"].as_array().unwrap();
    for (three, (n, nan)) in recs.chunks(3).zip([(52518, 1594), (53392, 3268)]) {
        let [h5, csv, full] = three else { unreachable!() };
        assert_eq!(h5["format"], "hdf5");
        for rec in three {
            assert_eq!(
                (rec["samples"].as_u64(), rec["reference_nan_samples"].as_u64()),
                (Some(n), Some(nan)),
                "{}",
                rec["input"]
            );
            assert_eq!(rec["notes"], h5["notes"]);
        }
        let mut worst: f64 = 0.0;
        let filters = |r: &Value| r["filters"].as_array().unwrap().clone();
        for ((a, b), c) in filters(h5).iter().zip(&filters(csv)).zip(&filters(full)) {
            let name = a["name"].as_str().unwrap();
            assert_eq!((&b["name"], &c["name"]), (&a["name"], &a["name"]));
            for other in [b, c] {
                assert_eq!(a["scored_samples"], other["scored_samples"], "{name}");
                assert_eq!(a["skipped_samples"], other["skipped_samples"], "{name}");
            }
            assert_eq!(a["rmse_deg"], c["rmse_deg"], "{name}: HDF5 vs the full-precision CSV");
            // ekf and ekf-bias lose track on these trials (57-109 deg RMSE) and turn the
            // 7-digit rounding (5e-7 relative) into 2e-3 deg (ekf) .. 9 deg (ekf-bias, trial 16);
            // the full-precision CSV above checks the reader for them.
            if name == "ekf" || name == "ekf-bias" {
                continue;
            }
            for key in ["total", "inclination", "heading"] {
                let d = (rmse(a, key) - rmse(b, key)).abs();
                assert!(d < 1e-3, "{name} {key}: {} vs {}", rmse(a, key), rmse(b, key));
                worst = worst.max(d);
            }
        }
        println!(
            "{}: same RMSEs as the full-precision CSV; vs _std.csv largest difference {worst:.1e} deg (without ekf, ekf-bias)",
            h5["input"].as_str().unwrap()
        );
    }
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn mekf_beats_vqf_on_broad_07_and_16() {
    // Issue 6's targets are VQF's figures on these trials (online, default parameters,
    // 9D, BROAD's metric): 1.755° (07) and 0.742° (16), measured with the PyPI package
    // vqf 2.1.2 on this machine's copies of the trials.
    let j = evaluate(&[
        "broad/07_undisturbed_fast_rotation_B_std.csv",
        "broad/16_undisturbed_fast_translation_B_std.csv",
    ]);
    let recs = j["recordings"].as_array().unwrap();
    let t07 = rmse(filter(&recs[0], "mekf"), "total");
    let t16 = rmse(filter(&recs[1], "mekf"), "total");
    println!("mekf total RMSE: trial 07 {t07:.2}° (VQF 1.755°), trial 16 {t16:.2}° (VQF 0.742°)");
    assert!(t07 < 1.75 && t16 < 0.74, "07: {t07:.3}°, 16: {t16:.3}°");
}

/// The magnetometer's lag behind the gyro (s) by a second method, from the sensors alone:
/// the body-frame field obeys `ṁ = −ω × m`, so the lag is the shift `k` (in samples, refined
/// by a parabola through the three best) that makes the field's finite difference agree best
/// with `−ω(t − k) × m` over the moving samples.
fn lag_by_kinematics(path: &std::path::Path) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    let dt = rows[1][0] - rows[0][0];
    let v = |r: &Vec<f64>, i: usize| nalgebra::Vector3::new(r[i], r[i + 1], r[i + 2]);
    let cost = |k: usize| -> f64 {
        let mut sum = 0.0;
        for i in 20..rows.len() - 1 {
            if rows[i][14] != 1.0 {
                continue;
            }
            let (m0, m1) = (v(&rows[i], 7), v(&rows[i + 1], 7));
            let m = (m0 + m1) * 0.5;
            // the gyro at i (rate over the step into i) is centred half a step before i, as is
            // the mid-point field difference between i and i + 1 half a step after: shift by one
            let w = (v(&rows[i - k], 1) + v(&rows[i + 1 - k], 1)) * 0.5;
            sum += ((m1 - m0) / dt + w.cross(&m)).norm_squared();
        }
        sum
    };
    let c: Vec<f64> = (0..12).map(cost).collect();
    let k = (1..11).min_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap();
    let shift = 0.5 * (c[k - 1] - c[k + 1]) / (c[k - 1] - 2.0 * c[k] + c[k + 1]);
    (k as f64 + shift) * dt
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn mekf_finds_the_magnetometer_delay_that_the_kinematics_show() {
    let trials = [
        "broad/07_undisturbed_fast_rotation_B_std.csv",
        "broad/16_undisturbed_fast_translation_B_std.csv",
    ];
    let j = evaluate(&trials);
    for (rec, trial) in j["recordings"].as_array().unwrap().iter().zip(trials) {
        let d = &filter(rec, "mekf")["mag_delay"];
        let (ms, std_ms) = (d["ms"].as_f64().unwrap(), d["std_ms"].as_f64().unwrap());
        // BROAD's gyro samples are instantaneous; the filters take each as the rate over the
        // step into it (the fixtures' convention), so their attitude runs half a step (1.75 ms)
        // ahead of the gyro's instants, and the delay they see is that much longer
        let lag_ms = lag_by_kinematics(&shared_data().join(trial)) * 1e3;
        let expected_ms = lag_ms + 0.5 * 3.5;
        println!(
            "{trial}: mekf {ms:.2} ± {std_ms:.2} ms; kinematics {lag_ms:.2} ms + half a step = {expected_ms:.2} ms"
        );
        assert!((ms - expected_ms).abs() < 1.0, "mekf {ms:.2} ms vs {expected_ms:.2} ms");
    }
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn repoimu_is_aligned_and_every_filter_tracks_the_inclination() {
    let j = evaluate(&["repoimu/TStick_Test04_Trial1.csv", "repoimu/TStick_Test08_Trial1.csv"]);
    for rec in j["recordings"].as_array().unwrap() {
        print_table(rec);
        let note = rec["notes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_str)
            .find(|n| n.starts_with("reference aligned"))
            .expect("alignment note")
            .to_string();
        println!("  {note}");
        // README: world z tilted 1.6–1.7° from the vertical, the horizontal field 144–152° from Vicon +x,
        // i.e. 54–62° from Vicon +y, which is north after the z-up → NED relabelling.
        let num = |after: &str| -> f64 {
            let s = &note[note.find(after).unwrap() + after.len()..];
            s.trim_start().split('°').next().unwrap().parse().unwrap()
        };
        let (heading, tilt) = (num("heading offset"), num("tilt offset"));
        assert!((1.4..1.9).contains(&tilt), "tilt {tilt}");
        assert!((50.0..66.0).contains(&heading.abs()), "heading {heading}");
        let inc = rmse(filter(rec, "mekf"), "inclination");
        assert!(inc < 5.0, "mekf inclination {inc}");
    }
    // Every filter's inclination held to 1.3× its figure measured on 2026-12-22 (Test04, Test08):
    // the T-stick's inclination is what every filter can track (its heading is the recording's
    // field, README); a bound a regression crosses (issue 19).
    let measured: [(&str, [f64; 2]); 8] = [
        ("dcm-complementary", [2.16, 3.85]),
        ("passive-complementary", [2.07, 3.04]),
        ("passive-complementary-bias", [2.19, 4.08]),
        ("ekf", [2.90, 28.34]),
        ("ekf-bias", [2.18, 10.51]),
        ("mekf", [2.11, 0.28]),
        ("madgwick", [2.29, 2.34]),
        ("mahony", [2.22, 3.30]),
    ];
    let recs = j["recordings"].as_array().unwrap();
    for (name, incs) in measured {
        for (rec, was) in recs.iter().zip(incs) {
            let now = rmse(filter(rec, name), "inclination");
            assert!(
                now < 1.3 * was,
                "{name}: inclination {now:.2}° against {was:.2}° measured"
            );
        }
    }
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn px4_sample_log_agrees_with_px4s_own_estimate_and_with_its_std_csv() {
    let j = evaluate(&["px4_pyulog/sample.ulg", "px4_pyulog/sample_std.csv"]);
    let recs = j["recordings"].as_array().unwrap();
    for rec in recs {
        print_table(rec);
    }
    let ulog = filter(&recs[0], "mekf");
    let csv = filter(&recs[1], "mekf");
    assert!(recs[0]["reference"].as_str().unwrap().contains("not ground truth"));
    assert_eq!(recs[0]["samples"], 17070);
    println!(
        "mekf vs PX4 attitude_estimator_q: total {:.2}°, inclination {:.2}°, heading {:.2}°",
        rmse(ulog, "total"),
        rmse(ulog, "inclination"),
        rmse(ulog, "heading")
    );
    assert!(rmse(ulog, "inclination") < 0.5 && rmse(ulog, "total") < 2.0, "{ulog}");
    // The _std.csv was made from the same log (held magnetometer, slerped reference): the ULog
    // reader must give nearly the same score.
    assert_eq!(recs[1]["samples"], 17070);
    assert!(
        (rmse(ulog, "inclination") - rmse(csv, "inclination")).abs() < 0.05,
        "{ulog}\n{csv}"
    );
    assert!((rmse(ulog, "total") - rmse(csv, "total")).abs() < 0.3, "{ulog}\n{csv}");
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn px4_sample_log_cut_at_3_mb_is_read_up_to_its_last_whole_record() {
    let bytes = std::fs::read(shared_data().join("px4_pyulog/sample.ulg")).unwrap();
    let cut = 3_000_000;
    let records = ulog_records(&bytes);
    let (s, _, _) = *records.iter().find(|&&(s, e, _)| s < cut && e > cut).unwrap();
    assert!(s < cut, "3 MB falls inside a record");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample_3mb.ulg");
    std::fs::write(&path, &bytes[..cut]).unwrap();
    let r = estimate_mekf(path.to_str().unwrap(), &["--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let n = imu_records_before(&bytes, cut);
    assert_eq!(j["samples"].as_u64().unwrap() as usize, n);
    let note = j["notes"][0].as_str().unwrap();
    println!("{note}");
    assert!(
        note.contains(&format!("ends at byte {s} of {cut}")) && note.contains(&format!("recovered {n} IMU samples")),
        "{note}"
    );
    // The whole log has more.
    let whole = estimate_mekf(
        shared_data().join("px4_pyulog/sample.ulg").to_str().unwrap(),
        &["--json"],
    )
    .json();
    assert!(whole["samples"].as_u64().unwrap() as usize > n);
    assert!(filter(&j, "mekf")["rmse_deg"]["inclination"].as_f64().unwrap() < 2.0);
}
