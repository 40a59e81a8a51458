"""CRTBP dynamics, the NRHO corrector (Table 4.1) and the RTBP LVLH relative model."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.crtbp import (
    EARTH_MOON,
    correct_halo,
    jacobi_constant,
    lvlh_frame,
    nrho,
    propagate,
    propagate_stm,
    relative_stm_table,
)
from proxops.astro.crtbp.lvlh import synodic_state_matrix
from proxops.astro.crtbp.periodic import CorrectorError, halo_by_period, resonant_period_days
from proxops.validation import InputError

MU = EARTH_MOON.beta


@pytest.fixture(scope="module")
def orbit41():
    return nrho("4:1")


def _scipy_rhs(t, s):  # independent CRTBP right-hand side for the cross-checks
    x, y, z, vx, vy, vz = s
    r1 = np.sqrt((x + MU) ** 2 + y**2 + z**2)
    r2 = np.sqrt((x - 1 + MU) ** 2 + y**2 + z**2)
    return [vx, vy, vz,
            x + 2 * vy - (1 - MU) * (x + MU) / r1**3 - MU * (x - 1 + MU) / r2**3,
            y - 2 * vx - (1 - MU) * y / r1**3 - MU * y / r2**3,
            -(1 - MU) * z / r1**3 - MU * z / r2**3]


def test_table_4_1_orbit(orbit41):
    # thesis Table 4.1: kappa 1.625, T 7.375 d, h_p 3996.7 km, h_a 74103 km
    assert orbit41.period_days == pytest.approx(7.375, abs=1e-9)
    assert abs(orbit41.stability_index - 1.625) < 0.01
    assert orbit41.perilune_altitude_km == pytest.approx(3996.7, rel=0.01)
    assert orbit41.apolune_altitude_km == pytest.approx(74103.0, rel=0.01)
    # notes 10.3 independent values
    assert orbit41.state0[[0, 2, 4]] == pytest.approx([1.0360812581, -0.1903758179,
                                                       -0.1319329810], abs=1e-8)


def test_orbit_closes_and_matches_scipy(orbit41):
    s1 = propagate(orbit41.state0, 0.0, orbit41.period, MU, tol=1e-13)
    assert np.max(np.abs(s1 - orbit41.state0)) < 1e-9
    sol = solve_ivp(_scipy_rhs, (0, orbit41.period), orbit41.state0, method="DOP853",
                    rtol=1e-13, atol=1e-14)
    assert np.max(np.abs(sol.y[:, -1] - orbit41.state0)) < 1e-8


def test_jacobi_constant_conserved(orbit41):
    ts = np.linspace(0, orbit41.period, 9)
    states = np.array([propagate(orbit41.state0, 0.0, t, MU, tol=1e-13) for t in ts])
    c = jacobi_constant(states, MU)
    assert np.ptp(c) < 1e-10
    assert c[0] == pytest.approx(3.0342855, abs=1e-6)  # notes 10.3


def test_monodromy_and_stability(orbit41):
    ev = orbit41.eigenvalues
    # reciprocal real pair, negative (notes 10.3), a unit pair and a unit-circle pair
    assert ev[0].real < -1 and abs(ev[0].imag) < 1e-12
    assert abs(ev[0] * ev[-1] - 1) < 1e-6
    assert np.sort(np.abs(ev))[1:5] == pytest.approx(np.ones(4), abs=1e-4)
    _, M = propagate_stm(orbit41.state0, 0.0, orbit41.period, MU, tol=1e-13)
    assert np.allclose(M, orbit41.monodromy, rtol=1e-6, atol=1e-6)


def test_stm_against_finite_differences():
    s0 = nrho("4:1").perilune_state
    t1 = 0.05
    _, Phi = propagate_stm(s0, 0.0, t1, MU, tol=1e-13)
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1e-7
        fd[:, j] = (propagate(s0 + e, 0, t1, MU, tol=1e-13)
                    - propagate(s0 - e, 0, t1, MU, tol=1e-13)) / 2e-7
    assert np.allclose(Phi, fd, rtol=1e-5, atol=1e-6)


def test_nine_two_orbit():
    o = nrho("9:2")
    assert o.stability_index == pytest.approx(1.3197, abs=2e-3)
    assert o.perilune_altitude_km == pytest.approx(1494.0, rel=0.01)


def test_bad_periods_and_corrector():
    with pytest.raises(InputError, match=r"period_days = 12\.0"):
        halo_by_period(12.0)
    with pytest.raises(InputError, match="resonance"):
        resonant_period_days("four")
    with pytest.raises(CorrectorError, match=r"period = 1\.7: \(non-dimensional, 7\.382 d\) "
                       r"halo corrector did not converge after 3 iterations \(residual"):
        correct_halo((0.9, -0.05, 0.5), 1.7, max_iter=3)
    assert resonant_period_days("4:1") == 7.375


@pytest.mark.parametrize("j_axis", ["anti-momentum", "momentum"])
def test_lvlh_state_matrix_equals_transformed_synodic_jacobian(orbit41, j_axis):
    # notes 2.2 [VER]: A_L (formulas with the jerk fix) = T' T^-1 + T A_S T^-1, for both
    # readings of (2.52) (formula: j_L = -h/|h|; prose: j_L = +h/|h|)
    s = orbit41.perilune_state
    fr = lvlh_frame(s, MU, j_axis)
    h = 1e-5
    Tp = lvlh_frame(propagate(s, 0, h, MU, tol=1e-14), MU, j_axis).T
    # backward: propagate the reversed-time trajectory via symmetry (B.2)
    Gs = np.array([1, -1, 1, -1, 1, -1.0])
    Tm = lvlh_frame(Gs * propagate(Gs * s, 0, h, MU, tol=1e-14), MU, j_axis).T
    Tdot = (Tp - Tm) / (2 * h)
    A_ref = Tdot @ np.linalg.inv(fr.T) + fr.T @ synodic_state_matrix(s, MU) @ np.linalg.inv(fr.T)
    A = fr.state_matrix()
    assert np.allclose(A, A_ref, rtol=1e-6, atol=1e-6 * np.max(np.abs(A_ref)))
    # the axes straight from (2.52): k_L towards the Moon, j_L = -+ h/|h|, i_L = j_L x k_L
    r = s[:3] - np.array([1 - MU, 0, 0])
    hv = np.cross(r, s[3:])
    sgn = -1.0 if j_axis == "anti-momentum" else 1.0
    assert fr.C[2] == pytest.approx(-r / np.linalg.norm(r), abs=1e-12)
    assert fr.C[1] == pytest.approx(sgn * hv / np.linalg.norm(hv), abs=1e-12)
    assert fr.C[0] == pytest.approx(np.cross(fr.C[1], fr.C[2]), abs=1e-12)
    # at perilune i_L is the velocity direction +j_S (notes 2.2); -j_S in the prose's axes
    assert fr.C[0] == pytest.approx([0, -sgn, 0], abs=1e-9)


@pytest.mark.parametrize("j_axis", ["anti-momentum", "momentum"])
def test_lvlh_stm_against_nonlinear_truth(orbit41, j_axis):
    # notes 11.12(c): STM vs finite differences of the nonlinear relative truth, 1 m, 9 min
    # (the truth's LVLH axes and the table's must be the same frame for either j_axis)
    from proxops.sim.truth.nrho import NrhoTruth, NrhoTruthParameters

    tab = relative_stm_table(orbit41, 0.5 * orbit41.period, 270.0, 2, j_axis=j_axis)
    truth = NrhoTruth(NrhoTruthParameters(j_axis=j_axis))
    fd = np.empty((6, 6))
    for j in range(6):
        d = np.zeros(6)
        d[j] = 1.0 if j < 3 else 1e-3
        outs = []
        for sgn in (1, -1):
            y0 = truth.initial_state(tab.target_nd[0], sgn * d)
            truth.reset_step()
            outs.append(truth.relative_lvlh(truth.propagate(0.0, y0, 540.0)))
        fd[:, j] = (outs[0] - outs[1]) / (2 * d[j])
    Phi = tab.phi(2, 0)
    assert np.allclose(Phi, fd, rtol=1e-5, atol=1e-6 * np.abs(Phi).max())
