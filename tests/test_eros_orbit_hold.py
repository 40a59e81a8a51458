"""The navigation-only scenario's orbit hold (``NavigationConfig.orbit_control = "hold"``).

:func:`orbit_hold_feedback` is checked against an independent computation: a SciPy DOP853
integration of the point-mass orbit under the feedback and a constant RTN disturbance, whose
settled radius and angular momentum must match the linearized steady state derived by hand
(below), while the same orbit without the feedback keeps its initial eccentricity."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.mee import rtn_dcm
from proxops.cli import main
from proxops.scenarios.eros import NavigationConfig
from proxops.scenarios.eros.navigation import orbit_hold_feedback
from proxops.validation import InputError

MU = 4.46275472004e5  # Eros, m^3/s^2 (NEAR15A label)
A = 34e3
PERIOD, ZETA = 7200.0, 0.9
D_RTN = np.array([3e-7, -2e-7, 1e-7])  # constant disturbance [m/s^2] in RTN


def _fly(feedback: bool, days: float = 0.6):
    def f(_t, y):
        r, v = y[:3], y[3:]
        R = rtn_dcm(r, v)  # rows R, T, N in the inertial frame
        u = orbit_hold_feedback(r, v, MU, A, PERIOD, ZETA) if feedback else np.zeros(3)
        return np.concatenate([v, -MU * r / np.linalg.norm(r) ** 3 + R.T @ (u + D_RTN)])

    # start 200 m high on a slightly eccentric, inclined orbit (circular speed at 34 km)
    vc = np.sqrt(MU / A)
    y0 = np.array([A + 200.0, 0.0, 0.0, 1e-3, vc * np.cos(0.3), vc * np.sin(0.3)])
    return solve_ivp(f, (0.0, days * 86400.0), y0, method="DOP853", rtol=1e-10, atol=1e-9,
                     dense_output=True)


def _radius_and_h(sol, t):
    y = sol.sol(t)
    r = np.linalg.norm(y[:3], axis=0)
    h = np.linalg.norm(np.cross(y[:3].T, y[3:].T), axis=1)
    return r, h


def test_hold_settles_at_the_linearized_steady_state():
    # steady state of r'' = h^2/r^3 - mu/r^2 + u_R + d_R, dh/dt = r (u_T + d_T) with the law:
    # u_T = -d_T -> dh = d_T a / w; 0 = -n^2 dr + 2 n dh / a - w^2 dr + d_R
    w, n = 2 * np.pi / PERIOD, np.sqrt(MU / A**3)
    dh = D_RTN[1] * A / w
    dr = (D_RTN[0] + 2 * n * dh / A) / (w * w + n * n)
    sol = _fly(True)
    t = np.linspace(0.4, 0.6, 200) * 86400.0  # > 4.8 loop periods after the start
    r, h = _radius_and_h(sol, t)
    assert abs(r.mean() - A - dr) < 0.05 * abs(dr) + 0.05, (r.mean() - A, dr)
    assert abs(h.mean() - np.sqrt(MU * A) - dh) < 0.05 * abs(dh), (h.mean(), dh)
    assert np.ptp(r) < 0.1  # no residual eccentricity [m]
    # without the feedback the 200 m offset stays (an eccentric orbit): the check can fail
    r0, _ = _radius_and_h(_fly(False), t)
    assert np.ptp(r0) > 100.0


def test_hold_option_and_bad_input(tmp_path, capsys):
    assert NavigationConfig(orbit_control="hold").orbit_control == "hold"
    with pytest.raises(InputError, match="orbit_control"):
        NavigationConfig(orbit_control="pd")
    with pytest.raises(InputError, match="orbit_hold_period_s"):
        NavigationConfig(orbit_hold_period_s=700.0)  # < 20 x 36 s
    with pytest.raises(InputError, match="orbit_hold_damping"):
        NavigationConfig(orbit_hold_damping=-0.1)
    with pytest.raises(SystemExit) as exc:  # argparse, before any work
        main(["run", "eros-navigation", "--orbit-control", "mpc", "--quiet",
              "--out", str(tmp_path / "bad")])
    assert exc.value.code == 2
    assert "--orbit-control" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_scenario_hold_damps_the_initial_orbit_error_on_the_estimate():
    """Wiring of the hold in simulate_navigation (law on the filter's estimate, RTN command
    through the truth). In the first hours the feed-forward acts on a still-wrong field (the
    filter starts with zero coefficients) and the 20-m initial estimate error: with
    orbit_control = "feedforward" the true radius is 835 m from 34 km at most in hours 4.8-7.2
    (measured, seed 2), with the hold 10.3 m."""
    from proxops.scenarios.eros import simulate_navigation

    run = simulate_navigation(NavigationConfig(days=0.3, seed=2, orbit_control="hold"))
    late = run.t > 0.2 * 86400.0  # the last 2.4 h
    assert np.max(np.abs(run.radius[late] - 34e3)) < 30.0
    # the command is the feed-forward plus the feedback, within the thrust limit, in-plane
    # feedback only (no normal component beyond the feed-forward's zero)
    assert np.all(np.abs(run.thrust) <= 0.01)
    assert np.all(run.thrust[:, 2] == 0.0)
