"""The IBS truth's right-hand side in scalars is the array form, bit for bit (issue 10).

``ibs_rhs`` sums the accelerations in scalars (issue 10 session 12: half the cost of an
evaluation). Its reference is the array form it replaced, kept below as it was (one array per
term, the core's array helpers), compiled like the truth. The two are compared exactly on
random states and inputs of every beam mode, with J2 and drag on and off and random COM
offsets, and over whole control intervals of the mission's integrator.
"""

import numba as nb
import numpy as np
import pytest

from proxops.astro.atmosphere import density_table
from proxops.astro.attitude import euler_rate, quat_rate
from proxops.astro.drag import accel_drag, air_relative_velocity, cylinder_frontal_area
from proxops.astro.gravity import accel_j2
from proxops.astro.rotations import mat3_vec, mat3t_vec
from proxops.ibs import BeamGrid
from proxops.ibs.kernels import force_torque_exact_hull
from proxops.numerics.integrators import TABLEAU, specialize
from proxops.sim.truth import ibs as T


@nb.njit(cache=True)
def _rhs_arrays(t, y, args):
    """``ibs_rhs`` before session 12 (array expressions), verbatim."""
    phys, inp, dirs, weights, hull, f_full, h_nodes, log_rho = args
    mu = phys[T._MU]
    dy = np.empty(20)
    r_c = y[0:3]
    v_c = y[3:6]
    r_t = y[6:9]
    v_t = y[9:12]
    q = y[12:16]
    w = y[16:19]
    m_c = y[19]
    m_t = phys[T._MT]
    rc_n = np.sqrt(r_c[0] ** 2 + r_c[1] ** 2 + r_c[2] ** 2)
    rt_n = np.sqrt(r_t[0] ** 2 + r_t[1] ** 2 + r_t[2] ** 2)
    a_c = -mu / (rc_n**3) * r_c
    a_t = -mu / (rt_n**3) * r_t
    if phys[T._J2ON] != 0.0:
        a_c += accel_j2(r_c, mu, phys[T._J2], phys[T._RE])
        a_t += accel_j2(r_t, mu, phys[T._J2], phys[T._RE])
    R_ic, r_ocyl, R_ib, R_cb = T._frames(y)
    if phys[T._DRAGON] != 0.0:
        vr_c = air_relative_velocity(r_c, v_c, phys[T._WE])
        rho_c = density_table(rc_n - phys[T._RE], h_nodes, log_rho)
        a_c += accel_drag(rho_c, vr_c, phys[T._AC], m_c, phys[T._CDC])
        vr_t = air_relative_velocity(r_t, v_t, phys[T._WE])
        rho_t = density_table(rt_n - phys[T._RE], h_nodes, log_rho)
        area_t = cylinder_frontal_area(mat3t_vec(R_ib, vr_t), phys[T._RC], phys[T._HC])
        a_t += accel_drag(rho_t, vr_t, area_t, m_t, phys[T._CDT])
    f_c = np.empty(3)
    f_c[0], f_c[1], f_c[2] = inp[T._FX], inp[T._FY], inp[T._FZ]
    a_c += mat3t_vec(R_ic, f_c) / m_c
    torque = np.zeros(3)
    mode = inp[T._BMODE]
    if mode != 0.0:
        if mode == 1.0:
            f_b, m_b = force_torque_exact_hull(r_ocyl, R_cb, phys[T._DV], phys[T._RC],
                                               phys[T._HC], dirs, weights, hull, f_full)
        else:
            f_b = inp[T._FB:T._FB + 3].copy()
            m_b = inp[T._MB:T._MB + 3].copy()
        s = inp[T._BSCALE]
        a_t += mat3t_vec(R_ic, f_b) * (s / m_t)
        if mode == 1.0:
            m_b = T.com_torque(m_b, mat3_vec(R_cb, f_b), phys[T._COMX:T._COMZ + 1])
        torque = s * m_b
    dy[0:3] = v_c
    dy[3:6] = a_c
    dy[6:9] = v_t
    dy[9:12] = a_t
    dy[12:16] = quat_rate(q, w)
    inertia = phys[T._IXX:T._IZZ + 1]
    dy[16:19] = euler_rate(w, inertia, torque)
    dy[19] = -inp[T._MDOT]
    return dy


