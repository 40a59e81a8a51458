"""Eros orbit (27) and attitude (14) UKFs: the compiled fused steps against the generic UKF,
the pixel model against the camera, MRP shadow handling, and a short closed loop whose
errors and residuals must match the sensor noise."""

import numpy as np
import pytest

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_from_dcm, mrp_shadow, mrp_switch
from proxops.astro.smallbody import ErosModel, PointMassSpacecraft, asteroid_dcm
from proxops.astro.smallbody.spacecraft import gravity_gradient_torque
from proxops.estimation.eros_filters import (
    AttitudeFilter,
    FilterTuning,
    OrbitFilter,
    f_att_batch,
    g_orb_batch,
    sync_gravity,
)
from proxops.estimation.sensors import DEG_PER_H, R_B_TO_C, Camera, Gyro, StarTracker
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.navigation import simulate_navigation
from proxops.validation import InputError

EROS = ErosModel()
MU, RE, WA = EROS.mu, EROS.gravity.radius, EROS.omega
MEE0 = np.array([34e3, 1e-3, -2e-3, 1.0, 0.01, 0.3])


def _orbit_filter():
    # the thesis's 27-state filter with its forward-Euler process (the default until session
    # 13): the compiled and the generic step run the same arithmetic, so they agree to 1e-10
    # (the RK4 default's fused kernel to 1e-6 sigma: tests/test_eros_orbit_process.py)
    f = OrbitFilter(MEE0, MU, RE, WA, 0.0, FilterTuning(orbit_process="euler"))
    f.ukf.x[6:] = np.random.default_rng(0).normal(scale=0.02, size=21)
    return f


def test_orbit_state_layout_and_compiled_step_equal_generic():
    a, b = _orbit_filter(), _orbit_filter()
    assert a.n == 27
    r, v = rv_from_mee(MEE0, MU)
    R_IA = asteroid_dcm(36.0, WA, 0.0)
    lmk = R_IA @ (0.6 * r) + np.array([[0, 0, 0], [500.0, 0, 0], [0, -700.0, 300.0]])
    s_bi = mrp_from_dcm(rtn_dcm(r, v))
    z = g_orb_batch(a.x[None, :], 36.0, lmk, s_bi, 0.3, 75.8e-6, MU, WA, 0.0, 0.5)[0] + 1.0
    u = np.array([1e-6, -2e-6, 0.0])
    nu = a.step(0.0, 36.0, u, z, lmk, s_bi)
    b.predict(0.0, 36.0, u)
    b.update(36.0, z, lmk, s_bi)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(a.P, b.P, rtol=1e-7, atol=1e-14 * np.abs(b.P).max())
    np.testing.assert_allclose(nu, b.ukf.innovation, rtol=1e-8, atol=1e-9)
    with pytest.raises(InputError, match="finite"):
        a.step(36.0, 36.0, u, np.full(9, np.nan), lmk, s_bi)


def test_pixel_model_matches_the_camera():
    r, v = rv_from_mee(MEE0, MU)
    R_IA = asteroid_dcm(100.0, WA, 0.0)
    s_bi = mrp_from_dcm(rtn_dcm(r, v))
    lmk = np.array([R_IA @ (0.5 * r) + [300.0, -200.0, 100.0]])
    x = np.zeros(27)
    x[:6] = MEE0
    z = g_orb_batch(x[None, :], 100.0, lmk, s_bi, 0.3, 75.8e-6, MU, WA, 0.0, 0.0)[0]
    rho_I = r - R_IA.T @ lmk[0]
    pix = Camera().project((R_B_TO_C @ dcm_from_mrp(s_bi) @ rho_I)[None, :])[0]
    np.testing.assert_allclose(z[:2], pix, rtol=1e-12)
    assert z[2] == pytest.approx(np.linalg.norm(rho_I), rel=1e-14)


