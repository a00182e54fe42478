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

#[test]
fn tuning_never_makes_it_worse_and_its_toml_reproduces_the_score() {
    let r = tune(&["--param", "acc_noise_density", "--param", "gyr_noise_density", "--json"]);
    assert!(r.ok(), "{}", r.stderr);
    let j = r.json();
    let (start, best) = (
        j["initial_mean_total_rmse_deg"].as_f64().unwrap(),
        j["best_mean_total_rmse_deg"].as_f64().unwrap(),
    );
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
