"""Approach by Algorithm 7 on the J2 + drag truth (thesis Sec. 5.6.1) and the thruster-aware SDP
(saturation, minimum impulse bit, d0 in the plan) that makes it acquire S_D."""

import numpy as np
import pytest

from proxops import InputError
from proxops.astro.relative import LeaderOrbit, state_to_d
from proxops.control.impulsive import (
    GlobalStableConfig,
    GlobalStableController,
    HoverBox,
    ImpulseLimits,
    in_admissible_set,
    simulate_linear,
    solve_global_sdp,
)
from proxops.scenarios.hovering import load_scenario
from proxops.scenarios.hovering.mission import approach, build_truth

BOX = HoverBox.thesis()
LIM = ImpulseLimits(1e-3, 0.1)
FAR = np.array([0.0, -40.0, 0.0, 434.0, 326.0, 0.0])  # d after the first d0 step, e0 = 0.0857


def test_saturated_sdp_keeps_impulses_admissible_and_lands_when_reachable():
    o = LeaderOrbit.from_perigee_altitude(650e3, 0.0857, r_e=6378.14e3)
    free = solve_global_sdp(FAR, 0.1, o, BOX)
    assert np.linalg.norm(free.impulses, axis=1).max() > 0.3  # the printed plan: 30+ cm/s
    sat = solve_global_sdp(FAR, 0.1, o, BOX, dv_max=LIM.dv_max)
    assert sat.status == "optimal"
    assert np.linalg.norm(sat.impulses, axis=1).max() <= LIM.dv_max * (1 + 1e-5)
    assert sat.slack.sum() > 1.0  # S_D out of reach in one sequence: soft landing
    near = np.array([0.0, -10.0, 12.0, 120.0, 20.0, -12.0])
    sol = solve_global_sdp(near, 0.1, o, BOX, dv_max=LIM.dv_max)
    ref = solve_global_sdp(near, 0.1, o, BOX)
    assert sol.slack.max() < 1e-5
    assert in_admissible_set(sol.d_final, BOX, o.e, tol=1e-3)
    assert np.abs(sol.impulses).sum() == pytest.approx(np.abs(ref.impulses).sum(), rel=1e-3)
    with pytest.raises(InputError, match="dv_min"):
        solve_global_sdp(near, 0.1, o, BOX, dv_min=1e-3)


@pytest.mark.parametrize("e", [0.0245, 0.4])
def test_bit_aware_sdp_plans_only_executable_impulses(e):
    o = LeaderOrbit.from_perigee_altitude(650e3, e, r_e=6378.14e3)
    rng = np.random.default_rng(5)
    target = BOX.shrunk(0.01)
    for k in range(6):
        # just outside S_D (corrections around the bit) or far out
        d = np.array([0.3, -20.4, 5.7, 107.7, 20.4, -13.8]) if k < 3 else np.array(
            [0.2, *rng.uniform(-60, 60, 2), rng.uniform(0, 300), *rng.uniform(-60, 60, 2)])
        d[1:] += rng.normal(0, 0.5, 5) if k < 3 else 0.0
        nu = rng.uniform(0, 2 * np.pi)
        sol = solve_global_sdp(d, nu, o, target, dv_max=LIM.dv_max, dv_min=LIM.dv_min,
                               null_d0=True)
        n = np.linalg.norm(sol.impulses, axis=1)
        ok = (n >= LIM.dv_min) & (n <= LIM.dv_max * (1 + 1e-5))
        assert np.all((n <= 1e-3 * LIM.dv_min) | ok)
        assert abs(sol.d_final[0]) < 1e-6 or n[0] <= 1e-3 * LIM.dv_min  # d0 nulled by dV_1
        if sol.slack.max() < 1e-6 and not in_admissible_set(d, target, e):
            assert np.any(n >= LIM.dv_min)  # never "stuck below the bit" outside S_D
            assert in_admissible_set(sol.d_final, BOX, e, tol=1e-3)


def test_thruster_aware_controller_acquires_on_the_linear_model():
    o = LeaderOrbit.from_perigee_altitude(650e3, 0.0857, r_e=6378.14e3)
    cfg = GlobalStableConfig(plan_limits=True, null_d0_in_plan=True)
    ctrl = GlobalStableController(o, BOX, LIM, cfg)
    run = simulate_linear(ctrl, o, np.array([400.0, 300.0, -40.0, 0, 0, 0]), 0.0, 1.5, BOX,
                          n_sub=1)
    assert "in_set" in run.modes
    i = run.modes.index("in_set")
    assert in_admissible_set(state_to_d(run.states[i], run.nu[i], o), BOX, o.e, tol=1e-3)
    for _, _, dv, _ in run.impulses:
        assert LIM.dv_min <= np.linalg.norm(dv) <= LIM.dv_max + 1e-12


@pytest.mark.parametrize("e0", [0.0245, 0.0857, 0.1959, 0.4041])
def test_approach_acquires_admissible_set_on_the_truth(e0):
    """These e0 did not acquire S_D within 4 orbits with the printed Algorithm 7 (the 0.0857
    case diverged); with the thruster-aware plan they do, in well under 4 orbits."""
    sc = load_scenario().with_changes(parameters={"e0": e0})
    assert sc.controller.approach_plan == "limits"
    truth = build_truth(sc)[0]
    ap = approach(sc, truth)
    assert ap.acquired
    orb, _ = truth.leader_orbit(ap.y)
    assert ap.t < 3.0 * orb.period
    x, nu_s = ap.run.states[-1], ap.run.nu[-1]
    lim = ImpulseLimits(sc.parameters.dv_min_m_s, sc.parameters.dv_max_m_s)
    assert in_admissible_set(state_to_d(x, nu_s, LeaderOrbit(ap.a[-1], ap.e[-1], orb.mu)),
                             BOX, ap.e[-1], tol=1e-6)
    for _, _, dv, _ in ap.run.impulses:
        assert lim.dv_min <= np.linalg.norm(dv) <= lim.dv_max + 1e-12
    assert ap.run.fuel_l1 < 1.5


def test_global_d0_in_plan_setting_reaches_the_periodic_controller():
    from proxops.scenarios.hovering.mission import make_controller

    sc = load_scenario(controller="global")
    orbit = build_truth(sc)[1]
    assert make_controller(sc, orbit).config.null_d0_in_plan is False
    sc2 = sc.with_changes(controller={"global_d0_in_plan": True})
    ctrl = make_controller(sc2, orbit)
    assert ctrl.config.null_d0_in_plan is True and ctrl.config.always_run is True
    with pytest.raises(InputError, match="global_d0_in_plan"):
        sc.with_changes(controller={"global_d0_in_plan": "yes"})
