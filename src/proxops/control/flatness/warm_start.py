"""Warm start of the flatness NLP: the 3-axis-thrust LP and its conversion (thesis Sec. 3.3.2).

LP (thesis (3.31)-(3.33) in the LP form of notes ch. 3 Sec. 7.1, [VERIFIED] there): free LVLH
impulses ``d_j`` at the N+1 nodes, ``min sum_j ||d_j||_1`` subject to the YA propagation on
the LOS samples, the LOS cone, the per-axis bound ``max_p dV_max_p / sqrt(3)``, the terminal
state after the impulse at ``t_N``, and the end impulses parallel to thruster 1 at the
prescribed attitudes, ``d_0 = l_0 R(sigma0)^T w_1``, ``d_N = l_N R(sigma_f)^T w_1`` with
``l >= 0`` (the thesis's quadratic equalities (3.33), whose printed ``A_i`` is corrected to
``e_i e_i^T - v_i^2 I``; the sign-free reading does not reproduce the thesis). Solved with
SciPy's HiGHS. The thesis's "QCLP Delta-V" is ``sum_j ||d_j||_2``, the thruster-1 total
after the conversion (3.34).

Conversion (thesis (3.34)-(3.39), corrected as notes ch. 3 Sec. 7.2): thruster 1 fires
``||d_j||``; its LVLH direction must be ``v_j = d_j/||d_j||`` at every node with an impulse and
``R(sigma)^T w_1`` at the two ends when they have none. Between consecutive mandatory nodes
the attitude turns by the minimal rotation, about the axis ``e_B = R(sigma_prev)(v_prev x
v_new)/|.|`` in the previous body frame (the printed LVLH axis ``v_i x v_{i-1}`` points the
thruster the wrong way), by the cumulative fraction ``s_j`` of the angle, composed from the
last mandatory attitude (3.38). The last node is set to ``sigma_f`` ([AMBIG], the NLP enforces
it anyway), and the control points solve (3.39).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from proxops.astro.mrp import dcm_from_mrp, mrp_compose
from proxops.control.flatness.problem import RendezvousProblem

__all__ = ["LpWarmStart", "Plan", "WarmStartError", "convert_to_thruster_plan", "solve_lp"]


class WarmStartError(RuntimeError):
    """The warm-start LP is infeasible or failed (stage ``warm start LP``)."""


@dataclass(frozen=True)
class LpWarmStart:
    """Solution of the 3-axis LP: LVLH impulses ``d`` (N+1, 3) [m/s]."""

    d: np.ndarray
    l1_objective: float
    """``sum_j ||d_j||_1`` [m/s] (the LP objective)."""
    solve_s: float

    @property
    def dv_total(self) -> float:
        """``sum_j ||d_j||_2`` [m/s]: the thesis's "QCLP" Delta-V (Tables 3.5, 3.11)."""
        return float(np.linalg.norm(self.d, axis=1).sum())


@dataclass(frozen=True)
class Plan:
    """A thruster-and-attitude plan on a window: impulses ``dv`` (n_T, N+1) [m/s] and MRP
    control points ``c`` (n_c, 3)."""

    dv: np.ndarray
    c: np.ndarray

    @property
    def dv_total(self) -> float:
        return float(self.dv.sum())


