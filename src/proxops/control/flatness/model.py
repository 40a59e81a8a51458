"""Symbolic plan model (CasADi): impulses and wheel profiles of a plan, with exact Jacobians.

One plan is the thruster impulses ``dv`` (n_T, N+1) [m/s] and the MRP control points ``c``
(n_c, 3). The nonlinear maps the NLP (thesis (3.27)) constrains and the QP (thesis (3.43)-
(3.44)) linearizes are

* the stacked LVLH impulses ``d_i = sum_p R(sigma(t_i))^T w_p dV_p,i`` (thesis (3.1), bilinear
  in ``dv`` and rational in ``c``); the states follow linearly, ``x_S = F x_k + Gamma d``
  (:class:`~proxops.control.flatness.problem.Window`), so only ``d`` is symbolic;
* the wheel momentum and torque at the wheel instants from the flatness maps of
  :mod:`proxops.astro.reaction_wheels` (thesis (3.13)-(3.14), corrected), with the target's
  ``nu_dot`` and ``nu_ddot`` at those instants as parameters (they change with the window).

Both are CasADi SX functions built once per problem, with their Jacobians (the thesis's
``R_{wp,cr}``, ``L_H`` and ``L_Hdot``, thesis (3.41), (3.44), "use AD" in the notes).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from proxops.astro.reaction_wheels import rotate_by_mrp, wheel_momentum, wheel_torque
from proxops.control.flatness.problem import RendezvousProblem

__all__ = ["PlanModel", "impulse_expression", "wheel_expressions"]


def impulse_expression(problem: RendezvousProblem, dv, c):
    """CasADi column (3 (N+1),) of the LVLH impulses of the plan ``(dv, c)``."""
    K = ca.DM(problem.basis["node"])
    sig = ca.mtimes(K, c)  # (N+1, 3) node attitudes
    W = problem.vehicle.thrusters.directions
    rows = []
    for i in range(problem.N + 1):
        s = (-sig[i, 0], -sig[i, 1], -sig[i, 2])  # R(sigma)^T = R(-sigma)
        acc = [0, 0, 0]
        for p in range(W.shape[0]):
            u = rotate_by_mrp(s, tuple(float(x) for x in W[p]))
            for a in range(3):
                acc[a] = acc[a] + u[a] * dv[p, i]
        rows.extend(acc)
    return ca.vertcat(*rows)


def wheel_expressions(problem: RendezvousProblem, c, nu_dot, nu_ddot):
    """CasADi columns ``(H, Hdot)``, each (3 n_instants,) ordered instant by instant, of the
    wheel momentum and torque of the control points ``c`` (``nu_dot``, ``nu_ddot``: columns of
    the target's anomaly rate and acceleration at the wheel instants)."""
    B = problem.basis
    s = ca.mtimes(ca.DM(B["rw0"]), c)
    sd = ca.mtimes(ca.DM(B["rw1"]), c)
    sdd = ca.mtimes(ca.DM(B["rw2"]), c)
    zero = ca.DM.zeros(nu_dot.shape[0], 1)
    trip = lambda m: (m[:, 0], m[:, 1], m[:, 2])  # noqa: E731
    w = (zero, -nu_dot, zero)
    wd = (zero, -nu_ddot, zero)
    J = problem.vehicle.inertia
    h = tuple(float(x) for x in problem.h_tot)
    H = wheel_momentum(trip(s), trip(sd), w, J, h)
    Hd = wheel_torque(trip(s), trip(sd), trip(sdd), w, wd, J, h)
    return ca.vec(ca.horzcat(*H).T), ca.vec(ca.horzcat(*Hd).T)


@dataclass
class PlanModel:
    """Compiled CasADi functions of one problem (see the module docstring).

    ``impulses(dv, c) -> (d, dd/ddv, dd/dc)`` and
    ``wheels(c, nu_dot, nu_ddot) -> (H, Hdot, dH/dc, dHdot/dc)``; Jacobians are with respect to
    the column-major ``vec`` of ``dv`` and ``c`` (CasADi's order).
    """

    problem: RendezvousProblem

    def __post_init__(self) -> None:
        p = self.problem
        nT, N, nc = p.vehicle.thrusters.n, p.N, p.n_coeffs
        n_inst = N * p.n_rw + 1
        dv = ca.SX.sym("dv", nT, N + 1)
        c = ca.SX.sym("c", nc, 3)
        nd = ca.SX.sym("nu_dot", n_inst)
        ndd = ca.SX.sym("nu_ddot", n_inst)
        d = impulse_expression(p, dv, c)
        self._imp = ca.Function("impulses", [dv, c],
                                [d, ca.jacobian(d, ca.vec(dv)), ca.jacobian(d, ca.vec(c))])
        H, Hd = wheel_expressions(p, c, nd, ndd)
        self._rw = ca.Function("wheels", [c, nd, ndd],
                               [H, Hd, ca.jacobian(H, ca.vec(c)), ca.jacobian(Hd, ca.vec(c))])

    def impulses(self, dv: np.ndarray, c: np.ndarray):
        """``(d (3(N+1),), dd/dvec(dv), dd/dvec(c))`` as NumPy arrays."""
        out = self._imp(dv, c)
        return (np.asarray(out[0]).ravel(), np.asarray(out[1]), np.asarray(out[2]))

    def wheels(self, c: np.ndarray, omega_li: np.ndarray, omega_li_dot: np.ndarray):
        """``(H, Hdot, dH/dvec(c), dHdot/dvec(c))``; ``omega_li``: (n, 3) L components."""
        out = self._rw(c, -omega_li[:, 1], -omega_li_dot[:, 1])
        return tuple(np.asarray(o) if k >= 2 else np.asarray(o).ravel()
                     for k, o in enumerate(out))
