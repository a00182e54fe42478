//! Sensor noise at rest, paper section II-C: the gyro's and the accelerometer's
//! white-noise spectral power per axis (gyro 0.245, 0.301, 0.196 (°/s)²/Hz and
//! accelerometer 0.0932, 0.0885, 0.0302 (m/s²)²/Hz with the motors on), the
//! compass heading's (0.125 deg²/Hz), and whether a constant bias is present
//! ("there is no bias affecting the measurements", of the accelerometer).
//!
//! Per channel:
//!
//! - **PSD** by Welch's method: Hann-windowed segments (50 % overlap, each
//!   segment's mean removed), radix-2 FFT ([`crate::fft`]). The number reported
//!   is the white level `N` in the convention of docs/conventions.md, *white noise at rate fs
//!   has variance N · fs*: the two-sided density, averaged over the band
//!   (bins 2 … L/2 − 1, away from the detrended DC bin and from Nyquist).
//!   scipy's `welch(..., return_onesided=True)` gives `2 N`.
//! - **Allan deviation** (overlapping), on a log grid of cluster times τ. The
//!   white-noise coefficient (angle / velocity random walk) is the −1/2-slope
//!   line read at τ = 1 s, `σ(τ) = N_w / √τ`, so `N_w² = N` for white noise;
//!   bias instability is the flat minimum / 0.664; rate random walk is the
//!   +1/2-slope line read at τ = 3 s, `σ(τ) = K √(τ/3)` (IEEE Std 952).
//! - **Bias check**: the mean against its standard error from batch means
//!   (robust to correlated noise), against zero for the gyro and `(0, 0, −g0)`
//!   (specific force, level) for the accelerometer. A tilted bench shows as an
//!   x/y accelerometer bias.
//!
//! - **Heading** (when `mag_x`, `mag_y` are present): ψ = atan2(−mag_y, mag_x),
//!   paper eq. (10), unwrapped, in degrees. A hard-iron bias `b` scales the
//!   heading noise by about |N| / |N + b| (the paper's default bias: −4 % in the PSD);
//!   it cannot be removed from a record at one heading.
//!
//! Units: input in SI as hoverlab's CSV schema (`gyr_*` rad/s, `acc_*` m/s²,
//! `mag_*` any unit); results in the paper's units (gyro in °/s, heading in °).

use crate::error::{IdentifyError, Result, check_columns};
use crate::fft::fft;
use crate::fragment::{toml_array, toml_float};
use crate::table::Table;
use hoverlab_model::Vehicle;
use nalgebra::Complex;
use serde::Serialize;
use std::collections::BTreeMap;

/// Gyro columns (rad/s) (paper section II-C).
pub const GYRO_COLUMNS: [&str; 3] = ["gyr_x", "gyr_y", "gyr_z"];
/// Accelerometer columns (m/s², specific force) (paper section II-C).
pub const ACC_COLUMNS: [&str; 3] = ["acc_x", "acc_y", "acc_z"];
/// Magnetometer columns (any unit); `mag_x`, `mag_y` also give the compass heading (paper section II-C).
pub const MAG_COLUMNS: [&str; 3] = ["mag_x", "mag_y", "mag_z"];
/// Name of the derived heading channel ψ = atan2(−mag_y, mag_x) (paper eq. 10), in degrees.
pub const HEADING: &str = "heading";
/// Fewest samples for a PSD and an Allan curve (paper section II-C).
pub const MIN_SAMPLES: usize = 64;
/// Fewest independent clusters at the longest Allan τ (fewer gives a ±30 % estimate and worse) (paper section II-C).
pub const ALLAN_MIN_CLUSTERS: usize = 9;
/// A sampling interval further than this fraction from the median is a gap or a (paper section II-C)
/// duplicate: Welch and Allan need a constant rate.
pub const MAX_DT_DEVIATION: f64 = 0.5;
/// Allan log-log slope window around −1/2 (white noise) and +1/2 (rate random walk) (paper section II-C).
pub const SLOPE_TOLERANCE: f64 = 0.15;
/// The Allan minimum divided by this is the bias instability (IEEE Std 952: 0.664 = sqrt(2 ln 2 / π)) (paper section II-C).
pub const BIAS_INSTABILITY_FACTOR: f64 = 0.664;
/// Batches for the standard error of the mean (paper section II-C).
pub const BIAS_BATCHES: usize = 20;
/// A mean further than this many standard errors from the expected value is a bias (paper section II-C).
pub const BIAS_SIGMAS: f64 = 3.0;

