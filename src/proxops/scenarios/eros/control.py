"""The orbit and attitude MPCs of the Eros station keeping (thesis (6.53)-(6.55), Table 6.3).

Two instances of the generic :class:`proxops.control.ltv_mpc.LtvMpc`:

* orbit: N = 40, Δt = 360 s (240 min horizon), γ = 1000, Q_x = blkdiag(I3, 0_3) on
  {p, f, g}, |u_i| <= 1 cm/s^2, out-of-plane increment nullified (6.53) or free;
* attitude: N = 10, Δt = 36 s (6 min), γ = 1000, Q_x on σ_B/O, |T_i| <= 10 mN m, T̆_u = 0.

Units of the cost (notes P21 [UNSPEC]): the thesis's γ = 1000 only means something in some
units. The defaults here: the orbit cost in canonical units (length ă, time sqrt(ă^3/mu), so
acceleration mu/ă^2: a 100 m error in p weighs γ (100/ă)^2 against Δu in units of the
Keplerian acceleration), and the attitude cost in SI (σ dimensionless, torque in N m). Both
are options (``length_unit``, ``torque_unit``), since the thesis does not state them. Measured
(``proxops run eros --days 2``, i0 = 90 deg, perfect navigation): with the torque in mN m the
6-min attitude horizon sees too little of the 10-h libration about the orbit normal to pay for
the torque, and that libration grows to 22 deg in two days; in N m it stays below 0.01 deg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.control.ltv_mpc import LtvMpc
from proxops.scenarios.eros.gnc_models import (
    TABLE_6_1_MASSES,
    Asteroid,
    AttitudeNodes,
    attitude_rates,
    orbit_input_matrix,
    orbit_rates,
    point_mass_inertia,
)

__all__ = ["AttitudeMpc", "MpcTuning", "OrbitMpc"]


@dataclass(frozen=True)
class MpcTuning:
    """Thesis Table 6.3 and Sec. 6.5.1 (bounds), plus the unit choices of notes P21."""

    orbit_horizon: int = 40
    orbit_dt: float = 360.0
    orbit_gamma: float = 1000.0
    u_max: float = 0.01  # m/s^2 per axis
    out_of_plane: str = "nullified"  # or "free"
    attitude_horizon: int = 10
    attitude_dt: float = 36.0
    attitude_gamma: float = 1000.0
    torque_max: float = 0.01  # N m per axis
    length_unit: float | None = None  # default: ă
    torque_unit: float = 1.0  # N m (SI; see the module docstring)
    substeps_orbit: int = 2
    substeps_attitude: int = 2
    solver: str = "daqp"


class OrbitMpc:
    """Orbit tracking MPC (6.53) on the MEE model with the gravity estimate (C, S, n_max)."""

    def __init__(self, asteroid: Asteroid, a_ref: float, tuning: MpcTuning,
                 C: np.ndarray, S: np.ndarray, n_max: int) -> None:
        self.asteroid = asteroid
        self.tuning = tuning
        L = a_ref if tuning.length_unit is None else tuning.length_unit
        acc = asteroid.mu / L**2  # canonical acceleration unit
        Q = tuning.orbit_gamma * np.diag([1.0 / L**2, 1.0, 1.0, 0.0, 0.0, 0.0])
        R = np.eye(3) / acc**2
        fixed = (2,) if tuning.out_of_plane == "nullified" else ()
        self.set_gravity(C, S, n_max)
        self.mpc = LtvMpc(self._f, 6, 3, tuning.orbit_horizon, tuning.orbit_dt, Q, R,
                          u_min=-tuning.u_max * np.ones(3), u_max=tuning.u_max * np.ones(3),
                          fixed_inputs=fixed, substeps=tuning.substeps_orbit,
                          jacobian="central", solver=tuning.solver, input_scale=acc,
                          input_matrix=self._B)

    def set_gravity(self, C: np.ndarray, S: np.ndarray, n_max: int) -> None:
        self.C = np.ascontiguousarray(C, float)
        self.S = np.ascontiguousarray(S, float)
        self.n_max = int(n_max)

    def _B(self, t, x):
        return orbit_input_matrix(np.ascontiguousarray(x), self.asteroid.mu)

    def _f(self, t, x, u):
        a = self.asteroid
        return orbit_rates(np.ascontiguousarray(t), np.ascontiguousarray(x),
                           np.ascontiguousarray(u), a.mu, a.radius, self.C, self.S,
                           self.n_max, a.omega, a.theta0)


def _skew(v: np.ndarray) -> np.ndarray:
    # batched cross-product matrices [v x] (K, 3, 3)
    S = np.zeros((*v.shape[:-1], 3, 3))
    S[..., 0, 1], S[..., 0, 2], S[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    S[..., 1, 0], S[..., 2, 0], S[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return S


class AttitudeMpc:
    """Attitude tracking MPC (6.55): σ_B/O and ω_B/I, torque in B, gravity model (C, S, n_max)
    in the gravity-gradient torque (learning: n_max = 2; baseline: point mass, n_max = 0)."""

    def __init__(self, asteroid: Asteroid, tuning: MpcTuning, C: np.ndarray, S: np.ndarray,
                 n_max: int, masses: np.ndarray = TABLE_6_1_MASSES) -> None:
        self.asteroid = asteroid
        self.masses = np.ascontiguousarray(masses, float)
        self.J = point_mass_inertia(self.masses)
        self.set_gravity(C, S, n_max)
        self.nodes: AttitudeNodes | None = None
        Q = tuning.attitude_gamma * np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
        R = np.eye(3) / tuning.torque_unit**2
        self.mpc = LtvMpc(self._f, 6, 3, tuning.attitude_horizon, tuning.attitude_dt, Q, R,
                          u_min=-tuning.torque_max * np.ones(3),
                          u_max=tuning.torque_max * np.ones(3),
                          substeps=tuning.substeps_attitude, jacobian=self._jac,
                          solver=tuning.solver, input_scale=1e-3,
                          input_matrix=self._B)
        self._Bbody = np.vstack([np.zeros((3, 3)), np.linalg.inv(self.J)])
        self._Jinv = np.linalg.inv(self.J)

    def set_gravity(self, C: np.ndarray, S: np.ndarray, n_max: int) -> None:
        self.C = np.ascontiguousarray(C, float)
        self.S = np.ascontiguousarray(S, float)
        self.n_max = int(n_max)

    def _B(self, t, x):
        return np.broadcast_to(self._Bbody, (x.shape[0], 6, 3))

    def _jac(self, t, x, u):
        """(A, B, f) at the nodes: central differences (the rule of
        :func:`proxops.control.ltv_mpc.jacobians`, h = 1e-6 max(1, |σ_i|)) in the three σ
        directions only; the ω columns in closed form, since ω enters the model only through
        the kinematics (2.90) and the gyroscopic term of (2.91) (the gravity torque depends on
        the attitude, not the rate): d σ'/dω = C(σ) (2.89), d ω'/dω = J⁻¹([Jω x] - [ω x] J).
        Half the model evaluations of the six-direction central differences, and the same A
        (the ω part of the model is quadratic, so central differences are exact there up to
        rounding)."""
        t = np.asarray(t, float)
        x = np.ascontiguousarray(x, float)
        u = np.ascontiguousarray(u, float)
        K = x.shape[0]
        h = 1e-6 * np.maximum(1.0, np.abs(x[:, :3]))  # (K, 3)
        X = np.broadcast_to(x, (2, 3, K, 6)).copy()
        idx = np.arange(3)
        X[0, idx, :, idx] += h.T
        X[1, idx, :, idx] -= h.T
        fz = self._f(np.broadcast_to(t, (2, 3, K)).reshape(-1), X.reshape(-1, 6),
                     np.broadcast_to(u, (2, 3, K, 3)).reshape(-1, 3)).reshape(2, 3, K, 6)
        A = np.empty((K, 6, 6))
        A[:, :, :3] = ((fz[0] - fz[1]) / (2.0 * h.T[:, :, None])).transpose(1, 2, 0)
        s, w = x[:, :3], x[:, 3:]
        s2 = np.einsum("ki,ki->k", s, s)
        eye = np.eye(3)
        A[:, :3, 3:] = ((1.0 - s2)[:, None, None] * eye + 2.0 * _skew(s)
                        + 2.0 * s[:, :, None] * s[:, None, :]) / 4.0  # C(σ), (2.89)
        Jw = w @ self.J.T
        A[:, 3:, 3:] = self._Jinv @ (_skew(Jw) - _skew(w) @ self.J)
        return A, self._B(t, x), self._f(t, x, u)

    def set_nodes(self, nodes: AttitudeNodes) -> None:
        """The reference orbit at this step's nodes (from :class:`AttitudeGuidance`)."""
        self.nodes = nodes

    def _f(self, t, x, u):
        a, nd = self.asteroid, self.nodes
        return attitude_rates(np.ascontiguousarray(t), np.ascontiguousarray(x),
                              np.ascontiguousarray(u), nd.t, nd.r, nd.R_IO, nd.w_O, self.J,
                              self.masses, a.mu, a.radius, self.C, self.S, self.n_max,
                              a.omega, a.theta0)
