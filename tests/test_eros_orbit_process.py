"""The orbit filter's process integration (``FilterTuning.orbit_process``): the RK4 step
against an independent SciPy DOP853 integration of the Cartesian equations of motion in the
rotating degree-4 field, the forward-Euler default against the same reference (its error is
the field taken at the step's start), and the option's wiring and validation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation.eros_filters import (
    FilterTuning,
    OrbitFilter,
    coefficient_layout,
    f_orb_batch,
    f_orb_batch_rk4,
)
from proxops.validation import InputError

EROS = ErosModel()
F = EROS.gravity
MU, RE, WA = F.mu, F.radius, EROS.omega
N = 4
CIDX, SIDX = coefficient_layout(N)


def _state(mee):
    """A filter state row: the MEE and NEAR15A's degree 2-4 coefficients."""
    c = [F.C[n, m] for n, m in CIDX] + [F.S[n, m] for n, m in SIDX]
    return np.concatenate([mee, c])[None, :]


def _reference(mee, t0, dt, u_O, phase):
    """DOP853 of r'' = -mu r / |r|^3 + R_IA^T a_SH(R_IA r) + R_OI^T u_O (the field of degree
    2-4 rotating with the asteroid, the thrust held in RTN): the MEE at ``t0 + dt``."""
    C, S = F.C[:N + 1, :N + 1].copy(), F.S[:N + 1, :N + 1].copy()

    def rhs(t, y):
        r, v = y[:3], y[3:]
        R = asteroid_dcm(t, WA, phase)
        a = (-MU * r / np.linalg.norm(r) ** 3 + R.T @ sh_acceleration(R @ r, MU, RE, C, S, 2, N)
             + rtn_dcm(r, v).T @ u_O)
        return np.concatenate([v, a])

    r0, v0 = rv_from_mee(mee, MU)
    sol = solve_ivp(rhs, (t0, t0 + dt), np.concatenate([r0, v0]), method="DOP853",
                    rtol=1e-13, atol=1e-9)
    return sol.y[:3, -1]


@pytest.mark.parametrize("inc_deg", [30.0, 150.0])
def test_rk4_step_matches_dop853_and_euler_errs_by_the_field_at_the_start(inc_deg):
    mee = np.array([34e3, 1e-3, -2e-3, np.tan(np.radians(inc_deg) / 2), 0.01, 0.7])
    u = np.array([3e-6, -5e-6, 1e-6])
    t0, dt, phase = 5000.0, 36.0, 0.3
    X = _state(mee)
    r_ref = _reference(mee, t0, dt, u, phase)
    args = (t0, dt, u, MU, RE, WA, phase, CIDX, SIDX, N)
    r_rk4 = rv_from_mee(f_orb_batch_rk4(X, *args)[0, :6], MU)[0]
    r_eul = rv_from_mee(f_orb_batch(X, *args)[0, :6], MU)[0]
    err_rk4 = np.linalg.norm(r_rk4 - r_ref)
    err_eul = np.linalg.norm(r_eul - r_ref)
    # RK4's local error over 36 s of a 16-h orbit is far below a micrometre; the Euler step's
    # is of order (the Kepler and degree-2 acceleration's change over the step) x dt^2 ~ cm
    assert err_rk4 < 1e-6
    assert err_eul > 1e3 * err_rk4


def test_rk4_step_sees_the_asteroid_turn_within_the_step():
    """The RK4 step with the asteroid's rotation frozen at the step's start differs from the
    reference by far more than the rotating one does (the stage times reach the field)."""
    mee = np.array([34e3, 0.0, 0.0, np.tan(np.radians(30) / 2), 0.0, 0.0])
    u = np.zeros(3)
    t0, dt = 0.0, 36.0
    X = _state(mee)
    r_ref = _reference(mee, t0, dt, u, 0.0)
    r_rk4 = rv_from_mee(f_orb_batch_rk4(X, t0, dt, u, MU, RE, WA, 0.0, CIDX, SIDX, N)[0, :6],
                        MU)[0]
    r_frozen = rv_from_mee(f_orb_batch_rk4(X, t0, dt, u, MU, RE, 0.0, 0.0, CIDX, SIDX, N)
                           [0, :6], MU)[0]
    assert np.linalg.norm(r_frozen - r_ref) > 1e2 * np.linalg.norm(r_rk4 - r_ref)


