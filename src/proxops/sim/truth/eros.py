"""Truth of the Eros station-keeping problem (thesis (6.58), notes ch. 6 Sec. 1.6).

The thesis writes the truth in MEE + sigma_B/O; as the notes recommend ([UNSPEC]
integrator) the state here is inertial Cartesian with sigma_B/I, propagated by the compiled
DOP853 at tight tolerance in segments of the sensor period (3.6 s); MEE and sigma_B/O are
outputs. State ``y`` (18, SI):

* ``r_I, v_I``: position and velocity in the asteroid-centred inertial frame I;
* ``sigma_BI``: MRP of B relative to I (passive ``R_I^B``, eq. (2.87)), switched to the shadow
  set between segments (:meth:`ErosTruth.step`) so that ``|sigma| <= 1``;
* ``omega_B``: angular rate of B relative to I in B [rad/s];
* ``u_O``, ``T_B``: the actual thrust acceleration (RTN frame O, m/s^2) and torque (B, N m).
  They follow the PAM commands through the first-order transient of thesis (2.63),
  ``du/dt = tau (u_cmd - u)`` with ``tau = 0.1 1/s``, whose solution on each PAM interval is
  ``u_k + exp(-tau (t - t_{k-1})) (u_{k-1} - u_k)``.

Forces: the 15x15 NEAR15A field (point mass included, rotating with the asteroid, (6.1)), the
Sun as a third body (2.18) and SRP (2.23, one plate, C_R = 1.4, A = 10 m^2, no eclipse);
torques: the point-mass gravity gradient (2.93) of the five masses of Table 6.1 in the same
15x15 field, plus the commanded torque. The thrust passes through the centre of mass.
"""

from __future__ import annotations

from types import MappingProxyType

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import mee_from_rv, rtn_dcm
from proxops.astro.mrp import dcm_from_mrp, mrp_kinematics_matrix, mrp_switch
from proxops.astro.smallbody.environment import (
    MU_SUN,
    P_SRP_1AU,
    accel_srp,
    accel_third_body,
    asteroid_dcm,
)
from proxops.astro.smallbody.eros import ErosModel
from proxops.astro.smallbody.spacecraft import PointMassSpacecraft, gravity_gradient_torque
from proxops.numerics.integrators import specialize
from proxops.sim.truth.base import TruthPlant
from proxops.validation import InputError, require_finite, require_shape

__all__ = ["ErosTruth", "eros_rhs"]

# parameter vector indices
_MU, _RE, _W, _PH, _NMAX, _MASS, _CR, _AREA, _PSRP, _MUS, _TAU, _SUNON, _SRPON = range(13)
_NPAR = 13


@nb.njit(cache=True)
def eros_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """Right-hand side of the Eros truth (state layout in the module docstring)."""
    par, C, S, r_sun, offsets, masses, J, u_cmd, T_cmd = args
    n_max = int(par[_NMAX])
    r = y[0:3]
    v = y[3:6]
    sigma = y[6:9]
    w = y[9:12]
    u_O = y[12:15]
    T_B = y[15:18]
    R_IA = asteroid_dcm(t, par[_W], par[_PH])
    a = R_IA.T @ sh_acceleration(R_IA @ r, par[_MU], par[_RE], C, S, 0, n_max)
    if par[_SUNON] != 0.0:
        a += accel_third_body(r, r_sun, par[_MUS])
    if par[_SRPON] != 0.0:
        a += accel_srp(r, r_sun, par[_MASS], par[_CR], par[_AREA], par[_PSRP])
    a += rtn_dcm(r, v).T @ u_O
    R_IB = dcm_from_mrp(sigma)
    T = gravity_gradient_torque(r, R_IB, R_IA, offsets, masses, par[_MU], par[_RE], C, S,
                                n_max) + T_B
    dy = np.empty(18)
    dy[0:3] = v
    dy[3:6] = a
    dy[6:9] = mrp_kinematics_matrix(sigma) @ w               # (2.89)
    dy[9:12] = np.linalg.solve(J, T - np.cross(w, J @ w))    # Euler (2.91)
    dy[12:15] = par[_TAU] * (u_cmd - u_O)                     # transient (2.63)
    dy[15:18] = par[_TAU] * (T_cmd - T_B)
    return dy


# after editing eros_rhs, clear the integrators' __pycache__ entries named dop853_eros_truth*
_propagate = specialize(eros_rhs, "dop853_eros_truth")


