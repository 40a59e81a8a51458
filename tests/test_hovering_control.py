"""Single-impulse laws, the global stable SDP controller and the event-based controller
(thesis Sec. 5.4, App. D) on the linear Keplerian model."""

import numpy as np
import pytest

from proxops import InputError
from proxops.astro.relative import LeaderOrbit, d_to_state, positions_from_d, state_to_d
from proxops.control.impulsive import (
    EventBasedConfig,
    EventBasedController,
    GlobalStableConfig,
    GlobalStableController,
    HoverBox,
    ImpulseLimits,
    coupled_law,
    in_admissible_set,
    in_admissible_xz,
    in_admissible_y,
    in_plane_law,
    limit_impulse,
    out_of_plane_law,
    reach_in_plane,
    reach_out_of_plane,
    simulate_linear,
    solve_global_sdp,
    threshold_bound,
)

BOX = HoverBox.thesis()
LIM = ImpulseLimits(1e-3, 0.1)  # thesis Sec. 5.6.2: 0.1 cm/s and 10 cm/s
ORBIT = LeaderOrbit.from_perigee_altitude(650e3, 0.004, r_e=6378.14e3)  # thesis Sec. 5.6.1


def _first_window(d, orbit, plane, lim=LIM):
    for k in range(720):
        nu = np.radians(0.5 * k)
        r = (reach_in_plane(d, nu, orbit, BOX, lim) if plane == "xz"
             else reach_out_of_plane(d, nu, orbit, BOX, lim))
        if r.L > 0:
            return nu, r
    raise AssertionError("no window")


@pytest.mark.parametrize("e", [0.004, 0.3])
def test_out_of_plane_law(e):
    o = LeaderOrbit(7.1e6 / (1 - e), e)
    d = np.array([0.0, 5, 5, 100, -30.0, 22.0])
    _, r = _first_window(d, o, "y")
    lam = out_of_plane_law(r)
    assert LIM.dv_min <= abs(lam) <= LIM.dv_max
    d_plus = d.copy()
    d_plus[4:6] += lam * r.b
    assert in_admissible_y(d_plus, BOX, e, tol=1e-6)
    # no admissible impulse inside the limits is smaller (fine scan)
    for lam_s in np.linspace(-LIM.dv_max, LIM.dv_max, 4001):
        ds = d.copy()
        ds[4:6] += lam_s * r.b
        if abs(lam_s) >= LIM.dv_min and in_admissible_y(ds, BOX, e, tol=0.0):
            assert abs(lam_s) >= abs(lam) - 1e-9
    assert np.array_equal(r.impulse(lam), [0.0, lam, 0.0])


@pytest.mark.parametrize("e", [0.004, 0.3])
def test_in_plane_law(e):
    o = LeaderOrbit(7.1e6 / (1 - e), e)
    d = np.array([0.2, 12.0, 12.0, 100.0, 0.0, 0.0])
    _, r = _first_window(d, o, "xz")
    lam = in_plane_law(r)
    dv = r.impulse(lam)
    assert dv[1] == 0.0
    assert LIM.dv_min * (1 - 1e-9) <= np.linalg.norm(dv) <= LIM.dv_max * (1 + 1e-9)
    d_plus = r.p + lam * r.q
    assert d_plus[0] == 0.0 and in_admissible_xz(d_plus, BOX, e, tol=1e-5)
    cost = np.abs(dv).sum()
    for lo, hi in r.intervals:  # the L1 optimum over the feasible lambdas (eq. 5.68)
        for lam_s in np.linspace(lo, hi, 501):
            assert np.abs(r.impulse(lam_s)).sum() >= cost - 1e-12