_propagate_arrays = specialize(_rhs_arrays, "dop853_ibs_truth_test_arrays")


@pytest.fixture(scope="module")
def truth():
    grid = BeamGrid.paper(100, 20)
    tr = T.IbsTruth(T.IbsTruthParameters(com_offset=(0.3, -0.2, 0.5)), grid)
    r_c = np.array([7.2e6, 0.0, 0.0])
    v_c = np.array([0.0, 7.44e3 * 0.6, 7.44e3 * 0.8])
    y0 = T.pack_state(r_c, v_c, r_c + np.array([0.0, -7.2, -9.6]),  # 12 m behind
                      v_c + np.array([0.0, 0.0, 1e-3]),
                      np.array([0.9, 0.1, 0.3, 0.2]) / np.sqrt(0.95),
                      np.array([0.01, -0.02, 0.004]), 500.0)
    return tr, y0


def _args(tr, inp, phys):
    return (phys, inp, tr.grid.dirs, tr.grid.weights, tr._hull, tr._f_full, tr._h_nodes,
            tr._log_rho)


def test_rhs_equals_the_array_form_bit_for_bit(truth):
    tr, y0 = truth
    rng = np.random.default_rng(7)
    hits = {"full": 0, "partial": 0, "none": 0}
    for trial in range(3000):
        y = y0.copy()
        y[0:3] += rng.normal(0.0, 1e3, 3)
        y[6:9] = y[0:3] + (y0[6:9] - y0[0:3]) + rng.normal(0.0, 2.0, 3)
        y[3:6] += rng.normal(0.0, 1.0, 3)
        y[9:12] = y[3:6] + rng.normal(0.0, 1e-2, 3)
        y[12:16] = rng.normal(0.0, 1.0, 4)
        y[16:19] = rng.normal(0.0, 0.05, 3)
        y[19] = 500.0 * (1.0 + 0.1 * rng.uniform(-1.0, 1.0))
        inp = np.zeros(T._NIN)
        inp[T._BMODE] = (0.0, 1.0, 2.0)[trial % 3]
        inp[T._BSCALE] = 1.0 + 0.05 * rng.uniform(-1.0, 1.0)
        inp[0:4] = rng.normal(0.0, 0.1, 4)
        inp[6:12] = rng.normal(0.0, 0.1, 6)
        phys = tr._phys.copy()
        phys[T._J2ON] = float(trial % 7 != 0)
        phys[T._DRAGON] = float(trial % 11 != 0)
        phys[T._COMX:T._COMZ + 1] = rng.normal(0.0, 0.5, 3)
        args = _args(tr, inp, phys)
        if inp[T._BMODE] == 1.0:  # which branch of the beam kernel the state takes
            f = np.linalg.norm(tr.beam_force_torque(y)[0])
            full = np.linalg.norm(tr._f_full)
            hits["none" if f == 0.0 else "full" if f == full else "partial"] += 1
        a = _rhs_arrays(0.0, y, args)
        b = T.ibs_rhs(0.0, y, args)
        assert np.array_equal(a, b), (trial, np.nonzero(a != b)[0])
    assert min(hits.values()) > 50, hits  # every branch of the kernel compared


def test_integrated_interval_equals_the_array_form(truth):
    tr, y0 = truth
    inp = np.zeros(T._NIN)
    inp[T._BMODE], inp[T._BSCALE], inp[T._FY], inp[T._MDOT] = 1.0, 1.03, -0.02, 1e-6
    args = _args(tr, inp, tr._phys)
    y_a = y_b = y0
    for _ in range(5):  # five 120-s intervals, the step size carried over as in the mission
        y_a, h_a, n_a, s_a = _propagate_arrays(0.0, y_a, 120.0, args, tr.rtol, tr.atol, -1.0,
                                               np.inf, TABLEAU)
        y_b, h_b, n_b, s_b = T.propagate_ibs(0.0, y_b, 120.0, args, tr.rtol, tr.atol, -1.0,
                                             np.inf, TABLEAU)
        assert s_a == s_b == 0 and n_a == n_b and h_a == h_b
        assert np.array_equal(y_a, y_b)
