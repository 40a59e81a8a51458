"""Aerodynamic drag with an atmosphere co-rotating with the Earth (IBS paper eqs. 5-7)."""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.astro.constants import OMEGA_EARTH

__all__ = ["accel_drag", "air_relative_velocity", "air_relative_velocity_xyz",
           "cylinder_frontal_area", "cylinder_frontal_area_xyz", "drag_factor"]


@nb.njit(cache=True)
def air_relative_velocity(r: np.ndarray, v: np.ndarray, omega_e: float = OMEGA_EARTH) -> np.ndarray:
    """Velocity relative to the co-rotating air, ``v - omega_E z x r`` [m/s] (paper Sec. 2.1.3)."""
    out = np.empty(3)
    out[0], out[1], out[2] = air_relative_velocity_xyz(r[0], r[1], v[0], v[1], v[2], omega_e)
    return out


@nb.njit(cache=True)
def air_relative_velocity_xyz(x: float, y: float, vx: float, vy: float, vz: float,
                              omega_e: float) -> tuple[float, float, float]:
    """:func:`air_relative_velocity` at ``r = (x, y, .)``, ``v = (vx, vy, vz)`` as three
    floats (``omega_E z x r`` has no z part and does not depend on ``r_z``)."""
    return vx + omega_e * y, vy - omega_e * x, vz


@nb.njit(cache=True)
def accel_drag(rho: float, v_rel: np.ndarray, area: float, mass: float, c_d: float) -> np.ndarray:
    """Drag acceleration ``-1/2 rho |v_r| v_r A c_D / m`` [m/s^2] (paper eq. 5)."""
    return drag_factor(rho, v_rel[0], v_rel[1], v_rel[2], area, mass, c_d) * v_rel


@nb.njit(cache=True)
def drag_factor(rho: float, vx: float, vy: float, vz: float, area: float, mass: float,
                c_d: float) -> float:
    """``k`` of the drag acceleration ``k v_r``, ``k = -1/2 rho |v_r| A c_D / m`` [1/s]
    (paper eq. 5), from the components of ``v_r``."""
    vn = np.sqrt(vx * vx + vy * vy + vz * vz)
    return -0.5 * rho * vn * area * c_d / mass


@nb.njit(cache=True)
def cylinder_frontal_area(v_rel_body: np.ndarray, radius: float, height: float) -> float:
    """Frontal area of a cylinder (axis along body z) facing the flow ``v_rel_body`` [m^2].

    Paper eqs. (6)-(7): delta is the angle in [0, 90] deg between the cylinder axis and the
    flow, ``A = 2 R H sin(delta) + pi R^2 cos(delta)``. The angle does not depend on the frame,
    so it is evaluated with the flow already in body axes.
    """
    return cylinder_frontal_area_xyz(v_rel_body[0], v_rel_body[1], v_rel_body[2], radius,
                                     height)


@nb.njit(cache=True)
def cylinder_frontal_area_xyz(bx: float, by: float, bz: float, radius: float,
                              height: float) -> float:
    """:func:`cylinder_frontal_area` from the body-axes flow's components (eqs. 6-7)."""
    vn = np.sqrt(bx ** 2 + by ** 2 + bz ** 2)
    if vn == 0.0:
        return 0.0
    cos_d = abs(bz) / vn
    cos_d = min(cos_d, 1.0)
    sin_d = np.sqrt(1.0 - cos_d * cos_d)
    return 2.0 * radius * height * sin_d + np.pi * radius * radius * cos_d
