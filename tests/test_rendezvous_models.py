"""Rendezvous models: YA physical-time STM, attitude flatness, thrusters, truth (thesis ch. 3).

Every check is against an independent computation: SciPy integration of the Tschauner-Hempel
equations (2.31), SciPy integration of the attitude under the wheel torque the flatness map
gives, finite differences of the B-spline basis.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.mrp import dcm_from_mrp, mrp_kinematics_matrix
from proxops.astro.reaction_wheels import (
    wheel_momentum_point,
    wheel_momentum_rows,
    wheel_torque_point,
    wheel_torque_rows,
)
from proxops.astro.relative.orbit import LeaderOrbit
from proxops.astro.relative.yamanaka import ya_time_stm
from proxops.astro.thrusters import ThrusterArray, misalignment_dcm
from proxops.numerics.bspline import ClampedBSpline
from proxops.validation import InputError

MU = 398600.4e9


def _th_rhs(orbit: LeaderOrbit, nu0: float):
    """Linear Tschauner-Hempel (2.31) in thesis LVLH with the anomaly integrated alongside."""
    mu, p, e = orbit.mu, orbit.p, orbit.e

    def f(t, y):
        x, yy, z, vx, vy, vz, nu = y
        rho = 1.0 + e * math.cos(nu)
        nd = orbit.k2 * rho**2
        ndd = -2.0 * orbit.k2**2 * e * math.sin(nu) * rho**3
        r = p / rho
        k = mu / r**3
        return [vx, vy, vz,
                ndd * z + 2 * nd * vz + nd**2 * x - k * x,
                -k * yy,
                -ndd * x - 2 * nd * vx + nd**2 * z + 2 * k * z,
                nd]
    return f


@pytest.mark.parametrize("e, nu0, dt", [(0.5, math.pi, 800.0), (0.1, math.pi / 4, 900.0)])
def test_ya_time_stm_matches_integrated_tschauner_hempel(e, nu0, dt):
    orbit = LeaderOrbit.from_perigee_altitude(500e3, e, r_e=6378e3, mu=MU)
    x0 = np.array([350.0, 200.0, -200.0, 1.0, 1.0, -1.0])
    sol = solve_ivp(_th_rhs(orbit, nu0), (0.0, dt), [*x0, nu0], method="DOP853", rtol=1e-12,
                    atol=1e-12)
    x_ref = sol.y[:6, -1]
    x = ya_time_stm(dt, 0.0, nu0, orbit) @ x0
    assert np.allclose(x, x_ref, rtol=1e-8, atol=1e-7)


def _smooth_spline():
    sp = ClampedBSpline(np.linspace(0.0, 300.0, 7), 5)
    rng = np.random.default_rng(3)
    c = np.zeros((sp.n_coeffs, 3))
    c[3:-3] = 0.3 * rng.standard_normal((sp.n_coeffs - 6, 3))
    c[-3:] = [0.1, -0.3, 0.2]
    return sp, c


def test_flatness_torque_reproduces_the_spline_attitude_when_integrated():
    """Integrate (2.90) + (2.97) with the torque of (3.13): sigma(t) follows the spline and
    ``H_tot - J omega`` of the integrated rate equals (3.14). (The integrated wheel momentum
    itself differs from (3.14) by the integral of ``omega x H_tot``: the thesis's constant
    body-frame H_tot makes (3.13) not exactly the derivative of (3.14), notes pitfall 14.5.)"""
    sp, c = _smooth_spline()
    J = np.array([[40.0, -3.0, -0.5], [-3.0, 28.0, -1.0], [-0.5, -1.0, 45.0]])
    orbit = LeaderOrbit.from_perigee_altitude(400e3, 0.5, r_e=6378e3, mu=MU)
    nu0 = 2.0

    def nu_at(t):
        return orbit.true_anomaly(orbit.mean_anomaly(nu0) + orbit.mean_motion * t)

    def w_li(t):
        nu = nu_at(t)
        rho = 1 + orbit.e * math.cos(nu)
        return (np.array([0.0, -orbit.k2 * rho**2, 0.0]),
                np.array([0.0, 2 * orbit.k2**2 * orbit.e * math.sin(nu) * rho**3, 0.0]))

    w0, _ = w_li(0.0)
    h_tot = J @ (dcm_from_mrp(c[0]) @ w0)  # wheels at rest, omega_B/L = 0 at t0

    def torque(t):
        s, sd, sdd = (sp.evaluate(c, t, m)[0] for m in range(3))
        w, wd = w_li(t)
        return wheel_torque_rows(s, sd, sdd, w, wd, J, h_tot)[0]

    def rhs(t, y):  # independent attitude model: thesis (2.90), (2.97) with constant H_tot
        s, om = y[0:3], y[3:6]
        w, _ = w_li(t)
        u = torque(t)
        C = mrp_kinematics_matrix(s)
        return np.concatenate([C @ (om - dcm_from_mrp(s) @ w),
                               -np.linalg.solve(J, u + np.cross(om, h_tot)), u])

    y0 = np.concatenate([c[0], dcm_from_mrp(c[0]) @ w0, np.zeros(3)])
    ts = np.linspace(0.0, 300.0, 13)
    sol = solve_ivp(rhs, (0, 300.0), y0, t_eval=ts, method="DOP853", rtol=1e-11, atol=1e-13)
    sig = sp.evaluate(c, ts)
    assert np.abs(sol.y[0:3].T - sig).max() < 1e-8
    w = np.array([w_li(t)[0] for t in ts])
    H = wheel_momentum_rows(sig, sp.evaluate(c, ts, 1), w, J, h_tot)
    H_int = h_tot[None, :] - sol.y[3:6].T @ J.T
    assert np.abs(H_int - H).max() < 1e-8 * max(1.0, np.abs(H).max())
    # the compiled single-instant versions agree with the vectorized ones
    t = 123.0
    s, sd, sdd = (sp.evaluate(c, t, m)[0] for m in range(3))
    ww, wd = w_li(t)
    assert np.allclose(wheel_torque_point(s, sd, sdd, ww, wd, J, h_tot), torque(t), atol=1e-14)
    assert np.allclose(wheel_momentum_point(s, sd, ww, J, h_tot),
                       wheel_momentum_rows(s, sd, ww, J, h_tot)[0], atol=1e-14)


def test_printed_torque_formula_is_wrong():
    """The corrected (3.13) differs from the printed one (-J^-1 instead of -J): the test above
    would catch the printed form, so make sure the two really differ on this case."""
    sp, c = _smooth_spline()
    J = np.diag([31e3, 31e3, 5e3])
    s, sd, sdd = (sp.evaluate(c, 100.0, m) for m in range(3))
    w = np.array([[0.0, -1e-3, 0.0]])
    good = wheel_torque_rows(s, sd, sdd, w, 0 * w, J, np.zeros(3))
    bad = wheel_torque_rows(s, sd, sdd, w, 0 * w, np.linalg.inv(J), np.zeros(3))
    assert np.abs(good - bad).max() > 1e-3 * np.abs(good).max()


def test_quintic_basis_derivatives_against_finite_differences():
    sp = ClampedBSpline(np.arange(21) * 45.0, 5)
    assert sp.n_coeffs == 25 and sp.knots.size == 31  # notes ch. 3 Sec. 6.1
    t = np.linspace(1.0, 899.0, 37)
    h = 1e-3
    for nu in (1, 2):
        fd = (sp.basis(t + h, nu - 1) - sp.basis(t - h, nu - 1)) / (2 * h)
        assert np.abs(sp.basis(t, nu) - fd).max() < 1e-7 * max(1.0, np.abs(fd).max())
    assert np.allclose(sp.basis(t).sum(axis=1), 1.0)


def test_thruster_array_validation_and_misalignment():
    with pytest.raises(InputError, match=r"thrusters.directions\[1\]"):
        ThrusterArray(np.array([[1.0, 0, 0], [0.5, 0, 0]]), np.ones(2))
    with pytest.raises(InputError, match="dv_max"):
        ThrusterArray(np.array([[1.0, 0, 0]]), np.array([0.0]))
    cargo = ThrusterArray(np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1],
                                    [0, 0, -1]], float), np.ones(6))
    assert cargo.spans_space()
    assert not ThrusterArray(np.array([[0, 0, -1.0], [-1.0, 0, 0]]), [0.5, 0.5]).spans_space()
    # the fewest that can: 4 directions with the origin strictly inside their hull (the
    # three axes and the opposite diagonal); 5 directions in the half-space x >= 0 cannot
    d = -np.ones(3) / np.sqrt(3.0)
    assert ThrusterArray(np.vstack([np.eye(3), d]), np.ones(4)).spans_space()
    half = np.array([[1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    assert not ThrusterArray(half, np.ones(5)).spans_space()
    # the presets: the cargo pushes every way at a fixed attitude, the lightweight does not
    from proxops.scenarios.rendezvous import load_scenario

    assert load_scenario(preset="cargo").problem.vehicle.thrusters.spans_space()
    assert not load_scenario(preset="lightweight").problem.vehicle.thrusters.spans_space()
    R = misalignment_dcm(np.radians([1.0, -2.0, 0.5]))
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-14) and abs(np.linalg.det(R) - 1) < 1e-14
    # small-angle agreement with the 3-2-1 product (notes 11.3)
    a = np.radians([1.0, 1.0, 1.0])
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    assert np.abs(misalignment_dcm(a) - (np.eye(3) + K)).max() < 5e-4


def _truth_slew(h_max: float, rate: tuple = (0.002, -0.003, 0.001),
                acc: tuple = (1e-5, 2e-5, -1e-5)):
    """Cargo-sized truth (J = diag(31, 31, 5) t m^2, |H_tot| = 33 N m s) slewing along one
    commanded quintic piece for 300 s; the states at 31 instants and the command."""
    from proxops.astro.elements import Elements
    from proxops.sim.truth.rendezvous import RendezvousTruth

    J = np.diag([31e3, 31e3, 5e3])
    h_tot = np.array([0.0, -33.3649, 0.0])
    truth = RendezvousTruth(J, h_tot, [h_max] * 3, [1e3] * 3, MU)
    el = Elements(7753.333e3, 0.1, 0.0, 0.0, 0.0, math.pi / 4)
    y = truth.initial_state(el, [400.0, -250.0, -200.0, 1.0, 1.0, -1.0], np.zeros(3))
    taylor = np.zeros((6, 3))
    taylor[1] = rate  # MRP rate ~ 3e-3 1/s: |omega| ~ 0.01 rad/s
    taylor[2] = acc
    cmd = truth.command(0.0, taylor)
    # the truth starts at rest relative to LVLH; the command starts with a rate, so give
    # the truth that rate (its wheels hold H_tot - J omega, (3.14))
    nu_dot = np.linalg.norm(np.cross(y[0:3], y[3:6])) / (y[0:3] @ y[0:3])
    w = np.linalg.solve(mrp_kinematics_matrix(np.zeros(3)), taylor[1]) + np.array(
        [0.0, -nu_dot, 0.0])
    y[15:18], y[18:21] = w, h_tot - J @ w
    ts = np.linspace(0.0, 300.0, 31)
    ys = [y]
    for t0, t1 in itertools.pairwise(ts):
        ys.append(truth.propagate(t0, ys[-1], t1, cmd))
    return J, h_tot, taylor, ts, np.array(ys)


def test_truth_wheel_momentum_is_the_planners_momentum_3_14():
    """Unsaturated, the truth follows the commanded attitude and its wheel momentum state is
    the planner's (3.14) ``H_tot - J omega`` of the commanded ``(sigma, sigma_dot)`` (the
    quantity the NLP and the QP limit), not the integral of the torque alone, which drifts
    from it by ``-int omega x H_tot`` (here ~1e2 N m s; notes pitfall 14.5)."""
    J, h_tot, a, ts, ys = _truth_slew(1e6)
    for t, y in zip(ts, ys, strict=True):
        s = sum(a[m] * t**m for m in range(6))
        sd = sum(m * a[m] * t ** (m - 1) for m in range(1, 6))
        nu_dot = np.linalg.norm(np.cross(y[0:3], y[3:6])) / (y[0:3] @ y[0:3])
        h_plan = wheel_momentum_point(s, sd, np.array([0.0, -nu_dot, 0.0]), J, h_tot)
        assert np.abs(y[12:15] - s).max() < 1e-7
        assert np.abs(y[18:21] - h_plan).max() < 1e-5 * np.abs(h_plan).max()
    # the drift the old model (dH/dt = u) accumulated: int omega x H_tot dt, trapezoidal
    g = np.array([np.cross(y[15:18], h_tot) for y in ys])
    drift = np.abs(np.trapezoid(g, ts, axis=0)).max()
    assert drift > 10.0  # so the check above discriminates the two models


def test_truth_saturates_on_the_planners_momentum_and_holds_it():
    """The momentum limit acts on (3.14): with a cap at half the unsaturated peak (a slew
    spun up from rest), the wheels reach the cap and stay on it."""
    spin_up = {"rate": (0.0, 0.0, 0.0), "acc": (2e-5, -3e-5, 1e-5)}
    ys = _truth_slew(1e6, **spin_up)[-1]
    h_cap = 0.5 * np.abs(ys[:, 18:21]).max()
    assert np.abs(ys[0, 18:21]).max() < 0.1 * h_cap
    J, h_tot, _, _, ys = _truth_slew(h_cap, **spin_up)
    assert np.abs(ys[:, 18:21]).max() <= h_cap * (1 + 1e-6)
    assert np.abs(ys[:, 18:21]).max() >= h_cap * (1 - 1e-3)  # the limit was reached
    # the state is still (3.14) of the truth's own rate
    for y in ys:
        assert np.abs(y[18:21] - (h_tot - J @ y[15:18])).max() < 1e-6 * h_cap


@pytest.mark.parametrize("e, nu0", [(0.5, math.pi), (0.1, 0.7)])
def test_relative_acceleration_is_the_second_derivative_of_the_ya_motion(e, nu0):
    """``relative_acceleration_matrix(nu) x(t)`` is ``rho''(t)`` of the YA motion: the central
    second difference of the STM propagation (itself checked against the integrated
    Tschauner-Hempel equations above), at 5 times along an 800 s arc."""
    from proxops.astro.relative.yamanaka import relative_acceleration_matrix

    orbit = LeaderOrbit.from_perigee_altitude(500e3, e, r_e=6378e3, mu=MU)
    x0 = np.array([350.0, 200.0, -200.0, 1.0, 1.0, -1.0])
    h = 0.5
    for t in np.linspace(100.0, 800.0, 5):
        X = [ya_time_stm(tt, 0.0, nu0, orbit) @ x0 for tt in (t - h, t, t + h)]
        fd = (X[0][:3] - 2.0 * X[1][:3] + X[2][:3]) / h**2
        acc = relative_acceleration_matrix(orbit.nu_after(nu0, t), orbit)[0] @ X[1]
        assert np.allclose(acc, fd, rtol=1e-5, atol=1e-9 * np.abs(fd).max()), (t, acc, fd)
