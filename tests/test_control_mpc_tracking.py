"""Tests of the robust MPC for tracking (proxops.control.mpc_tracking; IBS paper Sec. 4.5)."""

from __future__ import annotations

import numpy as np
import pytest

from proxops.control.mpc_tracking import (
    RobustMpcTracking,
    StepInfo,
    condense,
    steady_state_basis,
    synthesize_tracking,
)
from proxops.control.qp_backends import BackendResult
from proxops.control.tracking_example import ibs_like_case
from proxops.sets import Box, EmptySetError, Polytope, is_invariant
from proxops.validation import InputError


@pytest.fixture(scope="module")
def case():
    return ibs_like_case()


@pytest.fixture(scope="module")
def ctl(case):
    return RobustMpcTracking(case.A, case.B, case.X, case.U, case.W, case.N, case.Q, case.R,
                             case.T, lambda_t=case.lambda_t)


@pytest.fixture(scope="module")
def states(case, ctl):
    """Feasible initial states: uniform in the bounding box of X, in X and QP-feasible."""
    rng = np.random.default_rng(7)
    box = case.X.bounding_box()
    out = []
    while len(out) < 60:
        x = rng.uniform(box.lo, box.hi)
        if case.X.contains(x) and ctl.solve(x).ok:
            out.append(x)
    return np.array(out)


def _draw_w(rng, W: Box) -> np.ndarray:
    """Half of the draws are vertices of the box W, half are uniform inside it."""
    if rng.random() < 0.5:
        return np.where(rng.random(W.dim) < 0.5, W.lo, W.hi)
    return rng.uniform(W.lo, W.hi)


# ---------------------------------------------------------------------------- synthesis
def test_design_structure(case, ctl):
    d = ctl.design
    assert d.n_theta == 3  # dim ker[A - I, B] = (n + m) - rank = 9 - 6
    M = steady_state_basis(case.A, case.B)
    assert np.allclose(np.hstack([case.A - np.eye(6), case.B]) @ d.M_theta, 0, atol=1e-12)
    assert np.allclose(d.M_theta.T @ d.M_theta, np.eye(3))
    assert M.shape == (9, 3)
    assert np.allclose(d.L, -d.K_t @ d.M_x + d.M_u)
    # eq. (72): L(N) = A_Kc^(N-1) W, support along random directions
    rng = np.random.default_rng(0)
    D = rng.normal(size=(20, 6))
    AN = np.linalg.matrix_power(d.A_Kc, d.N - 1)
    assert np.allclose(d.L_N.support_many(D), case.W.support_many(D @ AN))
    assert len(d.state_sets) == len(d.input_sets) == d.N + 1
    assert ctl.qp.n_z == 3 * d.N + 3


def test_omega_a_invariant_and_admissible(ctl):
    d = ctl.design
    n = d.n
    # eq. (76): A_a Omega_a ⊕ L_a(N) ⊆ Omega_a, by LP containment
    assert is_invariant(d.omega_a, d.A_lifted, d.L_a)
    # eqs. (73)-(74): Omega_a inside X ⊖ H(N) x {K_t x + L theta in U ⊖ K_c H(N-1)}
    XN, UN1 = d.state_sets[d.N], d.input_sets[d.N - 1]
    c73 = Polytope(np.hstack([XN.A, np.zeros((XN.n_constraints, 3))]), XN.b)
    c74 = Polytope(np.hstack([UN1.A @ d.K_t, UN1.A @ d.L]), UN1.b)
    # eq. (75): M_theta theta in lambda_t (X ⊖ H(N)) x (U ⊖ K_c H(N-1))
    c75x = Polytope(np.hstack([np.zeros((XN.n_constraints, n)), XN.A @ d.M_x]),
                    d.lambda_t * XN.b)
    c75u = Polytope(np.hstack([np.zeros((UN1.n_constraints, n)), UN1.A @ d.M_u]),
                    d.lambda_t * UN1.b)
    for C in (c73, c74, c75x, c75u):
        assert C.contains_set(d.omega_a)
    assert d.omega_a.contains_set(d.terminal)
    assert d.terminal.contains(np.zeros(n + 3))
    assert d.omega_a.n_constraints > 0