/// IMU samples at rest (the paper's noise measurements, motors on or off) (paper section II-C).
#[derive(Clone, Debug, Default)]
pub struct NoiseData {
    /// Time (s).
    pub t_s: Vec<f64>,
    /// `(column name, samples in SI)` of every sensor column present.
    pub channels: Vec<(String, Vec<f64>)>,
    /// File line of each sample.
    pub lines: Vec<usize>,
}

impl NoiseData {
    /// The columns read from a CSV file (paper section II-C).
    pub const COLUMNS: &'static str = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z[,mag_x,mag_y,mag_z]";

    /// Read `t_s` and every `gyr_*`, `acc_*`, `mag_*` column present (by name; at least one) (paper section II-C).
    pub fn from_csv(text: &str) -> Result<Self> {
        let table = Table::parse(text, Self::COLUMNS)?;
        let t_s = table.column("t_s")?;
        let mut channels = Vec::new();
        for name in GYRO_COLUMNS.iter().chain(&ACC_COLUMNS).chain(&MAG_COLUMNS) {
            if table.has_column(name) {
                channels.push((name.to_string(), table.column(name)?));
            }
        }
        if channels.is_empty() {
            return Err(IdentifyError::MissingColumn {
                column: "gyr_x (or any of gyr_*, acc_*, mag_*)".into(),
                header: table.header().join(","),
            });
        }
        Ok(NoiseData {
            t_s,
            channels,
            lines: table.lines(),
        })
    }

    /// The samples as CSV: `t_s` then the channels, in SI (hoverlab's CSV schema) (paper section II-C).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t_s");
        for (name, _) in &self.channels {
            s.push(',');
            s.push_str(name);
        }
        s.push('\n');
        for k in 0..self.t_s.len() {
            s.push_str(&self.t_s[k].to_string());
            for (_, x) in &self.channels {
                s.push(',');
                s.push_str(&x[k].to_string());
            }
            s.push('\n');
        }
        s
    }

    /// The samples of channel `name`, if present (paper section II-C).
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels.iter().find(|c| c.0 == name).map(|c| c.1.as_slice())
    }
}

/// Tuning of [`analyze_noise`] (paper section II-C).
#[derive(Clone, Copy, Debug)]
pub struct NoiseOptions {
    /// Welch segment length (samples, a power of two; shortened for short records). Default 256.
    pub segment_len: usize,
    /// Allan cluster times per decade. Default 10.
    pub allan_points_per_decade: usize,
    /// Gravity (m/s²) for the accelerometer's expected mean `(0, 0, −g0)`.
    pub g0_m_s2: f64,
}

impl Default for NoiseOptions {
    fn default() -> Self {
        NoiseOptions {
            segment_len: 256,
            allan_points_per_decade: 10,
            g0_m_s2: 9.81,
        }
    }
}

/// A Welch PSD estimate (paper section II-C).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Psd {
    /// Frequencies 0 … fs/2 (Hz).
    pub freq_hz: Vec<f64>,
    /// One-sided density (unit²/Hz), as scipy's `welch` default; twice the `N` of docs/conventions.md.
    pub one_sided: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

impl Psd {
    /// The white level `N` (unit²/Hz) with `variance = N · fs`: half the (paper section II-C)
    /// one-sided density averaged over bins 2 … L/2 − 1.
    pub fn white_level(&self) -> f64 {
        let n = self.one_sided.len();
        let band = &self.one_sided[2.min(n - 1)..(n - 1).max(3).min(n)];
        band.iter().sum::<f64>() / band.len() as f64 / 2.0
    }
}

