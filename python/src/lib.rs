//! `hoverlab._hoverlab`: the compiled core of the `hoverlab` Python package (PyO3).
//!
//! The Python layer (`python/hoverlab/*.py`) converts its arguments to contiguous `float64`
//! arrays, checks their shapes (naming the argument), and calls these functions. Every error
//! here is a Python exception (`ValueError`, `FileNotFoundError`), never an abort.

use hoverlab_flight::estimators::FilterKind;
use hoverlab_flight::estimators::any::{AnyEstimator, FilterParams};
use hoverlab_flight::{AttitudeEstimate, AttitudeEstimator, ImuSample, MagReading};
use hoverlab_replay::evaluate::{Init, Start, Trace, run_samples, start_for};
use hoverlab_replay::io::frames::{enu_sensor_to_ned_body, ned_body_to_enu_sensor, sensor_to_body};
use hoverlab_replay::io::{Format, Frame, LoadOptions, ReferenceKind};
use hoverlab_replay::{Recording, metrics};
use nalgebra::{DMatrix, Quaternion, UnitQuaternion, Vector3};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};

/// An anyhow error as a Python exception: `FileNotFoundError` when a file is missing, else
/// `ValueError`, with the whole context chain (file, line, field) in the message.
fn py_err(e: anyhow::Error) -> PyErr {
    let not_found = e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::NotFound)
    });
    let msg = format!("{e:#}");
    if not_found {
        PyFileNotFoundError::new_err(msg)
    } else {
        PyValueError::new_err(msg)
    }
}

fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// Rows of an `(N, k)` array, checked.
fn rows<const K: usize>(a: &PyReadonlyArray2<'_, f64>, name: &str, n: Option<usize>) -> PyResult<Vec<[f64; K]>> {
    let shape = a.shape();
    if shape[1] != K || n.is_some_and(|n| shape[0] != n) {
        let want = n.map_or("N".to_string(), |n| n.to_string());
        return Err(value_err(format!(
            "{name}: expected an array of shape ({want}, {K}), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    if let Ok(flat) = a.as_slice() {
        return Ok(flat.chunks_exact(K).map(|c| std::array::from_fn(|j| c[j])).collect());
    }
    let v = a.as_array();
    Ok((0..shape[0]).map(|i| std::array::from_fn(|j| v[[i, j]])).collect())
}

fn parse_frame(frame: &str) -> PyResult<Frame> {
    match frame.to_ascii_lowercase().as_str() {
        "ned" => Ok(Frame::Ned),
        "enu" => Ok(Frame::Enu),
        _ => Err(value_err(format!("frame: expected \"ned\" or \"enu\", got {frame:?}"))),
    }
}

fn parse_filter(filter: &str) -> PyResult<FilterKind> {
    FilterKind::from_name(filter).ok_or_else(|| {
        let names: Vec<&str> = FilterKind::ALL.iter().map(|k| k.name()).collect();
        value_err(format!(
            "filter: unknown filter {filter:?}; known: {}",
            names.join(", ")
        ))
    })
}

fn parse_init(init: &str) -> PyResult<Init> {
    match init {
        "calibration" => Ok(Init::Calibration),
        "sensors" => Ok(Init::Sensors),
        "filter" => Ok(Init::Filter),
        _ => Err(value_err(format!(
            "init: expected \"calibration\", \"sensors\" or \"filter\", got {init:?}"
        ))),
    }
}

/// The filter parameters from the JSON of a Python dict: every filter's sections
/// (`{"mekf": {...}}`, as the TOML file) or the chosen filter's section alone.
fn parse_params(kind: FilterKind, json: Option<&str>) -> PyResult<FilterParams<f64>> {
    let Some(json) = json else {
        return Ok(FilterParams::default());
    };
    let v: serde_json::Value = serde_json::from_str(json).map_err(|e| value_err(format!("params: {e}")))?;
    let names: Vec<&str> = FilterKind::ALL.iter().map(|k| k.name()).collect();
    let whole = v
        .as_object()
        .is_some_and(|m| !m.is_empty() && m.keys().all(|k| names.contains(&k.as_str())));
    let v = if whole {
        v
    } else {
        serde_json::json!({ kind.name(): v })
    };
    serde_json::from_value(v).map_err(|e| value_err(format!("params: {e} (the TOML names of [{}])", kind.name())))
}

/// The samples of the arrays, in the project's convention.
fn samples(
    gyr: &PyReadonlyArray2<'_, f64>,
    acc: &PyReadonlyArray2<'_, f64>,
    mag: Option<&PyReadonlyArray2<'_, f64>>,
    dt: &[f64],
    frame: Frame,
) -> PyResult<Vec<ImuSample<f64>>> {
    let g = rows::<3>(gyr, "gyr", None)?;
    let n = g.len();
    let a = rows::<3>(acc, "acc", Some(n))?;
    let m = mag.map(|m| rows::<3>(m, "mag", Some(n))).transpose()?;
    if dt.len() != n {
        return Err(value_err(format!(
            "dt: expected a number or {n} steps, got {}",
            dt.len()
        )));
    }
    if let Some(i) = dt.iter().position(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(value_err(format!(
            "dt: step {i} is {}, expected a finite time > 0 (s)",
            dt[i]
        )));
    }
    let conv = |v: [f64; 3]| {
        let v = Vector3::from(v);
        if frame == Frame::Enu { sensor_to_body(v) } else { v }
    };
    Ok((0..n)
        .map(|i| {
            let s = ImuSample::new(dt[i], conv(g[i]), conv(a[i]));
            match &m {
                Some(m) => s.with_mag(MagReading::Mag3(conv(m[i]))),
                None => s,
            }
        })
        .collect())
}

/// The attitude in the caller's frame.
fn out_quat(q: &UnitQuaternion<f64>, frame: Frame) -> UnitQuaternion<f64> {
    let q = if frame == Frame::Enu {
        ned_body_to_enu_sensor(q)
    } else {
        *q
    };
    // One sign convention: w ≥ 0.
    if q.w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        q
    }
}

fn out_vec(v: &Vector3<f64>, frame: Frame) -> Vector3<f64> {
    if frame == Frame::Enu { sensor_to_body(*v) } else { *v }
}

/// ZYX Euler angles (deg) of a unit quaternion, straight from its components with the flight
/// crate's fast atan2/asin (within 2 ulp of libm's): roll `atan2(2(wx + yz), 1 − 2(x² + y²))`,
/// pitch `asin(2(wy − zx))` (clamped to ±90°), yaw `atan2(2(wz + xy), 1 − 2(y² + z²))`.
fn euler_zyx_deg(q: &UnitQuaternion<f64>) -> [f64; 3] {
    use hoverlab_flight::attitude::{asin_fast, atan2_fast};
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let roll = atan2_fast(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    let pitch = asin_fast((2.0 * (w * y - z * x)).clamp(-1.0, 1.0));
    let yaw = atan2_fast(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()]
}

/// The arrays `estimate` and `Estimator.update_batch` return, computed without the GIL.
struct Outputs {
    n: usize,
    quat: Vec<f64>,
    euler_deg: Vec<f64>,
    bias: Option<Vec<f64>>,
    sigma_deg: Option<Vec<f64>>,
    flags: Vec<hoverlab_flight::EstimateFlags>,
    ns_per_sample: f64,
}

/// The outputs of a trace in the caller's frame.
fn outputs(trace: Trace, frame: Frame) -> Outputs {
    let n = trace.estimates.len();
    let mut quat = Vec::with_capacity(4 * n);
    let mut euler_deg = Vec::with_capacity(3 * n);
    for q in &trace.estimates {
        let q = out_quat(q, frame);
        quat.extend_from_slice(&[q.w, q.i, q.j, q.k]);
        euler_deg.extend_from_slice(&euler_zyx_deg(&q));
    }
    let vec3s = |v: &[Option<Vector3<f64>>], f: &dyn Fn(&Vector3<f64>) -> Vector3<f64>| -> Option<Vec<f64>> {
        if v.is_empty() || v.iter().any(Option::is_none) {
            return None;
        }
        let mut flat = Vec::with_capacity(3 * v.len());
        for x in v.iter().flatten() {
            let y = f(x);
            flat.extend_from_slice(&[y.x, y.y, y.z]);
        }
        Some(flat)
    };
    Outputs {
        n,
        quat,
        euler_deg,
        bias: vec3s(&trace.gyro_bias, &|b| out_vec(b, frame)),
        sigma_deg: vec3s(&trace.attitude_std, &|s| s.map(f64::to_degrees)),
        ns_per_sample: trace.elapsed_ns / n.max(1) as f64,
        flags: trace.flags,
    }
}

/// The dict `estimate` and `Estimator.update_batch` return.
fn outputs_dict<'py>(py: Python<'py>, o: Outputs) -> PyResult<Bound<'py, PyDict>> {
    let n = o.n;
    let d = PyDict::new(py);
    let arr2 = |v: Vec<f64>, k: usize| Array2::from_shape_vec((n, k), v).map_err(|e| value_err(e.to_string()));
    d.set_item("quat", arr2(o.quat, 4)?.into_pyarray(py))?;
    d.set_item("euler_deg", arr2(o.euler_deg, 3)?.into_pyarray(py))?;
    d.set_item(
        "bias",
        o.bias.map(|b| arr2(b, 3)).transpose()?.map(|b| b.into_pyarray(py)),
    )?;
    d.set_item(
        "sigma_deg",
        o.sigma_deg.map(|s| arr2(s, 3)).transpose()?.map(|s| s.into_pyarray(py)),
    )?;
    let flags = PyDict::new(py);
    let col = |f: fn(&hoverlab_flight::EstimateFlags) -> bool| Array1::from_iter(o.flags.iter().map(f));
    flags.set_item("acc_rejected", col(|f| f.acc_rejected).into_pyarray(py))?;
    flags.set_item("mag_rejected", col(|f| f.mag_rejected).into_pyarray(py))?;
    flags.set_item("gyr_rejected", col(|f| f.gyr_rejected).into_pyarray(py))?;
    flags.set_item("at_rest", col(|f| f.at_rest).into_pyarray(py))?;
    flags.set_item("mag_hard_iron", col(|f| f.mag_hard_iron).into_pyarray(py))?;
    flags.set_item("gyr_clipped", col(|f| f.gyr_clipped).into_pyarray(py))?;
    flags.set_item("gimbal_clamped", col(|f| f.gimbal_clamped).into_pyarray(py))?;
    d.set_item("flags", flags)?;
    d.set_item("ns_per_sample", o.ns_per_sample)?;
    Ok(d)
}

/// A recording of the arrays (for the start-up calibration).
fn recording_of(samples: Vec<ImuSample<f64>>, has_mag: bool) -> Recording {
    let mut t = 0.0;
    let t_s = samples
        .iter()
        .map(|s| {
            let now = t;
            t += s.dt;
            now
        })
        .collect();
    let n = samples.len();
    Recording {
        source: PathBuf::from("<arrays>"),
        format: Format::Csv,
        frame: Frame::Ned,
        t_s,
        samples,
        reference: vec![None; n],
        movement: None,
        has_mag,
        has_pwm: false,
        reference_kind: ReferenceKind::None,
        reference_std: 0.0,
        notes: Vec::new(),
    }
}

/// Run one estimator over whole arrays (the GIL released while it runs).
#[pyfunction]
#[pyo3(signature = (gyr, acc, mag, dt, filter, frame, params_json, init))]
#[allow(clippy::too_many_arguments)]
fn _estimate<'py>(
    py: Python<'py>,
    gyr: PyReadonlyArray2<'py, f64>,
    acc: PyReadonlyArray2<'py, f64>,
    mag: Option<PyReadonlyArray2<'py, f64>>,
    dt: PyReadonlyArray1<'py, f64>,
    filter: &str,
    frame: &str,
    params_json: Option<&str>,
    init: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = parse_filter(filter)?;
    let frame = parse_frame(frame)?;
    let init = parse_init(init)?;
    let params = parse_params(kind, params_json)?;
    let dt = dt
        .as_slice()
        .map_err(|_| value_err("dt: expected a contiguous array"))?;
    let s = samples(&gyr, &acc, mag.as_ref(), dt, frame)?;
    if s.is_empty() {
        return Err(value_err("gyr: no samples"));
    }
    let has_mag = mag.is_some();
    let out = py.detach(move || -> Result<Outputs, String> {
        let rec = recording_of(s, has_mag);
        let (start, _) = start_for(&rec, init);
        let mut est =
            AnyEstimator::new(kind, &params).ok_or_else(|| format!("filter: {} is not in this build", kind.name()))?;
        if let Start::At(q, b) = start {
            est.initialize(q, b);
        }
        Ok(outputs(run_samples(&mut est, &rec.samples, false), frame))
    });
    outputs_dict(py, out.map_err(value_err)?)
}

