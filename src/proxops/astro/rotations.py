"""Rotations: scalar-first quaternions, direction cosine matrices and Euler sequences.

Conventions (used everywhere in proxops):

* Quaternions are scalar first, ``q = [q0, q1, q2, q3]``, Hamilton product
  ``p * q``. A quaternion ``q_A^B`` describes the orientation of frame B relative to frame A;
  ``dcm_from_quat(q_A^B)`` returns ``R_B^A``, the matrix that maps B coordinates to A
  coordinates (``v_A = R_B^A v_B``). Its transpose ``R_A^B`` maps A to B. This is the
  convention under which the attitude kinematics of the IBS paper, eq. (9),
  ``dq/dt = 1/2 q * [0, omega_B]``, hold with omega in body axes.
* DCMs are named ``R_from_to``: ``R_clvlh_to_body`` maps CLVLH coordinates to body
  coordinates (the paper's ``R_C^B``).
* Elementary frame rotations ``rot1/rot2/rot3(t)`` are passive (they rotate the *frame* by
  ``t`` about axis 1/2/3) so that ``v_new = rot_i(t) v_old``.
* Euler sequences are intrinsic (about the axes of the rotating frame) and passive: the
  sequence "YXZ" with angles (t1, t2, t3) rotates the frame by t1 about Y, then by t2 about the
  new X, then by t3 about the newest Z, and returns ``R = rot3(t3) rot1(t2) rot2(t1)``, the DCM
  from the original frame to the rotated one. This is how we read the paper's "YXZ sequence"
  (Sec. 3.5), whose convention is not stated.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.validation import InputError, require_rotation, require_shape

__all__ = [
    "dcm_from_euler",
    "dcm_from_quat",
    "dcm_from_quat_into",
    "euler_from_dcm",
    "mat3_mat3t",
    "mat3_mat3t_into",
    "mat3_vec",
    "mat3_vec_xyz",
    "mat3t_vec",
    "mat3t_vec_xyz",
    "quat_conj",
    "quat_from_dcm",
    "quat_mul",
    "quat_normalize",
    "rot1",
    "rot2",
    "rot3",
]

_AXES = {"X": 0, "Y": 1, "Z": 2}


@nb.njit(cache=True)
def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p * q`` of scalar-first quaternions."""
    out = np.empty(4)
    out[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    out[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    out[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    out[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]
    return out


@nb.njit(cache=True)
def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse for unit quaternions)."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


@nb.njit(cache=True)
def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternion with non-negative scalar part."""
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    s = 1.0 / n if q[0] >= 0.0 else -1.0 / n
    return q * s


@nb.njit(cache=True, inline="always")
def mat3_vec(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R @ v`` for a 3x3 matrix, unrolled (no BLAS call inside right-hand sides)."""
    out = np.empty(3)
    out[0], out[1], out[2] = mat3_vec_xyz(R, v[0], v[1], v[2])
    return out


@nb.njit(cache=True, inline="always")
def mat3t_vec(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R.T @ v`` for a 3x3 matrix, unrolled."""
    out = np.empty(3)
    out[0], out[1], out[2] = mat3t_vec_xyz(R, v[0], v[1], v[2])
    return out


@nb.njit(cache=True, inline="always")
def mat3_vec_xyz(R: np.ndarray, x: float, y: float, z: float) -> tuple[float, float, float]:
    """:func:`mat3_vec` of the vector ``(x, y, z)`` as three floats (no array)."""
    return (R[0, 0] * x + R[0, 1] * y + R[0, 2] * z,
            R[1, 0] * x + R[1, 1] * y + R[1, 2] * z,
            R[2, 0] * x + R[2, 1] * y + R[2, 2] * z)


@nb.njit(cache=True, inline="always")
def mat3t_vec_xyz(R: np.ndarray, x: float, y: float, z: float) -> tuple[float, float, float]:
    """:func:`mat3t_vec` of the vector ``(x, y, z)`` as three floats (no array)."""
    return (R[0, 0] * x + R[1, 0] * y + R[2, 0] * z,
            R[0, 1] * x + R[1, 1] * y + R[2, 1] * z,
            R[0, 2] * x + R[1, 2] * y + R[2, 2] * z)


@nb.njit(cache=True, inline="always")
def mat3_mat3t(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B.T`` for 3x3 matrices, unrolled."""
    out = np.empty((3, 3))
    mat3_mat3t_into(out, A, B)
    return out


@nb.njit(cache=True, inline="always")
def mat3_mat3t_into(out: np.ndarray, A: np.ndarray, B: np.ndarray) -> None:
    """:func:`mat3_mat3t` written into the 3x3 array ``out``."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]


@nb.njit(cache=True)
def dcm_from_quat(q: np.ndarray) -> np.ndarray:
    """``R_B^A`` (B to A coordinates) from the quaternion ``q_A^B`` (need not be unit)."""
    R = np.empty((3, 3))
    dcm_from_quat_into(R, q)
    return R


@nb.njit(cache=True)
def dcm_from_quat_into(R: np.ndarray, q: np.ndarray) -> None:
    """:func:`dcm_from_quat` written into the 3x3 array ``R``."""
    n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    w, x, y, z = q[0], q[1], q[2], q[3]
    s = 2.0 / n2
    R[0, 0] = 1.0 - s * (y * y + z * z)
    R[0, 1] = s * (x * y - w * z)
    R[0, 2] = s * (x * z + w * y)
    R[1, 0] = s * (x * y + w * z)
    R[1, 1] = 1.0 - s * (x * x + z * z)
    R[1, 2] = s * (y * z - w * x)
    R[2, 0] = s * (x * z - w * y)
    R[2, 1] = s * (y * z + w * x)
    R[2, 2] = 1.0 - s * (x * x + y * y)


def quat_from_dcm(R_b_to_a: np.ndarray) -> np.ndarray:
    """Unit quaternion ``q_A^B`` (scalar first, q0 >= 0) from ``R_B^A`` (Shepperd's method)."""
    R = require_rotation("R", R_b_to_a)
    tr = np.trace(R)
    cands = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(cands))
    if k == 0:
        w = 0.5 * np.sqrt(1.0 + tr)
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
             (R[1, 0] - R[0, 1]) / (4 * w)]
    elif k == 1:
        x = 0.5 * np.sqrt(1.0 + 2 * R[0, 0] - tr)
        q = [(R[2, 1] - R[1, 2]) / (4 * x), x, (R[0, 1] + R[1, 0]) / (4 * x),
             (R[0, 2] + R[2, 0]) / (4 * x)]
    elif k == 2:
        y = 0.5 * np.sqrt(1.0 + 2 * R[1, 1] - tr)
        q = [(R[0, 2] - R[2, 0]) / (4 * y), (R[0, 1] + R[1, 0]) / (4 * y), y,
             (R[1, 2] + R[2, 1]) / (4 * y)]
    else:
        z = 0.5 * np.sqrt(1.0 + 2 * R[2, 2] - tr)
        q = [(R[1, 0] - R[0, 1]) / (4 * z), (R[0, 2] + R[2, 0]) / (4 * z),
             (R[1, 2] + R[2, 1]) / (4 * z), z]
    q = np.asarray(q)
    return q if q[0] >= 0 else -q


def rot1(t: float) -> np.ndarray:
    """Passive rotation of the frame by ``t`` [rad] about axis 1 (x)."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def rot2(t: float) -> np.ndarray:
    """Passive rotation of the frame by ``t`` [rad] about axis 2 (y)."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def rot3(t: float) -> np.ndarray:
    """Passive rotation of the frame by ``t`` [rad] about axis 3 (z)."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


_ROT = (rot1, rot2, rot3)


def _check_sequence(sequence: str) -> str:
    seq = str(sequence).upper()
    if len(seq) != 3 or any(c not in _AXES for c in seq) or seq[0] == seq[1] or seq[1] == seq[2]:
        raise InputError("sequence", sequence,
                         "must be three axes from X, Y, Z with no two consecutive equal")
    return seq


def dcm_from_euler(angles_rad: np.ndarray, sequence: str = "YXZ") -> np.ndarray:
    """DCM from the original frame to the rotated one for an intrinsic passive sequence.

    ``dcm_from_euler([t1, t2, t3], "YXZ") = rot3(t3) @ rot1(t2) @ rot2(t1)``.
    """
    seq = _check_sequence(sequence)
    t = require_shape("angles_rad", angles_rad, (3,))
    R = np.eye(3)
    for axis, angle in zip(seq, t):
        R = _ROT[_AXES[axis]](angle) @ R
    return R


def euler_from_dcm(R: np.ndarray, sequence: str = "YXZ") -> np.ndarray:
    """Inverse of :func:`dcm_from_euler` for Tait-Bryan sequences (middle angle in [-90, 90] deg).

    Solved numerically-robustly by matching the analytic structure; proper Euler sequences
    (first axis equal to the last) are also supported with the middle angle in [0, 180] deg.
    """
    seq = _check_sequence(sequence)
    R = require_rotation("R", R)
    i, j, k = (_AXES[c] for c in seq)
    # With R = rot_k(t3) rot_j(t2) rot_i(t1) (passive), M = R^T = A_i(t1) A_j(t2) A_k(t3) is a
    # product of active rotations; eps = +1 for a cyclic axis order, -1 otherwise.
    eps = 1.0 if (j - i) % 3 == 1 else -1.0
    if i != k:
        # Tait-Bryan: M[i, k] = eps sin(t2).
        t2 = np.arcsin(np.clip(eps * R[k, i], -1.0, 1.0))
        t1 = np.arctan2(-eps * R[k, j], R[k, k])
        t3 = np.arctan2(-eps * R[j, i], R[i, i])
    else:
        # Proper Euler: M[i, i] = cos(t2); m is the remaining axis.
        m = 3 - i - j
        t2 = np.arccos(np.clip(R[i, i], -1.0, 1.0))
        t1 = np.arctan2(R[i, j], -eps * R[i, m])
        t3 = np.arctan2(R[j, i], eps * R[m, i])
    angles = np.array([t1, t2, t3])
    return angles