/// Welch's PSD of `x` sampled at `fs` with Hann segments of `segment_len` (paper section II-C)
/// (a power of two ≤ `x.len()`), 50 % overlap, segment means removed.
///
/// # Example
/// ```
/// // a sine of amplitude 1 at 10 Hz has power 1/2 in its peak
/// let fs = 100.0;
/// let x: Vec<f64> = (0..4096).map(|k| (2.0 * std::f64::consts::PI * 10.0 * k as f64 / fs).sin()).collect();
/// let p = hoverlab_identify::noise::welch(&x, fs, 256).unwrap();
/// let df = p.freq_hz[1];
/// let power: f64 = p.one_sided.iter().map(|d| d * df).sum();
/// assert!((power - 0.5).abs() < 0.01);
/// ```
pub fn welch(x: &[f64], fs: f64, segment_len: usize) -> Result<Psd> {
    if !segment_len.is_power_of_two() || segment_len < 8 || segment_len > x.len() {
        return Err(IdentifyError::BadData(format!(
            "Welch segment length {segment_len} must be a power of two between 8 and the record length {}",
            x.len()
        )));
    }
    let l = segment_len;
    let window: Vec<f64> = (0..l)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / l as f64).cos())
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let mut acc = vec![0.0; l / 2 + 1];
    let mut segments = 0;
    let mut buf = vec![Complex::new(0.0, 0.0); l];
    let mut start = 0;
    while start + l <= x.len() {
        let seg = &x[start..start + l];
        let mean = seg.iter().sum::<f64>() / l as f64;
        for k in 0..l {
            buf[k] = Complex::new((seg[k] - mean) * window[k], 0.0);
        }
        fft(&mut buf).map_err(|e| IdentifyError::BadData(e.to_string()))?;
        for (k, a) in acc.iter_mut().enumerate() {
            *a += buf[k].norm_sqr();
        }
        segments += 1;
        start += l / 2;
    }
    let scale = 1.0 / (fs * w2 * segments as f64);
    let one_sided = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            if k == 0 || k == l / 2 {
                a * scale
            } else {
                2.0 * a * scale
            }
        })
        .collect();
    Ok(Psd {
        freq_hz: (0..=l / 2).map(|k| k as f64 * fs / l as f64).collect(),
        one_sided,
        segments,
    })
}

/// An overlapping Allan deviation curve (paper section II-C).
#[derive(Clone, Debug, Default, Serialize)]
pub struct AllanCurve {
    /// Cluster times τ (s).
    pub tau_s: Vec<f64>,
    /// Allan deviation σ(τ) (unit of the signal).
    pub adev: Vec<f64>,
    /// Independent clusters N/m at each τ (the estimate's relative error ≈ 1/sqrt(2 (N/m − 1))).
    pub clusters: Vec<f64>,
}

