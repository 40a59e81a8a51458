"""Benchmark of the IBS closed loop: simulated days per wall-second and where the time goes.

Runs the ``zenit2`` scenario for ``days`` simulated days (after the controller synthesis and
the JIT warm-up, which are timed separately) and, in the same run, a baseline: the same
closed loop with the truth integrated by SciPy's ``solve_ivp(method="DOP853")`` calling the
same compiled right-hand side (what a user would write first), over ``baseline_days``.

The beam kernel runs inside the compiled right-hand side, so its share is estimated as
(number of right-hand-side evaluations) x (median time of one kernel call, measured here).

With the default ``target_attitude_source = "estimated"`` the navigation share holds the
target-attitude EKF (its update, the chaser's beam model at the estimates, its prediction):
``attitude_filter_s`` is its in-mission time, and ``attitude_filter_call_s`` the time of one
predict + update on a copy of the mission's filter in a tight loop (what the filter costs
without the rest of the step around it).

``target_rate_deg_s`` starts the target tumbling at that rate (about its transverse body
axis x) instead of the paper's initial rate: the cost of the truth grows with the rate (the
integrator resolves the rotation), which is what the 165-day run meets once the beam torque
has spun the target up.
"""

from __future__ import annotations

import copy
import resource
import time
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np
from scipy.integrate import solve_ivp

from proxops.astro.constants import DAY
from proxops.ibs import force_torque_exact_hull
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.sim.truth.ibs import ibs_rhs, propagate_interval_reference

__all__ = ["run"]


@nb.njit(cache=True)
def _kernel_loop(r, R, d_v, radius, height, dirs, weights, hull, f_full, n):
    acc = 0.0
    for k in range(n):
        r[0] = 0.05 + 1e-9 * k  # defeat hoisting
        f, _m = force_torque_exact_hull(r, R, d_v, radius, height, dirs, weights, hull, f_full)
        acc += f[1]
    return acc


def _kernel_call_s(mission: IbsMission, repeats: int = 20000) -> float:
    """Time of one call of the truth's kernel (full impact) from compiled code."""
    p = mission.params
    g = mission.grid
    r = np.array([0.05, -12.02, 0.03])
    R = np.eye(3)
    hull, f_full = g.hull, g.full_impact()
    _kernel_loop(r, R, p.d_v, p.r_c, p.h_c, g.dirs, g.weights, hull, f_full, 10)
    t0 = time.perf_counter()
    _kernel_loop(r, R, p.d_v, p.r_c, p.h_c, g.dirs, g.weights, hull, f_full, repeats)
    return (time.perf_counter() - t0) / repeats


def _attitude_call_s(mission: IbsMission, repeats: int = 2000) -> float | None:
    """Time of one predict (120 s) + update of the target-attitude EKF, on a copy of the
    mission's filter (None without one)."""
    flt = mission._att_filter
    if flt is None:
        return None
    f = copy.deepcopy(flt)
    dt = mission.params.t_c
    force, torque = np.array([0.1, 0.0, 0.0]), np.zeros(3)
    rate = np.array([0.0, 0.0, 1.0e-3])
    f.advance(dt, force, torque, rate)
    f.update(f.q)
    t0 = time.perf_counter()
    for _ in range(repeats):  # a sample at the predicted attitude: the same arithmetic
        f.advance(dt, force, torque, rate)
        f.update(f.q)
    return (time.perf_counter() - t0) / repeats


class _ScipyTruth:
    """The truth propagator replaced by SciPy's DOP853 on the same right-hand side."""

    def __init__(self, truth: Any) -> None:
        self.truth = truth

    def __getattr__(self, name: str) -> Any:  # grid, hull, counters: those of the truth
        return getattr(self.truth, name)

    def propagate_vector(self, t0, y0, t1, inputs, max_step=np.inf):
        tr = self.truth
        args = tr.args(inputs)
        sol = solve_ivp(lambda t, y: ibs_rhs(t, y, args), (t0, t1), y0, method="DOP853",
                        rtol=tr.rtol, atol=tr.atol)
        tr.n_rhs += sol.nfev
        y = sol.y[:, -1].copy()
        y[12:16] /= np.linalg.norm(y[12:16])
        return y

    def propagate_interval(self, t0, y0, t_c, thrust_y, mass_flow, pulses, pulse_mass_flow,
                           beam_scale=1.0):
        return propagate_interval_reference(self, t0, y0, t_c, thrust_y, mass_flow, pulses,
                                            pulse_mass_flow, beam_scale)