# ---------------------------------------------------------------------------- condensed QP
def test_condensed_cost_and_constraints_match_prediction(ctl, states):
    d, q = ctl.design, ctl.qp
    x = states[0]
    r = ctl.solve(x)
    z = r.z
    u, theta = ctl.split(z)
    xs = ctl.predict(z, x)
    x_s, u_s = d.M_x @ theta, d.M_u @ theta
    V = sum((xs[i] - x_s) @ d.Q @ (xs[i] - x_s) + (u[i] - u_s) @ d.R @ (u[i] - u_s)
            for i in range(d.N))
    V += (xs[d.N] - x_s) @ d.P @ (xs[d.N] - x_s) + x_s @ d.T @ x_s  # eq. (63)
    assert ctl.cost(z, x) == pytest.approx(V, rel=1e-10)
    tol = 1e-7
    for i in range(1, d.N):  # (68)
        assert d.state_sets[i].contains(xs[i], tol=tol)
    for i in range(d.N):  # (69)
        assert d.input_sets[i].contains(u[i], tol=tol)
    assert d.terminal.contains(np.concatenate([xs[d.N], theta]), tol=tol)  # (70)
    assert np.all(q.G @ z <= q.w + q.E @ x + tol)


def test_daqp_matches_cvxpy_reference(ctl, states):
    for x in states[:8]:
        r = ctl.solve(x)
        assert r.ok and r.status == "optimal"
        z_ref, v_ref, status = ctl.cvxpy_reference(x)
        assert status == "optimal"
        assert np.max(np.abs(r.z - z_ref)) <= 1e-6
        assert ctl.cost(r.z, x) == pytest.approx(v_ref, rel=1e-7, abs=1e-9)


def test_reference_tracking_matches_cvxpy_and_converges(ctl, states):
    """A non-zero equilibrium target x_r (eq. 63): DAQP = cvxpy, and the loop settles at x_r."""
    d = ctl.design
    x_r = d.M_x @ np.linalg.lstsq(d.M_x, np.array([0.02, 0.1, -0.02, 0, 0, 0]), rcond=None)[0]
    ctl.set_reference(x_r)
    try:
        for x in states[:4]:
            r = ctl.solve(x)
            z_ref, v_ref, status = ctl.cvxpy_reference(x)
            assert r.ok and status == "optimal"
            assert np.max(np.abs(r.z - z_ref)) <= 1e-6
            assert ctl.cost(r.z, x) == pytest.approx(v_ref, rel=1e-7, abs=1e-9)
        x = states[0].copy()
        ctl.reset()
        for _ in range(300):
            u, info = ctl.step(x)
            assert not info.fallback
            x = d.A @ x + d.B @ u
        assert np.allclose(x, x_r, atol=1e-4)
    finally:
        ctl.set_reference(None)
        ctl.reset()


def test_reduction_keeps_the_solution(ctl, states):
    full = RobustMpcTracking.from_design(ctl.design, qp=condense(ctl.design, reduce=False))
    assert full.qp.G.shape[0] == ctl.qp.n_rows_full >= ctl.qp.G.shape[0]
    assert not np.any(np.all(ctl.qp.G == 0, axis=1) & np.all(ctl.qp.E == 0, axis=1))
    for x in states[:10]:
        assert np.max(np.abs(full.solve(x).z - ctl.solve(x).z)) <= 1e-7


@pytest.mark.parametrize("backend", ["osqp", "clarabel"])
def test_other_backends_agree(ctl, states, backend):
    other = RobustMpcTracking.from_design(ctl.design, qp=ctl.qp, backend=backend)
    assert other.backend_name == backend
    for x in states[:5]:
        r = other.solve(x)
        assert r.ok
        assert np.max(np.abs(r.z - ctl.solve(x).z)) <= 1e-4


