//! Reliability, second pass (issue 16): every remaining reproducer of the issue as a test — a
//! clean error or a documented rule, never a panic, never a silent wrong number; output folders
//! written whole or not at all; failing trials named without sinking the others.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;
use hoverlab_identify::synth;
use hoverlab_model::Vehicle;
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A 0.1 s hover at 1 m under the 12-state LQR (the scenario of the trial tests).
const SHORT_HOVER: &str =
    "name = \"s\"\nduration_s = 0.1\n[controller]\nkind = \"lqr12\"\n[[reference]]\nt_s = 0.0\nz_m = -1.0\n";

const BROAD_NAME: &str = "07_undisturbed_fast_rotation_B_excerpt_std.csv";

fn notes(r: &Run) -> String {
    r.json()["notes"].to_string()
}

#[test]
fn a_time_gap_an_implausible_rate_and_a_duplicate_column_are_warned() {
    let dir = tempfile::tempdir().unwrap();
    let keep = |h: &str| h.to_string();
    // A 1e6 s gap after data row 3000: every later time shifted.
    let text = std::fs::read_to_string(data(BROAD_EXCERPT)).unwrap();
    let times: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    std::fs::create_dir_all(dir.path().join("gap")).unwrap();
    let gap = broad_edit(dir.path(), &format!("gap/{BROAD_NAME}"), &keep, &|i, c| {
        (c == 0 && i > 3000).then(|| format!("{}", times[i] + 1e6))
    });
    let r = hoverlab(&["estimate", "--input", &gap, "--filter", "madgwick", "--json"]);
    no_panic(&r);
    assert!(r.ok(), "{}", r.stderr);
    assert!(notes(&r).contains("1 time gap(s)"), "{}", notes(&r));
    // dt = 10 s: times multiplied by 2000 (5 ms steps become 10 s).
    std::fs::create_dir_all(dir.path().join("slow")).unwrap();
    let slow = broad_edit(dir.path(), &format!("slow/{BROAD_NAME}"), &keep, &|i, c| {
        (c == 0).then(|| format!("{}", times[i] * 2000.0))
    });
    let r = hoverlab(&["estimate", "--input", &slow, "--filter", "madgwick", "--json"]);
    no_panic(&r);
    assert!(r.ok(), "{}", r.stderr);
    assert!(notes(&r).contains("implausible sample rate"), "{}", notes(&r));
    // gyr_x twice: the second header cell of gyr_y renamed.
    std::fs::create_dir_all(dir.path().join("dup")).unwrap();
    let dup = broad_edit(
        dir.path(),
        &format!("dup/{BROAD_NAME}"),
        &|h| h.replacen("gyr_y", "gyr_x", 1),
        &|_, _| None,
    );
    let r = hoverlab(&["estimate", "--input", &dup, "--filter", "madgwick", "--json"]);
    no_panic(&r);
    // gyr_y is now missing: refused naming it; the duplicate alone (an extra gyr_x) is a warning.
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("gyr_y"), "{}", r.stderr);
    let dup = broad_edit(
        dir.path(),
        &format!("dup/{BROAD_NAME}"),
        &|h| format!("{h},gyr_x"),
        &|_, _| None,
    );
    let text = std::fs::read_to_string(&dup).unwrap();
    let body: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 0 { l.to_string() } else { format!("{l},0") })
        .collect();
    std::fs::write(&dup, body.join("\n") + "\n").unwrap();
    let r = hoverlab(&["estimate", "--input", &dup, "--filter", "madgwick", "--json"]);
    no_panic(&r);
    assert!(r.ok(), "{}", r.stderr);
    assert!(notes(&r).contains("repeats column"), "{}", notes(&r));
}

