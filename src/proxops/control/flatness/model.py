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


class _Buffered:
    """A CasADi function evaluated through its buffer API (``Function.buffer``): the inputs
    are copied into, and the outputs read from, preallocated NumPy arrays, without the DM
    conversions of a plain call (measured: 4.4 ms -> 2.6 ms for the 241 wheel instants of the
    cargo window). Arguments are given transposed, as the C-ordered ``(columns, rows)``
    arrays whose memory is CasADi's column-major layout; outputs are returned the same way
    (transpose them for CasADi's shapes). All outputs must be dense."""

    def __init__(self, f: ca.Function) -> None:
        self._buf, self._trigger = f.buffer()
        self._ins = [np.zeros(f.size_in(i)[::-1]) for i in range(f.n_in())]
        self._outs = [np.zeros(f.size_out(i)[::-1]) for i in range(f.n_out())]
        for i, a in enumerate(self._ins):
            self._buf.set_arg(i, memoryview(a))
        for i, o in enumerate(self._outs):
            if f.nnz_out(i) != o.size:
                raise ValueError(f"output {i} of {f.name()} is not dense")
            self._buf.set_res(i, memoryview(o))

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for dst, a in zip(self._ins, args):
            dst[...] = np.reshape(a, dst.shape)
        self._trigger()
        return [o.T.copy() for o in self._outs]


