"""Shared paths and helpers of the hoverlab pytest suite.

The test data are the repository's committed excerpts (a fresh clone has them); the CLI is the
release binary of the same checkout (``cargo build --release -p hoverlab``; ``.ci/run`` builds
it), or ``$HOVERLAB_BIN``.
"""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "crates" / "replay" / "tests" / "data"
BROAD_CSV = DATA / "broad" / "07_undisturbed_fast_rotation_B_excerpt_std.csv"
BROAD_HDF5 = DATA / "broad" / "07_undisturbed_fast_rotation_B_excerpt.hdf5"
ULOG = DATA / "px4" / "sample_excerpt.ulg"
MCAP = DATA / "ros2" / "broad07_excerpt.mcap"
DATAFLASH = DATA / "ardupilot" / "broad07_excerpt.bin"
SYNTHETIC = ROOT / "crates" / "flight" / "tests" / "data" / "synthetic_imu_100hz.csv"
SHARED = pathlib.Path(os.environ.get("HOVERLAB_DATA", ROOT.parent / "shared" / "data"))


def cli_path() -> pathlib.Path:
    p = pathlib.Path(os.environ.get("HOVERLAB_BIN", ROOT / "target" / "release" / "hoverlab"))
    if not p.is_file():
        pytest.fail(f"the hoverlab CLI is not built at {p}: run `cargo build --release -p hoverlab` (or set HOVERLAB_BIN)")
    return p


def cli_json(*args: str) -> dict:
    out = subprocess.run([str(cli_path()), *args, "--json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.fixture(scope="session")
def cli():
    return cli_json
