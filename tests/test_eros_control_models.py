"""Eros GNC models and guidance (thesis (6.29)-(6.34), (2.93), Table 6.1) against independent
computations: the Cartesian flow integrated by SciPy, the closed-form gravity-gradient torque,
a slow direct evaluation of the SH field, and the feed-forward fuel estimate of notes 6.4."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.gravity_sh import load_near15a
from proxops.astro.mee import mee_from_rv, rv_from_mee
from proxops.scenarios.eros.gnc_models import (
    TABLE_6_1_MASSES,
    Asteroid,
    gravity_rtn,
    gravity_torque,
    orbit_rates,
    point_mass_inertia,
)
from proxops.scenarios.eros.guidance import OrbitGuidance, feedforward_fuel

FIELD = load_near15a()
AST = Asteroid(FIELD.mu, FIELD.radius, 2.0 * np.pi / (5.27 * 3600.0))
F4 = FIELD.truncated(4)


def R_IA(t):
    a = AST.omega * t
    return np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


def test_inertia_of_table_6_1_is_the_thesis_inertia():
    np.testing.assert_allclose(point_mass_inertia(), np.diag([2000.0, 16400.0, 17600.0]))
    np.testing.assert_allclose(TABLE_6_1_MASSES[:, 3] @ TABLE_6_1_MASSES[:, :3], 0.0)


def test_mee_model_matches_the_cartesian_flow_in_the_rotating_field():
    mee0 = np.array([30e3, 0.02, -0.01, 0.4, 0.2, 0.7])
    u = np.array([2e-5, -1e-5, 3e-5])  # constant thrust in RTN

    def cart(t, y):
        r, v = y[:3], y[3:]
        R = R_IA(t)
        a = -FIELD.mu * r / np.linalg.norm(r) ** 3 + R.T @ F4.acceleration(R @ r, 2, 4)
        i = r / np.linalg.norm(r)
        k = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
        a += np.column_stack([i, np.cross(k, i), k]) @ u
        return np.concatenate([v, a])
    r0, v0 = rv_from_mee(mee0, FIELD.mu)
    T = 3000.0
    sc = solve_ivp(cart, (0, T), np.concatenate([r0, v0]), rtol=1e-12, atol=1e-9,
                   method="DOP853")
    sm = solve_ivp(lambda t, x: orbit_rates(np.array([t]), x[None], u[None], FIELD.mu,
                                            FIELD.radius, F4.C, F4.S, 4, AST.omega, 0.0)[0],
                   (0, T), mee0, rtol=1e-12, atol=1e-12, method="DOP853")
    mee_c = mee_from_rv(sc.y[:3, -1], sc.y[3:, -1], FIELD.mu)
    mee_m = sm.y[:, -1]
    np.testing.assert_allclose(mee_m[0], mee_c[0], rtol=1e-8)
    np.testing.assert_allclose(mee_m[1:5], mee_c[1:5], atol=1e-8)
    assert abs(np.angle(np.exp(1j * (mee_m[5] - mee_c[5])))) < 1e-8
    assert abs(mee_m[0] - mee0[0]) > 10.0  # the perturbation acted


def test_gravity_torque_point_mass_matches_the_closed_form_gradient_torque():
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        R_IB = q * np.sign(np.linalg.det(q))
        r_I = rng.normal(size=3)
        r_I *= 34e3 / np.linalg.norm(r_I)
        T = gravity_torque(R_IB, r_I, 0.0, TABLE_6_1_MASSES, FIELD.mu, FIELD.radius, F4.C,
                           F4.S, 0, AST.omega, 0.0)
        rb = R_IB @ r_I
        J = point_mass_inertia()
        Tc = 3 * FIELD.mu / np.linalg.norm(rb) ** 5 * np.cross(rb, J @ rb)  # first order
        np.testing.assert_allclose(T, Tc, atol=2e-3 * np.abs(Tc).max())


def test_gravity_torque_with_harmonics_matches_a_direct_sum():
    rng = np.random.default_rng(4)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R_IB = q * np.sign(np.linalg.det(q))
    r_I = np.array([20e3, 9e3, 5e3])
    t = 1234.0
    F2 = FIELD.truncated(2)
    T = gravity_torque(R_IB, r_I, t, TABLE_6_1_MASSES, FIELD.mu, FIELD.radius, F2.C, F2.S, 2,
                       AST.omega, 0.0)
    ref = np.zeros(3)
    for x, y, z, m in TABLE_6_1_MASSES:  # thesis (2.93), literally
        dr_B = np.array([x, y, z])
        rj = r_I + R_IB.T @ dr_B
        a = -FIELD.mu * rj / np.linalg.norm(rj) ** 3 + R_IA(t).T @ F2.acceleration(
            R_IA(t) @ rj, 2, 2)
        ref += m * np.cross(dr_B, R_IB @ a)
    np.testing.assert_allclose(T, ref, rtol=1e-6, atol=1e-12)


def test_orbit_guidance_is_consistent_with_the_gve():
    # (6.29)-(6.31): under ŭ the full model keeps p, f, g fixed and moves h, k, L like (6.30)
    g = OrbitGuidance(AST, 34e3, F4.C, F4.S, 4)
    t = np.linspace(500.0, 20000.0, 41)
    ref = g.reference(t, np.array([34e3, 0, 0, np.tan(np.radians(30)), 0.0, 0.3]))
    f = orbit_rates(ref.t, ref.x, ref.u, FIELD.mu, FIELD.radius, F4.C, F4.S, 4, AST.omega, 0.0)
    np.testing.assert_allclose(f, ref.xdot, atol=1e-15, rtol=1e-12)
    assert np.abs(ref.u[:, :2]).max() > 1e-5 and np.all(ref.u[:, 2] == 0.0)
    np.testing.assert_allclose(ref.x[:, :3], [[34e3, 0, 0]] * t.size)
    # RK4 trajectory agrees with SciPy on the same ODE
    sol = solve_ivp(lambda tt, x: orbit_rates(np.array([tt]), x[None],
                                              np.array([[*(-gravity_rtn(
                                                  tt, x, FIELD.mu, FIELD.radius, F4.C, F4.S,
                                                  4, AST.omega, 0.0)[:2]), 0.0]]),
                                              FIELD.mu, FIELD.radius, F4.C, F4.S, 4,
                                              AST.omega, 0.0)[0],
                    (t[0], t[-1]), ref.x[0], rtol=1e-12, atol=1e-12, method="DOP853")
    np.testing.assert_allclose(ref.x[-1, 3:], sol.y[3:, -1], atol=1e-8)


# notes ch. 6 Sec. 6.4: frozen-plane Keplerian circular orbit at 34 km, 14 days, 4x4 field
NOTES_FF_KG = {30: 1.390, 60: 1.069, 90: 1.111, 120: 1.068, 150: 1.390}


@pytest.mark.parametrize("inc", [30, 90])
def test_feedforward_fuel_on_the_frozen_plane_reproduces_notes(inc):
    n = np.sqrt(FIELD.mu / 34e3**3)
    h = np.tan(np.radians(inc) / 2)
    t = np.arange(0.0, 14 * 86400.0 + 1, 120.0)
    u = np.array([np.hypot(*gravity_rtn(ti, np.array([34e3, 0, 0, h, 0, n * ti]), FIELD.mu,
                                        FIELD.radius, F4.C, F4.S, 4, AST.omega, 0.0)[:2])
                  for ti in t])
    fuel = 1000.0 / (9.8066 * 2900.0) * 120.0 * (u.sum() - 0.5 * (u[0] + u[-1]))
    assert fuel == pytest.approx(NOTES_FF_KG[inc], rel=2e-3)


def test_feedforward_fuel_of_the_guidance_reference():
    # measured along the guidance's own (precessing) reference: 1.422 / 1.069 / 1.111 /
    # 1.064 / 1.396 kg; the 30 deg case is 2.3% above the frozen-plane estimate because the
    # node regresses by ~90 deg in 14 days (h: 0.268 -> 0.020)
    got = {i: feedforward_fuel(AST, 34e3, np.radians(i), F4.C, F4.S, 4, step=120.0)["fuel_kg"]
           for i in NOTES_FF_KG}
    for i, kg in got.items():
        assert kg == pytest.approx(NOTES_FF_KG[i], rel=0.03), i
    assert got[60] == pytest.approx(NOTES_FF_KG[60], rel=5e-3)
    assert got[90] == pytest.approx(NOTES_FF_KG[90], rel=5e-3)
    assert got[30] > got[60] and got[150] > got[120]  # the thesis's pattern (Table 6.5)
    # the Keplerian (non-learning) guidance has no feed-forward
    assert feedforward_fuel(AST, 34e3, 1.0, F4.C, F4.S, 0, days=1.0)["fuel_kg"] == 0.0


def test_attitude_jacobian_matches_complex_step_of_the_model():
    # the attitude MPC's Jacobian (central differences in σ, closed-form ω columns) against
    # an independent complex-step derivative of the same dynamics written here in numpy
    from proxops.astro.mrp import dcm_from_mrp
    from proxops.scenarios.eros.control import AttitudeMpc, MpcTuning
    from proxops.scenarios.eros.gnc_models import AttitudeNodes

    am = AttitudeMpc(AST, MpcTuning(), F4.C, F4.S, 2)
    rng = np.random.default_rng(3)
    K = 5
    t = np.linspace(0.0, 360.0, K)
    r = np.tile([34e3, 0.0, 0.0], (K, 1)) + rng.normal(0, 100.0, (K, 3))
    R_IO = np.array([dcm_from_mrp(rng.normal(0, 0.3, 3)) for _ in range(K)])
    w_O = np.tile([1e-6, 0.0, 1.0656e-4], (K, 1))
    am.set_nodes(AttitudeNodes(t, r, R_IO, w_O))
    x = np.concatenate([rng.normal(0, 0.05, (K, 3)), w_O + rng.normal(0, 1e-4, (K, 3))], 1)
    u = rng.normal(0, 1e-3, (K, 3))
    A, B, f = am._jac(t, x, u)
    J = am.J

    def omega_part(w):  # d/dω of [C(σ)(ω - R ω_O); J⁻¹(-ω x Jω + T + u)], complex-safe
        return np.linalg.solve(J, -np.cross(w, J @ w))

    for k in range(K):
        s = x[k, :3]
        s2 = s @ s
        Cs = ((1 - s2) * np.eye(3) + 2 * np.array([[0, -s[2], s[1]], [s[2], 0, -s[0]],
                                                   [-s[1], s[0], 0]]) + 2 * np.outer(s, s)) / 4
        np.testing.assert_allclose(A[k, :3, 3:], Cs, rtol=1e-12, atol=1e-15)
        for j in range(3):
            w = x[k, 3:].astype(complex)
            w[j] += 1e-30j
            np.testing.assert_allclose(A[k, 3:, 3 + j], omega_part(w).imag / 1e-30,
                                       rtol=1e-9, atol=1e-15)
        # σ columns against a central difference of the model with a different step
        for j in range(3):
            xp, xm = x[k].copy(), x[k].copy()
            xp[j] += 1e-5
            xm[j] -= 1e-5
            d = (am._f(t[k:k + 1], xp[None], u[k:k + 1])
                 - am._f(t[k:k + 1], xm[None], u[k:k + 1]))[0] / 2e-5
            np.testing.assert_allclose(A[k, :, j], d, rtol=1e-5, atol=1e-8 * np.abs(d).max())
    np.testing.assert_allclose(B[0, 3:], np.linalg.inv(J))
    np.testing.assert_array_equal(f, am._f(t, x, u))
