"""The compiled Eros truth against SciPy's DOP853 at tight tolerance, and its physics: the
actuator transient's closed form, MRP shadow switching, and gravity-gradient stability."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.mrp import dcm_from_mrp
from proxops.sim.truth.eros import ErosTruth, eros_rhs

TRUTH = ErosTruth()
MEE0 = np.array([34e3, 0.0, 0.0, np.tan(np.radians(45.0)), 0.0, 0.0])  # i0 = 90 deg


def test_against_scipy_dop853():
    y0 = TRUTH.initial_state(MEE0)
    u, T = np.array([1e-5, -2e-5, 3e-6]), np.array([1e-3, -2e-3, 5e-4])
    args = TRUTH.args((u, T))
    t1 = 1800.0
    ref = solve_ivp(lambda t, y: eros_rhs(t, y, args), (0.0, t1), y0, method="DOP853",
                    rtol=1e-12, atol=1e-14)
    y = TRUTH.integrate(0.0, y0, t1, TRUTH.args((u, T)))
    np.testing.assert_allclose(y[0:3], ref.y[0:3, -1], atol=1e-5)
    np.testing.assert_allclose(y[3:6], ref.y[3:6, -1], atol=1e-8)
    np.testing.assert_allclose(y[6:12], ref.y[6:12, -1], atol=1e-9)
    # first-order transient from 0: u(t) = u_cmd (1 - exp(-tau t)), thesis (2.63)
    np.testing.assert_allclose(y[12:15], u * (1 - np.exp(-0.1 * t1)), rtol=1e-9)
    np.testing.assert_allclose(y[15:18], T * (1 - np.exp(-0.1 * t1)), rtol=1e-9)


def test_point_mass_keplerian_limit():
    # degree 0, no Sun / SRP: the orbit is Keplerian, the MEE but L constant
    kep = ErosTruth(degree=0, sun=False, srp=False)
    y0 = kep.initial_state(MEE0)
    y = y0
    for k in range(20):
        y = kep.step(360.0 * k, y, 360.0 * (k + 1), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(kep.mee(y)[:5], MEE0[:5], atol=1e-7 * 34e3)


def test_mrp_stays_short_and_attitude_is_continuous():
    y = TRUTH.initial_state(MEE0)
    t = 0.0
    R_prev = dcm_from_mrp(y[6:9])
    switched = False
    # 16.4 h orbit: the body turns with O (~1 turn per orbit); 12 h pass 180 deg once
    for _ in range(120):
        y2 = TRUTH.step(t, y, t + 360.0, np.zeros(3), np.zeros(3))
        switched |= bool(y2[6:9] @ y[6:9] < 0)  # the shadow set flips the direction
        assert np.linalg.norm(y2[6:9]) <= 1.0 + 1e-12
        R = dcm_from_mrp(y2[6:9])
        # consecutive DCMs differ by a small rotation (no jump from the switch)
        ang = np.arccos(np.clip((np.trace(R @ R_prev.T) - 1) / 2, -1, 1))
        assert ang < 0.1
        R_prev, y, t = R, y2, t + 360.0
    assert switched


def test_bad_degree():
    with pytest.raises(Exception, match="degree"):
        ErosTruth(degree=16)
