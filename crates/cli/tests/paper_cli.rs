//! `hoverlab paper` end to end: the report's files, every figure an interactive chart in the
//! self-contained HTML (under 5 MB) and an SVG linked from the Markdown, section II's figures and
//! tables, the summary's keys, numbers printed for people, and bad arguments refused.

use std::process::Command;

fn hoverlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hoverlab"))
}

#[test]
fn paper_writes_the_report_with_every_figure_and_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = hoverlab()
        .args(["paper", "--seeds", "1", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    let svgs: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "svg"))
        .collect();
    // Fig. 7 (3), 8, 9, 12 (2), 14 (2), 15 (2)
    assert!(svgs.len() >= 11, "{} SVG files", svgs.len());
    // every SVG file is an interactive chart in the HTML (linked to its SVG) and linked from the Markdown
    assert_eq!(
        html.matches("type=\"application/json\" class=\"chart-data\"").count(),
        svgs.len()
    );
    for s in &svgs {
        let name = s.file_name().into_string().unwrap();
        assert!(md.contains(&format!("]({name})")), "report.md does not link {name}");
        assert!(
            html.contains(&format!("<a href=\"{name}\">")),
            "report.html does not link {name}"
        );
    }
    // self-contained and small: uPlot inlined, nothing fetched, under 5 MB
    assert!(html.len() < 5_000_000, "report.html is {} bytes", html.len());
    assert!(html.contains("uPlot") && !html.contains("src=\"http") && !html.contains("<link "));
    // pulldown-cmark renders the Markdown's marks: the paper's title in italics, no literal asterisks
    assert!(html.contains("<em>Estimation and Control of a Quadrotor Attitude</em>"));
    assert!(!html.contains("*Estimation"));
    // section II: the identification from simulated bench data, the paper's numbers beside the fit
    for f in [
        "fig3_range_finder.svg",
        "fig5_motor_static.svg",
        "fig6_motor_step.svg",
        "fig13_noise_gyro.svg",
    ] {
        assert!(svgs.iter().any(|s| s.file_name() == f), "no {f}");
    }
    for t in [
        "Section II",
        "simulated",
        "Fig. 3",
        "Table I,",
        "Table II",
        "Fig. 6",
        "Fig. 13",
        "14882",
        "1179",
        "1322.9",
        "0.162",
        "0.245",
    ] {
        assert!(html.contains(t) && md.contains(t), "{t} missing from the report");
    }
    // the console prints numbers for people
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("Fig. 15: settling") && !stdout.contains("Some("),
        "{stdout}"
    );
    let settling = stdout.lines().find(|l| l.starts_with("Fig. 15")).unwrap();
    assert!(
        !settling
            .split_whitespace()
            .any(|w| w.len() > 8 && w.parse::<f64>().is_ok()),
        "{settling}"
    );
    for t in [
        "Table III",
        "Table IV",
        "Table V",
        "Table VI",
        "Table VII",
        "Fig. 15",
        "(paper)",
    ] {
        assert!(html.contains(t) && md.contains(t), "{t} missing from the report");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    for k in [
        "table3",
        "linear_kf_max_abs_yaw_deg",
        "true_max_abs_yaw_deg",
        "table4",
        "table5",
        "table6",
        "table7",
        "fig7",
        "fig15",
        "seeds",
        "elapsed_s",
    ] {
        assert!(s.get(k).is_some(), "summary.json has no {k}");
    }
    assert_eq!(s["fig7"]["closed_loop_stable"], true);
    for f in ["ekf", "linear-kf", "mekf", "dcm-complementary", "madgwick"] {
        for a in ["roll", "pitch", "yaw"] {
            for q in ["mean_deg", "std_deg", "mae_deg"] {
                assert!(s["table3"][f][a][q].is_f64(), "table3.{f}.{a}.{q}");
            }
        }
    }
    assert!(s["table7"]["ekf"]["roll"]["std_deg"].is_f64() && s["table7"]["mekf"]["roll"]["std_deg"].is_f64());
    assert!(s["fig15"]["range_finder_saturated"].is_boolean());
    for csv in ["fig7.csv", "table7-ekf.csv", "fig15-real.csv"] {
        let text = std::fs::read_to_string(dir.path().join(csv)).unwrap();
        let header = text.lines().next().unwrap();
        for c in [
            "t_s",
            "roll_deg",
            "pwm_1",
            "gyr_x",
            "acc_z",
            "omega1_rad_s",
            "range_height_m",
        ] {
            assert!(header.split(',').any(|h| h == c), "{csv} has no column {c}");
        }
        assert!(text.lines().count() > 1000);
    }
}

