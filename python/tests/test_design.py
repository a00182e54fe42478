"""hoverlab.design against scipy on random (seeded) systems, and its errors."""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.signal import cont2discrete

from hoverlab import design


def systems(seed, count=25):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(1, 7))
        m = int(rng.integers(1, 4))
        a = rng.normal(size=(n, n))
        b = rng.normal(size=(n, m))
        mq = rng.normal(size=(n, n))
        mr = rng.normal(size=(m, m))
        q = mq @ mq.T + 0.1 * np.eye(n)
        r = mr @ mr.T + 0.1 * np.eye(m)
        yield a, b, q, r


def close(x, y, tol):
    return np.max(np.abs(x - y)) <= tol * max(1.0, np.max(np.abs(y)))


def test_lqr_and_care_equal_scipy():
    for a, b, q, r in systems(1):
        x_ref = sla.solve_continuous_are(a, b, q, r)
        k_ref = np.linalg.solve(r, b.T @ x_ref)
        k, x, e = design.lqr(a, b, q, r)
        assert close(x, x_ref, 1e-8) and close(k, k_ref, 1e-8)
        assert close(design.care(a, b, q, r), x_ref, 1e-8)
        e_ref = np.linalg.eigvals(a - b @ k_ref)
        assert close(np.sort_complex(e), np.sort_complex(e_ref), 1e-7)
        assert np.all(e.real < 0)


def test_dlqr_and_dare_equal_scipy():
    for a, b, q, r in systems(2):
        a = a / (1.0 + np.max(np.abs(np.linalg.eigvals(a))))  # some stable, some not after scaling
        a = a * 1.5
        x_ref = sla.solve_discrete_are(a, b, q, r)
        k_ref = np.linalg.solve(r + b.T @ x_ref @ b, b.T @ x_ref @ a)
        k, x, e = design.dlqr(a, b, q, r)
        assert close(x, x_ref, 1e-8) and close(k, k_ref, 1e-8)
        assert close(design.dare(a, b, q, r), x_ref, 1e-8)
        assert np.all(np.abs(e) < 1)


def test_c2d_equals_scipys_zero_order_hold():
    for a, b, _, _ in systems(3, 10):
        ad_ref, bd_ref, *_ = cont2discrete((a, b, np.eye(a.shape[0]), np.zeros_like(b)), 0.02, method="zoh")
        ad, bd = design.c2d(a, b, 0.02)
        assert close(ad, ad_ref, 1e-10) and close(bd, bd_ref, 1e-10)


def test_the_paper_model_and_its_gains():
    m = design.paper_model()
    assert m["A"].shape == (12, 12) and m["B"].shape == (12, 4) and m["C"].shape == (6, 12)
    assert m["K_lqr12"].shape == (4, 12) and m["K_dlqr8"].shape == (4, 8)
    assert np.all(np.linalg.eigvals(m["A"] - m["B"] @ m["K_lqr12"]).real < 0)
    ad, bd = design.c2d(m["A8"], m["B8"], m["dlqr8_ts_s"])
    assert np.all(np.abs(np.linalg.eigvals(ad - bd @ m["K_dlqr8"])) < 1)
    assert m["states"][9] == "phi"


def test_bad_input_raises_value_error_naming_the_matrix():
    with pytest.raises(ValueError, match="A"):
        design.lqr(np.ones((2, 3)), np.ones((2, 1)), np.eye(2), np.eye(1))
    with pytest.raises(ValueError, match="R"):
        design.lqr(np.eye(2), np.ones((2, 1)), np.eye(2), -np.eye(1))
    with pytest.raises(ValueError, match="B"):
        design.care(np.eye(2), [[1.0, float("nan")], [0, 1]], np.eye(2), np.eye(2))
    with pytest.raises(ValueError):
        design.c2d(np.eye(2), np.ones((2, 1)), -1.0)
    with pytest.raises(FileNotFoundError):
        design.paper_model("/nonexistent/vehicle.toml")
    with pytest.raises(ValueError, match="vehicle"):
        design.paper_model({"no_such_section": {"x": 1.0}})