def test_coupled_law_and_its_fallback():
    e = 0.1
    o = LeaderOrbit(7.1e6 / (1 - e), e)
    d = np.array([0.1, 17.0, 16.0, 112.0, -28.0, 20.0])
    hits = 0
    for k in range(360):
        nu = np.radians(k)
        rxz = reach_in_plane(d, nu, o, BOX, LIM)
        ry = reach_out_of_plane(d, nu, o, BOX, LIM)
        if rxz.L == 0 or ry.L == 0:
            continue
        sol = coupled_law(rxz, ry, LIM)
        if sol is None:
            continue
        hits += 1
        dv = rxz.impulse(sol[0]) + ry.impulse(sol[1])
        assert LIM.dv_min * (1 - 1e-9) <= np.linalg.norm(dv) <= LIM.dv_max * (1 + 1e-9)
        d_plus = rxz.p + sol[0] * rxz.q
        d_plus[4:6] = d[4:6] + sol[1] * ry.b
        assert in_admissible_set(d_plus, BOX, e, tol=1e-5)
        # optimal over the valid vertices (eq. 5.76)
        for lx in rxz.candidates:
            for ly in ry.candidates:
                v = rxz.impulse(lx) + ry.impulse(ly)
                if LIM.dv_min <= np.linalg.norm(v) <= LIM.dv_max:
                    assert np.abs(v).sum() >= np.abs(dv).sum() - 1e-12
    assert hits > 0
    # every vertex violating the 3-D limit -> None (the controller then goes in-plane first)
    tight = ImpulseLimits(0.0, 1e-4)
    nu, rxz = _first_window(d, o, "xz")
    ry = reach_out_of_plane(d, nu, o, BOX, tight)
    assert coupled_law(rxz, ry, tight) is None


def test_limit_impulse():
    assert np.allclose(limit_impulse(np.array([0.3, 0.4, 0.0]), LIM), [0.06, 0.08, 0.0])
    assert np.array_equal(limit_impulse(np.array([1e-4, 0, 0]), LIM), np.zeros(3))
    v = np.array([0.01, 0.0, -0.02])
    assert np.array_equal(limit_impulse(v, LIM), v)


@pytest.mark.parametrize("e", [0.004, 0.2])
def test_global_sdp_lands_in_admissible_set(e):
    o = LeaderOrbit(7011e3 / (1 - e), e)
    rng = np.random.default_rng(3)
    bad_printed = 0
    for _ in range(8):
        d = np.array([0, *rng.uniform(-60, 60, 2), rng.uniform(-200, 400),
                      *rng.uniform(-60, 60, 2)])
        nu = rng.uniform(0, 2 * np.pi)
        sol = solve_global_sdp(d, nu, o, BOX)
        assert sol.status == "optimal"
        assert in_admissible_set(sol.d_final, BOX, e, tol=1e-3)
        assert sol.impulses.shape == (3, 3)
        assert np.allclose(sol.nus, nu + np.radians(30) * np.arange(3))
        P = positions_from_d(sol.d_final, np.linspace(0, 2 * np.pi, 3600), e)
        assert np.all(P.min(0) >= BOX.bounds[0::2] - 1e-3)
        printed = solve_global_sdp(d, nu, o, BOX, printed_cy=True)
        bad_printed += not in_admissible_set(printed.d_final, BOX, e, tol=1e-3)
    if e == 0.2:
        assert bad_printed > 0  # the printed C_y row lets the SDP leave the y bounds
    with pytest.raises(InputError, match="tau_i"):
        solve_global_sdp(d, 0.0, o, BOX, tau_i=np.pi)
    with pytest.raises(InputError, match="n_impulses"):
        solve_global_sdp(d, 0.0, o, BOX, n_impulses=2)


def test_global_sdp_does_not_depend_on_earlier_solves():
    """Same data, same plan to the last bit, whatever was solved before in the process (the
    cached cvxpy problem must not warm-start Clarabel from the previous solve)."""
    o = LeaderOrbit(7011e3 / (1 - 0.3), 0.3)
    d1 = np.array([0.0, 20.0, -15.0, 180.0, 10.0, -30.0])
    d2 = np.array([0.0, -40.0, 35.0, 320.0, -50.0, 25.0])
    first = solve_global_sdp(d1, 0.7, o, BOX)
    solve_global_sdp(d2, 2.1, o, BOX)
    again = solve_global_sdp(d1, 0.7, o, BOX)
    assert np.array_equal(first.impulses, again.impulses)


