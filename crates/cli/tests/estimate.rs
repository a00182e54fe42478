//! `hoverlab estimate` end to end, on the committed BROAD excerpt and on damaged copies of it.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;

fn broad_lines() -> Vec<String> {
    std::fs::read_to_string(data(BROAD_EXCERPT))
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn broad_excerpt_is_scored_over_its_movement_phase() {
    let r = estimate_mekf(data(BROAD_EXCERPT).to_str().unwrap(), &["--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["samples"], 6286);
    let m = filter(&j, "mekf");
    // 3856 rows of the excerpt have movement = 1, all with a reference.
    assert_eq!(m["scored_samples"], 3856);
    assert_eq!(m["skipped_samples"], 0);
    let rmse = &m["rmse_deg"];
    let (t, i, h) = (
        rmse["total"].as_f64().unwrap(),
        rmse["inclination"].as_f64().unwrap(),
        rmse["heading"].as_f64().unwrap(),
    );
    println!("mekf on the BROAD 07 excerpt: total {t:.2}°, inclination {i:.2}°, heading {h:.2}°");
    // measured 1.75° (README); held to 1.3×
    assert!(t.is_finite() && t < 2.3, "total {t}");
    // total² ≤ inclination² + heading² holds for every sample, hence for the RMSE.
    assert!(
        t <= (i * i + h * h).sqrt() + 1e-9 && t >= i.max(h) - 1e-9,
        "{t} {i} {h}"
    );
    for axis in ["roll", "pitch", "yaw"] {
        assert!(m["euler_error_deg"][axis]["std"].as_f64().unwrap().is_finite());
    }
    assert!(m["ns_per_sample"].as_f64().unwrap() > 0.0);
}

#[test]
fn reading_broad_as_ned_instead_of_enu_breaks_the_inclination() {
    let path = data(BROAD_EXCERPT);
    let p = path.to_str().unwrap();
    let enu = hoverlab(&["estimate", "--input", p, "--filter", "mekf", "--json"]).json();
    let ned = hoverlab(&["estimate", "--input", p, "--filter", "mekf", "--frame", "ned", "--json"]).json();
    let inc = |j: &serde_json::Value| filter(j, "mekf")["rmse_deg"]["inclination"].as_f64().unwrap();
    assert!(
        inc(&ned) > 10.0 * inc(&enu).max(1.0),
        "ned {} enu {}",
        inc(&ned),
        inc(&enu)
    );
}

#[test]
fn nan_references_in_the_movement_phase_are_excluded_and_counted() {
    let mut lines = broad_lines();
    let header: Vec<&str> = lines[0].split(',').collect();
    let (qw, mv) = (
        header.iter().position(|h| *h == "quat_w").unwrap(),
        header.iter().position(|h| *h == "movement").unwrap(),
    );
    let mut blanked = 0;
    for line in lines.iter_mut().skip(1) {
        let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
        if f[mv] == "1" && blanked < 250 {
            for k in 0..4 {
                f[qw + k] = "nan".into();
            }
            blanked += 1;
            *line = f.join(",");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("07_undisturbed_nan_std.csv");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let r = estimate_mekf(path.to_str().unwrap(), &["--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let m = filter(&j, "mekf");
    assert_eq!(m["skipped_samples"], 250);
    assert_eq!(m["scored_samples"], 3856 - 250);
    assert!(m["rmse_deg"]["total"].as_f64().unwrap().is_finite());
    assert_eq!(j["reference_nan_samples"], 250);
}

#[test]
fn a_malformed_csv_names_line_and_column_and_writes_nothing() {
    let mut lines = broad_lines();
    let mut f: Vec<&str> = lines[499].split(',').collect();
    f[4] = "0.1x";
    lines[499] = f.join(",");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, lines.join("\n")).unwrap();
    assert_estimate_rejects(&path, &["line 500, column 5 (acc_x)"]);

    // A short row.
    let mut lines = broad_lines();
    lines[1000] = lines[1000].rsplit_once(',').unwrap().0.to_string();
    std::fs::write(&path, lines.join("\n")).unwrap();
    assert_estimate_rejects(&path, &["line 1001, column 15 (movement)"]);
}

#[test]
fn out_dir_gets_one_csv_per_filter_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("est");
    let r = estimate_mekf(data(BROAD_EXCERPT).to_str().unwrap(), &["--out", out.to_str().unwrap()]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(r.stdout.contains("mekf") && r.stdout.contains("total"), "{}", r.stdout);
    let csv = std::fs::read_to_string(out.join("mekf.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 6287);
    assert!(lines[0].starts_with("t_s,quat_w,quat_x,quat_y,quat_z,roll_deg"));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["samples"], 6286);
    // Every estimate is a unit quaternion.
    for l in &lines[1..] {
        let v: Vec<f64> = l.split(',').take(5).map(|x| x.parse().unwrap()).collect();
        let n = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3] + v[4] * v[4]).sqrt();
        assert!((n - 1.0).abs() < 1e-6, "{l}");
    }
    // The per-sample flags and NEES, and their summary in the report.
    assert!(
        lines[0].ends_with(",acc_rejected,mag_rejected,at_rest,nees,mag_hard_iron,gyr_clipped"),
        "{}",
        lines[0]
    );
    let col = |name: &str| lines[0].split(',').position(|c| c == name).unwrap();
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    let frac = |name: &str| rows.iter().filter(|r| r[col(name)] == "1").count() as f64 / rows.len() as f64;
    let m = filter(&report, "mekf");
    let d = &m["diagnostics"];
    assert!((d["acc_rejected_fraction"].as_f64().unwrap() - frac("acc_rejected")).abs() < 1e-12);
    assert!((d["mag_rejected_fraction"].as_f64().unwrap() - frac("mag_rejected")).abs() < 1e-12);
    assert!((d["at_rest_fraction"].as_f64().unwrap() - frac("at_rest")).abs() < 1e-12);
    assert!(d["final_gyro_bias_dps"].as_array().unwrap().len() == 3);
    // The mean of the NEES column over the scored (movement) rows is the report's mean NEES
    // (to the column's six decimals).
    let movement: Vec<bool> = std::fs::read_to_string(data(BROAD_EXCERPT))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(14).unwrap().trim() == "1")
        .collect();
    let nees: Vec<f64> = rows
        .iter()
        .zip(&movement)
        .filter(|(_, m)| **m)
        .map(|(r, _)| r[col("nees")].parse::<f64>().unwrap())
        .collect();
    let c = &m["consistency"];
    assert_eq!(c["samples"].as_u64().unwrap() as usize, nees.len());
    let mean = nees.iter().sum::<f64>() / nees.len() as f64;
    assert!(
        (c["mean_nees"].as_f64().unwrap() - mean).abs() < 1e-5 * mean.max(1.0),
        "{c} vs {mean}"
    );
    assert_eq!(c["parametrization"], "body-rotation");
}

#[test]
fn linear_kf_needs_pwm_columns() {
    let p = data(BROAD_EXCERPT);
    let r = hoverlab(&["estimate", "--input", p.to_str().unwrap(), "--filter", "linear-kf"]);
    assert_eq!(r.code, Some(1));
    assert!(
        r.stderr.contains("linear-kf") && r.stderr.contains("pwm"),
        "{}",
        r.stderr
    );
    let r = hoverlab(&["estimate", "--input", p.to_str().unwrap(), "--filter", "all", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    assert!(
        j["filters"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f["name"] != "linear-kf")
    );
    assert!(
        j["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().starts_with("linear-kf skipped"))
    );
    let r = hoverlab(&["estimate", "--input", p.to_str().unwrap(), "--filter", "no-such-filter"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("unknown filter"), "{}", r.stderr);
}

#[test]
fn a_filter_config_changes_the_result_and_typos_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = data(BROAD_EXCERPT);
    let run = |cfg: &str| {
        let f = dir.path().join("f.toml");
        std::fs::write(&f, cfg).unwrap();
        estimate_mekf(p.to_str().unwrap(), &["--filter-config", f.to_str().unwrap(), "--json"])
    };
    let base = hoverlab(&["estimate", "--input", p.to_str().unwrap(), "--filter", "mekf", "--json"]).json();
    let same = run("").json();
    let total = |j: &serde_json::Value| filter(j, "mekf")["rmse_deg"]["total"].as_f64().unwrap();
    assert_eq!(total(&base), total(&same));
    let changed = run("[mekf]\nacc_noise_density = 5.0\n").json();
    assert_ne!(total(&base), total(&changed));
    let r = run("[mekf]\nno_such_field = 1.0\n");
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("no_such_field"), "{}", r.stderr);
    let r = run("[no-such-filter]\n");
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("no-such-filter"), "{}", r.stderr);
}

#[test]
fn csv_without_reference_still_runs_but_has_no_rmse() {
    let lines = broad_lines();
    let keep = 7; // t_s, gyr, acc
    let text: Vec<String> = lines
        .iter()
        .take(500)
        .map(|l| l.split(',').take(keep).collect::<Vec<_>>().join(","))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("imu_only.csv");
    std::fs::write(&path, text.join("\n")).unwrap();
    let r = estimate_mekf(path.to_str().unwrap(), &["--frame", "enu", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    assert!(filter(&j, "mekf")["rmse_deg"].is_null());
    assert_eq!(j["samples"], 499);
}

#[test]
fn dash_reads_the_recording_from_standard_input() {
    use std::io::Write;
    let file = estimate_mekf(data(BROAD_EXCERPT).to_str().unwrap(), &["--json"]).json();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hoverlab"))
        .args([
            "estimate", "--input", "-", "--frame", "enu", "--filter", "mekf", "--json",
        ])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&std::fs::read(data(BROAD_EXCERPT)).unwrap())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["input"], "-");
    assert_eq!(filter(&j, "mekf")["rmse_deg"], filter(&file, "mekf")["rmse_deg"]);
    assert_eq!(j["samples"], file["samples"]);
}
