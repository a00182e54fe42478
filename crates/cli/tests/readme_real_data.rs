//! The README's figures measured on the full BROAD trials of the developer data set
//! (`../shared/data/broad`, or `$HOVERLAB_DATA/broad`), which the repository does not hold: the
//! `mekf` / VQF table (every cell), its mean row, the Madgwick and Mahony means, and the tune
//! example. Run by `.ci/real-data` (`--include-ignored`) when the data set is there; the README
//! says which figures are checked here. VQF's figures come from the data set's
//! `vqf_reference.json` (VQF 2.1.2, the PyPI package), not from this code.

#[path = "data/helpers.rs"]
mod helpers;

use helpers::{hoverlab, shared_data};
use serde_json::Value;
use std::collections::BTreeMap;

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap()
}

/// `a / b / c` → [a, b, c].
fn triple(cell: &str) -> Vec<f64> {
    cell.replace("**", "")
        .split('(')
        .next()
        .unwrap()
        .split('/')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number in {cell:?}"))
        })
        .collect()
}

/// One row of the table: `mekf`'s and VQF's total / inclination / heading.
type Row = (Vec<f64>, Vec<f64>);

/// The README's BROAD table: trial number → row, and the mean row.
fn table(md: &str) -> (BTreeMap<String, Row>, Row) {
    let mut rows = BTreeMap::new();
    let mut mean = None;
    for line in md.lines().filter(|l| l.starts_with("| ")) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() != 3 {
            continue;
        }
        let name = cells[0];
        if name.starts_with("**mean of 14**") {
            mean = Some((triple(cells[1]), triple(cells[2])));
        } else if name.len() > 3 && name.as_bytes()[..2].iter().all(u8::is_ascii_digit) && cells[1].contains(" / ") {
            rows.insert(name[..2].to_string(), (triple(cells[1]), triple(cells[2])));
        }
    }
    (rows, mean.expect("the README's BROAD table has its mean row"))
}

fn close(readme: f64, measured: f64, what: &str) {
    // the README prints two decimals: one unit of the last digit
    assert!(
        (readme - measured).abs() <= 0.010_001,
        "{what}: README {readme}, measured {measured:.4}"
    );
}

