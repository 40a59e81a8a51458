"""Constraint tightening and (robust) positive invariant sets of proxops.sets.

Checked against brute force: tightening margins against maxima over disturbance corners, the
2-D maximal robust positive invariant set against a dense grid test of its definition, and
invariance against simulated closed-loop steps x+ = A x + w.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.linalg import expm, solve_discrete_are

from proxops.sets import (
    Box,
    EmptySetError,
    LinearMap,
    MinkowskiSum,
    NotFinitelyDeterminedError,
    Polytope,
    Zonotope,
    disturbance_reach_set,
    is_invariant,
    max_positive_invariant,
    tightened_sets,
    tightening_margins,
)
from proxops.validation import InputError

A2 = np.array([[0.9, 0.4], [-0.3, 0.8]])  # Schur stable, |lambda| ~ 0.92
X2 = Polytope.from_box([-1.0, -1.0], [1.0, 1.0])
W2 = Box.symmetric([0.05, 0.05])


def corners(B: Box) -> np.ndarray:
    return np.array([np.where(s, B.hi, B.lo) for s in itertools.product([0, 1], repeat=B.dim)])


def brute_margins(F: np.ndarray, A: np.ndarray, W: Box, N: int) -> np.ndarray:
    """sum_{j<i} max over the corners v of W of F A^j v, for i = 0..N."""
    V = corners(W)
    out = np.zeros((N + 1, F.shape[0]))
    Aj = np.eye(A.shape[0])
    for i in range(1, N + 1):
        out[i] = out[i - 1] + (F @ Aj @ V.T).max(axis=1)
        Aj = A @ Aj
    return out


def lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    P = solve_discrete_are(A, B, Q, R)
    return -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


def points_inside(P: Polytope, k: int, rng: np.random.Generator) -> np.ndarray:
    """Boundary points (LP maximizers along random directions) and convex combinations."""
    V = np.array([P.support(d)[1] for d in rng.normal(size=(k, P.dim))])
    w = rng.dirichlet(np.ones(k), size=4 * k)
    return np.vstack([V, w @ V])


# ----------------------------------------------------------------------------- tightening
def test_tightening_matches_brute_force():
    K = np.array([[-0.2, -0.5]])
    B = np.array([[0.0], [1.0]])
    A_K = A2 + B @ K
    U = Polytope.from_box([-0.5], [0.5])
    N = 8
    ts = tightened_sets(X2, A_K, W2, N, K=K, U=U)
    assert len(ts.states) == N + 1 and len(ts.inputs) == N + 1
    mx = brute_margins(X2.A, A_K, W2, N)
    mu = brute_margins(U.A @ K, A_K, W2, N)
    for i in range(N + 1):
        np.testing.assert_allclose(ts.states[i].b, X2.b - mx[i], atol=1e-12)
        np.testing.assert_allclose(ts.inputs[i].b, U.b - mu[i], atol=1e-12)
    np.testing.assert_allclose(tightening_margins(X2.A, A_K, W2, N), mx, atol=1e-12)
    # the reach set H(i) itself: exact zonotope for a box W, lazy sum for a polytope W
    H = disturbance_reach_set(A_K, W2, N)
    assert isinstance(H, Zonotope) and H.n_generators == 2 * N
    np.testing.assert_allclose(H.support_many(X2.A), mx[N], atol=1e-12)
    Hp = disturbance_reach_set(A_K, W2.to_polytope(), N)
    assert isinstance(Hp, MinkowskiSum)
    np.testing.assert_allclose(Hp.support_many(X2.A), mx[N], atol=1e-8)
    assert disturbance_reach_set(A_K, W2, 0).support([1.0, 1.0])[0] == 0.0
    # X ⊖ H(i) is the Pontryagin difference with the explicit reach set
    np.testing.assert_allclose(X2.minus(H).b, ts.states[N].b, atol=1e-12)


def test_tightening_with_a_sum_of_disturbance_sources():
    rng = np.random.default_rng(7)
    W = MinkowskiSum(
        Box.symmetric([0.02, 0.01]),
        Zonotope([0.0, 0.0], 0.01 * rng.normal(size=(2, 3))),
        LinearMap(np.array([[1.0], [0.5]]), Box([-0.01], [0.02])),
    )
    ts = tightened_sets(X2, A2, W, 5)
    H = MinkowskiSum(*[LinearMap(np.linalg.matrix_power(A2, j), W) for j in range(5)])
    np.testing.assert_allclose(ts.states[5].b, X2.b - H.support_many(X2.A), atol=1e-12)


def test_tightening_reports_the_empty_step():
    W = Box.symmetric([0.45, 0.45])
    with pytest.raises(EmptySetError) as err:
        tightened_sets(X2, A2, W, 6)
    assert err.value.step == 2 and "X ⊖ H(i)" in str(err.value)
    assert isinstance(err.value, InputError)
    ts = tightened_sets(X2, A2, W, 6, check_empty=False)
    assert ts.states[1].is_empty() is False and ts.states[2].is_empty()
    with pytest.raises(InputError):
        tightened_sets(X2, A2, W, 2, K=np.zeros((1, 2)))  # U missing


# ----------------------------------------------------------------------------- invariant sets
def brute_force_inside(x: np.ndarray, horizon: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Definition of O_inf on a batch of points: returns (inside, worst normalized margin)."""
    m = brute_margins(X2.A, A2, W2, horizon)
    worst = np.full(x.shape[0], -np.inf)
    Ak = np.eye(2)
    for k in range(horizon + 1):
        worst = np.maximum(worst, (x @ (X2.A @ Ak).T - (X2.b - m[k])).max(axis=1))
        Ak = A2 @ Ak
    return worst <= 0.0, worst


