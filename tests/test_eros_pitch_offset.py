"""The held-reference hypothesis for the thesis's pitch offset (Tables 6.6-6.7):
``examples/eros_pitch_offset_hypotheses.py`` against the kinematics of the orbital frame."""

import numpy as np
import pytest

from example_module import load_example
from proxops.astro.smallbody.eros import ErosModel

HYP = load_example("eros_pitch_offset_hypotheses")
AXES = HYP.AXES  # pitch (y_O), roll (z_O, normal), yaw (x_O)


@pytest.fixture(scope="module")
def rows():
    return {name: HYP.fly(name, 0.03) for name in ("baseline", "held")}


def test_held_reference_lags_about_the_orbit_normal_only(rows):
    n = np.sqrt(ErosModel().mu / 34e3**3)  # mean motion of the 34 km reference [rad/s]
    base, held = rows["baseline"], rows["held"]
    # the thesis's loop holds every axis to millidegrees
    for ax in AXES:
        assert base[ax]["max_abs_deg"] < 0.02
    # held x̆_att(k_orb): the body lags the true frame about the normal, one sign, by up to
    # the frame's rotation over one orbit-MPC period, n * 360 s (2.2 deg)
    roll = held[AXES[1]]
    assert roll["signed_mean_deg"] < -0.5
    assert roll["mean_abs_deg"] == pytest.approx(-roll["signed_mean_deg"], rel=1e-6)
    assert roll["max_abs_deg"] <= np.degrees(n * 360.0) * 1.02
    for ax in (AXES[0], AXES[2]):
        assert abs(held[ax]["signed_mean_deg"]) < 0.1
    # chasing a frame that jumps 2.2 deg every 360 s saturates the 10 mN m torque about z_B
    assert held["mean_abs_T_xyz_mNm"][2] > 5.0 > 0.2 > base["T_U_mNm"]
