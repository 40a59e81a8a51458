"""Relative navigation: Kalman filter, steady-state gain and the guaranteed error bound.

Independent references: the Riccati fixed point by iterating the time-varying filter's
covariance, filterpy's KalmanFilter for the time-varying filter, and Monte Carlo runs of the
error dynamics with worst-case (vertex) and random noises for the bound.
"""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter as FilterpyKF

from proxops.control.hcw import discretize
from proxops.estimation import (
    KalmanFilter,
    SteadyStateKalmanFilter,
    estimation_error_bound,
    steady_state_gain,
    uniform_covariance,
)
from proxops.validation import InputError

N_ORBIT = 1.03e-3  # rad/s, ~840 km


@pytest.fixture(scope="module")
def hcw():
    m = discretize(N_ORBIT, 0.0, 120.0, time_unit=60.0)
    return m.A, m.B


def test_uniform_covariance():
    np.testing.assert_allclose(uniform_covariance([3.0, 0.0]), np.diag([3.0, 0.0]))
    rng = np.random.default_rng(0)
    x = rng.uniform(-2.0, 2.0, 200000)
    assert abs(x.var() - uniform_covariance([2.0])[0, 0]) < 0.01
    with pytest.raises(InputError, match="half_widths"):
        uniform_covariance([-1.0])