def test_orbit_process_option_reaches_the_compiled_and_generic_steps():
    """``orbit_process = "rk4"``: the compiled step (prediction only) equals the generic
    predict with :func:`f_orb_batch_rk4` (to 1e-6 sigma), and differs from the thesis's Euler
    step (the default until session 13)."""
    mee = np.array([34e3, 1e-3, -2e-3, 0.6, 0.01, 0.3])
    c0 = _state(mee)[0, 6:]
    u = np.array([1e-6, -2e-6, 0.0])
    fa = OrbitFilter(mee, MU, RE, WA, 0.0, FilterTuning(orbit_process="rk4"), coefficients0=c0)
    fb = OrbitFilter(mee, MU, RE, WA, 0.0, FilterTuning(orbit_process="rk4"), coefficients0=c0)
    fe = OrbitFilter(mee, MU, RE, WA, 0.0, FilterTuning(orbit_process="euler"),
                     coefficients0=c0)
    fa.step(0.0, 36.0, u)
    fb.predict(0.0, 36.0, u)
    fe.step(0.0, 36.0, u)
    # the compiled step's fused RK4 kernel equals f_orb_batch_rk4 to round-off, which the
    # theta = 1e-3 transform amplifies by ~1/theta^2 (tests/test_eros_orbit_process_fused.py)
    sd = np.sqrt(np.diag(fb.P))
    assert np.all(np.abs(fa.x - fb.x) <= 1e-6 * sd)
    np.testing.assert_allclose(fa.P, fb.P, rtol=1e-8, atol=1e-14 * np.abs(fb.P).max())
    r_a = rv_from_mee(fa.x[:6], MU)[0]
    r_e = rv_from_mee(fe.x[:6], MU)[0]
    assert np.linalg.norm(r_a - r_e) > 1e-4  # the two schemes really differ (~cm)
    assert FilterTuning().orbit_process == "rk4"  # the default since session 13 of issue 13
    # the default filter is the RK4 one, step for step
    fd = OrbitFilter(mee, MU, RE, WA, 0.0, coefficients0=c0)
    fd.step(0.0, 36.0, u)
    np.testing.assert_array_equal(fd.x, fa.x)


def test_orbit_process_is_validated():
    with pytest.raises(InputError, match="orbit_process"):
        FilterTuning(orbit_process="rk5")



def test_cli_orbit_options_reach_the_config(tmp_path, capsys, monkeypatch):
    """``--orbit-process`` / ``--orbit-actuator-lag`` of ``run eros-navigation`` set the
    config the run receives (defaults unchanged without them); a wrong value stops before any
    work with the option named."""
    from eros_cli_capture import navigation_config_of
    from proxops.cli import main

    config_of = navigation_config_of(monkeypatch)
    cfg = config_of(["run", "eros-navigation", "--orbit-process", "rk4", "--orbit-actuator-lag",
                     "0.1", "--quiet", "--out", str(tmp_path / "a")])
    assert cfg.tuning.orbit_process == "rk4" and cfg.orbit_actuator_lag == 0.1
    # the defaults since session 13: RK4 and the truth's lag; the thesis's file: Euler, none
    cfg = config_of(["run", "eros-navigation", "--quiet", "--out", str(tmp_path / "b")])
    assert cfg.tuning.orbit_process == "rk4" and cfg.orbit_actuator_lag == 0.1
    cfg = config_of(["run", "eros-navigation", "--config", "examples/eros_thesis_navigation.toml",
                     "--quiet", "--out", str(tmp_path / "b2")])
    assert cfg.tuning.orbit_process == "euler" and cfg.orbit_actuator_lag == 0.0
    cfg = config_of(["run", "eros-navigation", "--orbit-process", "euler", "--orbit-actuator-lag",
                     "0", "--quiet", "--out", str(tmp_path / "b3")])
    assert cfg.tuning.orbit_process == "euler" and cfg.orbit_actuator_lag == 0.0
    # the field's one rule ([0, 10] 1/s, as run eros's), reported under the flag
    assert main(["run", "eros-navigation", "--orbit-actuator-lag", "-1", "--quiet",
                 "--out", str(tmp_path / "c")]) == 2
    assert "--orbit-actuator-lag = -1.0: must lie in [0, 10] 1/s" in capsys.readouterr().err
