#!/usr/bin/env python3
"""VQF on BROAD trials: the peer figures that `hoverlab evaluate` is compared with.

    pip install numpy vqf          # PyPI vqf 2.1.2 was used for the README's figures
    python3 tools/peers/vqf_broad.py ../shared/data/broad/*_std.csv

VQF (D. Laidig, T. Seel, "VQF: Highly accurate IMU orientation estimation with bias
estimation and magnetic disturbance rejection", Information Fusion 91, 2023) runs online
with its default parameters on the 9D data, initialised by itself from the first samples.
The score is BROAD's metric (example_code/broad_utils.py of the BROAD repository): the
error quaternion q_est * q_ref^-1 in the ENU earth frame; total 2 acos|w|, heading
2 atan|z/w|, inclination 2 acos sqrt(w^2 + z^2); RMSE in degrees over `movement == 1`,
NaN references left out. Input: BROAD trials in the `_std.csv` layout of ../shared/data
(sensor frame, quaternion sensor-to-ENU, as BROAD gives them).
"""
import sys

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


def main(paths):
    for path in paths:
        d = np.genfromtxt(path, delimiter=",", names=True)
        col = lambda *names: np.ascontiguousarray(np.c_[tuple(d[n] for n in names)])
        gyr, acc, mag = col("gyr_x", "gyr_y", "gyr_z"), col("acc_x", "acc_y", "acc_z"), col("mag_x", "mag_y", "mag_z")
        q_ref = col("quat_w", "quat_x", "quat_y", "quat_z")
        moving = d["movement"] == 1
        dt = float(np.median(np.diff(d["t_s"])))
        q9 = VQF(dt).updateBatch(gyr, acc, mag)["quat9D"]
        rmse = [np.sqrt(np.nanmean(e[moving] ** 2)) for e in errors_deg(q9, q_ref)]
        print(f"{path}: VQF 9D total {rmse[0]:.3f} inclination {rmse[1]:.3f} heading {rmse[2]:.3f} (deg)")


if __name__ == "__main__":
    main(sys.argv[1:])
