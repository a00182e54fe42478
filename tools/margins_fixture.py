#!/usr/bin/env python3
"""Reference margins for crates/design/tests/margins.rs (the fixture
crates/design/tests/data/margins_reference.json), computed with python-control
and numpy/scipy from the plant as flown and the gains that `hoverlab design
--json` prints. The loops are built here, independently of the Rust code.

    python3 -m venv /tmp/pyctl && /tmp/pyctl/bin/pip install control scipy numpy slycot
    cargo run --release -p hoverlab -- design --json > /tmp/design.json
    /tmp/pyctl/bin/python tools/margins_fixture.py /tmp/design.json \
        > crates/design/tests/data/margins_reference.json

Loops (paper eq. 13 with the motor lag of eq. 12, 16 states; u_c = -L u_p):
  * "lqr12_continuous": the 12-state LQR K (4x12) on the 16-state plant,
    L(s) = [K 0] (sI - A)^-1 B;
  * "dlqr8_sampled_latency_<ms>": the 8-state DLQR K (4x8) on the 12-state lagged
    reduction [W,P,Q,R,Z,phi,theta,psi,w1..w4], zero-order hold at Ts, latency
    tau_d = d Ts + l modelled exactly with past commands as states.
For each loop: per input j (the other three closed) python-control's
stability_margins(returnall=True, method="poly") -> every gain margin with its
phase-crossover frequency, every phase margin with its gain-crossover frequency,
the stability margin (min |1 + L|); the delay margin min PM/w_c over crossovers
with PM > 0; the symmetric disk margin alpha = 1 / max_w |1/(1+L) - 1/2| (MATLAB
diskmargin, skew 0: python-control's disk_margins on a grid, refined with
scipy.optimize.minimize_scalar). For all four inputs at once (the same
perturbation on each): gain margins by bisection on the closed-loop eigenvalues of
A - k B C, phase and delay margins where an eigenvalue of L(jw) crosses |.| = 1
(brentq on the k-th largest modulus), disk margin max over w of
max_i |1/(1 + lambda_i) - 1/2| refined by minimize_scalar; and MATLAB diskmargin's
multiloop disk margin (independent perturbations per channel), 1 / max_w mu(S - I/2)
with mu's upper bound from SLICOT AB13MD (slycot, as python-control's disk_margins
does for MIMO loops), refined by minimize_scalar.

Crossovers are kept in the band the Rust sweep covers: 1e-3 rad/s up to 1e5 rad/s
(continuous) or the Nyquist frequency pi/Ts (sampled).
"""

import json
import sys

import control
import numpy as np
from slycot import ab13md
import scipy
import scipy.linalg
import scipy.optimize

W_MIN = 1e-3
W_MAX_CONT = 1e5
LAG_IDX = [2, 3, 4, 5, 8, 9, 10, 11, 12, 13, 14, 15]


def zoh(a, b, h):
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = a * h
    big[:n, n:] = b * h
    e = scipy.linalg.expm(big)
    return e[:n, :n], e[:n, n:]


def continuous_loop(a, b, k, nsel):
    n = a.shape[0]
    c = np.zeros((4, n))
    c[:, :nsel] = k
    return a.copy(), b.copy(), c


def sampled_loop(a, b, k, ts, latency):
    """x+ = Phi x + G0 u_{k-d} + G1 u_{k-d-1}; slots hold u_{k-1-j}."""
    n = a.shape[0]
    d = int(np.floor(latency / ts + 1e-12))
    l = latency - d * ts
    if l < 1e-12 * ts:
        l = 0.0
    phi, g_full = zoh(a, b, ts)
    if l == 0.0:
        g0, g1 = g_full, np.zeros((n, 4))
    else:
        e_rest, g0 = zoh(a, b, ts - l)
        _, g_l = zoh(a, b, l)
        g1 = e_rest @ g_l
    nslot = d + (1 if l > 0 else 0)
    nz = n + 4 * nslot
    A = np.zeros((nz, nz))
    B = np.zeros((nz, 4))
    A[:n, :n] = phi
    slot = lambda j: n + 4 * j
    if d == 0:
        B[:n, :] = g0
    else:
        A[:n, slot(d - 1):slot(d - 1) + 4] = g0
    if l > 0:
        A[:n, slot(d):slot(d) + 4] = g1
    if nslot > 0:
        B[slot(0):slot(0) + 4, :] = np.eye(4)
        for j in range(1, nslot):
            A[slot(j):slot(j) + 4, slot(j - 1):slot(j - 1) + 4] = np.eye(4)
    C = np.zeros((4, nz))
    C[:, :k.shape[1]] = k
    return A, B, C


def siso(A, B, C, j):
    Aj = A.copy()
    for i in range(4):
        if i != j:
            Aj -= np.outer(B[:, i], C[i, :])
    return Aj, B[:, [j]], C[[j], :]