/// The estimators' names, as `filter=` takes them.
#[pyfunction]
fn _filters() -> Vec<&'static str> {
    FilterKind::ALL.iter().map(|k| k.name()).collect()
}

/// A stateful estimator fed sample by sample or batch by batch (like vqf's `VQF`).
#[pyclass(module = "hoverlab._hoverlab", name = "_Estimator")]
struct PyEstimator {
    est: AnyEstimator<f64>,
    dt: f64,
    frame: Frame,
    last: AttitudeEstimate<f64>,
}

#[pymethods]
impl PyEstimator {
    #[new]
    #[pyo3(signature = (filter, dt, params_json=None, frame="ned"))]
    fn new(filter: &str, dt: f64, params_json: Option<&str>, frame: &str) -> PyResult<Self> {
        let kind = parse_filter(filter)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(value_err(format!("dt: {dt} is not a finite time > 0 (s)")));
        }
        let params = parse_params(kind, params_json)?;
        let frame = parse_frame(frame)?;
        let est = AnyEstimator::new(kind, &params)
            .ok_or_else(|| value_err(format!("filter: {} is not in this build", kind.name())))?;
        let last = est.estimate();
        Ok(Self { est, dt, frame, last })
    }

    /// Fuse one sample (3 numbers each; `mag` may be None).
    #[pyo3(signature = (gyr, acc, mag=None))]
    fn update(&mut self, gyr: [f64; 3], acc: [f64; 3], mag: Option<[f64; 3]>) {
        let conv = |v: [f64; 3]| out_vec(&Vector3::from(v), self.frame);
        let mut s = ImuSample::new(self.dt, conv(gyr), conv(acc));
        if let Some(m) = mag {
            s = s.with_mag(MagReading::Mag3(conv(m)));
        }
        self.last = self.est.update(&s);
    }

    /// Fuse a batch of samples (GIL released); returns the dict `estimate` returns.
    #[pyo3(signature = (gyr, acc, mag=None))]
    fn update_batch<'py>(
        &mut self,
        py: Python<'py>,
        gyr: PyReadonlyArray2<'py, f64>,
        acc: PyReadonlyArray2<'py, f64>,
        mag: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = gyr.shape()[0];
        let s = samples(&gyr, &acc, mag.as_ref(), &vec![self.dt; n], self.frame)?;
        let est = &mut self.est;
        let frame = self.frame;
        let out = py.detach(|| outputs(run_samples(est, &s, false), frame));
        self.last = self.est.estimate();
        outputs_dict(py, out)
    }

    /// Start from an attitude (w, x, y, z, in the estimator's frame) and a gyro bias (rad/s).
    #[pyo3(signature = (quat, bias=None))]
    fn initialize(&mut self, quat: [f64; 4], bias: Option<[f64; 3]>) -> PyResult<()> {
        let q = UnitQuaternion::try_new(Quaternion::new(quat[0], quat[1], quat[2], quat[3]), 1e-9)
            .ok_or_else(|| value_err("quat: not a rotation (zero or non-finite)"))?;
        let q = if self.frame == Frame::Enu {
            enu_sensor_to_ned_body(&q)
        } else {
            q
        };
        let b = out_vec(&Vector3::from(bias.unwrap_or([0.0; 3])), self.frame);
        self.est.initialize(q, b);
        self.last = self.est.estimate();
        Ok(())
    }

    /// Back to the state after construction.
    fn reset(&mut self) {
        self.est.reset();
        self.last = self.est.estimate();
    }

    /// The current attitude (w, x, y, z), body-to-world in the estimator's frame.
    #[getter]
    fn quat<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        let q = out_quat(&self.last.q_body_to_world, self.frame);
        Array1::from(vec![q.w, q.i, q.j, q.k]).into_pyarray(py)
    }

    /// The current gyro-bias estimate (rad/s), None for filters without one.
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<f64>>> {
        self.last.gyro_bias.map(|b| {
            let b = out_vec(&b, self.frame);
            Array1::from(vec![b.x, b.y, b.z]).into_pyarray(py)
        })
    }

    /// The filter's name.
    #[getter]
    fn filter(&self) -> &'static str {
        self.est.name()
    }

    /// The sample time (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }
}

