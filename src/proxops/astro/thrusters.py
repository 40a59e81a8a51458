"""Body-fixed impulsive thrusters (thesis Sec. 3.1, eq. (3.1); mishaps (2.66)-(2.69)).

Thruster ``p`` pushes along the fixed unit BODY direction ``w_p`` (the Delta-V direction, not
the exhaust) with an impulse ``0 <= dV_p <= dV_max_p`` [m/s]. In the thesis LVLH frame the
impulse is ``R(sigma)^T w_p dV_p`` with the passive DCM ``R(sigma) = R_L^B`` of (2.87) (the
convention that reproduces the thesis's warm-start Delta-V, notes ch. 3 Sec. 15).

Mishaps (notes ch. 3 Sec. 11.1): ``dV* = R(sigma)^T dR(dtheta) w_p (1 + eps_p) dV_p`` with one
small-rotation misalignment ``dR = exp([dtheta x])`` of the whole array and a multiplicative
level error per thruster; no additive noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog

from proxops.astro.mrp import dcm_from_mrp
from proxops.validation import InputError, require_finite

__all__ = ["ThrusterArray", "misalignment_dcm"]


@dataclass(frozen=True)
class ThrusterArray:
    """``n_T`` body-fixed thrusters: ``directions`` (n_T, 3) unit body vectors and
    ``dv_max`` (n_T,) impulse limits [m/s]."""

    directions: np.ndarray
    dv_max: np.ndarray

    def __post_init__(self) -> None:
        W = np.atleast_2d(require_finite("thrusters.directions", self.directions)).astype(float)
        if W.ndim != 2 or W.shape[1] != 3 or W.shape[0] < 1:
            raise InputError("thrusters.directions", W.shape, "must be (n_T, 3), n_T >= 1")
        norms = np.linalg.norm(W, axis=1)
        bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-6)
        if bad.size:
            raise InputError(f"thrusters.directions[{bad[0]}]", W[bad[0]],
                             f"must be a unit vector (norm {norms[bad[0]]:.6g})")
        dv = np.broadcast_to(require_finite("thrusters.dv_max", self.dv_max),
                             (W.shape[0],)).astype(float)
        if np.any(dv <= 0.0):
            raise InputError("thrusters.dv_max", dv, "must be > 0 for every thruster")
        object.__setattr__(self, "directions", W / norms[:, None])
        object.__setattr__(self, "dv_max", dv.copy())

    @property
    def n(self) -> int:
        """Number of thrusters."""
        return self.directions.shape[0]

    @property
    def primary(self) -> int:
        """Index of "thruster 1" of the warm start: the largest ``dv_max``, ties to the lowest
        index (notes ch. 3 Sec. 7.1)."""
        return int(np.argmax(self.dv_max))

    def lvlh_directions(self, sigma: ArrayLike) -> np.ndarray:
        """(n_T, 3) LVLH directions ``R(sigma)^T w_p`` (thesis (3.1))."""
        R = dcm_from_mrp(np.asarray(sigma, float))
        return self.directions @ R

    def spans_space(self) -> bool:
        """Whether nonnegative combinations of the directions reach every body direction (the
        array can then push any way at a fixed attitude): the origin strictly inside the convex
        hull of the directions, checked as an LP."""
        W = self.directions
        # max t s.t. sum l_p w_p = 0, sum l_p = 1, l_p >= t: t > 0 iff 0 in the hull interior
        n = W.shape[0]
        c = np.zeros(n + 1)
        c[-1] = -1.0
        A_eq = np.zeros((4, n + 1))
        A_eq[0:3, :n] = W.T
        A_eq[3, :n] = 1.0
        A_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
        res = linprog(c, A_ub=A_ub, b_ub=np.zeros(n), A_eq=A_eq, b_eq=[0, 0, 0, 1],
                      bounds=[(0, None)] * n + [(None, 1.0)], method="highs")
        return bool(res.status == 0 and -res.fun > 1e-9)


def misalignment_dcm(dtheta: ArrayLike) -> np.ndarray:
    """``dR = exp([dtheta x])`` (Rodrigues' formula) for the small misalignment angles
    ``dtheta`` [rad] of the thruster array (notes ch. 3 Sec. 11.3: the construction is not
    given; at 1 deg every small-rotation form agrees)."""
    th = np.asarray(dtheta, float).reshape(3)
    a = float(np.linalg.norm(th))
    K = np.array([[0.0, -th[2], th[1]], [th[2], 0.0, -th[0]], [-th[1], th[0], 0.0]])
    if a < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(a) / a * K + (1.0 - np.cos(a)) / a**2 * (K @ K)