/// Overlapping Allan deviation of `x` sampled at `fs`, on a log grid of (paper section II-C)
/// `points_per_decade` cluster sizes m = 1 … N / [`ALLAN_MIN_CLUSTERS`]:
///
/// ```text
/// θ_k = τ0 Σ_{i<k} x_i,   σ²(m τ0) = Σ_k (θ_{k+2m} − 2 θ_{k+m} + θ_k)² / (2 (m τ0)² (N + 1 − 2m))
/// ```
///
/// # Example
/// ```
/// // alternating ±1: at τ = τ0 the Allan variance is ((1 − (−1))²)/2 = 2
/// let x: Vec<f64> = (0..1000).map(|k| if k % 2 == 0 { 1.0 } else { -1.0 }).collect();
/// let a = hoverlab_identify::noise::allan_deviation(&x, 1.0, 10);
/// assert!((a.adev[0] - 2f64.sqrt()).abs() < 1e-12);
/// ```
pub fn allan_deviation(x: &[f64], fs: f64, points_per_decade: usize) -> AllanCurve {
    let n = x.len();
    let tau0 = 1.0 / fs;
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    let mut theta = Vec::with_capacity(n + 1);
    theta.push(0.0);
    for v in x {
        let last = *theta.last().unwrap_or(&0.0);
        theta.push(last + (v - mean) * tau0);
    }
    let m_max = n / ALLAN_MIN_CLUSTERS;
    let mut ms: Vec<usize> = Vec::new();
    let mut j = 0;
    loop {
        let m = 10f64.powf(j as f64 / points_per_decade.max(1) as f64).round() as usize;
        if m > m_max {
            break;
        }
        if ms.last() != Some(&m) {
            ms.push(m);
        }
        j += 1;
    }
    let mut curve = AllanCurve::default();
    for m in ms {
        let terms = n + 1 - 2 * m;
        let sum: f64 = (0..terms)
            .map(|k| (theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k]).powi(2))
            .sum();
        let tau = m as f64 * tau0;
        curve.tau_s.push(tau);
        curve.adev.push((sum / (2.0 * tau * tau * terms as f64)).sqrt());
        curve.clusters.push(n as f64 / m as f64);
    }
    curve
}

/// The noise terms read off an Allan curve (IEEE Std 952 slopes) (paper section II-C).
#[derive(Clone, Debug, Serialize)]
pub struct AllanSummary {
    /// White-noise coefficient N_w: the −1/2 line at τ = 1 s (unit/√Hz); `N_w²` ≈ the PSD `N`.
    pub white_noise: Option<f64>,
    /// Bias instability: the curve's minimum / 0.664 (unit).
    pub bias_instability: Option<f64>,
    /// τ of the minimum (s).
    pub bias_instability_tau_s: Option<f64>,
    /// True when the minimum is the longest τ: the curve is still falling, the value is an upper bound.
    pub bias_instability_is_bound: bool,
    /// Rate random walk K: the +1/2 line at τ = 3 s (unit·√Hz, i.e. unit/√s); `None` when the curve never rises.
    pub random_walk: Option<f64>,
}

/// Log-log slope at each point: least-squares line through the point and two neighbours each side.
fn log_slopes(c: &AllanCurve) -> Vec<f64> {
    let lx: Vec<f64> = c.tau_s.iter().map(|t| t.ln()).collect();
    let ly: Vec<f64> = c.adev.iter().map(|s| s.max(f64::MIN_POSITIVE).ln()).collect();
    let n = lx.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 3).min(n));
            let k = (b - a) as f64;
            let mx = lx[a..b].iter().sum::<f64>() / k;
            let my = ly[a..b].iter().sum::<f64>() / k;
            let sxx: f64 = lx[a..b].iter().map(|x| (x - mx).powi(2)).sum();
            let sxy: f64 = (a..b).map(|j| (lx[j] - mx) * (ly[j] - my)).sum();
            if sxx > 0.0 { sxy / sxx } else { 0.0 }
        })
        .collect()
}

