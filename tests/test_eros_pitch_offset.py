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


@pytest.mark.parametrize("unit, d_y, days", [(1.0, 2.0, 0.05), (0.01, 0.3, 0.5)])
def test_static_gain_predicts_the_closed_loop_offset(unit, d_y, days):
    # a constant torque d about y_B that the MPC does not know leaves a steady pitch offset
    # θ = d / (|K_yy| + k_gg): the QP's static gain (one step) against the flown loop (an
    # independent computation: truth, lag, navigation, every QP of the run)
    g = HYP.static_gain(unit)
    K = abs(g["K_yy_mNm_per_deg"])
    assert g["gain_mNm_per_deg"][1][1] < 0  # restoring
    # the gravity-gradient stiffness 3 n^2 (J_zz - J_xx), J = diag(2000, 16400, 17600)
    n = np.sqrt(ErosModel().mu / 34e3**3)
    assert g["k_gg_y_mNm_per_deg"] == pytest.approx(3 * n**2 * 15600 * 1e3 * np.pi / 180)
    row = HYP.fly("baseline", days, unit, disturbance_mNm=(0.0, d_y, 0.0))
    pitch = row[AXES[0]]["second_half_signed_mean_deg"]
    assert pitch == pytest.approx(d_y / (K + g["k_gg_y_mNm_per_deg"]), rel=0.05)
    assert row["mean_abs_T_xyz_mNm"][1] == pytest.approx(d_y, rel=0.05)  # the MPC carries d
    # SI: holding -1.5 deg would need more than the 10 mN m bound; the QP saturates
    if unit == 1.0:
        assert g["torque_to_hold_-1.5deg_pitch_mNm (linear)"] > 10.0
        assert g["first_move_at_-1.5deg_pitch_mNm"][1] == pytest.approx(10.0, rel=0.01)