def test_robust_invariant_set_2d_matches_brute_force():
    rng = np.random.default_rng(0)
    O, k_star = max_positive_invariant(A2, X2, W2, return_steps=True)
    assert 1 <= k_star < 50
    assert is_invariant(O, A2, W2)
    assert not is_invariant(X2, A2, W2)
    assert O.subset_of(X2)
    # dense grid: same membership as the definition, except within 1e-6 of the boundary
    g = np.linspace(-1.05, 1.05, 151)
    G = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    inside, worst = brute_force_inside(G)
    far = np.abs(worst) > 1e-6
    np.testing.assert_array_equal(O.contains(G)[far], inside[far])
    assert 0.2 < inside.mean() < 0.9
    # support of O vs the grid points found inside (grid step 0.014)
    D = rng.normal(size=(20, 2))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    h_grid = (G[inside] @ D.T).max(axis=0)
    h = O.support_many(D)
    assert np.all(h >= h_grid - 1e-9) and np.all(h <= h_grid + 0.02)
    # simulated steps from sampled points stay inside, for corner and random disturbances
    X = points_inside(O, 40, rng)
    Wpts = np.vstack([corners(W2), rng.uniform(-0.05, 0.05, size=(20, 2))])
    nxt = (X @ A2.T)[:, None, :] + Wpts[None, :, :]
    assert np.all(O.contains(nxt.reshape(-1, 2), tol=1e-7))
    # the robust set sits inside the nominal one
    O_nom = max_positive_invariant(A2, X2)
    assert is_invariant(O_nom, A2) and O.subset_of(O_nom)