impl AllanSummary {
    /// Read white noise, bias instability and rate random walk off `curve` (paper section II-C).
    pub fn from_curve(curve: &AllanCurve) -> AllanSummary {
        let n = curve.tau_s.len();
        if n == 0 {
            return AllanSummary {
                white_noise: None,
                bias_instability: None,
                bias_instability_tau_s: None,
                bias_instability_is_bound: false,
                random_walk: None,
            };
        }
        let slopes = log_slopes(curve);
        let i_min = (0..n)
            .min_by(|&a, &b| curve.adev[a].total_cmp(&curve.adev[b]))
            .unwrap_or(0);
        // White noise: points left of the minimum on the −1/2 slope, weighted by
        // their cluster count (the estimate's inverse variance), ln N = ln σ + ½ ln τ.
        let fit_line = |idx: &[usize], at: &dyn Fn(usize) -> f64| -> Option<f64> {
            let w: f64 = idx.iter().map(|&i| curve.clusters[i]).sum();
            (!idx.is_empty()).then(|| (idx.iter().map(|&i| curve.clusters[i] * at(i)).sum::<f64>() / w).exp())
        };
        let white_at = |i: usize| curve.adev[i].ln() + 0.5 * curve.tau_s[i].ln();
        let white_idx: Vec<usize> = (0..=i_min)
            .filter(|&i| (slopes[i] + 0.5).abs() <= SLOPE_TOLERANCE)
            .collect();
        let white_noise = fit_line(&white_idx, &white_at).or_else(|| {
            (0..=i_min)
                .min_by(|&a, &b| (slopes[a] + 0.5).abs().total_cmp(&(slopes[b] + 0.5).abs()))
                .filter(|&i| slopes[i] < 0.0)
                .map(|i| white_at(i).exp())
        });
        let rrw_at = |i: usize| curve.adev[i].ln() - 0.5 * (curve.tau_s[i] / 3.0).ln();
        let rrw_idx: Vec<usize> = (i_min + 1..n)
            .filter(|&i| (slopes[i] - 0.5).abs() <= SLOPE_TOLERANCE)
            .collect();
        AllanSummary {
            white_noise,
            bias_instability: Some(curve.adev[i_min] / BIAS_INSTABILITY_FACTOR),
            bias_instability_tau_s: Some(curve.tau_s[i_min]),
            bias_instability_is_bound: i_min == n - 1,
            random_walk: fit_line(&rrw_idx, &rrw_at),
        }
    }
}

/// The mean of a channel against its expected value (paper: "no bias affecting the measurements") (paper section II-C).
#[derive(Clone, Debug, Serialize)]
pub struct BiasCheck {
    /// Mean (unit of the channel).
    pub mean: f64,
    /// Expected mean at rest (0 for the gyro, (0, 0, −g0) for the accelerometer); `None` for the compass.
    pub expected: Option<f64>,
    /// Standard deviation of the samples.
    pub std: f64,
    /// Standard error of the mean from [`BIAS_BATCHES`] batch means (robust to correlated noise).
    pub std_error: f64,
    /// Standard error assuming white samples, std / √n.
    pub std_error_white: f64,
    /// True when |mean − expected| > [`BIAS_SIGMAS`] standard errors.
    pub significant: bool,
}

fn bias_check(x: &[f64], expected: Option<f64>) -> BiasCheck {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    let b = BIAS_BATCHES.min(n / 8).max(2);
    let size = n / b;
    let means: Vec<f64> = (0..b)
        .map(|k| x[k * size..(k + 1) * size].iter().sum::<f64>() / size as f64)
        .collect();
    let mm = means.iter().sum::<f64>() / b as f64;
    let var_means = means.iter().map(|m| (m - mm).powi(2)).sum::<f64>() / (b as f64 - 1.0);
    let std_error = (var_means / b as f64).sqrt();
    BiasCheck {
        mean,
        expected,
        std,
        std_error,
        std_error_white: std / (n as f64).sqrt(),
        significant: expected.is_some_and(|e| (mean - e).abs() > BIAS_SIGMAS * std_error),
    }
}

/// Units of one channel's results (paper section II-C).
#[derive(Clone, Debug, Serialize)]
pub struct ChannelUnits {
    /// Unit of the PSD `N`.
    pub psd: &'static str,
    /// Unit of the white-noise coefficient.
    pub white_noise: &'static str,
    /// Unit of the bias instability and of the mean.
    pub bias_instability: &'static str,
    /// Unit of the rate random walk.
    pub random_walk: &'static str,
}

fn units(name: &str) -> ChannelUnits {
    if name.starts_with("gyr") {
        ChannelUnits {
            psd: "(deg/s)^2/Hz",
            white_noise: "(deg/s)/sqrt(Hz)",
            bias_instability: "deg/s",
            random_walk: "(deg/s)/sqrt(s)",
        }
    } else if name.starts_with("acc") {
        ChannelUnits {
            psd: "(m/s^2)^2/Hz",
            white_noise: "(m/s^2)/sqrt(Hz)",
            bias_instability: "m/s^2",
            random_walk: "(m/s^2)/sqrt(s)",
        }
    } else if name == HEADING {
        ChannelUnits {
            psd: "deg^2/Hz",
            white_noise: "deg/sqrt(Hz)",
            bias_instability: "deg",
            random_walk: "deg/sqrt(s)",
        }
    } else {
        ChannelUnits {
            psd: "unit^2/Hz",
            white_noise: "unit/sqrt(Hz)",
            bias_instability: "unit",
            random_walk: "unit/sqrt(s)",
        }
    }
}

