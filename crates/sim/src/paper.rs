//! `hoverlab paper`: every experiment of the paper over `seeds` trials, reduced to
//! the numbers of its tables (with mean ± std over seeds) and the runs of trial 0
//! for the figures.

use crate::analysis::{PlantAnalysis, analyze};
use crate::closed_loop::{RunError, RunOptions, RunOutput};
use crate::design::{DesignError, Designed};
use crate::experiments::{self, HeldResult, euler_error_stats_deg, fig15_settling_time_s, held_still};
use crate::metrics::{ErrorStats, OverSeeds};
use crate::outcome::Outcome;
use hoverlab_design::paper::{ControllerConfig, DesignPlant};
use hoverlab_flight::estimators::FilterKind;
use hoverlab_model::Vehicle;
use serde::Serialize;
use std::collections::BTreeMap;

/// One angle's statistics, averaged over seeds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct AngleStats {
    /// mean error (deg), mean over seeds
    pub mean_deg: f64,
    /// error standard deviation (deg), mean over seeds
    pub std_deg: f64,
    /// mean absolute error (deg), mean over seeds
    pub mae_deg: f64,
    /// standard deviation over seeds of the three numbers above
    pub seed_std: SeedStd,
}

/// Standard deviation over seeds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SeedStd {
    /// of the mean error (deg)
    pub mean_deg: f64,
    /// of the error std (deg)
    pub std_deg: f64,
    /// of the mean absolute error (deg)
    pub mae_deg: f64,
}

/// Roll, pitch, yaw statistics of one estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EulerTable {
    /// φ
    pub roll: AngleStats,
    /// θ
    pub pitch: AngleStats,
    /// ψ
    pub yaw: AngleStats,
}

fn reduce(per_seed: &[[ErrorStats; 3]]) -> EulerTable {
    let one = |k: usize| {
        let m: Vec<f64> = per_seed.iter().map(|s| s[k].mean).collect();
        let s: Vec<f64> = per_seed.iter().map(|s| s[k].std).collect();
        let a: Vec<f64> = per_seed.iter().map(|s| s[k].mae).collect();
        let (m, s, a) = (OverSeeds::of(&m), OverSeeds::of(&s), OverSeeds::of(&a));
        AngleStats {
            mean_deg: m.mean,
            std_deg: s.mean,
            mae_deg: a.mean,
            seed_std: SeedStd {
                mean_deg: m.std,
                std_deg: s.std,
                mae_deg: a.std,
            },
        }
    };
    EulerTable {
        roll: one(0),
        pitch: one(1),
        yaw: one(2),
    }
}

/// A held-still table row, averaged over seeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HeldRow {
    /// the attitude held (deg)
    pub true_deg: [f64; 3],
    /// mean estimate (deg), mean over seeds
    pub mean_estimate_deg: [f64; 3],
    /// error std (deg), mean over seeds
    pub std_deg: [f64; 3],
    /// std over seeds of the error std (deg)
    pub std_deg_seed_std: [f64; 3],
}

fn reduce_held(rows: &[HeldResult]) -> HeldRow {
    let k3 = |f: &dyn Fn(&HeldResult, usize) -> f64| {
        [0, 1, 2].map(|k| OverSeeds::of(&rows.iter().map(|r| f(r, k)).collect::<Vec<_>>()))
    };
    let m = k3(&|r, k| r.mean_estimate_deg[k]);
    let s = k3(&|r, k| r.error[k].std);
    HeldRow {
        true_deg: rows[0].true_deg,
        mean_estimate_deg: m.map(|o| o.mean),
        std_deg: s.map(|o| o.mean),
        std_deg_seed_std: s.map(|o| o.std),
    }
}

/// Fig. 7's closed-loop facts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig7Summary {
    /// every eigenvalue of A − B K in the open left half-plane
    pub closed_loop_stable: bool,
    /// the largest real part of the closed-loop eigenvalues
    pub max_real_eigenvalue: f64,
    /// closed-loop eigenvalues (re, im)
    pub closed_loop_eigenvalues: Vec<[f64; 2]>,
    /// final |X − X_ref|, |Y − Y_ref|, |Z − Z_ref| of trial 0 (m)
    pub final_position_error_m: [f64; 3],
    /// the same loop on the plant as flown (the motor lag of eq. 12 included), continuous:
    /// closed-loop eigenvalues (re, im)
    pub closed_loop_eigenvalues_as_flown: Vec<[f64; 2]>,
    /// the least damping ratio of those eigenvalues' oscillatory pairs
    pub min_damping_as_flown: f64,
    /// its frequency (Hz): the ringing of Fig. 7
    pub min_damping_frequency_hz_as_flown: f64,
}