def test_attitude_step_and_shadow_set():
    sc = PointMassSpacecraft()
    r = rv_from_mee(MEE0, MU)[0]
    args = (sc.inertia, sc.offsets_B, sc.masses, MU, RE, WA, 0.0)
    s0 = np.array([0.5, -0.6, 0.62])                       # |s| ~ 1.0: near the switch
    w0 = np.array([1e-5, -2e-5, 1.1e-4])
    a, b = AttitudeFilter(s0, w0, *args), AttitudeFilter(s0, w0, *args)
    zs, zg = s0 + 1e-6, w0 + 2e-5
    a.step(0.0, 3.6, r, np.zeros(3), zs, zg)
    b.predict(0.0, 3.6, r, np.zeros(3))
    b.update(zs, zg)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(a.P, b.P, rtol=1e-6, atol=1e-12 * np.abs(b.P).max())
    # the star tracker reporting the shadow set of the same attitude changes nothing
    c = AttitudeFilter(s0, w0, *args)
    c.step(0.0, 3.6, r, np.zeros(3), mrp_shadow(zs), zg)
    np.testing.assert_allclose(dcm_from_mrp(c.x[:3]), dcm_from_mrp(a.x[:3]), atol=1e-12)
    # a state past |s| = 1 is switched with its covariance (same attitude, |s| <= 1)
    d = AttitudeFilter(mrp_shadow(s0 * 0.9), w0, *args)
    R0 = dcm_from_mrp(d.x[:3])
    d.step(0.0, 1e-3, r, np.zeros(3), d.x[:3].copy(), w0)
    assert np.linalg.norm(d.x[:3]) <= 1.0
    np.testing.assert_allclose(dcm_from_mrp(d.x[:3]), R0, atol=1e-5)
    assert np.all(np.linalg.eigvalsh(d.P) > 0)