def solve_lp(problem: RendezvousProblem) -> LpWarmStart:
    """Solve the warm-start LP (module docstring) with HiGHS."""
    import time

    N = problem.N
    win = problem.window(0)
    thr = problem.vehicle.thrusters
    w1 = thr.directions[thr.primary]
    v0 = dcm_from_mrp(problem.sigma0).T @ w1
    vN = dcm_from_mrp(problem.sigmaf).T @ w1
    bound = float(thr.dv_max.max()) / np.sqrt(3.0)
    ni = 3 * (N - 1)
    nz = 2 * ni + 2
    # d = D z, z = [u+ (interior), u- (interior), l0, lN]
    D = np.zeros((3 * (N + 1), nz))
    D[3:3 * N, :ni] = np.eye(ni)
    D[3:3 * N, ni:2 * ni] = -np.eye(ni)
    D[0:3, 2 * ni] = v0
    D[3 * N:, 2 * ni + 1] = vN
    GD = win.Gamma @ D
    S = win.los_times.size
    A_s = np.kron(np.eye(S), problem.los.A)
    b_s = np.tile(problem.los.b, S) - A_s @ (win.F @ problem.x0)
    A_ub = A_s @ GD
    A_eq = GD[-6:]
    b_eq = problem.xf - (win.F @ problem.x0)[-6:]
    c = np.concatenate([np.ones(2 * ni), [np.abs(v0).sum(), np.abs(vN).sum()]])
    bounds = [(0.0, bound)] * (2 * ni) + [(0.0, bound / np.abs(v0).max()),
                                          (0.0, bound / np.abs(vN).max())]
    t = time.perf_counter()
    res = linprog(c, A_ub=A_ub, b_ub=b_s, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    solve_s = time.perf_counter() - t
    if res.status != 0:
        raise WarmStartError(f"warm start LP: {res.message} (status {res.status}): no 3-axis "
                             "impulse sequence reaches the final state inside the LOS cone "
                             "within the per-axis bounds")
    d = (D @ res.x).reshape(N + 1, 3)
    return LpWarmStart(d, float(res.fun), solve_s)


def _perpendicular(v: np.ndarray) -> np.ndarray:
    a = np.eye(3)[int(np.argmin(np.abs(v)))]
    u = np.cross(v, a)
    return u / np.linalg.norm(u)


def convert_node_attitudes(problem: RendezvousProblem, d: np.ndarray,
                           tol: float = 1e-9) -> np.ndarray:
    """(N+1, 3) node attitudes pointing thruster 1 along every LP impulse (module docstring)."""
    N = problem.N
    thr = problem.vehicle.thrusters
    w1 = thr.directions[thr.primary]
    mags = np.linalg.norm(d, axis=1)
    mandatory = sorted({0, N} | set(np.flatnonzero(mags > tol).tolist()))
    v = {}
    for j in mandatory:
        if mags[j] > tol:
            v[j] = d[j] / mags[j]
        else:  # notes pitfall 14.4: zero end impulse -> the prescribed attitude's direction
            v[j] = dcm_from_mrp(problem.sigma0 if j == 0 else problem.sigmaf).T @ w1
    sig = np.zeros((N + 1, 3))
    # the first mandatory node is node 0; if it has an impulse, point thruster 1 there
    sig[0] = problem.sigma0
    v_prev = dcm_from_mrp(problem.sigma0).T @ w1
    j_prev = 0
    pending = [j for j in mandatory if j > 0 or mags[0] > tol]
    if pending and pending[0] == 0:
        pending = pending[1:]
        sig[0] = problem.sigma0  # sigma(t0) is prescribed; the NLP fixes any mismatch
        v_prev = v[0]
    for j_new in pending:
        vn = v[j_new]
        axis = np.cross(v_prev, vn)
        sn = np.linalg.norm(axis)
        cos = float(np.clip(v_prev @ vn, -1.0, 1.0))
        theta = float(np.arccos(cos))
        if sn < 1e-12:
            axis_l = _perpendicular(v_prev) if cos < 0 else np.zeros(3)
        else:
            axis_l = axis / sn
        e_b = dcm_from_mrp(sig[j_prev]) @ axis_l
        for j in range(j_prev + 1, j_new + 1):
            s = (j - j_prev) / (j_new - j_prev)
            sig[j] = mrp_compose(sig[j_prev], e_b * np.tan(s * theta / 4.0))
        j_prev, v_prev = j_new, vn
    sig[N] = problem.sigmaf  # [AMBIG] sigma_N := sigma_f (notes Sec. 7.2)
    return sig


def convert_to_thruster_plan(problem: RendezvousProblem, lp: LpWarmStart) -> Plan:
    """Thruster-1 impulses ``||d_j||`` and the fitted attitude spline (thesis (3.34)-(3.39))."""
    dv = np.zeros((problem.vehicle.thrusters.n, problem.N + 1))
    dv[problem.vehicle.thrusters.primary] = np.linalg.norm(lp.d, axis=1)
    sig = convert_node_attitudes(problem, lp.d)
    return Plan(dv, problem.fit_control_points(sig))