#[test]
fn an_enu_file_not_named_as_broad_is_caught_by_gravitys_sign() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("my_recording.csv");
    std::fs::copy(data(BROAD_EXCERPT), &p).unwrap();
    // Guessed NED from the name: refused, the evidence and the flag named.
    let r = hoverlab(&["estimate", "--input", s(&p), "--filter", "mekf"]);
    no_panic(&r);
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(
        r.stderr.contains("gravity's sign contradicts the frame") && r.stderr.contains("--frame enu"),
        "{}",
        r.stderr
    );
    // Told ENU: the BROAD score (1.75° on the excerpt, README), no warning.
    let r = hoverlab(&[
        "estimate",
        "--input",
        s(&p),
        "--filter",
        "mekf",
        "--frame",
        "enu",
        "--json",
    ]);
    assert!(r.ok(), "{}", r.stderr);
    let total = r.json()["filters"][0]["rmse_deg"]["total"].as_f64().unwrap();
    assert!(total < 3.0, "{total}");
    assert!(!notes(&r).contains("gravity"), "{}", notes(&r));
    // Told NED explicitly: read as told, with the warning.
    let r = hoverlab(&[
        "estimate",
        "--input",
        s(&p),
        "--filter",
        "mekf",
        "--frame",
        "ned",
        "--json",
    ]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(
        notes(&r).contains("gravity's sign contradicts the frame"),
        "{}",
        notes(&r)
    );
}

#[test]
fn evaluate_leaves_out_a_recording_with_too_few_usable_samples() {
    let dir = tempfile::tempdir().unwrap();
    let (good, bad) = (dir.path().join("good"), dir.path().join("bad"));
    std::fs::create_dir_all(&good).unwrap();
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(data(BROAD_EXCERPT), good.join(BROAD_NAME)).unwrap();
    // 70 % of the rows without gyro: below the 50 % usable threshold.
    let n = std::fs::read_to_string(data(BROAD_EXCERPT)).unwrap().lines().count() - 1;
    broad_edit(&bad, BROAD_NAME, &|h| h.to_string(), &|i, c| {
        (i > 3 * n / 10 && c == 1).then(|| "NaN".into())
    });
    let r = hoverlab(&["evaluate", s(&good), s(&bad), "--filter", "madgwick", "--json"]);
    no_panic(&r);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    assert_eq!(j["recordings"].as_array().unwrap().len(), 1, "{j}");
    assert_eq!(j["mean"]["madgwick"]["recordings"], 1);
    let skipped = j["skipped_files"].to_string();
    assert!(
        skipped.contains("bad") && skipped.contains("threshold 50 %"),
        "{skipped}"
    );
}

#[test]
fn a_failing_trial_is_named_and_the_others_are_kept() {
    // With the default scenario seed, trial 149's start-up calibration fails (the calibration's
    // motion test rejects that noise stream; found by `simulate --seeds 100000`).
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, SHORT_HOVER).unwrap();
    let out = dir.path().join("out");
    let r = hoverlab(&["simulate", s(&sc), "--seeds", "152", "--json", "--out", s(&out)]);
    no_panic(&r);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("trial 149") && r.stderr.contains("calibration"),
        "{}",
        r.stderr
    );
    let j = r.json();
    let trials = j["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 152);
    assert_eq!(trials[149]["outcome"], "failed");
    assert_eq!(trials[150]["outcome"], "ok", "{}", trials[150]);
    assert_eq!(j["failed_trials"], 1);
    // The output is whole: metrics.json the same document, one CSV per trial that ran.
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(on_disk, j);
    let csvs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().unwrap() == "csv")
        .count();
    assert_eq!(csvs, 151);
}

#[test]
fn limits_bound_time_not_memory() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, SHORT_HOVER).unwrap();
    let r = hoverlab(&["simulate", s(&sc), "--seeds", "1000001"]);
    no_panic(&r);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("limit is 1000000"), "{}", r.stderr);
    let p = dir.path().join("p");
    let r = hoverlab(&["paper", "--seeds", "1001", "--out", s(&p)]);
    no_panic(&r);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("limit is 1000"), "{}", r.stderr);
    assert!(!p.exists());
}

