"""Each source of W against the truth plant, isolated by switching the effect on and off.

For a source s, two truth propagations over T_c start from the same state with the same
inputs and differ only by s (drag on/off, beam scale 1.05/1, a centred pulse against the
equal-impulse constant thrust, two-body truth against the linear model). Their difference in
the virtual state (m, m/min) is s's part of the one-step mismatch ``x+ - (A x + B u)``. Every
test asserts that it stays inside the source's box and reaches more than half of it on some
component, so that underestimating any of these sources by half fails here. The sensing
source is checked in ``test_estimation`` (the error bound is attained exactly).

Measured (2026-12-17): drag 0.945 of its bound (along-track, 340 km, chaser at 335 kg, the
end-of-mission mass), beam noise 0.999, on-off filter 0.995-1.017 (the truth's pulse response
differs from the model's by 1.7 % in v_y; tolerance 5 %), linearisation 0.57 (circular
orbits; the bound also covers e = 0.01). J2: the truth exceeds the paper's bound (eqs. 57-58)
by 13 % on z at 340 km, because J2 also turns the chaser's LVLH frame about its radial axis;
with that frame term added to the source (``DisturbanceSettings.j2_frame``) the truth stays
inside it (measured ratio in the test output).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from proxops.astro.constants import MU_EARTH, R_EARTH
from proxops.ibs import BeamGrid
from proxops.scenarios.ibs_deorbit.design import build_design
from proxops.scenarios.ibs_deorbit.disturbances import disturbance_set, octagon_vertices
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters
from proxops.sim.truth.ibs import (
    IbsTruth,
    IbsTruthParameters,
    input_vector,
    lvlh_dcm_nb,
    pack_state,
    relative_state_clvlh,
)

P = IBSDeorbitParameters(navigation="raw")
T_C = P.t_c


@pytest.fixture(scope="module")
def setup():
    design = build_design(P)
    return design, disturbance_set(design=design), BeamGrid.accurate(P.n_alpha, P.n_beta,
                                                                      P.beam_parameters())


def _truth(grid, **kw) -> IbsTruth:
    return IbsTruth(IbsTruthParameters(
        target_mass=P.m_t, target_radius=P.r_c, target_height=P.h_c, target_cd=P.cd_t,
        chaser_area=P.area_c, chaser_cd=P.cd_c, vertex_offset=P.d_v, atmosphere=P.atmosphere,
        **kw), grid, rtol=1e-11)


def _state(alt_km: float, u_lat: float, x: np.ndarray, m_c: float) -> np.ndarray:
    """Truth state: chaser on a circular orbit, target at r_ref - x in the chaser's LVLH."""
    a = R_EARTH + 1e3 * alt_km
    vc = math.sqrt(MU_EARTH / a)
    inc = math.radians(P.inclination_deg)
    r_c = a * np.array([math.cos(u_lat), math.sin(u_lat) * math.cos(inc),
                        math.sin(u_lat) * math.sin(inc)])
    v_c = vc * np.array([-math.sin(u_lat), math.cos(u_lat) * math.cos(inc),
                         math.cos(u_lat) * math.sin(inc)])
    R = lvlh_dcm_nb(r_c, v_c)
    rho, vel = P.r_ref - x[:3], -x[3:] / 60.0
    om = np.array([0.0, 0.0, np.linalg.norm(np.cross(r_c, v_c)) / (r_c @ r_c)])
    y = pack_state(r_c, v_c, r_c + R.T @ rho, v_c + R.T @ (vel + np.cross(om, rho)),
                   np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), m_c)
    rr, vv = relative_state_clvlh(y)
    assert np.allclose(rr, rho, atol=1e-8) and np.allclose(vv, vel, atol=1e-11)
    return y


def _x(y: np.ndarray) -> np.ndarray:
    rho, vel = relative_state_clvlh(y)
    return np.r_[P.r_ref - rho, -vel * 60.0]