/// The PSD and Allan curves of one channel (for plots) (paper section II-C).
#[derive(Clone, Debug)]
pub struct ChannelCurves {
    /// Channel name (`gyr_x`, …, `heading`).
    pub name: String,
    /// Welch PSD, in the paper's units.
    pub psd: Psd,
    /// Allan deviation, in the paper's units.
    pub allan: AllanCurve,
}

/// Everything [`analyze_noise`] finds (paper section II-C).
#[derive(Clone, Debug, Serialize)]
pub struct NoiseReport {
    /// Sample rate fs = 1 / median Δt (Hz).
    pub sample_rate_hz: f64,
    /// Record length (s).
    pub duration_s: f64,
    /// Samples.
    pub n_samples: usize,
    /// Welch segment length used (samples).
    pub segment_len: usize,
    /// White-noise PSD `N` per channel (variance = N · fs): gyro (°/s)²/Hz,
    /// accelerometer (m/s²)²/Hz, heading deg²/Hz.
    pub psd: BTreeMap<String, f64>,
    /// Allan noise terms per channel.
    pub allan: BTreeMap<String, AllanSummary>,
    /// Constant-bias check per channel.
    pub bias: BTreeMap<String, BiasCheck>,
    /// Units of each channel's numbers.
    pub units: BTreeMap<String, ChannelUnits>,
    /// PSD and Allan curves, for plots (not serialized).
    #[serde(skip)]
    pub curves: Vec<ChannelCurves>,
}

impl NoiseReport {
    fn axes(&self, names: [&str; 3]) -> Option<[Option<f64>; 3]> {
        let v = names.map(|n| self.psd.get(n).copied());
        v.iter().any(Option::is_some).then_some(v)
    }

    /// Write the identified PSDs (and, when every gyro axis shows a +1/2 (paper section II-C)
    /// slope, the bias random walk) into a vehicle; absent channels keep their values.
    pub fn apply(&self, vehicle: &mut Vehicle) {
        if let Some(g) = self.axes(GYRO_COLUMNS) {
            for (i, x) in g.iter().enumerate() {
                if let Some(x) = x {
                    vehicle.gyro.noise_psd_deg2_s2_hz[i] = *x;
                }
            }
        }
        if let Some(rw) = self.gyro_random_walk() {
            vehicle.gyro.bias_random_walk_deg_s_sqrt_s = rw;
        }
        if let Some(a) = self.axes(ACC_COLUMNS) {
            for (i, x) in a.iter().enumerate() {
                if let Some(x) = x {
                    vehicle.accelerometer.noise_psd_m2_s4_hz[i] = *x;
                }
            }
        }
        if let Some(h) = self.psd.get(HEADING) {
            vehicle.compass.heading_noise_psd_deg2_hz = *h;
        }
    }

    /// Mean gyro rate random walk ((°/s)/√s) when all three axes have one (paper section II-C).
    pub fn gyro_random_walk(&self) -> Option<f64> {
        let k: Option<Vec<f64>> = GYRO_COLUMNS
            .iter()
            .map(|n| self.allan.get(*n).and_then(|a| a.random_walk))
            .collect();
        k.map(|k| k.iter().sum::<f64>() / 3.0)
    }

