"""Disturbance set W of the IBS design (paper Sec. 4.4), source by source.

Each source is compared with the paper's magnitude within a factor of ~3. Two do not match
and the tests pin the reason rather than the paper's number:

* beam noise: the paper's 6e-3 m / 1e-4 m/s (eq. 62) is 5 % of F_ITT divided by the *target*
  mass (~1e-6 m/s^2); 5 % of F_ITT on the ICT acts on the chaser, m_T/m_C = 18 times more;
* linearisation velocity: the paper's 3e-5 m/s is reproduced at the nominal state x = 0; over
  the whole of X (|x_y| up to 5.4 m, |v| up to 1 m/min) the mean-motion and eccentricity errors
  grow with the state to ~2.4e-4 m/s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from proxops.astro.elements import Elements, coe_from_rv, rv_from_coe
from proxops.astro.gravity import accel_j2
from proxops.scenarios.ibs_deorbit import (
    DisturbanceSettings,
    IBSDeorbitParameters,
    build_design,
    disturbance_set,
    disturbance_table,
    format_disturbance_table,
)
from proxops.scenarios.ibs_deorbit import disturbances as dist
from proxops.sets import Box
from proxops.validation import InputError

P = IBSDeorbitParameters(navigation="raw")  # the paper's W (sum of the sources)
R_E = 6378.1366e3


@pytest.fixture(scope="module")
def dset():
    return disturbance_set(P)


def within(a: float, b: float, factor: float = 3.0) -> bool:
    return b / factor <= a <= b * factor


def test_table_printed_and_W_is_the_sum(dset):
    rows = disturbance_table(dset)
    print("\n" + format_disturbance_table(rows))
    assert len(rows) == len(dist.SOURCE_NAMES) + 1
    hw = sum(s.half_widths(60.0) for s in dset.sources)
    np.testing.assert_allclose(dset.W.radius, hw)
    assert isinstance(dset.W, Box) and np.all(dset.W.center == 0)
    # Minkowski sum of the boxes: support functions add
    d = np.array([0.3, -1.0, 0.2, 0.5, 0.1, -0.7])
    assert dset.W.support(d)[0] == pytest.approx(sum(s.box().support(d)[0] for s in dset.sources))
    sub = disturbance_set(design=dset.design, include=("sensors", "j2"))
    np.testing.assert_allclose(sub.W.radius, dset.source("sensors").half_widths()
                               + dset.source("j2").half_widths())


def test_j2_gradient_vs_finite_differences():
    rng = np.random.default_rng(0)
    for r in [R_E * np.ones(3) / math.sqrt(3), *(rng.normal(size=(4, 3)) * 4e6 + 5e6)]:
        G = dist.j2_gradient(r)
        h = 1.0
        fd = np.column_stack([(accel_j2(r + h * e) - accel_j2(r - h * e)) / (2 * h)
                              for e in np.eye(3)])
        np.testing.assert_allclose(G, fd, rtol=1e-6, atol=1e-9 * np.abs(G).max())
        np.testing.assert_allclose(G, G.T, atol=1e-12 * np.abs(G).max())
        np.testing.assert_allclose(dist.j2_gradient_paper(r), G, atol=1e-12 * np.abs(G).max())


def test_j2_source(dset):
    s = dset.source("j2")
    assert s.accel == pytest.approx(3.3e-7, rel=0.03)  # paper: ~3.3e-7 m/s^2
    np.testing.assert_allclose(s.details["da_linear"], s.details["da_direct"], rtol=1e-4)
    assert within(s.dr_max, 2e-3) and within(s.dv_max, 4e-5)


def test_drag_source(dset):
    s = dset.source("drag")
    assert within(s.accel, 3e-6)
    assert within(s.dr_max, 2e-2) and within(s.dv_max, 4e-4)


def test_sensor_source():
    # default: lidar noise simulated (Sec. 2.4), the paper's 0.05 m / 0.06 m/min put into W
    s = dist.sensor_source(P)
    np.testing.assert_allclose(s.dr, 0.05)
    np.testing.assert_allclose(s.dv * 60, 0.06)
    s = dist.sensor_source(P.replace(w_sensor_model="lidar"))
    np.testing.assert_allclose(s.dr, 0.01)
    np.testing.assert_allclose(s.dv * 60, 0.05)
    # W must cover the simulated noise
    with pytest.raises(InputError, match="w_sensor_model"):
        P.replace(sensor_model="paper-W", w_sensor_model="lidar")


def test_beam_noise_source():
    assert P.beam_noise_on == "target"  # the default: what the simulation perturbs
    chaser = dist.beam_noise_source(P.replace(beam_noise_on="chaser"))
    target = dist.beam_noise_source(P)
    both = dist.beam_noise_source(P.replace(beam_noise_on="both"))
    assert chaser.accel == pytest.approx(0.05 * 0.1648 / 500)
    assert np.all(chaser.dr[[0, 2]] == 0)  # along the beam axis only
    # the paper's eq. (62) corresponds to the target-side reading
    assert within(target.dr_max, 6e-3) and within(target.dv_max, 1e-4)
    assert chaser.dr_max / target.dr_max == pytest.approx(P.m_t / P.m_c0)
    assert both.accel == pytest.approx(chaser.accel + target.accel)


def test_kepler_propagation_vs_elements():
    el = Elements(a=R_E + 740e3, e=0.01, inc=1.2, raan=0.3, argp=0.5, nu=2.0)
    r0, v0 = rv_from_coe(el)
    r1, v1 = dist.kepler_propagate(r0, v0, 120.0)
    # same orbit advanced by the mean anomaly n dt
    e = el.e
    E0 = 2 * math.atan(math.sqrt((1 - e) / (1 + e)) * math.tan(el.nu / 2))
    M1 = E0 - e * math.sin(E0) + math.sqrt(3.9860044e14 / el.a**3) * 120.0
    E1 = M1
    for _ in range(30):
        E1 -= (E1 - e * math.sin(E1) - M1) / (1 - e * math.cos(E1))
    nu1 = 2 * math.atan(math.sqrt((1 + e) / (1 - e)) * math.tan(E1 / 2))
    r_ref, v_ref = rv_from_coe(Elements(el.a, e, el.inc, el.raan, el.argp, nu1))
    np.testing.assert_allclose(r1, r_ref, atol=1e-5)
    np.testing.assert_allclose(v1, v_ref, atol=1e-8)
    assert coe_from_rv(r1, v1).a == pytest.approx(el.a, rel=1e-12)


def test_linearization_source(dset):
    s = dset.source("linearization")
    assert within(s.dr_max, 9e-3)
    # over all of X the velocity error is ~8x the paper's 3e-5 m/s ...
    assert s.dv_max > 3 * 3e-5
    # ... which is reproduced at the nominal state (x = 0) alone
    design = dset.design
    vertices = dist.linearization_source(
        design, DisturbanceSettings(lin_random_states=0))  # vertices of X + origin only
    assert vertices.dv_max == pytest.approx(s.dv_max, rel=0.05)  # the vertices are the worst
    s0 = dist.linearization_source(design, DisturbanceSettings(), states=np.zeros((1, 6)))
    assert within(s0.dv_max, 3e-5)
    # with e = 0 and the exact n only the (tiny) nonlinearity is left: a check of the frames
    exact = dist.linearization_source(design, DisturbanceSettings(
        lin_eccentricity=0.0, lin_model_offset_km=1e-9, lin_random_states=20))
    assert exact.dr_max < 1e-5 and exact.dv_max < 1e-7


def test_filter_source(dset):
    dset = dist.disturbance_set(P.replace(out_of_plane_dead_band_s=1.0))
    s = dset.source("filter")
    fb = dset.filter_bound
    hw = np.r_[s.dr, s.dv * 60]
    # in plane (no radial dead band, derived threshold): eq. (55) itself
    np.testing.assert_allclose(hw[[0, 1, 3, 4]], fb.dx_max[[0, 1, 3, 4]])
    # out of plane: the 1-s dead band's skipped command B u, u = u_max * 1 s / T_c (issue 10)
    B = dset.design.model.B
    skip = np.abs(B[[2, 5], 2]) * dset.design.u_max_cg * 1.0 / P.t_c
    np.testing.assert_allclose(hw[[2, 5]], np.maximum(fb.dx_max[[2, 5]], skip))
    assert np.all(skip > fb.dx_max[[2, 5]])
    no_db = dist.disturbance_set(P.replace(out_of_plane_dead_band_s=0.0)).source("filter")
    np.testing.assert_allclose(np.r_[no_db.dr, no_db.dv * 60], fb.dx_max)
    print(f"\nfilter no-fire on-time [s]: {dset.no_fire.on_time_s} (paper ~0.15 s)")


def test_gradient_mismatch_source():
    # the paper's (c, -2c, c) model (non-default; the default c = 0 has no mismatch)
    assert dist.disturbance_set(P).source("gradient_mismatch").dr_max == 0.0
    dset = dist.disturbance_set(P.replace(beam_gradient_model="far-field"))
    s = dset.source("gradient_mismatch")
    design = dset.design
    m = design.model
    m0 = dist.discretize(m.n / 60.0, 0.0, 120.0, time_unit=60.0)
    # brute force over the vertices of X and U (the error is linear in (x, u))
    pos = dist.octagon_vertices(P)
    vel = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T
    X_v = np.array([np.concatenate([a, b]) for a in pos for b in vel])
    ub = design.U.b
    U_v = np.array(np.meshgrid([-ub[3], ub[0]], [-ub[4], ub[1]], [-ub[5], ub[2]])
                   ).reshape(3, -1).T
    err = (X_v @ (m0.A - m.A).T)[:, None, :] + (U_v @ (m0.B - m.B).T)[None, :, :]
    brute = np.abs(err).max(axis=(0, 1))
    np.testing.assert_allclose(s.half_widths(60.0), brute, rtol=1e-7, atol=1e-12)
    # the axial term -2c over x_y up to Delta_y_max dominates: ~2c Dy_max T_c^2 / 2
    a_y = 2 * design.gradient.c * design.dy_max
    assert a_y * 120**2 / 2 < s.dr[1] < 1.3 * a_y * 120**2 / 2
    none = build_design(P.replace(beam_gradient_model="none"))
    z = dist.gradient_mismatch_source(none)
    assert np.all(z.dr == 0) and np.all(z.dv == 0)
