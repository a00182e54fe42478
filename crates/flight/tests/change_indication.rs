//! Change indication (as PX4 EKF2's `change_indication/*.csv`): every estimator's
//! output on the noisy synthetic fixture (3-axis magnetometer), every 10th sample
//! (10 Hz), is committed in `tests/change_indication/<filter>.csv`; this test
//! regenerates it and compares, so any numerical change to a filter shows up as
//! a failing test and, once re-blessed, as a diff in review.
//!
//! Regenerate after an intended change with
//! `HOVERLAB_BLESS=1 cargo test -p hoverlab-flight --test change_indication`.
//!
//! Values are written rounded to 1e-9 and compared with a tolerance of 2e-9
//! (one unit in the last written digit either way, so a platform whose `libm`
//! differs in the last bits of a double does not flip a rounded digit into a
//! failure). The fixture has no PWM column: filters that need one
//! ([`FilterKind::needs_pwm`]) get the prototype's operating point (docs/vehicle.md,
//! Table II), constant.

mod common;

use common::{MagMode, noisy, sample};
use hoverlab_flight::AttitudeEstimator;
use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::estimators::{madgwick, mahony, mekf};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Every this many samples a row is written (100 Hz fixture → 10 Hz).
const DECIMATION: usize = 10;
/// Largest accepted difference per value (written to 1e-9).
const TOL: f64 = 2e-9;
/// The prototype's operating point PWM_0 (µs), docs/vehicle.md / paper Table II.
const PWM0_US: [f64; 4] = [1254.2, 1250.0, 1265.9, 1322.9];

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/change_indication")
}

/// The estimators to record: this crate's own baselines and MEKF always, and every
/// other [`FilterKind`] that [`AnyEstimator`] can build in this tree.
fn estimators() -> Vec<(FilterKind, Box<dyn AttitudeEstimator<f64>>)> {
    let mut v: Vec<(FilterKind, Box<dyn AttitudeEstimator<f64>>)> = vec![
        (FilterKind::Mekf, Box::new(mekf::Mekf::new(mekf::Params::default()))),
        (
            FilterKind::Madgwick,
            Box::new(madgwick::Madgwick::new(madgwick::Params::default())),
        ),
        (
            FilterKind::Mahony,
            Box::new(mahony::Mahony::new(mahony::Params::default())),
        ),
    ];
    let params = FilterParams::<f64>::default();
    for kind in FilterKind::ALL {
        if v.iter().any(|(k, _)| *k == kind) {
            continue;
        }
        match AnyEstimator::new(kind, &params) {
            Some(e) => v.push((kind, Box::new(e))),
            None => println!("{}: not in this build yet, not recorded", kind.name()),
        }
    }
    v
}

/// The 10 Hz record of one estimator: `t_s, q_w, q_x, q_y, q_z, bias_x, bias_y, bias_z`
/// (bias columns empty for filters without a bias estimate).
fn record(kind: FilterKind, f: &mut dyn AttitudeEstimator<f64>) -> String {
    let rows = noisy();
    let mut out = String::from("t_s,q_w,q_x,q_y,q_z,bias_x,bias_y,bias_z\n");
    for (k, r) in rows.iter().enumerate() {
        let mut s = sample::<f64>(r, MagMode::Mag3);
        if kind.needs_pwm() {
            s = s.with_pwm_us(PWM0_US);
        }
        let e = f.update(&s);
        if k % DECIMATION != 0 {
            continue;
        }
        let q = e.q_body_to_world.quaternion();
        write!(out, "{:.2},{:.9},{:.9},{:.9},{:.9}", r.t, q.w, q.i, q.j, q.k).unwrap();
        match e.gyro_bias {
            Some(b) => writeln!(out, ",{:.9},{:.9},{:.9}", b.x, b.y, b.z).unwrap(),
            None => writeln!(out, ",,,").unwrap(),
        }
    }
    out
}

/// Compare two records value by value; the first few differences, or `None` when equal within [`TOL`].
fn compare(expected: &str, actual: &str) -> Option<String> {
    let (e_lines, a_lines): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    if e_lines.len() != a_lines.len() {
        return Some(format!("{} lines committed, {} now", e_lines.len(), a_lines.len()));
    }
    let mut report = String::new();
    let mut count = 0;
    for (i, (e, a)) in e_lines.iter().zip(&a_lines).enumerate() {
        if i == 0 {
            if e != a {
                return Some(format!("header changed: {e} → {a}"));
            }
            continue;
        }
        let fields = e.split(',').zip(a.split(','));
        for (col, (x, y)) in fields.enumerate() {
            let bad = match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => (x - y).abs() > TOL || (x - y).is_nan(),
                _ => x != y,
            };
            if bad {
                count += 1;
                if count <= 5 {
                    writeln!(report, "  line {} column {col}: committed {x}, now {y}", i + 1).unwrap();
                }
            }
        }
    }
    (count > 0).then(|| format!("{count} values differ by more than {TOL:e}:\n{report}"))
}

#[test]
fn change_indication_every_estimator_reproduces_its_committed_output() {
    let bless = std::env::var("HOVERLAB_BLESS").is_ok_and(|v| v == "1");
    std::fs::create_dir_all(dir()).unwrap();
    let mut failures = Vec::new();
    for (kind, mut f) in estimators() {
        let path = dir().join(format!("{}.csv", kind.name()));
        let actual = record(kind, f.as_mut());
        if bless {
            std::fs::write(&path, &actual).unwrap();
            println!("blessed {}", path.display());
            continue;
        }
        match std::fs::read_to_string(&path) {
            Err(e) => failures.push(format!(
                "{}: {e} (run with HOVERLAB_BLESS=1 to create it)",
                path.display()
            )),
            Ok(expected) => {
                if let Some(diff) = compare(&expected, &actual) {
                    failures.push(format!("{}: {diff}", path.display()));
                } else {
                    println!("{}: unchanged", kind.name());
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "outputs changed (re-bless with HOVERLAB_BLESS=1 if intended):\n{}",
        failures.join("\n")
    );
}

/// The comparison itself can fail: a change in the 8th decimal is caught.
#[test]
fn change_indication_comparison_catches_a_small_change() {
    let a = "t_s,q_w\n0.00,0.123456789\n";
    let b = "t_s,q_w\n0.00,0.123456799\n";
    assert!(compare(a, a).is_none());
    let diff = compare(a, b).expect("a 1e-8 change must be reported");
    assert!(diff.contains("committed 0.123456789, now 0.123456799"), "{diff}");
}
