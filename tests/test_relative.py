"""Keplerian linear relative motion in true anomaly (thesis Sec. 2.5-2.7) and the hovering truth."""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.linalg import expm

from proxops import InputError
from proxops.astro.elements import Elements
from proxops.astro.frames import R_LVLH_TO_THESIS
from proxops.astro.relative import (
    LeaderOrbit,
    a_d_matrix,
    apply_impulse_d,
    b_d_input_matrix,
    b_d_matrix,
    d_to_state,
    drift_integral,
    from_scaled,
    phi_d,
    positions_from_d,
    propagate_d,
    state_to_d,
    th_matrix,
    to_scaled,
    w_inverse,
    w_matrix,
    ya_fundamental,
    ya_propagate,
    ya_stm,
)
from proxops.control.hcw import hcw_matrices
from proxops.sim.truth import HoverTruth, HoverTruthParameters

ECCS = [0.0, 0.004, 0.3, 0.7]


def _th_rhs(t, x, orbit, nu0):
    """Tschauner-Hempel equations in time (thesis eq. 2.31), leader anomaly from Kepler."""
    nu = orbit.nu_after(nu0, t)
    nd = orbit.nu_dot(nu)
    e = orbit.e
    ndd = -2.0 * orbit.k2**2 * e * np.sin(nu) * (1 + e * np.cos(nu)) ** 3
    mr3 = orbit.k2**2 * (1 + e * np.cos(nu)) ** 3  # mu / r^3
    px, py, pz, vx, vy, vz = x
    ax = ndd * pz + 2 * nd * vz + nd**2 * px - mr3 * px
    ay = -mr3 * py
    az = -ndd * px - 2 * nd * vx + nd**2 * pz + 2 * mr3 * pz
    return [vx, vy, vz, ax, ay, az]


# --- orbit -----------------------------------------------------------------------------------
def test_leader_orbit_constants_and_drift_integral():
    o = LeaderOrbit(7011e3, 0.004)
    assert o.k2 == pytest.approx(1.07550e-3, rel=1e-5)  # notes 6.4
    assert 2 * o.k2 * 25.0 == pytest.approx(5.377e-2, rel=1e-3)
    o = LeaderOrbit(8e6, 0.5)
    for nu0, nu1 in [(0.1, 2.0), (-1.0, 3.5), (0.3, 0.3 + 4 * np.pi + 1.0)]:
        ref = quad(lambda t: 1 / (1 + o.e * np.cos(t)) ** 2, nu0, nu1, limit=200)[0]
        assert o.drift_integral(nu0, nu1) == pytest.approx(ref, rel=1e-10)
    assert o.drift_integral(0.0, 2 * np.pi) == pytest.approx(2 * np.pi / (1 - 0.25) ** 1.5)
    assert o.time_of_flight(0.0, 2 * np.pi) == pytest.approx(o.period, rel=1e-12)
    assert o.nu_after(0.7, o.period) == pytest.approx(0.7 + 2 * np.pi, abs=1e-10)
    hp = LeaderOrbit.from_perigee_altitude(650e3, 0.2, r_e=6378.14e3)
    assert hp.a * (1 - hp.e) == pytest.approx(7028.14e3)


def test_leader_orbit_rejects_bad_input():
    with pytest.raises(InputError, match="e"):
        LeaderOrbit(7e6, 1.0)
    with pytest.raises(InputError, match="a"):
        LeaderOrbit(-7e6, 0.1)


# --- matrices ----------------------------------------------------------------------------------
@pytest.mark.parametrize("e", ECCS)
def test_w_inverse_and_determinant(e):
    for nu in np.linspace(-3, 9, 7):
        W = w_matrix(nu, e)
        assert np.allclose(W @ w_inverse(nu, e), np.eye(6), atol=1e-12)
        # thesis prints det W = 1 - e^2; the value is e^2 - 1 (notes 11.3)
        assert np.linalg.det(W) == pytest.approx(e * e - 1.0, abs=1e-12)


@pytest.mark.parametrize("e", ECCS)
def test_fundamental_matrix_solves_scaled_th(e):
    o = LeaderOrbit(7.2e6, e)
    h = 1e-6
    for nu in [0.2, 1.7, 4.0]:
        J = o.drift_integral(0.0, nu)
        dJ = h / (1 + e * np.cos(nu)) ** 2
        dPhi = (ya_fundamental(nu + h, e, J + dJ) - ya_fundamental(nu - h, e, J - dJ)) / (2 * h)
        assert np.allclose(dPhi, th_matrix(nu, e) @ ya_fundamental(nu, e, J), atol=1e-7)


