"""hoverlab.read + hoverlab.estimate + hoverlab.broad_metric give the CLI's scores on the same
files, to 1e-12 deg: the same readers, the same start, the same filter arithmetic."""

import pytest

import hoverlab
from conftest import BROAD_CSV, BROAD_HDF5, DATAFLASH, MCAP, SYNTHETIC, ULOG

FILTERS = [f for f in hoverlab.FILTERS if f != "linear-kf"]


def python_scores(path, filt, init):
    rec = hoverlab.read(path)
    out = hoverlab.estimate(rec.gyr, rec.acc, rec.mag, dt=rec.dt, filter=filt, init=init)
    return hoverlab.broad_metric(out["quat"], rec.quat_ref, rec.movement)


@pytest.mark.parametrize("path", [BROAD_CSV, BROAD_HDF5, ULOG, MCAP, DATAFLASH, SYNTHETIC], ids=lambda p: p.name)
@pytest.mark.parametrize("init", ["calibration", "sensors"])
def test_every_filter_scores_as_the_cli(cli, path, init):
    report = cli("estimate", "--input", str(path), "--init", init)
    by_name = {f["name"]: f for f in report["filters"]}
    assert set(FILTERS) <= set(by_name), by_name.keys()
    for filt in FILTERS:
        want = by_name[filt]
        got = python_scores(path, filt, init)
        assert got["scored_samples"] == want["scored_samples"], filt
        assert got["skipped_samples"] == want["skipped_samples"], filt
        for key in ("total", "inclination", "heading"):
            w = want["rmse_deg"][key]
            g = got[f"{key}_rmse_deg"]
            assert abs(g - w) <= 1e-12, f"{path.name} {filt} {key}: python {g!r} vs cli {w!r}"


def test_the_recording_carries_what_the_file_has():
    rec = hoverlab.read(BROAD_CSV)
    assert len(rec) == 6286 and rec.format == "csv" and rec.frame == "enu"
    assert rec.gyr.shape == (6286, 3) and rec.quat_ref.shape == (6286, 4)
    assert rec.movement.sum() == 3856
    assert rec.pwm_us is None
    assert any("ENU" in n for n in rec.notes)
    # Specific force at rest, rotated to NED by the reference, reads (0, 0, -g).
    import numpy as np

    w, x, y, z = rec.quat_ref[0]
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    f = r @ rec.acc[:200].mean(axis=0)
    assert abs(f[2] + 9.8) < 0.2 and abs(f[0]) < 0.2 and abs(f[1]) < 0.2
    u = hoverlab.read(ULOG)
    assert u.format == "ulog" and "not ground truth" in u.reference_kind


@pytest.mark.parametrize("path", [BROAD_CSV, SYNTHETIC], ids=lambda p: p.name)
def test_the_reference_timing_is_the_clis(cli, path):
    """The clock offset Recording.reference_timing measures is the one `estimate` reports (the
    same code; its accuracy is tested in Rust against a known offset), and both omit it where the
    timing cannot be trusted (the synthetic sequence's noisy gyro)."""
    report = cli("estimate", "--input", str(path), "--filter", "mekf")
    got = hoverlab.read(path).reference_timing()
    want = report.get("reference_timing")
    if want is None:
        assert got is None
        return
    assert got is not None and got["samples"] == want["samples"]
    for key in ("shift_ms", "std_ms", "residual_dps", "residual_unshifted_dps"):
        assert abs(got[key] - want[key]) <= 1e-12, key
