"""Global stable impulsive controller of [Arantes-Gilz19] (thesis Appendix D, Algorithm 7).

1. Periodicity (steps 2-10): while ``|d0| > d0_tol`` apply the d0-nulling impulse
   ``dV0 = -d0 B_d0^T / (B_d0 B_d0^T)`` (eq. D.4 with the transposes put right, notes 11.17),
   L2-saturated at ``dv_max`` and nullified below ``dv_min``, then wait ``tau_P``. Guard (notes
   7.3): when the correction is below the minimum impulse bit the orbit is accepted as periodic
   (otherwise the loop never ends).
2. Convergence (steps 11-21): while ``d not in S_D`` solve the SDP (D.5) for ``N`` impulses at
   ``nu_j = nu + (j - 1) tau_I`` of the form ``lambda_j b_perp + dVy_j j_L`` (they keep d0),
   minimizing the L1 norms, with the final state constrained to S_D through the sum-of-squares
   certificate of every face quartic: ``gamma_i(d+) = [tr(Y_i H_{2,1}), ..., tr(Y_i H_{2,5})]``,
   ``Y_i >= 0`` (3x3), ``H_{2,m}`` the 3x3 Hankel matrix with ones on the m-th anti-diagonal.
   The third row of ``C_y`` is zero (the PDF's ``[0 0 0 0 0 2]`` is a typo, notes 7.2).
   Each impulse is then L2-saturated / nullified (steps 14-17) and applied at its anomaly.

The SDP is written once with cvxpy parameters (DPP), so every call only refreshes numbers; the
default solver is Clarabel (SCS also works). The SDP uses the linear Keplerian model with the
leader orbit passed at the call.

Thruster-aware plans (``GlobalStableConfig.plan_limits``, ``null_d0_in_plan``; off by default =
the printed algorithm): the SDP itself respects the saturation and the minimum impulse bit and
the first impulse also nulls the residual d0. The printed algorithm does not acquire S_D on
the J2 + drag truth from the thesis initial state; :class:`GlobalStableController` gives the
measured reasons.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.relative.orbit import LeaderOrbit
from proxops.astro.relative.yamanaka import b_d_matrix, phi_d, state_to_d
from proxops.control.impulsive.admissible import in_admissible_set
from proxops.control.impulsive.box import HoverBox, poly_matrices
from proxops.control.impulsive.reachability import ImpulseLimits
from proxops.validation import InputError, require_choice, require_finite, require_shape

__all__ = [
    "GlobalStableConfig",
    "GlobalStableController",
    "SdpSolution",
    "limit_impulse",
    "solve_global_sdp",
]

_H_SEL = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]],
                  dtype=float)


def timing_summary(timings: dict[str, list[float]]) -> dict[str, dict[str, float]]:
    """``{category: {n, mean, std, max, total}}`` [s] of lists of CPU times."""
    out = {}
    for k, v in timings.items():
        a = np.asarray(v, float)
        out[k] = ({"n": 0, "mean": 0.0, "std": 0.0, "max": 0.0, "total": 0.0} if a.size == 0
                  else {"n": int(a.size), "mean": float(a.mean()), "std": float(a.std()),
                        "max": float(a.max()), "total": float(a.sum())})
    return out


def limit_impulse(dv: np.ndarray, limits: ImpulseLimits) -> np.ndarray:
    """Algorithm 7 steps 4-7 / 14-17: L2 saturation at ``dv_max``, nullification below
    ``dv_min`` (the thesis's adaptation; [Arantes-Gilz19] saturated the infinity norm)."""
    n = float(np.linalg.norm(dv))
    if n > limits.dv_max:
        return dv * (limits.dv_max / n)
    if n < limits.dv_min:
        return np.zeros_like(dv)
    return dv.copy()


def _unit_bperp3(nu: float, e: float) -> np.ndarray:
    c, s = np.cos(nu), np.sin(nu)
    return np.array([e * s, 0.0, 1.0 + e * c]) / np.sqrt(1 + e * e + 2 * e * c)


@dataclass
class SdpSolution:
    """Result of :func:`solve_global_sdp`: anomalies, impulses (N, 3) thesis LVLH [m/s],
    predicted final parameters, solver status and wall time [s]."""

    nus: np.ndarray
    impulses: np.ndarray
    d_final: np.ndarray
    status: str
    solve_time: float
    slack: np.ndarray = field(default_factory=lambda: np.zeros(6))


class _SdpProblem:
    """The DPP-parametrized SDP (D.5) for a fixed number of impulses.

    ``saturate``: every impulse satisfies ``||dV_j||_2 <= dv_max`` (second-order cones) and the
    terminal constraint is soft: face ``i`` of the box may be pushed out by ``s_i >= 0`` at the
    price ``slack_weight * s_i`` (exact penalty: ``s = 0`` whenever the hard problem is feasible
    with saturated impulses, otherwise the plan lands as close to S_D as the thrusters allow).
    The first impulse carries the fixed d0-nulling part ``dv0`` (the ``Delta V^0`` of eq. D.2;
    zero in the thesis's SDP, where d0 is nulled beforehand by steps 2-10).
    """

    def __init__(self, n_impulses: int, saturate: bool = False) -> None:
        N = n_impulses
        self.N = N
        self.saturate = saturate
        self.u = cp.Variable(2 * N)  # [lambda_1, dVy_1, ..., lambda_N, dVy_N]
        self.P = [cp.Parameter((3, 2)) for _ in range(N)]
        self.dv0 = cp.Parameter(3)
        self.c = [cp.Parameter(5) for _ in range(6)]
        self.K = [cp.Parameter((5, 2 * N)) for _ in range(6)]
        self.Y = [cp.Variable((3, 3), PSD=True) for _ in range(6)]
        self.t = cp.Parameter(5)
        self.dv_max = cp.Parameter(nonneg=True)
        self.slack_weight = cp.Parameter(nonneg=True)
        self.s = cp.Variable(6, nonneg=True) if saturate else None
        # dead-zone restriction (saturate only): impulse j is forced to zero (zero[j] = 1) or
        # kept above the minimum bit along a fixed direction (g[j] @ u_j >= lb[j])
        n_dz = N if saturate else 0
        self.zero = [cp.Parameter(nonneg=True) for _ in range(n_dz)]
        self.g = [cp.Parameter(2) for _ in range(n_dz)]
        self.lb = [cp.Parameter() for _ in range(n_dz)]
        dvs = [self.P[j] @ self.u[2 * j:2 * j + 2] + (self.dv0 if j == 0 else 0)
               for j in range(N)]
        cons = []
        for i in range(6):
            Y = self.Y[i]
            gamma = cp.hstack([Y[0, 0], 2 * Y[0, 1], 2 * Y[0, 2] + Y[1, 1], 2 * Y[1, 2],
                               Y[2, 2]])
            rhs = self.c[i] - self.K[i] @ self.u
            if saturate:
                rhs = rhs + self.s[i] * self.t
            cons.append(gamma == rhs)
        cost = sum(cp.norm1(v) for v in dvs)
        if saturate:
            cons += [cp.norm(v, 2) <= self.dv_max for v in dvs]
            for j in range(N):
                uj = self.u[2 * j:2 * j + 2]
                cons += [self.zero[j] * uj == 0, self.g[j] @ uj >= self.lb[j]]
            cost = cost + self.slack_weight * cp.sum(self.s)
        self.problem = cp.Problem(cp.Minimize(cost), cons)

    def solve(self, solver: str) -> str:
        # warm_start=False: cvxpy's default reuses the previous Clarabel solver through
        # update(), whose result then depends on the earlier solves in the process (measured:
        # one case of the eccentricity sweep gave 72, 94 or 109 executed impulses depending on
        # the cases run before it in the same worker). A fresh solver makes every case
        # reproducible on its own.
        self.problem.solve(solver=solver, warm_start=False)
        return str(self.problem.status)


_PROBLEMS: dict[tuple[int, bool], _SdpProblem] = {}


def solve_global_sdp(d: ArrayLike, nu: float, orbit: LeaderOrbit, box: HoverBox,
                     n_impulses: int = 3, tau_i: float = np.radians(30.0),
                     solver: str = "CLARABEL", printed_cy: bool = False,
                     dv_max: float | None = None, dv_min: float | None = None,
                     null_d0: bool = False, slack_weight: float = 10.0) -> SdpSolution:
    """Solve the SDP (D.5): ``N`` impulses at ``nu + (j - 1) tau_i`` landing in S_D at ``nu_N``.

    ``d`` is the parameter vector at ``nu``; the impulses keep d0, whose drift is propagated with
    ``Phi_D``. ``tau_i`` must not be a multiple of pi (the thesis's condition).
    ``printed_cy=True`` uses the misprinted ``C_y`` of the thesis (demonstration only).

    Extensions (all off by default = the thesis's program; :class:`GlobalStableController`
    explains why the approach on the J2 + drag truth needs them):

    * ``dv_max`` [m/s]: thruster-aware plan. The impulses are constrained to
      ``||dV_j||_2 <= dv_max`` and the landing in S_D becomes a soft constraint (each face may
      be pushed out by a slack ``s_i >= 0`` [m] costing ``slack_weight`` [m/s per m], an exact
      penalty: ``s = 0`` whenever S_D is reachable with admissible impulses). Far from the box
      this is the plan that gets closest to S_D with impulses that are executed as planned.
    * ``dv_min`` [m/s] (needs ``dv_max``): minimum-impulse-bit-aware plan. The executable set
      ``{0} U {dv_min <= ||dV|| <= dv_max}`` is not convex; after the minimum-fuel solve, every
      impulse below the bit is forced to zero and the program is solved again (so the remaining
      impulses make up for it instead of the plan landing off by the nullified ones). If no
      impulse is left above the bit (``d`` is closer to S_D than one bit can move it), the
      largest one is kept along its direction with a component ``>= dv_min`` (a convex
      restriction), i.e. the plan moves deeper into S_D instead of doing nothing. At most
      ``N + 1`` solves; impulses below ``1e-3 dv_min`` count as zero.
    * ``null_d0``: the first impulse also carries ``dV0 = -d0 B_d0^T / (B_d0 B_d0^T)`` (the
      ``Delta V^0`` term of eq. D.2), so the plan lands with ``d0 = 0`` even when ``d0`` is too
      small for a separate d0 step above the minimum impulse bit.

    :attr:`SdpSolution.slack` holds the face expansions [m] (zeros without ``dv_max``) and
    ``solve_time`` the total over the solves.
    """
    dd = require_shape("d", d, (6,))
    nu = float(require_finite("nu", nu))
    if int(n_impulses) < 3:
        raise InputError("n_impulses", n_impulses, "must be >= 3 (thesis App. D)")
    tau = float(require_finite("tau_i", tau_i))
    if tau <= 0.0 or abs(np.sin(tau)) < 1e-6:
        raise InputError("tau_i", tau, "must be > 0 and not a multiple of pi")
    solver = require_choice("solver", solver, ("CLARABEL", "SCS"))
    saturate = dv_max is not None
    if saturate and not float(require_finite("dv_max", dv_max)) > 0.0:
        raise InputError("dv_max", dv_max, "must be > 0")
    if dv_min is not None:
        if not saturate:
            raise InputError("dv_min", dv_min, "needs dv_max (the soft-landing program)")
        if not 0.0 <= float(require_finite("dv_min", dv_min)) <= float(dv_max):
            raise InputError("dv_min", dv_min, f"must lie in [0, dv_max = {dv_max}]")
    N = int(n_impulses)
    prob = _PROBLEMS.get((N, saturate))
    if prob is None:
        prob = _PROBLEMS[(N, saturate)] = _SdpProblem(N, saturate)
    e = orbit.e
    nus = nu + tau * np.arange(N)
    t, Cx, Cy, Cz = poly_matrices(e, printed_cy)
    C = np.stack([Cx, Cy, Cz])  # (3, 5, 6)
    HC = [np.tensordot(_H_SEL[i], C, axes=1) for i in range(6)]  # (5, 6) each
    M = np.zeros((6, 2 * N))
    Ps = []
    for j, nj in enumerate(nus):
        Pj = np.zeros((3, 2))
        Pj[:, 0] = _unit_bperp3(nj, e)
        Pj[1, 1] = 1.0
        Ps.append(Pj)
        prob.P[j].value = Pj
        # Phi_D(nu_N, nu_j) B_D P_j = B_D P_j: the impulse keeps d0 (b_perp spans ker B_d0)
        M[:, 2 * j:2 * j + 2] = b_d_matrix(nj, orbit) @ Pj
    for i in range(6):
        prob.K[i].value = HC[i] @ M
    prob.t.value = t
    prob.dv_max.value = float(dv_max) if saturate else 1.0
    prob.slack_weight.value = float(slack_weight)
    dv0_full = GlobalStableController._d0_impulse(dd, nu, orbit) if null_d0 else np.zeros(3)
    phi_end = phi_d(nus[-1], nu, orbit)
    b_now = b_d_matrix(nu, orbit)
    zero = np.zeros(N, bool)
    keep: dict[int, np.ndarray] = {}  # impulse -> unit direction kept above the bit
    total = 0.0
    for _ in range(N + 1):
        dv0 = np.zeros(3) if zero[0] else dv0_full
        prob.dv0.value = dv0
        if saturate:
            for j in range(N):
                prob.zero[j].value = 1.0 if zero[j] else 0.0
                gj = keep.get(j)
                prob.g[j].value = np.zeros(2) if gj is None else Ps[j].T @ gj
                off = float(gj @ dv0) if (gj is not None and j == 0) else 0.0
                # (1 + 1e-6): the solver's tolerance must not put the impulse below the bit
                prob.lb[j].value = 0.0 if gj is None else float(dv_min) * (1 + 1e-6) - off
        d_prop = phi_end @ (dd + b_now @ dv0)
        for i in range(6):
            prob.c[i].value = box.v[i] * t - HC[i] @ d_prop
        t0 = time.perf_counter()
        status = prob.solve(solver)
        total += time.perf_counter() - t0
        if prob.u.value is None:
            return SdpSolution(nus, np.zeros((N, 3)), d_prop, status, total, np.zeros(6))
        u = np.asarray(prob.u.value, float)
        imp = np.stack([Ps[j] @ u[2 * j:2 * j + 2] for j in range(N)])
        imp[0] += dv0
        slack = (np.maximum(np.asarray(prob.s.value, float), 0.0) if saturate
                 else np.zeros(6))
        if dv_min is None or dv_min <= 0.0:
            break
        norms = np.linalg.norm(imp, axis=1)
        free = ~zero & np.array([j not in keep for j in range(N)])
        small = free & (norms < dv_min) & (norms > 1e-3 * dv_min)
        if not small.any():
            break
        if not (free & (norms >= dv_min)).any() and not keep:
            js = int(np.argmax(np.where(small, norms, -1.0)))
            keep[js] = imp[js] / norms[js]
            small[js] = False
        zero |= small
    return SdpSolution(nus, imp, d_prop + M @ u, status, total, slack)


@dataclass
class GlobalStableConfig:
    """Tuning of Algorithm 7 (defaults: thesis Sec. 5.6.1, N = 3, tau_I = 30 deg, tau_P = 5 deg).

    ``d0_tol`` [m]: |d0| accepted as periodic; ``target_margin`` [m] shrinks the box the SDP
    aims at: the minimum-fuel solution lies on the boundary of S_D and the interior-point
    solution is only accurate to ~1e-5 m, so a 1 cm default keeps the landing point inside
    (0 = thesis); ``tol`` [m]: slack of the membership test; ``always_run``: keep cycling
    (d0 check, SDP sequence) even when ``d`` is admissible - the periodic implementation the
    thesis compares against, which computes impulses all along the hovering phase (most of
    them below the minimum impulse bit and nullified).

    ``plan_limits``: the SDP plans with the thruster limits (``dv_max`` and ``dv_min`` of
    :func:`solve_global_sdp`: impulses ``<= dv_max``, soft landing, impulses below the bit
    re-planned away or raised to the bit); ``null_d0_in_plan``: the first impulse of every
    plan also nulls d0 (the ``Delta V^0`` of eq. D.2). Both off = the printed Algorithm 7; see
    :class:`GlobalStableController` for why an approach on the J2 + drag truth needs them.
    """

    n_impulses: int = 3
    tau_i: float = np.radians(30.0)
    tau_p: float = np.radians(5.0)
    d0_tol: float = 1e-3
    target_margin: float = 0.01
    tol: float = 1e-6
    solver: str = "CLARABEL"
    always_run: bool = False
    plan_limits: bool = False
    null_d0_in_plan: bool = False


@dataclass
class _Pending:
    nus: list = field(default_factory=list)
    impulses: list = field(default_factory=list)


class GlobalStableController:
    """Algorithm 7 as a sampled controller: call :meth:`decide` at every sampling instant.

    ``decide(nu, state)`` returns the impulse to apply now (zero when waiting) and an info dict.
    ``nu`` is the leader's true anomaly (unwrapped internally); ``state`` the follower's
    thesis-LVLH relative state. Impulses scheduled by the SDP are applied at the first call with
    ``nu >= nu_j``. :attr:`busy` is True while a sequence or a ``tau_P`` wait is in progress.

    Why the printed algorithm does not acquire S_D on the J2 + drag truth (measured on the
    approach of thesis Sec. 5.6.1, rho0 = [400, 300, -40] m, dV in [1 mm/s, 10 cm/s], 50 e0 in
    [0, 0.6]: 10 of 50 acquired within 4 orbits), and the remedies (50 of 50 with both):

    1. Clipping breaks the plan. From 400 m the minimum-fuel SDP asks for impulses of 12-75
       cm/s (e0 = 0.0857, first plan: 46 / 75 / 58 cm/s); clipping each one to 10 cm/s (steps
       14-15) leaves impulses that were sized to cancel each other uncancelled, so the
       sequence lands far from its target (there: predicted d3 = 287 m instead of 109 m,
       same numbers on the linear model). Whether the next plans recover is then a matter of
       luck: on the linear model they do, on the truth metre-level model errors send the same
       sequence elsewhere and at e0 = 0.0857 it diverges (1.1 km along-track after 4 orbits).
       Remedy (``plan_limits``): ``||dV_j||_2 <= dv_max`` inside the SDP, with the landing
       constraint made soft (exact penalty on face expansions) so that the program stays
       feasible far from the box: every sequence is then executed as planned and gets as
       close to S_D as the thrusters allow (the thesis keeps the limits out of the SDP "for
       feasibility"; the slack gives feasibility back).
    2. The minimum impulse bit leaves a residual d0. The d0 step (steps 2-10) is skipped when
       its impulse is below the bit (guard, notes 7.3), i.e. for ``|d0|`` up to about
       ``dv_min |B_d0|`` ~ 1-2 m, and the truth's errors on the saturated impulses leave
       ``d0 ~ 0.3-0.5 m``. With the impulses of (D.5) keeping d0, that residual is a secular
       along-track drift (``d3' = 3 d0 / rho^2``: ~1 m per 30 deg at e0 = 0.2), so a plan
       landing on the boundary of S_D (minimum fuel) is out again at the membership test
       ``tau_I`` later. For comparison, the truth's own drift of a ``d0 = 0`` orbit is
       0.3-2.4 m per orbit in d3 (e0 = 0.004-0.6) plus osculating fluctuations of ~0.2 m in d0,
       so the J2 short-period terms are not what keeps the target orbit from being periodic.
       Remedy (``null_d0_in_plan``): the first impulse carries ``Delta V^0`` (eq. D.2), so
       the residual d0 is nulled inside an impulse that is above the bit.
    3. Corrections below the bit are nullified. Near S_D the plan asks for corrections below
       1 mm/s; nullifying them either leaves the state just outside S_D indefinitely
       (e0 = 0.0245: 0.1-1 m outside for 3 orbits, no impulse executed) or, when only some
       impulses are nullified, lands off by the missing ones (~1 m each). Remedy
       (``plan_limits``): impulses below the bit are forced to zero and the program is solved
       again, and when nothing is left above the bit the largest impulse is kept at least at
       the bit along its direction (see :func:`solve_global_sdp`).

    Measured on the 50 e0 (approach phase only, ``approach_max_orbits = 4``): printed 10/50;
    saturation + soft landing alone 13/50; + d0 in the plan 32/50; saturation + bit (no d0)
    44/50; all three 50/50, in 0.85-2.56 orbits, 8-23 impulses, 0.91-1.44 m/s (L1).
    Near the box the plans are unsaturated and the landing set is the thesis's S_D (shrunk by
    ``target_margin``), so the acquired states are of the same kind as the printed
    algorithm's when it succeeds.

    Why the periodic printed algorithm (hovering ``kind="global"``, ``always_run``, tau_I = 5
    deg) executes tens of impulses where the thesis reports 3-21 (measured, 10 orbits after the
    approach, e0 = 0 / 0.0857 / 0.478: 121 / 110 / 70 executed, 55 / 25 / 41 cm/s in the
    eccentricity sweep). This comes from the printed algorithm itself, not from a bug. The
    residual ``|d0|`` left by the approach (median 0.40 / 0.17 / 0.16 m) needs ``dV0`` = 0.4 /
    0.16 / 0.08 mm/s, below the 1 mm/s bit. So the d0 step never fires (0 executed) and the SDP
    impulses keep d0 by construction: d3 drifts by ~5 m per orbit (e0 = 0). Every cycle then
    re-lands on the boundary of S_D (minimum fuel). The in-plane ellipse grows to the largest
    one in the box (sqrt(d1^2 + d2^2) 21.4 -> 25 m, all four in-plane faces within 0.5 m).
    There, fixing a 0.1 m violation inside a 2 tau_I = 10 deg window, with nearly parallel
    b_perp impulses, costs 50-58 mm/s (1.4 mm/s from the same state with tau_I = 30 deg). The 10
    plans above 1 cm/s make 35 of the 55 cm/s at e0 = 0. Ruled out: partial nullification (14
    sequences, 5.7 cm/s), clipping (no impulse above 10 cm/s), ``always_run`` (plans started
    inside S_D: 2 with any impulse, 3.4 mm/s; printed stop-in-S_D variant: 96 / 93 / 34
    executed), ``target_margin = 0`` (123 executed), and J2 / drag (Keplerian truth from the
    same state: 95 / 64 / 76 executed). Counter-checks: ``null_d0_in_plan`` gives 16 / 7 / 18
    executed and 2.5 / 1.3 / 3.8 cm/s; no minimum bit gives 639 / 659 / 655 executed and 2.3 /
    1.3 / 0.7 cm/s. The linear model shows the same; see the test
    ``test_residual_d0_below_the_bit_drives_the_periodic_global_controller``.
    """

    def __init__(self, orbit: LeaderOrbit, box: HoverBox, limits: ImpulseLimits,
                 config: GlobalStableConfig | None = None) -> None:
        self.orbit = orbit
        self.box = box
        self.limits = limits
        self.config = config if config is not None else GlobalStableConfig()
        self.box_target = box.shrunk(self.config.target_margin)
        self._pending = _Pending()
        self._wait_until: float | None = None
        self._nu_prev: float | None = None
        self._nu_unwrapped = 0.0
        self.sequences_completed = 0
        self.n_sdp = 0
        self.n_computed = 0
        self.n_applied = 0
        self.fuel_computed_l1 = 0.0  # [m/s] L1 norms of computed impulses before nullification
        self.timings: dict[str, list[float]] = {"decide": [], "sdp": []}
        self.last_solution: SdpSolution | None = None

    @property
    def busy(self) -> bool:
        """A sequence or a wait (``tau_P`` after a d0 impulse, ``tau_I`` after a sequence) is
        in progress."""
        return bool(self._pending.nus) or self._wait_until is not None

    @property
    def in_sequence(self) -> bool:
        """Impulses of an SDP sequence are still to be applied."""
        return bool(self._pending.nus)

    def reset(self) -> None:
        """Drop any pending sequence or wait."""
        self._pending = _Pending()
        self._wait_until = None

    def _unwrap(self, nu: float) -> float:
        if self._nu_prev is None:
            self._nu_unwrapped = nu
        else:
            dnu = (nu - self._nu_prev + np.pi) % (2 * np.pi) - np.pi
            self._nu_unwrapped += dnu
        self._nu_prev = nu
        return self._nu_unwrapped

    def decide(self, nu: float, state_thesis_lvlh: ArrayLike, orbit: LeaderOrbit | None = None
               ) -> tuple[np.ndarray, dict[str, Any]]:
        """Impulse [m/s] (3,) in thesis LVLH to apply now (zero if none) and an info dict."""
        t0 = time.perf_counter()
        x = require_shape("state_thesis_lvlh", state_thesis_lvlh, (6,))
        nu = float(require_finite("nu", nu))
        orb = self.orbit if orbit is None else orbit
        nu_u = self._unwrap(nu)
        cfg = self.config
        lim = self.limits
        eps = 1e-9
        info: dict[str, Any] = {"controller": "global"}
        dv = np.zeros(3)
        if self._pending.nus:
            if nu_u >= self._pending.nus[0] - eps:
                self._pending.nus.pop(0)
                dv = self._pending.impulses.pop(0)
                info["mode"] = "sdp_impulse"
                if not self._pending.nus:  # Algorithm 7 step 19 after the last impulse
                    self.sequences_completed += 1
                    self._wait_until = nu_u + cfg.tau_i
                    info["sequence_done"] = True
            else:
                info["mode"] = "wait_sequence"
        elif self._wait_until is not None and nu_u < self._wait_until - eps:
            info["mode"] = "wait_tau_p"
        else:
            self._wait_until = None
            d = state_to_d(x, nu, orb)
            info["d"] = d
            dv0 = self._d0_impulse(d, nu, orb)
            if abs(d[0]) > cfg.d0_tol and np.linalg.norm(dv0) >= lim.dv_min:
                dv = limit_impulse(dv0, lim)
                self.fuel_computed_l1 += float(np.abs(dv).sum())
                self._wait_until = nu_u + cfg.tau_p
                self.n_computed += 1
                info["mode"] = "periodicity"
            elif not cfg.always_run and in_admissible_set(d, self.box, orb.e, tol=cfg.tol):
                info["mode"] = "in_set"
            else:
                sol = solve_global_sdp(d, nu, orb, self.box_target, cfg.n_impulses, cfg.tau_i,
                                       cfg.solver,
                                       dv_max=lim.dv_max if cfg.plan_limits else None,
                                       dv_min=lim.dv_min if cfg.plan_limits else None,
                                       null_d0=cfg.null_d0_in_plan)
                self.last_solution = sol
                self.n_sdp += 1
                self.n_computed += cfg.n_impulses
                self.timings["sdp"].append(sol.solve_time)
                info.update(mode="sdp_impulse", sdp_status=sol.status, sdp_time=sol.solve_time,
                            d_final=sol.d_final)
                limited = [limit_impulse(v, lim) for v in sol.impulses]
                self.fuel_computed_l1 += float(sum(
                    np.abs(limit_impulse(v, ImpulseLimits(0.0, lim.dv_max))).sum()
                    for v in sol.impulses))
                dv = limited[0]
                self._pending.nus = list(nu_u + cfg.tau_i * np.arange(1, cfg.n_impulses))
                self._pending.impulses = limited[1:]
        if np.any(dv != 0.0):
            self.n_applied += 1
        dt = time.perf_counter() - t0
        self.timings["decide"].append(dt)
        info["cpu_time"] = dt
        return dv, info

    def cpu_summary(self) -> dict[str, dict[str, float]]:
        """Mean, standard deviation, max and total [s] of the ``decide`` and ``sdp`` times."""
        return timing_summary(self.timings)

    @staticmethod
    def _d0_impulse(d: np.ndarray, nu: float, orbit: LeaderOrbit) -> np.ndarray:
        """``dV0 = -d0 B_d0^T / (B_d0 B_d0^T)`` with B_d0 the first row of B_D (eq. D.4)."""
        bd0 = b_d_matrix(nu, orbit)[0]
        return -d[0] * bd0 / float(bd0 @ bd0)
