"""Spherical-harmonic gravity (thesis (2.14)-(2.17)) against independent computations: a direct
Legendre evaluation with SciPy, finite differences, the point mass and the closed-form degree-2
field; the NEAR15A loader and its format checks."""

import numpy as np
import pytest
from scipy.special import lpmv

from proxops.astro.gravity_sh import (
    load_near15a,
    load_sh_coefficients,
    sh_acceleration,
    sh_jacobian,
    sh_potential,
)
from proxops.validation import InputError

FIELD = load_near15a()


def _direct_potential(r, mu, R, C, S, n_min, n_max):
    """Slow (2.14) potential in spherical coordinates with SciPy's associated Legendre."""
    from math import factorial
    rn = np.linalg.norm(r)
    lat = np.arcsin(r[2] / rn)
    lon = np.arctan2(r[1], r[0])
    U = 0.0
    for n in range(n_min, n_max + 1):
        for m in range(n + 1):
            # scipy includes the Condon-Shortley phase (-1)^m: remove it
            P = (-1) ** m * lpmv(m, n, np.sin(lat))
            N = np.sqrt((1 if m == 0 else 2) * (2 * n + 1) * factorial(n - m) / factorial(n + m))
            U += (R / rn) ** n * N * P * (C[n, m] * np.cos(m * lon) + S[n, m] * np.sin(m * lon))
    return mu / rn * U


