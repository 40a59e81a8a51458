"""Target centre-of-mass offset in the IBS truth (issue 10): the beam torque about the COM.

The reference is computed here, independently of the truth's ``M_C + F x d`` formula: each hit
ray's force ``f_i = w_i u_i`` (CLVLH) acts at its impact point ``r_i`` (the ray's first point
on the cylinder, solved in closed form in numpy), and the torque about the COM
``P = C + R^T d`` is ``sum (r_i - P) x f_i``, rotated to body axes.
"""

import numpy as np
import pytest

from proxops import InputError
from proxops.astro.frames import lvlh_dcm, lvlh_to_eci
from proxops.ibs import BeamGrid
from proxops.ibs.kernels import hit_flags_exact
from proxops.sim.truth.ibs import (
    IbsTruth,
    IbsTruthParameters,
    TruthInputs,
    beam_geometry,
    pack_state,
)

R_T0 = np.array([7217.14e3, 0.0, 0.0])
V_T0 = np.array([0.0, 2.420e3, 7.029e3])


@pytest.fixture(scope="module")
def grid():
    return BeamGrid.paper(40, 12)


def _state(r_ocyl, q):
    """A truth state whose target centre sits at ``r_ocyl`` in the chaser's LVLH frame."""
    r_c, v_c = lvlh_to_eci(np.array([0.0, 12.0, 0.0]), np.zeros(3), R_T0, V_T0)
    R_ic = lvlh_dcm(r_c, v_c)  # ECI -> CLVLH
    r_t = r_c + R_ic.T @ np.asarray(r_ocyl, float)
    q = np.asarray(q, float) / np.linalg.norm(q)
    return pack_state(r_c, v_c, r_t, V_T0, q, np.zeros(3), 500.0)


def _first_hit(o, u, radius, height):
    """Smallest t >= 0 with o + t u on the cylinder's surface (body frame), or None: the
    side (|(x, y)| = R) and the two caps (z = +-H/2), solved in closed form."""
    ts = []
    a = u[0] ** 2 + u[1] ** 2
    b = 2.0 * (o[0] * u[0] + o[1] * u[1])
    c = o[0] ** 2 + o[1] ** 2 - radius**2
    if a > 0.0 and b * b - 4 * a * c >= 0.0:
        for t in ((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a),
                  (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)):
            if t >= 0.0 and abs(o[2] + t * u[2]) <= height / 2:
                ts.append(t)
    if u[2] != 0.0:
        for zc in (-height / 2, height / 2):
            t = (zc - o[2]) / u[2]
            p = o + t * u
            if t >= 0.0 and p[0] ** 2 + p[1] ** 2 <= radius**2:
                ts.append(t)
    return min(ts) if ts else None


def _reference_torque(y, grid, d, radius=2.0, height=12.0, d_v=1.0):
    """sum (r_i - P) x f_i over the hit rays, body axes (module docstring)."""
    _, r_ocyl, R_cb = beam_geometry(y)
    hits = hit_flags_exact(r_ocyl, R_cb, d_v, radius, height, grid.dirs)
    vertex = np.array([0.0, -d_v, 0.0])
    p_com = r_ocyl + R_cb.T @ np.asarray(d, float)  # COM in CLVLH
    m = np.zeros(3)
    f_tot = np.zeros(3)
    for k in np.flatnonzero(hits):
        u = grid.dirs[k]
        t = _first_hit(R_cb @ (vertex - r_ocyl), R_cb @ u, radius, height)
        assert t is not None
        r_i = vertex + t * u  # the impact point, CLVLH
        f_i = grid.weights[k] * u
        m += np.cross(r_i - p_com, f_i)
        f_tot += f_i
    return R_cb @ m, f_tot


@pytest.mark.parametrize("r_ocyl, q", [
    ([0.0, -12.0, 0.0], [0.5, 0.5, 0.5, 0.5]),  # full impact (the station)
    ([2.0, -12.0, 0.5], [0.9, 0.1, -0.3, 0.2]),  # partial impact, arbitrary attitude
])
@pytest.mark.parametrize("d", [(0.0, 0.0, 2.0), (1.0, -0.5, 1.0), (0.0, 0.0, 0.0)])
def test_torque_about_the_offset_com_equals_the_sum_over_rays(grid, r_ocyl, q, d):
    y = _state(r_ocyl, q)
    truth = IbsTruth(IbsTruthParameters(com_offset=d), grid, "us76")
    f, m = truth.beam_force_torque(y)
    m_ref, f_ref = _reference_torque(y, grid, d)
    assert np.allclose(f, f_ref, rtol=1e-10, atol=1e-15)
    scale = np.linalg.norm(f_ref) * 12.0
    assert np.allclose(m, m_ref, rtol=0.0, atol=1e-9 * scale)
    # the force does not depend on the offset
    f0, m0 = IbsTruth(IbsTruthParameters(), grid, "us76").beam_force_torque(y)
    assert np.array_equal(f, f0)
    if np.any(d):
        assert np.linalg.norm(m - m0) > 0.1 * np.linalg.norm(f0) * np.linalg.norm(d)


def test_the_attitude_dynamics_receive_the_com_torque(grid):
    """The right-hand side's body-rate derivative at rest is M_COM / I (Euler's equations
    with omega = 0), with the reference torque; the translational derivatives are unchanged."""
    y = _state([0.0, -12.0, 0.0], [0.5, 0.5, 0.5, 0.5])
    d = (0.5, 0.0, 2.0)
    off = IbsTruth(IbsTruthParameters(com_offset=d), grid, "us76")
    cen = IbsTruth(IbsTruthParameters(), grid, "us76")
    dy = off.rhs(0.0, y, TruthInputs(beam="kernel", beam_scale=1.03))
    dy0 = cen.rhs(0.0, y, TruthInputs(beam="kernel", beam_scale=1.03))
    m_ref, _ = _reference_torque(y, grid, d)
    inertia = off._phys[10:13]
    assert np.allclose(dy[16:19], 1.03 * m_ref / inertia, rtol=1e-9, atol=1e-18)
    assert np.array_equal(dy[:16], dy0[:16]) and dy[19] == dy0[19]


def test_bad_com_offsets_are_refused_before_any_work():
    with pytest.raises(InputError, match="com_offset"):
        IbsTruthParameters(com_offset=(0.0, 0.0, 6.5))
    with pytest.raises(InputError, match="com_offset"):
        IbsTruthParameters(com_offset=(0.0, 0.0))
    from proxops.scenarios.ibs_deorbit.config import load_scenario

    for bad, rule in (([2.5, 0.0, 0.0], "inside the target cylinder"),
                      ([0.0, 0.0], "3 entries"), ([0.0, float("nan"), 0.0], "finite")):
        with pytest.raises(InputError, match="target_com_offset") as exc:
            load_scenario(preset="quick", overrides={"parameters": {"target_com_offset": bad}})
        assert rule in str(exc.value)