/// A recording read from a file, in the project's convention (NED / FRD).
#[pyclass(module = "hoverlab._hoverlab", name = "Recording", frozen)]
struct PyRecording {
    rec: Recording,
}

fn vec3_rows(v: &[Vector3<f64>]) -> Array2<f64> {
    Array2::from_shape_fn((v.len(), 3), |(i, j)| v[i][j])
}

#[pymethods]
impl PyRecording {
    /// Sample times (s).
    #[getter]
    fn t_s<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        Array1::from(self.rec.t_s.clone()).into_pyarray(py)
    }
    /// The step of each sample (s), as the estimators get it.
    #[getter]
    fn dt<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        Array1::from_iter(self.rec.samples.iter().map(|s| s.dt)).into_pyarray(py)
    }
    /// Gyro (rad/s), body FRD, shape (N, 3).
    #[getter]
    fn gyr<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        vec3_rows(&self.rec.gyr()).into_pyarray(py)
    }
    /// Accelerometer, specific force (m/s²), body FRD, shape (N, 3).
    #[getter]
    fn acc<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        vec3_rows(&self.rec.acc()).into_pyarray(py)
    }
    /// Magnetometer (the file's unit), body FRD, shape (N, 3); None without one.
    #[getter]
    fn mag<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray2<f64>>> {
        if !self.rec.has_mag {
            return None;
        }
        let m: Vec<Vector3<f64>> = self.rec.mag().into_iter().map(|m| m.unwrap_or_default()).collect();
        Some(vec3_rows(&m).into_pyarray(py))
    }
    /// Reference attitude body(FRD)-to-NED (w, x, y, z), shape (N, 4); rows of NaN where the
    /// file has none (as BROAD writes them); None when the file has no reference at all.
    #[getter]
    fn quat_ref<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray2<f64>>> {
        if self.rec.reference_kind == ReferenceKind::None {
            return None;
        }
        let r = &self.rec.reference;
        Some(
            Array2::from_shape_fn((r.len(), 4), |(i, j)| match r[i] {
                Some(q) => [q.w, q.i, q.j, q.k][j],
                None => f64::NAN,
            })
            .into_pyarray(py),
        )
    }
    /// BROAD's movement flag (bool per sample), None when the file has none.
    #[getter]
    fn movement<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<bool>>> {
        self.rec
            .movement
            .as_ref()
            .map(|m| Array1::from(m.clone()).into_pyarray(py))
    }
    /// The four PWM commands (µs), shape (N, 4); None without them.
    #[getter]
    fn pwm_us<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray2<f64>>> {
        if !self.rec.has_pwm {
            return None;
        }
        let p = self.rec.pwm_us();
        Some(Array2::from_shape_fn((p.len(), 4), |(i, j)| p[i].map_or(0.0, |p| p[j])).into_pyarray(py))
    }
    /// The frame the file was written in ("ned" or "enu"); the arrays are NED / FRD.
    #[getter]
    fn frame(&self) -> &'static str {
        match self.rec.frame {
            Frame::Ned => "ned",
            Frame::Enu => "enu",
        }
    }
    /// The format it was read as.
    #[getter]
    fn format(&self) -> &'static str {
        hoverlab_replay::evaluate::format_name(self.rec.format)
    }
    /// What the reference is.
    #[getter]
    fn reference_kind(&self) -> String {
        match &self.rec.reference_kind {
            ReferenceKind::GroundTruth => "ground truth".into(),
            ReferenceKind::OnboardEstimate(s) => s.clone(),
            ReferenceKind::None => "none".into(),
        }
    }
    /// What the reader did (conversions, alignments, truncation).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.rec.notes.clone()
    }
    /// The file it was read from.
    #[getter]
    fn source(&self) -> String {
        self.rec.source.display().to_string()
    }
    /// The offset between a motion-capture reference's clock and the IMU's, as `estimate` reports
    /// it (`hoverlab_replay::reference_timing`): a dict of `shift_ms` (the gyro at `t` agrees best
    /// with the reference at `t + shift_ms`), `std_ms`, `samples`, `residual_dps`,
    /// `residual_unshifted_dps`, over the samples the scores use (`movement`, else those from
    /// `skip_s` on); None without such a reference or when it cannot be timed.
    #[pyo3(signature = (skip_s = 0.0))]
    fn reference_timing<'py>(&self, py: Python<'py>, skip_s: f64) -> PyResult<Option<Bound<'py, PyDict>>> {
        let window = hoverlab_replay::metrics::scoring_window(&self.rec, skip_s);
        let Some(t) = hoverlab_replay::reference_timing::measure(&self.rec, &window) else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("shift_ms", t.shift_ms)?;
        d.set_item("std_ms", t.std_ms)?;
        d.set_item("samples", t.samples)?;
        d.set_item("residual_dps", t.residual_dps)?;
        d.set_item("residual_unshifted_dps", t.residual_unshifted_dps)?;
        Ok(Some(d))
    }
    fn __len__(&self) -> usize {
        self.rec.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Recording({:?}, format={}, {} samples, mag={}, reference={})",
            self.rec.source.display().to_string(),
            self.format(),
            self.rec.len(),
            self.rec.has_mag,
            self.rec.reference_kind != ReferenceKind::None
        )
    }
}

