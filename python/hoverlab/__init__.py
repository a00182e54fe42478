"""hoverlab: quadrotor attitude estimators, BROAD's error metric, IMU log readers, LQR design
and closed-loop simulation, on numpy arrays. The work is done by hoverlab's Rust crates.

Conventions (the project's): body FRD, world NED, quaternions body-to-world ``(w, x, y, z)``,
accelerometer as specific force (``(0, 0, -g)`` level at rest), gyro in rad/s. With
``frame="enu"`` the arrays are in vqf's and BROAD's convention instead (z-up sensor frame,
ENU world), in and out.

>>> import numpy as np, hoverlab
>>> n = 200
>>> gyr = np.zeros((n, 3)); acc = np.tile([0.0, 0.0, -9.81], (n, 1))
>>> out = hoverlab.estimate(gyr, acc, dt=0.01, filter="mahony")
>>> out["quat"].shape
(200, 4)
"""

from __future__ import annotations

import json
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _hoverlab
from ._hoverlab import Recording
from . import design

__all__ = [
    "estimate",
    "Estimator",
    "read",
    "broad_metric",
    "simulate",
    "design",
    "Recording",
    "FILTERS",
]

#: The estimators, by the names ``filter=`` takes (from the Rust crate: one list).
FILTERS = tuple(_hoverlab._filters())


