"""Compiled beam kernels: exact intersection, ray marching, the accurate rule, numpy baseline."""

import math

import numba as nb
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from proxops.ibs import BeamGrid, BeamParameters, Box, Cylinder, Sphere, Union, full_impact_force
from proxops.ibs.baseline import force_torque_raymarch_numpy
from proxops.ibs.geometry import scene_bounding_radius
from proxops.ibs.kernels import (
    _WG,
    _WGK,
    _XGK,
    RAYMARCH_MAX_ITER,
    RAYMARCH_TOL,
    accurate_integrate,
    force_torque_accurate,
    force_torque_exact,
    force_torque_exact_hull,
    force_torque_raymarch,
    force_torque_raymarch_scene,
    hit_flags_exact,
    line_force,
    ray_hits_cylinder,
)

BEAM = BeamParameters()
F_FULL = full_impact_force(BEAM)
RC, HC, DV = 2.0, 12.0, 1.0
GRID = BeamGrid.accurate(100, 20)
PAPER = BeamGrid.paper(100, 20)

quat = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 0.2)


def _dcm(q):
    return np.ascontiguousarray(Rotation.from_quat(np.asarray(q) / np.linalg.norm(q)).as_matrix())


def _accurate(r, R, rel_tol=1e-9):
    return force_torque_accurate(np.asarray(r, float), R, DV, RC, HC, BEAM.k, BEAM.tan_alpha0,
                                 BEAM.c, 20, rel_tol, 4000)


