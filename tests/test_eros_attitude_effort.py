"""The attitude torque effort T_U (thesis (6.62), Tables 6.6-6.7) against the physics.

With σ_B/O held at 0 the body must cancel the gravity-gradient torque of the five masses of
Table 6.1 in the inhomogeneous field (the point-mass part vanishes: principal axes along O).
These tests compute that torque independently (the truth's own
:func:`proxops.astro.smallbody.spacecraft.gravity_gradient_torque`, 15x15 field, at the
logged states) and check that the closed loop's applied torque is that torque, for the
learning and the Keplerian attitude models alike. This is the measured reason why the
thesis's 39 % torque saving by learning (0.5877 vs 0.9570 mN m) cannot appear here: the whole
model-dependent torque is ~0.03 mN m (docs/RESULTS.md, "Tables 6.6-6.7").
"""

from __future__ import annotations

import numpy as np
import pytest

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.smallbody.eros import ErosModel
from proxops.astro.smallbody.spacecraft import gravity_gradient_torque
from proxops.scenarios.eros.gnc_models import TABLE_6_1_MASSES
from proxops.scenarios.eros.mission import build_loop, summarize
from proxops.scenarios.eros.mission_config import ErosRunConfig

PERIODS = 12  # orbit-MPC periods of 360 s (1.2 h: 120 attitude MPC steps)


def _run(controller: str, torque_unit: float = 1.0, lag: bool = False):
    # the thesis's attitude loop: σ_B/O about the (here: true) estimated orbital frame, and
    # the torque acting at once in the MPC model (ErosRunConfig's defaults differ since the
    # attitude-effort fix, docs/RESULTS.md; the lag model is tested below)
    cfg = ErosRunConfig(inclination_deg=90.0, controller=controller, days=PERIODS * 360 / 86400,
                        navigation="perfect", torque_unit=torque_unit,
                        attitude_frame="estimate", attitude_mpc_lag=lag)
    loop, y = build_loop(cfg)
    t = 0.0
    for _ in range(PERIODS):
        y = loop.orbit_period(t, y)
        t += 360.0
    return cfg, loop.log


def _gravity_gradient_mNm(log) -> np.ndarray:
    # independent: the truth's torque routine, full 15x15 field, B = O (σ_B/O = 0)
    eros = ErosModel()
    f = eros.gravity
    C, S = np.ascontiguousarray(f.C), np.ascontiguousarray(f.S)
    out = []
    for t, mee in zip(log.t, log.mee):
        r, v = rv_from_mee(np.asarray(mee), f.mu)
        a = eros.omega * t + eros.phase
        R_IA = np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
        out.append(gravity_gradient_torque(r, rtn_dcm(r, v), R_IA,
                                           np.ascontiguousarray(TABLE_6_1_MASSES[:, :3]),
                                           np.ascontiguousarray(TABLE_6_1_MASSES[:, 3]), f.mu,
                                           f.radius, C, S, f.C.shape[0] - 1))
    return 1e3 * np.array(out)


@pytest.fixture(scope="module")
def runs():
    return {c: _run(c) for c in ("learning", "keplerian")}


def test_tight_tracking_applies_the_gravity_gradient_torque(runs):
    for controller, (cfg, log) in runs.items():
        T = 1e3 * np.asarray(log.torque)
        Tgg = _gravity_gradient_mNm(log)
        s = summarize(cfg, log)
        # the reference is held (σ_B/O ~ 0) ...
        assert max(s["attitude_error_max_deg"]) < 0.05, controller
        # ... by cancelling the gravity-gradient torque about y_B and z_B (the major axes):
        # same direction, same size up to the gyroscopic / reference-rate torque (~20 %)
        yz, gyz = T[:, 1:], -Tgg[:, 1:]
        cos = np.sum(yz * gyz, axis=1) / (np.linalg.norm(yz, axis=1)
                                          * np.linalg.norm(gyz, axis=1))
        assert np.median(cos) > 0.95, controller
        ratio = np.linalg.norm(yz, axis=1).mean() / np.linalg.norm(gyz, axis=1).mean()
        assert 0.9 < ratio < 1.4, (controller, ratio)
        # about x_B (minor axis, J_xx = 2000 kg m^2) the gravity-gradient torque is ~0 and
        # the loop's torque is a decaying oscillation, 0.1-0.3 mN m at first: driven by the
        # truth's 10-s actuator lag (2.63), which the MPC model does not have (measured: with
        # tau = 100 1/s instead of 0.1 the x torque is 7x smaller)
        x = np.abs(T[:, 0])
        third = x.size // 3
        assert x[-third:].mean() < 0.5 * x[:third].mean(), controller
        assert np.abs(Tgg[:, 0]).max() < 0.01 * np.abs(Tgg[:, 1:]).max()


def test_learning_cannot_save_torque_that_the_physics_does_not_need(runs):
    # about the axes that carry the physical torque the learning (degree-2) and Keplerian
    # (point-mass) attitude models apply the same torque; the thesis's learning T_U is 0.61x
    Tl = 1e3 * np.asarray(runs["learning"][1].torque)[:, 1:]
    Tk = 1e3 * np.asarray(runs["keplerian"][1].torque)[:, 1:]
    diff = np.linalg.norm(Tl - Tk, axis=1).mean()
    assert diff < 0.1 * np.linalg.norm(Tk, axis=1).mean()


def test_the_actuator_lag_model_removes_the_minor_axis_ringing(runs):
    # the same loop with the truth's 0.1 1/s transient in the attitude MPC model
    # (MpcTuning.actuator_lag): the x_B torque of the thesis's model (a ringing that decays
    # over hours, above) is gone, and the torque about y_B, z_B is the same physics
    cfg, log = _run("learning", lag=True)
    T = 1e3 * np.asarray(log.torque)
    T0 = 1e3 * np.asarray(runs["learning"][1].torque)
    assert np.abs(T[:, 0]).mean() < 0.3 * np.abs(T0[:, 0]).mean()
    Tgg = _gravity_gradient_mNm(log)
    ratio = np.linalg.norm(T[:, 1:], axis=1).mean() / np.linalg.norm(Tgg[:, 1:], axis=1).mean()
    assert 0.9 < ratio < 1.4
    assert max(summarize(cfg, log)["attitude_error_max_deg"]) < 0.05
