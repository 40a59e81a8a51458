"""The attitude MPC's actuator-lag model and the orbital frame of its state (issue 14).

The truth applies the commanded torque through the first-order transient of thesis (2.63),
dT/dt = tau (T_cmd - T), tau = 0.1 1/s (a 10-s lag inside the 36-s attitude interval); the
thesis's attitude model (6.55) applies the command at once. These tests check, against
independent computations, that

* the lag model's discretization is the exact solution exp(-tau dt) of (2.63);
* with the lag modelled, the MPC's one-step prediction of the rate is the truth's
  (propagated by the truth integrator under the same commands), and without it is not;
* the ``reference`` attitude frame gives σ of B relative to the guidance's reference frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_from_dcm
from proxops.scenarios.eros.control import AttitudeMpc, MpcTuning
from proxops.scenarios.eros.mission import build_loop
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.validation import InputError


def _loop(lag: bool, frame: str = "estimate"):
    cfg = ErosRunConfig(inclination_deg=90.0, days=0.01, navigation="perfect",
                        attitude_mpc_lag=lag, attitude_frame=frame)
    return build_loop(cfg)


def _references(loop, t: float, y: np.ndarray):
    nav = loop.nav
    nav.update(t, y, loop.u, loop.T, True)
    ref = loop.og.reference(loop.om.mpc.nodes(t), nav.mee())
    loop.ag.set_orbit_reference(ref)
    aref, nodes = loop.ag.reference(loop.am.mpc.nodes(t))
    loop.am.set_nodes(nodes)
    return aref, nodes


def test_lag_discretization_is_the_exact_transient():
    loop, y = _loop(True)
    aref, _ = _references(loop, 0.0, y)
    am = loop.am
    z = np.zeros((aref.t.size, 3))
    from proxops.control.ltv_mpc import ReferenceSamples
    ref9 = ReferenceSamples(aref.t, np.concatenate([aref.x, z], 1),
                            np.concatenate([aref.xdot, z], 1), aref.u)
    pred = am.mpc.predict(ref9)
    e = np.exp(-0.1 * 36.0)  # (2.63) over one interval
    for j in range(pred.phi.shape[0]):
        np.testing.assert_allclose(pred.phi[j][6:, 6:], e * np.eye(3), atol=2e-3)
        np.testing.assert_allclose(pred.gamma[j][6:, :], (1 - e) * np.eye(3), atol=2e-3)
    # the rate gained from a unit command over the interval: J^-1 (dt - (1 - e) / tau) (the
    # off-diagonal terms are the gyroscopic coupling, < 0.3 % of the diagonal)
    gain = np.linalg.solve(am.J, np.eye(3)) * (36.0 - (1 - e) / 0.1)
    np.testing.assert_allclose(pred.gamma[0][3:6, :], gain, rtol=2e-3, atol=5e-5)
    # without the lag, the same gain is J^-1 dt (the command acts at once)
    loop0, y0 = _loop(False)
    aref0, _ = _references(loop0, 0.0, y0)
    g0 = loop0.am.mpc.predict(aref0).gamma[0][3:6, :]
    np.testing.assert_allclose(g0, np.linalg.solve(am.J, np.eye(3)) * 36.0, rtol=2e-3,
                               atol=5e-5)


@pytest.mark.parametrize("lag", [True, False])
def test_one_step_rate_prediction_against_the_truth(lag):
    # an initial 0.05-deg attitude offset makes the MPC command mN m torques that change
    # every step; the truth integrates them through its 0.1 1/s transient
    loop, y = _loop(lag)
    y = y.copy()
    y[6:9] = mrp_from_dcm(dcm_from_mrp(np.array([2e-4, -1e-4, 1e-4])) @ dcm_from_mrp(y[6:9]))
    M = loop.am.mpc.M
    t, errs, torques = 0.0, [], []
    for _ in range(6):
        aref, nodes = _references(loop, t, y)
        st = loop.am.step(loop._attitude_state(nodes.R_IO[0]), aref)
        w_pred = aref.x[2 * M, 3:6] + st.dx_pred[0, 3:6]  # the model's ω at t + 36 s
        loop.T = st.u
        y = loop.truth.step(t, y, t + 36.0, np.zeros(3), st.u)
        errs.append(np.abs(w_pred - y[9:12]).max())
        torques.append(np.abs(st.u).max())
        t += 36.0
    assert max(torques) > 1e-4  # the steps are driven (> 0.1 mN m)
    # truth lag: ~J^-1 dT (1 - e^-3.6)/tau ~ 5e-6 rad/s per mN m of change about x_B
    if lag:
        assert max(errs) < 1e-7  # 0.02 deg/h: model = truth up to the gravity model (~4e-8)
    else:
        assert max(errs) > 1e-6


def test_reference_frame_attitude_state():
    loop, y = _loop(False, "reference")
    _, nodes = _references(loop, 0.0, y)
    R_ref = nodes.R_IO[0]
    # put B on the reference frame, rotated by a known small angle about its x axis
    ang = 1e-3
    R_x = np.array([[1, 0, 0], [0, np.cos(ang), np.sin(ang)], [0, -np.sin(ang), np.cos(ang)]])
    y = y.copy()
    y[6:9] = mrp_from_dcm(R_x @ R_ref)
    loop.nav.update(0.0, y, loop.u, loop.T, True)
    s = loop._attitude_state(R_ref)[:3]
    np.testing.assert_allclose(4 * np.arctan(np.linalg.norm(s)), ang, rtol=1e-6)
    assert abs(s[0]) == pytest.approx(np.linalg.norm(s), rel=1e-9)
    # the estimate frame (the true orbit's, perfect navigation) differs from the reference
    loop.attitude_frame = "estimate"
    r, v = rv_from_mee(loop.nav.mee(), loop.og.asteroid.mu)
    s_est = loop._attitude_state(R_ref)[:3]
    np.testing.assert_allclose(s_est, mrp_from_dcm(R_x @ R_ref @ rtn_dcm(r, v).T), atol=1e-12)


def test_bad_lag_and_frame_inputs():
    loop, _ = _loop(False)
    for bad in (-0.1, 0.0, float("nan"), True):
        with pytest.raises(InputError, match="actuator_lag"):
            AttitudeMpc(loop.am.asteroid, MpcTuning(actuator_lag=bad), loop.am.C, loop.am.S, 2)
    with pytest.raises(InputError, match="attitude_frame"):
        ErosRunConfig(attitude_frame="inertial")
    with pytest.raises(InputError, match="attitude_mpc_lag"):
        ErosRunConfig(attitude_mpc_lag="yes")


def test_cli_options_are_checked_before_any_work(capsys, tmp_path):
    from proxops.cli import main

    for argv, text in ((["run", "eros", "--attitude-frame", "inertial"], "--attitude-frame"),
                       (["run", "eros", "--attitude-mpc-lag", "yes"], "--attitude-mpc-lag"),
                       (["run", "eros-navigation", "--truth-degree", "16"],
                        "--truth-degree = 16: must be an integer <= 15")):
        with pytest.raises(SystemExit) as exc:  # argparse, before any work
            main([*argv, "--quiet", "--out", str(tmp_path / "bad")])
        assert exc.value.code == 2
        assert text in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_effort_diagnostics_example_frame_tilt_is_the_normal_velocity_error():
    # the example's diagnostics: the estimated orbital frame is tilted about the radial axis
    # by the orbit filter's normal-velocity error over the orbital speed, dv_n / v
    from example_module import load_example

    out = load_example("eros_attitude_effort_diagnostics").main(days=0.01)
    from proxops.astro.smallbody.eros import ErosModel

    v = np.sqrt(ErosModel().gravity.mu / 34e3)
    tilt_x = np.radians(out["frame_error_rms_deg_xyz"][0])
    assert tilt_x == pytest.approx(1e-3 * out["velocity_error_rms_mm_s_rtn"][2] / v, rel=0.2)
    assert out["attitude_qp_failures"] == 0 and np.isfinite(out["T_U_mNm"])



def test_filter_torque_record_is_the_truths_actuator_state():
    # NavigationConfig.actuator_lag: the attitude filter's record of the lagged torque equals
    # the truth's actuator state y[15:18] (integrated by DOP853 under the same commands), and
    # the torque it gives the filter is the mean of the truth's transient over the step
    from proxops.astro.smallbody import PointMassSpacecraft
    from proxops.astro.smallbody.eros import ErosModel
    from proxops.scenarios.eros.config import NavigationConfig
    from proxops.scenarios.eros.ukf_navigation import UkfNavigation

    loop, y = _loop(False)
    nav = UkfNavigation(ErosModel(), PointMassSpacecraft(), y, NavigationConfig(
        actuator_lag=0.1))
    rng = np.random.default_rng(5)
    t = 0.0
    for k in range(8):
        T = rng.normal(0.0, 2e-3, 3) if k % 3 else np.zeros(3)
        T0 = y[15:18].copy()
        T_mean = nav._filter_torque(T, 3.6)
        y = loop.truth.step(t, y, t + 3.6, np.zeros(3), T)
        t += 3.6
        np.testing.assert_allclose(nav._T_act, y[15:18], rtol=0, atol=1e-9)
        # independent mean: trapezoid on 200 sub-intervals of T + (T0 - T) exp(-0.1 s)
        s = np.linspace(0.0, 3.6, 201)
        prof = T[None, :] + (T0 - T)[None, :] * np.exp(-0.1 * s)[:, None]
        np.testing.assert_allclose(T_mean, np.trapezoid(prof, s, axis=0) / 3.6, atol=1e-9)
    off = UkfNavigation(ErosModel(), PointMassSpacecraft(), y, NavigationConfig())
    np.testing.assert_array_equal(off._filter_torque(T, 3.6), T)  # default: the command
    with pytest.raises(InputError, match="actuator_lag"):
        NavigationConfig(actuator_lag=-0.1)


def test_run_config_wires_the_lag_options():
    loop, _ = build_loop(ErosRunConfig(days=0.01, navigation="ukf", attitude_filter_lag=True))
    assert loop.nav.cfg.actuator_lag == pytest.approx(loop.truth.tau) == pytest.approx(0.1)
    assert loop.am.lag == pytest.approx(0.1) and loop.attitude_frame == "reference"
    assert loop.am.mpc.n == 9 and loop.am.mpc.M == 4  # the lag state and its substeps
    loop, _ = build_loop(ErosRunConfig(days=0.01, navigation="ukf", attitude_mpc_lag=False,
                                       attitude_frame="estimate"))
    assert loop.nav.cfg.actuator_lag == 0.0 and loop.am.lag is None
    assert loop.am.mpc.n == 6 and loop.attitude_frame == "estimate"
