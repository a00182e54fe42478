//! `hoverlab evaluate` on a directory of the committed excerpts.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;

#[test]
fn a_directory_is_expanded_and_the_mean_is_over_recordings() {
    let dir = tempfile::tempdir().unwrap();
    // BROAD's std CSV (named like a trial: read as ENU), the ULog, and files to ignore.
    std::fs::copy(
        data(BROAD_EXCERPT),
        dir.path().join("07_undisturbed_fast_rotation_B_excerpt_std.csv"),
    )
    .unwrap();
    std::fs::copy(data(ULOG_EXCERPT), dir.path().join("sample_excerpt.ulg")).unwrap();
    std::fs::write(dir.path().join("README.md"), "not data").unwrap();
    let r = hoverlab(&["evaluate", dir.path().to_str().unwrap(), "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let recs = j["recordings"].as_array().unwrap();
    assert_eq!(recs.len(), 2);
    assert!(recs[0]["input"].as_str().unwrap().ends_with("_std.csv"));
    assert!(
        recs[0]["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("ENU"))
    );
    assert_eq!(recs[1]["format"], "ulog");
    let mean = &j["mean"]["mekf"];
    assert_eq!(mean["recordings"], 2);
    for key in ["total", "inclination", "heading"] {
        let per: Vec<f64> = recs
            .iter()
            .map(|r| filter(r, "mekf")["rmse_deg"][key].as_f64().unwrap())
            .collect();
        let m = mean[key].as_f64().unwrap();
        assert!((m - (per[0] + per[1]) / 2.0).abs() < 1e-12, "{key}: {m} vs {per:?}");
    }
    // The same recording through `estimate` gives the same numbers (evaluate adds no alignment).
    let e = estimate_mekf(recs[0]["input"].as_str().unwrap(), &["--json"]).json();
    assert_eq!(filter(&e, "mekf")["rmse_deg"], filter(&recs[0], "mekf")["rmse_deg"]);
}

#[test]
fn the_table_lists_every_recording_and_the_mean() {
    let r = hoverlab(&[
        "evaluate",
        data(BROAD_EXCERPT).to_str().unwrap(),
        data(ULOG_EXCERPT).to_str().unwrap(),
        "--filter",
        "mekf",
    ]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(r.stdout.contains("07_undisturbed_fast_rotation_B_excerpt_std.csv"));
    assert!(r.stdout.contains("sample_excerpt.ulg"));
    // one mean per dataset, each saying what it averages (issue 18), then the mean over all
    assert!(r.stdout.contains("mean over 1 BROAD trials"), "{}", r.stdout);
    assert!(r.stdout.contains("mean over 1 PX4 logs"), "{}", r.stdout);
    assert!(r.stdout.contains("mean over all 2 recordings"), "{}", r.stdout);
}

#[test]
fn a_missing_input_or_an_empty_directory_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let r = hoverlab(&["evaluate", dir.path().to_str().unwrap()]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("no recognisable recordings"), "{}", r.stderr);
    let r = hoverlab(&["evaluate", dir.path().join("nope.csv").to_str().unwrap()]);
    assert_eq!(r.code, Some(1));
}

#[test]
fn a_trial_held_as_hdf5_and_std_csv_counts_once_and_the_skipped_files_are_listed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        data(BROAD_EXCERPT),
        d.join("07_undisturbed_fast_rotation_B_excerpt_std.csv"),
    )
    .unwrap();
    std::fs::copy(
        data(BROAD_HDF5_EXCERPT),
        d.join("07_undisturbed_fast_rotation_B_excerpt.hdf5"),
    )
    .unwrap();
    // An HDF5 without a CSV twin is read.
    std::fs::copy(data(BROAD_HDF5_EXCERPT), d.join("99_undisturbed_copy.hdf5")).unwrap();
    std::fs::write(d.join("README.md"), "not data").unwrap();
    let csv = d.join("07_undisturbed_fast_rotation_B_excerpt_std.csv");
    // The directory, and one of its files named again.
    let r = hoverlab(&[
        "evaluate",
        d.to_str().unwrap(),
        csv.to_str().unwrap(),
        "--filter",
        "mekf",
        "--json",
    ]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let inputs: Vec<&str> = j["recordings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["input"].as_str().unwrap())
        .collect();
    assert_eq!(inputs.len(), 2, "{inputs:?}");
    assert!(inputs[0].ends_with("_excerpt_std.csv") && inputs[1].ends_with("99_undisturbed_copy.hdf5"));
    assert_eq!(j["mean"]["mekf"]["recordings"], 2);
    let skipped = j["skipped_files"].as_array().unwrap();
    let reason = |name: &str| {
        skipped
            .iter()
            .find(|s| s["file"].as_str().unwrap().ends_with(name))
            .map(|s| s["reason"].as_str().unwrap().to_string())
            .unwrap_or_else(|| panic!("{name} not listed: {skipped:?}"))
    };
    assert!(reason("_excerpt.hdf5").contains("_excerpt_std.csv"));
    assert!(reason("README.md").contains("not a recording"));
    assert!(reason("_excerpt_std.csv").contains("more than once"));
    assert_eq!(skipped.len(), 3);
    // The text output lists them too.
    let t = hoverlab(&["evaluate", d.to_str().unwrap(), "--filter", "mekf"]);
    assert!(
        t.ok() && t.stdout.contains("files not read:") && t.stdout.contains("README.md"),
        "{}",
        t.stdout
    );
}

/// A motion-capture reference gets its clock offset measured (`reference_timing`), and
/// `--reference-shift-ms` by that offset leaves none (with a note that the scores are no longer
/// the dataset's); a shift beyond a second, or not a number, is refused naming the option.
#[test]
fn the_reference_clock_offset_is_measured_and_can_be_taken_out() {
    let path = data(BROAD_EXCERPT);
    let path = path.to_str().unwrap();
    let r = hoverlab(&["evaluate", path, "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let rec = &r.json()["recordings"][0];
    let shift = rec["reference_timing"]["shift_ms"].as_f64().expect("a shift");
    assert!(shift.abs() < 20.0, "{shift}");
    assert!(
        !rec["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("--reference-shift-ms"))
    );
    let arg = format!("{shift}");
    let r = hoverlab(&[
        "evaluate",
        path,
        "--filter",
        "mekf",
        "--json",
        "--reference-shift-ms",
        &arg,
    ]);
    assert!(r.ok(), "{}", r.stderr);
    let rec = &r.json()["recordings"][0];
    let left = rec["reference_timing"]["shift_ms"].as_f64().expect("a shift");
    assert!(left.abs() < 0.3, "after shifting by {shift} ms, {left} ms is left");
    assert!(
        rec["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("not the dataset's own scores"))
    );
    for bad in ["5000", "nan"] {
        let r = hoverlab(&["evaluate", path, "--filter", "mekf", "--reference-shift-ms", bad]);
        assert!(!r.ok());
        assert!(r.stderr.contains("--reference-shift-ms"), "{bad}: {}", r.stderr);
    }
}

/// `--reference-std-deg` reaches the consistency figures (the reference's error added to the
/// filter's covariance, so the NEES falls; the JSON says how much was allowed for, a note says
/// so) and leaves the RMSE as it was; a negative, too large or non-numeric value is refused naming
/// the option.
#[test]
fn the_reference_error_the_user_states_enters_the_nees_and_not_the_rmse() {
    let path = data(BROAD_EXCERPT);
    let path = path.to_str().unwrap();
    let run = |extra: &[&str]| {
        let r = hoverlab(&[&["evaluate", path, "--filter", "mekf", "--json"], extra].concat());
        assert!(r.ok(), "{}", r.stderr);
        r.json()["recordings"][0].clone()
    };
    let (exact, noisy) = (run(&[]), run(&["--reference-std-deg", "0.5"]));
    let (fe, fn_) = (&exact["filters"][0], &noisy["filters"][0]);
    assert_eq!(fe["rmse_deg"], fn_["rmse_deg"]);
    let nees = |f: &serde_json::Value| f["consistency"]["mean_nees"].as_f64().unwrap();
    assert!(nees(fn_) < nees(fe), "{} vs {}", nees(fn_), nees(fe));
    assert_eq!(fe["consistency"]["reference_std_deg"].as_f64(), Some(0.0));
    assert_eq!(fn_["consistency"]["reference_std_deg"].as_f64(), Some(0.5));
    let noted = |rec: &serde_json::Value| {
        rec["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("--reference-std-deg"))
    };
    assert!(noted(&noisy) && !noted(&exact));
    for bad in ["-0.1", "11", "nan"] {
        let r = hoverlab(&["evaluate", path, "--filter", "mekf", "--reference-std-deg", bad]);
        assert!(!r.ok(), "{bad}");
        assert!(r.stderr.contains("--reference-std-deg"), "{bad}: {}", r.stderr);
    }
}
