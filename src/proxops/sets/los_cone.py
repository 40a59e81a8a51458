"""The line-of-sight (approach) cone of a docking port, as five half-spaces.

Thesis eq. (3.4) = (4.4) (notes ch. 3 Sec. 2.3, ch. 4 Sec. 1.3, with the garbled ``b_LOS``
rebuilt from the inequalities): for an approach along ``+x`` of the frame the constraint is
written in,

    x >= c_y (y - y0),  x >= -c_y (y + y0),  x >= c_z (z - z0),  x >= -c_z (z + z0),  x >= 0,

i.e. ``A_LOS [r; v] <= b_LOS`` on the 6-state with zero velocity columns. The side planes meet
at ``x = -c y0`` (the apex lies behind the port); at ``x = 0`` the corridor is
``|y| <= y0, |z| <= z0``; the last plane keeps the chaser off the target. ``c = 1/tan(half
angle)``. Thesis values: ch. 3 ``c = 1``, ``y0 = z0 = 2.5 m`` (45 deg half-angle); ch. 4
``c = sqrt(3)``, ``y0 = z0 = 5 m`` (30 deg).

The constraint is enforced at sample times inside each control interval (thesis (3.18) and
(4.30)): :func:`los_sample_times` gives ``t_{j,l} = t0 + (j-1) dt + l dt / n_LOS``,
``j = 1..N``, ``l = 1..n_LOS``, which lie in ``(t_{j-1}, t_j]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from proxops.sets.polytope import Polytope
from proxops.validation import InputError, require_finite, require_positive

__all__ = ["LosCone", "los_sample_times"]


@dataclass(frozen=True)
class LosCone:
    """Five-plane approach cone along ``+x`` (thesis (3.4)).

    ``c_y``, ``c_z`` are the side-plane slopes (``1/tan`` of the half-angles) and ``y0``,
    ``z0`` [m] the corridor half-widths at the port (``x = 0``).
    """

    c_y: float
    c_z: float
    y0: float
    z0: float

    def __post_init__(self) -> None:
        for name in ("c_y", "c_z", "y0", "z0"):
            require_positive(name, getattr(self, name))

    @classmethod
    def from_half_angle(cls, half_angle_deg: float, half_width: float) -> LosCone:
        """A symmetric cone of the given half-angle [deg] and port half-width [m]."""
        a = float(half_angle_deg)
        if not (np.isfinite(a) and 0.0 < a < 90.0):
            raise InputError("half_angle_deg", half_angle_deg, "must lie in (0, 90)")
        c = 1.0 / np.tan(np.radians(a))
        return cls(c, c, half_width, half_width)

    @property
    def A(self) -> np.ndarray:
        """``A_LOS`` (5 x 6): rows act on the position only."""
        cy, cz = self.c_y, self.c_z
        A = np.zeros((5, 6))
        A[:, 0] = -1.0
        A[0, 1], A[1, 1], A[2, 2], A[3, 2] = cy, -cy, cz, -cz
        return A

    @property
    def b(self) -> np.ndarray:
        """``b_LOS`` (5,) [m]."""
        cy, cz = self.c_y, self.c_z
        return np.array([cy * self.y0, cy * self.y0, cz * self.z0, cz * self.z0, 0.0])

    def polytope(self) -> Polytope:
        """The cone as an (unbounded) H-polytope in the 6-state."""
        return Polytope(self.A, self.b)

    def margins(self, states: ArrayLike) -> np.ndarray:
        """``b - A x`` for each state (rows: states; >= 0 inside), shape ``(n, 5)``; accepts
        positions (n, 3) or states (n, 6)."""
        x = np.atleast_2d(require_finite("states", states))
        if x.shape[1] not in (3, 6):
            raise InputError("states", x.shape, "must have 3 (positions) or 6 columns")
        return self.b[None, :] - x[:, :3] @ self.A[:, :3].T

    def violations(self, states: ArrayLike, tol: float = 0.0) -> np.ndarray:
        """Boolean mask of the states outside the cone by more than ``tol`` [m]."""
        return np.any(self.margins(states) < -tol, axis=1)


def los_sample_times(t0: float, dt: float, n_intervals: int, n_los: int) -> np.ndarray:
    """LOS sample times ``t_{j,l}`` (thesis (3.18), (4.30)), shape ``(n_intervals * n_los,)``,
    ordered by interval then sample; the last sample of interval ``j`` is ``t_j``."""
    require_positive("dt", dt)
    for name, n in (("n_intervals", n_intervals), ("n_los", n_los)):
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise InputError(name, n, "must be an integer >= 1")
    j = np.arange(int(n_intervals))[:, None]
    m = np.arange(1, int(n_los) + 1)[None, :]
    return (float(t0) + j * dt + m * dt / n_los).ravel()
