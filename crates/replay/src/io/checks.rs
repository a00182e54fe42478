//! Checks every reader's recording passes on load ([`super::load`], [`super::load_bytes`]),
//! after the plausibility rule ([`crate::recording::Recording::screen_implausible`]): warnings
//! in the recording's notes for what is legal but suspicious, an error for a frame the data
//! contradict. Issue 16's rules:
//!
//! - **time gap**: a step longer than [`GAP_FACTOR`] × the median step and at least
//!   [`MIN_GAP_S`] is named (where, how long); the estimators integrate across it.
//! - **implausible rate**: a median step above [`MAX_MEDIAN_DT_S`] (below 1 Hz) or below
//!   [`MIN_MEDIAN_DT_S`] (above 100 kHz) — no IMU logs at that rate: seconds written as
//!   milliseconds or the reverse.
//! - **gravity against the frame**: at rest a NED/FRD accelerometer reads specific force
//!   `q⁻¹ (0, 0, −g)`. With a reference, the cosine between each finite accelerometer reading and
//!   the direction the reference predicts is averaged; below [`GRAVITY_COS_MIN`] the data say
//!   the frame is wrong (a z-up / ENU file read as NED, or the reverse): an error when the frame
//!   was guessed (from the file name), naming the evidence and `--frame`; a warning when the
//!   user gave `--frame` or the format fixes the frame. Without a reference, a mean
//!   accelerometer z above +[`GRAVITY_UP_FRACTION`] of its norm is a warning (upside down for
//!   the whole recording, or z-up data read as FRD).
//! - **usable fraction**: the fraction of samples whose gyro and accelerometer are both finite
//!   (after the plausibility rule); below [`MIN_USABLE_FRACTION`] a note warns, and `evaluate`
//!   leaves the recording out of the mean, listing it with the fraction.

use super::Recording;
use nalgebra::Vector3;

/// A gap is a step this many times the median step (and at least [`MIN_GAP_S`]).
pub const GAP_FACTOR: f64 = 50.0;
/// The shortest step called a gap (s).
pub const MIN_GAP_S: f64 = 1.0;
/// Largest plausible median sample step (s): 1 Hz.
pub const MAX_MEDIAN_DT_S: f64 = 1.0;
/// Smallest plausible median sample step (s): 100 kHz.
pub const MIN_MEDIAN_DT_S: f64 = 1e-5;
/// Mean cosine between the accelerometer and the reference's gravity below which the frame is
/// contradicted (a right frame gives ≈ 0.9–1 even in fast motion; a flipped z gives ≈ −1).
pub const GRAVITY_COS_MIN: f64 = -0.5;
/// Without a reference: a mean accelerometer z above this fraction of its norm is flagged.
pub const GRAVITY_UP_FRACTION: f64 = 0.8;
/// Below this fraction of usable samples a recording is flagged (and left out by `evaluate`).
pub const MIN_USABLE_FRACTION: f64 = 0.5;

/// The median of the finite values (`None` when there are none).
fn median(v: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The fraction of samples whose gyro and accelerometer are both finite.
pub fn usable_fraction(rec: &Recording) -> f64 {
    if rec.samples.is_empty() {
        return 0.0;
    }
    let ok = rec
        .samples
        .iter()
        .filter(|s| s.gyr_body.iter().chain(s.acc_body.iter()).all(|x| x.is_finite()))
        .count();
    ok as f64 / rec.samples.len() as f64
}

/// Warnings about the time axis (gaps, an implausible rate).
pub fn time_warnings(t_s: &[f64]) -> Vec<String> {
    let mut out = Vec::new();
    let steps: Vec<f64> = t_s.windows(2).map(|w| w[1] - w[0]).collect();
    let Some(med) = median(&steps) else {
        return out;
    };
    if !(MIN_MEDIAN_DT_S..=MAX_MEDIAN_DT_S).contains(&med) {
        out.push(format!(
            "warning: implausible sample rate: the median step is {med} s ({:.3} Hz); an IMU logs between {} Hz and {} Hz — are the times in the right unit (t_s in seconds)?",
            1.0 / med,
            1.0 / MAX_MEDIAN_DT_S,
            1.0 / MIN_MEDIAN_DT_S
        ));
    }
    let gap = (GAP_FACTOR * med).max(MIN_GAP_S);
    let gaps: Vec<usize> = steps
        .iter()
        .enumerate()
        .filter(|(_, d)| **d > gap)
        .map(|(i, _)| i)
        .collect();
    if let Some(&i) = gaps.first() {
        let longest = gaps.iter().map(|&k| steps[k]).fold(0.0, f64::max);
        out.push(format!(
            "warning: {} time gap(s) longer than {gap} s (the median step is {med} s), the first of {} s after t = {} s (sample {i}), the longest {longest} s: the estimators integrate across them",
            gaps.len(),
            steps[i],
            t_s[i]
        ));
    }
    out
}

/// How well the accelerometer agrees with the gravity the reference predicts: the mean cosine
/// and the number of samples it is over (`None` without reference and finite accelerometer).
pub fn gravity_agreement(rec: &Recording) -> Option<(f64, usize)> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (s, q) in rec.samples.iter().zip(&rec.reference) {
        let (Some(q), a) = (q, s.acc_body) else { continue };
        let norm = a.norm();
        if !norm.is_finite() || norm < 1e-9 {
            continue;
        }
        let expected = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
        sum += a.dot(&expected) / norm;
        n += 1;
    }
    (n > 0).then(|| (sum / n as f64, n))
}