    /// The `[gyro]`, `[accelerometer]`, `[compass]` fragment (paper section II-C
    /// field names) for the channels present; missing axes keep `base`'s values.
    pub fn toml_fragment(&self, base: &Vehicle) -> String {
        let mut v = base.clone();
        self.apply(&mut v);
        let mut out = format!(
            "# sensor noise, paper section II-C: white-noise PSD N (variance = N * fs), {} s at {} Hz\n",
            toml_float(self.duration_s),
            toml_float(self.sample_rate_hz)
        );
        let missing = |names: [&str; 3]| -> String {
            let m: Vec<&str> = names.iter().copied().filter(|n| !self.psd.contains_key(*n)).collect();
            if m.is_empty() {
                String::new()
            } else {
                format!("# {} not in the data: kept from the vehicle file\n", m.join(", "))
            }
        };
        if self.axes(GYRO_COLUMNS).is_some() {
            out.push_str(&format!(
                "[gyro]\n{}noise_psd_deg2_s2_hz = {}\n",
                missing(GYRO_COLUMNS),
                toml_array(&v.gyro.noise_psd_deg2_s2_hz)
            ));
            match self.gyro_random_walk() {
                Some(k) => out.push_str(&format!(
                    "bias_random_walk_deg_s_sqrt_s = {}  # Allan +1/2 slope at tau = 3 s, mean of the axes\n",
                    toml_float(k)
                )),
                None => out.push_str("# bias_random_walk_deg_s_sqrt_s not set: no +1/2 Allan slope on every axis\n"),
            }
        }
        if self.axes(ACC_COLUMNS).is_some() {
            out.push_str(&format!(
                "[accelerometer]\n{}noise_psd_m2_s4_hz = {}\n",
                missing(ACC_COLUMNS),
                toml_array(&v.accelerometer.noise_psd_m2_s4_hz)
            ));
        }
        if self.psd.contains_key(HEADING) {
            out.push_str(&format!(
                "[compass]\nheading_noise_psd_deg2_hz = {}  # heading atan2(-mag_y, mag_x), eq. (10)\n",
                toml_float(v.compass.heading_noise_psd_deg2_hz)
            ));
        }
        out
    }
}

fn sample_rate(data: &NoiseData) -> Result<f64> {
    let t = &data.t_s;
    for k in 1..t.len() {
        if t[k] <= t[k - 1] {
            return Err(IdentifyError::BadData(format!(
                "line {}: time {} s does not increase (previous line {} s)",
                data.lines[k],
                t[k],
                t[k - 1]
            )));
        }
    }
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_by(f64::total_cmp);
    let median = dt[dt.len() / 2];
    for k in 1..t.len() {
        let d = t[k] - t[k - 1];
        if (d - median).abs() > MAX_DT_DEVIATION * median {
            return Err(IdentifyError::BadData(format!(
                "line {}: sampling interval {d} s, the median is {median} s: the PSD and Allan deviation need a \
                 constant rate (a gap or a duplicated sample?)",
                data.lines[k]
            )));
        }
    }
    Ok(1.0 / median)
}

