//! Reliability (issue 16): the reproducers of hostile inputs, each a clean error naming the field
//! or a documented rule, never a panic, never a file outside `--out`.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;
use std::process::{Command, Stdio};

/// The default vehicle file with one line replaced.
fn vehicle_with(dir: &std::path::Path, line_start: &str, line: &str) -> std::path::PathBuf {
    let v = hoverlab(&["vehicle"]);
    assert!(v.ok());
    let text: String = v
        .stdout
        .lines()
        .map(|l| {
            if l.starts_with(line_start) {
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(text.contains(line), "no line starts with {line_start}");
    let p = dir.join("v.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A scenario file: `head` (top-level keys), then a hover at 1 m under the 12-state LQR.
fn scenario(dir: &std::path::Path, file: &str, head: &str) -> std::path::PathBuf {
    let p = dir.join(file);
    std::fs::write(
        &p,
        format!("{head}\n[controller]\nkind = \"lqr12\"\n[[reference]]\nt_s = 0.0\nz_m = -1.0\n"),
    )
    .unwrap();
    p
}

#[test]
fn a_motor_faster_than_the_physics_step_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let v = vehicle_with(dir.path(), "tau_s = ", "tau_s = 1e-4");
    let out = dir.path().join("out");
    let r = hoverlab(&[
        "paper",
        "--vehicle",
        v.to_str().unwrap(),
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    no_panic(&r);
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(
        r.stderr.contains("motors.tau_s") && r.stderr.contains("rates.physics_hz"),
        "{}",
        r.stderr
    );
    // 1 kHz physics resolves a 1 ms motor: the rule's boundary is accepted (τ = 1 / physics_hz).
    let v = vehicle_with(dir.path(), "tau_s = ", "tau_s = 1e-3");
    let head = format!("name = \"s\"\nduration_s = 0.5\nvehicle = {:?}", v.to_str().unwrap());
    let sc = scenario(dir.path(), "s.toml", &head);
    let r = hoverlab(&["simulate", sc.to_str().unwrap()]);
    no_panic(&r);
    assert!(r.ok(), "{}", r.stderr);
}

/// Run `hoverlab ARGS` with stdout into `stdout`; the exit code and stderr.
fn with_stdout(args: &[&str], stdout: Stdio, close_pipe: bool) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hoverlab"))
        .args(args)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if close_pipe {
        drop(child.stdout.take());
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_full_stdout_is_exit_1_and_a_closed_pipe_exit_0_without_panic_text() {
    let full = || Stdio::from(std::fs::File::create("/dev/full").unwrap());
    for args in [&["vehicle"][..], &["design", "--json"][..]] {
        let (code, err) = with_stdout(args, full(), false);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(
            err.contains("cannot write to stdout") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), "s.toml", "name = \"s\"\nduration_s = 1.0");
    for args in [&["vehicle"][..], &["simulate", sc.to_str().unwrap(), "--json"][..]] {
        let (code, err) = with_stdout(args, Stdio::piped(), true);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let (code, err) = with_stdout(args, full(), false);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &std::path::Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            out.extend(files_under(&p).into_iter().map(|f| format!("{name}/{f}")));
        } else {
            out.push(name);
        }
    }
    out.sort();
    out
}

#[test]
fn scenario_names_never_write_outside_out() {
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("a/b");
    std::fs::create_dir_all(&work).unwrap();
    let abs = root.path().join("abs");
    for (name, stem) in [
        ("../../evil".to_string(), "___.._evil"),
        (abs.join("x").to_str().unwrap().to_string(), ""),
        ("sub/dir\\name".to_string(), "sub_dir_name"),
    ] {
        let out = work.join("out");
        let _ = std::fs::remove_dir_all(&out);
        let sc = scenario(&work, "s.toml", &format!("name = {name:?}\nduration_s = 0.2"));
        let r = hoverlab(&["simulate", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        no_panic(&r);
        assert!(r.ok(), "{name}: {}", r.stderr);
        // Only s.toml and out/ in the work folder, nothing above it, two files in out/.
        let all = files_under(root.path());
        assert_eq!(all.len(), 3, "{name}: {all:?}");
        assert!(
            all.iter().all(|f| f.starts_with("a/b/out/") || f == "a/b/s.toml"),
            "{name}: {all:?}"
        );
        let csv = files_under(&out)
            .into_iter()
            .find(|f| f.ends_with("_trial0.csv"))
            .unwrap();
        assert!(!csv.contains('/') && !csv.starts_with('.'), "{name}: {csv}");
        if !stem.is_empty() {
            assert_eq!(csv, format!("{stem}_trial0.csv"));
        }
    }
}

#[test]
fn a_run_with_no_sample_reports_no_data_never_zero() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(
        dir.path(),
        "s.toml",
        "name = \"s\"\nduration_s = 1e-320\n[estimators]\nalongside = [\"all\"]",
    );
    let r = hoverlab(&["simulate", sc.to_str().unwrap(), "--json"]);
    no_panic(&r);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let filters = j["trials"][0]["filters"].as_array().unwrap();
    assert!(filters.len() >= 8, "{j}");
    for f in filters {
        assert!(f["euler_error_deg"].is_null(), "{f}");
        assert!(f["note"].as_str().unwrap().starts_with("no data"), "{f}");
    }
    let r = hoverlab(&["simulate", sc.to_str().unwrap()]);
    assert!(
        r.ok() && r.stdout.contains("no data") && !r.stdout.contains("0.000"),
        "{}",
        r.stdout
    );
}

#[test]
fn filter_config_values_no_estimator_can_run_with_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let input = data(BROAD_EXCERPT);
    for (toml, filter, field) in [
        ("[madgwick]\nbeta = nan\n", "madgwick", "madgwick.beta"),
        ("[madgwick]\nbeta = 1e308\n", "madgwick", "madgwick.beta"),
        ("[madgwick]\nbeta = -1.0\n", "madgwick", "madgwick.beta"),
        ("[mahony]\nkp = inf\n", "mahony", "mahony.kp"),
        ("[mekf]\ngyr_noise_density = -1.0\n", "mekf", "mekf.gyr_noise_density"),
    ] {
        let cfg = dir.path().join("f.toml");
        std::fs::write(&cfg, toml).unwrap();
        let r = hoverlab(&[
            "estimate",
            "--input",
            input.to_str().unwrap(),
            "--filter",
            filter,
            "--filter-config",
            cfg.to_str().unwrap(),
        ]);
        no_panic(&r);
        assert_eq!(r.code, Some(1), "{toml}: {}", r.stdout);
        assert!(
            r.stderr.contains(field) && r.stderr.contains("f.toml"),
            "{toml}: {}",
            r.stderr
        );
    }
}

#[test]
fn unbounded_work_is_refused_with_the_limit_named() {
    let dir = tempfile::tempdir().unwrap();
    for (head, field, limit) in [
        (
            "name = \"s\"\nduration_s = 1.0\n[rates]\nphysics_hz = 1e9",
            "rates.physics_hz",
            "100000",
        ),
        ("name = \"s\"\nduration_s = 1e9", "duration_s", "3600"),
    ] {
        let sc = scenario(dir.path(), "s.toml", head);
        let r = hoverlab(&["simulate", sc.to_str().unwrap()]);
        no_panic(&r);
        assert_eq!(r.code, Some(1), "{head}");
        assert!(
            r.stderr.contains(field) && r.stderr.contains(limit),
            "{head}: {}",
            r.stderr
        );
    }
    // The seed limits (simulate 1e6 trials, paper 1000 seeds) are in reliability_outputs.rs.
}

/// The BROAD excerpt with column `col` of data row `row` (0-based) set to `value`, written to
/// `dir/NAME` under BROAD's naming (ENU).
fn broad_with(dir: &std::path::Path, name: &str, edit: &dyn Fn(usize, usize) -> Option<String>) -> String {
    broad_edit(dir, name, &|h| h.to_string(), edit)
}

#[test]
fn an_implausible_gyro_is_skipped_like_nan_and_counted() {
    // Named as BROAD names its trials (ENU), one folder each; the gyro of data row 3000, after
    // the 2 s start-up calibration.
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let name = "07_undisturbed_fast_rotation_B_excerpt_std.csv";
    let huge = broad_with(d1.path(), name, &|i, c| (i == 3000 && c == 1).then(|| "1e300".into()));
    let nan = broad_with(d2.path(), name, &|i, c| (i == 3000 && c == 1).then(|| "NaN".into()));
    let run = |p: &str| hoverlab(&["estimate", "--input", p, "--filter", "madgwick", "--json"]);
    let (h, n) = (run(&huge), run(&nan));
    no_panic(&h);
    assert!(h.ok() && n.ok(), "{}\n{}", h.stderr, n.stderr);
    assert!(h.stdout.contains("1 implausible gyro reading(s)"), "{}", h.stdout);
    // Skipped exactly as the NaN cell is: the same scores (all but the timing).
    let score = |r: &Run| {
        let mut f = r.json()["filters"][0].clone();
        f.as_object_mut().unwrap().remove("ns_per_sample");
        f
    };
    assert_eq!(score(&h), score(&n));
    let total = score(&h)["rmse_deg"]["total"].as_f64().unwrap();
    assert!(total.is_finite() && total < 20.0, "{total}\n{}", h.stdout);
}

#[test]
fn an_all_nan_accelerometer_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = broad_with(dir.path(), "07_undisturbed_fast_rotation_B_excerpt_std.csv", &|_, c| {
        (4..7).contains(&c).then(|| "NaN".into())
    });
    let r = hoverlab(&["estimate", "--input", &p, "--filter", "madgwick"]);
    no_panic(&r);
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(r.stderr.contains("no finite accelerometer reading"), "{}", r.stderr);
}
