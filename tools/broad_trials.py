"""What the BROAD tools share. `tools/mekf-disturbances`, `tools/mekf-clipping` and `tools/mekf-mag-rate`:
the seven BROAD trials they alter, the paths, BROAD's total RMSE and VQF online's on altered data, and
`mekf`'s report through the CLI. `tools/mekf-gyro-scale` and `tools/mekf-reversed`: the development set's
14 trials read from either form (`.hdf5` or `_std.csv`), and `mekf`'s and VQF's scores on one altered."""
import glob
import json
import os
import subprocess

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOVERLAB = os.path.join(ROOT, "target", "release", "hoverlab")
BROAD = os.path.join(ROOT, "..", "shared", "data", "broad")
# slow and fast rotation, rests, translation, vibration, a stationary magnet
TRIALS = [
    "01_undisturbed_slow_rotation_A",
    "04_undisturbed_slow_rotation_with_breaks_A",
    "07_undisturbed_fast_rotation_B",
    "08_undisturbed_fast_rotation_with_breaks_A",
    "16_undisturbed_fast_translation_B",
    "26_disturbed_phone_vibration_A",
    "28_disturbed_stationary_magnet_A",
]


def quat_mul(a, b):
    """Hamilton products of N×4 quaternions (w first)."""
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.c_[
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ]


def vqf_total(data, names, movement):
    """VQF online's BROAD total RMSE on the (altered) `_std.csv` rows `data`, or None without the package."""
    col = lambda n: data[:, names.index(n)]
    pick = lambda p: np.c_[col(p + "_x"), col(p + "_y"), col(p + "_z")]
    q_ref = np.c_[col("quat_w"), col("quat_x"), col("quat_y"), col("quat_z")]
    ts = float(np.median(np.diff(col("t_s"))))
    rmse = vqf_rmse(pick("gyr"), pick("acc"), pick("mag"), q_ref, movement, ts)
    return None if rmse is None else rmse[0]


def broad_rmse(q, q_ref, movement):
    """BROAD's (total, inclination, heading) RMSE (deg) of the N×4 estimates `q` against the N×4
    reference `q_ref` (both sensor-to-ENU, w first), over the movement phase (NaN reference rows
    left out)."""
    d = quat_mul(q, q_ref * np.array([1, -1, -1, -1]))
    d /= np.linalg.norm(d, axis=1)[:, None]
    w, z = d[:, 0], d[:, 3]
    errors = (
        2 * np.arccos(np.clip(np.abs(w), 0, 1)),
        2 * np.arccos(np.clip(np.sqrt(w**2 + z**2), 0, 1)),
        2 * np.arctan(np.abs(z / w)),
    )
    return tuple(float(np.sqrt(np.nanmean(np.degrees(e[movement]) ** 2))) for e in errors)


def broad_total(q, data, names, movement):
    """BROAD's total RMSE (deg) of the N×4 estimates `q` (sensor-to-ENU, w first) against the
    `_std.csv` rows' reference, over the movement phase (NaN reference rows left out)."""
    col = lambda n: data[:, names.index(n)]
    q_ref = np.c_[col("quat_w"), col("quat_x"), col("quat_y"), col("quat_z")]
    return broad_rmse(q, q_ref, movement)[0]


def mekf_report(path, config):
    """`hoverlab estimate`'s JSON report of `mekf` on the BROAD file `path` (a `_std.csv`, read as
    ENU, or an `.hdf5`), with the TOML `config` ([mekf] section) if given."""
    cmd = [HOVERLAB, "estimate", path, "--filter", "mekf", "--json"]
    if path.endswith(".csv"):
        cmd += ["--frame", "enu"]
    if config:
        cmd += ["--filter-config", config]
    report = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return [f for f in report["filters"] if f["name"] == "mekf"][0]


# the columns of a `_std.csv` trial, by the name of its HDF5 dataset
CSV_COLUMNS = {"imu_gyr": slice(1, 4), "imu_acc": slice(4, 7), "imu_mag": slice(7, 10), "opt_quat": slice(10, 14), "movement": 14}


def all_trials():
    """The development set's trial names (each once, whichever form it is in)."""
    paths = glob.glob(os.path.join(BROAD, "[0-9]*"))
    return sorted({os.path.basename(p).replace("_std.csv", "").replace(".hdf5", "") for p in paths})


