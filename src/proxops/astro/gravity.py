"""Gravity: point mass and the J2 zonal harmonic (IBS paper eqs. 1, 2 and 8).

The J2 acceleration is evaluated directly in ECI, as in the paper: the Earth's pole is taken
along z of ECI (precession and nutation neglected).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.astro.constants import J2_EARTH, MU_EARTH, R_EARTH

__all__ = ["accel_j2", "accel_j2_xyz", "accel_two_body", "j2_nodal_rate", "j2_potential"]


@nb.njit(cache=True)
def accel_two_body(r: np.ndarray, mu: float = MU_EARTH) -> np.ndarray:
    """Point-mass gravity ``-mu r / |r|^3`` [m/s^2] (paper eq. 1, first term)."""
    rn = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    return -mu / (rn * rn * rn) * r


@nb.njit(cache=True)
def accel_j2(
    r: np.ndarray, mu: float = MU_EARTH, j2: float = J2_EARTH, r_e: float = R_EARTH
) -> np.ndarray:
    """J2 acceleration in ECI [m/s^2].

    Paper eq. (8): ``a = 3/2 mu J2 r/|r|^3 (R_E/|r|)^2 o (5 (z/|r|)^2 [1,1,1] - [1,1,3])``.
    The converted text lost the last vector; the standard result, obtained as the gradient of
    the J2 potential (checked in the tests), has ``[1, 1, 3]``.
    """
    out = np.empty(3)
    out[0], out[1], out[2] = accel_j2_xyz(r[0], r[1], r[2], mu, j2, r_e)
    return out


@nb.njit(cache=True)
def accel_j2_xyz(x: float, y: float, z: float, mu: float, j2: float,
                 r_e: float) -> tuple[float, float, float]:
    """:func:`accel_j2` at ``r = (x, y, z)`` as three floats (paper eq. 8; no array, for the
    right-hand sides of compiled truths)."""
    rn2 = x * x + y * y + z * z
    rn = np.sqrt(rn2)
    k = 1.5 * mu * j2 * r_e * r_e / (rn2 * rn2 * rn)
    s = 5.0 * z * z / rn2
    return -k * x * (1.0 - s), -k * y * (1.0 - s), -k * z * (3.0 - s)


@nb.njit(cache=True)
def j2_potential(
    r: np.ndarray, mu: float = MU_EARTH, j2: float = J2_EARTH, r_e: float = R_EARTH
) -> float:
    """Specific potential energy of the J2 term [m^2/s^2] (gravity = -grad of it)."""
    rn2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    rn = np.sqrt(rn2)
    sin2 = r[2] * r[2] / rn2
    return mu * j2 * r_e * r_e / (2.0 * rn2 * rn) * (3.0 * sin2 - 1.0)


def j2_nodal_rate(
    a: float, e: float, inc: float, mu: float = MU_EARTH, j2: float = J2_EARTH,
    r_e: float = R_EARTH,
) -> float:
    """Secular drift of the ascending node [rad/s]: -3/2 n J2 (R_E/p)^2 cos i (Vallado eq. 9-41)."""
    n = np.sqrt(mu / a**3)
    p = a * (1.0 - e * e)
    return -1.5 * n * j2 * (r_e / p) ** 2 * np.cos(inc)
