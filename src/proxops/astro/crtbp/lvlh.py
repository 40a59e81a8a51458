"""The RTBP LVLH frame of the target (Franzini 2017; thesis (2.52), (2.56)-(2.57)).

With ``r = r_2t`` the target position relative to the Moon and its synodic-frame derivatives
``r', r'', r'''``, ``h = r x r'``::

    k_L = -r / |r|,   j_L = -h / |h|,   i_L = j_L x k_L

(``k_L`` towards the Moon; ``j_L`` anti-parallel to the angular momentum: the thesis prose
says "parallel", the formula has the minus sign, notes 2.2; the formula is the default,
``j_axis = "anti-momentum"``). ``j_axis = "momentum"`` is the prose's reading, ``j_L = +h/|h|``,
``i_L = j_L x k_L``: the same frame turned 180 deg about ``k_L`` (``x -> -x``, ``y -> -y``),
``R = diag(-1, -1, 1)``. Every L quantity of it is ``R`` times the default's (``C' = R C``,
``omega' = R omega``, ``omega'' = R omega'``: ``R`` is constant), and (2.57) as printed holds
for the default only (its k component changes sign with ``j_L``), so the rotated frame is built
from the default one.
``C`` (rows ``i_L, j_L, k_L`` in S) maps S components to L components. Frame rates, in L::

    omega_L/S = [0, -(r'.i_L)/r, (r/h) r''.j_L]
    domega_L/S = [0, -(r''.i_L + 2 rdot omega_j)/r,
                  (rdot/h r'' + r/h r''').j_L - 2 (r^2/h^2)(r''.i_L)(r''.j_L)]

with the [FIX] of notes 2.2: the second ``r''`` of the k component is the jerk ``r'''``
(in the CRTBP ``r''' = G_S r' + W r''``). ``omega_L/I = omega_L/S + C [0, 0, w]``.

The relative state ``x_L = [rho, rho']`` (L components, L-frame derivative) follows from the
synodic relative state ``x_S = [dr, dr']`` by ``x_L = T x_S`` with
``T = [[C, 0], [-[omega_L/S x] C, C]]``; so ``Phi_L(t, t0) = T(t) Phi_S(t, t0) T(t0)^-1``
(the jerk-free STM used by :mod:`.relative`). The formulas with the jerk give the LVLH state
matrix ``A_L(t)`` of thesis (2.53) (:meth:`LvlhFrame.state_matrix`), checked in the tests
against the transformed synodic Jacobian ``T' T^-1 + T A_S T^-1``.
All quantities here are non-dimensional (length D, time 1/omega).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.astro.crtbp.dynamics import crtbp_jacobian, crtbp_rhs, gravity_gradient

__all__ = ["J_AXES", "LvlhFrame", "j_axis_rotation", "lvlh_frame", "skew"]

J_AXES = ("anti-momentum", "momentum")
"""Choices of ``j_L``: thesis (2.52) as printed, or its prose ("parallel to the momentum")."""


def skew(a: np.ndarray) -> np.ndarray:
    """``[a x]`` (3 x 3)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class LvlhFrame:
    """The RTBP LVLH frame at one instant (non-dimensional)."""

    C: np.ndarray
    """Rotation S -> L (rows ``i_L, j_L, k_L`` in S)."""
    omega_ls: np.ndarray
    """Angular velocity of L relative to S, L components."""
    domega_ls: np.ndarray
    """Its L-frame derivative, L components (with the jerk, notes 2.2 [FIX])."""
    omega_li: np.ndarray
    """Angular velocity of L relative to inertial space, L components."""
    domega_li: np.ndarray
    r_it_l: tuple[np.ndarray, np.ndarray]
    """Target position relative to Earth and Moon, in L components."""
    mu: float

    @property
    def T(self) -> np.ndarray:
        """6 x 6 map of a synodic relative state ``[dr, dr']`` to LVLH ``[rho, rho']``."""
        T = np.zeros((6, 6))
        T[:3, :3] = self.C
        T[3:, 3:] = self.C
        T[3:, :3] = -skew(self.omega_ls) @ self.C
        return T

    def state_matrix(self) -> np.ndarray:
        """``A_L(t)`` of the linearized relative motion, thesis (2.53)-(2.55) and (4.10) with
        the [FIX] ``r_it r_it^T / r_it^2``."""
        W = skew(self.omega_li)
        dW = skew(self.domega_li)
        G = np.zeros((3, 3))
        for m, r in zip((1.0 - self.mu, self.mu), self.r_it_l, strict=True):
            rn = float(np.linalg.norm(r))
            G -= m / rn**3 * (np.eye(3) - 3.0 * np.outer(r, r) / rn**2)
        A = np.zeros((6, 6))
        A[:3, 3:] = np.eye(3)
        A[3:, :3] = -dW - W @ W + G
        A[3:, 3:] = -2.0 * W
        return A