# ---------------------------------------------------------------------------- closed loop
def test_robust_closed_loop_3000_steps(case, ctl, states):
    """Recursive feasibility and robust constraint satisfaction on the linear model."""
    rng = np.random.default_rng(2024)
    W = case.W
    n_steps = 0
    for x0 in states[:6]:
        ctl.reset()
        x = x0
        for _ in range(500):
            u, info = ctl.step(x)
            assert not info.fallback and info.status == "optimal", info.reason
            assert case.U.contains(u, tol=1e-7)
            w = _draw_w(rng, W)
            assert W.contains(w)
            x = case.A @ x + case.B @ u + w
            assert case.X.contains(x, tol=1e-7)
            n_steps += 1
        assert ctl.fallback_count == 0
    assert n_steps == 3000


def test_convergence_without_disturbance(case, ctl, states):
    for x0 in states[6:9]:
        ctl.reset()
        x, costs = x0, []
        for _ in range(150):
            u, info = ctl.step(x)
            assert not info.fallback
            costs.append(info.cost)
            x = case.A @ x + case.B @ u
        costs = np.array(costs)
        # optimal cost is a Lyapunov function: non-increasing within solver tolerance
        assert np.all(np.diff(costs) <= 1e-7 * (1.0 + costs[:-1]))
        assert np.linalg.norm(x) < 1e-6
        assert np.linalg.norm(info.theta) < 1e-6  # the artificial reference reaches x_r = 0


def test_step_info(ctl, states):
    ctl.reset()
    u, info = ctl.step(states[0])
    assert isinstance(info, StepInfo)
    assert u.shape == (3,) and info.theta.shape == (3,)
    assert info.solve_time > 0 and np.isfinite(info.cost) and not info.fallback
    assert info.plan is not None and np.allclose(info.plan[0], u)
    assert np.allclose(info.x_s, ctl.design.M_x @ info.theta)


# ---------------------------------------------------------------------------- fallback
class _FailingBackend:
    name = "failing"

    def solve(self, f, lower, upper):
        return BackendResult(None, False, "mock_failure", 0, 1e-6)


class _RaisingBackend:
    name = "raising"

    def solve(self, f, lower, upper):
        raise RuntimeError("solver crashed")


def test_fallback_applies_shifted_candidate(case, ctl, states):
    c = RobustMpcTracking.from_design(ctl.design, qp=_qp(ctl.design))
    d = c.design
    x0 = states[3]
    u0, info0 = c.step(x0)
    z0 = np.concatenate([info0.plan.ravel(), info0.theta])
    w = 0.5 * case.W.hi
    x1 = case.A @ x0 + case.B @ u0 + w
    good = c.backend
    c.backend = _FailingBackend()
    u1, info1 = c.step(x1)
    assert info1.fallback and "mock_failure" in info1.reason and "shifted" in info1.reason
    assert c.fallback_count == 1 and c.fallback_events == [(1, info1.reason)]
    # candidate of Sec. 4.5.2: u'(i) = u*(i+1) + K_c A_Kc^i w, same theta
    plan0, _ = c.split(z0)
    assert np.allclose(u1, plan0[1] + d.K_c @ w)
    assert np.allclose(info1.theta, info0.theta)
    xs0 = c.predict(z0, x0)
    x_last = xs0[d.N] + np.linalg.matrix_power(d.A_Kc, d.N - 1) @ w
    assert np.allclose(info1.plan[-1], d.K_t @ x_last + d.L @ info0.theta)
    # the candidate is feasible for P_N(x1) (recursive feasibility) and its cost is finite
    z1 = np.concatenate([info1.plan.ravel(), info1.theta])
    q = c.qp
    assert np.all(q.G @ z1 <= q.w + q.E @ x1 + 1e-7)
    optimal = good.solve(*c.qp_vectors(x1))
    assert optimal.ok and info1.cost >= c.cost(optimal.z, x1) - 1e-9
    # a crashing backend is a fallback too, and consecutive fallbacks keep shifting
    c.backend = _RaisingBackend()
    u2, info2 = c.step(case.A @ x1 + case.B @ u1)
    assert info2.fallback and "solver crashed" in info2.reason
    assert np.allclose(u2, info1.plan[1])
    assert c.fallback_count == 2
    c.backend = good
    _, info3 = c.step(case.A @ (case.A @ x1 + case.B @ u1) + case.B @ u2)
    assert not info3.fallback


