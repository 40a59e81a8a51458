"""Asteroid 433 Eros as the thesis models it (Sec. 6.5.1, notes ch. 6 Sec. 1.4)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from proxops.astro.gravity_sh import SphericalHarmonicField, load_near15a
from proxops.astro.smallbody.environment import AU
from proxops.astro.smallbody.shape import ShapeModel, load_plate_model

__all__ = ["ErosModel"]


@dataclass(frozen=True)
class ErosModel:
    """433 Eros: NEAR15A gravity, uniform rotation about ``k_A = k_I``, fixed Sun, plate shape.

    Attributes
    ----------
    gravity : SphericalHarmonicField
        The 15x15 normalized field (mu = 4.46275472004e5 m^3/s^2 from the PDS label; the
        thesis rounds it to 4.4628e5), reference radius 16 km.
    period : float
        Rotation period [s] (thesis 5.27 h; the PDS label's rate gives 5.2703 h).
    phase : float
        ``theta_A`` of (6.1) [rad] (unspecified; 0).
    r_sun_I : ndarray
        Sun position in I [m] (thesis: [1.46, 0, 0] AU, fixed).
    shape : ShapeModel
        Body shape for the landmark line of sight (Thomas 1708-plate model, notes P24).
    """

    gravity: SphericalHarmonicField = field(default_factory=load_near15a)
    period: float = 5.27 * 3600.0
    phase: float = 0.0
    r_sun_I: np.ndarray = field(default_factory=lambda: np.array([1.46 * AU, 0.0, 0.0]))
    shape: ShapeModel = field(default_factory=load_plate_model)

    @property
    def mu(self) -> float:
        return self.gravity.mu

    @property
    def omega(self) -> float:
        """Spin rate ``omega_A = 2 pi / T_A`` [rad/s]."""
        return 2.0 * np.pi / self.period
