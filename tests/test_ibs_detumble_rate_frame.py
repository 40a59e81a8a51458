"""The detumbling loop's rate frame (``detumble_rate_frame``, issue 10 session 7).

``"inertial"`` damps the target's angular momentum ``I omega``; ``"lvlh"`` damps that of its
rotation relative to the chaser's LVLH frame, ``I (omega - omega_LVLH)``. Checked here against
an independent computation of the frames from the truth state (Hamilton quaternion, LVLH axes
from r and v, the cylinder's inertia), on a target co-rotating with the LVLH frame (no
reference with "lvlh", the inertial loop's ``k I n`` with "inertial"), and in closed loop with
an off-centre COM: the inertial loop holds a mean radial offset against the beam torque that
keeps the target turning with the frame; the LVLH loop does not.
"""

import numpy as np
import pytest

from proxops import InputError
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission


@pytest.fixture(scope="module")
def tuning():
    """One synthesis for every mission here: neither option changes the controller design."""
    return IbsMission(load_scenario(preset="zenit2")).tuning


def _mission(tuning, **params) -> IbsMission:
    params.setdefault("target_attitude_source", "truth")  # the momentum computed here
    sc = load_scenario(preset="zenit2", overrides={"parameters": params})
    return IbsMission(sc, tuning=tuning)


def _frames(y: np.ndarray, mass: float, radius: float, height: float):
    """(R_eci_to_lvlh, R_body_to_eci, inertia, n_z) computed here, not by the truth module."""
    r, v = y[0:3], y[3:6]
    h = np.cross(r, v)
    ex, ez = r / np.linalg.norm(r), h / np.linalg.norm(h)
    R_il = np.vstack([ex, np.cross(ez, ex), ez])
    w, x, yq, z = y[12:16] / np.linalg.norm(y[12:16])
    R_bi = np.array([  # Hamilton, scalar first: body -> ECI
        [w * w + x * x - yq * yq - z * z, 2 * (x * yq - w * z), 2 * (x * z + w * yq)],
        [2 * (x * yq + w * z), w * w - x * x + yq * yq - z * z, 2 * (yq * z - w * x)],
        [2 * (x * z - w * yq), 2 * (yq * z + w * x), w * w - x * x - yq * yq + z * z]])
    i_xx = mass * (3.0 * radius**2 + height**2) / 12.0
    inertia = np.array([i_xx, i_xx, 0.5 * mass * radius**2])
    n_z = np.linalg.norm(h) / float(r @ r)
    return R_il, R_bi, inertia, n_z


@pytest.mark.parametrize("frame", ["inertial", "lvlh"])
def test_reference_from_an_independent_momentum(tuning, frame):
    m = _mission(tuning, detumble_rate_frame=frame, detumble_max_offset=1.0)  # no clipping
    for _ in range(3):
        m.step()
    p = m.params
    R_il, R_bi, inertia, n_z = _frames(m.y, p.m_t, p.r_c, p.h_c)
    R_lb = R_il @ R_bi  # body -> LVLH
    w = m.y[16:19] - (n_z * R_lb.T[:, 2] if frame == "lvlh" else 0.0)
    h = R_lb @ (inertia * w)
    x_r = m.detumble_reference()
    np.testing.assert_allclose(x_r[[0, 2]], [p.detumble_gain * h[2], -p.detumble_gain * h[0]],
                               rtol=1e-9, atol=1e-15)
    assert np.all(x_r[[1, 3, 4, 5]] == 0.0)


def test_a_target_turning_with_the_frame_is_left_alone_by_the_lvlh_loop(tuning):
    refs = {}
    for frame in ("inertial", "lvlh"):
        m = _mission(tuning, detumble_rate_frame=frame, detumble_max_offset=1.0)
        p = m.params
        R_il, R_bi, inertia, n_z = _frames(m.y, p.m_t, p.r_c, p.h_c)
        R_lb = R_il @ R_bi
        m.y[16:19] = n_z * R_lb.T[:, 2]  # omega = omega_LVLH, in body axes
        refs[frame] = m.detumble_reference()
        h_inertial = R_lb @ (inertia * m.y[16:19])
    k = m.params.detumble_gain
    np.testing.assert_allclose(refs["lvlh"], 0.0, atol=1e-12)
    np.testing.assert_allclose(refs["inertial"][[0, 2]], [k * h_inertial[2], -k * h_inertial[0]],
                               rtol=1e-9, atol=1e-15)
    assert refs["inertial"][0] > 0.01  # k I n: centimetres for the Zenit-2 (~4 cm)


def test_closed_loop_with_a_com_offset_holds_no_mean_radial_offset(tuning):
    """1 day, d = (0, 0, 1) m: the inertial loop's mean radial reference over the second half
    day is the k I n of a target weathervaned in the beam (~35 mm measured over 3 days), the
    LVLH loop's is near zero (docs/RESULTS.md, issue 10 session 7)."""
    means = {}
    for frame in ("inertial", "lvlh"):
        m = _mission(tuning, detumble_rate_frame=frame, target_com_offset=[0.0, 0.0, 1.0])
        refs = []
        real = m.detumble_reference
        m.detumble_reference = lambda real=real, refs=refs: (x_r := real(), refs.append(x_r[0]))[0]
        for _ in range(720):
            m.step()
        assert m.counters.outside_x == 0 and m.counters.qp_fallbacks == 0
        means[frame] = float(np.mean(refs[360:]))
    assert means["inertial"] > 0.02
    assert abs(means["lvlh"]) < 0.01


@pytest.mark.parametrize("value", ["body", "", 1])
def test_bad_rate_frame(value):
    with pytest.raises(InputError, match="detumble_rate_frame"):
        load_scenario(preset="zenit2", overrides={"parameters": {"detumble_rate_frame": value}})