/// Read a recording (`format`/`frame`/`topic_*` as the CLI's `--format`/`--frame`/`--topic-*`;
/// None: detected).
#[pyfunction]
#[pyo3(signature = (path, format=None, frame=None, topic_imu=None, topic_mag=None, topic_ref=None))]
fn _read(
    py: Python<'_>,
    path: PathBuf,
    format: Option<&str>,
    frame: Option<&str>,
    topic_imu: Option<String>,
    topic_mag: Option<String>,
    topic_ref: Option<String>,
) -> PyResult<PyRecording> {
    let format = match format {
        None => None,
        Some(f) => Some(match f.to_ascii_lowercase().as_str() {
            "csv" => Format::Csv,
            "repoimu" => Format::Repoimu,
            "ulog" => Format::Ulog,
            "hdf5" => Format::Hdf5,
            "mcap" => Format::Mcap,
            "dataflash" => Format::Dataflash,
            _ => {
                return Err(value_err(format!(
                    "format: expected \"csv\", \"repoimu\", \"ulog\", \"hdf5\", \"mcap\" or \"dataflash\", got {f:?}"
                )));
            }
        }),
    };
    let frame = frame.map(parse_frame).transpose()?;
    if !path.exists() {
        return Err(PyFileNotFoundError::new_err(format!(
            "no such file: {}",
            path.display()
        )));
    }
    let rec = py
        .detach(|| {
            hoverlab_replay::io::load(
                &path,
                LoadOptions {
                    format,
                    frame,
                    topics: hoverlab_replay::io::mcap::Topics {
                        imu: topic_imu,
                        mag: topic_mag,
                        reference: topic_ref,
                    },
                },
            )
        })
        .map_err(py_err)?;
    Ok(PyRecording { rec })
}