def _partial_configs(n, seed):
    """Random partial impacts: target within +-3 m of the beam axis, 9-15 m away."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        R = np.ascontiguousarray(Rotation.random(random_state=rng).as_matrix())
        r = np.array([rng.uniform(-3, 3), -12.0 + rng.uniform(-3, 3), rng.uniform(-3, 3)])
        frac = np.linalg.norm(_accurate(r, R, 1e-6)[0]) / F_FULL
        if 0.05 < frac < 0.995:
            out.append((r, R))
    return out


def test_gauss_kronrod_constants():
    x = np.concatenate((-_XGK[:7], _XGK[::-1]))
    wk = np.concatenate((_WGK[:7], _WGK[::-1]))
    xg = _XGK[1::2]
    xg = np.concatenate((-xg[:3], xg[::-1]))
    wg = np.concatenate((_WG[:3], _WG[::-1]))
    for p in range(23):
        exact = 2.0 / (p + 1) if p % 2 == 0 else 0.0
        assert wk @ x**p == pytest.approx(exact, abs=1e-15)
        if p < 14:
            assert wg @ xg**p == pytest.approx(exact, abs=1e-15)


def test_ray_hits_cylinder_cases():
    hh = 0.5 * HC
    assert ray_hits_cylinder(0.0, 10.0, 0.0, 0.0, -1.0, 0.0, RC, hh)  # head-on
    assert not ray_hits_cylinder(0.0, 10.0, 0.0, 0.0, 1.0, 0.0, RC, hh)  # pointing away
    assert not ray_hits_cylinder(0.0, 10.0, 0.0, 1.0, 0.0, 0.0, RC, hh)  # parallel, beside
    assert ray_hits_cylinder(0.0, 0.0, 20.0, 0.0, 0.0, -1.0, RC, hh)  # down the axis
    assert not ray_hits_cylinder(3.0, 0.0, 20.0, 0.0, 0.0, -1.0, RC, hh)  # beside the axis
    assert ray_hits_cylinder(0.0, 10.0, 10.0, 0.0, -1.0, -0.8, RC, hh)  # enters through a cap
    assert not ray_hits_cylinder(0.0, 10.0, 10.0, 0.0, -1.0, -0.2, RC, hh)  # over the cap


@settings(max_examples=25, deadline=None)
@given(quat, st.floats(-0.3, 0.3), st.floats(-1.0, 1.0), st.floats(-0.3, 0.3))
def test_full_impact_equals_analytic_force(q, x, dy, z):
    R = _dcm(q)
    r = np.array([x, -12.0 + dy, z])
    assume(hit_flags_exact(r, R, DV, RC, HC, GRID.dirs).all())
    f, m = force_torque_exact(r, R, DV, RC, HC, GRID.dirs, GRID.weights)
    assert np.allclose(f, [0.0, -F_FULL, 0.0], rtol=0, atol=1e-13 * F_FULL)
    lever = np.array([0.0, -DV, 0.0]) - r
    assert np.allclose(m, R @ np.cross(lever, f), rtol=0, atol=1e-15)
    fa, ma = _accurate(r, R)
    assert np.allclose(fa, [0.0, -F_FULL, 0.0], rtol=0, atol=1e-12 * F_FULL)
    assert np.allclose(ma, m, rtol=0, atol=1e-12 * np.linalg.norm(m) + 1e-16)
    # the paper's rule: its known +0.15 % at (100, 20) (Table 5: 2.979e-2 vs 2.975e-2 N)
    fp, _ = force_torque_exact(r, R, DV, RC, HC, PAPER.dirs, PAPER.weights)
    assert -fp[1] / F_FULL - 1 == pytest.approx(1.522e-3, rel=1e-3)


def test_exact_and_raymarch_agree_on_partial_impacts():
    w_max = GRID.weights.max()
    for r, R in _partial_configs(8, seed=3):
        fe, me = force_torque_exact(r, R, DV, RC, HC, GRID.dirs, GRID.weights)
        fr, mr = force_torque_raymarch(r, R, DV, RC, HC, GRID.dirs, GRID.weights,
                                       RAYMARCH_TOL, RAYMARCH_MAX_ITER)
        # with the default settings a very grazing ray may exhaust max_iter (a miss for the
        # marcher): at most a couple of rays of 2000 may differ
        lever = np.linalg.norm(r) + DV
        assert np.linalg.norm(fe - fr) <= 1e-12 * F_FULL + 2 * w_max
        assert np.linalg.norm(me - mr) <= 1e-12 * F_FULL + 2 * w_max * lever
        # given enough steps the marcher converges on every ray: the only remaining difference
        # is the tolerance band (rays passing within tol = 1 um count as hits), empty here
        fr, mr = force_torque_raymarch(r, R, DV, RC, HC, GRID.dirs, GRID.weights,
                                       RAYMARCH_TOL, 200_000)
        assert np.allclose(fe, fr, rtol=0, atol=1e-14)
        # raymarch evaluates eqs. (27)-(28) literally; exact uses (d_V - r) x F
        assert np.allclose(me, mr, rtol=0, atol=1e-12 * lever * F_FULL)


@pytest.mark.parametrize("grid", [GRID, PAPER, BeamGrid.paper(7, 3), BeamGrid.accurate(5, 2)],
                         ids=["accurate", "paper", "paper-7x3", "accurate-5x2"])
def test_hull_shortcut_equals_the_full_ray_loop(grid):
    """The outer ring decides full impact exactly: random attitudes and offsets, from deep
    inside the full-impact region to partial and near-miss cases, give the loop's result."""
    rng = np.random.default_rng(11)
    hull = grid.hull
    f_full = grid.full_impact()
    n_full = 0
    for _ in range(400):
        R = np.ascontiguousarray(Rotation.random(random_state=rng).as_matrix())
        r = np.array([rng.uniform(-3, 3), -12.0 + rng.uniform(-4, 4), rng.uniform(-3, 3)])
        fe, me = force_torque_exact(r, R, DV, RC, HC, grid.dirs, grid.weights)
        fh, mh = force_torque_exact_hull(r, R, DV, RC, HC, grid.dirs, grid.weights, hull,
                                         f_full)
        # same rays, summed in another order: rounding only
        assert np.allclose(fh, fe, rtol=0, atol=1e-14)
        assert np.allclose(mh, me, rtol=0, atol=1e-12)
        n_full += bool(hit_flags_exact(r, R, DV, RC, HC, grid.dirs).all())
    assert 40 < n_full < 360  # both branches are exercised