def test_fallback_infeasible_state(case, ctl, states):
    c = RobustMpcTracking.from_design(ctl.design, qp=_qp(ctl.design))
    far = np.array([30.0, 30.0, 30.0, 5.0, 5.0, 5.0])
    u, info = c.step(far)  # infeasible and no stored plan: clipped terminal law
    assert info.fallback and "infeasible" in info.reason and "no stored plan" in info.reason
    assert case.U.contains(u, tol=1e-12)
    assert c.fallback_count == 1
    _, info0 = c.step(states[0])
    assert not info0.fallback
    u1, info1 = c.step(far)  # infeasible with a stored plan: shifted candidate
    assert info1.fallback and "shifted" in info1.reason
    assert c.fallback_count == 2 and [k for k, _ in c.fallback_events] == [0, 2]
    assert np.all(np.isfinite(u1))


_CACHE: dict = {}


def _qp(design):
    """The unreduced condensed QP (cheap: no LPs), shared by the fallback tests."""
    if "qp" not in _CACHE:
        _CACHE["qp"] = condense(design, reduce=False)
    return _CACHE["qp"]


# ---------------------------------------------------------------------------- bad inputs
def _args(case, **over):
    a = {"A": case.A, "B": case.B, "X": case.X, "U": case.U, "W": case.W, "N": case.N,
         "Q": case.Q, "R": case.R, "T": case.T}
    a.update(over)
    return a


@pytest.mark.parametrize(
    ("over", "field"),
    [
        ({"A": np.eye(5)[:, :4]}, "A"),
        ({"B": np.ones((5, 3))}, "B"),
        ({"X": Polytope(np.eye(3), np.ones(3))}, "X.dim"),
        ({"U": Box.symmetric(np.ones(3))}, "U"),
        ({"W": Box.symmetric(np.ones(4))}, "W.dim"),
        ({"N": 0}, "N"),
        ({"N": 2.5}, "N"),
        ({"Q": -np.eye(6)}, "Q"),
        ({"R": np.zeros((3, 3))}, "R"),
        ({"T": np.eye(5)}, "T"),
    ],
)
def test_bad_inputs(case, over, field):
    with pytest.raises(InputError) as err:
        synthesize_tracking(**_args(case, **over))
    assert err.value.field == field


@pytest.mark.parametrize("lam", [0.0, 1.0, 1.5, -0.2, float("nan")])
def test_bad_lambda(case, lam):
    with pytest.raises(InputError) as err:
        synthesize_tracking(**_args(case), lambda_t=lam)
    assert err.value.field == "lambda_t"


def test_bad_gains_and_backend(case):
    with pytest.raises(InputError) as err:
        synthesize_tracking(**_args(case), K_c=np.zeros((3, 5)))
    assert err.value.field == "K_c"
    with pytest.raises(InputError) as err:
        synthesize_tracking(**_args(case), K_c=np.zeros((3, 6)))  # A is not Schur stable
    assert err.value.field == "K_c"
    with pytest.raises(InputError) as err:
        RobustMpcTracking(**_args(case), backend="gurobi")
    assert err.value.field == "backend"


def test_bad_state(ctl):
    for x in (np.zeros(5), np.array([np.nan] * 6)):
        with pytest.raises(InputError) as err:
            ctl.step(x)
        assert err.value.field == "x"


# ---------------------------------------------------------------------------- empty sets
def test_empty_set_w_too_large(case, ctl):
    K_c = ctl.design.K_c
    with pytest.raises(EmptySetError) as err:
        synthesize_tracking(**_args(case, W=Box.symmetric(2.5 * case.W.radius)), K_c=K_c)
    assert "tightened" in err.value.set_name and err.value.step is not None
    assert "empty at step" in str(err.value)


