"""Sigma-delta (impulse-accumulating) pulse modulation of the cold-gas thrusters (issue 10).

The filter carries a command below the threshold to the next interval instead of dropping it
(:func:`proxops.control.onoff.sigma_delta_command`, ``pulse_modulation = "sigma-delta"``).
Checked here against sums computed independently of the filter: the delivered impulse never
lags the commanded one by more than the threshold pulse's impulse, the per-step error is at
most twice it, W's filter source holds that error on the truth plant, and the mission applies
it (checkpointed carry, thresholds respected, W holds).
"""

from __future__ import annotations

import numpy as np
import pytest

from proxops.control.onoff import filter_command, sigma_delta_command
from proxops.scenarios.ibs_deorbit import IBSDeorbitParameters, build_design
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.disturbances import disturbance_set, skipped_pulse_bound
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.validation import InputError

U_MAX, T_C, DT = 1e-4, 120.0, 0.5  # m/s^2, s, s (threshold pulse)
I_TH = U_MAX * DT  # impulse of the threshold pulse [m/s]


def _run(u: np.ndarray, dt_min: float = DT) -> tuple[np.ndarray, np.ndarray]:
    """Applied commands (k, 2) and the carry after each step for a command sequence."""
    acc = np.zeros(u.shape[1])
    applied, carry = [], []
    for uk in u:
        cmd, acc = sigma_delta_command(uk, acc, U_MAX, T_C, dt_min)
        assert np.all((cmd.on_time == 0.0) | (cmd.on_time >= dt_min - 1e-12))
        applied.append(cmd.u_applied)
        carry.append(acc)
    return np.array(applied), np.array(carry)


def test_delivered_impulse_tracks_the_commanded_one():
    """Random commands, most below the threshold: the running sum of (applied - commanded)
    impulses stays within I_th (summed here, not by the filter), the per-step error within
    2 I_th; the plain threshold loses the small commands' impulse without bound."""
    rng = np.random.default_rng(3)
    u = rng.normal(2e-7, 3e-7, (2000, 2))  # on-times ~0.3 s, with a mean
    u[::97] = rng.uniform(-U_MAX, U_MAX, (len(u[::97]), 2))  # occasional large commands
    applied, _ = _run(u)
    lag = np.cumsum((applied - u) * T_C, axis=0)
    assert np.max(np.abs(lag)) <= I_TH * (1.0 + 1e-9)
    assert np.max(np.abs(applied - u)) * T_C <= 2.0 * I_TH * (1.0 + 1e-9)
    assert np.max(np.abs(lag)) > 0.5 * I_TH  # the bound is approached
    plain = filter_command(u, U_MAX, T_C, DT).u_applied
    assert np.max(np.abs(np.cumsum((plain - u) * T_C, axis=0))) > 20.0 * I_TH


def test_constant_small_command_fires_at_its_rate():
    """A constant command of a quarter of the threshold fires every fourth step with the
    accumulated pulse (one threshold pulse), so the mean delivered equals the command."""
    u = np.full((400, 1), 0.25 * I_TH / T_C)
    applied, carry = _run(u)
    fired = np.flatnonzero(applied[:, 0])
    assert np.all(np.diff(fired) == 4) and fired[0] == 3
    np.testing.assert_allclose(applied[fired, 0] * T_C, I_TH, rtol=1e-9)
    assert abs(applied.sum() - u.sum()) * T_C < I_TH
    assert np.all(filter_command(u, U_MAX, T_C, DT).u_applied == 0.0)  # plain: never fires
    assert np.all(np.abs(carry) <= I_TH)


def test_saturation_and_bad_input():
    """A saturated pulse carries at most what was carried into it; beyond u_max the excess is
    dropped (the carry stays within I_th); malformed inputs name the field."""
    cmd, acc = sigma_delta_command(np.array([U_MAX]), np.array([0.8 * I_TH]), U_MAX, T_C, DT)
    assert cmd.u_applied[0] == U_MAX and acc[0] == pytest.approx(0.8 * I_TH)
    _, acc = sigma_delta_command(np.array([3 * U_MAX]), np.array([I_TH]), U_MAX, T_C, DT)
    assert acc[0] == pytest.approx(I_TH)
    with pytest.raises(InputError, match="acc"):
        sigma_delta_command(np.zeros(2), np.zeros(3), U_MAX, T_C, DT)
    with pytest.raises(InputError, match="acc"):
        sigma_delta_command(np.zeros(2), np.array([np.nan, 0.0]), U_MAX, T_C, DT)
    with pytest.raises(InputError, match="pulse_modulation"):
        IBSDeorbitParameters(pulse_modulation="pwm")
    with pytest.raises(InputError) as err:
        load_scenario(preset="quick", overrides={"parameters": {"pulse_modulation": 1}})
    assert err.value.field == "parameters.pulse_modulation"