@pytest.mark.parametrize("e", [0.0, 0.3, 0.7])
def test_ya_stm_matches_integrated_tschauner_hempel(e):
    o = LeaderOrbit(7.5e6, e)
    x0 = np.array([120.0, -30.0, 15.0, 0.02, 0.05, -0.03])
    nu0 = 0.4
    t1 = 1.3 * o.period
    sol = solve_ivp(_th_rhs, (0, t1), x0, args=(o, nu0), rtol=1e-11, atol=1e-9, method="DOP853")
    nu1 = o.nu_after(nu0, t1)
    assert nu1 > nu0 + 2 * np.pi  # more than one revolution: unwrapped anomaly and J
    x1 = ya_propagate(x0, nu0, nu1, o)
    assert np.allclose(x1[:3], sol.y[:3, -1], atol=1e-5)
    assert np.allclose(x1[3:], sol.y[3:, -1], atol=1e-8)


@pytest.mark.parametrize("e", ECCS)
def test_d_transition_and_a_d(e):
    o = LeaderOrbit(7.2e6, e)
    rng = np.random.default_rng(1)
    for _ in range(3):
        d0 = rng.normal(size=6) * [0.5, 20, 20, 100, 20, 20]
        nu0, nu1 = rng.uniform(-2, 2), rng.uniform(3, 12)
        # the d-transition agrees with the scaled YA STM
        xt0 = w_matrix(nu0, e) @ d0
        xt1 = ya_stm(nu1, nu0, o) @ xt0
        assert np.allclose(w_inverse(nu1, e) @ xt1, phi_d(nu1, nu0, o) @ d0, atol=1e-8)
        # A_D is the derivative of Phi_D (thesis eq. 2.44, restored)
        h = 1e-6
        dd = (propagate_d(d0, nu0, nu1 + h, o) - propagate_d(d0, nu0, nu1 - h, o)) / (2 * h)
        assert np.allclose(dd, a_d_matrix(nu1, e) @ propagate_d(d0, nu0, nu1, o), atol=1e-6)
    # one period of drift: d3 moves by 6 pi d0 / (1 - e^2)^1.5
    d = np.array([1.0, 0, 0, 0, 0, 0])
    assert propagate_d(d, 0.0, 2 * np.pi, o)[3] == pytest.approx(6 * np.pi / (1 - e * e) ** 1.5)


@pytest.mark.parametrize("e", ECCS)
def test_state_d_roundtrip_and_impulse_matrix(e):
    o = LeaderOrbit(7.0e6, e)
    x = np.array([80.0, 10.0, -12.0, 0.01, -0.02, 0.004])
    for nu in [0.0, 1.0, 3.0, 5.5]:
        d = state_to_d(x, nu, o)
        assert np.allclose(d_to_state(d, nu, o), x, atol=1e-10)
        assert np.allclose(from_scaled(to_scaled(x, nu, o), nu, o), x, atol=1e-12)
        dv = np.array([0.01, -0.02, 0.03])
        d_plus = state_to_d(x + np.r_[0, 0, 0, dv], nu, o)
        assert np.allclose(d_plus, apply_impulse_d(d, dv, nu, o), atol=1e-9)
        # notes 1.4 closed form of B_D
        c, s = np.cos(nu), np.sin(nu)
        rho = 1 + e * c
        M = np.array([[rho**2, 0, -e * s * rho], [-2 * c - e * (1 + c * c), 0, s * rho],
                      [-s * (2 + e * c), 0, 2 * e - c * rho], [e * s * (2 + e * c), 0,
                                                               e * c * rho - 2],
                      [0, -(e * e - 1) * s, 0], [0, (e * e - 1) * c, 0]])
        assert np.allclose(b_d_matrix(nu, o), M / (o.k2 * (e * e - 1) * rho), rtol=1e-12)
        # out-of-plane rows: thesis eq. (5.14)
        assert np.allclose(b_d_matrix(nu, o)[4:, 1], np.array([-s, c]) / (o.k2 * rho))
        assert np.allclose(b_d_input_matrix(nu, o), b_d_matrix(nu, o) / o.nu_dot(nu))


def test_positions_from_d_match_physical_state():
    o = LeaderOrbit(7.0e6, 0.4)
    d = np.array([0.0, 10.0, -5.0, 100.0, 8.0, 3.0])
    nus = np.linspace(0, 2 * np.pi, 13)
    P = positions_from_d(d, nus, o.e)
    for nu, p in zip(nus, P):
        assert np.allclose(d_to_state(d, nu, o)[:3], p, atol=1e-10)


def test_drift_integral_function_and_input_errors():
    assert drift_integral(0.0, 0.0, 1.0) == pytest.approx(1.0)
    o = LeaderOrbit(7e6, 0.1)
    with pytest.raises(InputError, match="state"):
        state_to_d(np.zeros(5), 0.0, o)
    with pytest.raises(InputError, match="nu"):
        b_d_matrix(np.nan, o)


