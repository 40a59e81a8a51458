"""Linear Kalman filter with known inputs, and its steady-state form.

Model (any consistent units; every vector in the frame of the model's state)::

    x_{k+1} = A x_k + B u_k + w_k,     w_k ~ (0, Q)
    y_k     = C x_k + v_k,             v_k ~ (0, R)

One cycle is ``predict(u)`` (time update with the input actually applied over the interval)
then ``update(y)`` (measurement update). The time-varying filter propagates the covariance
(Joseph form, which stays symmetric positive semi-definite); the steady-state filter uses the
constant gain ``L = P C^T (C P C^T + R)^-1`` with ``P`` the prior covariance solving the
filtering Riccati equation ``P = A (P - P C^T (C P C^T + R)^-1 C P) A^T + Q``
(:func:`steady_state_gain`, SciPy's ``solve_discrete_are`` on the dual problem).

Bounded noises: a variable uniform on ``[-h, h]`` has variance ``h^2 / 3``
(:func:`uniform_covariance`); this is how the IBS scenario turns its W sources and sensor
bounds into ``Q`` and ``R``. The guarantee on the error does not rest on these covariances
(they only choose the gain): see :mod:`proxops.estimation.error_bound`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import solve_discrete_are

from proxops.validation import InputError, require_finite

__all__ = ["KalmanFilter", "SteadyStateKalmanFilter", "steady_state_gain", "uniform_covariance"]


def uniform_covariance(half_widths: ArrayLike) -> np.ndarray:
    """Diagonal covariance of independent uniform variables on ``[-h_i, h_i]``: ``h_i^2 / 3``."""
    h = np.atleast_1d(require_finite("half_widths", half_widths)).astype(float)
    if h.ndim != 1 or np.any(h < 0.0):
        raise InputError("half_widths", h, "must be a 1-D array of bounds >= 0")
    return np.diag(h * h / 3.0)


def _matrix(name: str, M: ArrayLike, shape: tuple[int | None, int | None]) -> np.ndarray:
    M = np.atleast_2d(require_finite(name, M)).astype(float)
    for k, s in enumerate(shape):
        if s is not None and M.shape[k] != s:
            raise InputError(name, M.shape, f"must have shape {shape} (None: any)")
    return M


def _psd(name: str, M: np.ndarray, strict: bool) -> None:
    if M.shape[0] != M.shape[1] or not np.allclose(M, M.T, atol=1e-12 * max(1.0, abs(M).max())):
        raise InputError(name, M.shape, "must be a symmetric square matrix")
    lam = np.linalg.eigvalsh(M)
    if (strict and lam.min() <= 0.0) or lam.min() < -1e-12 * max(1.0, lam.max()):
        rule = "must be positive definite" if strict else "must be positive semi-definite"
        raise InputError(name, float(lam.min()), rule)


@dataclass(frozen=True)
class _Model:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    R: np.ndarray


def _model(A: ArrayLike, B: ArrayLike, C: ArrayLike, Q: ArrayLike, R: ArrayLike) -> _Model:
    A = _matrix("A", A, (None, None))
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError("A", A.shape, "must be square")
    B = _matrix("B", B, (n, None))
    C = _matrix("C", C, (None, n))
    Q = _matrix("Q", Q, (n, n))
    R = _matrix("R", R, (C.shape[0], C.shape[0]))
    _psd("Q", Q, strict=False)
    _psd("R", R, strict=True)
    return _Model(A, B, C, Q, R)


def steady_state_gain(A: ArrayLike, C: ArrayLike, Q: ArrayLike, R: ArrayLike
                      ) -> tuple[np.ndarray, np.ndarray]:
    """``(L, P)``: steady-state Kalman gain and prior covariance of ``(A, C, Q, R)``.

    ``P`` solves ``P = A P A^T - A P C^T (C P C^T + R)^-1 C P A^T + Q`` (the dual of the
    control DARE), ``L = P C^T (C P C^T + R)^-1`` is the measurement-update gain
    (``x^+ = x^- + L (y - C x^-)``). Requires ``(A, C)`` detectable and ``(A, Q^1/2)``
    stabilizable on the unit circle.
    """
    A = _matrix("A", A, (None, None))
    n = A.shape[0]
    C = _matrix("C", C, (None, n))
    Q = _matrix("Q", Q, (n, n))
    R = _matrix("R", R, (C.shape[0], C.shape[0]))
    _psd("Q", Q, strict=False)
    _psd("R", R, strict=True)
    try:
        P = solve_discrete_are(A.T, C.T, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise InputError("(A, C, Q, R)", "-", f"no stabilizing Riccati solution: {exc}") from None
    P = 0.5 * (P + P.T)
    L = np.linalg.solve(C @ P @ C.T + R, C @ P).T
    return L, P


class KalmanFilter:
    """Time-varying linear Kalman filter with known inputs (module docstring).

    ``x0``, ``P0``: initial estimate and covariance (before the first ``update``).
    """

    def __init__(self, A: ArrayLike, B: ArrayLike, C: ArrayLike, Q: ArrayLike, R: ArrayLike,
                 x0: ArrayLike, P0: ArrayLike) -> None:
        self.model = _model(A, B, C, Q, R)
        n = self.model.A.shape[0]
        x0 = np.atleast_1d(require_finite("x0", x0)).astype(float)
        if x0.shape != (n,):
            raise InputError("x0", x0.shape, f"must have shape ({n},)")
        P0 = _matrix("P0", P0, (n, n))
        _psd("P0", P0, strict=False)
        self.x = x0.copy()
        self.P = P0.copy()

    def predict(self, u: ArrayLike) -> np.ndarray:
        """Time update with the applied input ``u``: ``x = A x + B u``, ``P = A P A^T + Q``."""
        m = self.model
        self.x = m.A @ self.x + m.B @ np.asarray(u, float)
        self.P = m.A @ self.P @ m.A.T + m.Q
        return self.x

    def update(self, y: ArrayLike) -> np.ndarray:
        """Measurement update with ``y`` (Joseph form of the covariance)."""
        m = self.model
        S = m.C @ self.P @ m.C.T + m.R
        L = np.linalg.solve(S, m.C @ self.P).T
        self.x = self.x + L @ (np.asarray(y, float) - m.C @ self.x)
        ImLC = np.eye(self.x.size) - L @ m.C
        self.P = ImLC @ self.P @ ImLC.T + L @ m.R @ L.T
        return self.x


class SteadyStateKalmanFilter:
    """Constant-gain form: ``L`` from :func:`steady_state_gain` (or given).

    The error ``e = x - x_hat`` after an update obeys ``e+ = (I - L C)(A e + w) - L v+``
    whatever the noises are; :func:`proxops.estimation.estimation_error_bound` bounds it.
    ``x0``: initial estimate (after the first measurement if ``initialized``).
    """

    def __init__(self, A: ArrayLike, B: ArrayLike, C: ArrayLike, Q: ArrayLike, R: ArrayLike,
                 L: ArrayLike | None = None) -> None:
        self.model = _model(A, B, C, Q, R)
        n = self.model.A.shape[0]
        if L is None:
            self.L, self.P_prior = steady_state_gain(self.model.A, self.model.C, self.model.Q,
                                                     self.model.R)
        else:
            self.L = _matrix("L", L, (n, self.model.C.shape[0]))
            self.P_prior = None
        self.x: np.ndarray | None = None

    @property
    def error_matrix(self) -> np.ndarray:
        """``(I - L C) A``: the transition of the estimation error."""
        m = self.model
        return (np.eye(m.A.shape[0]) - self.L @ m.C) @ m.A

    def initialize(self, x0: ArrayLike) -> None:
        """Set the estimate (e.g. from the first measurement)."""
        self.x = np.atleast_1d(require_finite("x0", x0)).astype(float).copy()

    def predict(self, u: ArrayLike) -> np.ndarray:
        """Time update with the applied input ``u``."""
        if self.x is None:
            raise InputError("x", None, "the filter must be initialized before predict")
        self.x = self.model.A @ self.x + self.model.B @ np.asarray(u, float)
        return self.x

    def update(self, y: ArrayLike) -> np.ndarray:
        """Measurement update ``x = x + L (y - C x)``."""
        if self.x is None:
            raise InputError("x", None, "the filter must be initialized before update")
        self.x = self.x + self.L @ (np.asarray(y, float) - self.model.C @ self.x)
        return self.x