def test_steady_state_gain_is_the_riccati_fixed_point(hcw):
    A, _ = hcw
    C = np.eye(6)[:3]  # position only: the velocity comes from the dynamics
    Q = uniform_covariance([0.01] * 3 + [0.01] * 3)
    R = uniform_covariance([0.01] * 3)
    L, P = steady_state_gain(A, C, Q, R)
    Pk = np.eye(6)  # iterate the prior covariance of the time-varying filter
    for _ in range(3000):
        S = C @ Pk @ C.T + R
        K = Pk @ C.T @ np.linalg.inv(S)
        Pk = A @ (Pk - K @ C @ Pk) @ A.T + Q
    np.testing.assert_allclose(P, Pk, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(L, Pk @ C.T @ np.linalg.inv(C @ Pk @ C.T + R), rtol=1e-7)
    assert np.max(np.abs(np.linalg.eigvals((np.eye(6) - L @ C) @ A))) < 1.0


def test_time_varying_filter_matches_filterpy(hcw):
    A, B = hcw
    C = np.eye(6)
    Q, R = uniform_covariance([0.02] * 6), uniform_covariance([0.01] * 3 + [0.05] * 3)
    rng = np.random.default_rng(3)
    x = np.array([0.1, -0.2, 0.05, 0.0, 0.01, 0.0])
    kf = KalmanFilter(A, B, C, Q, R, np.zeros(6), np.eye(6))
    ref = FilterpyKF(dim_x=6, dim_z=6, dim_u=3)
    ref.F, ref.B, ref.H, ref.Q, ref.R = A, B, C, Q, R
    ref.x, ref.P = np.zeros(6), np.eye(6)
    for _ in range(40):
        u = rng.uniform(-0.01, 0.01, 3)
        x = A @ x + B @ u + rng.uniform(-0.02, 0.02, 6)
        y = x + rng.uniform(-1, 1, 6) * np.array([0.01] * 3 + [0.05] * 3)
        kf.predict(u)
        kf.update(y)
        ref.predict(u=u)
        ref.update(y)
        np.testing.assert_allclose(kf.x, ref.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(kf.P, ref.P, rtol=1e-8, atol=1e-14)


def _worst_error_runs(A, C, L, h_w, h_v, steps, rng, n_runs):
    """Max |e_k| over runs of e+ = (I-LC)(A e + w) - L v with vertex and uniform noises."""
    n = A.shape[0]
    ImLC = np.eye(n) - L @ C
    M = ImLC @ A
    worst = np.zeros(n)
    for r in range(n_runs):
        e = -rng.choice([-1.0, 1.0], C.shape[0]) * h_v if C.shape[0] == n else np.zeros(n)
        for _ in range(steps):
            if r % 2 == 0:  # bang-bang (vertex) noises reach the box bound fastest
                w = rng.choice([-1.0, 1.0], n) * h_w
                v = rng.choice([-1.0, 1.0], C.shape[0]) * h_v
            else:
                w = rng.uniform(-1, 1, n) * h_w
                v = rng.uniform(-1, 1, C.shape[0]) * h_v
            e = M @ e + ImLC @ w - L @ v
            worst = np.maximum(worst, np.abs(e))
    return worst


def test_error_bound_covers_monte_carlo_and_is_tight(hcw):
    A, _ = hcw
    C = np.eye(6)
    h_w = np.array([0.05, 0.065, 0.04, 0.05, 0.06, 0.04])
    h_v = np.array([0.01] * 3 + [0.05] * 3)
    L, _ = steady_state_gain(A, C, uniform_covariance(h_w), uniform_covariance(h_v))
    eb = estimation_error_bound(A, C, L, h_w, h_v)
    mc = _worst_error_runs(A, C, L, h_w, h_v, 200, np.random.default_rng(1), 40)
    assert np.all(mc <= eb.e_sup * (1 + 1e-12))
    # the bound is the support function of the reachable set: a worst-case sign sequence
    # attains it per component, so random vertex runs come close
    assert np.all(mc >= 0.5 * eb.e_sup)
    # exact per-component attainment: choose w_j, v_j = sign of the row of M^j G (adversary)
    M = (np.eye(6) - L @ C) @ A
    for i in range(6):
        e = np.zeros(6)
        seq = []
        Mk = np.eye(6)
        for _ in range(eb.steps + 5):
            seq.append((np.sign((Mk @ (np.eye(6) - L @ C))[i]) * h_w,
                        -np.sign((Mk @ L)[i]) * h_v))
            Mk = M @ Mk
        e = np.zeros(6)
        for w, v in reversed(seq):
            e = M @ e + (np.eye(6) - L @ C) @ w - L @ v
        assert e[i] == pytest.approx(eb.e_inf[i], rel=1e-6)


def test_error_bound_fails_when_underestimated(hcw):
    """Halving the bound must be caught by the Monte Carlo (the check can fail)."""
    A, _ = hcw
    C = np.eye(6)
    h_w = np.full(6, 0.03)
    h_v = np.array([0.01] * 3 + [0.05] * 3)
    L, _ = steady_state_gain(A, C, uniform_covariance(h_w), uniform_covariance(h_v))
    eb = estimation_error_bound(A, C, L, h_w, h_v)
    mc = _worst_error_runs(A, C, L, h_w, h_v, 100, np.random.default_rng(2), 10)
    assert np.any(mc > 0.5 * eb.e_sup)


def test_position_only_bound_with_initial_error(hcw):
    A, _ = hcw
    C = np.eye(6)[:3]
    h_w = np.full(6, 0.01)
    h_v = np.full(3, 0.01)
    L, _ = steady_state_gain(A, C, uniform_covariance(h_w), uniform_covariance(h_v))
    h_e0 = np.array([0.01] * 3 + [1.0] * 3)
    eb = estimation_error_bound(A, C, L, h_w, h_v, h_e0)
    assert np.all(eb.e_sup >= h_e0 - 1e-15) and np.all(eb.e_inf < eb.e_sup)
    rng = np.random.default_rng(4)
    ImLC = np.eye(6) - L @ C
    M = ImLC @ A
    for _ in range(20):
        e = rng.choice([-1.0, 1.0], 6) * h_e0
        for _ in range(150):
            e = M @ e + ImLC @ (rng.choice([-1.0, 1.0], 6) * h_w) - L @ (
                rng.choice([-1.0, 1.0], 3) * h_v)
            assert np.all(np.abs(e) <= eb.e_sup * (1 + 1e-12))
    with pytest.raises(InputError, match="h_e0"):
        estimation_error_bound(A, C, L, h_w, h_v)


def test_steady_state_filter_error_and_estimate_mismatch(hcw):
    """Closed filter on a plant: the error stays in E and the estimate's one-step mismatch
    x_hat+ - A x_hat - B u stays in both enclosures of ErrorBound."""
    A, B = hcw
    C = np.eye(6)
    h_w = np.full(6, 0.02)
    h_v = np.array([0.01] * 3 + [0.05] * 3)
    f = SteadyStateKalmanFilter(A, B, C, uniform_covariance(h_w), uniform_covariance(h_v))
    eb = estimation_error_bound(A, C, f.L, h_w, h_v)
    np.testing.assert_allclose(f.error_matrix, (np.eye(6) - f.L) @ A)
    rng = np.random.default_rng(5)
    x = np.zeros(6)
    f.initialize(x + rng.uniform(-1, 1, 6) * h_v)
    tri = h_w + eb.disturbance_triangle()
    inn = eb.disturbance_innovation()
    for _ in range(500):
        u = rng.uniform(-0.05, 0.05, 3)
        xh0 = f.x.copy()
        x = A @ x + B @ u + rng.choice([-1.0, 1.0], 6) * h_w
        f.predict(u)
        f.update(x + rng.choice([-1.0, 1.0], 6) * h_v)
        assert np.all(np.abs(x - f.x) <= eb.e_sup * (1 + 1e-12))
        w_hat = f.x - (A @ xh0 + B @ u)
        assert np.all(np.abs(w_hat) <= tri * (1 + 1e-12))
        assert np.all(np.abs(w_hat) <= inn * (1 + 1e-12))


def test_bad_inputs(hcw):
    A, B = hcw
    with pytest.raises(InputError, match="R"):
        steady_state_gain(A, np.eye(6), np.eye(6), np.zeros((6, 6)))
    with pytest.raises(InputError, match="L"):
        estimation_error_bound(A, np.eye(6), np.zeros((6, 6)) - 5.0, np.ones(6), np.ones(6))
    with pytest.raises(InputError, match="x0"):
        KalmanFilter(A, B, np.eye(6), np.eye(6), np.eye(6), np.zeros(5), np.eye(6))
    with pytest.raises(InputError, match="h_w"):
        estimation_error_bound(A, np.eye(6), np.eye(6) * 0.5, -np.ones(6), np.ones(6))