@st.composite
def stable_systems(draw):
    """A random 2-D Schur-stable A, a random polytope X around 0 and a small box W."""
    M = draw(hnp.arrays(float, (2, 2), elements=st.floats(-1.0, 1.0)))
    rho = max(float(np.max(np.abs(np.linalg.eigvals(M)))), 1e-3)
    A = M * draw(st.floats(0.3, 0.9)) / rho
    m = draw(st.integers(0, 4))
    F = draw(hnp.arrays(float, (m, 2), elements=st.floats(-1.0, 1.0)))
    F = F[np.linalg.norm(F, axis=1) > 0.2]
    g = draw(hnp.arrays(float, F.shape[0], elements=st.floats(0.5, 1.5)))
    X = Polytope(np.vstack([F, np.eye(2), -np.eye(2)]), np.concatenate([g, np.ones(4)]))
    w = draw(hnp.arrays(float, 2, elements=st.floats(0.0, 0.05)))
    return A, X, Box.symmetric(w)


@settings(max_examples=15, deadline=None)
@given(stable_systems())
def test_random_robust_invariant_sets_match_definition(case):
    A, X, W = case
    try:
        O = max_positive_invariant(A, X, W)
    except EmptySetError:
        O = None
    g = np.linspace(-1.02, 1.02, 61)
    G = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    Xn = X.normalize()
    horizon = 400
    m = brute_margins(Xn.A, A, W, horizon)
    worst = np.full(G.shape[0], -np.inf)
    Ak = np.eye(2)
    for k in range(horizon + 1):
        worst = np.maximum(worst, (G @ (Xn.A @ Ak).T - (Xn.b - m[k])).max(axis=1))
        Ak = A @ Ak
    far = np.abs(worst) > 1e-6
    if O is None:
        assert not np.any(worst < -1e-6)
        return
    np.testing.assert_array_equal(O.contains(G)[far], (worst <= 0.0)[far])
    assert is_invariant(O, A, W)


def test_invariant_set_with_unbounded_constraints():
    # only |x_1| <= 1 is constrained; observability of (A, e_1) makes O_inf bounded
    C = Polytope([[1.0, 0.0], [-1.0, 0.0]], [1.0, 1.0])
    O = max_positive_invariant(A2, C, W2)
    assert O.is_bounded() and is_invariant(O, A2, W2) and O.subset_of(C)


def test_invariant_set_errors():
    with pytest.raises(EmptySetError) as err:
        max_positive_invariant(A2, X2, Box.symmetric([0.3, 0.3]))
    assert err.value.step is not None and err.value.step >= 1
    with pytest.raises(EmptySetError) as err:
        max_positive_invariant(A2, X2, Box.symmetric([1.5, 0.1]))
    assert err.value.step == 1
    t = 1.0  # rotation by 1 rad: O_inf is the inscribed disc, not a polytope
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    with pytest.raises(NotFinitelyDeterminedError):
        max_positive_invariant(R, X2, max_iter=20)
    with pytest.raises(InputError):
        max_positive_invariant(A2, X2, lambda_scale=0.9)  # nothing to scale
    with pytest.raises(InputError):
        max_positive_invariant(np.eye(3), X2)