/// Quaternions of an `(N, 4)` array: `None` for a row with a NaN (or far from unit norm).
fn quats(a: &PyReadonlyArray2<'_, f64>, name: &str, n: Option<usize>) -> PyResult<Vec<Option<UnitQuaternion<f64>>>> {
    Ok(rows::<4>(a, name, n)?
        .into_iter()
        .map(|q| hoverlab_replay::io::reference_quaternion(q[0], q[1], q[2], q[3]))
        .collect())
}

/// BROAD's metric of `q_est` against `q_ref` (both body-to-world, the same world frame).
#[pyfunction]
#[pyo3(signature = (q_est, q_ref, movement=None))]
fn _broad_metric<'py>(
    py: Python<'py>,
    q_est: PyReadonlyArray2<'py, f64>,
    q_ref: PyReadonlyArray2<'py, f64>,
    movement: Option<PyReadonlyArray1<'py, bool>>,
) -> PyResult<Bound<'py, PyDict>> {
    let est = quats(&q_est, "q_est", None)?;
    let n = est.len();
    if let Some(i) = est.iter().position(Option::is_none) {
        return Err(value_err(format!(
            "q_est: row {i} is not a unit quaternion (NaN, or norm far from 1)"
        )));
    }
    let est: Vec<UnitQuaternion<f64>> = est.into_iter().flatten().collect();
    let reference = quats(&q_ref, "q_ref", Some(n))?;
    let window: Vec<bool> = match &movement {
        Some(m) => {
            let m = m
                .as_slice()
                .map_err(|_| value_err("movement: expected a contiguous array"))?;
            if m.len() != n {
                return Err(value_err(format!("movement: expected {n} flags, got {}", m.len())));
            }
            m.to_vec()
        }
        None => vec![true; n],
    };
    let s = metrics::score(&est, &reference, &window);
    let d = PyDict::new(py);
    let r = s.rmse_deg;
    d.set_item("total_rmse_deg", r.map(|r| r.total))?;
    d.set_item("inclination_rmse_deg", r.map(|r| r.inclination))?;
    d.set_item("heading_rmse_deg", r.map(|r| r.heading))?;
    d.set_item("scored_samples", s.scored_samples)?;
    d.set_item("skipped_samples", s.skipped_samples)?;
    let mut tot = Vec::with_capacity(n);
    let mut inc = Vec::with_capacity(n);
    let mut head = Vec::with_capacity(n);
    for (q, r) in est.iter().zip(&reference) {
        let e = r.map(|r| metrics::attitude_error(q, &r));
        tot.push(e.map_or(f64::NAN, |e| e.total.to_degrees()));
        inc.push(e.map_or(f64::NAN, |e| e.inclination.to_degrees()));
        head.push(e.map_or(f64::NAN, |e| e.heading.to_degrees()));
    }
    d.set_item("total_deg", Array1::from(tot).into_pyarray(py))?;
    d.set_item("inclination_deg", Array1::from(inc).into_pyarray(py))?;
    d.set_item("heading_deg", Array1::from(head).into_pyarray(py))?;
    Ok(d)
}

