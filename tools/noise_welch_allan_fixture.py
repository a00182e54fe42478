#!/usr/bin/env python3
"""Reference Welch PSD and overlapping Allan deviation for
crates/identify/tests/welch_allan_reference.rs (the fixture
crates/identify/tests/data/welch_allan_reference.json), computed by scipy's
`signal.welch` and allantools' `oadev`, independent implementations of what
hoverlab_identify::noise::{welch, allan_deviation} compute (paper section II-C).

    python3 -m venv /tmp/noise-venv && /tmp/noise-venv/bin/pip install numpy scipy allantools
    /tmp/noise-venv/bin/python tools/noise_welch_allan_fixture.py \
        > crates/identify/tests/data/welch_allan_reference.json

The signal (seeded, numpy's PCG64 stream 19): 4096 samples at 100 Hz of white
noise (std 0.3) + a random walk (step std 0.01) + a 7.5 Hz sine (amplitude 0.2) + an
offset 0.05: white, rate-random-walk and a line, so both estimators are exercised
away from their white-noise ideal. The samples are written with 17 significant
digits (the Rust test reads them back exactly).

Welch: Hann window (scipy's periodic 'hann'), 256-sample segments, 50 % overlap,
each segment's mean removed (detrend='constant'), one-sided density.
Allan: allantools.oadev(data_type='freq') at the cluster times m / fs for the
m of hoverlab's log grid (10 per decade, up to N / 10 clusters: the Rust test
asks its own grid and compares at every tau the fixture lists).
"""
import json
import sys

import allantools
import numpy as np
import scipy
from scipy import signal

FS = 100.0
N = 4096
SEGMENT = 256


def main():
    rng = np.random.default_rng(19)
    t = np.arange(N) / FS
    x = (
        0.3 * rng.standard_normal(N)
        + np.cumsum(0.01 * rng.standard_normal(N))
        + 0.2 * np.sin(2 * np.pi * 7.5 * t)
        + 0.05
    )
    # round-trip through the text the fixture holds, so both sides see the same numbers
    x = np.array([float(f"{v:.17g}") for v in x])
    f, pxx = signal.welch(x, fs=FS, window="hann", nperseg=SEGMENT, noverlap=SEGMENT // 2,
                          detrend="constant", return_onesided=True, scaling="density")
    # hoverlab's grid: m = round(10^(j/10)), distinct, m <= N / 10
    ms = []
    j = 0
    while True:
        m = int(round(10 ** (j / 10)))
        if m > N // 10:
            break
        if not ms or ms[-1] != m:
            ms.append(m)
        j += 1
    taus = np.array(ms) / FS
    taus_out, adev, _err, _n = allantools.oadev(x, rate=FS, data_type="freq", taus=taus)
    json.dump(
        {
            "source": "tools/noise_welch_allan_fixture.py: scipy %s signal.welch, allantools %s oadev, numpy %s"
            % (scipy.__version__, getattr(allantools, "__version__", "?"), np.__version__),
            "fs_hz": FS,
            "segment_len": SEGMENT,
            "x": [float(f"{v:.17g}") for v in x],
            "welch": {"freq_hz": f.tolist(), "one_sided": pxx.tolist()},
            "allan": {"tau_s": taus_out.tolist(), "adev": adev.tolist()},
        },
        sys.stdout,
        indent=0,
    )
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