fn after(md: &str, key: &str) -> f64 {
    let rest = &md[md.find(key).unwrap_or_else(|| panic!("README has no {key:?}")) + key.len()..];
    let num: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    num.parse().unwrap_or_else(|_| panic!("no number after {key:?}"))
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn the_readme_broad_figures_are_what_evaluate_and_vqf_give_on_the_14_trials() {
    let md = readme();
    let (rows, mean) = table(&md);
    assert_eq!(rows.len(), 14, "{rows:?}");
    let broad = shared_data().join("broad");
    let r = hoverlab(&[
        "evaluate",
        broad.to_str().unwrap(),
        "--filter",
        "mekf",
        "madgwick",
        "mahony",
        "--json",
    ]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let vqf: Value = serde_json::from_str(&std::fs::read_to_string(broad.join("vqf_reference.json")).unwrap()).unwrap();
    let mut worst: f64 = 0.0;
    for rec in j["recordings"].as_array().unwrap() {
        let file = rec["input"].as_str().unwrap().rsplit('/').next().unwrap();
        let trial = file.trim_end_matches("_std.csv").trim_end_matches(".hdf5");
        let (want_mekf, want_vqf) = rows
            .get(&trial[..2])
            .unwrap_or_else(|| panic!("{trial} not in the README"));
        let f = rec["filters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["name"] == "mekf")
            .unwrap();
        let got = ["total", "inclination", "heading"].map(|k| f["rmse_deg"][k].as_f64().unwrap());
        worst = worst.max(got[0]);
        let peer = &vqf["trials"][trial]["vqf_online"];
        for (k, key) in ["total", "inclination", "heading"].iter().enumerate() {
            close(want_mekf[k], got[k], &format!("{trial} mekf {key}"));
            close(want_vqf[k], peer[key].as_f64().unwrap(), &format!("{trial} vqf {key}"));
        }
    }
    let m = &j["mean"]["mekf"];
    for (k, key) in ["total", "inclination", "heading"].iter().enumerate() {
        close(mean.0[k], m[key].as_f64().unwrap(), &format!("mean mekf {key}"));
    }
    close(
        {
            // the worst trial, in parentheses after the bold mean of the mean row
            let key = "| **mean of 14** (worst) | **";
            let row = &md[md.find(key).expect("the README's mean row") + key.len()..];
            after(row, "** (")
        },
        worst,
        "worst mekf trial",
    );
    close(
        after(&md, "). Madgwick "),
        j["mean"]["madgwick"]["total"].as_f64().unwrap(),
        "Madgwick mean",
    );
    close(
        after(&md, ", Mahony "),
        j["mean"]["mahony"]["total"].as_f64().unwrap(),
        "Mahony mean",
    );
    close(
        after(&md, "BROAD's 14 trials mean total RMSE **"),
        m["total"].as_f64().unwrap(),
        "prose mean",
    );
}

/// The README's clock-offset prose: the measured shift of every trial within the stated range,
/// and `mekf`'s means (and worst trial) against the reference read 2.5 ms earlier.
#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn the_readme_clock_offset_figures_are_what_evaluate_measures_on_the_14_trials() {
    let md = readme();
    let key = "measures BROAD's optical reference ";
    let (lo, hi) = {
        let rest = &md[md.find(key).expect("the README's clock-offset prose") + key.len()..];
        let (lo, rest) = rest.split_once('–').unwrap();
        (lo.parse::<f64>().unwrap(), after(rest, ""))
    };
    let run = evaluate_broad_mekf;
    let j = run(&[]);
    let recs = j["recordings"].as_array().unwrap();
    assert_eq!(recs.len(), 14);
    for rec in recs {
        let shift = rec["reference_timing"]["shift_ms"].as_f64().expect("a measured shift");
        // the README prints one decimal
        assert!(
            -shift >= lo - 0.05 && -shift <= hi + 0.05,
            "{}: shift {shift:.2} ms, README −{lo} to −{hi}",
            rec["input"]
        );
    }
    let j = run(&["--reference-shift-ms", "-2.5"]);
    let key = "`--reference-shift-ms -2.5`, no longer BROAD's own metric), `mekf` is ";
    let prose = triple(
        md[md.find(key).expect("the aligned figures") + key.len()..]
            .split('°')
            .next()
            .unwrap(),
    );
    let m = &j["mean"]["mekf"];
    for (k, key) in ["total", "inclination", "heading"].iter().enumerate() {
        close(prose[k], m[key].as_f64().unwrap(), &format!("aligned mean mekf {key}"));
    }
    let worst = j["recordings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["filters"][0]["rmse_deg"]["total"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let aligned = &md[md.find(key).expect("the aligned figures")..];
    close(after(aligned, "(worst "), worst, "aligned worst mekf trial");
}

/// The README's start-up calibration prose: on none of the 14 trials does the calibration take a
/// turn off the gyro bias (the IMU rests on the table for its first 2 s, the optical reference
/// still).
#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn the_readme_start_up_calibration_sees_no_turn_on_the_14_trials() {
    let md = readme().split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        md.contains("now all 14 take the mean gyro"),
        "the README's calibration prose"
    );
    let broad = shared_data().join("broad");
    let r = hoverlab(&["evaluate", broad.to_str().unwrap(), "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let recs = j["recordings"].as_array().unwrap();
    assert_eq!(recs.len(), 14);
    for rec in recs {
        let notes: Vec<&str> = rec["notes"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|n| n.as_str())
            .collect();
        let cal = notes
            .iter()
            .find(|n| n.contains("start-up calibration over"))
            .unwrap_or_else(|| panic!("{}: no calibration note in {notes:?}", rec["input"]));
        assert!(!cal.contains("less a turn"), "{}: {cal}", rec["input"]);
    }
}

#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn the_readme_tune_example_on_the_14_trials() {
    let md = readme();
    let broad = shared_data().join("broad");
    let r = hoverlab(&["tune", broad.to_str().unwrap(), "--filter", "madgwick", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let key = "takes Madgwick\nfrom ";
    close(
        after(&md, key),
        j["initial_mean_total_rmse_deg"].as_f64().unwrap(),
        "tune start",
    );
    close(
        after(&md, "° to "),
        j["best_mean_total_rmse_deg"].as_f64().unwrap(),
        "tune best",
    );
    let beta = j["params"]["beta"].as_f64().unwrap();
    assert!((after(&md, "(β ") - beta).abs() <= 0.001_001, "β {beta}");
    assert_eq!(after(&md, "(β 0.107, ") as u64, j["evaluations"].as_u64().unwrap());
}

/// `hoverlab evaluate` of `mekf` on BROAD's 14 trials with `extra` options, its JSON.
fn evaluate_broad_mekf(extra: &[&str]) -> Value {
    let broad = shared_data().join("broad");
    let mut args = vec!["evaluate", broad.to_str().unwrap(), "--filter", "mekf", "--json"];
    args.extend_from_slice(extra);
    let r = hoverlab(&args);
    assert!(r.ok(), "{}", r.stderr);
    r.json()
}

/// The first `k` numbers of the README after `key` (decimals; anything else between them skipped).
fn numbers_after(md: &str, key: &str, k: usize) -> Vec<f64> {
    let rest = &md[md.find(key).unwrap_or_else(|| panic!("README has no {key:?}")) + key.len()..];
    let mut out = Vec::new();
    let mut cur = String::new();
    for ch in rest.chars() {
        if ch.is_ascii_digit() || (ch == '.' && !cur.is_empty()) {
            cur.push(ch);
        } else if !cur.is_empty() {
            out.push(cur.trim_end_matches('.').parse().unwrap());
            cur.clear();
            if out.len() == k {
                break;
            }
        }
    }
    out
}

/// The README's consistency figures on BROAD's 14 trials: `mekf`'s mean NEES over the trials, its
/// smallest and largest trial and the mean fraction within 1σ, against the reference as recorded,
/// allowing it 0.5° of error (`--reference-std-deg 0.5`), and with the 2.5 ms clock taken out too;
/// and the trial whose NEES exceeds 6.75 at 0.5°, which the README names.
#[test]
#[ignore = "needs ../shared/data (run by .ci/real-data)"]
fn the_readme_broad_consistency_figures_are_what_evaluate_gives() {
    let md = readme().split_whitespace().collect::<Vec<_>>().join(" ");
    let run = |extra: &[&str]| {
        let recs = evaluate_broad_mekf(extra)["recordings"].as_array().unwrap().clone();
        assert_eq!(recs.len(), 14);
        recs
    };
    let cases: [(&str, &[&str]); 3] = [
        ("scored against it as recorded, `mekf`'s mean attitude NEES is ", &[]),
        (
            "(`--reference-std-deg 0.5`, issue 11's figure for BROAD's optical reference), the mean NEES is ",
            &["--reference-std-deg", "0.5"],
        ),
        (
            "with the 2.5 ms clock taken out as well, ",
            &["--reference-std-deg", "0.5", "--reference-shift-ms", "-2.5"],
        ),
    ];
    for (key, extra) in cases {
        let recs = run(extra);
        let c: Vec<&Value> = recs.iter().map(|r| &r["filters"][0]["consistency"]).collect();
        let nees: Vec<f64> = c.iter().map(|c| c["mean_nees"].as_f64().unwrap()).collect();
        let mean = nees.iter().sum::<f64>() / 14.0;
        let lo = nees.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = nees.iter().copied().fold(0.0, f64::max);
        let within = c.iter().map(|c| c["within_1sigma"].as_f64().unwrap()).sum::<f64>() / 14.0 * 100.0;
        let shown = numbers_after(&md, key, 4);
        // one decimal: within a unit of it; the percentage to the unit
        for (k, (what, got)) in [("mean", mean), ("smallest", lo), ("largest", hi)]
            .into_iter()
            .enumerate()
        {
            assert!(
                (shown[k] - got).abs() <= 0.1001,
                "{key}: {what} NEES README {}, measured {got:.3}",
                shown[k]
            );
        }
        assert!(
            (shown[3] - within).abs() <= 1.0001,
            "{key}: within 1σ README {} %, measured {within:.2} %",
            shown[3]
        );
        if extra.len() == 2 {
            let over: Vec<String> = recs
                .iter()
                .zip(&nees)
                .filter(|(_, n)| **n > 6.75)
                .map(|(r, _)| {
                    let name = r["input"].as_str().unwrap();
                    name.rsplit('/').next().unwrap()[..2].to_string()
                })
                .collect();
            // the one trial whose σ is still too small at 0.5° (the inclination's error in fast
            // rotation; the heading's field error has its floor, crate docs "Consistency")
            assert_eq!(over.join(", "), "08", "trials over NEES 6.75 at 0.5°");
            let over_nees = nees.iter().copied().filter(|n| *n > 6.75).fold(0.0, f64::max);
            let text = format!("(08: NEES {over_nees:.1})");
            assert!(md.contains(&text), "the README should say {text}");
        }
    }
}
