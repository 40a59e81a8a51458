"""The NRHO truth with elliptic primaries (thesis (2.19), Sec. 4.5.1) against an inertial
integration: the Earth-Moon two-body orbit, target and chaser under Newtonian gravity, then
rotated into the synodic frame S (independent of the truth's rotating-frame equations)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops.astro.crtbp import EARTH_MOON, nrho
from proxops.sim.truth.nrho import NrhoTruth, NrhoTruthParameters

MU1, MU2 = EARTH_MOON.mu1_m3_s2, EARTH_MOON.mu2_m3_s2
BETA = EARTH_MOON.beta


def _rhs(t, y):
    # y = [r_EM, v_EM, r_t, v_t, r_c, v_c] inertial, barycentre fixed at the origin
    r, v = y[0:3], y[3:6]
    dy = np.empty(18)
    dy[0:3], dy[3:6] = v, -(MU1 + MU2) * r / np.linalg.norm(r) ** 3
    earth, moon = -BETA * r, (1.0 - BETA) * r
    for o in (6, 12):
        p = y[o:o + 3]
        a = -MU1 * (p - earth) / np.linalg.norm(p - earth) ** 3
        a -= MU2 * (p - moon) / np.linalg.norm(p - moon) ** 3
        dy[o:o + 3], dy[o + 3:o + 6] = y[o + 3:o + 6], a
    return dy


def _to_synodic(r_em, v_em, r, v):
    # S: x along Earth -> Moon, z along the Earth-Moon angular momentum, rotating with it
    ex = r_em / np.linalg.norm(r_em)
    ez = np.cross(r_em, v_em)
    ez /= np.linalg.norm(ez)
    R = np.array([ex, np.cross(ez, ex), ez])  # I -> S
    w = np.linalg.norm(np.cross(r_em, v_em)) / np.dot(r_em, r_em)
    return R @ r, R @ (v - np.cross(w * ez, r))


@pytest.mark.parametrize("f0_deg", [0.0, 90.0])
def test_elliptic_truth_against_an_inertial_integration(f0_deg):
    e, hours = 0.0554006, 6.0
    truth = NrhoTruth(NrhoTruthParameters(elliptic=True, eccentricity=e,
                                          moon_true_anomaly_deg=f0_deg))
    y0 = truth.initial_state(nrho("4:1").perilune_state, [400.0, 200.0, 200.0, 0.1, 0.0, 0.1])
    y1 = truth.propagate(0.0, y0, hours * 3600.0)
    # the Earth-Moon orbit at true anomaly f0 (a = D), in I = S at t = 0
    a, f0 = EARTH_MOON.length_m, np.radians(f0_deg)
    slr = a * (1 - e * e)
    d = slr / (1 + e * np.cos(f0))
    vr, vt = np.sqrt((MU1 + MU2) / slr) * e * np.sin(f0), np.sqrt((MU1 + MU2) * slr) / d
    r_em, v_em = np.array([d, 0.0, 0.0]), np.array([vr, vt, 0.0])
    w0 = vt / d
    state = [r_em, v_em]
    for r_s, v_s in ((y0[0:3], y0[3:6]), (y0[0:3] + y0[6:9], y0[3:6] + y0[9:12])):
        state += [r_s, v_s + np.cross([0.0, 0.0, w0], r_s)]
    sol = solve_ivp(_rhs, (0.0, hours * 3600.0), np.concatenate(state), method="DOP853",
                    rtol=1e-13, atol=1e-9)
    yi = sol.y[:, -1]
    rt, vtg = _to_synodic(yi[0:3], yi[3:6], yi[6:9], yi[9:12])
    rc, vc = _to_synodic(yi[0:3], yi[3:6], yi[12:15], yi[15:18])
    assert np.allclose(y1[0:3], rt, rtol=0, atol=1e-2)     # target [m]
    assert np.allclose(y1[3:6], vtg, rtol=0, atol=1e-7)    # [m/s]
    assert np.allclose(y1[6:9], rc - rt, rtol=0, atol=2e-3)  # chaser - target [m]
    assert np.allclose(y1[9:12], vc - vtg, rtol=0, atol=1e-7)
    # the Moon's phase: the truth's true anomaly advanced as the two-body orbit's
    f1 = np.arctan2(np.cross([1.0, 0, 0], yi[0:3])[2], yi[0]) + f0
    assert np.mod(y1[12] - f1 + np.pi, 2 * np.pi) - np.pi == pytest.approx(0.0, abs=1e-9)
    # power of the check: the chaser's motion relative to the target with circular primaries
    # (the CRTBP truth, same initial state) differs by > 20x the relative tolerance
    circ = NrhoTruth(NrhoTruthParameters(elliptic=False))
    yc = circ.propagate(0.0, circ.initial_state(nrho("4:1").perilune_state,
                                                [400.0, 200.0, 200.0, 0.1, 0.0, 0.1]),
                        hours * 3600.0)
    assert np.max(np.abs(yc[6:9] - (rc - rt))) > 20 * 2e-3
