"""MRPs (thesis (2.86)-(2.90)) against the quaternion DCM, a numerical integration of the
attitude kinematics, and the composition rule."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from proxops.astro.mrp import (
    dcm_from_mrp,
    mrp_compose,
    mrp_from_dcm,
    mrp_from_quat,
    mrp_rate,
    mrp_shadow,
    mrp_switch,
    quat_from_mrp,
)


def _random_quats(n, seed=0):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def test_dcm_is_the_passive_quaternion_dcm():
    for q in _random_quats(50):
        # scipy's matrix is active (maps B to A components); the thesis's R is its transpose
        R_active = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
        s = mrp_from_quat(q)
        assert np.linalg.norm(s) <= 1.0 + 1e-12
        np.testing.assert_allclose(dcm_from_mrp(s), R_active.T, atol=1e-12)
        np.testing.assert_allclose(dcm_from_mrp(mrp_shadow(s)), R_active.T, atol=1e-12)
        np.testing.assert_allclose(mrp_from_dcm(dcm_from_mrp(s)), s, atol=1e-12)
        qq = quat_from_mrp(s)
        assert abs(abs(qq @ q) - 1.0) < 1e-12


def test_mrp_of_a_known_rotation():
    # 90 deg about z: sigma = z tan(pi/8); passive DCM maps x_A to -y_B
    s = np.array([0.0, 0.0, np.tan(np.pi / 8)])
    np.testing.assert_allclose(dcm_from_mrp(s) @ np.array([1.0, 0.0, 0.0]), [0.0, -1.0, 0.0],
                               atol=1e-15)


def test_kinematics_match_dcm_integration():
    # passive R_A^B obeys dR/dt = -[w x] R; integrate both and compare (with shadow switching)
    w = lambda t: np.array([0.3 * np.sin(0.5 * t), 0.2, -0.4 * np.cos(0.3 * t)])  # noqa: E731
    s0 = np.array([0.1, -0.2, 0.3])
    R0 = dcm_from_mrp(s0)

    def dR(t, y):
        R = y.reshape(3, 3)
        wx = np.array([[0, -w(t)[2], w(t)[1]], [w(t)[2], 0, -w(t)[0]], [-w(t)[1], w(t)[0], 0]])
        return (-wx @ R).ravel()

    ts = np.linspace(0.0, 30.0, 7)
    ref = solve_ivp(dR, (0, 30), R0.ravel(), t_eval=ts, rtol=1e-12, atol=1e-12).y.T
    s = s0.copy()
    switched = False
    for k in range(1, len(ts)):
        sol = solve_ivp(lambda t, y: mrp_rate(y, w(t)), (ts[k - 1], ts[k]), s, rtol=1e-12,
                        atol=1e-12)
        s = sol.y[:, -1]
        switched |= np.linalg.norm(s) > 1.0
        s = mrp_switch(s)
        np.testing.assert_allclose(dcm_from_mrp(s), ref[k].reshape(3, 3), atol=1e-8)
    assert switched  # the test crossed |sigma| = 1 at least once


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_composition(seed):
    qa, qb = _random_quats(2, seed)
    a, b = mrp_from_quat(qa), mrp_from_quat(qb)
    np.testing.assert_allclose(dcm_from_mrp(mrp_compose(a, b)),
                               dcm_from_mrp(b) @ dcm_from_mrp(a), atol=1e-11)