def test_numpy_baseline_agrees_with_raymarch_kernel():
    for r, R in [*_partial_configs(4, seed=5), (np.array([1.0, -12.0, 0.0]), np.eye(3))]:
        fr, mr = force_torque_raymarch(r, R, DV, RC, HC, PAPER.dirs, PAPER.weights,
                                       RAYMARCH_TOL, RAYMARCH_MAX_ITER)
        fb, mb = force_torque_raymarch_numpy(r, R, DV, RC, HC, PAPER.dirs, PAPER.weights)
        assert np.allclose(fb, fr, rtol=1e-12, atol=1e-17)
        assert np.allclose(mb, mr, rtol=1e-12, atol=1e-16)


def test_line_force_against_dense_sampling():
    """The exact alpha intervals of one beta half-plane against 200001 sampled rays."""
    r = np.array([2.0, -12.0, 0.5])
    R = np.ascontiguousarray(Rotation.from_euler("yxz", [-45, -30, 10], degrees=True)
                             .as_matrix())
    q = R @ (np.array([0.0, -DV, 0.0]) - r)
    u, e1, e3 = -R[:, 1].copy(), R[:, 0].copy(), R[:, 2].copy()
    ta0, c = BEAM.tan_alpha0, BEAM.c
    alpha = np.linspace(0.0, BEAM.alpha0, 200001)
    dens = np.tan(alpha) / (ta0**2 * np.cos(alpha) ** 3) * np.exp(-c * np.tan(alpha) ** 2
                                                                   / (2 * ta0**2))
    checked = 0
    for beta in np.linspace(0.0, 2 * math.pi, 37)[:-1]:
        cb, sb = math.cos(beta), math.sin(beta)
        ax, rad = line_force(cb, sb, q, u, e1, e3, RC, 0.5 * HC, ta0, c, np.empty(8))
        dirs = np.column_stack((cb * np.sin(alpha), -np.cos(alpha), sb * np.sin(alpha)))
        hits = hit_flags_exact(r, R, DV, RC, HC, dirs)  # eq. (24) rays of this half-plane
        ax_ref = np.trapezoid(dens * np.cos(alpha) * hits, alpha)
        rad_ref = np.trapezoid(dens * np.sin(alpha) * hits, alpha)
        full = (-math.expm1(-0.5 * c)) / c
        assert ax == pytest.approx(ax_ref, abs=2e-5 * full)
        assert rad == pytest.approx(rad_ref, abs=2e-5 * full)
        checked += 0 < hits.mean() < 1
    assert checked >= 5  # several half-planes cross the silhouette


def test_accurate_mode_meets_1e4_near_the_silhouette():
    """Reference: the exact kernel on a 2500 x 2500 accurate grid (6.25 M rays)."""
    ref_grid = BeamGrid.accurate(2500, 2500)
    table = np.ascontiguousarray(Rotation.from_euler("YXZ", [-45, -30, 0], degrees=True)
                                 .as_matrix().T)
    end_on = np.ascontiguousarray(Rotation.from_euler("x", 90, degrees=True).as_matrix())
    cases = [(np.array([x, -12.0, 0.0]), table) for x in (1.5, 2.0, 3.0)]
    cases += [(np.array([1.5, -12.0, 0.7]), end_on),  # beam cut by the rim of a cap
              (np.array([2.3, -10.0, 0.0]), np.eye(3))]  # cut by a lateral generatrix
    cases += _partial_configs(3, seed=11)
    for r, R in cases:
        fa, ma = _accurate(r, R, 1e-7)
        fh, mh = force_torque_exact(r, R, DV, RC, HC, ref_grid.dirs, ref_grid.weights)
        frac = np.linalg.norm(fh) / F_FULL
        assert 0.02 < frac < 0.999
        assert np.linalg.norm(fa - fh) <= 1e-4 * np.linalg.norm(fh)
        assert np.linalg.norm(ma - mh) <= 1e-4 * np.linalg.norm(mh)