def response(A, B, C, w, ts):
    z = 1j * w if ts is None else np.exp(1j * w * ts)
    return C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B)


def in_band(w, ts):
    hi = W_MAX_CONT if ts is None else np.pi / ts
    return W_MIN <= w <= hi * (1 + 1e-12)


def grid(ts):
    hi = W_MAX_CONT if ts is None else np.pi / ts
    return np.logspace(np.log10(W_MIN), np.log10(hi), 6000)


def refine_max(f, ws):
    vals = np.array([f(w) for w in ws])
    i = int(np.nanargmax(vals))
    lo, hi = np.log(ws[max(i - 1, 0)]), np.log(ws[min(i + 1, len(ws) - 1)])
    r = scipy.optimize.minimize_scalar(lambda x: -f(np.exp(x)), bounds=(lo, hi), method="bounded",
                                       options={"xatol": 1e-14})
    return max(-r.fun, vals[i])


def tustin_inverse(A, B, C, ts):
    """The continuous system whose response at j nu equals the sampled one at
    z = e^{j w Ts}, nu = (2/Ts) tan(w Ts / 2) (the bilinear map z = (1 + s Ts/2)/(1 - s Ts/2)):
    L_c(s) = (1 - s Ts/2) C ((I - A) + s (Ts/2)(I + A))^-1 B."""
    n = A.shape[0]
    M = 0.5 * ts * (np.eye(n) + A)
    Ac = -np.linalg.solve(M, np.eye(n) - A)
    Bc = np.linalg.solve(M, B)
    Cc = C @ (np.eye(n) - 0.5 * ts * Ac)
    Dc = -0.5 * ts * C @ Bc
    return Ac, Bc, Cc, Dc


def siso_margins(A, B, C, ts):
    """python-control's stability_margins ('poly') on L. Its discrete-time 'poly'
    and 'frd' methods return wrong crossovers on these loops (two poles on the unit
    circle, order 12+): a sampled loop is mapped exactly onto a continuous one by
    the bilinear transform, whose margins are the same complex values at warped
    frequencies, and the frequencies are mapped back."""
    if ts is None:
        sys_ = control.ss(A, B, C, np.zeros((1, 1)))
        gm, pm, sm, wpc, wgc, wms = control.stability_margins(sys_, returnall=True, method="poly")
        gm, pm, sm, wpc, wgc, wms = (np.atleast_1d(x) for x in (gm, pm, sm, wpc, wgc, wms))
    else:
        sys_ = control.ss(A, B, C, np.zeros((1, 1)), ts)
        sysc = control.ss(*tustin_inverse(A, B, C, ts))
        gm, pm, sm, wpc, wgc, wms = control.stability_margins(sysc, returnall=True, method="poly")
        back = lambda nu: 2.0 / ts * np.arctan(np.atleast_1d(nu) * ts / 2.0)
        gm, pm, sm = (np.atleast_1d(x) for x in (gm, pm, sm))
        wpc, wgc, wms = back(wpc), back(wgc), back(wms)
        # the Nyquist frequency (nu = inf): L(-1) is real
        l_nyq = (C @ np.linalg.solve(-np.eye(A.shape[0]) - A, B))[0, 0]
        if l_nyq.real < 0:
            gm = np.append(gm, 1.0 / abs(l_nyq))
            wpc = np.append(wpc, np.pi / ts)
    pcs = [[float(w), float(g)] for w, g in zip(wpc, gm) if in_band(w, ts) and np.isfinite(g)]
    gcs = [[float(w), float(p)] for w, p in zip(wgc, pm) if in_band(w, ts)]
    sms = [float(s) for w, s in zip(wms, sm) if in_band(w, ts)]
    f = lambda w: abs(1.0 / (1.0 + response(A, B, C, w, ts)[0, 0]) - 0.5)
    ws = grid(ts)
    # python-control's disk margin on the grid, then refined
    dm_grid = control.disk_margins(sys_, ws, skew=0.0)[0]
    alpha = 1.0 / refine_max(f, ws)
    assert alpha <= dm_grid * (1 + 1e-9), (alpha, dm_grid)
    up = [g for _, g in pcs if g > 1]
    lo = [g for _, g in pcs if g < 1]
    dms = [np.radians(p) / w for w, p in gcs if p > 0]
    return {
        "phase_crossovers": pcs,
        "gain_crossovers": gcs,
        "gain_margin_upper": min(up) if up else None,
        "gain_margin_lower": max(lo) if lo else None,
        "phase_margin_deg": min((p for _, p in gcs), key=abs) if gcs else None,
        "delay_margin_s": min(dms) if dms else None,
        "stability_margin": min(sms) if sms else None,
        "disk_margin": alpha,
    }


