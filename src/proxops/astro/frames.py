"""Reference frames of the IBS paper and the thesis, with position/velocity conversions.

Frames (every vector in proxops names its frame):

* ``eci``: Earth-centred inertial (J2000-like; z along the Earth's pole).
* ``lvlh``: the paper's local-vertical local-horizontal frame of an orbiting object: x along
  the position vector (radial outward), z along the orbital angular momentum, y = z x x
  (along-track for a circular orbit). Centred on the chaser it is CLVLH, on the target TLVLH.
* ``lvlh_thesis``: the thesis's LVLH: x along-track (= paper y), y opposite the orbit normal
  (= -paper z), z radial towards the Earth (= -paper x).
* ``body``: the target body axes (TBA), z along the cylinder axis, oriented by q_I^B.

Relative velocity in a rotating frame includes the transport term:
``rho_dot = R (v - v_ref) - omega x rho`` with omega the frame's angular velocity.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.astro.rotations import dcm_from_quat
from proxops.validation import InputError, require_shape

__all__ = [
    "R_LVLH_TO_THESIS",
    "eci_to_body_dcm",
    "eci_to_lvlh",
    "lvlh_angular_velocity",
    "lvlh_dcm",
    "lvlh_to_eci",
    "lvlh_to_thesis",
    "thesis_to_lvlh",
]

R_LVLH_TO_THESIS = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
"""Maps paper-LVLH coordinates to thesis-LVLH coordinates (a proper rotation)."""


@nb.njit(cache=True)
def lvlh_dcm_nb(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R_eci_to_lvlh`` (rows are the LVLH unit vectors in ECI); compiled kernel."""
    R = np.empty((3, 3))
    lvlh_dcm_into(R, r, v)
    return R


@nb.njit(cache=True)
def lvlh_dcm_into(R: np.ndarray, r: np.ndarray, v: np.ndarray) -> None:
    """:func:`lvlh_dcm_nb` written into the 3x3 array ``R`` (e.g. a view of a scratch buffer)."""
    rn = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    h0 = r[1] * v[2] - r[2] * v[1]
    h1 = r[2] * v[0] - r[0] * v[2]
    h2 = r[0] * v[1] - r[1] * v[0]
    hn = np.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
    for k in range(3):
        R[0, k] = r[k] / rn
    R[2, 0], R[2, 1], R[2, 2] = h0 / hn, h1 / hn, h2 / hn
    # y = z x x
    R[1, 0] = R[2, 1] * R[0, 2] - R[2, 2] * R[0, 1]
    R[1, 1] = R[2, 2] * R[0, 0] - R[2, 0] * R[0, 2]
    R[1, 2] = R[2, 0] * R[0, 1] - R[2, 1] * R[0, 0]


def _check_orbit(r: np.ndarray, v: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    r = require_shape(f"r_{name}", r, (3,))
    v = require_shape(f"v_{name}", v, (3,))
    if np.linalg.norm(np.cross(r, v)) <= 0.0:
        raise InputError(f"r_{name}, v_{name}", (r, v),
                         "must have non-zero angular momentum to define an LVLH frame")
    return r, v


def lvlh_dcm(r_eci: np.ndarray, v_eci: np.ndarray) -> np.ndarray:
    """``R_eci_to_lvlh`` of the object at (r, v): ``x_lvlh = R x_eci``."""
    r, v = _check_orbit(r_eci, v_eci, "ref")
    return lvlh_dcm_nb(r, v)


def lvlh_angular_velocity(
    r_eci: np.ndarray, v_eci: np.ndarray, a_eci: np.ndarray | None = None
) -> np.ndarray:
    """Angular velocity of the LVLH frame w.r.t. ECI, in LVLH coordinates [rad/s].

    ``omega = [r (a . z_hat)/|h|, 0, |h|/r^2]``: the x component appears only when the
    reference object has an acceleration out of its orbital plane (perturbations).
    """
    r, v = _check_orbit(r_eci, v_eci, "ref")
    h = np.cross(r, v)
    hn, rn = np.linalg.norm(h), np.linalg.norm(r)
    wx = 0.0
    if a_eci is not None:
        a = require_shape("a_ref", a_eci, (3,))
        wx = rn * float(a @ h) / (hn * hn)
    return np.array([wx, 0.0, hn / rn**2])


def eci_to_lvlh(
    r_eci: np.ndarray, v_eci: np.ndarray, r_ref: np.ndarray, v_ref: np.ndarray,
    a_ref: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of (r, v) relative to the reference, in the reference's LVLH."""
    R = lvlh_dcm(r_ref, v_ref)
    w = lvlh_angular_velocity(r_ref, v_ref, a_ref)
    rho = R @ (require_shape("r_eci", r_eci, (3,)) - r_ref)
    rho_dot = R @ (require_shape("v_eci", v_eci, (3,)) - v_ref) - np.cross(w, rho)
    return rho, rho_dot


def lvlh_to_eci(
    rho_lvlh: np.ndarray, rho_dot_lvlh: np.ndarray, r_ref: np.ndarray, v_ref: np.ndarray,
    a_ref: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`eci_to_lvlh`: ECI position and velocity of a relative state."""
    R = lvlh_dcm(r_ref, v_ref)
    w = lvlh_angular_velocity(r_ref, v_ref, a_ref)
    rho = require_shape("rho_lvlh", rho_lvlh, (3,))
    rho_dot = require_shape("rho_dot_lvlh", rho_dot_lvlh, (3,))
    r = np.asarray(r_ref, float) + R.T @ rho
    v = np.asarray(v_ref, float) + R.T @ (rho_dot + np.cross(w, rho))
    return r, v


def eci_to_body_dcm(q_eci_to_body: np.ndarray) -> np.ndarray:
    """``R_eci_to_body`` from the scalar-first attitude quaternion q_I^B (paper eq. 9)."""
    q = require_shape("q", q_eci_to_body, (4,))
    if abs(np.linalg.norm(q) - 1.0) > 1e-6:
        raise InputError("q", q, "must be a unit quaternion (|q| = 1 within 1e-6)")
    return dcm_from_quat(q).T


def lvlh_to_thesis(vec_lvlh: np.ndarray) -> np.ndarray:
    """Paper-LVLH coordinates (x radial, z normal) to thesis-LVLH (x along-track, z down)."""
    return R_LVLH_TO_THESIS @ np.asarray(vec_lvlh, float)


def thesis_to_lvlh(vec_thesis: np.ndarray) -> np.ndarray:
    """Thesis-LVLH coordinates to paper-LVLH coordinates."""
    return R_LVLH_TO_THESIS.T @ np.asarray(vec_thesis, float)
