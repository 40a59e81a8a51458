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

Actuator lag (``MpcTuning.actuator_lag``): the truth passes the torque command through the
first-order transient (2.63) (tau = 0.1 1/s, a 10-s lag in a 36-s interval); the thesis's
model (6.55) applies it at once. The attitude QP is nearly dead-beat in SI units, so the
unmodelled lag makes it overshoot and ring about the minor axis x_B; with the lag in the model
(state [σ, ω, T_act], T_act the controller's own record of its commands through (2.63)) its
one-step rate prediction matches the truth (tests/test_eros_attitude_lag.py) and the ringing
goes (docs/RESULTS.md, "The attitude torque effort after the navigation merge").
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from proxops.control.ltv_mpc import SOLVERS, HorizonModel, LtvMpc, MpcStep, ReferenceSamples
from proxops.scenarios.eros.gnc_models import (
    TABLE_6_1_MASSES,
    Asteroid,
    AttitudeNodes,
    attitude_rates,
    orbit_input_matrix,
    orbit_rates,
    point_mass_inertia,
)
from proxops.scenarios.scenario_file import check_field_type
from proxops.validation import InputError, require_choice, require_positive

__all__ = ["OUT_OF_PLANE", "AttitudeMpc", "MpcTuning", "OrbitMpc"]

OUT_OF_PLANE = ("nullified", "free")
"""The orbit QP's out-of-plane increment: nullified (6.53, the thesis's) or free."""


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
    actuator_lag: float | None = None
    """Rate tau [1/s] of the first-order torque transient dT/dt = tau (T_cmd - T) (thesis
    (2.63), the truth's 0.1 1/s) in the attitude MPC's model, or None: the thesis's model,
    in which the commanded torque acts at once (docs/RESULTS.md: the unmodelled 10-s lag
    makes the 36-s dead-beat attitude loop ring)."""
    substeps_attitude_lag: int = 4
    """RK4 steps per 36-s interval when the lag is modelled (tau h = 0.9: Φ_TT within 4 %
    of exp(-3.6), against 3x with 2 steps)."""

    def __post_init__(self) -> None:
        # strict types (a boolean is not a number, a horizon takes no float), then the rules;
        # every error names the field (a scenario file's [mpc] table lands here)
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("length_unit", "actuator_lag") and v is None:
                continue
            object.__setattr__(self, f.name, check_field_type(
                f.name, v, 0.0 if f.name in ("length_unit", "actuator_lag") else f.default))
        for name in ("orbit_horizon", "attitude_horizon", "substeps_orbit",
                     "substeps_attitude", "substeps_attitude_lag"):
            if getattr(self, name) < 1:
                raise InputError(name, getattr(self, name), "must be an integer >= 1")
        for name in ("orbit_dt", "attitude_dt", "orbit_gamma", "attitude_gamma", "u_max",
                     "torque_max", "torque_unit"):
            require_positive(name, getattr(self, name))
        for name in ("length_unit", "actuator_lag"):
            if getattr(self, name) is not None:
                require_positive(name, getattr(self, name))
        require_choice("out_of_plane", self.out_of_plane, OUT_OF_PLANE)
        require_choice("solver", self.solver, SOLVERS)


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
    in the gravity-gradient torque (learning: n_max = 2; baseline: point mass, n_max = 0).

    With ``tuning.actuator_lag = tau`` the model's state is [σ_B/O, ω_B/I, T_act] (9) with
    the torque transient dT_act/dt = tau (T_cmd - T_act) of (2.63); T_act at each step is
    the controller's own record of its commands through that transient (:meth:`step`), not
    a measurement. Call :meth:`step` (it keeps that record); ``mpc`` is the generic LTV MPC.
    """

    def __init__(self, asteroid: Asteroid, tuning: MpcTuning, C: np.ndarray, S: np.ndarray,
                 n_max: int, masses: np.ndarray = TABLE_6_1_MASSES) -> None:
        self.asteroid = asteroid
        self.masses = np.ascontiguousarray(masses, float)
        self.J = point_mass_inertia(self.masses)
        self.set_gravity(C, S, n_max)
        self.nodes: AttitudeNodes | None = None
        lag = tuning.actuator_lag
        if lag is not None and (isinstance(lag, bool) or not np.isfinite(lag) or lag <= 0):
            raise InputError("actuator_lag", lag, "must be None or a finite rate > 0 [1/s]")
        self.lag = None if lag is None else float(lag)
        n = 6 if self.lag is None else 9
        Q = np.zeros((n, n))
        Q[:3, :3] = tuning.attitude_gamma * np.eye(3)  # Q_x on σ_B/O only (Table 6.3)
        R = np.eye(3) / tuning.torque_unit**2
        self._Bbody = np.vstack([np.zeros((3, 3)), np.linalg.inv(self.J)])
        self._Jinv = np.linalg.inv(self.J)
        self.T_act = np.zeros(3)  # the lagged torque at the next step's start (model record)
        self.model: HorizonModel | None = None  # the discretization of :meth:`prepare`
        if self.lag is None:
            f, jac, B, sub = self._f, self._jac, self._B, tuning.substeps_attitude
        else:
            f, jac, B, sub = self._f_lag, self._jac_lag, self._B_lag, tuning.substeps_attitude_lag
            self._B9 = np.zeros((9, 3))
            self._B9[6:, :] = self.lag * np.eye(3)
        self.mpc = LtvMpc(f, n, 3, tuning.attitude_horizon, tuning.attitude_dt, Q, R,
                          u_min=-tuning.torque_max * np.ones(3),
                          u_max=tuning.torque_max * np.ones(3),
                          substeps=sub, jacobian=jac,
                          solver=tuning.solver, input_scale=1e-3,
                          input_matrix=B)

    def step(self, state: np.ndarray, ref: ReferenceSamples) -> MpcStep:
        """One attitude QP from ``state`` = [σ_B/O, ω_B/I] (6) and the guidance's reference
        (6 states at ``mpc.nodes(t_k)``); returns the :class:`MpcStep` whose ``u`` is applied
        for one interval. With the lag model the state and reference are extended by T_act
        (reference T̆_act = T̆_u = 0) and the record T_act is advanced through the command
        (exact solution of (2.63) over the interval)."""
        if self.lag is None:
            return self.mpc.step(state, ref)
        st = self.mpc.step(self._state(state), self._extended(ref))
        return self._advance(st)

    def prepare(self, ref: ReferenceSamples) -> HorizonModel:
        """Discretize the model once over the reference of q >= N intervals
        (``mpc.nodes(t0, q)``, 6 states; the nodes of :meth:`set_nodes` must cover it) for
        the steps :meth:`step_in` then takes inside it (the scheduler: the ten attitude steps
        of one orbit-MPC period, whose reference and gravity model are fixed for the period)."""
        self.model = self.mpc.discretize(ref if self.lag is None else self._extended(ref))
        return self.model

    def step_in(self, state: np.ndarray, first: int) -> MpcStep:
        """:meth:`step` at interval ``first`` of the :meth:`prepare` d model: the same command
        as :meth:`step` with the reference at ``mpc.nodes(t0 + first dt)`` (the reference and
        the nodes at a given time being the same in both)."""
        if self.lag is None:
            return self.mpc.step_in(state, self.model, first)
        return self._advance(self.mpc.step_in(self._state(state), self.model, first))

    def _state(self, state: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(state, float), self.T_act])

    @staticmethod
    def _extended(ref: ReferenceSamples) -> ReferenceSamples:
        # the 9-state reference: T̆_act = 0 and its rate 0 (T̆_u = 0)
        z = np.zeros((ref.t.shape[0], 3))
        return ReferenceSamples(ref.t, np.concatenate([ref.x, z], axis=1),
                                np.concatenate([ref.xdot, z], axis=1), ref.u)

    def _advance(self, st: MpcStep) -> MpcStep:
        # the record T_act through the command over one interval, exact solution of (2.63)
        e = np.exp(-self.lag * self.mpc.dt)
        self.T_act = st.u + (self.T_act - st.u) * e
        return st

    def _f_lag(self, t, x, u):
        # [σ', ω'] of the 6-state model with the lagged torque; T_act' = tau (u - T_act), (2.63)
        x = np.ascontiguousarray(x, float)
        Ta = np.ascontiguousarray(x[:, 6:9])
        f6 = self._f(t, np.ascontiguousarray(x[:, :6]), Ta)
        return np.concatenate([f6, self.lag * (np.asarray(u, float) - Ta)], axis=1)

    def _B_lag(self, t, x):
        return np.broadcast_to(self._B9, (x.shape[0], 9, 3))

    def _jac_lag(self, t, x, u):
        x = np.ascontiguousarray(x, float)
        Ta = np.ascontiguousarray(x[:, 6:9])
        A6, B6, f6 = self._jac(t, np.ascontiguousarray(x[:, :6]), Ta)
        K = x.shape[0]
        A = np.zeros((K, 9, 9))
        A[:, :6, :6] = A6
        A[:, :6, 6:] = B6  # the lagged torque drives ω' as the command did in (6.55)
        A[:, 6:, 6:] = -self.lag * np.eye(3)
        f = np.concatenate([f6, self.lag * (np.asarray(u, float) - Ta)], axis=1)
        return A, self._B_lag(t, x), f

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
