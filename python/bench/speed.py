"""Speed of hoverlab.estimate against the Rust loop and vqf's updateBatch, per sample, on one
BROAD trial (default: trial 07 of the developer data set, else the committed excerpt).

    python python/bench/speed.py [TRIAL_std.csv] [--filter mekf] [--repeats 7]

Prints, best of the repeats (wall clock, so run it on an idle machine):
- `hoverlab estimate` (the CLI): its ns_per_sample, the Rust update loop alone;
- hoverlab.estimate: wall time of the whole call per sample (argument checks, copies, the loop
  with the GIL released, the output arrays), and the same call's inner-loop figure;
- vqf's VQF.updateBatch on the same arrays (9D), per sample.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import time

import numpy as np
from vqf import VQF

import hoverlab

ROOT = pathlib.Path(__file__).resolve().parents[2]
FULL = ROOT.parent / "shared" / "data" / "broad" / "07_undisturbed_fast_rotation_B_std.csv"
EXCERPT = ROOT / "crates" / "replay" / "tests" / "data" / "broad" / "07_undisturbed_fast_rotation_B_excerpt_std.csv"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trial", nargs="?", default=str(FULL if FULL.is_file() else EXCERPT))
    ap.add_argument("--filter", default="mekf")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--cli", default=str(ROOT / "target" / "release" / "hoverlab"))
    a = ap.parse_args()
    path = pathlib.Path(a.trial)
    with open(path) as f:
        header = f.readline().strip().split(",")
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    col = {h: i for i, h in enumerate(header)}
    pick = lambda *n: np.ascontiguousarray(d[:, [col[x] for x in n]])
    gyr, acc, mag = pick("gyr_x", "gyr_y", "gyr_z"), pick("acc_x", "acc_y", "acc_z"), pick("mag_x", "mag_y", "mag_z")
    t = d[:, col["t_s"]]
    dt = np.concatenate([np.diff(t)[:1], np.diff(t)])
    n = len(t)

    cli = []
    for _ in range(a.repeats):
        out = subprocess.run([a.cli, "estimate", "--input", str(path), "--filter", a.filter, "--json"],
                             capture_output=True, text=True, check=True)
        cli.append(json.loads(out.stdout)["filters"][0]["ns_per_sample"])

    wall, inner = [], []
    for _ in range(a.repeats):
        s = time.perf_counter()
        r = hoverlab.estimate(gyr, acc, mag, dt=dt, filter=a.filter, frame="enu")
        wall.append((time.perf_counter() - s) / n * 1e9)
        inner.append(r["ns_per_sample"])

    ts = float(np.median(np.diff(t)))
    vq = []
    for _ in range(a.repeats):
        v = VQF(ts)
        s = time.perf_counter()
        v.updateBatch(gyr, acc, mag)
        vq.append((time.perf_counter() - s) / n * 1e9)

    best = min
    print(f"{path.name}: {n} samples, filter {a.filter}, best of {a.repeats}")
    print(f"  hoverlab estimate (CLI), Rust loop      {best(cli):7.0f} ns/sample")
    print(f"  hoverlab.estimate, whole call           {best(wall):7.0f} ns/sample  ({best(wall) / best(cli):.3f}x the CLI's loop)")
    print(f"  hoverlab.estimate, its loop             {best(inner):7.0f} ns/sample  (call / loop {best(wall) / best(inner):.3f})")
    print(f"  vqf {getattr(sys.modules['vqf'], '__version__', '')} VQF.updateBatch (9D)      {best(vq):7.0f} ns/sample")


if __name__ == "__main__":
    main()
