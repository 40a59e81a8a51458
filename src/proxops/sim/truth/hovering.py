"""Nonlinear truth of the hovering problem: leader and follower in ECI with J2 and drag.

Thesis Sec. 5.6.1 (notes Sec. 9.1): both spacecraft feel point-mass gravity, the J2 zonal
harmonic and aerodynamic drag ``a = -rho |v_r| v_r / (2 B)`` with the ballistic coefficient
``B = m / (S C_D)`` and the air co-rotating with the Earth. The thesis states the dynamics
relative to the leader (eq. in Sec. 5.6.1); integrating both absolute motions in ECI, as done
here, is the same model without the frame terms (and without the two typos the notes list).

The state ``y`` (12) stacks ``[r_leader, v_leader, r_follower, v_follower]`` (ECI, SI). Both
spacecraft are integrated together by the compiled DOP853 of
:mod:`proxops.numerics.integrators`, so they share the step sequence and the truncation errors
largely cancel in the relative state. Impulses are velocity jumps of the follower given in the
thesis LVLH frame of the leader (a jump of the relative velocity equals a jump of the inertial
velocity because the position does not change).

The thesis leaves the density model unspecified; the default here is the U.S. Standard
Atmosphere 1976 (:func:`proxops.astro.atmosphere.get_atmosphere`). The ballistic coefficients
default to ``B_t = 139.80 kg/m^2`` for the leader and ``B = 175.90 kg/m^2`` for the follower
(the thesis's subscript ``t`` = target = leader; its sentence order is ambiguous, notes 9.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.atmosphere import AtmosphereModel, density_table, get_atmosphere
from proxops.astro.constants import OMEGA_EARTH
from proxops.astro.drag import accel_drag, air_relative_velocity
from proxops.astro.elements import Elements, rv_from_coe
from proxops.astro.frames import R_LVLH_TO_THESIS, lvlh_dcm
from proxops.astro.gravity import accel_j2
from proxops.astro.relative.inertial import (
    THESIS_J2,
    THESIS_MU,
    THESIS_R_EARTH,
    relative_state_thesis,
    thesis_state_to_eci,
)
from proxops.astro.relative.orbit import LeaderOrbit
from proxops.numerics.integrators import specialize
from proxops.sim.truth.base import TruthPlant
from proxops.validation import InputError, require_positive, require_shape

__all__ = [
    "HoverTruth",
    "HoverTruthParameters",
    "hover_rhs",
]

# parameter vector indices
_MU, _J2, _RE, _WE, _BL, _BF, _J2ON, _DRAGON = range(8)


@nb.njit(cache=True)
def hover_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """Right-hand side of the two-spacecraft ECI truth (two-body + J2 + drag for both)."""
    phys, h_nodes, log_rho = args
    mu = phys[_MU]
    dy = np.empty(12)
    for k in range(2):
        o = 6 * k
        r = y[o:o + 3]
        v = y[o + 3:o + 6]
        rn = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
        a = -mu / (rn * rn * rn) * r
        if phys[_J2ON] != 0.0:
            a += accel_j2(r, mu, phys[_J2], phys[_RE])
        if phys[_DRAGON] != 0.0:
            vr = air_relative_velocity(r, v, phys[_WE])
            rho = density_table(rn - phys[_RE], h_nodes, log_rho)
            a += accel_drag(rho, vr, 1.0, phys[_BL + k], 1.0)
        dy[o:o + 3] = v
        dy[o + 3:o + 6] = a
    return dy


# own cached DOP853 copy with the right-hand side bound statically (proxops.numerics.integrators);
# after editing hover_rhs, clear the integrators' __pycache__ entries named dop853_hover_truth*
_propagate = specialize(hover_rhs, "dop853_hover_truth")


@dataclass(frozen=True)
class HoverTruthParameters:
    """Physical parameters of the hovering truth (defaults: thesis Sec. 5.6.1)."""

    mu: float = THESIS_MU
    j2: float = THESIS_J2
    r_earth: float = THESIS_R_EARTH
    omega_earth: float = OMEGA_EARTH
    ballistic_leader: float = 139.80
    """``B_t = m / (S C_D)`` of the leader [kg/m^2]."""
    ballistic_follower: float = 175.90
    """``B`` of the follower [kg/m^2]."""
    use_j2: bool = True
    use_drag: bool = True
    atmosphere: str = "us76"

    def __post_init__(self) -> None:
        for name in ("mu", "r_earth", "ballistic_leader", "ballistic_follower"):
            require_positive(name, getattr(self, name))

    def vector(self) -> np.ndarray:
        p = np.zeros(8)
        p[_MU], p[_J2], p[_RE], p[_WE] = self.mu, self.j2, self.r_earth, self.omega_earth
        p[_BL], p[_BF] = self.ballistic_leader, self.ballistic_follower
        p[_J2ON] = 1.0 if self.use_j2 else 0.0
        p[_DRAGON] = 1.0 if self.use_drag else 0.0
        return p


class HoverTruth(TruthPlant):
    """Compiled two-spacecraft propagator with impulsive follower control.

    ``rtol`` is the DOP853 relative tolerance; absolute tolerances are 1e-6 m and 1e-9 m/s.
    The right-hand side has no inputs (impulses are state jumps, :meth:`apply_impulse`).
    """

    name = "hovering truth"
    state_layout = MappingProxyType({"r_leader": slice(0, 3), "v_leader": slice(3, 6),
                    "r_follower": slice(6, 9), "v_follower": slice(9, 12)})
    _propagator = staticmethod(_propagate)

    def __init__(self, params: HoverTruthParameters | None = None,
                 atmosphere: AtmosphereModel | str | None = None, rtol: float = 1e-12) -> None:
        self.params = params if params is not None else HoverTruthParameters()
        if atmosphere is None:
            atmosphere = self.params.atmosphere
        self.atmosphere = (get_atmosphere(atmosphere) if isinstance(atmosphere, str)
                           else atmosphere)
        h_nodes, log_rho = self.atmosphere.table()
        self._args = (self.params.vector(), np.ascontiguousarray(h_nodes, dtype=np.float64),
                      np.ascontiguousarray(log_rho, dtype=np.float64))
        super().__init__(rtol=require_positive("rtol", rtol),
                         atol=np.array([1e-6] * 3 + [1e-9] * 3 + [1e-6] * 3 + [1e-9] * 3))

    def args(self, inputs: None = None) -> tuple:
        """Argument tuple of the right-hand side (parameters and atmosphere table)."""
        return self._args

    # --- state construction ------------------------------------------------------------------
    def initial_state(self, leader: Elements, state_thesis: ArrayLike) -> np.ndarray:
        """Truth state from the leader's elements and the follower's thesis-LVLH state."""
        r_l, v_l = rv_from_coe(leader, self.params.mu)
        y = np.empty(12)
        y[0:3], y[3:6] = r_l, v_l
        a_l = self.rhs(0.0, np.concatenate([r_l, v_l, r_l, v_l]))[3:6]
        y[6:9], y[9:12] = thesis_state_to_eci(state_thesis, r_l, v_l, a_l)
        return y

    def rhs(self, t: float, y: ArrayLike) -> np.ndarray:
        """Evaluate the right-hand side (for cross-checks)."""
        return hover_rhs(float(t), require_shape("y", y, (12,)), self._args)

    # --- propagation ---------------------------------------------------------------------------
    def propagate(self, t0: float, y0: ArrayLike, t1: float, max_step: float = np.inf
                  ) -> np.ndarray:
        """Truth state at ``t1`` from ``y0`` at ``t0`` (no impulse in between)."""
        y0 = require_shape("y", y0, (12,))
        if not t1 >= t0:
            raise InputError("t1", t1, f"must be >= t0 = {t0}")
        return self.integrate(t0, y0, t1, self._args, max_step)

    def apply_impulse(self, y: ArrayLike, dv_thesis: ArrayLike) -> np.ndarray:
        """Copy of ``y`` with the follower's velocity jumped by ``dv_thesis`` [m/s] (thesis LVLH
        of the leader)."""
        yy = require_shape("y", y, (12,)).copy()
        dv = require_shape("dv", dv_thesis, (3,))
        R = lvlh_dcm(yy[0:3], yy[3:6])
        yy[9:12] += R.T @ (R_LVLH_TO_THESIS.T @ dv)
        return yy

    # --- outputs -------------------------------------------------------------------------------
    def relative_state(self, y: ArrayLike, frame_rate: bool = True) -> np.ndarray:
        """Follower relative state in the leader's thesis LVLH frame (6,).

        ``frame_rate=True`` includes the LVLH roll rate caused by the leader's out-of-plane
        perturbing acceleration (exact derivative of the LVLH coordinates).
        """
        yy = require_shape("y", y, (12,))
        a_l = self.rhs(0.0, yy)[3:6] if frame_rate else None
        return relative_state_thesis(yy[0:3], yy[3:6], yy[6:9], yy[9:12], a_l)

    def leader_orbit(self, y: ArrayLike) -> tuple[LeaderOrbit, float]:
        """Osculating Keplerian orbit of the leader and its true anomaly in [0, 2 pi)."""
        yy = require_shape("y", y, (12,))
        return LeaderOrbit.from_rv(yy[0:3], yy[3:6], self.params.mu)