def run(days: float = 2.0, baseline_days: float = 0.05,
        target_rate_deg_s: float | None = None, *,
        note: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Time the closed loop; returns the JSON-ready result.

    ``note``, if given, is called with a one-line description as each stage starts and at
    every quarter of the timed simulation.
    """
    note = note or (lambda _step: None)
    overrides = None
    if target_rate_deg_s is not None:
        overrides = {"parameters": {"omega_t0_deg": [float(target_rate_deg_s), 0.0, 0.0]}}
    scenario = load_scenario(preset="zenit2", overrides=overrides)
    note("synthesizing the controller")
    t0 = time.perf_counter()
    mission = IbsMission(scenario)
    synthesis_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(3):  # JIT warm-up (loads the numba cache); with the estimated target
        mission.step()  # attitude, its EKF starts (by shooting) at the second step
    warmup_s = time.perf_counter() - t0
    c = mission.counters
    c0 = (c.wall_propagation_s, c.wall_controller_s, c.qp_time_s, mission.truth.n_rhs, c.steps,
          c.wall_navigation_s, c.wall_attitude_s)
    t_sim0 = mission.t
    note(f"simulating {days:g} days on the compiled truth")
    quarter = 1
    t0 = time.perf_counter()
    while mission.t - t_sim0 < days * DAY:
        mission.step()
        if mission.t - t_sim0 >= quarter * days * DAY / 4 and quarter < 4:
            note(f"{quarter * days / 4:g} of {days:g} days")
            quarter += 1
    wall = time.perf_counter() - t0
    steps = c.steps - c0[4]
    n_rhs = mission.truth.n_rhs - c0[3]
    kernel_call = _kernel_call_s(mission)
    prop = c.wall_propagation_s - c0[0]
    ctrl = c.wall_controller_s - c0[1]
    qp = c.qp_time_s - c0[2]
    nav = c.wall_navigation_s - c0[5]
    att = c.wall_attitude_s - c0[6]
    att_call = _attitude_call_s(mission)

    # baseline: the same loop with SciPy integrating the truth
    note(f"the SciPy baseline over {baseline_days:g} days")
    base = IbsMission(scenario, tuning=mission.tuning)
    base.truth = _ScipyTruth(base.truth)
    base.step()
    b0 = time.perf_counter()
    while base.t < baseline_days * DAY:
        base.step()
    base_wall = time.perf_counter() - b0
    sim_rate = days / wall
    base_rate = (base.t - base.params.t_c) / DAY / base_wall
    mission_days = 165.6
    return {
        "scenario": "zenit2",
        "target_rate_deg_s": float(np.linalg.norm(scenario.parameters.omega_t0_deg)),
        "simulated_days": days,
        "control_steps": steps,
        "wall_s": wall,
        "sim_days_per_wall_s": sim_rate,
        "projected_165_day_mission_wall_s": mission_days / sim_rate,
        "per_step_s": wall / steps,
        "propagation_s": prop,
        "beam_kernel_s": n_rhs * kernel_call,
        "beam_kernel_call_s": kernel_call,
        "rhs_evaluations": int(n_rhs),
        "rhs_evaluations_per_step": n_rhs / steps,
        "controller_s": ctrl,
        "qp_s": qp,
        "navigation_s": nav,
        "navigation": scenario.parameters.navigation,
        "target_attitude_source": scenario.parameters.target_attitude_source,
        "attitude_filter_s": att,
        "attitude_filter_per_step_s": att / steps,
        "attitude_filter_share_of_step": att / wall,
        "attitude_filter_call_s": att_call,
        "attitude_filter_in_mission_over_call": (att / steps / att_call
                                                 if att_call else None),
        "per_step_split_s": {"truth": prop / steps, "qp": qp / steps,
                             "controller_outside_qp": (ctrl - qp) / steps,
                             "navigation_and_w_check": nav / steps,
                             "bookkeeping": (wall - prop - ctrl - nav) / steps},
        "other_s": wall - prop - ctrl - nav,
        "synthesis_s": synthesis_s,
        "jit_warmup_s": warmup_s,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "baseline_scipy_dop853": {"simulated_days": (base.t - base.params.t_c) / DAY,
                                  "wall_s": base_wall, "sim_days_per_wall_s": base_rate},
        "speedup_vs_scipy_truth": sim_rate / base_rate,
        "targets": {"mission_wall_s_max": 600.0, "stretch_wall_s": 180.0,
                    "met": mission_days / sim_rate <= 600.0,
                    "stretch_met": mission_days / sim_rate <= 180.0},
    }
