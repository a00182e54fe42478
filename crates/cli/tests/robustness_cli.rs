//! `hoverlab simulate` with the user's files and Monte Carlo figures, and `hoverlab robustness`
//! (issue 13 items 1, 3, 7): paths relative to the scenario, errors naming the file and the
//! field, the feedback tuning a file gives (the paper's eq. 26 written out flies the same bytes
//! as the built-in), the report's content and the same bytes at any thread count.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;
use std::path::Path;

/// Table VII's hover, short; `extra` appended (sections).
fn hover(dir: &Path, extra: &str) -> std::path::PathBuf {
    let p = dir.join("hover.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"h\"\nduration_s = 3.0\naccelerometer = \"quasi-static\"\n[noise]\nbandwidth_hz = 1.0\n\
             [[reference]]\nt_s = 0.0\nz_m = -1.0\n{extra}"
        ),
    )
    .unwrap();
    p
}

fn metrics(scenario: &Path, extra: &[&str]) -> String {
    let mut args = vec!["simulate", scenario.to_str().unwrap(), "--json", "--seeds", "2"];
    args.extend_from_slice(extra);
    let r = hoverlab(&args);
    assert!(r.ok(), "{}", r.stderr);
    r.stdout
}

#[test]
fn scenario_files_name_the_controller_and_the_feedback_tuning_relative_to_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("cfg");
    std::fs::create_dir_all(&sub).unwrap();
    let base = metrics(&hover(dir.path(), "[controller]\nkind = \"dlqr8\"\n"), &[]);
    // the paper's eq. (26) written out (q_k, bias q_k, r_k of the feedback EKF) is the built-in tuning
    std::fs::write(
        sub.join("eq26.toml"),
        "[ekf]\nq_k = [0.05, 0.05, 0.1]\nbias_filter_q_k = [0.05, 0.05, 0.1]\nr_k = [0.2, 0.2, 0.05, 0.05, 0.1, 0.01]\n",
    )
    .unwrap();
    let same = metrics(
        &hover(
            dir.path(),
            "[controller]\nkind = \"dlqr8\"\n[estimators]\nfeedback_config = \"cfg/eq26.toml\"\n",
        ),
        &[],
    );
    assert_eq!(base, same);
    // another tuning flies differently
    std::fs::write(sub.join("other.toml"), "[ekf]\nr_k = [2.0, 2.0, 0.5, 0.5, 1.0, 0.1]\n").unwrap();
    let other = metrics(
        &hover(
            dir.path(),
            "[controller]\nkind = \"dlqr8\"\n[estimators]\nfeedback_config = \"cfg/other.toml\"\n",
        ),
        &[],
    );
    assert_ne!(base, other);
    // the controller file: the paper's printed by `design` is the default design; another weight differs
    let paper = hoverlab(&["design", "--print-controller"]);
    assert!(paper.ok());
    std::fs::write(sub.join("paper.toml"), &paper.stdout).unwrap();
    let with_file = metrics(
        &hover(
            dir.path(),
            "[controller]\nkind = \"dlqr8\"\nfile = \"cfg/paper.toml\"\n",
        ),
        &[],
    );
    assert_eq!(base, with_file);
    std::fs::write(
        sub.join("lag.toml"),
        paper.stdout.replace("plant = \"rigid\"", "plant = \"lag\""),
    )
    .unwrap();
    let lag = metrics(
        &hover(dir.path(), "[controller]\nkind = \"dlqr8\"\nfile = \"cfg/lag.toml\"\n"),
        &[],
    );
    assert_ne!(base, lag);
    // --controller on the command line takes precedence over the file's
    let flag = metrics(
        &hover(dir.path(), "[controller]\nkind = \"dlqr8\"\nfile = \"cfg/lag.toml\"\n"),
        &["--controller", sub.join("paper.toml").to_str().unwrap()],
    );
    assert_eq!(base, flag);
}

