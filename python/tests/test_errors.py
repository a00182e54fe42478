"""Bad input raises the right Python exception, naming the argument, file, line or field."""

import numpy as np
import pytest

import hoverlab
from conftest import BROAD_CSV, ULOG

G = np.zeros((10, 3))
A = np.tile([0.0, 0.0, -9.81], (10, 1))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(gyr=np.zeros((10, 2)), acc=A), "gyr"),
        (dict(gyr=G, acc=np.zeros((9, 3))), "acc"),
        (dict(gyr=G, acc=A, mag=np.zeros((10, 4))), "mag"),
        (dict(gyr=G, acc=A, dt=-0.01), "dt"),
        (dict(gyr=G, acc=A, dt=[0.01] * 9), "dt"),
        (dict(gyr=G, acc=A, filter="kalman"), "filter"),
        (dict(gyr=G, acc=A, frame="nwu"), "frame"),
        (dict(gyr=G, acc=A, init="zero"), "init"),
        (dict(gyr=G, acc=A, params={"acc_noise_densty": 0.1}), "acc_noise_densty"),
        (dict(gyr=G, acc=A, params={"mekf": {"gravity": "heavy"}}), "params"),
        (dict(gyr="abc", acc=A), "gyr"),
    ],
)
def test_estimate_rejects_bad_arguments(kwargs, match):
    kwargs.setdefault("dt", 0.01)
    with pytest.raises(ValueError, match=match):
        hoverlab.estimate(**kwargs)


def test_estimator_and_metric_reject_bad_arguments():
    with pytest.raises(ValueError, match="dt"):
        hoverlab.Estimator("mekf", 0.0)
    with pytest.raises(ValueError, match="filter"):
        hoverlab.Estimator("vqf", 0.01)
    e = hoverlab.Estimator("mekf", 0.01)
    with pytest.raises(ValueError, match="acc"):
        e.update([0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="q_ref"):
        hoverlab.broad_metric(np.tile([1.0, 0, 0, 0], (5, 1)), np.tile([1.0, 0, 0, 0], (4, 1)))
    with pytest.raises(ValueError, match="q_est"):
        hoverlab.broad_metric(np.zeros((5, 4)), np.tile([1.0, 0, 0, 0], (5, 1)))
    with pytest.raises(ValueError, match="movement"):
        hoverlab.broad_metric(np.tile([1.0, 0, 0, 0], (5, 1)), np.tile([1.0, 0, 0, 0], (5, 1)), [1, 0])


def test_read_errors_name_the_file_line_and_column(tmp_path):
    with pytest.raises(FileNotFoundError):
        hoverlab.read(tmp_path / "missing.csv")
    lines = BROAD_CSV.read_text().splitlines()
    cols = lines[2].split(",")
    cols[3] = "abc"
    lines[2] = ",".join(cols)
    bad = tmp_path / "bad_std.csv"
    bad.write_text("\n".join(lines[:50]) + "\n")
    with pytest.raises(ValueError, match=r"bad_std.csv.*line 3, column 4 \(gyr_z\)"):
        hoverlab.read(bad)
    with pytest.raises(ValueError, match="format"):
        hoverlab.read(BROAD_CSV, format="xlsx")
    # A corrupted ULog is refused; a truncated one is read and says so.
    b = ULOG.read_bytes()
    (tmp_path / "x.ulg").write_bytes(b"XLog" + b[4:])
    with pytest.raises(ValueError):
        hoverlab.read(tmp_path / "x.ulg")
    (tmp_path / "cut.ulg").write_bytes(b[: len(b) * 2 // 3 + 1])
    rec = hoverlab.read(tmp_path / "cut.ulg")
    assert "ULog truncated" in rec.notes[0] and len(rec) < len(hoverlab.read(ULOG))


def test_bom_quoted_and_crlf_csvs_read_as_the_plain_one(tmp_path):
    text = BROAD_CSV.read_text()
    lines = text.splitlines()
    variants = {
        "bom_std.csv": "\ufeff" + text,
        "quoted_std.csv": "\n".join([",".join(f'"{c}"' for c in lines[0].split(","))] + lines[1:]) + "\n",
        "crlf_std.csv": "\r\n".join(lines) + "\r\n",
    }
    plain = hoverlab.read(BROAD_CSV, frame="enu")
    for name, t in variants.items():
        p = tmp_path / name
        p.write_bytes(t.encode("utf-8"))
        r = hoverlab.read(p, frame="enu")
        for k in ("t_s", "gyr", "acc", "mag", "movement"):
            assert np.array_equal(getattr(r, k), getattr(plain, k)), (name, k)
        assert np.array_equal(r.quat_ref, plain.quat_ref, equal_nan=True), name
