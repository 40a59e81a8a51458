"""One closed-loop realization of the flatness MPC on the nonlinear truth (thesis Algorithm 1).

Wiring (notes ch. 3 Sec. 10): the NLP plan is applied at k = 0 (first impulse, wheel torque
until t_1); at each node k = 1..N-1 the truth is measured (perfect full-state feedback: the
pre-impulse relative state and the attitude sigma, sigma_dot, sigma_ddot), the plan is shifted
and the QP solved; the plan's first impulse is fired on the truth with mishaps and its wheel
torque commanded until the next node. At t_N the last plan's braking impulse is fired and the
terminal errors are measured. A failed QP keeps the shifted plan (recorded).

Mishaps (notes 11.3): the misalignment ``dtheta ~ N(bias, std^2)`` [deg] is drawn per impulse
(default) or once per run; the level error ``eps_p ~ N(bias, s^2)`` per thruster and impulse,
``s`` the table's "covariance" value read as a standard deviation (default, the presets') or
literally as a variance (``s = sqrt(value)``, the notes' default). The std reading is the
project's by measurement (docs/RESULTS.md, rendezvous session 11): on the thesis's QP it gives
the thesis's 100-run spreads (cargo dV 1-sigma 0.081 vs 0.075 m/s, position 0.67 vs 0.61 m;
lightweight dV mean 3.144 vs 3.148 m/s), the variance reading ~4x the 1-sigma (cargo dV 0.314,
position 2.34 m).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from proxops.astro.elements import Elements
from proxops.astro.mrp import dcm_from_mrp
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.control.flatness.problem import RendezvousProblem
from proxops.control.flatness.warm_start import Plan
from proxops.sim.truth.rendezvous import RendezvousTruth
from proxops.validation import InputError, require_choice

__all__ = ["Mishaps", "attitude_error", "run_closed_loop"]


@dataclass(frozen=True)
class Mishaps:
    """Thruster mishap model (thesis Tables 3.3 / 3.9, notes 11.3)."""

    misalignment_bias_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    misalignment_std_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    level_bias: float = 0.0
    level_spread: float = 0.0
    level_spread_is: str = "std"
    """``std`` (default: the tables' spreads reproduced, module docstring) or ``variance``
    (the column header read literally)."""
    misalignment_draw: str = "per_impulse"
    """``per_impulse`` (default) or ``per_run``."""

    def __post_init__(self) -> None:
        if self.level_spread_is not in ("variance", "std"):
            raise InputError("mishaps.level_spread_is", self.level_spread_is,
                             "must be 'variance' or 'std'")
        object.__setattr__(self, "misalignment_draw", require_choice(  # as NRHO takes it
            "mishaps.misalignment_draw", self.misalignment_draw, ("per_impulse", "per_run"),
            separators_alike=True))
        if self.level_spread < 0 or min(self.misalignment_std_deg) < 0:
            raise InputError("mishaps", self, "spreads must be >= 0")

    @property
    def level_std(self) -> float:
        return (math.sqrt(self.level_spread) if self.level_spread_is == "variance"
                else float(self.level_spread))

    def draw_misalignment(self, rng: np.random.Generator) -> np.ndarray:
        b = np.radians(self.misalignment_bias_deg)
        return b + np.radians(self.misalignment_std_deg) * rng.standard_normal(3)

    def draw_levels(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.level_bias + self.level_std * rng.standard_normal(n)


def attitude_error(sigma: np.ndarray, sigma_ref: np.ndarray) -> tuple[float, np.ndarray]:
    """Rotation angle [deg] of ``R(sigma) R(sigma_ref)^T`` and its small-angle vector [deg]
    (body axes)."""
    Re = dcm_from_mrp(np.asarray(sigma, float)) @ dcm_from_mrp(np.asarray(sigma_ref, float)).T
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(Re) - 1.0) / 2.0))))
    vec = np.degrees(0.5 * np.array([Re[1, 2] - Re[2, 1], Re[2, 0] - Re[0, 2],
                                     Re[0, 1] - Re[1, 0]]))
    return ang, vec


def _taylor_rows(problem: RendezvousProblem) -> np.ndarray:
    sp = problem.spline
    return np.stack([sp.basis([0.0], m)[0] / math.factorial(m) for m in range(6)])


def run_closed_loop(problem: RendezvousProblem, plan0: Plan, mpc: FlatnessMpc,
                    mishaps: Mishaps, seed: int, *, target_elements: Elements | None = None,
                    truth_rtol: float = 1e-10, samples_per_interval: int = 10,
                    progress=None) -> dict:
    """Run Algorithm 1 once (module docstring). Returns a dict with the per-node series
    (``nodes``), the dense truth samples (``samples``) and the scalar results."""
    p = problem
    rng = np.random.default_rng(seed)
    wheels = p.vehicle.wheels
    truth = RendezvousTruth(p.vehicle.inertia, p.h_tot, wheels.h_max, wheels.hdot_max,
                            p.orbit.mu, rtol=truth_rtol)
    el = target_elements or Elements(p.orbit.a, p.orbit.e, 0.0, 0.0, 0.0, float(p.nu0))
    y = truth.initial_state(el, p.x0, p.sigma0)
    W = p.vehicle.thrusters.directions
    T = _taylor_rows(p)
    dtheta_run = mishaps.draw_misalignment(rng)
    plan = plan0
    nodes, samples = [], []
    qp = {"ok": [], "status": [], "build_s": [], "solve_s": []}
    dv_applied = np.zeros(p.vehicle.thrusters.n)
    cmd = None
    n_steps = p.N

    def fire(y, dv, t):
        dth = (dtheta_run if mishaps.misalignment_draw == "per_run"
               else mishaps.draw_misalignment(rng))
        eps = mishaps.draw_levels(rng, dv.size)
        y2, dvl = truth.apply_impulses(y, W, dv, dth, eps)
        truth.reset_step()
        return y2, dvl

    for k in range(n_steps):
        t_k = k * p.dt
        x_k = truth.relative_state(y)
        if k >= 1:
            att = truth.attitude(t_k, y, cmd)
            ref = mpc.shift(plan, (att[1], att[2]), att[0], k=k)
            st = mpc.step(k, x_k, att, ref)
            plan = st.plan
            qp["ok"].append(st.ok)
            qp["status"].append(st.status)
            qp["build_s"].append(st.build_s)
            qp["solve_s"].append(st.solve_s)
        else:
            att = truth.attitude(t_k, y, truth.command(0.0, T @ plan.c))
        dv = plan.dv[:, 0].copy()
        y, dvl = fire(y, dv, t_k)
        dv_applied += dv
        nodes.append({"t_s": t_k, "x": x_k, "sigma": att[0], "dv": dv, "dv_lvlh": dvl,
                      "h_rw": y[18:21].copy(),
                      "sigma_plan_next": p.spline.evaluate(plan.c, p.dt)[0],
                      "sigma_plan_end": (p.basis["node"] @ plan.c)[p.N - k]})
        cmd = truth.command(t_k, T @ plan.c)
        for m in range(1, samples_per_interval + 1):
            t1 = t_k + m * p.dt / samples_per_interval
            y = truth.propagate(t1 - p.dt / samples_per_interval, y, t1, cmd)
            _, sd, _ = truth.attitude(t1, y, cmd)
            samples.append((t1, truth.relative_state(y), y[12:15].copy(), sd,
                            y[18:21].copy()))
        if progress is not None:
            progress(k + 1, n_steps)
    # final braking impulse of the last plan (its node 1 is t_N)
    t_N = p.N * p.dt
    x_pre = truth.relative_state(y)
    att = truth.attitude(t_N, y, cmd)
    dv = plan.dv[:, 1].copy()
    y, dvl = fire(y, dv, t_N)
    dv_applied += dv
    x_f = truth.relative_state(y)
    nodes.append({"t_s": t_N, "x": x_pre, "sigma": att[0], "dv": dv, "dv_lvlh": dvl,
                  "h_rw": y[18:21].copy()})
    ang, vec = attitude_error(y[12:15], p.sigmaf)
    ang_plan, _ = attitude_error(y[12:15], (p.basis["node"] @ plan.c)[1])
    # the last plan's own attitude at t_N against sigma_f: what the QP chose (the truth
    # follows the plan to ang_plan)
    ang_plan_f, _ = attitude_error((p.basis["node"] @ plan.c)[1], p.sigmaf)
    w_bl = y[15:18] - dcm_from_mrp(y[12:15]) @ p.omega_li(t_N)[0][0]
    # diagnostic of the instant the terminal attitude is read at (docs/RESULTS.md): one more
    # interval after t_N, the wheels following the last plan's tail (its reference shifted to
    # t_N from the measured attitude, as the controller would fly with a zero increment; that
    # window ends at sigma_f at rest one node later), no impulse
    att_N = truth.attitude(t_N, y, cmd)
    tail = mpc.shift(plan, (att_N[1], att_N[2]), att_N[0], k=n_steps)
    y_tail = truth.propagate(t_N, y, t_N + p.dt, truth.command(t_N, T @ tail.c))
    ang_tail, vec_tail = attitude_error(y_tail[12:15], p.sigmaf)
    ang_tail_plan, _ = attitude_error(y_tail[12:15], (p.basis["node"] @ tail.c)[1])
    w_tail = y_tail[15:18] - dcm_from_mrp(y_tail[12:15]) @ p.omega_li(t_N + p.dt)[0][0]
    pos = np.array([s[1][:3] for s in samples])
    viol = int(p.los.violations(pos, tol=1e-6).sum())
    # cone exit depth [m] over the dense samples and at the planner's own LOS instants
    # (thesis (3.18): n_los per interval; those samples are where the QP imposes the cone)
    depth = np.maximum(0.0, -p.los.margins(pos).min(axis=1))
    m_idx = np.arange(depth.size) % samples_per_interval + 1
    at_los = (m_idx * p.n_los) % samples_per_interval == 0
    at_node = m_idx == samples_per_interval  # t_{j}: the last sample of each interval
    solve = np.array(qp["build_s"]) + np.array(qp["solve_s"])
    return {
        "seed": int(seed),
        "dv_mpc_m_s": float(dv_applied.sum()),
        "dv_per_thruster_m_s": dv_applied.tolist(),
        "terminal_position_error_m": float(np.linalg.norm(x_f[:3] - p.xf[:3])),
        "terminal_velocity_error_m_s": float(np.linalg.norm(x_f[3:] - p.xf[3:])),
        "terminal_attitude_error_deg": ang,
        "terminal_attitude_error_vector_deg": vec.tolist(),
        "terminal_attitude_vs_plan_deg": ang_plan,
        "terminal_plan_attitude_error_deg": ang_plan_f,
        "final_impulse_m_s": float(dv.sum()),
        "terminal_rate_error_deg_s": float(np.degrees(np.linalg.norm(w_bl))),
        "attitude_error_after_tail_deg": ang_tail,
        "attitude_error_after_tail_vector_deg": vec_tail.tolist(),
        "attitude_after_tail_vs_plan_deg": ang_tail_plan,
        "rate_error_after_tail_deg_s": float(np.degrees(np.linalg.norm(w_tail))),
        "los_violations": viol,
        "los_max_depth_m": float(depth.max()) if depth.size else 0.0,
        "los_violations_at_los_instants": int((depth[at_los] > 1e-6).sum()),
        "los_max_depth_at_los_instants_m": float(depth[at_los].max()) if at_los.any() else 0.0,
        # the nodes alone (the thesis's trajectory figures join the node states)
        "los_violations_at_nodes": int((depth[at_node] > 1e-6).sum()),
        "los_max_depth_at_nodes_m": float(depth[at_node].max()) if at_node.any() else 0.0,
        "qp_failures": int(sum(not o for o in qp["ok"])),
        # steps solved only by the soft-cone recovery (MpcSettings.infeasible_recovery)
        "qp_recoveries": int(sum(o and "->soft_los:" in s_
                                 for o, s_ in zip(qp["ok"], qp["status"]))),
        "qp_status": qp["status"],
        "qp_solve_median_s": float(np.median(solve)) if solve.size else float("nan"),
        "qp_solve_max_s": float(np.max(solve)) if solve.size else float("nan"),
        "qp_times_s": solve.tolist(),
        "final_state": x_f,
        "nodes": nodes,
        "samples": samples,
        "truth_rhs_evaluations": truth.n_rhs,
        "wall_s": time.perf_counter(),
    }