def test_w_filter_source_holds_the_sigma_delta_error():
    """W's filter source with sigma-delta is skip + max(dx_fil, skip) (raw navigation) and
    skip + max(skip, |L| dx_fil) (Kalman), skip = |B_i| u_max t_th / T_c computed here; the
    worst skipped step (|u| just below 2 u_th) is exactly 2 skip, above the plain threshold's
    bound, which would not hold it."""
    p = IBSDeorbitParameters(navigation="raw", radial_dead_band_s=0.5,
                             out_of_plane_dead_band_s=1.0)
    sd = p.replace(pulse_modulation="sigma-delta")
    design = build_design(p)
    B, u_max = design.model.B, design.u_max_cg
    skip = np.abs(B[:, 0]) * u_max * 0.5 / p.t_c + np.abs(B[:, 2]) * u_max * 1.0 / p.t_c
    np.testing.assert_allclose(skipped_pulse_bound(design, 0.0), skip, rtol=1e-12)
    d_thr = disturbance_set(design=design)
    d_sd = disturbance_set(design=build_design(sd))
    fb = d_thr.filter_bound.dx_max
    tu = p.time_unit
    hw_sd, hw_thr = d_sd.source("filter").half_widths(tu), d_thr.source("filter").half_widths(tu)
    np.testing.assert_allclose(hw_sd, skip + np.maximum(fb, skip), rtol=1e-9)
    worst_skip = 2.0 * skip  # |B| (2 u_th) of the worst skipped step
    assert np.all(worst_skip <= hw_sd * (1 + 1e-12))
    assert np.any(worst_skip > 1.5 * hw_thr)  # the threshold's W would not cover it
    k_thr = disturbance_set(design=build_design(p.replace(navigation="kalman")))
    k_sd = disturbance_set(design=build_design(sd.replace(navigation="kalman")))
    fired = np.abs(k_sd.navigation.L) @ k_sd.filter_bound.dx_max
    np.testing.assert_allclose(k_sd.contributions["filter"], skip + np.maximum(skip, fired))
    np.testing.assert_allclose(k_sd.navigation.L, k_thr.navigation.L, rtol=1e-12, atol=1e-15)


def test_mission_applies_sigma_delta_and_resumes_it(tmp_path):
    """In the closed loop: every pulse is at least its threshold, the delivered impulse
    (signed on-times from the record, times u_max) follows the commanded one within I_th per
    axis, W holds on the truth, and a run resumed from a checkpoint continues bit for bit
    (the carry is saved)."""
    over = {"parameters": {"pulse_modulation": "sigma-delta", "radial_dead_band_s": 0.5,
                           "out_of_plane_dead_band_s": 1.0}}
    m = IbsMission(load_scenario(preset="quick", overrides=over))
    for _ in range(60):
        m.step()
    ckpt = m.save(tmp_path / "m.ckpt")
    for _ in range(60):
        m.step()
    r = m.recorder
    mass = np.asarray(r["chaser_mass"])  # recorded at the end of each interval
    u_max = m.params.f_cg / np.r_[m.params.m_c0, mass[:-1]]  # m/s^2, mass at its start
    u_cmd = np.asarray(r["u"]) / 3600.0  # m/min^2 -> m/s^2
    for k, (col, t_th) in enumerate(((0, 0.5), (2, 1.0))):
        on = np.asarray(r["on_time_x" if k == 0 else "on_time_z"])
        assert np.all((on == 0.0) | (on >= t_th - 1e-12))
        fired = on > 0.0
        assert 0 < np.count_nonzero(fired) < len(on)  # some commands were carried
        applied = np.asarray(r["u_applied"])[:, col]
        np.testing.assert_allclose(np.abs(applied[fired]) * m.params.t_c,
                                   on[fired] * u_max[fired], rtol=1e-9)
        lag = np.cumsum((applied - u_cmd[:, col]) * m.params.t_c)
        assert np.max(np.abs(lag)) <= 1.001 * np.max(u_max) * t_th
    assert np.all(m.counters.w_usage_max <= 1.0) and m.counters.outside_x == 0
    assert m.summary(0.0)["pulse_modulation"] == "sigma-delta"
    resumed = IbsMission.load(ckpt, load_scenario(preset="quick", overrides=over))
    for _ in range(60):
        resumed.step()
    np.testing.assert_array_equal(resumed.y, m.y)
    assert resumed._sd_acc == m._sd_acc
