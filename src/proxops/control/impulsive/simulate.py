"""Closed-loop hovering runs: any controller with ``decide(nu, state) -> (dv, info)``.

Two plants:

* :func:`simulate_linear`: the linear Keplerian model in thesis LVLH, exact Yamanaka-Ankersen
  propagation, optionally with a disturbance acceleration (then the Tschauner-Hempel equations
  are integrated in true anomaly);
* :func:`simulate_truth`: the nonlinear J2 + drag truth of
  :class:`proxops.sim.truth.HoverTruth` (passed in: control does not import sim); the
  controller sees the follower's thesis-LVLH state and the leader's osculating orbit and
  anomaly.

The controller is sampled every ``dnu`` of leader true anomaly (thesis: 1 deg); the box is
checked on ``n_sub`` sub-samples per step and the time in the box is accumulated in time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from proxops.astro.elements import coe_from_rv
from proxops.astro.relative.orbit import LeaderOrbit
from proxops.astro.relative.yamanaka import ya_propagate
from proxops.control.impulsive.box import HoverBox
from proxops.validation import InputError, require_choice, require_positive, require_shape

__all__ = ["HoverRun", "simulate_linear", "simulate_truth"]


@dataclass
class HoverRun:
    """Record of a closed-loop run.

    ``t`` [s], ``nu`` (unwrapped) and ``states`` (n, 6) at the sampling instants (before the
    impulse); ``y_final``/``t_final`` the final plant state (truth: 12, linear: 6) and time;
    ``impulses`` a list of ``(t, nu, dv (3,), mode)``; ``modes`` the controller mode
    of every sample; ``cpu_time`` [s] (process time) spent in ``decide``; the box checks
    ``check_t`` (end time of each sub-step), ``check_dt`` and ``check_in``.
    """

    t: np.ndarray
    nu: np.ndarray
    states: np.ndarray
    impulses: list = field(default_factory=list)
    cpu_time: float = 0.0
    modes: list = field(default_factory=list)
    check_t: list = field(default_factory=list)
    check_dt: list = field(default_factory=list)
    check_in: list = field(default_factory=list)
    y_final: np.ndarray | None = None
    t_final: float = 0.0

    def _record(self, t_end: float, dt: float, inside: bool) -> None:
        self.check_t.append(t_end)
        self.check_dt.append(dt)
        self.check_in.append(bool(inside))

    @property
    def total_time(self) -> float:
        return float(np.sum(self.check_dt))

    @property
    def time_in_box(self) -> float:
        return float(np.sum(np.asarray(self.check_dt)[np.asarray(self.check_in, bool)]))

    @property
    def fraction_in_box(self) -> float:
        return self.fraction_in_box_after(-np.inf)

    def fraction_in_box_after(self, t_start: float) -> float:
        """Fraction of the time after ``t_start`` [s] spent inside the box."""
        tt = np.asarray(self.check_t)
        dt = np.asarray(self.check_dt)
        sel = tt - dt >= t_start - 1e-9
        tot = float(np.sum(dt[sel]))
        return float(np.sum(dt[sel & np.asarray(self.check_in, bool)])) / tot if tot else np.nan

    def hovering_start(self) -> float | None:
        """Time [s] of the first sample whose controller mode says the state is in S_D (the
        thesis's start of the hovering phase), or None."""
        for t, m in zip(self.t, self.modes):
            if m == "wait_in_set" or m == "global:in_set":
                return float(t)
        return None

    def impulses_after(self, t_start: float) -> list:
        return [imp for imp in self.impulses if imp[0] >= t_start - 1e-9]

    @property
    def fuel_l1(self) -> float:
        """Sum of the impulses' L1 norms [m/s] (the thesis's fuel metric, Fig. 5.17)."""
        return float(sum(np.abs(dv).sum() for _, _, dv, _ in self.impulses))

    @property
    def fuel_l2(self) -> float:
        return float(sum(np.linalg.norm(dv) for _, _, dv, _ in self.impulses))

    @property
    def n_impulses(self) -> int:
        return len(self.impulses)


def _th_rhs_nu(nu: float, x: np.ndarray, orbit: LeaderOrbit,
               accel: Callable[[float, np.ndarray], np.ndarray] | None) -> np.ndarray:
    """Tschauner-Hempel equations (thesis eq. 2.31) with true anomaly as independent variable."""
    e, k2 = orbit.e, orbit.k2
    rho = 1.0 + e * np.cos(nu)
    nd = k2 * rho * rho
    ndd = -2.0 * k2 * k2 * e * np.sin(nu) * rho**3
    mr3 = k2 * k2 * rho**3
    px, py, pz, vx, vy, vz = x
    a = np.zeros(3) if accel is None else np.asarray(accel(nu, x), float)
    ax = ndd * pz + 2 * nd * vz + nd * nd * px - mr3 * px + a[0]
    ay = -mr3 * py + a[1]
    az = -ndd * px - 2 * nd * vx + nd * nd * pz + 2 * mr3 * pz + a[2]
    return np.array([vx, vy, vz, ax, ay, az]) / nd


def simulate_linear(controller: Any, orbit: LeaderOrbit, state0: ArrayLike, nu0: float,
                    n_orbits: float, box: HoverBox, dnu: float = np.radians(1.0),
                    accel: Callable[[float, np.ndarray], np.ndarray] | None = None,
                    n_sub: int = 4) -> HoverRun:
    """Closed loop on the linear Keplerian model for ``n_orbits`` leader periods.

    ``accel(nu, state) -> (3,)`` [m/s^2, thesis LVLH] is an optional disturbance.
    """
    x = require_shape("state0", state0, (6,)).copy()
    dnu = require_positive("dnu", dnu)
    n_orbits = require_positive("n_orbits", n_orbits)
    if n_sub < 1:
        raise InputError("n_sub", n_sub, "must be >= 1")
    n_steps = round(n_orbits * 2 * np.pi / dnu)
    ts, nus, xs, modes = [], [], [], []
    run = HoverRun(np.zeros(0), np.zeros(0), np.zeros((0, 6)))
    nu = float(nu0)
    t = 0.0
    for _ in range(n_steps):
        ts.append(t)
        nus.append(nu)
        xs.append(x.copy())
        c0 = time.process_time()
        dv, info = controller.decide(nu, x)
        run.cpu_time += time.process_time() - c0
        modes.append(info.get("mode"))
        if np.any(dv != 0.0):
            run.impulses.append((t, nu, np.asarray(dv, float).copy(), info.get("mode")))
            x[3:6] += dv
        sub = nu + dnu * np.arange(1, n_sub + 1) / n_sub
        if accel is None:
            pts = [ya_propagate(x, nu, s, orbit) for s in sub]
        else:
            sol = solve_ivp(_th_rhs_nu, (nu, nu + dnu), x, t_eval=sub, args=(orbit, accel),
                            rtol=1e-10, atol=1e-10, method="DOP853")
            pts = list(sol.y.T)
        prev = nu
        tk = t
        for s, p in zip(sub, pts):
            dt = orbit.time_of_flight(prev, s)
            tk += dt
            run._record(tk, dt, box.contains(p[:3]))
            prev = s
        x = np.asarray(pts[-1], float).copy()
        t += orbit.time_of_flight(nu, nu + dnu)
        nu += dnu
    run.t, run.nu, run.states, run.modes = np.array(ts), np.array(nus), np.array(xs), modes
    run.y_final, run.t_final = x.copy(), t
    return run


def _leader_anomaly(truth: Any, y: np.ndarray) -> tuple[LeaderOrbit, float, float]:
    """Osculating orbit, osculating true anomaly and argument of latitude of the leader."""
    el = coe_from_rv(y[0:3], y[3:6], truth.params.mu)
    return LeaderOrbit(el.a, el.e, truth.params.mu), el.nu, el.argp + el.nu


def simulate_truth(controller: Any, truth: Any, y0: ArrayLike, n_orbits: float,
                   box: HoverBox, dnu: float = np.radians(1.0), n_sub: int = 2,
                   anomaly: str = "auto", stop: Callable[[float], bool] | None = None
                   ) -> HoverRun:
    """Closed loop on the nonlinear truth for ``n_orbits`` (initial osculating) leader periods.

    ``stop(t) -> bool``, if given, is asked before every sample and ends the run early when it
    returns True (e.g. a phase-switching controller ending the hovering phase).

    At every sample the controller receives the leader's true anomaly (unwrapped), the
    follower's thesis-LVLH state and the osculating :class:`LeaderOrbit`; the next sample is
    ``dnu`` of anomaly later (step ``dnu / nu_dot``).

    ``anomaly``: ``"osculating"`` passes the osculating true anomaly (presumably the thesis's
    choice). For a near-circular leader the osculating perigee is ill-defined under J2 (it
    rotates by more than a revolution per orbit and the osculating anomaly runs backwards), so
    ``"latitude"`` passes ``u - omega_0`` instead: the argument of latitude from the initial
    osculating perigee (monotonic; the phase error only enters through ``e cos nu`` terms of
    the J2-size osculating eccentricity). ``"auto"`` picks ``"latitude"`` when the initial
    osculating eccentricity is below 0.01.
    """
    y = require_shape("y0", y0, (12,)).copy()
    dnu = require_positive("dnu", dnu)
    n_orbits = require_positive("n_orbits", n_orbits)
    anomaly = require_choice("anomaly", anomaly, ("auto", "osculating", "latitude"))
    orb0, nu_osc, u0 = _leader_anomaly(truth, y)
    if anomaly == "auto":
        anomaly = "latitude" if orb0.e < 0.01 else "osculating"
    omega0 = u0 - nu_osc
    prev_w = float(nu_osc) if anomaly == "osculating" else float(u0 - omega0)
    nu_u = prev_w
    t = 0.0
    t_end = n_orbits * orb0.period
    ts, nus, xs, modes = [], [], [], []
    run = HoverRun(np.zeros(0), np.zeros(0), np.zeros((0, 6)))
    while t < t_end - 1e-9:
        if stop is not None and stop(t):
            break
        orb, nu_osc, u = _leader_anomaly(truth, y)
        nu_w = float(nu_osc) if anomaly == "osculating" else float(u - omega0)
        nu_u += (nu_w - prev_w + np.pi) % (2 * np.pi) - np.pi
        prev_w = nu_w
        x = truth.relative_state(y)
        ts.append(t)
        nus.append(nu_u)
        xs.append(x)
        c0 = time.process_time()
        dv, info = controller.decide(nu_u, x, orb)
        run.cpu_time += time.process_time() - c0
        modes.append(info.get("mode"))
        if np.any(dv != 0.0):
            run.impulses.append((t, nu_u, np.asarray(dv, float).copy(), info.get("mode")))
            y = truth.apply_impulse(y, dv)
        dt = min(dnu / orb.nu_dot(nu_u), t_end - t)
        for _ in range(n_sub):
            t1 = t + dt / n_sub
            y = truth.propagate(t, y, t1)
            run._record(t1, t1 - t, box.contains(truth.relative_state(y, frame_rate=False)[:3]))
            t = t1
    run.t, run.nu, run.states, run.modes = np.array(ts), np.array(nus), np.array(xs), modes
    run.y_final, run.t_final = y.copy(), t
    return run