// ---- design ----

fn dmatrix(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<DMatrix<f64>> {
    let v = a.as_array();
    let (r, c) = (v.shape()[0], v.shape()[1]);
    if r == 0 || c == 0 {
        return Err(value_err(format!("{name}: empty matrix ({r}×{c})")));
    }
    let m = DMatrix::from_fn(r, c, |i, j| v[[i, j]]);
    if !m.iter().all(|x| x.is_finite()) {
        return Err(value_err(format!("{name}: has a NaN or infinite entry")));
    }
    Ok(m)
}

fn to_np<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, numpy::PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn design_err(e: hoverlab_design::DesignError) -> PyErr {
    value_err(e.to_string())
}

type Abqr = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

fn abqr(
    a: &PyReadonlyArray2<'_, f64>,
    b: &PyReadonlyArray2<'_, f64>,
    q: &PyReadonlyArray2<'_, f64>,
    r: &PyReadonlyArray2<'_, f64>,
) -> PyResult<Abqr> {
    Ok((dmatrix(a, "A")?, dmatrix(b, "B")?, dmatrix(q, "Q")?, dmatrix(r, "R")?))
}

/// The stabilizing Riccati solution: continuous (`discrete = false`, CARE) or discrete (DARE).
#[pyfunction]
fn _riccati<'py>(
    py: Python<'py>,
    discrete: bool,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let (a, b, q, r) = abqr(&a, &b, &q, &r)?;
    let opts = hoverlab_design::RiccatiOptions::default();
    let solve = if discrete {
        hoverlab_design::dare
    } else {
        hoverlab_design::care
    };
    let s = py.detach(|| solve(&a, &b, &q, &r, &opts)).map_err(design_err)?;
    Ok(to_np(py, &s.x))
}

type LqrOut<'py> = (
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray1<numpy::Complex64>>,
);

fn lqr_out<'py>(py: Python<'py>, s: &hoverlab_design::LqrSolution) -> LqrOut<'py> {
    let e = Array1::from_iter(
        s.closed_loop_eigenvalues
            .iter()
            .map(|c| numpy::Complex64::new(c.re, c.im)),
    );
    (to_np(py, &s.k), to_np(py, &s.p), e.into_pyarray(py))
}

/// LQR: continuous (`discrete = false`) or discrete.
#[pyfunction]
fn _lqr<'py>(
    py: Python<'py>,
    discrete: bool,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<LqrOut<'py>> {
    let (a, b, q, r) = abqr(&a, &b, &q, &r)?;
    let design = if discrete {
        hoverlab_design::dlqr
    } else {
        hoverlab_design::lqr
    };
    let s = py.detach(|| design(&a, &b, &q, &r)).map_err(design_err)?;
    Ok(lqr_out(py, &s))
}

type Pair<'py> = (Bound<'py, numpy::PyArray2<f64>>, Bound<'py, numpy::PyArray2<f64>>);

#[pyfunction]
fn _c2d<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    dt: f64,
) -> PyResult<Pair<'py>> {
    let (a, b) = (dmatrix(&a, "A")?, dmatrix(&b, "B")?);
    let (ad, bd) = hoverlab_design::zoh(&a, &b, dt).map_err(design_err)?;
    Ok((to_np(py, &ad), to_np(py, &bd)))
}

/// A vehicle from a TOML file path or the TOML text converted from a dict.
fn vehicle_of(path: Option<&str>, toml_text: Option<&str>) -> PyResult<hoverlab_model::Vehicle> {
    match (path, toml_text) {
        (Some(p), _) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                let msg = format!("cannot read vehicle file {p}: {e}");
                if e.kind() == std::io::ErrorKind::NotFound {
                    PyFileNotFoundError::new_err(msg)
                } else {
                    value_err(msg)
                }
            })?;
            hoverlab_model::Vehicle::from_toml(&text).map_err(|e| value_err(format!("in vehicle file {p}: {e}")))
        }
        (None, Some(t)) => hoverlab_model::Vehicle::from_toml(t).map_err(|e| value_err(format!("vehicle: {e}"))),
        (None, None) => Ok(hoverlab_model::Vehicle::default()),
    }
}