/// The noise PSD, Allan terms and bias check of every channel of `data`
/// (paper section II-C), in the paper's units.
///
/// Refuses: fewer than [`MIN_SAMPLES`] samples, time that does not increase or
/// has gaps (naming the line), and a constant channel (a stuck sensor or an
/// unconnected column).
pub fn analyze_noise(data: &NoiseData, options: &NoiseOptions) -> Result<NoiseReport> {
    let mut columns: Vec<(&str, &[f64])> = vec![("t_s", &data.t_s)];
    columns.extend(data.channels.iter().map(|(n, v)| (n.as_str(), v.as_slice())));
    check_columns(&columns, &data.lines)?;
    if data.channels.is_empty() {
        return Err(IdentifyError::BadData(
            "no sensor channel (gyr_*, acc_*, mag_*) in the data".into(),
        ));
    }
    let n = data.t_s.len();
    if n < MIN_SAMPLES {
        return Err(IdentifyError::TooFewPoints {
            what: "noise PSD and Allan deviation".into(),
            need: MIN_SAMPLES,
            got: n,
        });
    }
    let fs = sample_rate(data)?;
    let mut seg = options.segment_len.clamp(8, 1 << 24).next_power_of_two();
    while seg > n / 2 {
        seg /= 2;
    }
    let mut report = NoiseReport {
        sample_rate_hz: fs,
        duration_s: n as f64 / fs,
        n_samples: n,
        segment_len: seg,
        psd: BTreeMap::new(),
        allan: BTreeMap::new(),
        bias: BTreeMap::new(),
        units: BTreeMap::new(),
        curves: Vec::new(),
    };
    let mut channels: Vec<(String, Vec<f64>, Option<f64>)> = Vec::new();
    for (name, x) in &data.channels {
        let (values, expected) = if name.starts_with("gyr") {
            (x.iter().map(|v| v.to_degrees()).collect(), Some(0.0))
        } else if name.starts_with("acc") {
            (x.clone(), Some(if name == "acc_z" { -options.g0_m_s2 } else { 0.0 }))
        } else {
            (x.clone(), None)
        };
        channels.push((name.clone(), values, expected));
    }
    if let (Some(mx), Some(my)) = (data.channel("mag_x"), data.channel("mag_y")) {
        let mut heading: Vec<f64> = mx.iter().zip(my).map(|(x, y)| (-y).atan2(*x).to_degrees()).collect();
        for k in 1..heading.len() {
            // unwrap: keep consecutive headings within 180°
            let d = heading[k] - heading[k - 1];
            heading[k] -= 360.0 * (d / 360.0).round();
        }
        channels.push((HEADING.to_string(), heading, None));
    }
    for (name, x, expected) in channels {
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
        if lo == hi {
            return Err(IdentifyError::BadData(format!(
                "column `{name}` is constant ({lo}) on every line: no noise to measure (stuck sensor?)"
            )));
        }
        let psd = welch(&x, fs, seg)?;
        let allan = allan_deviation(&x, fs, options.allan_points_per_decade);
        report.psd.insert(name.clone(), psd.white_level());
        report.allan.insert(name.clone(), AllanSummary::from_curve(&allan));
        report.bias.insert(name.clone(), bias_check(&x, expected));
        report.units.insert(name.clone(), units(&name));
        report.curves.push(ChannelCurves { name, psd, allan });
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic white-ish sequence (xorshift), uniform in [−√3, √3]: variance 1.
    fn white(n: usize, mut s: u64) -> Vec<f64> {
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                ((s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 3f64.sqrt()
            })
            .collect()
    }

    #[test]
    fn white_noise_psd_and_allan_match_the_variance() {
        let fs = 100.0;
        let x = white(50_000, 7);
        let p = welch(&x, fs, 256).unwrap();
        // variance 1 at 100 Hz: N = 1/fs = 0.01
        assert!((p.white_level() / 0.01 - 1.0).abs() < 0.03, "{}", p.white_level());
        let a = AllanSummary::from_curve(&allan_deviation(&x, fs, 10));
        assert!((a.white_noise.unwrap() / 0.1 - 1.0).abs() < 0.03, "{a:?}");
        assert!(a.random_walk.is_none(), "{a:?}");
    }

    #[test]
    fn refuses_short_gapped_and_constant_records() {
        let mk = |n: usize| NoiseData {
            t_s: (0..n).map(|k| k as f64 * 0.01).collect(),
            channels: vec![("gyr_x".into(), white(n, 3))],
            lines: (2..n + 2).collect(),
        };
        let e = analyze_noise(&mk(10), &NoiseOptions::default()).unwrap_err();
        assert!(matches!(e, IdentifyError::TooFewPoints { got: 10, .. }));
        let mut d = mk(500);
        d.t_s[100] += 0.008;
        let e = analyze_noise(&d, &NoiseOptions::default()).unwrap_err().to_string();
        assert!(e.contains("line 102"), "{e}");
        let mut d = mk(500);
        d.channels[0].1 = vec![0.25; 500];
        let e = analyze_noise(&d, &NoiseOptions::default()).unwrap_err().to_string();
        assert!(e.contains("gyr_x") && e.contains("constant"), "{e}");
    }
}