def test_accurate_diagnostics_and_tolerance():
    r = np.array([2.5, -12.0, 0.0])
    f, err, panels = accurate_integrate(r, np.eye(3), DV, RC, HC, BEAM.tan_alpha0, BEAM.c, 20,
                                        1e-7, 4000)
    full = 2 * math.pi * (-math.expm1(-3.0)) / 6.0
    assert err <= 1e-7 * full and panels >= 20
    f2, err2, panels2 = accurate_integrate(r, np.eye(3), DV, RC, HC, BEAM.tan_alpha0, BEAM.c,
                                           20, 1e-11, 20000)
    assert panels2 >= panels and err2 <= 1e-11 * full
    assert np.linalg.norm(f - f2) <= 1e-6 * np.linalg.norm(f2)
    # a miss: no force at all
    f3, _, _ = accurate_integrate(np.array([30.0, -12.0, 0.0]), np.eye(3), DV, RC, HC,
                                  BEAM.tan_alpha0, BEAM.c, 20, 1e-7, 4000)
    assert np.all(f3 == 0.0)


def test_scene_raymarch_matches_cylinder_and_sphere_analytic():
    r = np.array([2.0, -12.0, 0.0])
    R = np.ascontiguousarray(Rotation.from_euler("xyz", [20, 30, 40], degrees=True).as_matrix())
    scene = Union((Cylinder(RC, HC),)).scene()
    fs, ms = force_torque_raymarch_scene(r, R, DV, scene, scene_bounding_radius(scene),
                                         GRID.dirs, GRID.weights, RAYMARCH_TOL, 1000)
    fc, mc = force_torque_raymarch(r, R, DV, RC, HC, GRID.dirs, GRID.weights, RAYMARCH_TOL,
                                   1000)
    assert np.allclose(fs, fc, rtol=0, atol=1e-14) and np.allclose(ms, mc, rtol=0, atol=1e-13)
    # a sphere on the axis subtends alpha_s; choose alpha_s on a ring edge of the grid
    n_alpha, m = 50, 30
    alpha_s = BEAM.alpha0 * m / n_alpha
    g = BeamGrid.accurate(n_alpha, 16)
    dist = 8.0
    sph = Sphere(dist * math.sin(alpha_s)).scene()
    rs = np.array([0.0, -DV - dist, 0.0])
    f, mom = force_torque_raymarch_scene(rs, R, DV, sph, scene_bounding_radius(sph), g.dirs,
                                         g.weights, RAYMARCH_TOL, 1000)
    t = math.tan(alpha_s) ** 2 / (2 * BEAM.tan_alpha0**2)
    expected = 2 * math.pi * BEAM.k * (-math.expm1(-BEAM.c * t)) / BEAM.c
    assert f[1] == pytest.approx(-expected, rel=1e-12)
    assert np.linalg.norm(mom) < 1e-15  # forces through the sphere centre
    # a large box intercepts the whole beam
    box = Box(10.0, 2.0, 10.0).scene()
    f, _ = force_torque_raymarch_scene(np.array([0.3, -12.0, 0.0]), np.eye(3), DV, box,
                                       scene_bounding_radius(box), g.dirs, g.weights,
                                       RAYMARCH_TOL, 1000)
    assert f[1] == pytest.approx(-F_FULL, rel=1e-12)


@nb.njit
def _called_from_njit(r, R, dirs, weights):
    f, m = force_torque_exact(r, R, 1.0, 2.0, 12.0, dirs, weights)
    return f[1] + 0.0 * m[0]


def test_exact_kernel_is_callable_from_njit_with_read_only_grids():
    assert not GRID.dirs.flags.writeable
    fy = _called_from_njit(np.array([0.0, -12.0, 0.0]), np.eye(3), GRID.dirs, GRID.weights)
    assert fy == pytest.approx(-F_FULL, rel=1e-13)
