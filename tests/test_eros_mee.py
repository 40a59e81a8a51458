"""MEE <-> Cartesian (thesis (2.7)-(2.12)) against the classical elements, and the MEE Gauss
variational equations (2.8) against a finite-difference derivative of the Cartesian flow."""

import numpy as np

from proxops.astro.elements import Elements, rv_from_coe
from proxops.astro.mee import (
    gve_drift,
    gve_matrix,
    mee_from_rv,
    mee_rate,
    orbital_frame_rate,
    rtn_dcm,
    rv_from_mee,
)

MU = 4.46275472004e5  # Eros [m^3/s^2]


def _random_elements(rng):
    return Elements(a=rng.uniform(2e4, 5e4), e=rng.uniform(0.0, 0.6),
                    inc=rng.uniform(0.05, 3.0), raan=rng.uniform(0, 2 * np.pi),
                    argp=rng.uniform(0, 2 * np.pi), nu=rng.uniform(-np.pi, np.pi))


def test_mee_definition_and_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(40):
        el = _random_elements(rng)
        r, v = rv_from_coe(el, mu=MU)
        mee = mee_from_rv(r, v, MU)
        # thesis (2.7), from the classical elements directly
        lon = el.raan + el.argp
        expect = [el.a * (1 - el.e ** 2), el.e * np.cos(lon), el.e * np.sin(lon),
                  np.tan(el.inc / 2) * np.cos(el.raan), np.tan(el.inc / 2) * np.sin(el.raan)]
        np.testing.assert_allclose(mee[:5], expect, rtol=1e-9, atol=1e-10)
        dL = (mee[5] - (lon + el.nu) + np.pi) % (2 * np.pi) - np.pi
        assert abs(dL) < 1e-10
        r2, v2 = rv_from_mee(mee, MU)
        np.testing.assert_allclose(r2, r, rtol=1e-10, atol=1e-6)
        np.testing.assert_allclose(v2, v, rtol=1e-10, atol=1e-9)


def test_gve_equals_finite_difference_of_the_cartesian_flow():
    rng = np.random.default_rng(2)
    for _ in range(20):
        el = _random_elements(rng)
        r, v = rv_from_coe(el, mu=MU)
        a_i = rng.normal(size=3) * 1e-4  # perturbation in I [m/s^2]
        R_io = rtn_dcm(r, v)
        mee = mee_from_rv(r, v, MU)
        rate = mee_rate(mee, MU, R_io @ a_i)
        # independent: d/dt of mee_from_rv along dr/dt = v, dv/dt = -mu r/|r|^3 + a (central diff)
        acc = -MU * r / np.linalg.norm(r) ** 3 + a_i
        h = 1e-2
        mp = mee_from_rv(r + h * v + 0.5 * h * h * acc, v + h * acc, MU)
        mm = mee_from_rv(r - h * v + 0.5 * h * h * acc, v - h * acc, MU)
        fd = (mp - mm) / (2 * h)
        fd[5] = ((mp[5] - mm[5] + np.pi) % (2 * np.pi) - np.pi) / (2 * h)
        scale = np.abs(gve_matrix(mee, MU)).max(axis=1) * 1e-4 + np.abs(gve_drift(mee, MU))
        np.testing.assert_allclose(rate, fd, atol=1e-5 * scale.max() + 1e-12, rtol=1e-5)


def test_rtn_frame_and_its_rate():
    r = np.array([3.4e4, 0.0, 0.0])
    v = np.array([0.0, 0.0, np.sqrt(MU / 3.4e4)])  # polar circular orbit
    R = rtn_dcm(r, v)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(R[2], [0.0, -1.0, 0.0], atol=1e-14)  # k_O = r x v / |r x v|
    w = orbital_frame_rate(r, v, 0.0)
    np.testing.assert_allclose(w, [0, 0, np.sqrt(MU / 3.4e4 ** 3)], rtol=1e-12)
