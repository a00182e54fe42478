//! `estimate --report` and `evaluate --report` on the committed BROAD excerpt: a self-contained
//! page per recording with every figure as chart data, an index linking each recording's page,
//! VQF's figure beside only for the BROAD trials its table lists, and nothing written elsewhere.

use std::path::Path;
use std::process::Command;

fn hoverlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hoverlab"))
}

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../replay/tests/data")
        .join(name)
}

fn charts(html: &str) -> Vec<serde_json::Value> {
    html.split("type=\"application/json\" class=\"chart-data\"")
        .skip(1)
        .map(|s| {
            let body = &s[s.find('>').unwrap() + 1..s.find("</script>").unwrap()];
            serde_json::from_str(body).unwrap()
        })
        .collect()
}

#[test]
fn estimate_report_shows_errors_attitude_inputs_and_flags() {
    let dir = tempfile::tempdir().unwrap();
    let out = hoverlab()
        .args(["estimate", "--filter", "mekf", "madgwick", "--input"])
        .arg(data("broad/07_undisturbed_fast_rotation_B_excerpt_std.csv"))
        .arg("--report")
        .arg(dir.path().join("r"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let names: Vec<_> = std::fs::read_dir(dir.path().join("r"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["report.html"], "one page, no temporary file left");
    let html = std::fs::read_to_string(dir.path().join("r/report.html")).unwrap();
    let c = charts(&html);
    let titles: Vec<&str> = c.iter().map(|c| c["title"].as_str().unwrap()).collect();
    for t in [
        "total error",
        "inclination error",
        "heading error",
        "roll φ",
        "pitch θ",
        "yaw ψ",
        "gyroscope",
        "accelerometer",
        "magnetometer",
        "mekf: flags",
    ] {
        assert!(titles.contains(&t), "no figure {t}: {titles:?}");
    }
    // the error figure has one line per filter, over the recording's time, decimated
    let err = &c[0];
    let labels: Vec<&str> = err["series"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["mekf", "madgwick"]);
    let xs = err["xs"][0].as_array().unwrap();
    assert!(xs.len() <= 2400 + 2 && xs.len() > 500, "{} points", xs.len());
    // the excerpt is not one of the BROAD trials of VQF's table: no VQF row
    assert!(!html.contains("VQF 2.1.2 online (reference)"));
    assert!(!html.contains("src=\"http") && !html.contains("<link "));
}

#[test]
fn evaluate_report_links_every_recording_and_puts_vqf_beside_broad_trials() {
    let dir = tempfile::tempdir().unwrap();
    // GIVEN the excerpt renamed as the BROAD trial it is cut from (VQF's table lists trial 07)
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    std::fs::copy(
        data("broad/07_undisturbed_fast_rotation_B_excerpt_std.csv"),
        input.join("07_undisturbed_fast_rotation_B_std.csv"),
    )
    .unwrap();
    let out = hoverlab()
        .args(["evaluate", "--filter", "mekf", "madgwick", "--report"])
        .arg(dir.path().join("r"))
        .arg(&input)
        .arg(data("px4/sample_excerpt.ulg"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let index = std::fs::read_to_string(dir.path().join("r/index.html")).unwrap();
    for page in ["07_undisturbed_fast_rotation_B_std.html", "sample_excerpt.html"] {
        assert!(
            index.contains(&format!("href=\"recordings/{page}\"")),
            "no link to {page}"
        );
        let p = std::fs::read_to_string(dir.path().join("r/recordings").join(page)).unwrap();
        assert!(p.contains("href=\"../index.html\""));
    }
    // THEN the bar chart has a bar per filter per recording and VQF's (the BROAD README's 1.75°)
    // beside trial 07 only
    let c = charts(&index);
    let total = &c[0];
    assert_eq!(total["kind"], "bars");
    assert_eq!(total["categories"].as_array().unwrap().len(), 2);
    let vqf = total["series"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["label"] == "VQF online (reference)")
        .unwrap();
    assert!((vqf["y"][0].as_f64().unwrap() - 1.75).abs() < 0.01 && vqf["y"][1].is_null());
    // the tables are sortable (the page script) and carry every filter
    assert!(index.contains("<th>`mekf`</th>") || index.contains("<th><code>mekf</code></th>"));
}