@dataclass
class PlanModel:
    """Compiled CasADi functions of one problem (see the module docstring).

    ``impulses(dv, c) -> (d, dd/dvec(dv), dd/dvec(c))`` and
    ``wheels(c, omega_li, omega_li_dot) -> (H, Hdot, dH/dvec(c), dHdot/dvec(c))``; Jacobians
    are with respect to the column-major ``vec`` of ``dv`` (n_T, N+1) and ``c`` (n_c, 3)
    (CasADi's order). The Jacobians are evaluated per node / per wheel instant by small
    mapped functions (3x3 blocks in sigma and its derivatives) and chained with the sparse
    basis matrices here, which is much faster than one Jacobian of the whole window.
    """

    problem: RendezvousProblem
    jit: bool = False
    """Compile the per-instant wheel function to C (CasADi's JIT through the system C
    compiler, once per model, ~1.3 s): the same expressions, evaluated ~8x faster (measured
    2.3 -> 0.3 ms for the cargo's 241 instants, docs/BENCHMARKS.md). Without a working
    compiler it raises :class:`RuntimeError` naming the cause."""

    def __post_init__(self) -> None:
        p = self.problem
        nT, N = p.vehicle.thrusters.n, p.N
        n_inst = N * p.n_rw + 1
        W = p.vehicle.thrusters.directions
        # one node: d = sum_p R(sigma)^T w_p dv_p, with its Jacobians in sigma and dv
        s = ca.SX.sym("s", 3)
        u = ca.SX.sym("u", nT)
        sm = (-s[0], -s[1], -s[2])
        acc = [0, 0, 0]
        for q in range(nT):
            r = rotate_by_mrp(sm, tuple(float(x) for x in W[q]))
            for a in range(3):
                acc[a] = acc[a] + r[a] * u[q]
        d = ca.vertcat(*acc)
        node = ca.Function("node", [s, u], [d, ca.densify(ca.jacobian(d, s)),
                                            ca.densify(ca.jacobian(d, u))])
        self._node = node.map(N + 1)
        self._node_eval = _Buffered(self._node)
        # one wheel instant: H(s, sd), Hdot(s, sd, sdd) and the Jacobians in (s, sd, sdd)
        sd, sdd = ca.SX.sym("sd", 3), ca.SX.sym("sdd", 3)
        nd, ndd = ca.SX.sym("nd"), ca.SX.sym("ndd")
        w, wd = (0, -nd, 0), (0, -ndd, 0)
        J = p.vehicle.inertia
        h = tuple(float(x) for x in p.h_tot)
        trip = lambda v: (v[0], v[1], v[2])  # noqa: E731
        H = ca.vertcat(*wheel_momentum(trip(s), trip(sd), w, J, h))
        Hd = ca.vertcat(*wheel_torque(trip(s), trip(sd), trip(sdd), w, wd, J, h))
        z = ca.vertcat(s, sd, sdd)
        outs = [H, Hd, ca.densify(ca.jacobian(H, z)), ca.densify(ca.jacobian(Hd, z))]
        opts = ({"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"]}}
                if self.jit else {})
        try:
            inst = ca.Function("instant", [s, sd, sdd, nd, ndd], outs, opts)
        except RuntimeError as exc:  # no C compiler (or it failed): say so, do not fall back
            raise RuntimeError(f"PlanModel(jit=True): CasADi could not compile the wheel "
                               f"function ({str(exc).splitlines()[-1]})") from None
        self._inst = inst.map(n_inst)
        self._inst_eval = _Buffered(self._inst)
        B = p.basis
        self._K = np.stack([B["node"]])  # (1, N+1, n_c)
        self._Krw = np.stack([B["rw0"], B["rw1"], B["rw2"]])  # (3, n, n_c)
        self._Krw_t = np.ascontiguousarray(self._Krw.transpose(1, 0, 2))  # (n, 3, n_c)

    def impulse_blocks(self, dv: np.ndarray, c: np.ndarray):
        """``(d (3(N+1),), Ju (N+1, 3, n_T), Js (N+1, 3, 3))``: the impulses and their per-node
        Jacobian blocks ``dd_i/ddv_i`` and ``dd_i/dsigma_i`` (thesis (3.41)); the full
        Jacobians of :meth:`impulses` are ``Ju`` block-diagonal and ``Js`` chained with the
        node basis, ``dd_i/dc[r, a] = Js[i, :, a] K[i, r]``."""
        N1 = dv.shape[1]
        sig = self._K[0] @ c  # (N+1, 3)
        d, Js, Ju = self._node_eval(sig, dv.T)
        d = np.asarray(d).T.ravel()  # node-major
        Js = np.asarray(Js).reshape(3, N1, 3).transpose(1, 0, 2)  # (node, out, sigma_a)
        Ju = np.asarray(Ju).reshape(3, N1, dv.shape[0]).transpose(1, 0, 2)  # (node, out, p)
        return d, Ju, Js

    def impulses(self, dv: np.ndarray, c: np.ndarray):
        """``(d (3(N+1),), dd/dvec(dv), dd/dvec(c))`` as NumPy arrays."""
        nT, N1, nc = dv.shape[0], dv.shape[1], c.shape[0]
        K = self._K[0]
        d, Ju, Js = self.impulse_blocks(dv, c)
        Jdv = np.zeros((3 * N1, nT * N1))
        for i in range(N1):
            Jdv[3 * i:3 * i + 3, nT * i:nT * (i + 1)] = Ju[i]
        # dd_i/dc[r, a] = Js[i, :, a] K[i, r]; columns ordered (a, r) (vec of (n_c, 3))
        Jc = np.einsum("ioa,ir->ioar", Js, K).reshape(3 * N1, 3 * nc)
        return d, Jdv, Jc

    def wheels(self, c: np.ndarray, omega_li: np.ndarray, omega_li_dot: np.ndarray):
        """``(H, Hdot, dH/dvec(c), dHdot/dvec(c))``; ``omega_li``: (n, 3) L components.
        Values are ordered instant by instant (3 per instant)."""
        Kr = self._Krw
        s, sd, sdd = (Kr[o] @ c for o in range(3))
        H, Hd, JH, JHd = self._inst_eval(s, sd, sdd, -omega_li[:, 1], -omega_li_dot[:, 1])
        n = s.shape[0]
        nc = c.shape[0]
        JH = np.asarray(JH).reshape(3, n, 3, 3)  # (out, inst, order, comp)
        JHd = np.asarray(JHd).reshape(3, n, 3, 3)
        # L[n, x, a, r] = sum_o J[x, n, o, a] K_o[n, r]: one (9 x o) (o x n_c) product per
        # instant (batched; measured faster than einsum)
        Kn = self._Krw_t  # (n, 3 orders, n_c)
        LH = np.matmul(JH[:, :, :2].transpose(1, 0, 3, 2).reshape(n, 9, 2), Kn[:, :2]
                       ).reshape(n, 3, 3, nc).reshape(3 * n, 3 * nc)
        LHd = np.matmul(JHd.transpose(1, 0, 3, 2).reshape(n, 9, 3), Kn
                        ).reshape(n, 3, 3, nc).reshape(3 * n, 3 * nc)
        return (np.asarray(H).T.ravel(), np.asarray(Hd).T.ravel(), LH, LHd)