/// How one trial of one experiment ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialOutcome {
    /// experiment (scenario name)
    pub experiment: String,
    /// trial number
    pub trial: u64,
    /// the outcome
    #[serde(flatten)]
    pub outcome: Outcome,
}

/// What the tables need of one trial: every trial but trial 0 is reduced to this as it ends,
/// so the job's memory does not grow with the seeds (trial 0's run is kept for the figures).
struct TrialDigest {
    outcome: TrialOutcome,
    /// `euler_error_stats_deg` of every estimator that ran and has data
    stats: Vec<(FilterKind, [ErrorStats; 3])>,
    /// the largest |ψ̂| of the linear KF (deg), when it ran
    linear_kf_max_abs_yaw_deg: Option<f64>,
    /// the largest true |ψ| (deg)
    true_max_abs_yaw_deg: f64,
    fig15_settling_time_s: Option<f64>,
    range_saturated_samples: usize,
    /// the whole run, for trial 0 only
    run0: Option<RunOutput>,
}

fn max_abs_deg(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs())).to_degrees()
}

fn digest(r: RunOutput) -> TrialDigest {
    let stats = FilterKind::ALL
        .into_iter()
        .filter_map(|k| euler_error_stats_deg(&r, k).map(|s| (k, s)))
        .collect();
    TrialDigest {
        outcome: TrialOutcome {
            experiment: r.name.clone(),
            trial: r.trial,
            outcome: r.outcome.clone(),
        },
        stats,
        linear_kf_max_abs_yaw_deg: r.filter(FilterKind::LinearKf).map(|f| max_abs_deg(&f.estimate[2])),
        true_max_abs_yaw_deg: max_abs_deg(&r.truth_euler[2]),
        fig15_settling_time_s: fig15_settling_time_s(&r),
        range_saturated_samples: r.range_saturated_samples,
        run0: (r.trial == 0).then_some(r),
    }
}

/// A trial that could not be run (its start-up calibration failed, …): named in
/// `summary.json` `failed_trials`, left out of the tables, the other trials kept.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FailedTrial {
    /// experiment (scenario name, or the held-still table)
    pub experiment: String,
    /// trial number
    pub trial: u64,
    /// why
    pub error: String,
}

fn failed_trial(experiment: &str, trial: u64, e: &RunError) -> FailedTrial {
    let error = match e {
        RunError::Trial { source, .. } => source.to_string(),
        e => e.to_string(),
    };
    FailedTrial {
        experiment: experiment.to_string(),
        trial,
        error,
    }
}