def _step(truth, y, thrust=(0.0, 0.0, 0.0), scale=1.0, beam="kernel", t0=0.0, t1=T_C):
    f = np.array([0.0, P.f_itt, 0.0]) + np.asarray(thrust, float)
    return truth.propagate_vector(t0, y, t1, input_vector(f, 0.0, scale, beam))


def _assert_tight(measured: np.ndarray, bound: np.ndarray, tol: float = 1e-9) -> float:
    ratio = np.where(bound > 0, measured / np.where(bound > 0, bound, 1.0),
                     np.where(measured > 1e-4 * bound.max(), np.inf, 0.0))  # curvature: 2e-5
    assert np.all(ratio <= 1.0 + tol), ratio
    assert ratio.max() > 0.5, ratio  # halving this source makes the first assert fail
    return float(ratio.max())


def test_drag_source_covers_the_truth(setup):
    _, ds, grid = setup
    on, off = _truth(grid), _truth(grid, use_drag=False)
    worst = np.zeros(6)
    for u in np.linspace(0.0, 2.0 * math.pi, 6, endpoint=False):
        y = _state(340.0, u, np.zeros(6), 335.0)  # densest air, lightest chaser
        worst = np.maximum(worst, np.abs(_x(_step(on, y)) - _x(_step(off, y))))
    bound = ds.source("drag").half_widths()
    print(f"drag: {_assert_tight(worst, bound):.3f} of its bound, per component "
          f"{np.round(worst / bound, 3)}")
    # per LVLH axis (w_drag_axes = "lvlh"): every component is tight, so halving the small
    # out-of-plane or radial part alone also fails the first assert of _assert_tight
    assert P.w_drag_axes == "lvlh"
    assert np.all(worst / bound > 0.5), worst / bound
    norm = disturbance_set(design=build_design(IBSDeorbitParameters(
        navigation="raw", w_drag_axes="norm"))).source("drag").half_widths()
    assert np.all(norm >= bound) and bound[2] < 0.1 * norm[2]  # z: 6 % of the norm


def test_beam_noise_source_covers_the_truth(setup):
    _, ds, grid = setup
    tr = _truth(grid)
    y = _state(840.0, 0.3, np.zeros(6), 500.0)
    d = np.abs(_x(_step(tr, y, scale=1.0 + P.beam_noise_fraction)) - _x(_step(tr, y)))
    r = _assert_tight(d, ds.source("beam_noise").half_widths(), tol=0.02)
    print(f"beam noise: {r:.4f} of its bound")


def test_filter_source_covers_the_truth(setup):
    design, ds, grid = setup
    tr = _truth(grid)
    y = _state(840.0, 0.3, np.zeros(6), P.m_c0)
    u_max = design.u_max_cg  # m/min^2
    worst = np.zeros(6)
    for axis in (0, 2):
        for frac in (0.4, 0.58, 0.75):  # the bound is attained near |u| = 0.58 u_max
            width = T_C * frac
            t_on, t_off = 0.5 * (T_C - width), 0.5 * (T_C + width)
            zoh = np.zeros(3)
            zoh[axis] = frac * u_max / 3600.0 * P.m_c0
            pulse = np.zeros(3)
            pulse[axis] = P.f_cg
            yp = _step(tr, y, t1=t_on)
            yp = _step(tr, yp, thrust=pulse, t0=t_on, t1=t_off)
            yp = _step(tr, yp, t0=t_off, t1=T_C)
            worst = np.maximum(worst, np.abs(_x(_step(tr, y, thrust=zoh)) - _x(yp)))
    r = _assert_tight(worst, ds.source("filter").half_widths(), tol=0.05)
    print(f"filter: {r:.3f} of its bound")


