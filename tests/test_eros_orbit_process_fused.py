"""The allocation-free RK4 orbit process (:mod:`proxops.estimation.eros_orbit_process`) against
the reference :func:`f_orb_batch_rk4` (kept as the oracle), the coefficient partials of the SH
acceleration against :func:`sh_acceleration` itself, the measurement batch's shortcut for
sigma rows of one position, and the whole compiled orbit-UKF step against the same step with
the reference process."""

from __future__ import annotations

import numpy as np
import pytest

from proxops.astro.gravity_sh import load_near15a, sh_acceleration, sh_acceleration_partials
from proxops.astro.mee import mee_rate, mee_rate_terms, rtn_dcm, rv_from_mee, rv_from_mee_terms
from proxops.astro.mrp import mrp_from_dcm
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation import eros_filters as ef
from proxops.estimation.eros_filters import (
    FilterTuning,
    OrbitFilter,
    coefficient_layout,
    f_orb_batch_rk4,
    g_orb_batch,
)
from proxops.estimation.eros_orbit_process import f_orb_batch_rk4_fused

EROS = ErosModel()
MU, RE, WA = EROS.mu, EROS.gravity.radius, EROS.omega
FIELD = load_near15a()
MEE0 = np.array([34e3, 1e-3, -2e-3, 0.9, 0.1, 0.3])
U = np.array([1e-6, -2e-6, 3e-7])


def _case(n_max, seed=5):
    """Filter of degree ``n_max`` at NEAR15A's coefficients with a correlated covariance,
    its sigma points, the process noise and one set of 3 landmark measurements."""
    rng = np.random.default_rng(seed)
    f = OrbitFilter(MEE0, MU, RE, WA, 0.2, FilterTuning(orbit_process="rk4"), n_max=n_max)
    x = f.x.copy()
    nc = len(f.cidx)
    x[6:6 + nc] = [FIELD.C[n, m] for n, m in f.cidx]
    x[6 + nc:] = [FIELD.S[n, m] for n, m in f.sidx]
    sd = np.sqrt(np.diag(f.P))
    A = 0.1 * rng.normal(size=(f.n, f.n))
    P = (np.eye(f.n) + A @ A.T / f.n) * np.outer(sd, sd)
    r, v = rv_from_mee(MEE0, MU)
    s_bi = mrp_from_dcm(rtn_dcm(r, v))
    lmk = np.ascontiguousarray(asteroid_dcm(1270.5, WA, 0.2) @ (0.4 * r)
                               + rng.normal(scale=400.0, size=(3, 3)))
    z = g_orb_batch(x[None, :], 1270.5, lmk, s_bi, 0.3, 75.8e-6, MU, WA, 0.2, 0.5)[0]
    z = z + rng.normal(scale=[0.5] * 6 + [5.0] * 3)
    return f, x, P, f.ukf.Q.copy(), z, lmk, s_bi


@pytest.mark.parametrize("n_max", [2, 4, 6])
@pytest.mark.parametrize("shuffle", [False, True])
def test_fused_rk4_equals_the_reference_to_round_off(n_max, shuffle):
    """Every sigma row's RK4 step of the fused kernel equals :func:`f_orb_batch_rk4` to
    1e-12 of the state and 1e-10 of the step's increment (round-off: measured 4e-16 and
    7e-13); the rows in a random order (row 0 not the mean) too. Of the 2n + 1 rows, 2 (n - 6)
    share the mean's MEE and take the stage-1 shortcut."""
    f, x, P, *_ = _case(n_max)
    X, ok = ef._points(x, P, f.ukf.weights.spread)
    assert ok
    if shuffle:
        X = X[np.random.default_rng(1).permutation(X.shape[0])]
    same = np.all(X[:, :6] == X[0, :6], axis=1).sum() - 1
    assert same == (2 * (f.n - 6) if not shuffle else same)
    args = (1234.5, 36.0, U, MU, RE, WA, 0.2, f.cidx, f.sidx, n_max)
    Y_ref = f_orb_batch_rk4(X, *args)
    Y = f_orb_batch_rk4_fused(X, *args)
    np.testing.assert_array_equal(Y[:, 6:], X[:, 6:])
    d = np.abs(Y[:, :6] - Y_ref[:, :6])
    assert np.all(d <= 1e-12 * np.abs(Y_ref[:, :6]).max(axis=0))
    inc = np.abs(Y_ref[:, :6] - X[:, :6]).max(axis=0)
    assert np.all(d <= 1e-10 * inc)


