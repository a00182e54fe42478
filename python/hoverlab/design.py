"""LQR design on numpy arrays: Riccati solvers, continuous and discrete LQR, zero-order-hold
discretization, and the paper's linear model with its two gains. Computed by
``hoverlab-design`` (Rust); every input error is a ``ValueError`` naming the matrix.

>>> import numpy as np
>>> from hoverlab import design
>>> K, X, E = design.lqr(np.array([[0.0]]), np.array([[1.0]]), np.array([[4.0]]), np.array([[1.0]]))
>>> round(float(K[0, 0]), 9)
2.0
"""

from __future__ import annotations

import os
from typing import Any, Optional, Tuple

import numpy as np

from . import _hoverlab

__all__ = ["care", "dare", "lqr", "dlqr", "c2d", "paper_model"]


def _m(x: Any, name: str) -> np.ndarray:
    try:
        a = np.ascontiguousarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not a matrix of numbers ({e})") from None
    if a.ndim == 0:
        a = a.reshape(1, 1)
    if a.ndim == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D matrix, got shape {a.shape}")
    return a


def care(A: Any, B: Any, Q: Any, R: Any) -> np.ndarray:
    """The stabilizing solution X of AᵀX + XA − XBR⁻¹BᵀX + Q = 0 (scipy's ``solve_continuous_are``)."""
    return _hoverlab._riccati(False, _m(A, "A"), _m(B, "B"), _m(Q, "Q"), _m(R, "R"))


def dare(A: Any, B: Any, Q: Any, R: Any) -> np.ndarray:
    """The stabilizing solution X of AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q = 0 (scipy's ``solve_discrete_are``)."""
    return _hoverlab._riccati(True, _m(A, "A"), _m(B, "B"), _m(Q, "Q"), _m(R, "R"))


def lqr(A: Any, B: Any, Q: Any, R: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous LQR for u = −Kx: ``(K, X, E)`` with K = R⁻¹BᵀX, X the CARE solution and E the
    closed-loop eigenvalues of A − BK (as python-control's ``lqr``)."""
    return _hoverlab._lqr(False, _m(A, "A"), _m(B, "B"), _m(Q, "Q"), _m(R, "R"))


def dlqr(A: Any, B: Any, Q: Any, R: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discrete LQR for u = −Kx: ``(K, X, E)`` with K = (R + BᵀXB)⁻¹BᵀXA, X the DARE solution and
    E the eigenvalues of A − BK."""
    return _hoverlab._lqr(True, _m(A, "A"), _m(B, "B"), _m(Q, "Q"), _m(R, "R"))


def c2d(A: Any, B: Any, dt: float) -> Tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization at period ``dt`` (s): ``(Ad, Bd)`` (scipy's
    ``cont2discrete(..., method="zoh")``)."""
    return _hoverlab._c2d(_m(A, "A"), _m(B, "B"), float(dt))


def paper_model(vehicle: Optional[Any] = None) -> dict:
    """The paper's linear model about hover (eq. 13) and its two gains, for the paper's prototype
    (None), a vehicle TOML file (path), or a dict with the TOML names.

    Returns ``A`` (12×12), ``B`` (12×4, per µs), ``C``, ``D``, the state/input/output names,
    ``pwm0_us``, the 8-state ``A8``/``B8``, ``K_lqr12`` (eq. 14) and ``K_dlqr8`` (eq. 25, at
    ``dlqr8_ts_s``)."""
    if vehicle is None:
        return _hoverlab._paper_model(None, None)
    if isinstance(vehicle, (str, os.PathLike)):
        return _hoverlab._paper_model(os.fspath(vehicle), None)
    from . import _toml_of

    return _hoverlab._paper_model(None, _toml_of(vehicle, "vehicle"))
