"""Constants and scaling of the Earth-Moon CRTBP (thesis Sec. 4.5.1 and App. B).

Non-dimensional units: length ``D`` (Earth-Moon distance), time ``T* = 1/omega`` with
``omega = sqrt((mu1 + mu2) / D^3)``, mass parameter ``beta = mu2 / (mu1 + mu2)`` (the thesis's
``beta``; most papers write ``mu``). Synodic frame S: origin at the barycentre, Earth at
``x = -beta``, Moon at ``x = 1 - beta`` (non-dimensional).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.validation import require_positive

__all__ = ["EARTH_MOON", "MOON_RADIUS_KM", "SYNODIC_MONTH_DAYS", "CrtbpSystem"]

MOON_RADIUS_KM = 1737.4
"""Mean lunar radius [km] used for the perilune and apolune altitudes (notes ch. 4 Sec. 10.3;
the thesis does not say which radius it used)."""
SYNODIC_MONTH_DAYS = 29.5
"""Lunar synodic month used by the thesis for the resonances [d]."""


@dataclass(frozen=True)
class CrtbpSystem:
    """Two primaries on circular orbits about their barycentre.

    ``mu1_km3_s2``, ``mu2_km3_s2``: gravitational parameters of the larger (Earth) and smaller
    (Moon) primary; ``distance_km``: their constant distance ``D``.
    """

    mu1_km3_s2: float = 398600.4
    mu2_km3_s2: float = 4904.869
    distance_km: float = 384400.0

    def __post_init__(self) -> None:
        for name in ("mu1_km3_s2", "mu2_km3_s2", "distance_km"):
            require_positive(name, getattr(self, name))

    @property
    def beta(self) -> float:
        """Mass parameter ``mu2 / (mu1 + mu2)``."""
        return self.mu2_km3_s2 / (self.mu1_km3_s2 + self.mu2_km3_s2)

    @property
    def omega(self) -> float:
        """Angular rate of the synodic frame [rad/s]."""
        return float(np.sqrt((self.mu1_km3_s2 + self.mu2_km3_s2) / self.distance_km**3))

    @property
    def length_m(self) -> float:
        """Length unit ``D`` [m]."""
        return self.distance_km * 1e3

    @property
    def time_s(self) -> float:
        """Time unit ``T* = 1/omega`` [s]."""
        return 1.0 / self.omega

    @property
    def velocity_m_s(self) -> float:
        """Velocity unit ``D omega`` [m/s]."""
        return self.length_m * self.omega

    @property
    def mu1_m3_s2(self) -> float:
        return self.mu1_km3_s2 * 1e9

    @property
    def mu2_m3_s2(self) -> float:
        return self.mu2_km3_s2 * 1e9

    def primary_positions_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions of Earth and Moon in the synodic frame S [m]."""
        d = self.length_m
        return np.array([-self.beta * d, 0.0, 0.0]), np.array([(1.0 - self.beta) * d, 0.0, 0.0])

    def state_to_si(self, state_nd: np.ndarray) -> np.ndarray:
        """Synodic state ``[r, v]`` (non-dimensional) -> SI [m, m/s]."""
        s = np.asarray(state_nd, float).copy()
        s[..., :3] *= self.length_m
        s[..., 3:6] *= self.velocity_m_s
        return s

    def state_to_nd(self, state_si: np.ndarray) -> np.ndarray:
        """Synodic state ``[r, v]`` in SI -> non-dimensional."""
        s = np.asarray(state_si, float).copy()
        s[..., :3] /= self.length_m
        s[..., 3:6] /= self.velocity_m_s
        return s

    def days(self, t_nd: float) -> float:
        """Non-dimensional time -> days."""
        return float(t_nd) * self.time_s / 86400.0


EARTH_MOON = CrtbpSystem()
"""Earth-Moon system with the thesis constants (mu1 = 398600.4, mu2 = 4904.869 km^3/s^2,
D = 384400 km)."""