#[test]
fn paper_refuses_zero_seeds_and_a_bad_vehicle_file() {
    let out = hoverlab().args(["paper", "--seeds", "0"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--seeds"));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("v.toml");
    std::fs::write(&bad, "[rigid_body]\nmass_kg = -1\n").unwrap();
    let out = hoverlab()
        .args(["paper", "--out"])
        .arg(dir.path().join("o"))
        .arg("--vehicle")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("v.toml"), "{err}");
    assert!(
        !dir.path().join("o").exists(),
        "nothing is written on a refused vehicle"
    );
}

#[test]
fn simulate_runs_a_scenario_file_and_names_a_bad_field() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("hover.toml");
    std::fs::write(
        &sc,
        r#"
name = "hover"
duration_s = 5.0
accelerometer = "quasi-static"
[controller]
kind = "dlqr8"
feedback = "mekf"
[estimators]
alongside = ["ekf", "madgwick"]
[[reference]]
t_s = 0.0
z_m = -1.0
"#,
    )
    .unwrap();
    let out = hoverlab()
        .args(["simulate", "--json", "--seeds", "2", "--out"])
        .arg(dir.path().join("o"))
        .arg(&sc)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(m["trials"].as_array().unwrap().len(), 2);
    let names: Vec<&str> = m["trials"][0]["filters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["mekf", "ekf", "madgwick"]);
    assert!(dir.path().join("o/hover_trial1.csv").exists() && dir.path().join("o/metrics.json").exists());

    std::fs::write(
        &sc,
        "name = \"x\"\nduration_s = 5.0\n[controller]\nkind = \"dlqr8\"\nfeedback = \"kalman\"\n",
    )
    .unwrap();
    let out = hoverlab().arg("simulate").arg(&sc).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("controller.feedback") && err.contains("kalman") && err.contains("hover.toml"),
        "{err}"
    );
}

#[test]
fn simulate_reports_the_outcome_with_its_time_and_refuses_bad_latency_and_tilt_limits() {
    // GIVEN the paper's 12-state LQR run at 50 Hz (unstable on the plant as flown)
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("lqr50.toml");
    let text = r#"
name = "lqr50"
duration_s = 20.0
calibration_s = 0.0
[rates]
control_hz = 50.0
[noise]
enabled = false
[controller]
kind = "lqr12"
[[reference]]
t_s = 0.0
z_m = -1.0
[[reference]]
t_s = 1.0
x_m = 1.0
"#;
    std::fs::write(&sc, text).unwrap();
    let out = hoverlab()
        .args(["simulate", "--out"])
        .arg(dir.path().join("o"))
        .arg(&sc)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // THEN the text and metrics.json say crashed or lost_control, with a time before the end
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("lost_control at t =") || stdout.contains("crashed at t ="),
        "{stdout}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("o/metrics.json")).unwrap()).unwrap();
    let t = &m["trials"][0];
    assert!(matches!(t["outcome"].as_str(), Some("crashed" | "lost_control")), "{t}");
    let when = t["outcome_t_s"].as_f64().unwrap();
    assert!(when > 1.0 && when < 20.0, "{when}");
    assert!(!t["outcome_reason"].as_str().unwrap().is_empty());

    for (section, bad, field) in [
        ("[actuators]\nlatency_s = -0.01", "latency", "actuators.latency_s"),
        ("[actuators]\nlatency_s = nan", "latency", "actuators.latency_s"),
        ("[limits]\ntilt_limit_deg = 0.0", "tilt", "limits.tilt_limit_deg"),
        ("[limits]\ntilt_limit_deg = 200.0", "tilt", "limits.tilt_limit_deg"),
    ] {
        std::fs::write(&sc, format!("{text}\n{section}\n")).unwrap();
        let out = hoverlab().arg("simulate").arg(&sc).output().unwrap();
        assert!(!out.status.success(), "{bad}: {section}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(field), "{err}");
    }
}

#[test]
fn vehicle_prints_the_new_arm_and_a_non_physical_inertia_is_refused_naming_the_field() {
    let out = hoverlab().arg("vehicle").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(text.contains("arm_m = 0.3"), "{text}");
    // Izz above Ixx + Iyy (the old d = 0.23 m inertia): no rigid body has it
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("v.toml");
    let line = text.lines().find(|l| l.starts_with("inertia_kg_m2")).unwrap();
    std::fs::write(
        &bad,
        text.replace(line, "inertia_kg_m2 = [0.006446, 0.006446, 0.016209]"),
    )
    .unwrap();
    let out = hoverlab().args(["design", "--vehicle"]).arg(&bad).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("rigid_body.inertia_kg_m2[2]") && err.contains("non-physical"),
        "{err}"
    );
    // and the design command refuses a bad latency naming the flag
    let out = hoverlab().args(["design", "--latency-s=-1"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--latency-s"));
}
