"""The flatness-based rendezvous NLP (thesis (3.27), corrected as notes ch. 3 Sec. 6.4).

Variables: the thruster impulses ``dV_p,j`` (n_T x (N+1)) and the interior MRP control points
(the first and last three are pinned to ``sigma0`` / ``sigma_f``, which imposes
``sigma = sigma0, sigma_dot = sigma_ddot = 0`` at t0 and the same at tf on the clamped spline).
Objective ``sum dV``. Constraints: the LOS cone on the LOS samples, the terminal state after
the last impulse, and the wheel momentum and torque at the ``N n_rw + 1`` wheel instants,
each scaled by its bound (notes pitfall 14.10). CasADi + IPOPT with the exact Hessian
(tol 1e-8, notes 14.12), from the converted LP warm start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from proxops.control.flatness.model import impulse_expression, wheel_expressions
from proxops.control.flatness.problem import RendezvousProblem
from proxops.control.flatness.warm_start import Plan

__all__ = ["NlpError", "NlpResult", "los_backoff_rows", "solve_nlp"]


class NlpError(RuntimeError):
    """IPOPT failed (stage ``NLP``)."""


@dataclass(frozen=True)
class NlpResult:
    """The NLP's plan, IPOPT's status, iterations and wall time [s]."""

    plan: Plan
    status: str
    iterations: int
    solve_s: float
    max_violation: float
    """Largest constraint violation at the solution (LOS [m], terminal, wheels [fraction of
    the bound])."""


_ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def los_backoff_rows(problem: RendezvousProblem, level: float, misalignment_deg: float
                     ) -> np.ndarray:
    """Attitude-independent execution-error back-off ``kappa |g_r|`` of every cone row r of
    the planning window, per m/s of impulse at the row's interval start (the row at a sample
    of interval j backs off by ``kappa |g_r| sum_p dV_p,j``).

    ``g_r = Phi_rv(t_s, t_j)' a`` (the YA block of ``Gamma``); a fired impulse ``(1 + eps) dR u
    dV`` misses ``u dV`` by at most ``(eps + (1 + eps) 2 sin(theta / 2)) dV`` whatever ``u`` is
    (``|dR u - u| = 2 sin(theta/2)`` at most for a rotation of angle ``theta``), hence
    ``kappa = eps_max + (1 + eps_max) 2 sin(theta_max / 2)``: smooth in the NLP's variables
    and at least the QP's attitude-dependent bound
    (:meth:`proxops.control.flatness.mpc.FlatnessMpc._execution_backoff`)."""
    win = problem.window(0)
    S, N = win.los_times.size, problem.N
    n1 = problem.n_los
    A = problem.los.A[:, :3]
    node = np.repeat(np.arange(N), n1)  # interval of each sample
    G = win.Gamma.reshape(S, 6, N + 1, 3)[np.arange(S), :3, node]  # (S, 3, 3) Phi_rv(t_s, t_j)
    g = np.einsum("ka,sab->skb", A, G).reshape(5 * S, 3)
    kappa = level + (1.0 + level) * 2.0 * np.sin(0.5 * np.radians(misalignment_deg))
    return kappa * np.linalg.norm(g, axis=1)


def solve_nlp(problem: RendezvousProblem, guess: Plan, *, tol: float = 1e-8,
              max_iter: int = 3000, acceptable_tol: float = 1e-6,
              print_level: int = 0, callback=None,
              ipopt_options: dict | None = None,
              los_backoff: tuple[float, float] | None = None,
              los_intersample: bool = False) -> NlpResult:
    """Solve the NLP from ``guess`` (module docstring).

    ``callback(iteration, objective)`` is called at every IPOPT iteration (progress display).
    ``ipopt_options``: extra IPOPT options (``{"mu_strategy": "adaptive"}``), on top of the
    defaults. ``los_backoff = (eps_max, theta_max_deg)``: the cone rows backed off by the
    execution error of each interval's own impulse (:func:`los_backoff_rows`; not in the
    thesis; ``None``: the thesis's rows). ``los_intersample``: every cone row also holds with
    ``-(h^2/8) a' rho''`` added at each of the four ends of the two arcs beside its sample
    (the inter-sample curvature margin,
    :meth:`~proxops.control.flatness.problem.RendezvousProblem.intersample_maps`; not in the
    thesis). Raises :class:`NlpError` if IPOPT stops without an
    optimal or acceptable point.
    """
    p = problem
    nT, N, nc = p.vehicle.thrusters.n, p.N, p.n_coeffs
    win = p.window(0)
    dv = ca.SX.sym("dv", nT, N + 1)
    cf = ca.SX.sym("c", nc - 6, 3)
    s0 = ca.DM(np.tile(p.sigma0, (3, 1)))
    sf = ca.DM(np.tile(p.sigmaf, (3, 1)))
    c = ca.vertcat(s0, cf, sf)
    d = impulse_expression(p, dv, c)
    x = ca.DM(win.F @ p.x0) + ca.mtimes(ca.DM(win.Gamma), d)
    S = win.los_times.size
    A_s = np.kron(np.eye(S), p.los.A)
    g_los = ca.mtimes(ca.DM(A_s), x)
    if los_backoff is not None and max(los_backoff) > 0.0:
        # rows of interval j + kappa |g_r| sum_p dV_p,j (los_backoff_rows)
        kg = los_backoff_rows(p, *los_backoff)
        node = np.repeat(np.arange(N), 5 * p.n_los)
        E = np.zeros((5 * S, N + 1))
        E[np.arange(5 * S), node] = kg
        g_los = g_los + ca.mtimes(ca.DM(E), ca.sum1(dv).T)
    b_los = np.tile(p.los.b, S)
    if los_intersample:
        # the rows again with -(h^2/8) a' rho''(tau) at each arc end tau (bound (*) of
        # intersample_maps; the sample's own row keeps the max(0, .))
        Fq, Gq = p.intersample_maps(0)
        A = p.los.A[:, :3]
        QF = np.einsum("ka,seab->eskb", A, Fq).reshape(4, 5 * S, 6) @ p.x0  # (4, 5S)
        QG = np.einsum("ka,seab->eskb", A, Gq).reshape(4 * 5 * S, -1)
        q = ca.DM(QF.ravel()) + ca.mtimes(ca.DM(QG), d)
        g_los = ca.vertcat(g_los, ca.repmat(g_los, 4, 1) + q)
        b_los = np.tile(b_los, 5)
    H, Hd = wheel_expressions(p, c, ca.DM(-win.omega_li[:, 1]), ca.DM(-win.omega_li_dot[:, 1]))
    n_inst = win.rw_times.size
    h_scale = np.tile(p.vehicle.wheels.h_max, n_inst)
    hd_scale = np.tile(p.vehicle.wheels.hdot_max, n_inst)
    g = ca.vertcat(g_los, x[-6:], H / ca.DM(h_scale), Hd / ca.DM(hd_scale))
    lbg = np.concatenate([np.full(b_los.size, -np.inf), p.xf, -np.ones(2 * 3 * n_inst)])
    ubg = np.concatenate([b_los, p.xf, np.ones(2 * 3 * n_inst)])
    z = ca.vertcat(ca.vec(dv), ca.vec(cf))
    nz_dv = nT * (N + 1)
    lbz = np.concatenate([np.zeros(nz_dv), np.full(3 * (nc - 6), -np.inf)])
    ubz = np.concatenate([np.repeat(p.vehicle.thrusters.dv_max[:, None], N + 1, 1).ravel("F"),
                          np.full(3 * (nc - 6), np.inf)])
    z0 = np.concatenate([guess.dv.ravel("F"), guess.c[3:nc - 3].ravel("F")])
    opts = {"ipopt.tol": tol, "ipopt.max_iter": int(max_iter),
            "ipopt.acceptable_tol": acceptable_tol, "ipopt.print_level": int(print_level),
            "ipopt.sb": "yes", "print_time": False, "ipopt.hessian_approximation": "exact"}
    opts.update({f"ipopt.{k}": v for k, v in (ipopt_options or {}).items()})
    if callback is not None:
        opts["iteration_callback"] = _IterationCallback(z.numel(), g.numel(), callback)
    solver = ca.nlpsol("rendezvous_nlp", "ipopt", {"x": z, "f": ca.sum1(ca.vec(dv)), "g": g},
                       opts)
    t = time.perf_counter()
    sol = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg)
    solve_s = time.perf_counter() - t
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    zs = np.asarray(sol["x"]).ravel()
    dv_s = np.clip(zs[:nz_dv].reshape(N + 1, nT).T, 0.0, None)
    c_s = np.vstack([np.tile(p.sigma0, (3, 1)), zs[nz_dv:].reshape(3, nc - 6).T,
                     np.tile(p.sigmaf, (3, 1))])
    gv = np.asarray(sol["g"]).ravel()
    viol = float(max(0.0, np.max(gv - ubg), np.max(lbg - gv)))
    if status not in _ACCEPTED:
        raise NlpError(f"NLP: IPOPT stopped with {status} after {stats.get('iter_count')} "
                       f"iterations (largest constraint violation {viol:.3g})")
    return NlpResult(Plan(dv_s, c_s), status, int(stats.get("iter_count", -1)), solve_s, viol)


class _IterationCallback(ca.Callback):
    """IPOPT iteration callback forwarding (iteration, objective) to a Python function."""

    def __init__(self, nx: int, ng: int, fn) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.fn, self.it = nx, ng, fn, 0
        self.construct("rendezvous_nlp_progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n in ("f",):
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        self.it += 1
        self.fn(self.it, float(arg[1]))
        return [0]