/// Every trial of one experiment, reduced as it ends ([`experiments::for_each_trial`]); a
/// failing trial goes to `failed` (named), the others are kept. Trial 0 must run (the figures
/// plot it).
fn run_digests(
    sc: &crate::scenario::Scenario,
    vehicle: &Vehicle,
    designed: &Designed,
    seeds: u64,
    opts: RunOptions,
    progress: &(dyn Fn() + Sync),
    failed: &mut Vec<FailedTrial>,
) -> Result<Vec<TrialDigest>, RunError> {
    let mut out = Vec::new();
    let mut trial = 0;
    let mut first_error = None;
    experiments::for_each_trial(sc, vehicle, designed, seeds, opts, progress, &digest, &mut |r| {
        match r {
            Ok(d) => out.push(d),
            Err(e) => {
                failed.push(failed_trial(&sc.name, trial, &e));
                if trial == 0 {
                    first_error = Some(e);
                }
            }
        }
        trial += 1;
    })?;
    match first_error {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

fn outcomes_of(runs: &[TrialDigest]) -> Vec<TrialOutcome> {
    runs.iter().map(|r| r.outcome.clone()).collect()
}

/// Per estimator, its statistics over the trials that have data for it.
fn table_of(runs: &[TrialDigest], kinds: &[FilterKind]) -> BTreeMap<String, EulerTable> {
    let mut t = BTreeMap::new();
    for &k in kinds {
        let per: Vec<[ErrorStats; 3]> = runs
            .iter()
            .filter_map(|r| r.stats.iter().find(|(kk, _)| *kk == k).map(|(_, s)| *s))
            .collect();
        if !per.is_empty() {
            t.insert(k.name().to_string(), reduce(&per));
        }
    }
    t
}

/// Trial 0's whole run.
fn take_run0(runs: &mut [TrialDigest]) -> Result<RunOutput, RunError> {
    runs.first_mut()
        .and_then(|r| r.run0.take())
        .ok_or_else(|| RunError::Unresolved("trial 0 did not run".into()))
}

/// Fig. 15's facts for one range-finder model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fig15Summary {
    /// settling time (s): `experiments::fig15_settling_time_s`, mean over the seeds that settle
    pub settling_time_s: Option<f64>,
    /// seeds whose run settled
    pub settled_seeds: usize,
    /// whether the range finder saturated (any sample, any seed)
    pub range_finder_saturated: bool,
    /// saturated samples of trial 0
    pub saturated_samples_trial0: usize,
}

/// Everything `summary.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Table III: every estimator on Fig. 7's flight
    pub table3: BTreeMap<String, EulerTable>,
    /// the largest |ψ̂| of the linear KF (deg), max over seeds
    pub linear_kf_max_abs_yaw_deg: f64,
    /// the largest true |ψ| in Fig. 7's flight (deg)
    pub true_max_abs_yaw_deg: f64,
    /// Table IV: held level
    pub table4: BTreeMap<String, HeldRow>,
    /// Table V: held level, at φ = 10°, at θ = 10°
    pub table5: BTreeMap<String, HeldRow>,
    /// Table VI: headings 0, 10, 90, 180°
    pub table6: BTreeMap<String, HeldRow>,
    /// Table VII: attitude error with estimator feedback, per feedback estimator
    pub table7: BTreeMap<String, EulerTable>,
    /// Table III again with DESIGN's noise reading (variance = PSD · fs at 100 Hz)
    pub table3_design_noise: BTreeMap<String, EulerTable>,
    /// Table VII again with DESIGN's noise reading; a feedback estimator whose loop
    /// did not end `ok` in some seed is listed in `table7_design_noise_diverged`
    pub table7_design_noise: BTreeMap<String, EulerTable>,
    /// feedback estimators whose DLQR loop did not end `ok` with DESIGN's noise
    pub table7_design_noise_diverged: Vec<String>,
    /// Fig. 7
    pub fig7: Fig7Summary,
    /// the paper's two controllers on the plant as flown (motor lag, zero-order hold at
    /// 50 Hz and 1 kHz / 250 / 100 Hz, no latency): eigenvalues, spectral radii, margins
    pub as_flown: PlantAnalysis,
    /// the same for the lag-aware design (controller file `plant = "lag"`)
    pub as_flown_lag: PlantAnalysis,
    /// Fig. 15 with the real range finder (primary) and the idealized one
    pub fig15: Fig15Summary,
    /// Fig. 15 with the paper's idealized range finder
    pub fig15_ideal: Fig15Summary,
    /// how every closed-loop trial of the paper's experiments ended (Fig. 7, Table VII,
    /// Fig. 15; the design-noise variants are in `design_noise_outcomes`)
    pub outcomes: Vec<TrialOutcome>,
    /// every entry of `outcomes` is `ok` and no trial failed to run
    pub all_ok: bool,
    /// trials that could not be run (named, with the reason), left out of the tables; the other
    /// trials' results are complete
    pub failed_trials: Vec<FailedTrial>,
    /// how the design-noise variants ended (not held to `ok`: they show what the noise does)
    pub design_noise_outcomes: Vec<TrialOutcome>,
    /// number of seeds
    pub seeds: u64,
    /// wall-clock time of the whole job (s) — the only field that varies between runs
    pub elapsed_s: f64,
}

/// The runs of trial 0 that the figures plot.
pub struct FigureRuns {
    /// Fig. 7, 8, 9, 12
    pub fig7: RunOutput,
    /// Fig. 14 with EKF and MEKF feedback
    pub table7: Vec<RunOutput>,
    /// Fig. 15 real and ideal range finder
    pub fig15: Vec<RunOutput>,
}