def test_short_closed_loop_navigation():
    run = simulate_navigation(NavigationConfig(days=0.05, seed=3))
    err = np.linalg.norm(run.pos_err_rtn, axis=1)
    assert run.n_landmarks.mean() > 2.5
    assert err[len(err) // 2:].mean() < 15.0                # 20 m initial error shrinks
    assert np.degrees(np.abs(run.att_err)).max() < 0.05
    pix = run.orb_residuals["pixel"]
    # innovations: noise 0.5 px + floor (1/12 px^2) and 5 m plus the prior spread
    assert 0.5 < pix.std() < 1.5
    assert 4.0 < run.orb_residuals["range"].std() < 8.0
    star = run.att_residuals[:, :3]
    assert 0.7 * 7.0e-6 < star.std() < 2.0 * 7.0e-6
    # in the noise MRP's units (divided by 1 + |sigma|^2, tests/test_eros_star_noise.py):
    # the sensor's 7.0e-6 plus the prior's spread
    scaled = star / run.star_scale[:, None]
    assert 0.95 * 7.0e-6 < scaled.std() < 1.15 * 7.0e-6


def _spin_bias_run(mode: str, steps: int = 6000):
    """Attitude UKF on a torque-free spin about the body z axis (a principal axis, so the
    rate is constant), far from any gravity, with the Table 6.2 star tracker and gyro; returns
    the bias error and the filter's bias 1-sigma [deg/h] after ``steps`` x 3.6 s."""
    sc = PointMassSpacecraft()
    w = 1.06e-4

    def sig(t):
        return mrp_switch(np.array([0.0, 0.0, np.tan(w * t / 4)]))

    rng = np.random.default_rng(5)
    star, gyro = StarTracker(rng=np.random.default_rng(6)), Gyro(rng=np.random.default_rng(7))
    f = AttitudeFilter(sig(0.0) + 1e-5, np.array([0, 0, w]) + 1e-6 * rng.standard_normal(3),
                       sc.inertia, sc.offsets_B, sc.masses, MU, RE, WA, 0.0,
                       FilterTuning(adapt_attitude=mode))
    r_far = np.array([1e12, 0.0, 0.0])
    for k in range(steps):
        f.step(k * 3.6, 3.6, r_far, np.zeros(3), star.measure(sig((k + 1) * 3.6)),
               gyro.measure(np.array([0.0, 0.0, w])))
    err = (f.x[11:14] - gyro.bias) / DEG_PER_H
    sd = np.sqrt(np.diag(f.P)[11:14]) / DEG_PER_H
    return err, sd, f


def test_attitude_filter_bias_reaches_the_gyro_averaging_bound():
    """With a constant rate the star tracker fixes the rate to ~1e-5 deg/h in 6 h, so the
    bias is the mean gyro reading minus the rate: its error bound is sigma_gyro / sqrt(N)
    (N = 6000 samples: 6.5e-4 deg/h). The default filter (process noise adapted on MRP and
    rate only) must reach it; the thesis's literal Algorithm 4 (``adapt_attitude='all'``)
    learns a process noise on the constant bias from its own corrections and stays ~8x above
    it (the random walk behind the 14-day run's bias error and divergence, docs/RESULTS.md)."""
    n = 6000
    bound = 0.05 / np.sqrt(n)                         # deg/h, independent of the filter
    err, sd, f = _spin_bias_run("dynamics", n)
    assert np.all(sd < 1.3 * bound) and np.all(sd > 0.8 * bound)
    assert np.all(np.abs(err) < 4.0 * bound)
    assert np.all(f.ukf.Q[11:14, :] == 0.0)           # the bias keeps its zero process noise
    err_all, sd_all, _ = _spin_bias_run("all", n)
    assert np.all(sd_all > 4.0 * bound)
    assert np.linalg.norm(err_all) > 4.0 * np.linalg.norm(err)


def test_known_field_torque_and_orbit_to_attitude_covariance_sync():
    """The attitude process with a known degree-3/4 field equals one forward-Euler step of
    Euler's equation with the full 4x4 five-mass torque computed directly; orb_to_att_cov
    hands over the degree-2 means and covariance block and keeps P positive definite."""
    sc = PointMassSpacecraft()
    r = rv_from_mee(MEE0, MU)[0]
    s0, w0 = np.array([0.1, -0.2, 0.3]), np.array([1e-5, -2e-5, 1.1e-4])
    att = AttitudeFilter(s0, w0, sc.inertia, sc.offsets_B, sc.masses, MU, RE, WA, 0.0)
    g = EROS.gravity
    att.ukf.x[6:11] = [g.C[2, 0], g.C[2, 1], g.C[2, 2], g.S[2, 1], g.S[2, 2]]
    C4, S4 = g.C[:5, :5].copy(), g.S[:5, :5].copy()
    att.set_known_field(C4, S4)
    t, dt = 500.0, 3.6
    y = f_att_batch(att.x[None, :], t, dt, r, np.zeros(3), att.J, att.J_inv, att.offsets,
                    att.masses, MU, RE, WA, 0.0, att.C_known, att.S_known)[0]
    C_full = C4.copy()
    C_full[0, 0] = 1.0
    T = gravity_gradient_torque(r, dcm_from_mrp(s0), asteroid_dcm(t, WA, 0.0), sc.offsets_B,
                                sc.masses, MU, RE, C_full, S4, 4)
    w1 = w0 + dt * np.linalg.solve(sc.inertia, T - np.cross(w0, sc.inertia @ w0))
    np.testing.assert_allclose(y[3:6], w1, rtol=1e-12, atol=1e-20)
    att.set_known_field(None, None)                 # back to degree 2: a different torque
    y2 = f_att_batch(att.x[None, :], t, dt, r, np.zeros(3), att.J, att.J_inv, att.offsets,
                     att.masses, MU, RE, WA, 0.0, att.C_known, att.S_known)[0]
    assert np.abs(y2[3:6] - w1).max() > 1e-3 * np.abs(w1 - w0).max()
    with pytest.raises(InputError, match="square"):
        att.set_known_field(np.zeros((2, 2)), np.zeros((2, 2)))
    orb = _orbit_filter()
    sync_gravity(orb, att, "orb_to_att_cov")
    nc = orb.cidx.shape[0]
    oi, ai = [6, 7, 8, 6 + nc, 7 + nc], [6, 7, 8, 9, 10]
    np.testing.assert_array_equal(att.x[ai], orb.x[oi])
    np.testing.assert_array_equal(att.P[np.ix_(ai, ai)], orb.P[np.ix_(oi, oi)])
    assert np.all(att.P[np.ix_(ai, [0, 1, 2, 3, 4, 5, 11, 12, 13])] == 0.0)
    assert np.linalg.eigvalsh(att.P).min() > 0
    with pytest.raises(InputError, match="sync"):
        sync_gravity(orb, att, "both")


@pytest.mark.parametrize("extrapolate", [True, False])
def test_attitude_filter_gets_the_position_at_its_step(monkeypatch, extrapolate):
    """The attitude filter's torque model is evaluated at each 3.6 s step's start: with
    ``position_extrapolation`` the position it gets is within the orbit filter's error of the
    truth there; held for the 36 s block it lags by up to 9 x 3.6 s x 3.6 m/s ~ 117 m."""
    import proxops.scenarios.eros.navigation as nav

    truth_at, given = {}, []

    class Truth(nav.ErosTruth):
        def step(self, t0, y0, t1, u, T):
            truth_at[round(t0, 6)] = np.array(y0[0:3])
            return super().step(t0, y0, t1, u, T)

    class Att(nav.AttitudeFilter):
        def step(self, t0, dt, r_I, *a):
            given.append((round(t0, 6), np.array(r_I)))
            return super().step(t0, dt, r_I, *a)

    monkeypatch.setattr(nav, "ErosTruth", Truth)
    monkeypatch.setattr(nav, "AttitudeFilter", Att)
    nav.simulate_navigation(NavigationConfig(days=0.01, seed=3, initial_position_error_m=5.0,
                                             position_extrapolation=extrapolate))
    err = np.array([np.linalg.norm(r - truth_at[t]) for t, r in given])
    if extrapolate:
        assert err.max() < 30.0
    else:
        assert err.max() > 80.0
