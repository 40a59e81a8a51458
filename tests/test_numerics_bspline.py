"""Clamped B-splines against an independent Cox-de Boor recursion and finite differences."""

import numpy as np
import pytest
from scipy.integrate import quad

from proxops import InputError
from proxops.numerics.bspline import ClampedBSpline, clamped_knots


def _cox_de_boor(knots, i, q, t):
    # thesis eq. (A.1) with 0/0 := 0 and the last non-empty span closed at the right end
    if q == 0:
        last = knots[-1]
        if t == last:
            j = np.max(np.nonzero(knots[:-1] < last)[0])
            return 1.0 if i == j else 0.0
        return 1.0 if knots[i] <= t < knots[i + 1] else 0.0
    a = knots[i + q] - knots[i]
    b = knots[i + q + 1] - knots[i + 1]
    left = (t - knots[i]) / a * _cox_de_boor(knots, i, q - 1, t) if a > 0 else 0.0
    right = (knots[i + q + 1] - t) / b * _cox_de_boor(knots, i + 1, q - 1, t) if b > 0 else 0.0
    return left + right


@pytest.fixture(params=[(4, 9), (5, 21)])
def space(request):
    q, n_bp = request.param
    rng = np.random.default_rng(q)
    bp = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 900.0, n_bp - 2)), [900.0]])
    return ClampedBSpline(bp, q)


def test_knots_clamped_q_plus_one_copies():
    k = clamped_knots(np.linspace(0.0, 900.0, 21), 5)
    assert k.size == 31  # thesis ch. 3: n_knots = N + q + 6 = 31 for N = 20
    assert np.all(k[:6] == 0.0) and np.all(k[-6:] == 900.0)
    assert ClampedBSpline(np.linspace(0.0, 900.0, 21), 5).n_coeffs == 25  # n_c = N + 5


def test_basis_matches_cox_de_boor(space):
    t = np.concatenate([np.linspace(space.t0, space.tf, 37), [space.tf]])
    B = space.basis(t)
    ref = np.array([[_cox_de_boor(space.knots, j, space.degree, tt)
                     for j in range(space.n_coeffs)] for tt in t])
    np.testing.assert_allclose(B, ref, atol=1e-12)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-12)  # partition of unity
    assert B[0, 0] == pytest.approx(1.0) and B[-1, -1] == pytest.approx(1.0)  # clamped ends


def test_derivatives_match_finite_differences(space):
    t = np.linspace(space.t0 + 1.0, space.tf - 1.0, 23)
    h = 1e-3
    for nu in (1, 2):
        fd = (space.basis(t + h, nu - 1) - space.basis(t - h, nu - 1)) / (2 * h)
        scale = np.abs(space.basis(t, nu)).max()
        np.testing.assert_allclose(space.basis(t, nu), fd, atol=1e-5 * scale)


def test_integral_of_basis_matches_quadrature(space):
    t = np.array([space.t0, 0.3 * space.tf, space.tf])
    I = space.basis(t, -1)
    for j in (0, space.n_coeffs // 2, space.n_coeffs - 1):
        for k, tt in enumerate(t):
            ref = quad(lambda s, j=j: space.basis(s)[0, j], space.t0, tt, limit=200,
                       points=space.breakpoints)[0] if tt > space.t0 else 0.0
            assert I[k, j] == pytest.approx(ref, abs=1e-9 * space.tf)


def test_evaluate_and_errors(space):
    c = np.arange(space.n_coeffs, dtype=float)[:, None] * np.ones((1, 3))
    y = space.evaluate(c, [space.t0, space.tf])
    np.testing.assert_allclose(y[0], 0.0)
    np.testing.assert_allclose(y[1], space.n_coeffs - 1.0)
    with pytest.raises(InputError, match="t ="):
        space.basis([space.tf + 10.0])
    with pytest.raises(InputError, match="breakpoints"):
        ClampedBSpline(np.array([0.0, 0.0, 1.0]), 3)
    with pytest.raises(InputError, match="degree"):
        ClampedBSpline(np.array([0.0, 1.0]), 2.5)
    with pytest.raises(InputError, match="coeffs"):
        space.evaluate(np.zeros(3), [0.0])