def _points(rng, k, rmin=2.0e4, rmax=4.0e4):
    d = rng.normal(size=(k, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return d * rng.uniform(rmin, rmax, size=(k, 1))


def test_loader_reads_near15a():
    assert FIELD.degree == 15
    assert FIELD.mu == pytest.approx(4.46275472004e5)
    assert FIELD.radius == 16000.0
    assert FIELD.C[2, 0] == -5.24618393097e-02 and FIELD.S[4, 4] == -9.10529276948e-03
    assert FIELD.C[0, 0] == 1.0 and FIELD.sigma_C[2, 2] == 2.17880711503e-06


def test_potential_matches_direct_legendre_evaluation():
    rng = np.random.default_rng(3)
    for r in _points(rng, 6):
        Ud = _direct_potential(r, FIELD.mu, FIELD.radius, FIELD.C, FIELD.S, 0, 15)
        U = sh_potential(r, FIELD.mu, FIELD.radius, FIELD.C, FIELD.S, 0, 15)
        assert U == pytest.approx(Ud, rel=1e-12)
        Ud2 = _direct_potential(r, FIELD.mu, FIELD.radius, FIELD.C, FIELD.S, 2, 15)
        U2 = sh_potential(r, FIELD.mu, FIELD.radius, FIELD.C, FIELD.S, 2, 15)
        assert U2 == pytest.approx(Ud2, rel=1e-10)


def test_acceleration_is_the_gradient_and_the_jacobian_its_derivative():
    rng = np.random.default_rng(4)
    pts = list(_points(rng, 5))
    pts.append(np.array([0.0, 0.0, 3.4e4]))   # over the north pole: no singularity
    pts.append(np.array([1e-9, 0.0, -2.5e4]))
    args = (FIELD.mu, FIELD.radius, FIELD.C, FIELD.S)
    for r in pts:
        for n_min in (0, 2):
            a = sh_acceleration(r, *args, n_min, 15)
            J = sh_jacobian(r, *args, n_min, 15)
            h = 1.0
            fd = np.empty(3)
            fdJ = np.empty((3, 3))
            for i in range(3):
                e = np.zeros(3)
                e[i] = h
                fd[i] = (sh_potential(r + e, *args, n_min, 15)
                         - sh_potential(r - e, *args, n_min, 15)) / (2 * h)
                fdJ[:, i] = (sh_acceleration(r + e, *args, n_min, 15)
                             - sh_acceleration(r - e, *args, n_min, 15)) / (2 * h)
            assert np.all(np.isfinite(a)) and np.all(np.isfinite(J))
            np.testing.assert_allclose(a, fd, rtol=1e-7, atol=1e-9 * np.linalg.norm(a))
            np.testing.assert_allclose(J, fdJ, rtol=1e-6, atol=1e-7 * np.abs(J).max())
            np.testing.assert_allclose(J, J.T, atol=1e-12 * np.abs(J).max())


def test_point_mass_and_closed_form_degree_two():
    rng = np.random.default_rng(5)
    mu, R = FIELD.mu, FIELD.radius
    C0 = np.zeros((3, 3))
    C0[0, 0] = 1.0
    Z = np.zeros((3, 3))
    c20, c22, s22 = FIELD.C[2, 0], FIELD.C[2, 2], FIELD.S[2, 2]
    C2 = np.zeros((3, 3))
    S2 = np.zeros((3, 3))
    C2[2, 0], C2[2, 2] = c20, c22
    # unnormalized: C20 = sqrt(5) c20, C22 = sqrt(5/12) c22
    u20, u22 = np.sqrt(5) * c20, np.sqrt(5 / 12) * c22
    for r in _points(rng, 8):
        x, y, z = r
        rn = np.linalg.norm(r)
        np.testing.assert_allclose(sh_acceleration(r, mu, R, C0, Z, 0, 2), -mu * r / rn ** 3,
                                   rtol=1e-13)
        # U2 = mu R^2 [u20 (3 z^2 - r^2) / (2 r^5) + 3 u22 (x^2 - y^2) / r^5]
        g20 = np.array([-x / rn ** 5 - 5 * x * (3 * z * z - rn * rn) / (2 * rn ** 7),
                        -y / rn ** 5 - 5 * y * (3 * z * z - rn * rn) / (2 * rn ** 7),
                        2 * z / rn ** 5 - 5 * z * (3 * z * z - rn * rn) / (2 * rn ** 7)])
        q = x * x - y * y
        g22 = np.array([2 * x / rn ** 5 - 5 * x * q / rn ** 7,
                        -2 * y / rn ** 5 - 5 * y * q / rn ** 7,
                        -5 * z * q / rn ** 7])
        expect = mu * R * R * (u20 * g20 + 3 * u22 * g22)
        np.testing.assert_allclose(sh_acceleration(r, mu, R, C2, S2, 2, 2), expect, rtol=1e-11)
        # S22 alone: U = mu R^2 3 S22 (2 x y) / r^5 (unnormalized S22 = sqrt(5/12) s22)
        S2b = np.zeros((3, 3))
        S2b[2, 2] = s22
        v22 = np.sqrt(5 / 12) * s22
        gs = np.array([2 * y / rn ** 5 - 10 * x * x * y / rn ** 7,
                       2 * x / rn ** 5 - 10 * x * y * y / rn ** 7,
                       -10 * x * y * z / rn ** 7])
        np.testing.assert_allclose(sh_acceleration(r, mu, R, np.zeros((3, 3)), S2b, 2, 2),
                                   3 * mu * R * R * v22 * gs, rtol=1e-11)


def test_degree_beyond_the_file_and_malformed_files(tmp_path):
    with pytest.raises(InputError, match="degree"):
        FIELD.truncated(16)
    assert FIELD.truncated(4).degree == 4
    good = (FIELD_PATH := tmp_path / "c.tab")
    lines = ["1 0 0 0 0 0", "1 1 0 0 0 0", "2 0 -5e-2 0 1e-6 0", "2 1 1e-6 2e-7 1e-6 1e-6",
             "2 2 8e-2 -2.8e-2 1e-6 1e-6"]
    good.write_text("\n".join(lines) + "\n")
    f = load_sh_coefficients(FIELD_PATH, 1.0, 1.0)
    assert f.degree == 2 and f.C[2, 2] == 8e-2
    bad_cases = {
        "2 2 8e-2 -2.8e-2 1e-6": "6 fields",
        "2 2 8e-2 x 1e-6 1e-6": "numbers",
        "2 3 8e-2 0 1e-6 1e-6": "0 <= m <= n",
        "2 2 nan 0 1e-6 1e-6": "finite",
    }
    for bad, rule in bad_cases.items():
        p = tmp_path / "bad.tab"
        p.write_text("\n".join([*lines[:-1], bad]) + "\n")
        with pytest.raises(InputError, match=f"bad.tab line 5.*{rule}"):
            load_sh_coefficients(p, 1.0, 1.0)
    p = tmp_path / "missing.tab"
    p.write_text("\n".join(lines[:3] + lines[4:]) + "\n")
    with pytest.raises(InputError, match=r"\(2, 1\).*missing"):
        load_sh_coefficients(p, 1.0, 1.0)
