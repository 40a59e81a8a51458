"""The five-point-mass spacecraft of thesis Table 6.1 and its gravity-gradient torque (2.93)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np

from proxops.astro.gravity_sh import sh_acceleration
from proxops.validation import InputError, require_positive

__all__ = ["PointMassSpacecraft", "gravity_gradient_torque"]


def _table_6_1() -> tuple[np.ndarray, np.ndarray]:
    offsets = np.array([[8.0, 0, 0], [-2, -2, 0], [-2, 2, 0], [-2, 0, -1], [-2, 0, 1]])
    return offsets, np.full(5, 200.0)


@dataclass(frozen=True)
class PointMassSpacecraft:
    """A rigid spacecraft modelled by point masses (thesis Sec. 6.5.1, Table 6.1).

    Attributes
    ----------
    offsets_B : ndarray (k, 3)
        Mass positions from the centre of mass, body frame B [m].
    masses : ndarray (k,)
        Point masses [kg].
    srp_area, srp_cr : float
        SRP plate area [m^2] and reflectivity coefficient (thesis: 10 m^2, 1.4).
    """

    offsets_B: np.ndarray = field(default_factory=lambda: _table_6_1()[0])
    masses: np.ndarray = field(default_factory=lambda: _table_6_1()[1])
    srp_area: float = 10.0
    srp_cr: float = 1.4

    def __post_init__(self) -> None:
        off = np.asarray(self.offsets_B, float)
        m = np.asarray(self.masses, float)
        if off.ndim != 2 or off.shape[1] != 3 or m.shape != (off.shape[0],):
            raise InputError("offsets_B/masses", (off.shape, m.shape), "need (k, 3) and (k,)")
        if np.any(m <= 0):
            raise InputError("masses", m, "must be > 0")
        com = m @ off / m.sum()
        if np.linalg.norm(com) > 1e-9 * max(1.0, np.abs(off).max()):
            raise InputError("offsets_B", com, "centre of mass must be at the origin")
        require_positive("srp_area", self.srp_area)
        require_positive("srp_cr", self.srp_cr)

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return float(np.sum(self.masses))

    @property
    def inertia(self) -> np.ndarray:
        """Inertia matrix about the centre of mass in B [kg m^2]:
        ``sum m (|d|^2 I - d d^T)`` (Table 6.1 gives diag(2000, 16400, 17600), (6.59))."""
        J = np.zeros((3, 3))
        for d, m in zip(np.asarray(self.offsets_B, float), self.masses, strict=True):
            J += m * (d @ d * np.eye(3) - np.outer(d, d))
        return J


@nb.njit(cache=True)
def gravity_gradient_torque(r_I: np.ndarray, R_IB: np.ndarray, R_IA: np.ndarray,
                            offsets_B: np.ndarray, masses: np.ndarray, mu: float,
                            radius: float, C: np.ndarray, S: np.ndarray, n_max: int
                            ) -> np.ndarray:
    """Gravity torque on the point masses about the centre of mass, in B (thesis (2.93)):
    ``T = sum_j m_j d_j x g(r + d_j)``, with ``g`` the full field of degrees ``0..n_max``
    (``C[0, 0] = 1`` is the point mass ``-mu (r + d)/|r + d|^3``).

    ``r_I`` [m] is the centre of mass in I, ``R_IB``/``R_IA`` the passive DCMs I->B, I->A.
    """
    T = np.zeros(3)
    R_BA = R_IA @ R_IB.T
    r_A = R_IA @ r_I
    for j in range(masses.shape[0]):
        d_B = offsets_B[j]
        g_A = sh_acceleration(r_A + R_BA @ d_B, mu, radius, C, S, 0, n_max)
        g_B = R_BA.T @ g_A
        T += masses[j] * np.cross(d_B, g_B)
    return T
