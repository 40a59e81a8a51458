"""Linearized relative motion along a periodic orbit: the LVLH STMs, computed once and cached.

Thesis (2.51)/(4.9): ``Phi' = A_L(t) Phi``; the thesis integrates the LVLH matrix with ode45.
Here (notes 2.2, the jerk-free form) the synodic CRTBP STM over each fine sub-interval,
integrated from the identity together with the target (shared compiled DOP853), is mapped to
LVLH by ``Phi_L(t_b, t_a) = T(t_b) Phi_S(t_b, t_a) T(t_a)^-1`` and scaled to SI (m, m/s):
``Phi_SI = S Phi_nd S^-1`` with ``S = diag(D I3, D w I3)``. Composition over sub-intervals is
exact (integrating each piece from the identity keeps the products well conditioned).

The grid is uniform, ``t_m = t0 + m h`` (``m = 0..M``); the MPC uses ``h = dt / n_LOS`` and
needs ``2 N n_LOS`` steps (notes 6.2: the horizon slides to ``t_{2N-1}``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from proxops.astro.crtbp.dynamics import propagate_stm
from proxops.astro.crtbp.lvlh import j_axis_rotation, lvlh_frame
from proxops.astro.crtbp.periodic import PeriodicOrbit
from proxops.validation import InputError, require_positive

__all__ = ["RelativeStmTable", "relative_stm_table"]


@dataclass(frozen=True)
class RelativeStmTable:
    """LVLH STMs on a uniform grid along the target orbit (SI).

    ``step_stm[m] = Phi_L(t_{m+1}, t_m)``; ``target_nd[m]`` the target's non-dimensional
    synodic state at ``t_m``; ``C[m]`` the S -> L rotation; ``times`` in seconds from ``t0``.
    """

    times: np.ndarray
    step_stm: np.ndarray = field(repr=False)
    target_nd: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    omega_ls: np.ndarray = field(repr=False)
    """``omega_L/S`` in L [rad/s] at each grid time."""
    compute_s: float = 0.0

    @property
    def h(self) -> float:
        return float(self.times[1] - self.times[0])

    def cumulative(self, start: int, count: int) -> np.ndarray:
        """``P[m] = Phi(t_{start+m}, t_start)`` for ``m = 0..count`` (shape (count+1, 6, 6))."""
        if start < 0 or start + count > self.step_stm.shape[0]:
            raise InputError("count", count, f"grid has {self.step_stm.shape[0]} steps; "
                             f"asked for {start}..{start + count}")
        P = np.empty((count + 1, 6, 6))
        P[0] = np.eye(6)
        for m in range(count):
            P[m + 1] = self.step_stm[start + m] @ P[m]
        return P

    def phi(self, b: int, a: int) -> np.ndarray:
        """``Phi(t_b, t_a)`` for grid indices ``b >= a``."""
        return self.cumulative(a, b - a)[-1]


def relative_stm_table(orbit: PeriodicOrbit, t0_nd: float, h_s: float, n_steps: int,
                       j_axis: str = "anti-momentum") -> RelativeStmTable:
    """Precompute the LVLH STM table from the orbit time ``t0_nd`` (non-dimensional, 0 =
    apolune, ``T/2`` = perilune) with ``n_steps`` steps of ``h_s`` seconds; ``j_axis`` picks
    the LVLH axes (:func:`~proxops.astro.crtbp.lvlh.lvlh_frame`)."""
    import time

    w0 = time.perf_counter()
    h_s = require_positive("h_s", h_s)
    j_axis_rotation(j_axis)
    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 1:
        raise InputError("n_steps", n_steps, "must be an integer >= 1")
    n_steps = int(n_steps)
    sysm = orbit.system
    mu = orbit.mu
    tstar = sysm.time_s
    h_nd = h_s / tstar
    S = np.diag([sysm.length_m] * 3 + [sysm.velocity_m_s] * 3)
    Sinv = np.linalg.inv(S)
    states = np.empty((n_steps + 1, 6))
    Cs = np.empty((n_steps + 1, 3, 3))
    wls = np.empty((n_steps + 1, 3))
    Ts = np.empty((n_steps + 1, 6, 6))
    steps = np.empty((n_steps, 6, 6))
    s = orbit.state_at(t0_nd)
    for m in range(n_steps + 1):
        fr = lvlh_frame(s, mu, j_axis)
        states[m], Cs[m], wls[m], Ts[m] = s, fr.C, fr.omega_ls / tstar, fr.T
        if m < n_steps:
            s_next, Phi_s = propagate_stm(s, 0.0, h_nd, mu, tol=1e-13)
            states_next = s_next
            s = states_next
            steps[m] = Phi_s
    for m in range(n_steps):
        Phi_l = Ts[m + 1] @ steps[m] @ np.linalg.inv(Ts[m])
        steps[m] = S @ Phi_l @ Sinv
    times = np.arange(n_steps + 1) * h_s
    return RelativeStmTable(times, steps, states, Cs, wls, time.perf_counter() - w0)
