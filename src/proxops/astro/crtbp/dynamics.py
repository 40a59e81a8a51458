"""Compiled CRTBP equations of motion and variational equations (non-dimensional).

Thesis (2.20) = (B.1) in non-dimensional form (length D, time 1/omega, mass parameter
``mu = beta``)::

    x'' =  x + 2 y' - (1 - mu)(x + mu)/r1^3 - mu (x - 1 + mu)/r2^3
    y'' =  y - 2 x' - (1 - mu) y/r1^3      - mu y/r2^3
    z'' =            -(1 - mu) z/r1^3      - mu z/r2^3

The variational equations ``Phi' = A(t) Phi`` (thesis (2.51) with the [FIX] of notes 2.5:
the derivative is meant) are integrated with the state (42 components), both through the
shared compiled DOP853 (:func:`proxops.numerics.integrators.specialize`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.numerics.integrators import TABLEAU, specialize
from proxops.validation import InputError

__all__ = [
    "crtbp_jacobian",
    "crtbp_rhs",
    "crtbp_stm_rhs",
    "gravity_gradient",
    "jacobi_constant",
    "propagate",
    "propagate_stm",
]


@nb.njit(cache=True)
def _accel(mu: float, r: np.ndarray, v: np.ndarray) -> np.ndarray:
    x, y, z = r[0], r[1], r[2]
    r1 = np.sqrt((x + mu) ** 2 + y * y + z * z)
    r2 = np.sqrt((x - 1.0 + mu) ** 2 + y * y + z * z)
    k1 = (1.0 - mu) / r1**3
    k2 = mu / r2**3
    a = np.empty(3)
    a[0] = x + 2.0 * v[1] - k1 * (x + mu) - k2 * (x - 1.0 + mu)
    a[1] = y - 2.0 * v[0] - k1 * y - k2 * y
    a[2] = -k1 * z - k2 * z
    return a


@nb.njit(cache=True)
def gravity_gradient(mu: float, r: np.ndarray) -> np.ndarray:
    """3x3 position Jacobian of the synodic acceleration (gravity gradient of both primaries
    plus the centrifugal ``diag(1, 1, 0)``), non-dimensional."""
    x, y, z = r[0], r[1], r[2]
    G = np.zeros((3, 3))
    for c, m in ((-mu, 1.0 - mu), (1.0 - mu, mu)):
        d = np.array([x - c, y, z])
        rn = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        k = m / rn**3
        for i in range(3):
            for j in range(3):
                G[i, j] += 3.0 * k * d[i] * d[j] / (rn * rn)
            G[i, i] -= k
    G[0, 0] += 1.0
    G[1, 1] += 1.0
    return G


@nb.njit(cache=True)
def crtbp_jacobian(mu: float, r: np.ndarray) -> np.ndarray:
    """6x6 state matrix ``A = d f / d [r, v]`` of the CRTBP in the synodic frame."""
    A = np.zeros((6, 6))
    A[0, 3] = A[1, 4] = A[2, 5] = 1.0
    A[3:6, 0:3] = gravity_gradient(mu, r)
    A[3, 4] = 2.0
    A[4, 3] = -2.0
    return A


@nb.njit(cache=True)
def crtbp_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """Right-hand side of the non-dimensional CRTBP; ``args = (params,)``, ``params[0] = mu``,
    ``params[1:4]`` a constant non-dimensional acceleration in S."""
    p = args[0]
    dy = np.empty(6)
    dy[0:3] = y[3:6]
    dy[3:6] = _accel(p[0], y[0:3], y[3:6]) + p[1:4]
    return dy


@nb.njit(cache=True)
def crtbp_stm_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """State (6) and row-major STM (36) of the non-dimensional CRTBP."""
    p = args[0]
    mu = p[0]
    dy = np.empty(42)
    dy[0:3] = y[3:6]
    dy[3:6] = _accel(mu, y[0:3], y[3:6]) + p[1:4]
    A = crtbp_jacobian(mu, y[0:3])
    Phi = y[6:42].reshape((6, 6))
    dy[6:42] = (A @ Phi).ravel()
    return dy


_prop = specialize(crtbp_rhs, "dop853_crtbp")
_prop_stm = specialize(crtbp_stm_rhs, "dop853_crtbp_stm")


def _params(mu: float, accel: np.ndarray | None) -> tuple:
    p = np.zeros(4)
    p[0] = mu
    if accel is not None:
        p[1:4] = accel
    return (p,)


def propagate(state0: np.ndarray, t0: float, t1: float, mu: float, *, tol: float = 1e-12,
              accel: np.ndarray | None = None) -> np.ndarray:
    """Non-dimensional CRTBP state at ``t1`` (``t1 >= t0``) from ``state0`` at ``t0``."""
    y0 = np.ascontiguousarray(state0, dtype=float)
    rt = np.full(6, tol)
    y, _, _, status = _prop(float(t0), y0, float(t1), _params(mu, accel), rt, rt * 0.1, 0.0,
                            np.inf, TABLEAU)
    if status != 0:
        raise InputError("state0", y0, f"CRTBP propagation failed (status {status})")
    return y


def propagate_stm(state0: np.ndarray, t0: float, t1: float, mu: float, *, tol: float = 1e-12
                  ) -> tuple[np.ndarray, np.ndarray]:
    """State and STM ``Phi(t1, t0)`` of the non-dimensional CRTBP (``t1 >= t0``)."""
    y0 = np.concatenate([np.asarray(state0, float), np.eye(6).ravel()])
    rt = np.full(42, tol)
    y, _, _, status = _prop_stm(float(t0), y0, float(t1), _params(mu, None), rt, rt * 0.1,
                                0.0, np.inf, TABLEAU)
    if status != 0:
        raise InputError("state0", state0, f"CRTBP propagation failed (status {status})")
    return y[:6].copy(), y[6:].reshape(6, 6).copy()


def jacobi_constant(state: np.ndarray, mu: float) -> np.ndarray:
    """Jacobi constant ``C = x^2 + y^2 + 2(1-mu)/r1 + 2 mu/r2 - v^2`` (non-dimensional);
    ``state`` of shape (6,) or (n, 6)."""
    s = np.atleast_2d(np.asarray(state, float))
    x, y, z = s[:, 0], s[:, 1], s[:, 2]
    r1 = np.sqrt((x + mu) ** 2 + y**2 + z**2)
    r2 = np.sqrt((x - 1 + mu) ** 2 + y**2 + z**2)
    c = x**2 + y**2 + 2 * (1 - mu) / r1 + 2 * mu / r2 - np.sum(s[:, 3:6] ** 2, axis=1)
    return c if np.ndim(state) > 1 else c[0]
