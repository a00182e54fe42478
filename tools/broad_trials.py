"""What `tools/mekf-disturbances`, `tools/mekf-clipping` and `tools/mekf-mag-rate` share: the seven BROAD
trials they alter, the paths, BROAD's total RMSE and VQF online's on altered data, and `mekf`'s report
through the CLI."""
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
    try:
        import vqf
    except ImportError:
        return None
    col = lambda n: data[:, names.index(n)]
    t = col("t_s")
    pick = lambda p: np.ascontiguousarray(np.c_[col(p + "_x"), col(p + "_y"), col(p + "_z")])
    out = vqf.VQF(float(np.median(np.diff(t)))).updateBatch(pick("gyr"), pick("acc"), pick("mag"))
    return broad_total(out["quat9D"], data, names, movement)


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
    """`hoverlab estimate`'s JSON report of `mekf` on the `_std.csv` file `path` (ENU), with the
    TOML `config` ([mekf] section) if given."""
    cmd = [HOVERLAB, "estimate", path, "--frame", "enu", "--filter", "mekf", "--json"]
    if config:
        cmd += ["--filter-config", config]
    report = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return [f for f in report["filters"] if f["name"] == "mekf"][0]