def load_trial(name):
    """(gyro, acc, mag, reference quaternions w first, movement, sampling rate, HDF5 path or None)."""
    h5 = os.path.join(BROAD, name + ".hdf5")
    if os.path.exists(h5):
        import h5py

        with h5py.File(h5) as f:
            sensors = [f[k][:] for k in ("imu_gyr", "imu_acc", "imu_mag")]
            return (*sensors, f["opt_quat"][:], f["movement"][:].astype(bool), f.attrs["sampling_rate"], h5)
    d = np.genfromtxt(os.path.join(BROAD, name + "_std.csv"), delimiter=",", skip_header=1)
    fs = 1 / np.median(np.diff(d[:, 0]))
    col = {key: d[:, c] for key, c in CSV_COLUMNS.items()}
    sensors = [col[k] for k in ("imu_gyr", "imu_acc", "imu_mag")]
    return (*sensors, col["opt_quat"], col["movement"].astype(bool), fs, None)


def vqf_rmse(gyr, acc, mag, q_ref, movement, ts):
    """BROAD's (total, inclination, heading) RMSE of VQF online (PyPI `vqf`, default parameters,
    9D, sample time `ts`), or None without the package."""
    try:
        import vqf
    except ImportError:
        return None
    c = np.ascontiguousarray
    q = vqf.VQF(ts).updateBatch(c(gyr), c(acc), c(mag))["quat9D"]
    return np.array(broad_rmse(q, q_ref, movement))


def mekf_rmse(name, h5, out_dir, altered):
    """BROAD's (total, inclination, heading) RMSE of `mekf` (defaults, `hoverlab estimate`) on trial
    `name` with the datasets in `altered` ({HDF5 dataset name: array}) replaced, written to `out_dir`
    in the trial's own form (`h5`: its HDF5 path, or None for a `_std.csv`)."""
    if h5:
        import h5py

        path = os.path.join(out_dir, name + ".hdf5")
        with h5py.File(h5) as f, h5py.File(path, "w") as o:
            for key in f.keys():
                o[key] = altered[key] if key in altered else f[key][:]
            for key, v in f.attrs.items():
                o.attrs[key] = v
    else:
        src = os.path.join(BROAD, name + "_std.csv")
        d = np.genfromtxt(src, delimiter=",", skip_header=1)
        for key, v in altered.items():
            if key in CSV_COLUMNS:
                d[:, CSV_COLUMNS[key]] = v
        path = os.path.join(out_dir, name + "_std.csv")
        with open(src) as f:
            header = f.readline().strip()
        np.savetxt(path, d, delimiter=",", header=header, comments="", fmt="%.9g")
    rmse = mekf_report(path, None)["rmse_deg"]
    return np.array([rmse["total"], rmse["inclination"], rmse["heading"]])


def fit_gyro_scale(g, q, mov, fs):
    """The gyro's scale error per axis, `s` of `g = (1 + s) ω_ref + b`, fitted by least squares over
    the movement phase against the reference's body rate (`tools/mekf-gyro-scale`'s oracle: both
    sides low-passed at 10 Hz, the rate `Log(R_{n-1}ᵀ R_n)/dt` read one sample later for the
    reference's clock)."""
    from scipy.signal import butter, filtfilt
    from scipy.spatial.transform import Rotation

    dt = 1 / fs
    ok = np.all(np.isfinite(q), axis=1)
    q = q.copy()
    n = np.arange(len(q))
    for j in range(4):
        q[~ok, j] = np.interp(n[~ok], n[ok], q[ok, j])
    r = Rotation.from_quat(np.c_[q[:, 1:], q[:, :1]])
    rate = (r[:-1].inv() * r[1:]).as_rotvec() / dt
    rate = np.roll(np.vstack([rate[:1], rate]), -1, axis=0)
    b, a = butter(2, 10 / (fs / 2))
    gf, wf = filtfilt(b, a, g, axis=0), filtfilt(b, a, rate, axis=0)
    sel = mov & ok & np.roll(ok, -1)
    s = np.zeros(3)
    for j in range(3):
        design = np.c_[wf[sel, j], np.ones(sel.sum())]
        s[j] = np.linalg.lstsq(design, gf[sel, j], rcond=None)[0][0] - 1
    return s