def test_partials_are_the_acceleration_per_coefficient():
    """``G = d a / d (C, S)`` at degree 6: ``G c`` is :func:`sh_acceleration` of the
    coefficients ``c`` (NEAR15A and random ones) and each column the acceleration of one unit
    coefficient, to 1e-13 (a independent sum over the degrees, not the partials)."""
    cidx, sidx = coefficient_layout(6)
    r = np.array([21e3, -17e3, 15e3])
    G = sh_acceleration_partials(r, MU, RE, cidx, sidx)
    assert G.shape == (3, len(cidx) + len(sidx))
    rng = np.random.default_rng(2)
    for C, S in ((FIELD.C[:7, :7], FIELD.S[:7, :7]),
                 (np.tril(rng.normal(size=(7, 7))), np.tril(rng.normal(size=(7, 7))))):
        S = S.copy()
        S[:, 0] = 0.0
        c = np.concatenate([[C[n, m] for n, m in cidx], [S[n, m] for n, m in sidx]])
        a = sh_acceleration(r, MU, RE, np.ascontiguousarray(C), np.ascontiguousarray(S), 2, 6)
        np.testing.assert_allclose(G @ c, a, rtol=1e-13, atol=1e-13 * np.abs(a).max())
    for j, (kind, (n, m)) in enumerate([("C", nm) for nm in cidx] + [("S", nm) for nm in sidx]):
        C, S = np.zeros((7, 7)), np.zeros((7, 7))
        (C if kind == "C" else S)[n, m] = 1.0
        a = sh_acceleration(r, MU, RE, C, S, 2, 6)
        np.testing.assert_allclose(G[:, j], a, rtol=1e-13, atol=1e-14 * np.abs(a).max())


def test_scalar_mee_terms_equal_the_array_functions():
    """``rv_from_mee_terms`` is :func:`rv_from_mee` bit for bit (it is its body);
    ``mee_rate_terms`` is :func:`mee_rate` to 1e-15 (products in another order)."""
    m = MEE0
    r, v = rv_from_mee(m, MU)
    t = rv_from_mee_terms(m[0], m[1], m[2], m[3], m[4], np.cos(m[5]), np.sin(m[5]), MU)
    np.testing.assert_array_equal(np.array(t), np.concatenate([r, v]))
    a = np.array([3e-6, -1e-6, 2e-6])
    out = np.empty(6)
    mee_rate_terms(m[0], m[1], m[2], m[3], m[4], np.cos(m[5]), np.sin(m[5]), MU, *a, out)
    ref = mee_rate(m, MU, a)
    np.testing.assert_allclose(out, ref, rtol=1e-15, atol=1e-15 * np.abs(ref[:5]).max())


def test_measurements_of_rows_sharing_a_position_are_the_rows_own():
    """:func:`g_orb_batch` copies row 0's measurements to the rows with the same MEE: the
    batch equals each row evaluated alone, bit for bit."""
    f, x, P, _, _, lmk, s_bi = _case(6)
    X, _ = ef._points(x, P, f.ukf.weights.spread)
    Z = g_orb_batch(X, 1270.5, lmk, s_bi, 0.3, 75.8e-6, MU, WA, 0.2, 0.5)
    alone = np.vstack([g_orb_batch(X[k:k + 1], 1270.5, lmk, s_bi, 0.3, 75.8e-6, MU, WA, 0.2,
                                   0.5) for k in range(X.shape[0])])
    np.testing.assert_array_equal(Z, alone)


def _step(x, P, Q, z, lmk, s_bi, f, reference):
    """One compiled orbit-UKF step (prediction + update), or the same algebra run by
    ``orbit_ukf_step.py_func`` with the reference process :func:`f_orb_batch_rk4`."""
    w = f.ukf.weights
    Rd = np.concatenate([np.full(6, 0.25 + 1.0 / 12.0), np.full(3, 25.0)])
    args = (x, P, Q, w.spread, w.wi, w.tail, 0.98, 1234.5, 36.0, U, MU, RE, WA, 0.2, f.cidx,
            f.sidx, f.n_max, z, lmk, s_bi, 0.3, 75.8e-6, 0.5, Rd, f.ukf.adapt, True)
    if not reference:
        return ef.orbit_ukf_step(*args)
    g = ef.orbit_ukf_step.py_func.__globals__
    keep = g["f_orb_batch_rk4_fused"]
    g["f_orb_batch_rk4_fused"] = f_orb_batch_rk4
    try:
        return ef.orbit_ukf_step.py_func(*args)
    finally:
        g["f_orb_batch_rk4_fused"] = keep


@pytest.mark.parametrize("n_max", [4, 6])
def test_compiled_step_equals_the_step_with_the_reference_process(n_max):
    """The whole step (Algorithm 4) with the fused process against the reference process: x
    within 1e-6 sigma, P within 1e-8 and the adapted Q within 1e-6 of sqrt(P_ii P_jj),
    innovations within 1e-4. The theta = 1e-3 transform amplifies round-off by ~1/theta^2:
    moving the reference process's outputs by 1 ulp moves x by 1.4-2.3e-7 sigma, P by 3-7e-10,
    Q by 0.9-3.6e-7 and the innovations by up to 1e-5 (measured); the fused process differs
    by 2-8e-8 sigma, 0.9-2e-10, 3-9e-8 and 1e-6."""
    f, x, P, Q, z, lmk, s_bi = _case(n_max)
    a = _step(x, P, Q, z, lmk, s_bi, f, reference=False)
    b = _step(x, P, Q, z, lmk, s_bi, f, reference=True)
    assert a[4] == b[4] == 0
    s = np.sqrt(np.diag(b[1]))
    assert np.all(np.abs(a[0] - b[0]) <= 1e-6 * s)
    assert np.all(np.abs(a[1] - b[1]) <= 1e-8 * np.outer(s, s))
    assert np.all(np.abs(a[2] - b[2]) <= 1e-6 * np.outer(s, s))  # Q adapted from K nu
    np.testing.assert_allclose(a[3], b[3], rtol=0, atol=1e-4)