def test_empty_set_horizon_too_long(case, ctl):
    K_t = ctl.design.K_t  # with the slow LQR gain as K_c the cone rows run out at i = 4
    with pytest.raises(EmptySetError) as err:
        synthesize_tracking(**_args(case), K_c=K_t)
    assert err.value.set_name == "tightened state set X ⊖ H(i)" and err.value.step == 4


def test_empty_omega_a(case, ctl):
    K_t = ctl.design.K_t
    with pytest.raises(EmptySetError) as err:
        synthesize_tracking(**_args(case, N=3), K_c=K_t)
    assert err.value.set_name.startswith("Omega_a")


# ---------------------------------------------------------------------------- IBS scenario W
def test_closed_loop_with_scenario_disturbance_set():
    """Same guarantees with the scenario's computed W (Sec. 4.4), when that layer is present."""
    pytest.importorskip("proxops.scenarios.ibs_deorbit.disturbances")
    from proxops.bench.qp import ibs_tracking_case

    case = ibs_tracking_case()  # a failure here is a failure (it used to turn into a skip)
    c = RobustMpcTracking(case.A, case.B, case.X, case.U, case.W, case.N, case.Q, case.R,
                          case.T, lambda_t=case.lambda_t)
    assert c.design.n_theta == 3
    assert is_invariant(c.design.omega_a, c.design.A_lifted, c.design.L_a)
    rng = np.random.default_rng(11)
    box = case.X.bounding_box()
    starts = []
    while len(starts) < 2:
        x = rng.uniform(box.lo, box.hi)
        if case.X.contains(x) and c.solve(x).ok:
            starts.append(x)
    for x in starts:
        c.reset()
        for _ in range(500):
            u, info = c.step(x)
            assert not info.fallback, info.reason
            assert case.U.contains(u, tol=1e-7)
            x = case.A @ x + case.B @ u + _draw_w(rng, case.W)
            assert case.X.contains(x, tol=1e-7)


def test_compiled_cost_is_the_numpy_expression_bit_for_bit(ctl, states):
    """V_N of the compiled kernel (issue 10 session 12) equals the numpy expression it
    replaced, to the last bit, with and without a reference (the c and x_r' T x_r terms)."""
    q = ctl.qp
    assert ctl._cost_compiled
    rng = np.random.default_rng(5)
    try:
        for k, x in enumerate(states):
            ctl.set_reference(None if k % 2 else 0.1 * rng.normal(size=x.size))
            for scale in (1e-3, 1.0, 30.0):
                z = scale * rng.normal(size=q.n_z)
                nz = q.n_z
                ref = float(0.5 * z @ q.H @ z + (q.F @ x + ctl._c[:nz]) @ z + x @ q.Y @ x
                            + ctl._ref_const)
                assert ctl.cost(z, x) == ref
    finally:
        ctl.set_reference(None)


def test_compiled_reference_terms_are_the_numpy_ones_bit_for_bit(ctl, states):
    """set_reference's compiled terms (issue 10 session 12) equal the numpy products it
    replaced: the linear term -2 M_x' T x_r on theta and the constant x_r' T x_r."""
    assert ctl._ref_compiled
    d, nz, nt = ctl.design, ctl.qp.n_z, ctl.design.n_theta
    gain = -2.0 * d.M_x.T @ d.T
    rng = np.random.default_rng(9)
    try:
        for scale in (1e-3, 0.1, 1.0, 40.0):
            for _ in range(50):
                xr = scale * rng.normal(size=d.n)
                ctl.set_reference(xr)
                c_ref = np.zeros(nz)
                c_ref[nz - nt:] = gain @ xr
                assert np.array_equal(ctl._c[:nz], c_ref)
                assert ctl._ref_const == float(xr @ d.T @ xr)
        ctl.set_reference(np.asfortranarray(np.ones((d.n, 2)))[:, 0])  # a strided vector
        assert ctl._ref_const == float(np.ones(d.n) @ d.T @ np.ones(d.n))
    finally:
        ctl.set_reference(None)
