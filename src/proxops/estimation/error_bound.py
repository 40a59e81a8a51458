"""Guaranteed bound of the estimation error of a constant-gain filter (set-membership).

With the filter ``x_hat+ = A x_hat + B u + L (y+ - C (A x_hat + B u))`` on the plant
``x+ = A x + B u + w``, ``y = C x + v``, the error ``e = x - x_hat`` obeys, for *any* input::

    e_{k+1} = M e_k + (I - L C) w_k - L v_{k+1},      M = (I - L C) A,

so if ``w_k`` lies in the box of half-widths ``h_w`` and ``v_k`` in that of ``h_v``, the set
of errors reachable at step k is ``M^k E_0 (+) sum_{j<k} M^j ((I - L C) W (+) (-L) V)``
(Minkowski sums). Its tightest enclosing box has the half-widths (per component i)::

    h_k = |M^k| h_0 + sum_{j<k} ( |M^j (I - L C)| h_w + |M^j L| h_v )

(``|.|`` element-wise: the support function of a linear image of a centred box). The bound
returned is ``sup_k h_k`` (every step, transient included) and ``h_inf`` (the limit: the box
hull of the minimal robust positively invariant set of the error). The series is summed to
step K where ``alpha = ||M^K||_inf`` is small and the tail is bounded rigorously:
``sum_{j>=K} |M^j g| <= |M^K| s_inf``, ``||s_inf||_inf <= ||s_K||_inf / (1 - alpha)``.

The controller then sees the estimate, whose one-step mismatch
``w_hat = x_hat+ - A x_hat - B u`` equals ``w + A e - e+`` (so lies in
``W (+) (|A| + I) E``) and also ``L (C A e + C w + v+)`` (so lies in
``|L C A| E (+) |L C| W (+) |L| V``); :class:`ErrorBound` gives both enclosures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from proxops.validation import InputError, require_finite

__all__ = ["ErrorBound", "estimation_error_bound"]


@dataclass(frozen=True)
class ErrorBound:
    """Result of :func:`estimation_error_bound` (half-widths of centred boxes).

    ``e_sup`` (n,): bound of ``|e_k|`` for every k >= 0 (from ``e_0`` in the initial box);
    ``e_inf`` (n,): bound as k -> infinity (the error's invariant box); ``steps`` the terms
    summed, ``tail`` the rigorous tail added, ``spectral_radius`` of M; ``A``, ``L``, ``C``,
    ``h_w``, ``h_v`` the data.
    """

    e_sup: np.ndarray
    e_inf: np.ndarray
    steps: int
    tail: float
    spectral_radius: float
    A: np.ndarray
    C: np.ndarray
    L: np.ndarray
    h_w: np.ndarray
    h_v: np.ndarray

    def disturbance_triangle(self, settled: bool = False) -> np.ndarray:
        """Half-widths of the navigation part of ``w_hat``: ``(|A| + I) e`` (the process
        part ``W`` is added separately). ``settled``: use ``e_inf`` instead of ``e_sup``."""
        e = self.e_inf if settled else self.e_sup
        return (np.abs(self.A) + np.eye(e.size)) @ e

    def disturbance_innovation(self, settled: bool = False) -> np.ndarray:
        """Half-widths of the whole ``w_hat`` bounded through the innovation:
        ``|L C A| e + |L C| h_w + |L| h_v``."""
        e = self.e_inf if settled else self.e_sup
        LC = self.L @ self.C
        return np.abs(LC @ self.A) @ e + np.abs(LC) @ self.h_w + np.abs(self.L) @ self.h_v


def _half(name: str, h: ArrayLike, size: int) -> np.ndarray:
    h = np.atleast_1d(require_finite(name, h)).astype(float)
    if h.shape != (size,) or np.any(h < 0.0):
        raise InputError(name, h, f"must be {size} half-widths >= 0")
    return h


def estimation_error_bound(A: ArrayLike, C: ArrayLike, L: ArrayLike, h_w: ArrayLike,
                           h_v: ArrayLike, h_e0: ArrayLike | None = None, *,
                           tol: float = 1e-10, max_steps: int = 100000) -> ErrorBound:
    """Box bound of the error of the constant-gain filter ``L`` (module docstring).

    ``A`` (n, n), ``C`` (p, n), ``L`` (n, p); ``h_w`` (n,) process-noise half-widths, ``h_v``
    (p,) measurement-noise half-widths, ``h_e0`` (n,) initial-error half-widths (default: the
    error of an estimate initialized from the first measurement when ``C = I``, ``h_v``).
    Summation stops when ``||M^K||_inf < tol``. Raises :class:`InputError` if the error
    dynamics are not stable (spectral radius of ``M`` >= 1).
    """
    A = np.atleast_2d(require_finite("A", A)).astype(float)
    n = A.shape[0]
    C = np.atleast_2d(require_finite("C", C)).astype(float)
    L = np.atleast_2d(require_finite("L", L)).astype(float)
    if A.shape != (n, n) or C.shape[1] != n or L.shape != (n, C.shape[0]):
        raise InputError("(A, C, L)", (A.shape, C.shape, L.shape),
                         "must have shapes (n, n), (p, n), (n, p)")
    p = C.shape[0]
    h_w = _half("h_w", h_w, n)
    h_v = _half("h_v", h_v, p)
    if h_e0 is None:
        if p != n or not np.allclose(C, np.eye(n)):
            raise InputError("h_e0", None, "must be given unless C = I (state measured)")
        h_e0 = h_v
    h_e0 = _half("h_e0", h_e0, n)
    ImLC = np.eye(n) - L @ C
    M = ImLC @ A
    rho = float(np.max(np.abs(np.linalg.eigvals(M))))
    if not rho < 1.0:
        raise InputError("L", rho, "the error dynamics (I - L C) A must be stable "
                         "(spectral radius < 1)")
    Gw, Gv = ImLC, -L
    s = np.zeros(n)  # forced part, sum_{j<k}
    Mk = np.eye(n)
    sup = h_e0.copy()
    k = 0
    alpha = 1.0
    while k < max_steps:
        s = s + np.abs(Mk @ Gw) @ h_w + np.abs(Mk @ Gv) @ h_v
        Mk = M @ Mk
        k += 1
        sup = np.maximum(sup, np.abs(Mk) @ h_e0 + s)
        alpha = float(np.max(np.abs(Mk).sum(axis=1)))
        if alpha < tol:
            break
    if not alpha < 1.0:
        raise InputError("max_steps", max_steps, f"||M^K||_inf = {alpha:.3g} >= 1 after K "
                         "steps: increase max_steps")
    tail = alpha * float(np.max(s)) / (1.0 - alpha)
    e_inf = s + tail
    # for k >= K: h_k <= s_K + tail + alpha_k ||h_e0|| with alpha_k <= alpha
    sup = np.maximum(sup, e_inf + alpha * float(np.max(h_e0)))
    return ErrorBound(e_sup=sup, e_inf=e_inf, steps=k, tail=tail, spectral_radius=rho,
                      A=A, C=C, L=L, h_w=h_w, h_v=h_v)