def test_global_controller_acquires_the_box_from_the_thesis_initial_state():
    """Algorithm 7 from rho0 = [400, 300, -40] m, rho_dot0 = 0 (thesis Sec. 5.6.1)."""
    ctrl = GlobalStableController(ORBIT, BOX, LIM, GlobalStableConfig())
    x0 = np.array([400.0, 300.0, -40.0, 0, 0, 0])
    run = simulate_linear(ctrl, ORBIT, x0, 0.0, 1.5, BOX)
    assert run.modes[0] == "periodicity"
    assert "in_set" in run.modes
    t_in = run.t[run.modes.index("in_set")]
    d_end = state_to_d(run.states[-1], run.nu[-1], ORBIT)
    assert in_admissible_set(d_end, BOX, ORBIT.e, tol=1e-3)
    assert run.fraction_in_box_after(t_in) == 1.0
    for _, _, dv, _ in run.impulses:
        assert LIM.dv_min <= np.linalg.norm(dv) <= LIM.dv_max + 1e-12
    assert ctrl.n_sdp >= 1 and ctrl.timings["sdp"]


def _disturbance(nu, x):
    # differential acceleration of a few 1e-7 m/s^2 (J2-like magnitude for ~100 m)
    return np.array([2e-7, 3e-7 * np.sin(nu + 0.3), 1e-7])


def test_event_based_closed_loop_stays_in_box_linear_with_disturbance():
    d0 = np.array([0.0, 10.0, 10.0, 100.0, 10.0, 5.0])
    x0 = d_to_state(d0, 0.0, ORBIT)
    ctrl = EventBasedController(ORBIT, BOX, LIM, EventBasedConfig.nominal())
    run = simulate_linear(ctrl, ORBIT, x0, 0.0, 5.0, BOX, accel=_disturbance)
    assert run.fraction_in_box == 1.0
    assert 2 <= run.n_impulses <= 20
    assert ctrl.counts["global_calls"] == 0
    for _, _, dv, mode in run.impulses:
        assert mode in ("in_plane", "out_of_plane", "coupled")
        assert LIM.dv_min * (1 - 1e-9) <= np.linalg.norm(dv) <= LIM.dv_max * (1 + 1e-9)
    summ = ctrl.cpu_summary()
    assert summ["trigger"]["n"] == len(run.t)
    assert summ["trigger"]["mean"] < 0.05
    # the highly reactive thresholds fire no later than the nominal ones
    react = EventBasedController(ORBIT, BOX, LIM, EventBasedConfig.highly_reactive())
    run_r = simulate_linear(react, ORBIT, x0, 0.0, 5.0, BOX, accel=_disturbance)
    assert run_r.fraction_in_box == 1.0
    assert run_r.impulses[0][0] <= run.impulses[0][0]


def test_event_based_drifting_state_single_correction():
    d0 = np.array([0.5, 10.0, 10.0, 100.0, 10.0, 5.0])  # drifts ~9.4 m along-track per orbit
    ctrl = EventBasedController(ORBIT, BOX, LIM)
    run = simulate_linear(ctrl, ORBIT, d_to_state(d0, 0.0, ORBIT), 0.0, 4.0, BOX)
    assert run.fraction_in_box == 1.0
    assert run.n_impulses == 1 and run.impulses[0][3] == "in_plane"
    d_end = state_to_d(run.states[-1], run.nu[-1], ORBIT)
    assert abs(d_end[0]) < 1e-9 and in_admissible_set(d_end, BOX, ORBIT.e, tol=1e-5)


def test_event_based_falls_back_to_global_controller():
    ctrl = EventBasedController(ORBIT, BOX, LIM)
    x0 = np.array([400.0, 300.0, -40.0, 0, 0, 0])
    dv, info = ctrl.decide(0.0, x0)
    assert info["mode"].startswith("global:") and ctrl.counts["global_calls"] == 1
    assert np.linalg.norm(dv) > 0 and info["cpu_time"] > 0
    run = simulate_linear(ctrl, ORBIT, x0 + np.r_[0, 0, 0, dv], np.radians(1.0), 2.0, BOX)
    t0 = run.hovering_start()
    assert t0 is not None
    assert run.fraction_in_box_after(t0) == 1.0


