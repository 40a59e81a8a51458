"""Truth propagator of the IBS system: accuracy and conservation checks (issue 2, Sec. 2)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from proxops import InputError
from proxops.astro.constants import MU_EARTH
from proxops.astro.elements import coe_from_rv
from proxops.astro.frames import eci_to_lvlh, lvlh_to_eci
from proxops.astro.gravity import j2_nodal_rate, j2_potential
from proxops.ibs import BeamGrid
from proxops.sim.truth.ibs import IbsTruth, IbsTruthParameters, TruthInputs, pack_state

R_T0 = np.array([7217.14e3, 0.0, 0.0])  # paper Table 7
V_T0 = np.array([0.0, 2.420e3, 7.029e3])
Q0 = np.array([0.5, 0.5, 0.5, 0.5])
W0 = np.radians([0.0347, 0.0, 0.1970])


def _initial_state(offset_tlvlh=(0.0, 12.0, 0.0)):
    r_c, v_c = lvlh_to_eci(np.asarray(offset_tlvlh), np.zeros(3), R_T0, V_T0)
    return pack_state(r_c, v_c, R_T0, V_T0, Q0, W0, 500.0)


@pytest.fixture(scope="module")
def grid():
    return BeamGrid.paper(100, 20)


def test_against_scipy_dop853_one_day(grid):
    """Our compiled DOP853 vs SciPy DOP853 at rtol 1e-12, one day, J2 + drag, no beam."""
    truth = IbsTruth(IbsTruthParameters(), grid, "us76")
    inputs = TruthInputs(beam="off")
    y0 = _initial_state()
    y1 = truth.propagate(0.0, y0, 86400.0, inputs)
    args = truth.args(inputs)
    from proxops.sim.truth.ibs import ibs_rhs

    ref = solve_ivp(lambda t, y: ibs_rhs(t, y, args), (0.0, 86400.0), y0, method="DOP853",
                    rtol=1e-12, atol=1e-12 * np.maximum(1.0, np.abs(y0)))
    y_ref = ref.y[:, -1]
    rel = (y1[0:3] - y1[6:9]) - (y_ref[0:3] - y_ref[6:9])
    assert np.linalg.norm(rel) < 1e-3  # below 1 mm
    assert np.linalg.norm(y1[6:9] - y_ref[6:9]) < 0.05  # absolute position, 5 cm after a day


def test_two_body_conserves_energy_and_angular_momentum(grid):
    params = IbsTruthParameters(use_j2=False, use_drag=False)
    truth = IbsTruth(params, grid, "us76")
    y0 = _initial_state()
    y1 = truth.propagate(0.0, y0, 86400.0, TruthInputs(beam="off"))
    for sl in (slice(0, 3), slice(6, 9)):
        vs = slice(sl.start + 3, sl.stop + 3)
        e0 = 0.5 * y0[vs] @ y0[vs] - MU_EARTH / np.linalg.norm(y0[sl])
        e1 = 0.5 * y1[vs] @ y1[vs] - MU_EARTH / np.linalg.norm(y1[sl])
        assert abs(e1 / e0 - 1.0) < 1e-10
        h0, h1 = np.cross(y0[sl], y0[vs]), np.cross(y1[sl], y1[vs])
        assert np.linalg.norm(h1 - h0) / np.linalg.norm(h0) < 1e-10
    # torque-free attitude: rotational kinetic energy and |H| conserved
    inertia = truth._phys[10:13]
    # (body-rate absolute tolerance 1e-12 rad/s on rates of ~3.5e-3 rad/s)
    assert np.isclose(inertia @ y1[16:19] ** 2, inertia @ y0[16:19] ** 2, rtol=1e-7)
    assert np.isclose(np.linalg.norm(inertia * y1[16:19]), np.linalg.norm(inertia * y0[16:19]),
                      rtol=1e-7)


def test_j2_energy_and_nodal_drift(grid):
    params = IbsTruthParameters(use_drag=False)
    truth = IbsTruth(params, grid, "us76")
    y0 = _initial_state()
    el0 = coe_from_rv(R_T0, V_T0)
    period = 2 * np.pi * np.sqrt(el0.a**3 / MU_EARTH)
    n_orbits = 15
    y1 = truth.propagate(0.0, y0, n_orbits * period, TruthInputs(beam="off"))
    # total energy with the J2 potential is conserved
    e0 = 0.5 * V_T0 @ V_T0 - MU_EARTH / np.linalg.norm(R_T0) + j2_potential(R_T0)
    e1 = 0.5 * y1[9:12] @ y1[9:12] - MU_EARTH / np.linalg.norm(y1[6:9]) + j2_potential(y1[6:9])
    assert abs(e1 / e0 - 1.0) < 1e-10
    el1 = coe_from_rv(y1[6:9], y1[9:12])
    d_raan = (el1.raan - el0.raan + np.pi) % (2 * np.pi) - np.pi
    drift = d_raan / (n_orbits * period)
    expected = j2_nodal_rate(el0.a, el0.e, el0.inc)
    # osculating elements at equal argument of latitude: short-period terms mostly cancel
    assert drift == pytest.approx(expected, rel=0.03)


def test_beam_accelerates_target_along_minus_y(grid):
    """Full impact: the target accelerates by F_ITT/m_T along -y of CLVLH."""
    truth = IbsTruth(IbsTruthParameters(use_j2=False, use_drag=False), grid, "us76")
    y0 = _initial_state()
    on = truth.rhs(0.0, y0, TruthInputs(beam="kernel"))
    off = truth.rhs(0.0, y0, TruthInputs(beam="off"))
    from proxops.astro.frames import lvlh_dcm

    R = lvlh_dcm(y0[0:3], y0[3:6])
    da = R @ (on[9:12] - off[9:12])
    f_full = 2 * np.pi * 2.18e-25 * 4.13e15 * 0.1894**2 * 71580**2 * (1 - np.exp(-3)) / 6
    assert da[1] == pytest.approx(-f_full / 9000.0, rel=2e-3)
    assert abs(da[0]) < 1e-3 * abs(da[1]) and abs(da[2]) < 1e-3 * abs(da[1])
    # beam noise scales the force
    scaled = truth.rhs(0.0, y0, TruthInputs(beam="kernel", beam_scale=1.05))
    assert np.allclose(R @ (scaled[9:12] - off[9:12]), 1.05 * da, rtol=1e-8)


def test_thrust_and_mass_flow_inputs(grid):
    truth = IbsTruth(IbsTruthParameters(use_j2=False, use_drag=False), grid, "us76")
    y0 = _initial_state()
    f = np.array([0.05, -0.1, 0.02])
    d = truth.rhs(0.0, y0, TruthInputs(thrust_clvlh=f, mass_flow=1e-5, beam="off"))
    d0 = truth.rhs(0.0, y0, TruthInputs(beam="off"))
    from proxops.astro.frames import lvlh_dcm

    R = lvlh_dcm(y0[0:3], y0[3:6])
    assert np.allclose(R @ (d[3:6] - d0[3:6]), f / 500.0, rtol=1e-12)
    assert d[19] == -1e-5
    # relative motion in the chaser LVLH follows the thrust over a short interval
    y1 = truth.propagate(0.0, y0, 10.0, TruthInputs(thrust_clvlh=f, mass_flow=1e-5, beam="off"))
    assert y1[19] == pytest.approx(500.0 - 1e-4, abs=1e-12)
    rho, _ = eci_to_lvlh(y1[0:3], y1[3:6], y1[6:9], y1[9:12])
    # independent prediction: the HCW model (c = 0) with the same acceleration (mass change
    # over 10 s is 2e-7 relative); nonlinear and eccentricity terms are far below 1e-6 m here
    from proxops.control.hcw import discretize

    el = coe_from_rv(R_T0, V_T0)
    model = discretize(np.sqrt(MU_EARTH / el.a**3), 0.0, 10.0)
    x_pred = model.A @ np.array([0, 12.0, 0, 0, 0, 0]) + model.B @ (f / 500.0)
    assert np.allclose(rho, x_pred[:3], atol=2e-6)


def test_bad_truth_inputs(grid):
    with pytest.raises(InputError, match="target_mass"):
        IbsTruthParameters(target_mass=0.0)
    with pytest.raises(InputError, match="chaser_mass"):
        pack_state(R_T0, V_T0, R_T0, V_T0, Q0, W0, -1.0)
    with pytest.raises(InputError, match="q_target"):
        pack_state(R_T0, V_T0, R_T0, V_T0, [1.0, 1.0, 0, 0], W0, 500.0)
    with pytest.raises(InputError, match="r_chaser"):
        pack_state([np.nan, 0, 0], V_T0, R_T0, V_T0, Q0, W0, 500.0)
    truth = IbsTruth(IbsTruthParameters(), grid, "us76")
    with pytest.raises(InputError, match="beam"):
        truth.propagate(0.0, _initial_state(), 1.0, TruthInputs(beam="laser"))
    with pytest.raises(InputError, match="atmosphere"):
        IbsTruth(IbsTruthParameters(), grid, "isa-magic")