def test_linearization_source_covers_the_truth(setup):
    design, ds, grid = setup
    tr = _truth(grid, use_j2=False, use_drag=False)
    A = design.model.A
    pos = octagon_vertices(P)
    vel = np.array([[1.0, 1.0, 1.0], [-1.0, 1.0, -1.0], [1.0, -1.0, 1.0]]) * P.v_max_m_per_min
    worst = np.zeros(6)
    for alt in (design.altitude_km, design.altitude_km - 100.0):
        for x0 in (np.r_[p, v] for p in pos[[0, 1, 3, 5]] for v in vel):
            y = _state(alt, 1.0, x0, P.m_c0)
            x1 = _x(_step(tr, y, thrust=(0.0, -P.f_itt, 0.0), beam="off"))  # no force at all
            worst = np.maximum(worst, np.abs(x1 - A @ x0))
    r = _assert_tight(worst, ds.source("linearization").half_widths())
    print(f"linearisation: {r:.3f} of its bound")


def test_j2_source_covers_the_truth(setup):
    _, ds, grid = setup
    on, off = _truth(grid, use_drag=False), _truth(grid, use_drag=False, use_j2=False)
    worst = np.zeros(6)
    vmax = P.v_max_m_per_min
    states = [np.r_[p, v] for p in octagon_vertices(P)[[0, 1]]
              for v in ([0.0, 0.0, 0.0], [vmax, vmax, vmax], [-vmax, -vmax, vmax])]
    for u in np.linspace(0.0, 2.0 * math.pi, 4, endpoint=False):
        for x0 in states:
            y = _state(340.0, u, x0, P.m_c0)
            worst = np.maximum(worst, np.abs(_x(_step(on, y)) - _x(_step(off, y))))
    src = ds.source("j2")
    paper = np.r_[np.full(3, src.details["paper_dr"]), np.full(3, 60.0 * src.details["paper_dv"])]
    print(f"J2 truth / paper's bound (eqs. 57-58) per component: {np.round(worst / paper, 3)}")
    assert worst[2] > paper[2]  # the paper's term alone misses the frame's turn on z
    print(f"J2: {_assert_tight(worst, src.half_widths()):.3f} of its bound (with the frame term)")


def test_dead_band_skipped_pulses_covered_by_the_truth(setup):
    """A command skipped by a thruster's dead band (issue 10) is bounded by W's filter
    source: the truth with the commanded ZOH acceleration just below the threshold against
    the truth with nothing fired; tight (> 0.5) on the axes the thruster moves."""
    _, _, grid = setup
    p = P.replace(radial_dead_band_s=1.0, out_of_plane_dead_band_s=2.0)
    design = build_design(p)
    src = disturbance_set(design=design).source("filter").half_widths()
    tr = _truth(grid, use_drag=False)
    y = _state(840.0, 0.3, np.zeros(6), p.m_c0)
    for axis, t_db, comps in ((0, 1.0, [0, 1, 3, 4]), (2, 2.0, [2, 5])):
        zoh = np.zeros(3)
        zoh[axis] = design.u_max_cg * t_db / T_C / 3600.0 * p.m_c0  # N, just at the threshold
        d = np.abs(_x(_step(tr, y, thrust=zoh)) - _x(_step(tr, y)))
        ratio = d[comps] / src[comps]
        print(f"dead band {t_db} s on axis {axis}: {np.round(ratio, 3)} of the filter source")
        assert np.all(ratio <= 1.02) and ratio.max() > 0.5
    # the navigation filter's gain does not depend on the dead band (a skipped pulse is a
    # known zero input to its time update), and W's filter part is max(skip, |L| dx_fil)
    pk = p.replace(navigation="kalman")
    dk = disturbance_set(design=build_design(pk))
    d0 = disturbance_set(design=build_design(pk.replace(radial_dead_band_s=0.0,
                                                        out_of_plane_dead_band_s=0.0)))
    np.testing.assert_allclose(dk.navigation.L, d0.navigation.L, rtol=1e-12, atol=1e-15)
    skip = np.asarray(dk.source("filter").details["skipped_pulse"])
    fired = np.abs(dk.navigation.L) @ dk.filter_bound.dx_max
    np.testing.assert_allclose(dk.contributions["filter"], np.maximum(skip, fired))
    assert dk.contributions["filter"][5] > d0.contributions["filter"][5]