def test_decide_input_checks_and_wait_in_set():
    ctrl = EventBasedController(ORBIT, BOX, LIM)
    d = np.array([0.0, 5.0, 5.0, 100.0, 5.0, 5.0])
    dv, info = ctrl.decide(0.3, d_to_state(d, 0.3, ORBIT))
    assert np.array_equal(dv, np.zeros(3)) and info["mode"] == "wait_in_set"
    with pytest.raises(InputError, match="state_thesis_lvlh"):
        ctrl.decide(0.0, np.zeros(5))
    with pytest.raises(InputError, match="delta_xz"):
        EventBasedConfig(delta_xz=1.0)


def test_thresholds_satisfy_condition_5_77():
    """Escapes just outside S_D: a threshold below the bound fires in every sampled window."""
    rng = np.random.default_rng(6)
    xz, y = [], []
    while len(xz) < 3:
        d = np.array([0, *rng.uniform(-20, 20, 2), rng.uniform(80, 120), 0, 0])
        d[3] += np.sign(rng.normal()) * (50 - 2 * np.hypot(d[1], d[2]) + 0.3)
        if not in_admissible_xz(d, BOX, ORBIT.e):
            xz.append(d)
    while len(y) < 3:
        th = rng.uniform(0, 2 * np.pi)
        d = np.array([0, 0, 0, 100, 25.3 * np.cos(th), 25.3 * np.sin(th)])
        y.append(d)
    b_xz = threshold_bound(xz, ORBIT, BOX, LIM, "xz")
    b_y = threshold_bound(y, ORBIT, BOX, LIM, "y")
    nominal = EventBasedConfig.nominal()
    assert -625.0 < nominal.delta_xz < b_xz < 0.0
    assert -625.0 < nominal.delta_y < b_y < 0.0


def test_periodic_global_controller_computes_but_nullifies_inside_the_set():
    """The periodic variant compared in thesis Sec. 5.6.2: SDPs all along, tiny impulses
    nullified by the minimum impulse bit (Algorithm 7 steps 16-17)."""
    d = np.array([0.0, 5.0, 5.0, 100.0, 5.0, 5.0])
    ctrl = GlobalStableController(ORBIT, BOX, LIM, GlobalStableConfig(always_run=True))
    run = simulate_linear(ctrl, ORBIT, d_to_state(d, 0.0, ORBIT), 0.0, 1.0, BOX)
    assert ctrl.n_sdp >= 3  # one sequence every 3 tau_I = 90 deg
    assert ctrl.n_computed == 3 * ctrl.n_sdp and run.n_impulses == 0
    assert run.fraction_in_box == 1.0
    assert len(ctrl.timings["sdp"]) == ctrl.n_sdp and max(ctrl.timings["sdp"]) < 5.0


def test_residual_d0_below_the_bit_drives_the_periodic_global_controller():
    """Why the periodic printed Algorithm 7 (tau_I = 5 deg) executes many impulses on the truth
    (see GlobalStableController): a residual d0 whose nulling impulse is below the minimum bit
    is never removed (the d0 step is skipped) and the SDP impulses keep it, so the along-track
    drift is fought every cycle in a 10 deg window; nulling d0 inside the plan removes it."""
    d = np.array([-0.4, 10.0, 10.0, 80.0, 10.0, 5.0])
    assert np.linalg.norm(GlobalStableController._d0_impulse(d, 0.0, ORBIT)) < LIM.dv_min
    out = {}
    for null_d0 in (False, True):
        ctrl = GlobalStableController(ORBIT, BOX, LIM, GlobalStableConfig(
            always_run=True, tau_i=np.radians(5.0), null_d0_in_plan=null_d0))
        run = simulate_linear(ctrl, ORBIT, d_to_state(d, 0.0, ORBIT), 0.0, 2.0, BOX)
        assert "periodicity" not in run.modes
        out[null_d0] = (run.n_impulses, run.fuel_l1)
    # measured: printed 25 impulses / 13.4 cm/s, d0 in the plan 1 impulse / 1.5 mm/s
    assert out[False][0] >= 10 and out[False][1] > 0.05
    assert out[True][0] <= 3 and out[True][1] < 0.005
