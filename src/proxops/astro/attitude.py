"""Rigid-body attitude dynamics of the target (IBS paper eqs. 9-13)."""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.validation import require_positive

__all__ = ["cylinder_inertia", "euler_rate", "euler_rate_into", "quat_rate", "quat_rate_into"]


def cylinder_inertia(mass: float, radius: float, height: float) -> np.ndarray:
    """Principal inertia [Ixx, Iyy, Izz] of a uniform solid cylinder, axis along z [kg m^2].

    Paper eqs. (11)-(13): Ix = Iy = m H^2/12 + m R^2/4, Iz = m R^2/2, products of inertia zero.
    """
    m = require_positive("mass", mass)
    r = require_positive("radius", radius)
    h = require_positive("height", height)
    ixx = m * h * h / 12.0 + m * r * r / 4.0
    return np.array([ixx, ixx, 0.5 * m * r * r])


@nb.njit(cache=True)
def quat_rate(q: np.ndarray, w_body: np.ndarray) -> np.ndarray:
    """``dq/dt = 1/2 q * [0, w]`` for q_I^B scalar first and w in body axes (paper eq. 9)."""
    out = np.empty(4)
    quat_rate_into(out, q, w_body)
    return out


@nb.njit(cache=True)
def quat_rate_into(out: np.ndarray, q: np.ndarray, w_body: np.ndarray) -> None:
    """:func:`quat_rate` written into ``out`` (4 entries, e.g. a view of a state derivative)."""
    out[0] = 0.5 * (-q[1] * w_body[0] - q[2] * w_body[1] - q[3] * w_body[2])
    out[1] = 0.5 * (q[0] * w_body[0] + q[2] * w_body[2] - q[3] * w_body[1])
    out[2] = 0.5 * (q[0] * w_body[1] - q[1] * w_body[2] + q[3] * w_body[0])
    out[3] = 0.5 * (q[0] * w_body[2] + q[1] * w_body[1] - q[2] * w_body[0])


@nb.njit(cache=True)
def euler_rate(w: np.ndarray, inertia_diag: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """``dw/dt = I^-1 (M - w x I w)`` for a diagonal inertia tensor (paper eq. 10)."""
    out = np.empty(3)
    euler_rate_into(out, w, inertia_diag, torque[0], torque[1], torque[2])
    return out


@nb.njit(cache=True)
def euler_rate_into(out: np.ndarray, w: np.ndarray, inertia_diag: np.ndarray, mx: float,
                    my: float, mz: float) -> None:
    """:func:`euler_rate` with the torque ``(mx, my, mz)``, written into ``out`` (3 entries)."""
    ix, iy, iz = inertia_diag[0], inertia_diag[1], inertia_diag[2]
    out[0] = (mx - (iz - iy) * w[1] * w[2]) / ix
    out[1] = (my - (ix - iz) * w[2] * w[0]) / iy
    out[2] = (mz - (iy - ix) * w[0] * w[1]) / iz