/// Why the paper job failed.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// design failed
    #[error(transparent)]
    Design(#[from] DesignError),
    /// a run failed
    #[error(transparent)]
    Run(#[from] RunError),
}

/// How many runs `run_paper` makes (for a progress bar).
pub fn run_count(seeds: u64) -> u64 {
    // fig7, 2 × table7, 2 × fig15, 1 + 2 + 4 held tests
    seeds * (1 + 2 + 2 + 7 + 1 + 2)
}

/// Most seeds [`run_paper`] runs. Memory does not grow with the seeds (each trial is reduced to
/// its table numbers as it ends; peak RSS ≈ 50 MB at 150 seeds), so the limit bounds the time:
/// about 0.5 s of CPU per seed, 1000 seeds ≈ 4 min on two cores.
pub const MAX_PAPER_SEEDS: u64 = 1000;

/// Run every experiment with `seeds` trials each (at most [`MAX_PAPER_SEEDS`]), the paper's design.
pub fn run_paper(
    vehicle: &Vehicle,
    seeds: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(Summary, FigureRuns), PaperError> {
    run_paper_with(vehicle, &ControllerConfig::default(), seeds, progress)
}

/// [`run_paper`] with the controllers of `config` (a controller file, `paper --controller`):
/// every closed-loop experiment and the as-flown analysis use its design; the lag-aware
/// analysis uses its weights on the lag plant.
pub fn run_paper_with(
    vehicle: &Vehicle,
    config: &ControllerConfig,
    seeds: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<(Summary, FigureRuns), PaperError> {
    let start = std::time::Instant::now();
    if seeds > MAX_PAPER_SEEDS {
        return Err(RunError::Limit(format!("{seeds} seeds asked; the limit is {MAX_PAPER_SEEDS}")).into());
    }
    let seeds = seeds.max(1);
    let fig7_sc = experiments::fig7();
    let designed = Designed::with_config(vehicle, config, fig7_sc.rates.control_hz)?;
    let rec = RunOptions { record: true };

    // Fig. 7 and Table III
    let mut failed = Vec::new();
    let mut fig7_runs = run_digests(&fig7_sc, vehicle, &designed, seeds, rec, progress, &mut failed)?;
    let mut outcomes = outcomes_of(&fig7_runs);
    let mut design_noise_outcomes = Vec::new();
    let table3 = table_of(&fig7_runs, &FilterKind::ALL);
    let linear_kf_max_abs_yaw_deg = fig7_runs
        .iter()
        .filter_map(|r| r.linear_kf_max_abs_yaw_deg)
        .fold(0.0, f64::max);
    let true_max_abs_yaw_deg = fig7_runs.iter().map(|r| r.true_max_abs_yaw_deg).fold(0.0, f64::max);
    let max_real = designed.eig12.iter().map(|e| e.0).fold(f64::NEG_INFINITY, f64::max);
    let r0 = take_run0(&mut fig7_runs)?;
    let Some(last) = r0.t.len().checked_sub(1) else {
        return Err(RunError::Unresolved(format!(
            "Fig. 7 trial 0 recorded no sample (its run ended at once: {:?})",
            r0.outcome
        ))
        .into());
    };
    let final_ref = fig7_sc.reference_at(fig7_sc.duration_s, &[0.0; 12]);
    let table7_hz = experiments::table7(FilterKind::Ekf).rates.control_hz;
    let as_flown = analyze(vehicle, config, 0.0, table7_hz)?;
    let lag_config = ControllerConfig {
        plant: DesignPlant::Lag,
        ..config.clone()
    };
    let as_flown_lag = analyze(vehicle, &lag_config, 0.0, table7_hz)?;
    let cont = as_flown
        .lqr12
        .continuous
        .clone()
        .expect("the 12-state LQR has a continuous loop");
    let fig7 = Fig7Summary {
        closed_loop_eigenvalues_as_flown: cont.eigenvalues.clone(),
        min_damping_as_flown: cont.min_damping,
        min_damping_frequency_hz_as_flown: cont.min_damping_frequency_hz,
        closed_loop_stable: max_real < 0.0 && fig7_runs.iter().all(|r| r.outcome.outcome.is_ok()),
        max_real_eigenvalue: max_real,
        closed_loop_eigenvalues: designed.eig12.iter().map(|e| [e.0, e.1]).collect(),
        final_position_error_m: [0, 1, 2].map(|k| (r0.truth_pos[k][last] - final_ref[6 + k]).abs()),
    };

    // Table III with DESIGN's noise reading
    let runs = run_digests(
        &experiments::with_design_noise(fig7_sc.clone()),
        vehicle,
        &designed,
        seeds,
        RunOptions { record: false },
        progress,
        &mut failed,
    )?;
    design_noise_outcomes.extend(outcomes_of(&runs));
    let table3_design_noise = table_of(&runs, &FilterKind::ALL);

    // Tables IV–VI
    let failed_held = std::cell::RefCell::new(Vec::new());
    let held = |euler: [f64; 3], trial_base: u64| -> Result<HeldRow, RunError> {
        let mut rows = Vec::new();
        let mut last_error = None;
        for s in 0..seeds {
            match held_still(vehicle, euler, 20.0, FilterKind::Ekf, 1, trial_base + s) {
                Ok(r) => rows.push(r),
                Err(e) => {
                    let name = format!("held-still {euler:?}");
                    failed_held.borrow_mut().push(failed_trial(&name, trial_base + s, &e));
                    last_error = Some(e);
                }
            }
            progress();
        }
        match (rows.is_empty(), last_error) {
            (true, Some(e)) => Err(e),
            _ => Ok(reduce_held(&rows)),
        }
    };
    let mut table4 = BTreeMap::new();
    table4.insert("level".to_string(), held([0.0, 0.0, 0.0], 1000)?);
    let mut table5 = BTreeMap::new();
    table5.insert("roll_10".to_string(), held([10.0, 0.0, 0.0], 2000)?);
    table5.insert("pitch_10".to_string(), held([0.0, 10.0, 0.0], 3000)?);
    let mut table6 = BTreeMap::new();
    for (i, yaw) in [0.0, 10.0, 90.0, 180.0].into_iter().enumerate() {
        table6.insert(
            format!("yaw_{}", yaw as i64),
            held([0.0, 0.0, yaw], 4000 + 1000 * i as u64)?,
        );
    }

    // Table VII, Fig. 14
    let mut table7 = BTreeMap::new();
    let mut table7_runs = Vec::new();
    for k in [FilterKind::Ekf, FilterKind::Mekf] {
        let mut runs = run_digests(
            &experiments::table7(k),
            vehicle,
            &designed,
            seeds,
            rec,
            progress,
            &mut failed,
        )?;
        outcomes.extend(outcomes_of(&runs));
        table7.append(&mut table_of(&runs, &[k]));
        table7_runs.push(take_run0(&mut runs)?);
    }

    let mut table7_design_noise = BTreeMap::new();
    let mut table7_design_noise_diverged = Vec::new();
    for k in [FilterKind::Ekf, FilterKind::Mekf] {
        let sc = experiments::with_design_noise(experiments::table7(k));
        let runs = run_digests(
            &sc,
            vehicle,
            &designed,
            seeds,
            RunOptions { record: false },
            progress,
            &mut failed,
        )?;
        design_noise_outcomes.extend(outcomes_of(&runs));
        if runs.iter().any(|r| !r.outcome.outcome.is_ok()) {
            table7_design_noise_diverged.push(k.name().to_string());
        }
        table7_design_noise.append(&mut table_of(&runs, &[k]));
    }

    // Fig. 15
    let mut fig15s = Vec::new();
    let mut fig15_runs = Vec::new();
    for ideal in [false, true] {
        let mut runs = run_digests(
            &experiments::fig15(ideal),
            vehicle,
            &designed,
            seeds,
            rec,
            progress,
            &mut failed,
        )?;
        outcomes.extend(outcomes_of(&runs));
        let times: Vec<f64> = runs.iter().filter_map(|r| r.fig15_settling_time_s).collect();
        fig15s.push(Fig15Summary {
            settling_time_s: if times.is_empty() {
                None
            } else {
                Some(OverSeeds::of(&times).mean)
            },
            settled_seeds: times.len(),
            range_finder_saturated: runs.iter().any(|r| r.range_saturated_samples > 0),
            saturated_samples_trial0: runs[0].range_saturated_samples,
        });
        fig15_runs.push(take_run0(&mut runs)?);
    }

    failed.extend(failed_held.into_inner());
    let summary = Summary {
        table3,
        linear_kf_max_abs_yaw_deg,
        true_max_abs_yaw_deg,
        table4,
        table5,
        table6,
        table7,
        table3_design_noise,
        table7_design_noise,
        table7_design_noise_diverged,
        fig7,
        fig15: fig15s[0],
        fig15_ideal: fig15s[1],
        as_flown,
        as_flown_lag,
        all_ok: outcomes.iter().all(|o| o.outcome.is_ok()) && failed.is_empty(),
        failed_trials: failed,
        outcomes,
        design_noise_outcomes,
        seeds,
        elapsed_s: start.elapsed().as_secs_f64(),
    };
    let figures = FigureRuns {
        fig7: r0,
        table7: table7_runs,
        fig15: fig15_runs,
    };
    Ok((summary, figures))
}