def test_lifted_tracking_invariant_set():
    """Omega_a in (x, theta) space for a double integrator (Limon et al. 2008 structure)."""
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    # M_theta spans ker([A - I, B]): steady states (x1, 0) with u = 0
    _, _, Vt = np.linalg.svd(np.hstack([A - np.eye(2), B]))
    M = Vt[-1:].T
    Mx, Mu = M[:2], M[2:]
    Kt = lqr(A, B, np.eye(2), np.eye(1))
    L = -Kt @ Mx + Mu
    Aa = np.block([[A + B @ Kt, B @ L], [np.zeros((1, 2)), np.eye(1)]])
    X = Polytope.from_box([-5.0, -2.0], [5.0, 2.0])
    U = Polytope.from_box([-1.0], [1.0])
    W = Box.symmetric([0.02, 0.02])
    Xt = X.minus(W)
    C = Xt.preimage(np.hstack([np.eye(2), np.zeros((2, 1))])).intersect(
        U.preimage(np.hstack([Kt, L]))
    )
    T = Xt.preimage(np.hstack([np.zeros((2, 2)), Mx])).intersect(
        U.preimage(np.hstack([np.zeros((1, 2)), Mu]))
    )
    Wa = LinearMap(np.vstack([np.eye(2), np.zeros((1, 2))]), W)
    Oa = max_positive_invariant(Aa, C, Wa, terminal=T, lambda_scale=0.99)
    assert Oa.dim == 3
    assert is_invariant(Oa, Aa, Wa)
    assert Oa.subset_of(C) and Oa.subset_of(T.scale(0.99))
    # theta reaches (almost) the lambda-scaled admissible steady states
    theta_max = Oa.support([0.0, 0.0, 1.0])[0]
    theta_adm = 0.99 * T.support([0.0, 0.0, 1.0])[0]
    assert 0.9 * theta_adm < theta_max <= theta_adm + 1e-9
    rng = np.random.default_rng(1)
    Z = points_inside(Oa, 30, rng)
    for _ in range(30):  # closed-loop trajectories with random disturbances stay inside
        Z = Z @ Aa.T
        Z[:, :2] += rng.uniform(-0.02, 0.02, size=(Z.shape[0], 2))
        assert np.all(Oa.contains(Z, tol=1e-7))


# ----------------------------------------------------------------------------- 6-D examples
def test_6d_double_integrator_invariant_set_is_fast():
    dt = 1.0
    A1, B1 = np.array([[1.0, dt], [0.0, 1.0]]), np.array([[dt**2 / 2], [dt]])
    A = np.kron(np.eye(3), A1)
    B = np.kron(np.eye(3), B1)
    rng = np.random.default_rng(2)
    Tm, _ = np.linalg.qr(rng.normal(size=(6, 6)))  # couple the axes by a change of coordinates
    A, B = Tm @ A @ Tm.T, Tm @ B
    K = lqr(A, B, np.eye(6), 10.0 * np.eye(3))
    A_cl = A + B @ K
    X = Polytope.from_box(-np.ones(6), np.ones(6))
    U = Polytope.from_box(-0.1 * np.ones(3), 0.1 * np.ones(3))
    C = X.intersect(U.preimage(K))
    W = Box.symmetric(0.01 * np.ones(6))
    O, k_star = max_positive_invariant(A_cl, C, W, return_steps=True)
    assert k_star >= 2 and O.dim == 6
    assert is_invariant(O, A_cl, W)
    assert O.subset_of(C)
    Xs = points_inside(O, 40, rng)
    Wc = corners(W)
    nxt = (Xs @ A_cl.T)[:, None, :] + Wc[None, :, :]
    assert np.all(O.contains(nxt.reshape(-1, 6), tol=1e-7))


