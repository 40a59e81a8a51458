"""The radial feed-forward (``radial_feedforward_gain``, issue 10 session 10; default off).

A constant radial force on the chaser, unknown to the controller, is injected into the truth
(a pulse over the whole interval on the radial axis, its propellant flow taken back out). The
tracking MPC alone answers it with a station offset; the feed-forward's estimate converges to
the injected acceleration (the independent figure) and removes the offset."""

import math

import numpy as np
import pytest

from proxops import InputError
from proxops.astro.constants import MU_EARTH, R_EARTH
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission

A_RADIAL = 3e-7  # [m/s^2] injected on the chaser, radial (CLVLH x)


def _mission(gain: float, steps: int = 400, sensor: str = "none") -> IbsMission:
    r = R_EARTH + 400e3
    v = math.sqrt(MU_EARTH / r)
    inc = math.radians(71.0)
    m = IbsMission(load_scenario(preset="quick", overrides={"parameters": {
        "r_t0_eci": [r, 0.0, 0.0], "v_t0_eci": [0.0, v * math.cos(inc), v * math.sin(inc)],
        "sensor_model": sensor, "beam_noise_fraction": 1e-6, "drag_feedforward_gain": 0.01,
        "radial_feedforward_gain": gain}}))
    prop = m.truth.propagate_interval

    def with_radial_force(t0, y0, t_c, thrust_y, mass_flow, pulses, pulse_mass_flow,
                          beam_scale=1.0):
        extra = np.array([[0.0, 0.0, t_c, A_RADIAL * float(y0[19])]])  # (axis, on, off, N)
        return prop(t0, y0, t_c, thrust_y, mass_flow - pulse_mass_flow,
                    np.vstack([pulses, extra]), pulse_mass_flow, beam_scale)

    m.truth.propagate_interval = with_radial_force
    for _ in range(steps):
        m.step()
    return m


def test_radial_feedforward_removes_a_radial_offset():
    offset = {}
    for g in (0.0, 0.01):
        m = _mission(g)
        x = np.asarray(m.recorder["x"])[200:]
        offset[g] = float(x[:, 0].mean())
        assert m.counters.outside_x == 0 and m.counters.qp_fallbacks == 0
        assert np.all(m.counters.w_usage_max <= 1.0)
        s = m.summary(0.0)
        if g > 0.0:  # the estimate is the injected acceleration
            assert s["radial_feedforward_m_per_s2"] == pytest.approx(A_RADIAL, rel=0.1)
        else:
            assert "radial_feedforward_m_per_s2" not in s
    print(f"mean radial offset [cm]: without {100 * offset[0.0]:.3f}, "
          f"with {100 * offset[0.01]:.3f}")
    assert offset[0.0] > 0.03  # the MPC alone: > 3 cm off station, along the force
    assert abs(offset[0.01]) < 0.15 * offset[0.0]


@pytest.mark.parametrize("value", [-0.1, 1.5, True, float("nan"), "0.01"])
def test_radial_feedforward_gain_is_checked(value):
    with pytest.raises(InputError) as err:
        load_scenario(preset="quick", overrides={"parameters": {"radial_feedforward_gain": value}})
    assert err.value.field == "parameters.radial_feedforward_gain"


def test_radial_estimate_in_the_navigation_filter():
    """With the lidar the navigation filter's gain is small: its time update must carry the
    estimated radial disturbance (as the along-track one), or the state the MPC sees keeps
    the feed-forward's -d_x as a bias and the truth is held off station."""
    m = _mission(0.01, 500, "lidar")
    x = np.asarray(m.recorder["x"])[250:]
    xc = np.asarray(m.recorder["x_ctrl"])[250:]
    offset, bias = float(x[:, 0].mean()), float((xc - x)[:, 0].mean())
    print(f"lidar: mean radial offset {100 * offset:.3f} cm, estimate bias {100 * bias:.3f} cm")
    assert m.counters.outside_x == 0 and np.all(m.counters.nav_error_usage_max <= 1.0)
    assert abs(offset) < 0.01 and abs(bias) < 0.005