/// The gravity-sign check (module docs): an error when the frame was guessed and the data
/// contradict it, else a warning in the notes.
pub fn check_gravity_frame(rec: &mut Recording, frame_guessed: bool) -> anyhow::Result<()> {
    let frame = match rec.frame {
        super::Frame::Ned => "NED / FRD",
        super::Frame::Enu => "ENU / z-up (converted to NED)",
    };
    if let Some((cos, n)) = gravity_agreement(rec) {
        if cos < GRAVITY_COS_MIN {
            let evidence = format!(
                "gravity's sign contradicts the frame: read as {frame}, the accelerometer points against the gravity the reference attitude predicts (mean cosine {cos:.2} over {n} samples; {} means the right frame)",
                "≈ +1"
            );
            if frame_guessed {
                anyhow::bail!(
                    "{evidence}; the frame was guessed from the file name: give --frame enu for a z-up (ENU) file or --frame ned for NED / FRD"
                );
            }
            rec.notes.push(format!("warning: {evidence}"));
        }
        return Ok(());
    }
    let finite: Vec<Vector3<f64>> = rec
        .samples
        .iter()
        .map(|s| s.acc_body)
        .filter(|a| a.iter().all(|x| x.is_finite()))
        .collect();
    if finite.is_empty() {
        return Ok(());
    }
    let mean = finite.iter().sum::<Vector3<f64>>() / finite.len() as f64;
    if mean.norm() > 0.0 && mean.z > GRAVITY_UP_FRACTION * mean.norm() {
        rec.notes.push(format!(
            "warning: read as {frame}, the mean accelerometer is ({:.2}, {:.2}, {:.2}) m/s²: +z carries gravity, so the device was upside down the whole time or the file is z-up (ENU) read as NED (give --frame enu)",
            mean.x, mean.y, mean.z
        ));
    }
    Ok(())
}

/// Every check of the module docs on a freshly read recording (`frame_guessed`: the frame came
/// from the file name, not from `--frame` or the format).
pub fn check(rec: &mut Recording, frame_guessed: bool) -> anyhow::Result<()> {
    let mut w = time_warnings(&rec.t_s);
    rec.notes.append(&mut w);
    check_gravity_frame(rec, frame_guessed)?;
    let u = usable_fraction(rec);
    if u < MIN_USABLE_FRACTION {
        rec.notes.push(format!(
            "warning: only {:.1} % of the samples have a finite gyro and accelerometer (threshold {} %): the scores rest on little data",
            100.0 * u,
            100.0 * MIN_USABLE_FRACTION
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_and_rates_are_named() {
        let mut t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        assert!(time_warnings(&t).is_empty());
        t.extend((0..100).map(|i| 1e6 + i as f64 * 0.01));
        let w = time_warnings(&t);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("1 time gap") && w[0].contains("sample 99"), "{w:?}");
        let slow: Vec<f64> = (0..10).map(|i| i as f64 * 10.0).collect();
        assert!(time_warnings(&slow)[0].contains("implausible sample rate"));
    }
}
