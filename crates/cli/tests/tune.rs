//! `hoverlab tune`: a bounded, deterministic search whose TOML `--filter-config` accepts.

#[path = "data/helpers.rs"]
mod helpers;
use helpers::*;

fn tune(extra: &[&str]) -> Run {
    let p = data(BROAD_EXCERPT);
    let mut args = vec!["tune", "--input", p.to_str().unwrap(), "--filter", "mekf"];
    if !extra.contains(&"--max-evals") {
        args.extend_from_slice(&["--max-evals", "12"]);
    }
    args.extend_from_slice(extra);
    let args: Vec<String> = args.into_iter().map(String::from).collect();
    hoverlab(&args)
}

/// A successful `tune --json`'s report, its start and its best mean total RMSE (deg).
fn scores(r: &Run) -> (serde_json::Value, f64, f64) {
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let start = j["initial_mean_total_rmse_deg"].as_f64().unwrap();
    let best = j["best_mean_total_rmse_deg"].as_f64().unwrap();
    (j, start, best)
}

#[test]
fn tuning_never_makes_it_worse_and_its_toml_reproduces_the_score() {
    let r = tune(&["--param", "acc_noise_density", "--param", "gyr_noise_density", "--json"]);
    let (j, start, best) = scores(&r);
    println!(
        "mekf on the excerpt: {start:.3}° → {best:.3}° in {} evaluations",
        j["evaluations"]
    );
    assert!(best <= start);
    assert!(j["evaluations"].as_u64().unwrap() <= 12);
    assert_eq!(j["parameters_tuned"].as_array().unwrap().len(), 2);
    // The printed TOML is a --filter-config that gives the reported score.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("mekf.toml");
    std::fs::write(&cfg, j["toml"].as_str().unwrap()).unwrap();
    let e = estimate_mekf(
        data(BROAD_EXCERPT).to_str().unwrap(),
        &["--filter-config", cfg.to_str().unwrap(), "--json"],
    );
    assert!(e.ok(), "{}", e.stderr);
    let total = filter(&e.json(), "mekf")["rmse_deg"]["total"].as_f64().unwrap();
    assert!((total - best).abs() < 1e-9, "{total} vs {best}");
    // Deterministic.
    let again = tune(&["--param", "acc_noise_density", "--param", "gyr_noise_density", "--json"]).json();
    assert_eq!(again["toml"], j["toml"]);
}

#[test]
fn the_plain_output_is_toml_with_the_filters_section() {
    let r = tune(&["--param", "acc_noise_density", "--max-evals", "4"]);
    assert!(r.ok(), "{}", r.stderr);
    let v: toml::Value = toml::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}\n{}", r.stdout));
    assert!(v["mekf"]["acc_noise_density"].as_float().unwrap() > 0.0);
}

#[test]
fn an_unknown_parameter_is_an_error_listing_the_tunable_ones() {
    let r = tune(&["--param", "no_such_param"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("acc_noise_density"), "{}", r.stderr);
}

/// `hoverlab COMMAND --input <BROAD 07 excerpt> --filter madgwick EXTRA…`.
fn madgwick_cli(command: &str, extra: &[&str]) -> Run {
    let p = data(BROAD_EXCERPT);
    let mut args = vec![command, "--input", p.to_str().unwrap(), "--filter", "madgwick"];
    args.extend_from_slice(extra);
    hoverlab(&args)
}

/// `hoverlab estimate` of Madgwick with `beta` on the BROAD 07 excerpt: its total RMSE (deg).
fn madgwick_total(dir: &std::path::Path, beta: f64) -> f64 {
    let cfg = dir.join(format!("madgwick_{beta}.toml"));
    std::fs::write(&cfg, format!("[madgwick]\nbeta = {beta}\n")).unwrap();
    let r = madgwick_cli("estimate", &["--filter-config", cfg.to_str().unwrap(), "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    filter(&r.json(), "madgwick")["rmse_deg"]["total"].as_f64().unwrap()
}

#[test]
fn tuning_a_far_off_start_reaches_the_optimum_a_grid_scan_finds() {
    // the optimum, known independently of the tuner: a scan of β over a factor 16 around the default
    let dir = tempfile::tempdir().unwrap();
    let grid = [0.025, 0.035, 0.05, 0.07, 0.1, 0.14, 0.2, 0.28, 0.4];
    let scan: Vec<f64> = grid.iter().map(|b| madgwick_total(dir.path(), *b)).collect();
    let (i_best, grid_best) = scan
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!(
        i_best > 0 && i_best < grid.len() - 1,
        "the grid brackets the optimum: {scan:?}"
    );
    // the tuner from β = 2.0, twenty times the default
    let start_cfg = dir.path().join("start.toml");
    std::fs::write(&start_cfg, "[madgwick]\nbeta = 2.0\n").unwrap();
    let r = madgwick_cli(
        "tune",
        &[
            "--param",
            "beta",
            "--filter-config",
            start_cfg.to_str().unwrap(),
            "--max-evals",
            "30",
            "--json",
        ],
    );
    let (j, start, best) = scores(&r);
    println!(
        "madgwick from β = 2: {start:.3}° → {best:.3}° in {} evaluations; grid optimum {grid_best:.3}° at β = {}",
        j["evaluations"], grid[i_best]
    );
    assert!(
        (start - madgwick_total(dir.path(), 2.0)).abs() < 1e-9,
        "the start is β = 2's score"
    );
    // it must come within 0.02° of the grid's optimum (or beat it), i.e. recover at least
    // 95 % of the gap between the start and the optimum
    assert!(
        best <= grid_best + 0.02,
        "tuned {best:.3}° vs grid optimum {grid_best:.3}°"
    );
    assert!(
        start - best >= 0.95 * (start - grid_best),
        "{start:.3}° → {best:.3}° (optimum {grid_best:.3}°)"
    );
}