def test_6d_hcw_terminal_set_from_tightened_constraints():
    """The paper's pattern: X ⊖ H(N), U ⊖ K H(N-1), then an RPI set for L(N) = A_K^{N-1} W."""
    n = 0.0011 * 60.0  # mean motion in rad/min (set computations in m and min)
    Ac = np.zeros((6, 6))
    Ac[:3, 3:] = np.eye(3)
    Ac[3, 0], Ac[3, 4], Ac[4, 3], Ac[5, 2] = 3 * n * n, 2 * n, -2 * n, -n * n
    Bc = np.vstack([np.zeros((3, 3)), np.eye(3)])
    E = expm(np.block([[Ac, Bc], [np.zeros((3, 9))]]) * 2.0)
    A, B = E[:6, :6], E[:6, 6:]
    K = lqr(A, B, np.eye(6), 100.0 * np.eye(3))
    A_K = A + B @ K
    rng = np.random.default_rng(1)
    normals = rng.normal(size=(14, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    vmax = 1.0
    X = Polytope(np.hstack([normals, np.zeros((14, 3))]), 2.0 * np.ones(14)).intersect(
        Polytope(np.hstack([np.zeros((6, 3)), np.vstack([np.eye(3), -np.eye(3)])]),
                 vmax * np.ones(6))
    )
    U = Polytope.from_box(-0.05 * np.ones(3), 0.05 * np.ones(3))
    W = MinkowskiSum(
        Box.symmetric([0.01, 0.01, 0.01, 0.005, 0.005, 0.005]),
        Zonotope(np.zeros(6), 0.003 * rng.normal(size=(6, 4))),
    )
    N = 10
    ts = tightened_sets(X, A_K, W, N, K=K, U=U)
    C = ts.states[N].intersect(ts.inputs[N - 1].preimage(K))
    LN = LinearMap(np.linalg.matrix_power(A_K, N - 1), W)
    O = max_positive_invariant(A_K, C, LN)
    assert is_invariant(O, A_K, LN) and O.subset_of(C)
    assert O.chebyshev_center()[1] > 0.0  # full-dimensional


def test_9d_lifted_tracking_set_for_hcw():
    """Omega_a (eqs. 73-76) for 6-D HCW dynamics: (x, theta) in R^9, theta in R^3."""
    n = 0.0011 * 60.0
    Ac = np.zeros((6, 6))
    Ac[:3, 3:] = np.eye(3)
    Ac[3, 0], Ac[3, 4], Ac[4, 3], Ac[5, 2] = 3 * n * n, 2 * n, -2 * n, -n * n
    Bc = np.vstack([np.zeros((3, 3)), np.eye(3)])
    E = expm(np.block([[Ac, Bc], [np.zeros((3, 9))]]) * 2.0)
    A, B = E[:6, :6], E[:6, 6:]
    Kc = lqr(A, B, np.eye(6), 100.0 * np.eye(3))
    Kt = lqr(A, B, np.eye(6), 10.0 * np.eye(3))
    AKc = A + B @ Kc
    ang = np.arange(8) * np.pi / 4  # octagonal cone around the y axis, plus y caps
    side = np.column_stack([np.cos(ang), np.full(8, -0.12), np.sin(ang)])
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    Apos = np.vstack([side, [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    X = Polytope(np.hstack([Apos, np.zeros((10, 3))]), np.r_[np.full(8, 0.8), 5.4, 1.6])
    X = X.intersect(
        Polytope(np.hstack([np.zeros((6, 3)), np.vstack([np.eye(3), -np.eye(3)])]), np.ones(6))
    )
    U = Polytope.from_box(-0.3 * np.ones(3), 0.3 * np.ones(3))
    W = MinkowskiSum(Box.symmetric(0.02 * np.ones(6)), Box.symmetric([0.01] * 3 + [0.001] * 3))
    N = 10
    ts = tightened_sets(X, AKc, W, N, K=Kc, U=U)
    XN, UN = ts.states[N], ts.inputs[N - 1]
    _, _, Vt = np.linalg.svd(np.hstack([A - np.eye(6), B]))
    M = Vt[6:].T
    Mx, Mu = M[:6], M[6:]
    L = -Kt @ Mx + Mu
    nth = M.shape[1]
    Aa = np.block([[A + B @ Kt, B @ L], [np.zeros((nth, 6)), np.eye(nth)]])
    C = XN.preimage(np.hstack([np.eye(6), np.zeros((6, nth))])).intersect(
        UN.preimage(np.hstack([Kt, L]))
    )
    T = XN.preimage(np.hstack([np.zeros((6, 6)), Mx])).intersect(
        UN.preimage(np.hstack([np.zeros((3, 6)), Mu]))
    )
    LN = LinearMap(np.vstack([np.linalg.matrix_power(AKc, N - 1), np.zeros((nth, 6))]), W)
    Oa = max_positive_invariant(Aa, C, LN, terminal=T, lambda_scale=0.99)
    assert nth == 3 and Oa.dim == 9
    assert is_invariant(Oa, Aa, LN)
    assert Oa.subset_of(C) and Oa.subset_of(T.scale(0.99))
