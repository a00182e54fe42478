#!/usr/bin/env python3
"""VQF on BROAD trials: the peer figures that `hoverlab evaluate` is compared with.

    pip install numpy vqf          # PyPI vqf 2.1.2 was used for the README's figures
    python3 tools/peers/vqf_broad.py ../shared/data/broad/*_std.csv
    python3 tools/peers/vqf_broad.py --reference-shift-ms -2.5 FILES   # the reference's clock aligned

VQF (D. Laidig, T. Seel, "VQF: Highly accurate IMU orientation estimation with bias
estimation and magnetic disturbance rejection", Information Fusion 91, 2023) runs online
with its default parameters on the 9D data, initialised by itself from the first samples.
The score is BROAD's metric (example_code/broad_utils.py of the BROAD repository): the
error quaternion q_est * q_ref^-1 in the ENU earth frame; total 2 acos|w|, heading
2 atan|z/w|, inclination 2 acos sqrt(w^2 + z^2); RMSE in degrees over `movement == 1`,
NaN references left out. Input: BROAD trials in the `_std.csv` layout of ../shared/data
(sensor frame, quaternion sensor-to-ENU, as BROAD gives them), or BROAD's own HDF5 (needs h5py).

--reference-shift-ms MS scores against the reference read MS ms later than each sample
(normalized linear interpolation between the two samples around it, as `hoverlab
--reference-shift-ms` does; samples that lose their reference at the ends are left out), to
take out the clock offset between the optical reference and the IMU that `hoverlab evaluate`
reports. The mean over the files is printed last.
"""
import argparse

import numpy as np
from vqf import VQF


def errors_deg(q_est, q_ref):
    """BROAD's total, inclination and heading errors (deg) of q_est against q_ref (N x 4, w first)."""
    w1, x1, y1, z1 = q_est.T
    w2, x2, y2, z2 = q_ref.T
    x2, y2, z2 = -x2, -y2, -z2
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    n = np.sqrt(w * w + (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2) ** 2 + (w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2) ** 2 + z * z)
    w, z = w / n, z / n
    total = 2 * np.arccos(np.clip(np.abs(w), 0, 1))
    heading = 2 * np.arctan(np.abs(z / w))
    inclination = 2 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0, 1))
    return np.degrees(total), np.degrees(inclination), np.degrees(heading)


def read(path):
    """gyr, acc, mag, q_ref (w first), movement, t (s) of one BROAD trial."""
    if path.endswith((".hdf5", ".h5")):
        import h5py

        with h5py.File(path, "r") as h:
            gyr, acc, mag, q_ref = (np.ascontiguousarray(h[k][:], dtype=float) for k in ("imu_gyr", "imu_acc", "imu_mag", "opt_quat"))
            moving = h["movement"][:].astype(bool).ravel()
            t = np.arange(len(gyr)) / float(h.attrs["sampling_rate"])
        return gyr, acc, mag, q_ref, moving, t
    d = np.genfromtxt(path, delimiter=",", names=True)
    col = lambda *names: np.ascontiguousarray(np.c_[tuple(d[n] for n in names)])
    gyr, acc, mag = col("gyr_x", "gyr_y", "gyr_z"), col("acc_x", "acc_y", "acc_z"), col("mag_x", "mag_y", "mag_z")
    return gyr, acc, mag, col("quat_w", "quat_x", "quat_y", "quat_z"), d["movement"] == 1, d["t_s"]


def shifted(q, t, shift):
    """q (N x 4) read at t + shift: normalized linear interpolation on one hemisphere; NaN outside."""
    ts = t + shift
    j = np.clip(np.searchsorted(t, ts, side="right"), 1, len(t) - 1)
    x = ((ts - t[j - 1]) / (t[j] - t[j - 1]))[:, None]
    q0, q1 = q[j - 1], q[j]
    q1 = q1 * np.where(np.sum(q0 * q1, axis=1) < 0, -1.0, 1.0)[:, None]
    out = q0 * (1 - x) + q1 * x
    out /= np.linalg.norm(out, axis=1)[:, None]
    out[(ts < t[0]) | (ts > t[-1])] = np.nan
    at_sample = x[:, 0] == 0
    out[at_sample] = q0[at_sample]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--reference-shift-ms", type=float, default=0.0)
    a = ap.parse_args()
    means = []
    for path in a.files:
        gyr, acc, mag, q_ref, moving, t = read(path)
        if a.reference_shift_ms:
            q_ref = shifted(q_ref, t, a.reference_shift_ms * 1e-3)
        dt = float(np.median(np.diff(t)))
        q9 = VQF(dt).updateBatch(gyr, acc, mag)["quat9D"]
        rmse = [np.sqrt(np.nanmean(e[moving] ** 2)) for e in errors_deg(q9, q_ref)]
        means.append(rmse)
        print(f"{path}: VQF 9D total {rmse[0]:.3f} inclination {rmse[1]:.3f} heading {rmse[2]:.3f} (deg)")
    m = np.mean(means, axis=0)
    worst = max(r[0] for r in means)
    print(f"mean of {len(means)}: total {m[0]:.3f} inclination {m[1]:.3f} heading {m[2]:.3f} (deg), worst total {worst:.3f}")


if __name__ == "__main__":
    main()
