//! Monte Carlo over trials: each trial reduced, as soon as it ends, to the figures a robustness
//! study compares (its outcome, RMS position, height and attitude errors against the reference,
//! peak PWM), and their distribution over the trials: the success rate (outcome `ok`,
//! [`crate::outcome`]) and mean, 95th percentile (nearest rank) and worst of each figure.
//!
//! A trial that ended early (not `ok`) is scored over the samples it flew; the figures of all
//! trials enter the distribution, so a crash shows as a large error, not as a missing one.

use crate::closed_loop::{RunError, RunOptions, RunOutput};
use crate::design::Designed;
use crate::outcome::OutcomeKind;
use crate::scenario::Scenario;
use hoverlab_flight::attitude::wrap_pi;
use hoverlab_flight::control::state12;
use hoverlab_model::Vehicle;
use serde::Serialize;

/// One trial's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialStats {
    /// trial number (random streams)
    pub trial: u64,
    /// how it ended
    pub outcome: OutcomeKind,
    /// RMS over the sensor samples of |p − p_ref| (m), 3-D; `None` without a sample
    pub position_error_rms_m: Option<f64>,
    /// RMS of the height error (m)
    pub height_error_rms_m: Option<f64>,
    /// RMS of the norm of the true Euler angles minus the reference's, wrapped (deg)
    pub attitude_error_rms_deg: Option<f64>,
    /// largest PWM sent to any motor (µs); `None` when the series was not recorded
    pub peak_pwm_us: Option<f64>,
}

/// Mean, 95th percentile and worst of one figure over the trials that have it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// mean
    pub mean: f64,
    /// 95th percentile, nearest rank
    pub p95: f64,
    /// largest
    pub worst: f64,
    /// trials that have the figure
    pub n: usize,
}

/// The distribution over trials.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct McSummary {
    /// trials run
    pub trials: usize,
    /// trials whose outcome is `ok`
    pub ok: usize,
    /// ok / trials
    pub success_rate: f64,
    /// of [`TrialStats::position_error_rms_m`]
    pub position_error_rms_m: Option<Spread>,
    /// of [`TrialStats::height_error_rms_m`]
    pub height_error_rms_m: Option<Spread>,
    /// of [`TrialStats::attitude_error_rms_deg`]
    pub attitude_error_rms_deg: Option<Spread>,
    /// of [`TrialStats::peak_pwm_us`]
    pub peak_pwm_us: Option<Spread>,
}

/// Mean, nearest-rank 95th percentile and maximum of the finite values; `None` when there is none.
pub fn spread(values: impl IntoIterator<Item = f64>) -> Option<Spread> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
    Some(Spread {
        mean: v.iter().sum::<f64>() / n as f64,
        p95: v[rank - 1],
        worst: v[n - 1],
        n,
    })
}

fn rms(x: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v * v;
        n += 1;
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

/// A run's figures against its scenario's reference.
pub fn trial_stats(sc: &Scenario, r: &RunOutput) -> TrialStats {
    let mut initial_ref = [0.0; 12];
    initial_ref[state12::X..=state12::Z].copy_from_slice(&sc.initial.pos_ned_m);
    let refs: Vec<[f64; 12]> = r.t.iter().map(|t| sc.reference_at(*t, &initial_ref)).collect();
    let pos_err = |k: usize, i: usize| r.truth_pos[k][i] - refs[i][state12::X + k];
    let n = r.t.len();
    let position = rms((0..n).map(|i| (0..3).map(|k| pos_err(k, i).powi(2)).sum::<f64>().sqrt()));
    let height = rms((0..n).map(|i| pos_err(2, i)));
    let att = rms((0..n).map(|i| {
        let e = [state12::PHI, state12::THETA, state12::PSI]
            .iter()
            .enumerate()
            .map(|(k, s)| wrap_pi(r.truth_euler[k][i] - refs[i][*s]).powi(2))
            .sum::<f64>();
        e.sqrt().to_degrees()
    }));
    let peak = r
        .series
        .rows
        .iter()
        .flat_map(|row| row.pwm_us)
        .fold(None, |m: Option<f64>, p| Some(m.map_or(p, |m| m.max(p))));
    TrialStats {
        trial: r.trial,
        outcome: r.outcome.outcome,
        position_error_rms_m: position,
        height_error_rms_m: height,
        attitude_error_rms_deg: att,
        peak_pwm_us: peak,
    }
}

/// The distribution of the trials' figures.
pub fn summarize(trials: &[TrialStats]) -> McSummary {
    let ok = trials.iter().filter(|t| t.outcome == OutcomeKind::Ok).count();
    McSummary {
        trials: trials.len(),
        ok,
        success_rate: if trials.is_empty() {
            0.0
        } else {
            ok as f64 / trials.len() as f64
        },
        position_error_rms_m: spread(trials.iter().filter_map(|t| t.position_error_rms_m)),
        height_error_rms_m: spread(trials.iter().filter_map(|t| t.height_error_rms_m)),
        attitude_error_rms_deg: spread(trials.iter().filter_map(|t| t.attitude_error_rms_deg)),
        peak_pwm_us: spread(trials.iter().filter_map(|t| t.peak_pwm_us)),
    }
}

/// Run trials 0..n in parallel, each handed to `reduce` as soon as it ends (its series freed
/// then); the results in trial order, so they do not depend on the thread count. More than
/// [`crate::experiments::MAX_TRIALS`] is an error; a failing trial's error names it.
pub fn map_trials<T: Send>(
    sc: &Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    trials: u64,
    opts: RunOptions,
    progress: &(dyn Fn() + Sync),
    reduce: &(dyn Fn(RunOutput) -> T + Sync),
) -> Result<Vec<T>, RunError> {
    // one runner for every Monte Carlo: the streamed one, stopped at the first failing trial
    let mut out = Vec::new();
    let mut failed = None;
    crate::experiments::for_each_trial(
        sc,
        vehicle,
        designed,
        trials,
        opts,
        progress,
        reduce,
        &mut |r| match r {
            Ok(v) if failed.is_none() => out.push(v),
            Ok(_) => {}
            Err(e) => {
                failed.get_or_insert(e);
            }
        },
    )?;
    failed.map_or(Ok(out), Err)
}

/// [`map_trials`] reduced to [`TrialStats`] (series recorded for the peak PWM, then freed).
pub fn run_stats(
    sc: &Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    trials: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TrialStats>, RunError> {
    map_trials(
        sc,
        vehicle,
        designed,
        trials,
        RunOptions { record: true },
        progress,
        &|r| trial_stats(sc, &r),
    )
}