#[pyfunction]
#[pyo3(signature = (path=None, toml_text=None))]
fn _paper_model<'py>(py: Python<'py>, path: Option<&str>, toml_text: Option<&str>) -> PyResult<Bound<'py, PyDict>> {
    let v = vehicle_of(path, toml_text)?;
    let m = hoverlab_model::try_linearize(&v).map_err(|e| value_err(format!("vehicle: {e}")))?;
    let (a8, b8) = hoverlab_model::reduce_to_8(&m);
    let cfg = hoverlab_design::paper::ControllerConfig::default();
    let k12 = hoverlab_design::paper::design_lqr12(&m.a, &m.b, &cfg.lqr12).map_err(design_err)?;
    let k8 = hoverlab_design::paper::design_dlqr8(&a8, &b8, &cfg.dlqr8).map_err(design_err)?;
    let d = PyDict::new(py);
    d.set_item("A", to_np(py, &m.a))?;
    d.set_item("B", to_np(py, &m.b))?;
    d.set_item("C", to_np(py, &m.c))?;
    d.set_item("D", to_np(py, &m.d))?;
    d.set_item("states", m.states.clone())?;
    d.set_item("inputs", m.inputs.clone())?;
    d.set_item("outputs", m.outputs.clone())?;
    d.set_item("pwm0_us", m.pwm0_us.to_vec())?;
    d.set_item("A8", to_np(py, &a8))?;
    d.set_item("B8", to_np(py, &b8))?;
    d.set_item("K_lqr12", to_np(py, &k12.k))?;
    d.set_item("K_dlqr8", to_np(py, &k8.lqr.k))?;
    d.set_item("dlqr8_ts_s", k8.ts_s)?;
    Ok(d)
}

#[pyfunction]
#[pyo3(signature = (path, toml_text, seeds))]
fn _simulate<'py>(
    py: Python<'py>,
    path: Option<&str>,
    toml_text: Option<&str>,
    seeds: u64,
) -> PyResult<Bound<'py, PyList>> {
    if seeds < 1 {
        return Err(value_err("seeds: must be at least 1"));
    }
    let (text, base) = match (path, toml_text) {
        (Some(p), _) => (
            std::fs::read_to_string(p).map_err(|e| {
                let msg = format!("cannot read scenario {p}: {e}");
                if e.kind() == std::io::ErrorKind::NotFound {
                    PyFileNotFoundError::new_err(msg)
                } else {
                    value_err(msg)
                }
            })?,
            Path::new(p).parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        (None, Some(t)) => (t.to_string(), PathBuf::from(".")),
        (None, None) => return Err(value_err("scenario: give a TOML path or a dict")),
    };
    let sc = hoverlab_sim::Scenario::from_toml(&text).map_err(|e| value_err(format!("scenario: {e}")))?;
    let vehicle = match &sc.vehicle {
        None => hoverlab_model::Vehicle::default(),
        Some(p) => {
            let p = if p.is_relative() { base.join(p) } else { p.clone() };
            vehicle_of(p.to_str(), None)?
        }
    };
    let runs = py
        .detach(|| -> Result<_, String> {
            let designed = hoverlab_sim::Designed::paper(&vehicle, sc.rates.control_hz).map_err(|e| e.to_string())?;
            hoverlab_sim::experiments::run_trials(
                &sc,
                &vehicle,
                &designed,
                seeds,
                hoverlab_sim::RunOptions { record: true },
                &|| {},
            )
            .map_err(|e| e.to_string())
        })
        .map_err(|e| value_err(format!("scenario {}: {e}", sc.name)))?;
    let out = PyList::empty(py);
    for r in &runs {
        let d = PyDict::new(py);
        d.set_item("trial", r.trial)?;
        d.set_item("diverged", r.diverged)?;
        for name in r.series.column_names() {
            if let Some(c) = r.series.column(&name) {
                d.set_item(name, Array1::from(c).into_pyarray(py))?;
            }
        }
        out.append(d)?;
    }
    Ok(out)
}

/// The compiled core of `hoverlab`.
#[pymodule]
fn _hoverlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(_read, m)?)?;
    m.add_function(wrap_pyfunction!(_broad_metric, m)?)?;
    m.add_function(wrap_pyfunction!(_riccati, m)?)?;
    m.add_function(wrap_pyfunction!(_lqr, m)?)?;
    m.add_function(wrap_pyfunction!(_filters, m)?)?;
    m.add_function(wrap_pyfunction!(_c2d, m)?)?;
    m.add_function(wrap_pyfunction!(_paper_model, m)?)?;
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    m.add_class::<PyEstimator>()?;
    m.add_class::<PyRecording>()?;
    Ok(())
}
