//! Welch's PSD and the overlapping Allan deviation (paper section II-C) against scipy's
//! `signal.welch` and allantools' `oadev` on the same seeded signal (white noise, a random
//! walk, a sine and an offset), the committed fixture `tests/data/welch_allan_reference.json`
//! written by `tools/noise_welch_allan_fixture.py` (the test reads it; Python is not needed).

use hoverlab_identify::noise::{allan_deviation, welch};
use serde_json::Value;

fn fixture() -> Value {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/welch_allan_reference.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn welch_matches_scipy_bin_for_bin() {
    let j = fixture();
    let x = floats(&j["x"]);
    let fs = j["fs_hz"].as_f64().unwrap();
    let l = j["segment_len"].as_u64().unwrap() as usize;
    let p = welch(&x, fs, l).unwrap();
    let (f_ref, d_ref) = (floats(&j["welch"]["freq_hz"]), floats(&j["welch"]["one_sided"]));
    assert_eq!(p.freq_hz.len(), f_ref.len());
    assert_eq!(p.segments, (x.len() - l) / (l / 2) + 1);
    for k in 0..f_ref.len() {
        assert!(
            (p.freq_hz[k] - f_ref[k]).abs() < 1e-12,
            "bin {k}: {} Hz vs {} Hz",
            p.freq_hz[k],
            f_ref[k]
        );
        let rel = (p.one_sided[k] - d_ref[k]).abs() / d_ref[k].abs().max(1e-300);
        assert!(
            rel < 1e-9,
            "bin {k} ({} Hz): {:e} vs scipy {:e}",
            f_ref[k],
            p.one_sided[k],
            d_ref[k]
        );
    }
}

#[test]
fn allan_deviation_matches_allantools_at_every_tau() {
    let j = fixture();
    let x = floats(&j["x"]);
    let fs = j["fs_hz"].as_f64().unwrap();
    let a = allan_deviation(&x, fs, 10);
    let (tau_ref, adev_ref) = (floats(&j["allan"]["tau_s"]), floats(&j["allan"]["adev"]));
    assert!(tau_ref.len() >= 20, "{} taus", tau_ref.len());
    assert_eq!(a.tau_s.len(), tau_ref.len(), "{:?} vs {:?}", a.tau_s, tau_ref);
    for k in 0..tau_ref.len() {
        assert!(
            (a.tau_s[k] - tau_ref[k]).abs() < 1e-12,
            "τ {} vs {}",
            a.tau_s[k],
            tau_ref[k]
        );
        let rel = (a.adev[k] - adev_ref[k]).abs() / adev_ref[k];
        assert!(
            rel < 1e-9,
            "τ = {} s: σ {:e} vs allantools {:e}",
            tau_ref[k],
            a.adev[k],
            adev_ref[k]
        );
    }
}
