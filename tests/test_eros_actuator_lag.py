"""The filters' record of the actuator transient (2.63): ``transient_mean`` against an
independent integration of ``dx/dt = tau (cmd - x)``, and the config's validation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.navigation import transient_mean
from proxops.validation import InputError


def test_transient_mean_equals_the_integrated_transient_over_a_staircase():
    tau, dt = 0.1, 36.0
    rng = np.random.default_rng(4)
    cmds = rng.normal(size=(5, 3)) * 1e-5
    act = np.zeros(3)
    x = np.zeros(3)  # the independent transient: x and its integral, integrated step by step
    for c in cmds:
        sol = solve_ivp(lambda t, y, c=c: np.concatenate([tau * (c - y[:3]), y[:3]]), (0, dt),
                        np.concatenate([x, np.zeros(3)]), rtol=1e-12, atol=1e-20)
        x, mean_ref = sol.y[:3, -1], sol.y[3:, -1] / dt
        mean, act = transient_mean(c, act, tau, dt)
        np.testing.assert_allclose(mean, mean_ref, rtol=1e-8, atol=1e-18)
        np.testing.assert_allclose(act, x, rtol=1e-8, atol=1e-18)
    # after a step the mean lags the command by (1 - e^(-3.6)) / 3.6 = 0.27 of the jump
    m, _ = transient_mean(np.ones(3), np.zeros(3), tau, dt)
    np.testing.assert_allclose(m, 1 - (1 - np.exp(-3.6)) / 3.6)


def test_no_transient_is_the_command_itself():
    c = np.array([1e-5, -2e-5, 3e-6])
    m, e = transient_mean(c, np.array([9.0, 9.0, 9.0]), 0.0, 36.0)
    np.testing.assert_array_equal(m, c)
    np.testing.assert_array_equal(e, c)


def test_negative_orbit_lag_is_refused():
    with pytest.raises(InputError, match="orbit_actuator_lag"):
        NavigationConfig(orbit_actuator_lag=-0.1)


def test_truth_sun_srp_switch_reaches_the_truth(monkeypatch):
    """``truth_sun_srp = False`` builds the truth without the Sun and SRP (an isolating run):
    the truth's recorded switches, and the orbit it flies, differ from the default's."""
    import proxops.scenarios.eros.navigation as nav
    from proxops.sim.truth.eros import ErosTruth

    seen = []

    class Spy(ErosTruth):
        def __init__(self, *a, **k):
            seen.append((k.get("sun", True), k.get("srp", True)))
            super().__init__(*a, **k)

    monkeypatch.setattr(nav, "ErosTruth", Spy)
    base = dict(days=2 * 36.0 / 86400.0, attitude_control="none", orbit_control="none")
    r_on = nav.simulate_navigation(NavigationConfig(**base)).radius
    r_off = nav.simulate_navigation(NavigationConfig(truth_sun_srp=False, **base)).radius
    assert seen == [(True, True), (False, False)]
    # SRP of 3e-8 m/s^2 moves the orbit by ~a t^2 / 2 = 8e-5 m over 72 s: seen, but small
    assert 1e-6 < abs(r_on[-1] - r_off[-1]) < 1e-3


def test_mpc_loop_orbit_lag_reaches_the_orbit_filter(tmp_path):
    """``[run] orbit_actuator_lag`` of ``run eros`` (and ``[filters] orbit_process``) reach the
    loop's orbit UKF: after a thrust step the filter is given the transient's mean over the
    36-s step, 1 - (1 - e^(-3.6)) / 3.6 of the jump (the closed form, not transient_mean), and
    without the option the command itself."""
    from proxops.scenarios.eros.mission import build_loop
    from proxops.scenarios.eros.mission_config import ErosRunConfig
    from proxops.scenarios.eros.scenario_file import load_eros_run

    f = tmp_path / "lag.toml"
    f.write_text('[run]\nnavigation = "ukf"\ndays = 0.01\norbit_actuator_lag = 0.1\n\n'
                 '[filters]\norbit_process = "rk4"\n')
    _, cfg = load_eros_run(f)
    # without the options: the thesis's filter, written out (the default since session 13 is
    # the lag + RK4 of the file)
    off = ErosRunConfig(days=0.01, navigation="ukf", orbit_actuator_lag=0.0,
                        filters={"orbit_process": "euler"})
    assert ErosRunConfig(days=0.01, navigation="ukf").filter_tuning().orbit_process == "rk4"
    got = {}
    for name, c in (("lag", cfg), ("off", off)):
        loop, y0 = build_loop(c)
        nav = loop.nav
        seen: list[np.ndarray] = []
        step = nav.orb.step
        nav.orb.step = lambda t, dt, u, *a, _s=step, _r=seen: (_r.append(np.array(u)),
                                                              _s(t, dt, u, *a))[1]
        u = np.array([1e-5, -2e-5, 4e-6])
        for k in range(1, 11):  # one 36-s orbit step of ten attitude steps
            nav.update(3.6 * k, y0, u, np.zeros(3), k == 10)
        got[name] = (nav, seen)
    nav, seen = got["lag"]
    assert nav.cfg.orbit_actuator_lag == 0.1 and nav.cfg.tuning.orbit_process == "rk4"
    np.testing.assert_allclose(seen[0], u * (1 - (1 - np.exp(-3.6)) / 3.6), rtol=1e-12)
    nav, seen = got["off"]
    assert nav.cfg.orbit_actuator_lag == 0.0 and nav.cfg.tuning.orbit_process == "euler"
    np.testing.assert_array_equal(seen[0], u)


def test_mpc_loop_orbit_lag_is_validated():
    from proxops.scenarios.eros.mission_config import ErosRunConfig

    with pytest.raises(InputError,
                       match=r"orbit_actuator_lag = -0.1: must lie in \[0, 10\] 1/s"):
        ErosRunConfig(navigation="ukf", orbit_actuator_lag=-0.1)
    with pytest.raises(InputError, match=r"orbit_actuator_lag = 0.2: needs navigation = 'ukf'"):
        ErosRunConfig(orbit_actuator_lag=0.2)
