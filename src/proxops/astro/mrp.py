"""Modified Rodrigues parameters (thesis Sec. 2.10, eqs. (2.86)-(2.90); notes ch. 1-2).

``sigma = e tan(theta / 4)`` describes a frame B relative to a frame A. The thesis's DCMs are
passive: :func:`dcm_from_mrp` returns ``R_A^B`` (eq. 2.87), which maps A components to B
components (``v_B = R v_A``). In the quaternion convention of :mod:`proxops.astro.rotations`
(``dcm_from_quat(q_A^B)`` maps B to A), ``dcm_from_mrp(mrp_from_quat(q)) =
dcm_from_quat(q).T``.

The singularity is at ``theta = +-2 pi`` (the text's "+-2 k pi" wrongly includes 0, notes
[PITFALL]); propagation keeps ``|sigma| <= 1`` by switching to the shadow set
``-sigma / |sigma|^2`` (:func:`mrp_switch`), which describes the same attitude.

Every function is compiled (``numba.njit(cache=True)``) so that truth right-hand sides and
flatness maps can call it; they take and return float64 arrays of shape (3,) or (3, 3).
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = [
    "dcm_from_mrp",
    "mrp_compose",
    "mrp_from_dcm",
    "mrp_from_quat",
    "mrp_kinematics_matrix",
    "mrp_rate",
    "mrp_shadow",
    "mrp_switch",
    "quat_from_mrp",
    "skew",
]


@nb.njit(cache=True)
def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix ``[v x]`` (``skew(a) @ b = a x b``)."""
    S = np.zeros((3, 3))
    S[0, 1], S[0, 2] = -v[2], v[1]
    S[1, 0], S[1, 2] = v[2], -v[0]
    S[2, 0], S[2, 1] = -v[1], v[0]
    return S


@nb.njit(cache=True)
def dcm_from_mrp(sigma: np.ndarray) -> np.ndarray:
    """Passive DCM ``R_A^B`` of thesis eq. (2.87):
    ``I + (8 [s x]^2 - 4 (1 - |s|^2) [s x]) / (1 + |s|^2)^2``."""
    s2 = sigma[0] ** 2 + sigma[1] ** 2 + sigma[2] ** 2
    S = skew(sigma)
    return np.eye(3) + (8.0 * (S @ S) - 4.0 * (1.0 - s2) * S) / (1.0 + s2) ** 2


@nb.njit(cache=True)
def mrp_kinematics_matrix(sigma: np.ndarray) -> np.ndarray:
    """``C(sigma)`` of thesis eq. (2.89): ``d sigma/dt = C(sigma) omega_B``,
    ``C = ((1 - |s|^2) I + 2 [s x] + 2 s s^T) / 4``."""
    s2 = sigma[0] ** 2 + sigma[1] ** 2 + sigma[2] ** 2
    return ((1.0 - s2) * np.eye(3) + 2.0 * skew(sigma) + 2.0 * np.outer(sigma, sigma)) / 4.0


@nb.njit(cache=True)
def mrp_rate(sigma: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """``d sigma / dt`` for the body rate ``omega_body`` (B relative to A, in B), eq. (2.89)."""
    return mrp_kinematics_matrix(sigma) @ omega_body


@nb.njit(cache=True)
def mrp_shadow(sigma: np.ndarray) -> np.ndarray:
    """The shadow set ``-sigma / |sigma|^2`` (the same attitude)."""
    return -sigma / (sigma[0] ** 2 + sigma[1] ** 2 + sigma[2] ** 2)


@nb.njit(cache=True)
def mrp_switch(sigma: np.ndarray) -> np.ndarray:
    """``sigma`` if ``|sigma| <= 1``, else its shadow set (keeps ``|theta| <= pi``)."""
    if sigma[0] ** 2 + sigma[1] ** 2 + sigma[2] ** 2 > 1.0:
        return mrp_shadow(sigma)
    return sigma.copy()


@nb.njit(cache=True)
def mrp_compose(sigma_s_a: np.ndarray, sigma_b_s: np.ndarray) -> np.ndarray:
    """``sigma_B/A`` from ``sigma_S/A`` and ``sigma_B/S`` (thesis eq. (2.88), Schaub's form),
    so that ``dcm_from_mrp(result) = dcm_from_mrp(sigma_b_s) @ dcm_from_mrp(sigma_s_a)``."""
    a, b = sigma_s_a, sigma_b_s
    a2 = a[0] ** 2 + a[1] ** 2 + a[2] ** 2
    b2 = b[0] ** 2 + b[1] ** 2 + b[2] ** 2
    den = 1.0 + a2 * b2 - 2.0 * (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
    return ((1.0 - b2) * a + (1.0 - a2) * b + 2.0 * np.cross(a, b)) / den


@nb.njit(cache=True)
def mrp_from_quat(q: np.ndarray) -> np.ndarray:
    """MRP (short rotation, ``|sigma| <= 1``) of a scalar-first unit quaternion ``q_A^B``."""
    q0 = q[0]
    v = q[1:4].copy()
    if q0 < 0.0:
        q0, v = -q0, -v
    return v / (1.0 + q0)


@nb.njit(cache=True)
def quat_from_mrp(sigma: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternion of ``sigma``: ``[(1 - |s|^2), 2 s] / (1 + |s|^2)``."""
    s2 = sigma[0] ** 2 + sigma[1] ** 2 + sigma[2] ** 2
    q = np.empty(4)
    q[0] = (1.0 - s2) / (1.0 + s2)
    q[1:4] = 2.0 * sigma / (1.0 + s2)
    return q


@nb.njit(cache=True)
def mrp_from_dcm(R_a_to_b: np.ndarray) -> np.ndarray:
    """MRP (``|sigma| <= 1``) of the passive DCM ``R_A^B`` (inverse of :func:`dcm_from_mrp`),
    through the quaternion (Shepperd's method: the largest of the four squared components)."""
    R = R_a_to_b
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    q = np.empty(4)
    # R_A^B = dcm_from_quat(q).T: the off-diagonal differences change sign against the
    # active form
    k = np.argmax(np.array([tr, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        q[0] = 0.5 * np.sqrt(1.0 + tr)
        f = 0.25 / q[0]
        q[1], q[2], q[3] = (R[1, 2] - R[2, 1]) * f, (R[2, 0] - R[0, 2]) * f, (R[0, 1] - R[1, 0]) * f
    elif k == 1:
        q[1] = 0.5 * np.sqrt(1.0 + 2.0 * R[0, 0] - tr)
        f = 0.25 / q[1]
        q[0], q[2], q[3] = (R[1, 2] - R[2, 1]) * f, (R[0, 1] + R[1, 0]) * f, (R[0, 2] + R[2, 0]) * f
    elif k == 2:
        q[2] = 0.5 * np.sqrt(1.0 + 2.0 * R[1, 1] - tr)
        f = 0.25 / q[2]
        q[0], q[1], q[3] = (R[2, 0] - R[0, 2]) * f, (R[0, 1] + R[1, 0]) * f, (R[1, 2] + R[2, 1]) * f
    else:
        q[3] = 0.5 * np.sqrt(1.0 + 2.0 * R[2, 2] - tr)
        f = 0.25 / q[3]
        q[0], q[1], q[2] = (R[0, 1] - R[1, 0]) * f, (R[0, 2] + R[2, 0]) * f, (R[1, 2] + R[2, 1]) * f
    return mrp_from_quat(q)