#[test]
fn a_bad_named_file_is_refused_with_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, field, file) in [
        (
            "[controller]\nkind = \"dlqr8\"\nfile = \"nope.toml\"\n",
            "controller.file",
            "nope.toml",
        ),
        (
            "[controller]\nkind = \"dlqr8\"\n[estimators]\nfeedback_config = \"nope.toml\"\n",
            "estimators.feedback_config",
            "nope.toml",
        ),
    ] {
        let r = hoverlab(&["simulate", hover(dir.path(), extra).to_str().unwrap()]);
        assert!(!r.ok());
        assert!(r.stderr.contains(field) && r.stderr.contains(file), "{}", r.stderr);
    }
    std::fs::write(
        dir.path().join("bad.toml"),
        "[ekf]\nr_k = [0.2, 0.2, 0.05, 0.05, 0.1, -1.0]\n",
    )
    .unwrap();
    let r = hoverlab(&[
        "simulate",
        hover(
            dir.path(),
            "[controller]\nkind = \"dlqr8\"\n[estimators]\nfeedback_config = \"bad.toml\"\n",
        )
        .to_str()
        .unwrap(),
    ]);
    assert!(
        !r.ok() && r.stderr.contains("ekf.r_k[5]") && r.stderr.contains("bad.toml"),
        "{}",
        r.stderr
    );
    std::fs::write(dir.path().join("badc.toml"), "plant = \"rigid\"\nwhat = 1\n").unwrap();
    let r = hoverlab(&[
        "paper",
        "--controller",
        dir.path().join("badc.toml").to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert!(
        !r.ok() && r.stderr.contains("badc.toml") && r.stderr.contains("what"),
        "{}",
        r.stderr
    );
    assert!(!dir.path().join("o").exists());
    // wind on a drag-free vehicle
    let r = hoverlab(&[
        "simulate",
        hover(
            dir.path(),
            "[controller]\nkind = \"dlqr8\"\n[disturbance.wind]\nvelocity_ned_m_s = [1.0, 0.0, 0.0]\n",
        )
        .to_str()
        .unwrap(),
    ]);
    assert!(!r.ok() && r.stderr.contains("drag.linear_n_s_m"), "{}", r.stderr);
}

#[test]
fn simulate_reports_the_success_rate_and_the_error_distribution() {
    let dir = tempfile::tempdir().unwrap();
    let sc = hover(
        dir.path(),
        "[controller]\nkind = \"dlqr8\"\n[uncertainty]\nmass_rel = 0.1\nmotor_gain_rel = 0.1\nmotor_tau_rel = 0.2\n",
    );
    let r = hoverlab(&["simulate", sc.to_str().unwrap(), "--json", "--seeds", "5"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let s = &j["summary"];
    let trials = j["trials"].as_array().unwrap();
    let ok = trials.iter().filter(|t| t["outcome"] == "ok").count();
    assert_eq!(s["trials"], 5);
    assert_eq!(s["ok"].as_u64().unwrap() as usize, ok);
    assert!((s["success_rate"].as_f64().unwrap() - ok as f64 / 5.0).abs() < 1e-12);
    // mean / p95 / worst over the trials' own figures (nearest rank of 5: the 5th)
    let mut e: Vec<f64> = trials
        .iter()
        .map(|t| t["position_error_rms_m"].as_f64().unwrap())
        .collect();
    e.sort_by(f64::total_cmp);
    let p = &s["position_error_rms_m"];
    assert_eq!(p["worst"].as_f64().unwrap(), e[4]);
    assert_eq!(p["p95"].as_f64().unwrap(), e[4]);
    assert!((p["mean"].as_f64().unwrap() - e.iter().sum::<f64>() / 5.0).abs() < 1e-12);
    let pwm = s["peak_pwm_us"]["worst"].as_f64().unwrap();
    assert!((1000.0..=2000.0).contains(&pwm), "{pwm}");
    let text = hoverlab(&["simulate", sc.to_str().unwrap(), "--seeds", "5"]);
    assert!(
        text.stdout.contains(&format!("success: {ok} of 5 trials ok")),
        "{}",
        text.stdout
    );
}

#[test]
fn robustness_writes_the_report_with_every_design_and_the_same_bytes_at_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str, out: &Path| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_hoverlab"))
            .args(["robustness", "--seeds", "3", "--out", out.to_str().unwrap()])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run("1", &a);
    run("2", &b);
    for f in ["robustness.json", "robustness.md", "robustness_hover_position_cdf.svg"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(a.join("robustness.html").exists() && a.join("robustness_waypoints_position_cdf.svg").exists());
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(a.join("robustness.json")).unwrap()).unwrap();
    let cells = j["results"].as_array().unwrap();
    let names: Vec<String> = cells
        .iter()
        .map(|c| format!("{}/{}", c["flight"].as_str().unwrap(), c["design"].as_str().unwrap()))
        .collect();
    for n in [
        "hover/paper",
        "hover/lag-aware",
        "hover/lqi",
        "hover/lqi+position",
        "waypoints/paper",
        "waypoints/lag-aware",
        "waypoints/lqi+position",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing in {names:?}");
    }
    // only the LQI without a position loop has no waypoint counterpart (the 12-state loop)
    assert_eq!(j["not_flown"], serde_json::json!(["waypoints / lqi"]));
    // the position loop holds X and Y: its hover error is a fraction of the paper's drift
    // (nothing controls X and Y there), and every trial stays `ok`
    let cell = |n: &str| &cells[names.iter().position(|x| x == n).unwrap()]["summary"];
    let drift = cell("hover/paper")["position_error_rms_m"]["mean"].as_f64().unwrap();
    for n in ["hover/lqi+position", "waypoints/lqi+position"] {
        assert_eq!(cell(n)["ok"], 3, "{n}");
        let e = cell(n)["position_error_rms_m"]["worst"].as_f64().unwrap();
        assert!(e < 1.0 && e < drift / 5.0, "{n}: {e} m (hover drift {drift} m)");
    }
    for c in cells {
        assert_eq!(c["summary"]["trials"], 3);
        assert_eq!(c["trials"].as_array().unwrap().len(), 3);
    }
    // the conditions, stated
    assert_eq!(j["conditions"]["uncertainty"]["mass_rel"], 0.1);
    assert_eq!(j["conditions"]["uncertainty"]["motor_gain_rel"], 0.1);
    assert_eq!(j["conditions"]["uncertainty"]["motor_tau_rel"], 0.2);
    assert_eq!(j["conditions"]["disturbance"]["turbulence"]["intensity_m_s"], 1.0);
    let md = std::fs::read_to_string(a.join("robustness.md")).unwrap();
    assert!(
        md.contains("Assumptions")
            && md.contains("Dryden")
            && md.contains("| hover | paper |")
            && md.contains("| waypoints | lqi+position |")
            && md.contains("Not flown: waypoints / lqi"),
        "{md}"
    );
}