# --- CW limit ----------------------------------------------------------------------------------
def test_cw_limit_matches_hcw_after_frame_change():
    o = LeaderOrbit(6.9e6, 0.0)
    n = o.mean_motion
    A, _ = hcw_matrices(n)  # paper LVLH: x radial out, y along-track, z normal
    R6 = np.kron(np.eye(2), R_LVLH_TO_THESIS)
    x0 = np.array([50.0, -20.0, 10.0, 0.03, 0.01, -0.02])  # thesis LVLH
    for t in [100.0, 1500.0, 7000.0, 20000.0]:
        x_hcw = R6 @ (expm(A * t) @ (R6.T @ x0))
        x_ya = ya_propagate(x0, 0.3, 0.3 + n * t, o)
        assert np.allclose(x_ya, x_hcw, rtol=1e-9, atol=1e-8)


# --- nonlinear two-body truth ------------------------------------------------------------
def _two_body_truth():
    return HoverTruth(HoverTruthParameters(use_j2=False, use_drag=False), rtol=1e-13)


def _ya_vs_truth(e, scale, t1):
    truth = _two_body_truth()
    o = LeaderOrbit(7.2e6, e, truth.params.mu)
    el = Elements(o.a, e, np.radians(98.0), 0.3, 0.5, 0.2)
    x0 = scale * np.array([100.0, 30.0, -20.0, 0.0, 0.0, 0.0])
    x0[3:] = scale * o.k2 * np.array([40.0, 20.0, 30.0])  # velocities ~ n * position
    y0 = truth.initial_state(el, x0)
    y1 = truth.propagate(0.0, y0, t1)
    x_true = truth.relative_state(y1)
    x_lin = ya_propagate(x0, 0.2, o.nu_after(0.2, t1), o)
    return np.linalg.norm(x_true[:3] - x_lin[:3]), np.linalg.norm(x0[:3])


@pytest.mark.parametrize("e", [0.0, 0.3])
def test_ya_error_against_two_body_is_quadratic_in_separation(e):
    t1 = 1.5 * LeaderOrbit(7.2e6, e).period
    errs = []
    for scale in [1.0, 2.0, 4.0]:
        err, sep = _ya_vs_truth(e, scale, t1)
        errs.append(err)
        assert err < 1e-4 * sep**2  # second-order error: ~0.3-0.5 m at 100 m, 1.5 orbits
    ratios = np.array(errs[1:]) / np.array(errs[:-1])
    assert np.all(np.abs(ratios - 4.0) < 0.3), ratios


@pytest.mark.parametrize("e", [0.0, 0.4])
def test_d_is_constant_for_periodic_orbit_under_two_body(e):
    truth = _two_body_truth()
    o = LeaderOrbit(7.0e6 / (1 - e), e, truth.params.mu)  # perigee radius 7000 km
    el = Elements(o.a, e, 1.0, 0.2, 0.1, 0.0)
    d = np.array([0.0, 10.0, -8.0, 100.0, 15.0, -5.0])
    y = truth.initial_state(el, d_to_state(d, 0.0, o))
    t = 0.0
    for k in range(1, 9):
        t1 = o.time_of_flight(0.0, k * np.pi / 4)
        y = truth.propagate(t, y, t1)
        t = t1
        orb, nu = truth.leader_orbit(y)
        assert orb.e == pytest.approx(e, abs=1e-9)
        if e == 0.0:
            nu = k * np.pi / 4  # circular: the osculating anomaly is an argument of latitude
        d_k = state_to_d(truth.relative_state(y), nu, o)
        assert np.allclose(d_k, d, atol=0.1), (k, d_k - d)  # second-order drift only (~3 cm)


def test_truth_impulse_and_frame_conversions():
    truth = HoverTruth()
    o = LeaderOrbit.from_perigee_altitude(650e3, 0.004, r_e=truth.params.r_earth,
                                          mu=truth.params.mu)
    el = Elements(o.a, o.e, np.radians(98.0), 0.0, 0.0, 0.0)
    x0 = np.array([400.0, 300.0, -40.0, 0.0, 0.0, 0.0])  # thesis Sec. 5.6.1
    y0 = truth.initial_state(el, x0)
    assert np.allclose(truth.relative_state(y0), x0, atol=1e-9)
    dv = np.array([0.01, -0.02, 0.005])
    y1 = truth.apply_impulse(y0, dv)
    assert np.allclose(truth.relative_state(y1) - x0, np.r_[0, 0, 0, dv], atol=1e-12)
    # a J2 + drag orbit: the relative motion departs from the Keplerian prediction
    t1 = o.period
    y2 = truth.propagate(0.0, y0, t1)
    x_lin = ya_propagate(x0, 0.0, 2 * np.pi, o)
    err = np.linalg.norm(truth.relative_state(y2)[:3] - x_lin[:3])
    assert 0.1 < err < 200.0
    with pytest.raises(InputError, match="t1"):
        truth.propagate(10.0, y0, 0.0)
