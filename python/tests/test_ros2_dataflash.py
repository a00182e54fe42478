"""hoverlab.read on a ROS 2 bag (MCAP) and an ArduPilot DataFlash log: the committed files, which
Foxglove's mcap-ros2-support and pymavlink wrote from the BROAD 07 excerpt. Arrays in NED / FRD,
the conversion in the notes, the same samples as BROAD's CSV, bad input named."""

import numpy as np
import pytest

import hoverlab
from conftest import BROAD_CSV, DATAFLASH, MCAP


def rotate(q, v):
    w, x, y, z = q
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return r @ v


@pytest.mark.parametrize("path,fmt,tol", [(MCAP, "mcap", 1e-12), (DATAFLASH, "dataflash", 1e-5)], ids=["mcap", "bin"])
def test_both_formats_read_as_the_broad_csv_in_ned(path, fmt, tol):
    rec = hoverlab.read(path)
    csv = hoverlab.read(BROAD_CSV)
    assert rec.format == fmt and len(rec) == len(csv) == 6286
    assert np.max(np.abs(rec.gyr - csv.gyr)) < tol
    assert np.max(np.abs(rec.acc - csv.acc)) < tol
    assert rec.mag is not None
    # Specific force at rest, rotated to NED by the log's reference, reads (0, 0, -g).
    f = np.mean([rotate(rec.quat_ref[k], rec.acc[k]) for k in range(0, 500)], axis=0)
    assert abs(f[2] + 9.82) < 0.15 and abs(f[0]) < 0.15 and abs(f[1]) < 0.15, f
    assert "agreement" in rec.reference_kind
    notes = " ".join(rec.notes)
    assert ("REP 103" in notes) if fmt == "mcap" else ("FRD / NED" in notes), notes


def test_format_and_topics_as_the_cli_flags():
    rec = hoverlab.read(MCAP, format="mcap", topic_imu="/imu/data", topic_mag="/imu/mag", topic_ref="/mocap/pose")
    assert len(rec) == 6286
    with pytest.raises(ValueError, match=r"--topic-imu /imu: the bag has no such topic.*/imu/data \(sensor_msgs/msg/Imu"):
        hoverlab.read(MCAP, topic_imu="/imu")
    with pytest.raises(ValueError, match="not an MCAP file"):
        hoverlab.read(DATAFLASH, format="mcap")


def test_truncated_files_are_errors_or_say_so(tmp_path):
    bag = tmp_path / "cut.mcap"
    bag.write_bytes(MCAP.read_bytes()[:300_000])
    with pytest.raises(ValueError, match="truncated or corrupted"):
        hoverlab.read(bag)
    log = tmp_path / "cut.bin"
    log.write_bytes(DATAFLASH.read_bytes()[:200_001])
    rec = hoverlab.read(log)
    assert 0 < len(rec) < 6286 and "truncated" in rec.notes[0]
