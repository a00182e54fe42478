//! One command-line grammar (issue 18): recordings as positional paths with `--input` kept as an
//! alias, `--vehicle` on every command that uses a vehicle (and refused with the reason where none
//! is used), messages that name the right form, options the input does not use said on stderr,
//! evaluate's means per dataset, and the completion script and man page.

#[path = "data/helpers.rs"]
mod helpers;

use helpers::{data, hoverlab};
use hoverlab_identify::synth;
use hoverlab_model::Vehicle;
use serde_json::Value;
use std::path::{Path, PathBuf};

const SYNTHETIC: &str = "../flight/tests/data/synthetic_imu_100hz.csv";

fn synthetic() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(SYNTHETIC)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn total(j: &Value, filter: &str) -> f64 {
    j["filters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == filter)
        .unwrap_or_else(|| panic!("no {filter} in {j}"))["rmse_deg"]["total"]
        .as_f64()
        .unwrap()
}

#[test]
fn estimate_takes_the_file_as_a_positional_argument_or_as_input() {
    let f = synthetic();
    let a = hoverlab(&["estimate", s(&f), "--skip-s", "5", "--filter", "mekf", "--json"]);
    let b = hoverlab(&[
        "estimate",
        "--input",
        s(&f),
        "--skip-s",
        "5",
        "--filter",
        "mekf",
        "--json",
    ]);
    assert!(a.ok() && b.ok(), "{}\n{}", a.stderr, b.stderr);
    // the same run: the scores agree, and mekf tracks the synthetic sequence (numpy truth) well
    assert_eq!(total(&a.json(), "mekf"), total(&b.json(), "mekf"));
    assert!(total(&a.json(), "mekf") < 1.0);
    let both = hoverlab(&["estimate", s(&f), "--input", s(&f)]);
    assert!(
        !both.ok() && both.stderr.contains("cannot be used with"),
        "{}",
        both.stderr
    );
}

#[test]
fn a_missing_input_or_a_file_after_filter_gets_the_right_form() {
    let none = hoverlab(&["estimate", "--filter", "mekf"]);
    assert!(!none.ok());
    assert!(
        none.stderr.contains("hoverlab estimate FILE") && none.stderr.contains("--input FILE"),
        "{}",
        none.stderr
    );
    let eaten = hoverlab(&["estimate", "--filter", "mekf", s(&synthetic())]);
    assert!(!eaten.ok());
    assert!(
        eaten.stderr.contains("follows --filter") && eaten.stderr.contains("estimate FILE --filter"),
        "{}",
        eaten.stderr
    );
    let tune = hoverlab(&["tune", "--filter", "madgwick"]);
    assert!(
        !tune.ok() && tune.stderr.contains("hoverlab tune FILES_OR_DIRS... --filter NAME"),
        "{}",
        tune.stderr
    );
    let typo = hoverlab(&["estimate", "--inptu", s(&synthetic())]);
    assert!(!typo.ok() && typo.stderr.contains("'--input'"), "{}", typo.stderr);
    // `--` ends the filter names
    let dashed = hoverlab(&["estimate", "--skip-s", "5", "--filter", "mekf", "--", s(&synthetic())]);
    assert!(dashed.ok(), "{}", dashed.stderr);
}

#[test]
fn tune_and_evaluate_take_positional_files_and_input() {
    let broad = data("broad");
    let pos = hoverlab(&["tune", s(&broad), "--filter", "madgwick", "--max-evals", "5", "--json"]);
    let alias = hoverlab(&[
        "tune",
        "--input",
        s(&broad),
        "--filter",
        "madgwick",
        "--max-evals",
        "5",
        "--json",
    ]);
    assert!(pos.ok() && alias.ok(), "{}\n{}", pos.stderr, alias.stderr);
    assert_eq!(
        pos.json()["best_mean_total_rmse_deg"],
        alias.json()["best_mean_total_rmse_deg"]
    );
    assert!(
        pos.json()["best_mean_total_rmse_deg"].as_f64().unwrap()
            <= pos.json()["initial_mean_total_rmse_deg"].as_f64().unwrap()
    );

    let px4 = data("px4/sample_excerpt.ulg");
    let ev = hoverlab(&["evaluate", s(&broad), s(&px4), "--filter", "mekf", "madgwick", "--json"]);
    let ev_alias = hoverlab(&[
        "evaluate",
        "--input",
        s(&broad),
        s(&px4),
        "--filter",
        "mekf",
        "madgwick",
        "--json",
    ]);
    assert!(ev.ok() && ev_alias.ok(), "{}\n{}", ev.stderr, ev_alias.stderr);
    assert_eq!(ev.json()["mean"], ev_alias.json()["mean"]);
}

#[test]
fn evaluate_means_each_dataset_apart_and_says_what_it_averages() {
    let broad = data("broad");
    let px4 = data("px4/sample_excerpt.ulg");
    let mcap = data("ros2/broad07_excerpt.mcap");
    let r = hoverlab(&["evaluate", s(&broad), s(&px4), s(&mcap), "--filter", "mekf", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let groups = j["by_dataset"].as_array().unwrap();
    let names: Vec<&str> = groups.iter().map(|g| g["dataset"].as_str().unwrap()).collect();
    assert_eq!(names, ["BROAD", "PX4", "other"]);
    // each group's mean is the mean of its recordings' own scores, recomputed here
    for g in groups {
        let members: Vec<&str> = g["recordings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_str().unwrap())
            .collect();
        let scores: Vec<f64> = j["recordings"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|rec| members.contains(&rec["input"].as_str().unwrap()))
            .map(|rec| total(rec, "mekf"))
            .collect();
        assert_eq!(scores.len(), members.len());
        let mean = scores.iter().sum::<f64>() / scores.len() as f64;
        assert!(
            (g["mean"]["mekf"]["total"].as_f64().unwrap() - mean).abs() < 1e-12,
            "{g}"
        );
        assert!(
            g["label"]
                .as_str()
                .unwrap()
                .contains(&format!("mean over {}", members.len()))
        );
    }
    let text = hoverlab(&["evaluate", s(&broad), s(&px4), "--filter", "mekf"]);
    assert!(text.stdout.contains("mean over 1 BROAD trials"), "{}", text.stdout);
    assert!(text.stdout.contains("mean over 1 PX4 logs"), "{}", text.stdout);
    assert!(!text.stdout.contains("BROAD RMSE"), "{}", text.stdout);
}

#[test]
fn vehicle_is_taken_where_a_vehicle_is_used_and_refused_with_the_reason_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    // a vehicle that differs from the prototype: 10 % heavier, so the hover speed rises by √1.1
    let mut v = Vehicle::default();
    v.rigid_body.mass_kg *= 1.1;
    let file = dir.path().join("heavy.toml");
    std::fs::write(&file, v.to_toml()).unwrap();
    let design = hoverlab(&["design", "--vehicle", s(&file), "--json"]);
    assert!(design.ok(), "{}", design.stderr);
    let omega = design.json()["operating_point"]["omega0_rad_s"].as_f64().unwrap();
    assert!(
        (omega - Vehicle::default().hover_omega_rad_s() * 1.1f64.sqrt()).abs() < 1e-6,
        "{omega}"
    );
    let printed = hoverlab(&["vehicle", "--vehicle", s(&file)]);
    assert!(
        printed.ok() && printed.stdout.contains("mass_kg = 1.0857"),
        "{}",
        printed.stdout
    );
    let bench = hoverlab(&["bench", "--vehicle", s(&file), "--json"]);
    assert!(
        bench.ok() && bench.json()["sim_realtime_factor"].as_f64().unwrap() > 0.0,
        "{}",
        bench.stderr
    );
    let scenario = dir.path().join("s.toml");
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/hover-turn.toml");
    let text = std::fs::read_to_string(example)
        .unwrap()
        .replace("duration_s = 30.0", "duration_s = 1.0");
    std::fs::write(&scenario, text).unwrap();
    let sim = hoverlab(&["simulate", s(&scenario), "--vehicle", s(&file)]);
    assert!(sim.ok(), "{}", sim.stderr);
    let bad = dir.path().join("missing.toml");
    let sim_bad = hoverlab(&["simulate", s(&scenario), "--vehicle", s(&bad)]);
    assert!(
        !sim_bad.ok() && sim_bad.stderr.contains("missing.toml"),
        "{}",
        sim_bad.stderr
    );
    let rf = dir.path().join("rf.csv");
    std::fs::write(
        &rf,
        synth::range_finder_sweep(&v, &[20.0, 30.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0], 5, 3).to_csv(),
    )
    .unwrap();
    let id = hoverlab(&["identify", "range-finder", s(&rf), "--vehicle", s(&file), "--no-plot"]);
    assert!(id.ok(), "{}", id.stderr);

    let f = synthetic();
    for cmd in ["estimate", "evaluate", "tune"] {
        let mut args = vec![cmd, s(&f), "--vehicle", s(&file)];
        if cmd == "tune" {
            args.extend(["--filter", "madgwick"]);
        }
        let r = hoverlab(&args);
        assert!(!r.ok(), "{cmd} --vehicle should be refused");
        assert!(
            r.stderr.contains("does not use a vehicle file") && r.stderr.contains("--filter-config"),
            "{}",
            r.stderr
        );
    }
}

#[test]
fn options_the_input_does_not_use_are_said() {
    let broad = data("broad/07_undisturbed_fast_rotation_B_excerpt_std.csv");
    let r = hoverlab(&["estimate", s(&broad), "--skip-s", "3", "--filter", "mekf"]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(
        r.stderr.contains("--skip-s 3 is not used") && r.stderr.contains("movement column"),
        "{}",
        r.stderr
    );
    let ulog = data("px4/sample_excerpt.ulg");
    let r = hoverlab(&["estimate", s(&ulog), "--frame", "enu", "--filter", "mekf"]);
    assert!(r.ok() && r.stderr.contains("--frame enu is not used"), "{}", r.stderr);
    let quiet = hoverlab(&["estimate", s(&synthetic()), "--skip-s", "3", "--filter", "mekf"]);
    assert!(quiet.ok() && !quiet.stderr.contains("warning"), "{}", quiet.stderr);

    let dir = tempfile::tempdir().unwrap();
    let on = dir.path().join("on.csv");
    std::fs::write(&on, synth::imu_at_rest(&Vehicle::default(), 100.0, 60.0, 3, 0).to_csv()).unwrap();
    let r = hoverlab(&["identify", "noise", s(&on), "--segment", "300", "--no-plot"]);
    assert!(r.ok() && r.stderr.contains("--segment 300 became 512"), "{}", r.stderr);
}

#[test]
fn errors_show_no_rust_debug_text() {
    let r = hoverlab(&["estimate", s(&synthetic()), "--format", "ulog"]);
    assert!(!r.ok());
    assert!(r.stderr.contains("not a readable ULog"), "{}", r.stderr);
    for debug in ["UlogParseError", "{ ", "Some(", "error_type"] {
        assert!(!r.stderr.contains(debug), "{}", r.stderr);
    }
}

#[test]
fn every_subcommand_help_ends_with_examples() {
    for cmd in [
        "paper",
        "vehicle",
        "design",
        "estimate",
        "evaluate",
        "tune",
        "identify",
        "simulate",
        "bench",
        "completions",
        "man",
    ] {
        let r = hoverlab(&[cmd, "--help"]);
        assert!(r.ok(), "{cmd}: {}", r.stderr);
        let tail = r.stdout.trim_end().rsplit("\n\n").next().unwrap();
        assert!(tail.starts_with("Example"), "{cmd} --help ends with:\n{tail}");
        assert!(
            tail.contains(&format!("hoverlab {cmd}")) || cmd == "identify" || cmd == "man",
            "{cmd}: {tail}"
        );
    }
}

#[test]
fn the_bash_completion_script_is_valid_bash_and_completes_every_command() {
    let r = hoverlab(&["completions", "bash"]);
    assert!(r.ok(), "{}", r.stderr);
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("hoverlab.bash");
    std::fs::write(&script, &r.stdout).unwrap();
    // bash itself parses it, registers it, and its completion of `hoverlab es` offers estimate
    let probe = format!(
        "source {}; COMP_WORDS=(hoverlab es); COMP_CWORD=1; COMP_LINE='hoverlab es'; COMP_POINT=11; \
         _hoverlab hoverlab es hoverlab; printf '%s\\n' \"${{COMPREPLY[@]}}\"; complete -p hoverlab",
        script.display()
    );
    let out = std::process::Command::new("bash")
        .arg("-c")
        .arg(&probe)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.lines().any(|l| l == "estimate"), "{text}");
    assert!(text.contains("-F _hoverlab hoverlab"), "{text}");
    for cmd in ["paper", "evaluate", "tune", "identify", "simulate", "bench", "man"] {
        assert!(r.stdout.contains(cmd), "{cmd} not completed");
    }
    for shell in ["zsh", "fish"] {
        assert!(hoverlab(&["completions", shell]).ok());
    }
}

#[test]
fn the_man_page_renders_and_lists_every_command() {
    let r = hoverlab(&["man"]);
    assert!(r.ok(), "{}", r.stderr);
    assert!(
        r.stdout.contains(".TH hoverlab 1"),
        "{}",
        &r.stdout[..200.min(r.stdout.len())]
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("man1");
    let w = hoverlab(&["man", "--out", s(&out)]);
    assert!(w.ok(), "{}", w.stderr);
    for cmd in [
        "estimate", "evaluate", "tune", "paper", "design", "identify", "simulate", "bench", "vehicle",
    ] {
        let page = out.join(format!("hoverlab-{cmd}.1"));
        let text = std::fs::read_to_string(&page).unwrap_or_else(|_| panic!("{} missing", page.display()));
        assert!(text.contains(&format!(".TH hoverlab-{cmd} 1")), "{cmd}");
        assert!(r.stdout.contains(cmd), "{cmd} not in hoverlab.1");
    }
    // groff (an independent roff implementation) renders the pages without warnings
    let page = out.join("hoverlab-estimate.1");
    let g = std::process::Command::new("groff")
        .args(["-K", "utf8", "-man", "-Tutf8", "-ww"])
        .arg(&page)
        .output()
        .expect("groff renders the man page (Debian package groff-base, which man-db needs)");
    let text = String::from_utf8_lossy(&g.stdout);
    assert!(
        g.status.success() && text.contains("input"),
        "{}",
        String::from_utf8_lossy(&g.stderr)
    );
    assert!(
        String::from_utf8_lossy(&g.stderr).trim().is_empty(),
        "{}",
        String::from_utf8_lossy(&g.stderr)
    );
}