class ErosTruth(TruthPlant):
    """Compiled orbit-attitude truth near Eros (thesis (6.58); see the module docstring).

    Parameters
    ----------
    eros : ErosModel
        Asteroid (gravity, rotation, Sun).
    spacecraft : PointMassSpacecraft
        Masses, SRP plate.
    degree : int
        Truth gravity degree and order (thesis: 15).
    tau : float
        Actuator transient rate [1/s] (thesis (2.63): 0.1).
    sun, srp : bool
        Include the Sun's third-body attraction / SRP.
    rtol : float
        DOP853 relative tolerance; absolute tolerances 1e-6 m, 1e-9 m/s, 1e-12 (MRP),
        1e-14 rad/s, 1e-14 m/s^2, 1e-12 N m.
    """

    name = "Eros truth"
    state_layout = MappingProxyType({"r_I": slice(0, 3), "v_I": slice(3, 6),
                                     "sigma_BI": slice(6, 9), "omega_B": slice(9, 12),
                                     "u_O": slice(12, 15), "T_B": slice(15, 18)})
    _propagator = staticmethod(_propagate)

    def __init__(self, eros: ErosModel | None = None,
                 spacecraft: PointMassSpacecraft | None = None, degree: int = 15,
                 tau: float = 0.1, sun: bool = True, srp: bool = True,
                 rtol: float = 1e-11) -> None:
        self.eros = eros if eros is not None else ErosModel()
        self.spacecraft = spacecraft if spacecraft is not None else PointMassSpacecraft()
        field = self.eros.gravity.truncated(degree)
        if not tau > 0:
            raise InputError("tau", tau, "must be > 0 (actuator transient rate, 1/s)")
        self.tau = float(tau)
        par = np.zeros(_NPAR)
        par[_MU], par[_RE], par[_W], par[_PH] = field.mu, field.radius, self.eros.omega, \
            self.eros.phase
        par[_NMAX] = degree
        par[_MASS], par[_CR], par[_AREA] = (self.spacecraft.mass, self.spacecraft.srp_cr,
                                            self.spacecraft.srp_area)
        par[_PSRP], par[_MUS], par[_TAU] = P_SRP_1AU, MU_SUN, tau
        par[_SUNON], par[_SRPON] = float(sun), float(srp)
        self.field = field
        self.inertia = self.spacecraft.inertia
        self._static = (par, np.ascontiguousarray(field.C), np.ascontiguousarray(field.S),
                        np.asarray(self.eros.r_sun_I, float),
                        np.ascontiguousarray(self.spacecraft.offsets_B, dtype=float),
                        np.ascontiguousarray(self.spacecraft.masses, dtype=float),
                        np.ascontiguousarray(self.inertia))
        super().__init__(rtol=rtol, atol=np.array([1e-6] * 3 + [1e-9] * 3 + [1e-12] * 3
                                                   + [1e-14] * 3 + [1e-14] * 3 + [1e-12] * 3))

    def args(self, inputs: tuple[ArrayLike, ArrayLike] | None = None) -> tuple:
        """Arguments for the commands ``(u_cmd_O [m/s^2], T_cmd_B [N m])`` held over a call."""
        if inputs is None:
            u, T = np.zeros(3), np.zeros(3)
        else:
            u = np.asarray(inputs[0], float)
            T = np.asarray(inputs[1], float)
        return (*self._static, u, T)

    def rhs(self, t: float, y: ArrayLike, inputs=None) -> np.ndarray:
        """Evaluate the right-hand side (for cross-checks)."""
        return eros_rhs(float(t), require_shape("y", y, (18,)), self.args(inputs))

    def initial_state(self, mee: ArrayLike, sigma_BO: ArrayLike | None = None,
                      omega_BO_B: ArrayLike | None = None) -> np.ndarray:
        """Truth state from initial MEE (thesis Sec. 6.5.1) and the attitude relative to the
        orbital frame O (default ``sigma_B/O = 0`` and ``omega_B/I = omega_O/I``, notes 1.6)."""
        from proxops.astro.mee import orbital_frame_rate, rv_from_mee
        from proxops.astro.mrp import mrp_compose, mrp_from_dcm

        mee = require_finite("mee", require_shape("mee", mee, (6,)))
        if not mee[0] > 0:
            raise InputError("mee[0] (p)", mee[0], "must be > 0")
        r, v = rv_from_mee(mee, self.field.mu)
        R_IO = rtn_dcm(r, v)
        s_bo = np.zeros(3) if sigma_BO is None else require_shape("sigma_BO", sigma_BO, (3,))
        s_oi = mrp_from_dcm(R_IO)
        s_bi = mrp_switch(mrp_compose(s_oi, np.asarray(s_bo, float)))
        w_oi_O = orbital_frame_rate(r, v, 0.0)
        w = dcm_from_mrp(np.asarray(s_bo, float)) @ w_oi_O
        if omega_BO_B is not None:
            w = w + require_shape("omega_BO_B", omega_BO_B, (3,))
        y = np.zeros(18)
        y[0:3], y[3:6], y[6:9], y[9:12] = r, v, s_bi, w
        return y

    def step(self, t0: float, y0: np.ndarray, t1: float, u_cmd_O: ArrayLike,
             T_cmd_B: ArrayLike) -> np.ndarray:
        """State at ``t1`` with the commands held; the MRP is switched to ``|sigma| <= 1``."""
        y = self.integrate(t0, y0, t1, self.args((u_cmd_O, T_cmd_B)))
        s = y[6:9]
        if s @ s > 1.0:
            y[6:9] = mrp_switch(s)
        return y

    def mee(self, y: np.ndarray) -> np.ndarray:
        """Osculating MEE of a truth state (L in (-pi, pi])."""
        return mee_from_rv(y[0:3], y[3:6], self.field.mu)
