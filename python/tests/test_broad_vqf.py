"""A vqf user's BROAD arrays: the raw ENU columns of the committed BROAD excerpt, as
numpy.loadtxt reads them, go into hoverlab.estimate(frame="enu") and hoverlab.broad_metric and
give `hoverlab evaluate`'s scores; vqf's own estimate on the same arrays is scored by
broad_metric as BROAD's formulas (an independent numpy transcription of broad_utils.py) score it."""

import json

import numpy as np
import pytest
from vqf import VQF

import hoverlab
from conftest import BROAD_CSV, SHARED


def raw_broad(path):
    """The columns of a BROAD _std.csv as a vqf user has them (sensor frame z up, ENU world)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    col = {h: i for i, h in enumerate(header)}
    pick = lambda *names: np.ascontiguousarray(d[:, [col[n] for n in names]])
    t = d[:, col["t_s"]]
    return dict(
        t=t,
        gyr=pick("gyr_x", "gyr_y", "gyr_z"),
        acc=pick("acc_x", "acc_y", "acc_z"),
        mag=pick("mag_x", "mag_y", "mag_z"),
        quat=pick("quat_w", "quat_x", "quat_y", "quat_z"),
        movement=d[:, col["movement"]] > 0.5,
    )


def steps(t):
    """The CLI's dt: the step from the previous sample, the first taking the second's."""
    dt = np.diff(t)
    return np.concatenate([dt[:1], dt])


def broad_utils_rmse(q_est, q_ref, movement):
    """BROAD's metric as its example_code/broad_utils.py writes it (acos forms)."""
    w1, x1, y1, z1 = q_est.T
    w2, x2, y2, z2 = q_ref.T * np.array([[1], [-1], [-1], [-1]])  # q_ref⁻¹
    # q_err = q_est ⊗ q_ref⁻¹
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    total = np.rad2deg(2 * np.arccos(np.clip(np.abs(w), -1, 1)))
    heading = np.rad2deg(2 * np.arctan(np.abs(z / w)))
    inclination = np.rad2deg(2 * np.arccos(np.clip(np.sqrt(w * w + z * z), -1, 1)))
    ok = movement & ~np.isnan(q_ref).any(axis=1)
    rms = lambda e: float(np.sqrt(np.mean(e[ok] ** 2)))
    return rms(total), rms(inclination), rms(heading)


def test_a_vqf_users_arrays_give_hoverlab_evaluates_scores(cli):
    b = raw_broad(BROAD_CSV)
    out = hoverlab.estimate(b["gyr"], b["acc"], b["mag"], dt=steps(b["t"]), filter="mekf", frame="enu")
    got = hoverlab.broad_metric(out["quat"], b["quat"], b["movement"])
    want = cli("evaluate", str(BROAD_CSV), "--filter", "mekf")
    m = want["mean"]["mekf"]
    assert m["recordings"] == 1
    for key in ("total", "inclination", "heading"):
        assert abs(got[f"{key}_rmse_deg"] - m[key]) <= 1e-12, (key, got[f"{key}_rmse_deg"], m[key])
    assert got["scored_samples"] == want["recordings"][0]["filters"][0]["scored_samples"]
    # The same trial through hoverlab.read (NED arrays) scores the same.
    rec = hoverlab.read(BROAD_CSV)
    ned = hoverlab.estimate(rec.gyr, rec.acc, rec.mag, dt=rec.dt, filter="mekf")
    again = hoverlab.broad_metric(ned["quat"], rec.quat_ref, rec.movement)
    assert abs(again["total_rmse_deg"] - got["total_rmse_deg"]) < 1e-9


def test_vqf_scored_by_broad_metric_as_broads_own_formulas_score_it():
    b = raw_broad(BROAD_CSV)
    ts = float(np.median(np.diff(b["t"])))
    v = VQF(ts)
    res = v.updateBatch(b["gyr"], b["acc"], b["mag"])
    q = np.ascontiguousarray(res["quat9D"])
    got = hoverlab.broad_metric(q, b["quat"], b["movement"])
    total, incl, head = broad_utils_rmse(q, b["quat"], b["movement"])
    # acos loses precision near 1 (about 1e-8 rad per sample): agreement to 1e-5 deg.
    assert abs(got["total_rmse_deg"] - total) < 1e-5
    assert abs(got["inclination_rmse_deg"] - incl) < 1e-5
    assert abs(got["heading_rmse_deg"] - head) < 1e-5
    assert got["total_rmse_deg"] < 5.0, got
    # Per-sample errors too.
    ok = b["movement"]
    assert np.all(np.isfinite(got["total_deg"][ok]))


def test_vqf_on_the_full_trial_07_reproduces_broads_published_vqf_score():
    """Needs the developer data set (../shared/data or $HOVERLAB_DATA): run by .ci/run when it is there."""
    trial = SHARED / "broad" / "07_undisturbed_fast_rotation_B_std.csv"
    if not trial.is_file():
        pytest.skip(f"developer data set not at {trial} (set HOVERLAB_DATA)")
    ref = json.loads((SHARED / "broad" / "vqf_reference.json").read_text())["trials"]["07_undisturbed_fast_rotation_B"]
    b = raw_broad(trial)
    v = VQF(float(np.median(np.diff(b["t"]))))
    q = np.ascontiguousarray(v.updateBatch(b["gyr"], b["acc"], b["mag"])["quat9D"])
    got = hoverlab.broad_metric(q, b["quat"], b["movement"])
    for key in ("total", "inclination", "heading"):
        assert abs(got[f"{key}_rmse_deg"] - ref["vqf_online"][key]) < 6e-4, (key, got, ref)
