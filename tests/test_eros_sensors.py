"""Eros sensors (Table 6.2): camera geometry, landmark visibility on the plate model, noise
statistics and seeded streams."""

import numpy as np
import pytest

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_from_dcm
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation.sensors import (
    ARCSEC,
    DEG_PER_H,
    Camera,
    Gyro,
    LandmarkSensors,
    StarTracker,
    sensor_streams,
)

EROS = ErosModel()


def test_camera_geometry():
    cam = Camera()
    # thesis pixel width = 2 f sin(15 deg) / 2048 (notes Sec. 6.4)
    assert cam.pixel_width == pytest.approx(2 * 0.3 * np.sin(np.radians(15)) / 2048, rel=1e-3)
    fov = 2 * np.degrees(np.arctan(1024 * cam.pixel_width / cam.focal_length))
    assert fov == pytest.approx(29.0, abs=0.05)
    # a landmark 20 km straight below along -i_B (boresight), offset 100 m along j_B:
    # rho = r - r_lmk = 20 km i_B - 100 m j_B; in C: x = 0, y = -100, z = -20000
    rho_B = np.array([[2e4, -100.0, 0.0]])
    from proxops.estimation.sensors import R_B_TO_C
    pix = cam.project(rho_B @ R_B_TO_C.T)
    np.testing.assert_allclose(pix, [[0.0, 0.3 * 100 / 2e4 / 75.8e-6]], atol=1e-9)


def _nadir_state(t, L):
    mee = np.array([34e3, 0, 0, 1.0, 0, L])
    r, v = rv_from_mee(mee, EROS.mu)
    return r, mrp_from_dcm(rtn_dcm(r, v)), asteroid_dcm(t, EROS.omega, 0.0)


def test_landmark_visibility_and_selection():
    pts, plates = EROS.shape.landmarks(400, seed=3)
    sens = LandmarkSensors(EROS.shape, pts, plates, max_landmarks=3)
    seen = 0
    for k in range(40):
        r, s, R_IA = _nadir_state(900.0 * k, 0.15 * k)
        idx, pix, rng = sens.visible(r, s, R_IA)
        assert len(idx) <= 3
        seen += len(idx) > 0
        r_A = R_IA @ r
        for q, p, d in zip(idx, pix, rng):
            assert not EROS.shape.segment_blocked(r_A, pts[q], int(plates[q]))
            assert np.all(np.abs(p) <= 1024)
            assert d == pytest.approx(np.linalg.norm(r_A - pts[q]))
        # closest to the boresight first
        assert np.all(np.diff(np.hypot(pix[:, 0], pix[:, 1])) >= 0)
    assert seen >= 30  # nadir pointing at 34 km sees landmarks most of the time
    # pointing away from the asteroid: nothing in front
    r, s, R_IA = _nadir_state(0.0, 0.0)
    flip = mrp_from_dcm(np.diag([-1.0, -1.0, 1.0]) @ dcm_from_mrp(s))
    assert len(sens.visible(r, flip, R_IA)[0]) == 0


def test_noise_statistics_and_seeds():
    st = StarTracker(rng=sensor_streams(5)[2])
    s0 = np.array([0.1, -0.2, 0.3])
    R0 = dcm_from_mrp(s0)
    ang = []
    for _ in range(4000):
        R = dcm_from_mrp(st.measure(s0))
        ang.append(np.arccos(np.clip((np.trace(R @ R0.T) - 1) / 2, -1, 1)))
    # |dtheta| of a N(0, 10") angle: rms 10"
    assert np.sqrt(np.mean(np.square(ang))) / ARCSEC == pytest.approx(10.0, rel=0.05)
    g = Gyro(rng=sensor_streams(5)[3])
    w = np.array([1e-4, 0, 0])
    m = np.array([g.measure(w) for _ in range(4000)]) - w
    np.testing.assert_allclose(m.mean(axis=0) / DEG_PER_H, 5.0, atol=0.005)
    np.testing.assert_allclose(m.std(axis=0) / DEG_PER_H, 0.05, rtol=0.05)
    a = Gyro(rng=sensor_streams(9)[3]).measure(w)
    b = Gyro(rng=sensor_streams(9)[3]).measure(w)
    np.testing.assert_array_equal(a, b)
