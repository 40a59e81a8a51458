"""Rotating asteroid frame, Sun third body and solar radiation pressure (notes ch. 6 Sec. 1.1,
1.3; thesis (6.1), (2.18), (2.23)). Compiled; vectors in the asteroid-centred inertial frame I
unless named otherwise."""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["AU", "MU_SUN", "P_SRP_1AU", "accel_srp", "accel_third_body", "asteroid_dcm"]

AU = 1.495978707e11
"""Astronomical unit [m] (IAU 2012)."""
MU_SUN = 1.32712440018e20
"""Sun's gravitational parameter [m^3/s^2]."""
P_SRP_1AU = 4.5e-6
"""Solar radiation pressure at 1 AU [Pa] (thesis (2.23): 4.5 uPa)."""


@nb.njit(cache=True)
def asteroid_dcm(t: float, omega: float, phase: float) -> np.ndarray:
    """Passive ``R_I^A`` of the uniformly rotating body frame (thesis (6.1)):
    a rotation by ``omega t + phase`` about ``k_I = k_A``."""
    a = omega * t + phase
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((3, 3))
    R[0, 0], R[0, 1] = c, s
    R[1, 0], R[1, 1] = -s, c
    R[2, 2] = 1.0
    return R


@nb.njit(cache=True)
def accel_third_body(r: np.ndarray, r_body: np.ndarray, mu_body: float) -> np.ndarray:
    """Third-body perturbation (thesis (2.18)):
    ``mu_b [(r_b - r)/|r_b - r|^3 - r_b/|r_b|^3]`` [m/s^2]."""
    d = r_body - r
    dn = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    bn = np.sqrt(r_body[0] ** 2 + r_body[1] ** 2 + r_body[2] ** 2)
    # written as a difference of two nearly equal terms; at 1.46 AU and 34 km the
    # cancellation costs ~8 digits of the ~1e-11 m/s^2 result, which is ample for the truth
    return mu_body * (d / dn ** 3 - r_body / bn ** 3)


@nb.njit(cache=True)
def accel_srp(r: np.ndarray, r_sun: np.ndarray, mass: float, c_r: float, area: float,
              p_1au: float) -> np.ndarray:
    """Cannonball SRP of one plate facing the Sun (thesis (2.23) with ``cos phi = 1`` and no
    eclipse, notes [UNSPEC]): ``C_R p_1AU A (1 AU/|r - r_sun|)^2 / m`` away from the Sun."""
    d = r - r_sun
    dn = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    return c_r * p_1au * area / mass * (AU / dn) ** 2 * d / dn