#[test]
fn an_output_folder_never_mixes_runs_and_never_replaces_foreign_files() {
    let dir = tempfile::tempdir().unwrap();
    let input = data(BROAD_EXCERPT);
    let out = dir.path().join("out");
    let run = |filters: &[&str]| {
        let mut a = vec![
            "estimate",
            "--input",
            input.to_str().unwrap(),
            "--out",
            s(&out),
            "--filter",
        ];
        a.extend_from_slice(filters);
        hoverlab(&a)
    };
    assert!(run(&["mekf", "madgwick"]).ok());
    assert!(out.join("madgwick.csv").exists());
    let r = run(&["mekf"]);
    assert!(r.ok(), "{}", r.stderr);
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["mekf.csv", "report.json"]);
    // Nothing else beside it: no temporary folder or file left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // A folder holding a file hoverlab did not write is refused, the file untouched.
    std::fs::write(out.join("flight.ulg"), b"mine").unwrap();
    let r = run(&["mekf"]);
    no_panic(&r);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("flight.ulg"), "{}", r.stderr);
    assert_eq!(std::fs::read(out.join("flight.ulg")).unwrap(), b"mine");
    // A failure before the end (the output folder's parent is a file) leaves nothing.
    let blocked = dir.path().join("file");
    std::fs::write(&blocked, b"x").unwrap();
    let r = hoverlab(&[
        "estimate",
        "--input",
        input.to_str().unwrap(),
        "--out",
        s(&blocked.join("out")),
        "--filter",
        "mekf",
    ]);
    no_panic(&r);
    assert_eq!(r.code, Some(1));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn identify_prints_the_fit_when_the_plot_cannot_be_written() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("rf.csv");
    let distances: Vec<f64> = (0..=28).map(|k| 10.0 + 5.0 * k as f64).collect();
    std::fs::write(
        &input,
        synth::range_finder_sweep(&Vehicle::default(), &distances, 4, 9).to_csv(),
    )
    .unwrap();
    // The plot asked into a folder (`DIR/`), and into a path whose parent is a file.
    let blocked = dir.path().join("file");
    std::fs::write(&blocked, b"x").unwrap();
    for plot in [
        format!("{}/", dir.path().display()),
        s(&blocked.join("p.svg")).to_string(),
    ] {
        let r = hoverlab(&["identify", "range-finder", "--input", s(&input), "--plot", &plot]);
        no_panic(&r);
        assert!(r.ok(), "{plot}: {}", r.stderr);
        assert!(r.stdout.contains("TOML fragment"), "{}", r.stdout);
        assert!(r.stderr.contains("warning: the plot was not written"), "{}", r.stderr);
    }
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(left, ["file", "rf.csv"], "no temporary file left");
}

#[test]
fn identify_refuses_a_1e308_cell_naming_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let v = Vehicle::default();
    let distances: Vec<f64> = (0..=28).map(|k| 10.0 + 5.0 * k as f64).collect();
    let cases = [
        (
            "range-finder",
            synth::range_finder_sweep(&v, &distances, 4, 9).to_csv(),
            "adc",
        ),
        (
            "motor-step",
            synth::motor_step_response(&v, 2, 1250.0, 1350.0, 0.5, 2.0, 200.0, 4.0, 2).to_csv(),
            "omega_rad_s",
        ),
        ("noise", synth::imu_at_rest(&v, 100.0, 120.0, 3, 0).to_csv(), "gyr_x"),
    ];
    for (step, csv, column) in cases {
        let mut lines: Vec<String> = csv.lines().map(String::from).collect();
        let col = lines[0].split(',').position(|h| h.trim() == column).unwrap();
        let mut cells: Vec<String> = lines[5].split(',').map(String::from).collect();
        cells[col] = "1e308".into();
        lines[5] = cells.join(",");
        let input = dir.path().join(format!("{step}.csv"));
        std::fs::write(&input, lines.join("\n") + "\n").unwrap();
        let r = hoverlab(&["identify", step, "--input", s(&input), "--no-plot"]);
        no_panic(&r);
        assert_eq!(r.code, Some(1), "{step}: {}", r.stdout);
        assert!(
            r.stderr.contains("line 6") && r.stderr.contains(column) && r.stderr.contains("plausible"),
            "{step}: {}",
            r.stderr
        );
        assert!(!r.stdout.contains("TOML fragment"), "{step}: {}", r.stdout);
    }
}
