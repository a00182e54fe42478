"""The stateful Estimator equals the batch estimate; frames; flags; simulate."""

import numpy as np
import pytest

import hoverlab
from conftest import BROAD_CSV, SYNTHETIC


def test_sample_by_sample_equals_the_batch():
    rec = hoverlab.read(SYNTHETIC)
    n = 800
    g, a, m = rec.gyr[:n], rec.acc[:n], rec.mag[:n]
    dt = 0.01
    batch = hoverlab.estimate(g, a, m, dt=dt, filter="mekf", init="filter")
    est = hoverlab.Estimator("mekf", dt)
    quats, biases = [], []
    for k in range(n):
        est.update(g[k], a[k], m[k])
        quats.append(est.quat)
        biases.append(est.bias)
    assert np.array_equal(np.array(quats), batch["quat"])
    assert np.array_equal(np.array(biases), batch["bias"])
    # update_batch after reset: the same again.
    est.reset()
    again = est.update_batch(g, a, m)
    assert np.array_equal(again["quat"], batch["quat"])
    for k in batch["flags"]:
        assert np.array_equal(again["flags"][k], batch["flags"][k])
    assert batch["sigma_deg"].shape == (n, 3) and np.all(batch["sigma_deg"] > 0)
    assert hoverlab.estimate(g, a, m, dt=dt, filter="madgwick")["bias"] is None
    assert hoverlab.Estimator("madgwick", dt).bias is None


def test_enu_arrays_in_give_the_enu_attitude_out():
    rec = hoverlab.read(BROAD_CSV)
    ned = hoverlab.estimate(rec.gyr, rec.acc, rec.mag, dt=rec.dt, filter="mahony")
    # The same samples in the z-up sensor frame: (x, -y, -z).
    flip = np.array([1.0, -1.0, -1.0])
    enu = hoverlab.estimate(rec.gyr * flip, rec.acc * flip, rec.mag * flip, dt=rec.dt, filter="mahony", frame="enu")
    # q_ES = q_NE⁻¹ ⊗ q_NB ⊗ q_SB⁻¹ with q_NE = (0, 1/√2, 1/√2, 0), q_SB = (0, 1, 0, 0).
    def mul(p, q):
        w1, x1, y1, z1 = p.T
        w2, x2, y2, z2 = q.T
        return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)
    h = np.sqrt(0.5)
    q_en = np.tile([0.0, -h, -h, 0.0], (len(rec), 1))
    q_bs = np.tile([0.0, -1.0, 0.0, 0.0], (len(rec), 1))
    want = mul(mul(q_en, ned["quat"]), q_bs)
    dot = np.abs(np.sum(want * enu["quat"], axis=1))
    assert np.all(dot > 1 - 1e-12)
    # The ENU estimate, level at rest, has gravity along its z (up) axis: w ≈ ±1 for no tilt... and
    # its bias is the NED one in sensor axes.
    assert np.allclose(enu["bias"], ned["bias"] * flip, atol=1e-12)


def test_simulate_runs_a_scenario_dict():
    sc = {
        "name": "short-hover",
        "duration_s": 3.0,
        "seed": 1,
        "calibration_s": 2.0,
        "rates": {"physics_hz": 1000.0, "sensor_hz": 100.0, "control_hz": 50.0},
        "controller": {"kind": "dlqr8", "feedback": "ekf"},
        "initial": {"pos_ned_m": [0.0, 0.0, -1.0], "euler_deg": [0.0, 0.0, 0.0]},
        "reference": [{"t_s": 0.0, "z_m": -1.0}],
    }
    runs = hoverlab.simulate(sc, seeds=2)
    assert [r["trial"] for r in runs] == [0, 1]
    assert not runs[0]["diverged"]
    arrays = [k for k, v in runs[0].items() if isinstance(v, np.ndarray)]
    assert len(arrays) > 5 and all(len(runs[0][k]) == len(runs[0][arrays[0]]) for k in arrays)
    with pytest.raises(ValueError, match="scenario"):
        hoverlab.simulate({"name": "x", "no_such_key": 1.0})
    with pytest.raises(FileNotFoundError):
        hoverlab.simulate("/nonexistent/scenario.toml")


def test_euler_angles_are_scipys_zyx_of_the_quaternion():
    from scipy.spatial.transform import Rotation

    rec = hoverlab.read(BROAD_CSV)
    out = hoverlab.estimate(rec.gyr, rec.acc, rec.mag, dt=rec.dt, filter="mekf")
    q = out["quat"]
    ypr = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)
    rpy = ypr[:, ::-1]
    d = out["euler_deg"] - rpy
    d = (d + 180.0) % 360.0 - 180.0
    assert np.max(np.abs(d)) < 1e-9
    assert np.max(np.abs(out["euler_deg"][:, 1])) > 10.0  # the trial tilts: a test that can fail
