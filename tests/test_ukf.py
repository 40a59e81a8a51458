"""Generic UKF (thesis Algorithm 4): the stable unscented moments at theta = 1e-3 against the
textbook sums in exact rational arithmetic, the filter against a Kalman filter and filterpy's
UKF on a linear-Gaussian model, the adaptive process noise and the input checks."""

from fractions import Fraction

import numpy as np
import pytest
from filterpy.kalman import MerweScaledSigmaPoints
from filterpy.kalman import UnscentedKalmanFilter as FilterpyUKF

from proxops.estimation.ukf import UnscentedKalmanFilter
from proxops.estimation.unscented import UnscentedWeights, sigma_points, ut_moments
from proxops.validation import InputError


def _polar(X):
    return np.stack([X[:, 0] * np.cos(X[:, 1]), X[:, 0] * np.sin(X[:, 1]), X[:, 2] ** 2],
                    axis=1)


def test_stable_moments_equal_the_textbook_sums_exactly_evaluated():
    w = UnscentedWeights(3, theta=1e-3, beta=2.0)
    assert w.wm0 == pytest.approx(-999999.0, rel=1e-6)     # notes 2.1 (derived)
    x = np.array([1000.0, 0.3, 2.0])
    P = np.diag([25.0, 1e-4, 0.01]) + 1e-4
    X, _ = sigma_points(x, P, w)
    Y = _polar(X)
    mean, cov = ut_moments(Y, w)
    # textbook (6.8)-(6.10) sums in exact rational arithmetic on the same transformed points
    F = [[Fraction(float(v)) for v in row] for row in Y]
    wm = [Fraction(w.wm0)] + [Fraction(w.wi)] * 6
    wc = [Fraction(w.wc0)] + [Fraction(w.wi)] * 6
    mu = [sum(wm[k] * F[k][i] for k in range(7)) for i in range(3)]
    exact = np.array([[float(sum(wc[k] * (F[k][i] - mu[i]) * (F[k][j] - mu[j])
                                 for k in range(7))) for j in range(3)] for i in range(3)])
    np.testing.assert_allclose(mean, [float(m) for m in mu], rtol=1e-13)
    np.testing.assert_allclose(cov, exact, rtol=1e-7, atol=1e-9 * np.abs(exact).max())
    # the naive float sums are far worse at these weights
    wmv = np.array([w.wm0] + [w.wi] * 6)
    wcv = np.array([w.wc0] + [w.wi] * 6)
    mn = wmv @ Y
    naive = (wcv[:, None] * (Y - mn)).T @ (Y - mn)
    assert np.abs(naive - exact).max() > 100 * np.abs(cov - exact).max()
    assert np.linalg.eigvalsh(cov).min() > 0


def _linear_model():
    dt = 1.0
    F = np.array([[1, dt, 0, 0], [0, 1, 0, 0], [0, 0, 1, dt], [0, 0, 0, 1.0]])
    H = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0], [1.0, 0, 1.0, 0]])
    Q = np.diag([1e-2, 1e-3, 2e-2, 1e-3])
    R = np.diag([0.5, 0.3, 0.8])
    return F, H, Q, R


def test_linear_gaussian_equals_kalman_filter_and_filterpy():
    F, H, Q, R = _linear_model()
    rng = np.random.default_rng(11)
    x0 = np.array([1.0, 0.5, -2.0, 0.1])
    P0 = np.diag([4.0, 1.0, 4.0, 1.0])
    ours = UnscentedKalmanFilter(x0, P0, Q, theta=1e-3, eta=1.0)   # thesis weights
    ours_b = UnscentedKalmanFilter(x0, P0, Q, theta=0.5, eta=1.0)
    fp = FilterpyUKF(4, 3, 1.0, hx=lambda x: H @ x, fx=lambda x, dt: F @ x,
                     points=MerweScaledSigmaPoints(4, alpha=0.5, beta=2.0, kappa=0.0))
    fp.x, fp.P, fp.Q, fp.R = x0.copy(), P0.copy(), Q.copy(), R.copy()
    xk, Pk = x0.copy(), P0.copy()
    xt = x0.copy()
    fx = lambda X: X @ F.T  # noqa: E731
    hx = lambda X: X @ H.T  # noqa: E731
    for _ in range(30):
        xt = F @ xt + rng.multivariate_normal(np.zeros(4), Q)
        z = H @ xt + rng.multivariate_normal(np.zeros(3), R)
        # Kalman filter
        xk, Pk = F @ xk, F @ Pk @ F.T + Q
        S = H @ Pk @ H.T + R
        K = Pk @ H.T @ np.linalg.inv(S)
        xk, Pk = xk + K @ (z - H @ xk), Pk - K @ S @ K.T
        for f in (ours, ours_b):
            f.predict(fx)
            f.update(z, hx, R)
        fp.predict()
        # thesis step 3 regenerates the sigma points from (x, P + Q); filterpy reuses the
        # propagated ones (which miss Q), so regenerate them to compare like with like
        fp.sigmas_f = fp.points_fn.sigma_points(fp.x, fp.P)
        fp.update(z)
        for f in (ours, ours_b):
            np.testing.assert_allclose(f.x, xk, rtol=1e-7, atol=1e-8)
            np.testing.assert_allclose(f.P, Pk, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(fp.x, xk, rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(fp.P, Pk, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(ours_b.x, fp.x, rtol=1e-8, atol=1e-9)


def test_adaptive_process_noise_and_input_checks():
    F, H, Q, R = _linear_model()
    f = UnscentedKalmanFilter(np.zeros(4), np.eye(4), Q, eta=0.98)
    f.predict(lambda X: X @ F.T)
    Q_before = f.Q.copy()
    x_before = f.x.copy()
    f.update(np.array([1.0, 2.0, 3.0]), lambda X: X @ H.T, R)
    w = f.x - x_before
    np.testing.assert_allclose(f.Q, 0.02 * np.outer(w, w) + 0.98 * Q_before, rtol=1e-12)
    with pytest.raises(InputError, match="positive definite"):
        UnscentedKalmanFilter(np.zeros(2), np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(2))
    with pytest.raises(InputError, match="finite"):
        f.update(np.array([1.0, np.nan, 3.0]), lambda X: X @ H.T, R)


def test_adapted_block_only():
    """``adapt`` restricts step 9 to the (i, j) entries of the flagged states; the rest keep
    Q0 exactly (a constant state keeps zero process noise)."""
    F, H, Q, R = _linear_model()
    Q0 = Q.copy()
    Q0[3, 3] = 0.0
    adapt = np.array([True, True, True, False])
    f = UnscentedKalmanFilter(np.zeros(4), np.eye(4), Q0, eta=0.9, adapt=adapt)
    f.predict(lambda X: X @ F.T)
    x_before = f.x.copy()
    f.update(np.array([1.0, 2.0, 3.0]), lambda X: X @ H.T, R)
    w = f.x - x_before
    expect = Q0.copy()
    expect[:3, :3] = 0.1 * np.outer(w[:3], w[:3]) + 0.9 * Q0[:3, :3]
    assert abs(w[3]) > 0                                 # the constant state was corrected
    np.testing.assert_allclose(f.Q, expect, rtol=1e-12, atol=0.0)
    assert np.all(f.Q[3, :] == Q0[3, :])
    with pytest.raises(InputError, match="boolean"):
        UnscentedKalmanFilter(np.zeros(4), np.eye(4), Q0, adapt=np.ones(3, dtype=bool))