def j_axis_rotation(j_axis: str) -> np.ndarray:
    """``R`` (3 x 3) from the default LVLH axes to those of ``j_axis`` (one of :data:`J_AXES`)."""
    from proxops.validation import InputError

    if j_axis not in J_AXES:
        raise InputError("j_axis", j_axis, f"must be one of {', '.join(J_AXES)}")
    return np.eye(3) if j_axis == "anti-momentum" else np.diag([-1.0, -1.0, 1.0])


def lvlh_frame(target_state: np.ndarray, mu: float, j_axis: str = "anti-momentum"
               ) -> LvlhFrame:
    """The LVLH frame of a target at the non-dimensional synodic state ``target_state``.

    Parameters
    ----------
    target_state : ndarray
        Non-dimensional synodic state of the target (6).
    mu : float
        Mass parameter.
    j_axis : str
        ``"anti-momentum"`` (thesis (2.52), default) or ``"momentum"`` (its prose), see the
        module docstring.

    Returns
    -------
    LvlhFrame
    """
    R = j_axis_rotation(j_axis)
    s = np.asarray(target_state, float)
    moon = np.array([1.0 - mu, 0.0, 0.0])
    earth = np.array([-mu, 0.0, 0.0])
    r = s[:3] - moon
    rd = s[3:6]
    rdd = crtbp_rhs(0.0, s, (np.array([mu, 0.0, 0.0, 0.0]),))[3:6]
    W = np.array([[0.0, 2.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    rddd = gravity_gradient(mu, s[:3]) @ rd + W @ rdd  # notes 2.2: analytic CRTBP jerk
    h_vec = np.cross(r, rd)
    rn = float(np.linalg.norm(r))
    h = float(np.linalg.norm(h_vec))
    k = -r / rn
    j = -h_vec / h
    i = np.cross(j, k)
    C = np.vstack([i, j, k])
    rdot = float(r @ rd) / rn
    w_j = -float(rd @ i) / rn
    w_k = rn / h * float(rdd @ j)
    omega_ls = np.array([0.0, w_j, w_k])
    dw_j = -(float(rdd @ i) + 2.0 * rdot * w_j) / rn
    dw_k = (float((rdot / h * rdd + rn / h * rddd) @ j)
            - 2.0 * rn**2 / h**2 * float(rdd @ i) * float(rdd @ j))
    domega_ls = np.array([0.0, dw_j, dw_k])
    w_s = C @ np.array([0.0, 0.0, 1.0])  # omega_S/I in L (w = 1 non-dimensional, w' = 0)
    omega_li = omega_ls + w_s
    domega_li = domega_ls - np.cross(omega_ls, w_s)
    # a constant rotation R of the axes: every L component is R times the default's
    return LvlhFrame(R @ C, R @ omega_ls, R @ domega_ls, R @ omega_li, R @ domega_li,
                     (R @ C @ (s[:3] - earth), R @ C @ r), mu)


def synodic_state_matrix(target_state: np.ndarray, mu: float) -> np.ndarray:
    """``A_S`` of the relative motion in S (the CRTBP Jacobian at the target)."""
    return crtbp_jacobian(mu, np.asarray(target_state, float)[:3])