def _rows(x: Any, name: str, k: int, n: Optional[int] = None) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of shape (N, k); ValueError naming ``name``."""
    try:
        a = np.ascontiguousarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None
    if a.ndim == 1 and a.shape[0] == k:
        a = a.reshape(1, k)
    if a.ndim != 2 or a.shape[1] != k:
        want = f"({'N' if n is None else n}, {k})"
        raise ValueError(f"{name}: expected an array of shape {want}, got {a.shape}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name}: expected {n} rows (as gyr), got {a.shape[0]}")
    return a


def _params_json(params: Optional[Mapping[str, Any]]) -> Optional[str]:
    if params is None:
        return None
    if not isinstance(params, Mapping):
        raise ValueError(f"params: expected a dict of TOML names, got {type(params).__name__}")
    try:
        return json.dumps(params)
    except (TypeError, ValueError) as e:
        raise ValueError(f"params: {e}") from None


def _dt(dt: Any, n: int) -> np.ndarray:
    if dt is None:
        raise ValueError("dt: required (s), a number or one step per sample")
    try:
        d = np.asarray(dt, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"dt: not a number ({e})") from None
    if d.ndim == 0:
        d = np.full(n, float(d))
    d = np.ascontiguousarray(d)
    if d.ndim != 1 or d.shape[0] != n:
        raise ValueError(f"dt: expected a number or {n} steps, got shape {d.shape}")
    return d


def estimate(
    gyr: Any,
    acc: Any,
    mag: Any = None,
    *,
    dt: Union[float, Sequence[float], np.ndarray],
    filter: str = "mekf",
    frame: str = "ned",
    params: Optional[Mapping[str, Any]] = None,
    init: str = "calibration",
) -> dict:
    """Run one estimator over whole arrays, in Rust with the GIL released.

    Parameters
    ----------
    gyr, acc : array (N, 3)
        Gyro (rad/s) and accelerometer (specific force, m/s²).
    mag : array (N, 3), optional
        Magnetometer (any unit). Without it, heading is gyro-only.
    dt : float or array (N,)
        Sample time (s): one for all samples, or the step of each.
    filter : str
        One of :data:`FILTERS` (``linear-kf`` needs PWM and is not available here).
    frame : ``"ned"`` or ``"enu"``
        ``"ned"``: body FRD, world NED. ``"enu"``: vqf's and BROAD's convention (z-up sensor
        frame, ENU world): the arrays of a vqf user go in unchanged, and ``quat``/``bias``
        come out in that convention.
    params : dict, optional
        Filter parameters by their TOML names: the filter's section (``{"acc_noise_density": 0.1}``)
        or several sections (``{"mekf": {...}}``), as ``hoverlab tune`` prints them.
    init : ``"calibration"``, ``"sensors"`` or ``"filter"``
        As the CLI's ``--init``: the start-up calibration over the first seconds (falls back to
        TRIAD of the first sample when not at rest), TRIAD of the first sample, or the filter's
        own start.

    Returns
    -------
    dict
        ``quat`` (N, 4) body-to-world w, x, y, z (w ≥ 0); ``euler_deg`` (N, 3) ZYX roll, pitch,
        yaw of ``quat``; ``bias`` (N, 3) gyro-bias estimate (rad/s) or None for filters without
        one; ``sigma_deg`` (N, 3) the filter's reported 1σ (in its own parametrization, NED/FRD)
        or None; ``flags``: dict of bool arrays ``acc_rejected``, ``mag_rejected``,
        ``gyr_rejected``, ``at_rest``, ``gimbal_clamped``, ``mag_hard_iron``, ``gyr_clipped``;
        ``ns_per_sample``: wall time of the Rust loop.
    """
    g = _rows(gyr, "gyr", 3)
    n = g.shape[0]
    if n == 0:
        raise ValueError("gyr: no samples")
    a = _rows(acc, "acc", 3, n)
    m = None if mag is None else _rows(mag, "mag", 3, n)
    return _hoverlab._estimate(g, a, m, _dt(dt, n), str(filter), str(frame), _params_json(params), str(init))


class Estimator:
    """A stateful estimator fed sample by sample or batch by batch (like vqf's ``VQF``).

    >>> est = Estimator("mekf", 0.01)
    >>> est.update([0, 0, 0], [0, 0, -9.81], [20.0, 0.0, 45.0])
    >>> est.quat.shape
    (4,)
    """

    def __init__(self, filter: str, dt: float, params: Optional[Mapping[str, Any]] = None, frame: str = "ned"):
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise ValueError(f"dt: not a number: {dt!r}") from None
        self._e = _hoverlab._Estimator(str(filter), dt, _params_json(params), str(frame))
        self._frame = frame

    def update(self, gyr: Sequence[float], acc: Sequence[float], mag: Optional[Sequence[float]] = None) -> None:
        """Fuse one sample: three numbers each (``mag`` may be None)."""
        g = _rows(gyr, "gyr", 3, 1)[0]
        a = _rows(acc, "acc", 3, 1)[0]
        m = None if mag is None else _rows(mag, "mag", 3, 1)[0]
        self._e.update(tuple(g), tuple(a), None if m is None else tuple(m))

    def update_batch(self, gyr: Any, acc: Any, mag: Any = None) -> dict:
        """Fuse a batch of samples (GIL released); returns the dict :func:`estimate` returns."""
        g = _rows(gyr, "gyr", 3)
        a = _rows(acc, "acc", 3, g.shape[0])
        m = None if mag is None else _rows(mag, "mag", 3, g.shape[0])
        return self._e.update_batch(g, a, m)

    def initialize(self, quat: Sequence[float], bias: Optional[Sequence[float]] = None) -> None:
        """Start from an attitude (w, x, y, z, body-to-world in the estimator's frame) and a gyro bias (rad/s)."""
        q = _rows(quat, "quat", 4, 1)[0]
        b = None if bias is None else tuple(_rows(bias, "bias", 3, 1)[0])
        self._e.initialize(tuple(q), b)

    def reset(self) -> None:
        """Back to the state after construction (parameters kept)."""
        self._e.reset()

    @property
    def quat(self) -> np.ndarray:
        """The current attitude (w, x, y, z), body-to-world in the estimator's frame."""
        return self._e.quat

    @property
    def bias(self) -> Optional[np.ndarray]:
        """The current gyro-bias estimate (rad/s), None for filters without one."""
        return self._e.bias

    @property
    def filter(self) -> str:
        return self._e.filter

    @property
    def dt(self) -> float:
        return self._e.dt

    def __repr__(self) -> str:
        return f"Estimator({self.filter!r}, dt={self.dt}, frame={self._frame!r})"


def read(
    path: Any,
    format: Optional[str] = None,
    frame: Optional[str] = None,
    topic_imu: Optional[str] = None,
    topic_mag: Optional[str] = None,
    topic_ref: Optional[str] = None,
) -> Recording:
    """Read a recording: hoverlab/BROAD ``_std.csv`` (BOM, quoted headers and CRLF accepted),
    RepoIMU's CSV, a PX4 ULog (a truncated one up to its last whole record, said in ``notes``),
    BROAD's HDF5, a ROS 2 bag in MCAP (REP 103 frames converted) or an ArduPilot DataFlash
    ``.bin``. ``format`` (``csv``, ``repoimu``, ``ulog``, ``hdf5``, ``mcap``, ``dataflash``) and
    ``frame`` (``ned``, ``enu``) as the CLI's ``--format`` and ``--frame``; detected when None.
    ``topic_imu``, ``topic_mag``, ``topic_ref``: an MCAP bag's topics, as ``--topic-imu`` etc.;
    found by message type when None.

    The arrays of the result are in the project's convention (NED / FRD), whatever the file's.
    Raises FileNotFoundError for a missing file, ValueError (naming line and column, or the
    field) for a bad one.
    """
    import os

    return _hoverlab._read(os.fspath(path), format, frame, topic_imu, topic_mag, topic_ref)


def broad_metric(q_est: Any, q_ref: Any, movement: Any = None) -> dict:
    """BROAD's error metric (Laidig et al. 2021) of estimated against reference attitudes.

    ``q_est``, ``q_ref``: (N, 4) body-to-world quaternions (w, x, y, z) in the same world frame
    (NED or ENU alike: the metric does not depend on it). Reference rows with a NaN are left out
    (and counted). ``movement``: the samples to score (BROAD's flag); all when None.

    Returns ``total_rmse_deg``, ``inclination_rmse_deg``, ``heading_rmse_deg`` (None when no
    sample could be scored), ``scored_samples``, ``skipped_samples``, and the per-sample errors
    ``total_deg``, ``inclination_deg``, ``heading_deg`` (NaN where the reference is missing).
    """
    e = _rows(q_est, "q_est", 4)
    r = _rows(q_ref, "q_ref", 4, e.shape[0])
    mv = None
    if movement is not None:
        mv = np.ascontiguousarray(movement)
        if mv.ndim != 1 or mv.shape[0] != e.shape[0]:
            raise ValueError(f"movement: expected {e.shape[0]} flags, got shape {mv.shape}")
        mv = np.ascontiguousarray(mv != 0, dtype=np.bool_)
    return _hoverlab._broad_metric(e, r, mv)


def _toml_of(d: Mapping[str, Any], name: str) -> str:
    """A dict as TOML text (tables for nested dicts), for the Rust TOML readers."""

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float, np.integer, np.floating)):
            return repr(float(v)) if isinstance(v, (float, np.floating)) else str(int(v))
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple, np.ndarray)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise ValueError(f"{name}: cannot write {type(v).__name__} as TOML")

    lines: list = []

    def table(prefix: str, t: Mapping[str, Any]) -> None:
        subs = []
        arrays = []
        for k, v in t.items():
            if isinstance(v, Mapping):
                subs.append((k, v))
            elif isinstance(v, (list, tuple)) and v and all(isinstance(x, Mapping) for x in v):
                arrays.append((k, v))
            else:
                lines.append(f"{json.dumps(str(k))} = {value(v)}")
        for k, v in subs:
            full = f"{prefix}.{json.dumps(str(k))}" if prefix else json.dumps(str(k))
            lines.append(f"[{full}]")
            table(full, v)
        for k, items in arrays:
            full = f"{prefix}.{json.dumps(str(k))}" if prefix else json.dumps(str(k))
            for item in items:
                lines.append(f"[[{full}]]")
                table(full, item)

    if not isinstance(d, Mapping):
        raise ValueError(f"{name}: expected a path or a dict, got {type(d).__name__}")
    table("", d)
    return "\n".join(lines) + "\n"


def simulate(scenario: Any, seeds: int = 1) -> list:
    """Run a closed-loop scenario (a TOML path, or a dict with the TOML names) over ``seeds``
    trials (seed streams 0..seeds-1, in parallel). Returns one dict per trial: ``trial``,
    ``diverged`` and every recorded series as a numpy array (the columns of ``hoverlab simulate
    --out``)."""
    import os

    if isinstance(scenario, (str, os.PathLike)):
        return _hoverlab._simulate(os.fspath(scenario), None, int(seeds))
    return _hoverlab._simulate(None, _toml_of(scenario, "scenario"), int(seeds))
