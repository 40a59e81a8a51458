"""Eros environment: rotating frame, Sun third body, SRP, the five-mass spacecraft (inertia,
gravity-gradient torque) and the plate shape model (loader, segment test, landmarks)."""

import numpy as np
import pytest

from proxops.astro.gravity_sh import load_near15a, sh_jacobian
from proxops.astro.mrp import dcm_from_mrp
from proxops.astro.smallbody import (
    AU,
    MU_SUN,
    ErosModel,
    PointMassSpacecraft,
    accel_srp,
    accel_third_body,
    asteroid_dcm,
    gravity_gradient_torque,
    load_plate_model,
)
from proxops.validation import InputError

EROS = ErosModel()


def test_rotating_frame():
    w = EROS.omega
    assert w == pytest.approx(3.3118e-4, rel=1e-4)
    R = asteroid_dcm(1000.0, w, 0.3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    # a point fixed in A appears to rotate at +omega about k_I
    x_A = np.array([1.0, 0.0, 0.0])
    x_I = asteroid_dcm(100.0, w, 0.0).T @ x_A
    assert np.arctan2(x_I[1], x_I[0]) == pytest.approx(100.0 * w)


def test_third_body_and_srp():
    r_sun = np.array([1.46 * AU, 0.0, 0.0])
    r = np.array([1.0e4, 3.0e4, -2.0e4])
    a = accel_third_body(r, r_sun, MU_SUN)
    # independent: tidal expansion mu/d^3 (3 (u.r) u - r) to first order in r/d
    d = np.linalg.norm(r_sun)
    u = r_sun / d
    tidal = MU_SUN / d ** 3 * (3 * (u @ r) * u - r)
    np.testing.assert_allclose(a, tidal, rtol=1e-5, atol=1e-6 * np.linalg.norm(tidal))
    a_srp = accel_srp(r, r_sun, 1000.0, 1.4, 10.0, 4.5e-6)
    assert np.linalg.norm(a_srp) == pytest.approx(1.4 * 4.5e-6 * 10 / 1000 / 1.46 ** 2,
                                                  rel=1e-6)
    assert a_srp[0] < 0  # pushed away from the Sun (Sun on +x)


def test_five_mass_inertia_and_errors():
    sc = PointMassSpacecraft()
    assert sc.mass == 1000.0
    np.testing.assert_array_equal(sc.inertia, np.diag([2000.0, 16400.0, 17600.0]))
    with pytest.raises(InputError, match="centre of mass"):
        PointMassSpacecraft(offsets_B=np.array([[1.0, 0, 0], [0, 1.0, 0]]),
                            masses=np.array([1.0, 1.0]))


def test_gravity_gradient_torque_against_the_gradient_formulas():
    sc = PointMassSpacecraft()
    J = sc.inertia
    field = load_near15a()
    rng = np.random.default_rng(7)
    R_IA = asteroid_dcm(1234.0, EROS.omega, 0.0)
    C0 = np.zeros_like(field.C)
    C0[0, 0] = 1.0
    S0 = np.zeros_like(field.S)
    for _ in range(5):
        r_I = rng.normal(size=3)
        r_I *= 3.4e4 / np.linalg.norm(r_I)
        R_IB = dcm_from_mrp(rng.uniform(-0.5, 0.5, 3))
        # point mass: T = 3 mu / r^5 (r_B x J r_B), to first order in |d|/r (~2e-4)
        T = gravity_gradient_torque(r_I, R_IB, R_IA, sc.offsets_B, sc.masses, field.mu,
                                    field.radius, C0, S0, 0)
        r_B = R_IB @ r_I
        T_pm = 3 * field.mu / np.linalg.norm(r_I) ** 5 * np.cross(r_B, J @ r_B)
        np.testing.assert_allclose(T, T_pm, rtol=2e-3, atol=2e-3 * np.linalg.norm(T_pm))
        # full 15x15 field: T ~ sum m d x (G_B d), G_B the gravity Jacobian rotated into B
        T15 = gravity_gradient_torque(r_I, R_IB, R_IA, sc.offsets_B, sc.masses, field.mu,
                                      field.radius, field.C, field.S, 15)
        R_BA = R_IA @ R_IB.T
        G_B = R_BA.T @ sh_jacobian(R_IA @ r_I, field.mu, field.radius, field.C, field.S,
                                   0, 15) @ R_BA
        T_lin = sum(m * np.cross(d, G_B @ d) for d, m in zip(sc.offsets_B, sc.masses))
        # second order in |d|/r with the asymmetric masses: ~1e-3 of |T|
        np.testing.assert_allclose(T15, T_lin, rtol=5e-3, atol=5e-3 * np.linalg.norm(T_lin))
        assert np.linalg.norm(T15 - T) > 1e-3 * np.linalg.norm(T)  # the field matters


def test_shape_model_segments_and_landmarks(tmp_path):
    shape = EROS.shape
    assert shape.vertices.shape == (856, 3) and shape.faces.shape == (1708, 3)
    # Eros volume 2503 +- 25 km^3 (Thomas et al. 2002); the coarse model is within ~3%
    assert shape.volume / 1e9 == pytest.approx(2503.0, rel=0.03)
    rng = np.random.default_rng(8)
    for _ in range(30):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        assert shape.segment_blocked(5e4 * d, np.zeros(3))          # the centre is inside
        t = np.cross(d, rng.normal(size=3))
        t /= np.linalg.norm(t)
        assert not shape.segment_blocked(4e4 * d, 4e4 * d + 1e4 * t)  # far from the body
    pts, idx = shape.landmarks(50, seed=1)
    assert len(set(idx)) == 50
    n = shape.normals[idx]
    visible_from_above = [not shape.segment_blocked(p + 2e3 * nn, p, int(i))
                          for p, nn, i in zip(pts, n, idx)]
    assert np.mean(visible_from_above) > 0.8
    blocked_from_behind = [shape.segment_blocked(-3 * p, p, int(i)) for p, i in zip(pts, idx)]
    assert np.mean(blocked_from_behind) > 0.9
    bad = tmp_path / "p.tab"
    bad.write_text("v 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 0 1 2\nf 0 1 7\n")
    with pytest.raises(InputError, match=r"p\.tab line 6"):
        load_plate_model(bad)
