//! The controller file (TOML).

use hoverlab_design::DesignError;
use hoverlab_design::paper::{ControllerConfig, ControllerFile, Q8_DIAG, Q12_DIAG};
use nalgebra::DMatrix;

#[test]
fn an_empty_file_is_the_papers_design() {
    assert_eq!(ControllerConfig::from_toml("").unwrap(), ControllerConfig::default());
    let c = ControllerConfig::default();
    assert_eq!(c.lqr12.q.diagonal().as_slice(), &Q12_DIAG);
    assert_eq!(c.dlqr8.weights.q.diagonal().as_slice(), &Q8_DIAG);
    assert_eq!(c.dlqr8.ts_s, 0.02);
}

#[test]
fn the_papers_file_round_trips() {
    let text = ControllerFile::paper().to_toml();
    assert!(
        text.contains("[lqr12]") && text.contains("q_diag") && text.contains("ts_s = 0.02"),
        "{text}"
    );
    assert_eq!(ControllerConfig::from_toml(&text).unwrap(), ControllerConfig::default());
}

#[test]
fn full_matrices_and_partial_sections_are_read() {
    let text = r#"
[lqr12]
r = [[0.02, 0.001, 0, 0], [0.001, 0.02, 0, 0], [0, 0, 0.02, 0], [0, 0, 0, 0.02]]
[dlqr8]
q_diag = [1, 2, 3, 4, 5, 6, 7, 8]
ts_s = 0.01
"#;
    let c = ControllerConfig::from_toml(text).unwrap();
    assert_eq!(c.lqr12.q, ControllerConfig::default().lqr12.q);
    assert_eq!(c.lqr12.r[(0, 1)], 0.001);
    assert_eq!(c.lqr12.r[(1, 0)], 0.001);
    assert_eq!(
        c.dlqr8.weights.q,
        DMatrix::from_diagonal(&nalgebra::DVector::from_fn(8, |i, _| i as f64 + 1.0))
    );
    assert_eq!(c.dlqr8.ts_s, 0.01);
}

fn config_error(text: &str) -> String {
    match ControllerConfig::from_toml(text) {
        Err(e) => e.to_string(),
        Ok(c) => panic!("accepted: {c:?}"),
    }
}

#[test]
fn wrong_files_are_refused_with_a_reason() {
    assert!(config_error("[lqr12]\nq_diag = [1, 2]\n").contains("q_diag has 2 entries, expected 12"));
    assert!(config_error("[dlqr8]\nq_diag = [1,1,1,1,1,1,1,1]\nq = [[1]]\n").contains("both q_diag and q"));
    assert!(config_error("[dlqr8]\nr = [[1, 0], [0, 1]]\n").contains("r must be 4x4"));
    assert!(config_error("[lqr12]\nts_s = 0.02\n").contains("takes no ts_s"));
    assert!(config_error("[dlqr8]\nqdiag = [1]\n").contains("unknown field"));
    assert!(config_error("[lqr8]\n").contains("unknown field"));
    for ts in ["0", "-0.01", "nan", "inf"] {
        let e = ControllerConfig::from_toml(&format!("[dlqr8]\nts_s = {ts}\n")).unwrap_err();
        assert!(matches!(e, DesignError::InvalidSampleTime { .. }), "{ts}: {e}");
    }
}