def stable(A, ts):
    e = np.linalg.eigvals(A)
    return bool(np.all(e.real < 0)) if ts is None else bool(np.max(np.abs(e)) < 1)


def uniform_margins(A, B, C, ts):
    BC = B @ C
    st = lambda k: stable(A - k * BC, ts)
    out = {"gain_margin_upper": None, "gain_margin_lower": None}
    if st(1.0):
        ks = 1.01 ** np.arange(1, 700)
        for k0, k1 in zip(np.concatenate([[1.0], ks[:-1]]), ks):
            if not st(k1):
                out["gain_margin_upper"] = scipy.optimize.bisect(lambda k: 0.5 - st(k), k0, k1, xtol=1e-15)
                break
        ks = 1.01 ** -np.arange(1, 700)
        for k0, k1 in zip(np.concatenate([[1.0], ks[:-1]]), ks):
            if not st(k1):
                out["gain_margin_lower"] = scipy.optimize.bisect(lambda k: 0.5 - st(k), k1, k0, xtol=1e-15)
                break
    eig = lambda w: sorted(np.linalg.eigvals(response(A, B, C, w, ts)), key=lambda e: -abs(e))
    ws = grid(ts)
    mods = np.array([[abs(e) for e in eig(w)] for w in ws])
    gcs = []
    for kk in range(mods.shape[1]):
        g = mods[:, kk] - 1.0
        for i in np.where(np.diff(np.sign(g)) != 0)[0]:
            w = scipy.optimize.brentq(lambda w: abs(eig(w)[kk]) - 1.0, ws[i], ws[i + 1], xtol=1e-15, rtol=1e-15)
            e = eig(w)[kk]
            pm = float(np.remainder(np.degrees(np.angle(e)), 360.0) - 180.0)
            gcs.append([float(w), pm])
    gcs.sort()
    dms = [np.radians(p) / w for w, p in gcs if p > 0]
    f = lambda w: max(abs(1.0 / (1.0 + e) - 0.5) for e in eig(w))

    def mu(w):
        s_ = np.linalg.inv(np.eye(4) + response(A, B, C, w, ts))
        return ab13md(s_ - 0.5 * np.eye(4), np.array([1] * 4), np.array([2] * 4))[0]

    ws_mu = ws[::10]
    out["multiloop_disk_margin"] = 1.0 / refine_max(mu, ws_mu)
    # python-control's own MIMO disk margin (AB13MD on a grid) bounds it from above
    sys_ = control.ss(A, B, C, np.zeros((4, 4)), ts) if ts is not None else control.ss(A, B, C, np.zeros((4, 4)))
    dm_grid = control.disk_margins(sys_, ws_mu, skew=0.0)[0]
    assert out["multiloop_disk_margin"] <= dm_grid * (1 + 1e-9), (out["multiloop_disk_margin"], dm_grid)
    out.update({
        "gain_crossovers": gcs,
        "phase_margin_deg": min((p for _, p in gcs), key=abs) if gcs else None,
        "delay_margin_s": min(dms) if dms else None,
        "disk_margin": 1.0 / refine_max(f, ws),
    })
    return out


def loop_entry(name, A, B, C, ts, inputs):
    return {
        "name": name,
        "inputs": inputs,
        "per_input": [siso_margins(*siso(A, B, C, j), ts) for j in range(4)],
        "all_inputs": uniform_margins(A, B, C, ts),
    }


def main():
    d = json.load(open(sys.argv[1]))
    a16 = np.array(d["plant_as_flown"]["A"])
    b16 = np.array(d["plant_as_flown"]["B"])
    k12 = np.array(d["lqr12"]["K"])
    k8 = np.array(d["dlqr8"]["K"])
    ts = d["dlqr8"]["ts_s"]
    a12l = a16[np.ix_(LAG_IDX, LAG_IDX)]
    b12l = b16[LAG_IDX, :]
    loops = [loop_entry("lqr12_continuous", *continuous_loop(a16, b16, k12, 12), None,
                        {"plant": "16", "gain": "lqr12", "ts_s": None, "latency_s": 0.0})]
    for latency in [0.0, 0.005, 0.025]:
        A, B, C = sampled_loop(a12l, b12l, k8, ts, latency)
        loops.append(loop_entry(f"dlqr8_sampled_latency_{latency * 1e3:g}ms", A, B, C, ts,
                                {"plant": "12_lagged", "gain": "dlqr8", "ts_s": ts, "latency_s": latency}))
    out = {
        "source": "tools/margins_fixture.py",
        "python_control": control.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "slycot": __import__("slycot").__version__,
        "plant16": {"A": a16.tolist(), "B": b16.tolist()},
        "lagged12_indices": LAG_IDX,
        "K_lqr12": k12.tolist(),
        "K_dlqr8": k8.tolist(),
        "loops": loops,
    }
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
