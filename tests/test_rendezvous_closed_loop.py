"""Rendezvous closed loop on the truth (thesis Algorithm 1) at a short horizon, the example
script, and the recorded (never raised) QP failure."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from example_module import load_example
from proxops.control.flatness import mpc as mpc_mod
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.control.flatness.nlp import solve_nlp
from proxops.control.flatness.warm_start import convert_to_thruster_plan, solve_lp
from proxops.control.qp_backends import BackendResult
from proxops.scenarios.rendezvous import Mishaps, load_scenario, run_closed_loop
from proxops.validation import InputError

# the thesis's QP and the notes' literal mishap reading (level std 10%), on which these tests
# were built: the lightweight preset holds sigma_f at t_N and reads the spread as a std (1%)
# since session 11
SMALL = {"boundary": {"duration_s": 300.0, "position0_m": [120.0, 40.0, 40.0],
                      "velocity0_m_s": [-0.2, 0.0, 0.0]},
         "planner": {"n_intervals": 6, "n_rw": 4},
         "mpc": {"terminal_attitude": "cost"}, "mishaps": {"level_spread_is": "variance"}}


@pytest.fixture(scope="module")
def small():
    sc = load_scenario(preset="lightweight", overrides=SMALL)
    p = sc.problem
    nlp = solve_nlp(p, convert_to_thruster_plan(p, solve_lp(p)))
    return sc, nlp.plan


def test_closed_loop_reaches_target_inside_the_cone_without_mishaps(small):
    sc, plan = small
    r = run_closed_loop(sc.problem, plan, FlatnessMpc(sc.problem, sc.mpc), Mishaps(), seed=0)
    assert r["qp_failures"] == 0
    assert r["los_violations"] == 0
    # without mishaps the truth differs from the plan only by the nonlinear relative motion;
    # the two-thruster vehicle cannot null a 3-D error at its last node (its attitude there is
    # pinned by the measurement, so it has two thrust directions): sub-metre, as Table 3.10
    assert r["terminal_position_error_m"] < 1.0
    assert r["terminal_velocity_error_m_s"] < 0.03
    # the truth attitude follows the last plan (flatness torque, no saturation reached) ...
    assert r["terminal_attitude_vs_plan_deg"] < 0.5
    # one interval later the truth, on the last plan's tail, is on that tail's node attitude
    # too (the diagnostic reading of "terminal" of docs/RESULTS.md)
    assert r["attitude_after_tail_vs_plan_deg"] < 0.5
    assert np.isfinite(r["rate_error_after_tail_deg_s"])
    # ... and that plan trades attitude accuracy for fuel through the soft terminal cost
    # (gamma_sigma = 2 per MRP^2 against 1 per m/s; docs/RESULTS.md)
    assert r["terminal_attitude_error_deg"] < 30.0
    assert r["dv_mpc_m_s"] < 1.1 * plan.dv_total
    # the error's split (rotation angles obey the triangle inequality): truth-to-plan plus
    # plan-to-sigma_f bounds truth-to-sigma_f, and the plan's share is recorded
    a, b, c = (r[k] for k in ("terminal_attitude_error_deg", "terminal_attitude_vs_plan_deg",
                              "terminal_plan_attitude_error_deg"))
    assert abs(a - c) <= b + 1e-9 and a <= b + c + 1e-9
    assert r["final_impulse_m_s"] == pytest.approx(float(np.sum(r["nodes"][-1]["dv"])))


def test_closed_loop_with_mishaps_is_reproducible(small):
    sc, plan = small
    mpc = FlatnessMpc(sc.problem, sc.mpc)
    r1 = run_closed_loop(sc.problem, plan, mpc, sc.mishaps, seed=7)
    r2 = run_closed_loop(sc.problem, plan, mpc, sc.mishaps, seed=7)
    assert r1["dv_mpc_m_s"] == r2["dv_mpc_m_s"]
    assert np.array_equal(r1["final_state"], r2["final_state"])
    assert r1["los_violations"] == 0 and r1["qp_failures"] == 0
    assert r1["terminal_position_error_m"] < 2.0


def test_qp_failure_keeps_the_shifted_plan_and_is_recorded(small, monkeypatch):
    sc, plan = small

    class Failing:
        def __init__(self, *a, **k):
            pass

        def solve(self, f, lo, up):
            return BackendResult(None, False, "forced failure", 0, 0.0)

    monkeypatch.setattr(mpc_mod, "make_backend", lambda *a, **k: Failing())
    # the default DAQP route (warm-started, FlatnessMpc._solve_daqp) fails the same way
    monkeypatch.setattr(mpc_mod.FlatnessMpc, "_solve_daqp",
                        lambda self, *a: BackendResult(None, False, "forced failure", 0, 0.0))
    r = run_closed_loop(sc.problem, plan, FlatnessMpc(sc.problem, sc.mpc), Mishaps(), seed=0)
    assert r["qp_failures"] == sc.problem.N - 1 and r["qp_recoveries"] == 0
    # the fallback backend, then the soft-cone and the soft-wheel recoveries (default) were
    # tried, and failed too
    assert set(r["qp_status"]) == {
        "forced failure->clarabel:forced failure->soft_los:forced failure"
        "->soft_wheels:forced failure"}
    # the NLP plan flown open loop still arrives (no mishaps)
    assert r["terminal_position_error_m"] < 1.0
    # without the recovery: the rule alone, the same failures recorded
    r = run_closed_loop(sc.problem, plan,
                        FlatnessMpc(sc.problem, replace(sc.mpc, infeasible_recovery="none")),
                        Mishaps(), seed=0)
    assert r["qp_failures"] == sc.problem.N - 1
    assert set(r["qp_status"]) == {"forced failure->clarabel:forced failure"}


def _first_sample(p, plan):
    """The state at the plan's first LOS sample (the MPC's step-1 measurement on the unperturbed
    plan) and the plan's attitude, rate and acceleration at t = 0."""
    x1 = p.states(p.lvlh_impulses(plan.dv, p.basis["node"] @ plan.c).ravel())[p.n_los - 1]
    return x1, tuple(p.spline.evaluate(plan.c, p.dt, o)[0] for o in range(3))


def _first_step_scaled_qp(sc, plan):
    """The MPC of ``sc`` at step 1 on the unperturbed plan: the controller, its shifted
    reference and the step's QP scaled to a unit Hessian diagonal, as ``_solve_daqp`` takes it."""
    p = sc.problem
    x1, att = _first_sample(p, plan)
    mpc = FlatnessMpc(p, sc.mpc)
    ref = mpc.shift(plan, att[1:], att[0])
    H, f, C, lo, up, lb, ub = mpc.build(1, x1, att, ref)
    d = 1.0 / np.sqrt(np.diag(H))
    return mpc, ref, (H * d[:, None] * d[None, :], f * d, C * d[None, :], lo, up, lb / d, ub / d)


def test_soft_cone_recovery_is_exact_on_a_feasible_qp_and_solves_an_infeasible_one(small):
    """``infeasible_recovery = "soft_los"``: (a) on a feasible QP the softened QP (an exact L1
    penalty) has the hard QP's optimum; (b) a QP made infeasible by moving one cone row beyond
    reach of the trust-region box (its minimum over the box, computed in closed form, is
    positive) is recovered: the step succeeds, records the recovery, meets every hard row, and
    violates the moved row by no more than its closed-form minimum over the box plus the
    other rows' trade (here: the row's minimum, to 1e-6 relative)."""
    sc, plan = small
    mpc, _, (Hs, fs, Cs, lo, up, lbs, ubs) = _first_step_scaled_qp(sc, plan)
    hard = mpc._solve_daqp(1, Hs, fs, Cs, lo, up, lbs, ubs)
    soft = mpc._solve_soft_los(Hs, fs, Cs, lo, up, lbs, ubs)
    assert hard.ok and soft.ok
    assert np.abs(hard.z - soft.z).max() < 1e-5 * (1.0 + np.abs(hard.z).max())
    # (b) the first cone row pushed out of reach: 0.3 m below its least value over the hard
    # set (bounds, wheel rows, pinning), found by an independent LP (HiGHS)
    from scipy.optimize import linprog

    n_los = mpc._n_los_rows
    assert n_los > 0
    Ch, loh, uph = Cs[n_los:], lo[n_los:], up[n_los:]
    eq = loh == uph
    A_ub = np.vstack([Ch[~eq], -Ch[~eq]])
    b_ub = np.concatenate([uph[~eq], -loh[~eq]])
    fin = np.isfinite(b_ub)
    bounds = list(zip(lbs, ubs))
    lp = linprog(Cs[0], A_ub=A_ub[fin], b_ub=b_ub[fin], A_eq=Ch[eq], b_eq=uph[eq],
                 bounds=bounds, method="highs")
    assert lp.status == 0
    up2 = up.copy()
    up2[0] = lp.fun - 0.3
    assert not mpc._solve_daqp(1, Hs, fs, Cs, lo, up2, lbs, ubs).ok
    rec = mpc._solve_soft_los(Hs, fs, Cs, lo, up2, lbs, ubs)
    assert rec.ok
    z = rec.z
    tol = 1e-6 * (1.0 + np.abs(Cs).max() * np.abs(z).max())
    assert np.all(z >= lbs - tol) and np.all(z <= ubs + tol)
    other = Ch @ z  # wheel rows and pinning equalities: hard
    assert np.all(other >= loh - tol) and np.all(other <= uph + tol)
    # the least total cone violation over the hard set (LP in [z, s]) is what the recovery
    # reaches: the L1 weight (1e3 per metre) dominates the fuel and terminal costs
    nz = z.size
    c_lp = np.concatenate([np.zeros(nz), np.ones(n_los)])
    A_los = np.hstack([Cs[:n_los], -np.eye(n_los)])
    pad = np.zeros((A_ub.shape[0], n_los))
    lp2 = linprog(c_lp, A_ub=np.vstack([A_los, np.hstack([A_ub, pad])[fin]]),
                  b_ub=np.concatenate([up2[:n_los], b_ub[fin]]),
                  A_eq=np.hstack([Ch[eq], np.zeros((int(eq.sum()), n_los))]), b_eq=uph[eq],
                  bounds=bounds + [(0, None)] * n_los, method="highs")
    assert lp2.status == 0 and lp2.fun >= 0.3 - 1e-6
    viol = np.maximum(Cs[:n_los] @ z - up2[:n_los], 0.0)
    assert viol.sum() == pytest.approx(lp2.fun, rel=1e-2)


def test_daqp_rejecting_the_reduced_qp_at_setup_falls_back_to_the_full_qp(small, monkeypatch):
    """A DAQP ``setup`` that rejects a problem (exit flag < 0, e.g. the idle-thruster reduction
    infeasible at setup, seen on 2 of 20 cargo realizations) is a failed solve: the step goes
    on to the full QP and returns its optimum, never calls ``solve`` on an unset model."""
    import daqp

    sc, plan = small
    p = sc.problem
    x1, att = _first_sample(p, plan)
    ref_mpc = FlatnessMpc(p, sc.mpc)
    ref = ref_mpc.shift(plan, att[1:], att[0])
    nz = ref.dv.size + ref.c.size
    full = FlatnessMpc(p, replace(sc.mpc, fix_idle_thrusters=False)).step(1, x1, att, ref)
    setup = daqp.Model.setup
    sizes = []

    class Rejecting(daqp.Model):
        def setup(self, H, *a, **k):
            sizes.append(H.shape[0])
            if H.shape[0] < nz:  # every reduced problem
                return (-1, 0.0)
            return setup(self, H, *a, **k)

    monkeypatch.setattr(daqp, "Model", Rejecting)
    st = ref_mpc.step(1, x1, att, ref)
    assert min(sizes) < nz and max(sizes) == nz  # the reduction was tried, then the full QP
    assert st.ok and st.status == "optimal"
    assert np.abs(st.plan.dv - full.plan.dv).max() < 1e-6
    assert np.abs(st.plan.c - full.plan.c).max() < 1e-6



def test_infeasible_reduced_qp_frees_the_first_nodes_idle_thrusters_then_kkt(small, monkeypatch):
    """When the reduced QP (idle thrusters fixed at 0) is infeasible, the idle thrusters of the
    first ``_EARLY_NODES`` nodes are freed once and the QP re-solved (not at once the full QP);
    the KKT test still decides, so the step returns the full QP's optimum."""
    import daqp

    sc, plan = small
    p = sc.problem
    x1, att = _first_sample(p, plan)
    ref_mpc = FlatnessMpc(p, sc.mpc)
    ref = ref_mpc.shift(plan, att[1:], att[0])
    nz = ref.dv.size + ref.c.size
    nT = p.vehicle.thrusters.n
    idle = int(np.sum(ref.dv == 0.0))
    idle_early = int(np.sum(ref.dv[:, :mpc_mod._EARLY_NODES] == 0.0))
    assert 0 < idle_early < idle
    full = FlatnessMpc(p, replace(sc.mpc, fix_idle_thrusters=False)).step(1, x1, att, ref)
    solve = daqp.Model.solve
    sizes = []

    class FirstInfeasible(daqp.Model):
        def setup(self, H, *a, **k):
            sizes.append(H.shape[0])
            self._n = H.shape[0]
            return super().setup(H, *a, **k)

        def solve(self):
            out = solve(self)
            if self._n == sizes[0]:  # the first reduced QP: reported primal infeasible
                return out[0], out[1], -1, out[3]
            return out

    monkeypatch.setattr(daqp, "Model", FirstInfeasible)
    st = ref_mpc.step(1, x1, att, ref)
    assert sizes[0] == nz - idle  # the reduction (warm, then cold), then the early freed
    later = [n for n in sizes if n != sizes[0]]
    assert later[0] == nz - idle + idle_early and nT * mpc_mod._EARLY_NODES >= idle_early
    assert st.ok
    assert np.abs(st.plan.dv - full.plan.dv).max() < 1e-6
    assert np.abs(st.plan.c - full.plan.c).max() < 1e-6



def test_a_violated_row_of_fixed_thrusters_frees_them_not_the_whole_qp(small):
    """A row that contains only fixed (idle) increments and is violated at 0 (here an added
    row ``-xi_j <= -0.01``: thruster j must fire) frees exactly the variables it contains: the
    first DAQP call is the reduced QP with that one variable free, and the step's optimum is
    the full QP's (the same data without the reduction, and Clarabel)."""
    from proxops.control.qp_backends import make_backend

    sc, plan = small
    p = sc.problem
    mpc, ref, (Hs, fs, Cs, lo, up, lbs, ubs) = _first_step_scaled_qp(sc, plan)
    idle = np.flatnonzero(ref.dv.ravel("F") == 0.0)
    j = int(idle[0])
    row = np.zeros(Hs.shape[0])
    row[j] = -1.0
    C2 = np.vstack([Cs, row])
    lo2, up2 = np.append(lo, -np.inf), np.append(up, -0.01)
    mpc._row_keys = np.append(mpc._row_keys, -1)
    sizes = []
    inner = mpc._daqp

    def spy(Hh, *a, **k):
        sizes.append(Hh.shape[0])
        return inner(Hh, *a, **k)

    mpc._daqp = spy
    res = mpc._solve_daqp(1, Hs, fs, C2, lo2, up2, lbs, ubs)
    assert res.ok
    assert sizes[0] == Hs.shape[0] - idle.size + 1  # only x_j freed, not the full QP
    assert res.z[j] >= 0.01 - 1e-9
    full = FlatnessMpc(p, replace(sc.mpc, fix_idle_thrusters=False))
    full._row_keys = mpc._row_keys
    ref_z = full._solve_daqp(1, Hs, fs, C2, lo2, up2, lbs, ubs).z
    cl = make_backend("clarabel", Hs, C2, lbs, ubs).solve(fs, lo2, up2)
    assert cl.ok
    obj = lambda z: float(fs @ z + 0.5 * z @ Hs @ z)  # noqa: E731
    assert np.abs(res.z - ref_z).max() < 1e-6 * (1.0 + np.abs(ref_z).max())
    assert abs(obj(res.z) - obj(cl.z)) < 1e-6 * (1.0 + abs(obj(cl.z)))



def test_wheel_rows_at_the_pinned_instant_are_dropped_so_a_saturated_measurement_is_feasible(
        small):
    """The wheel rows at t_k are fixed by the measured sigma, sigma_dot, sigma_ddot (the
    pinning), not by a decision: the QP drops them. A measured rate whose wheel momentum at t_k
    is 1% beyond the limit (the truth saturates on the limit, the linearization can sit just
    past it) then still gives a feasible QP, and no wheel row of the QP belongs to t_k."""
    sc, plan = small
    p = sc.problem
    x1, att = _first_sample(p, plan)
    mpc = FlatnessMpc(p, sc.mpc)
    h_max = float(np.max(p.vehicle.wheels.h_max))

    def h_at_tk(scale):
        a = (att[0], scale * att[1], att[2])
        ref = mpc.shift(plan, a[1:], a[0])
        return float(np.abs(mpc._linearize(1, x1, ref)["Hrw"][:3]).max()), a, ref

    lo_s, hi_s = 1.0, 2.0
    while h_at_tk(hi_s)[0] < 1.01 * h_max:
        hi_s *= 2.0
        assert hi_s < 1e6
    for _ in range(40):  # bisection on the rate scale: |H(t_k)| = 1.01 h_max
        mid = 0.5 * (lo_s + hi_s)
        lo_s, hi_s = (mid, hi_s) if h_at_tk(mid)[0] < 1.01 * h_max else (lo_s, mid)
    h, a, ref = h_at_tk(hi_s)
    assert 1.0 * h_max < h < 1.02 * h_max
    st = mpc.step(1, x1, a, ref)
    keys = mpc._row_keys[ref.dv.size + ref.c.size:]
    rw = keys[(keys >= 2 * 10**12) & (keys < 3 * 10**12)] - 2 * 10**12
    inst = rw // 6  # absolute wheel instant of each kept wheel row
    assert rw.size > 0 and not np.any(inst == 1 * p.n_rw)  # none at t_k = t_1
    assert st.ok, st.status


def test_example_script_runs_short():
    mod = load_example("rendezvous_flatness")
    r = mod.main(short=True, seed=2)
    assert r["los_violations"] == 0 and r["qp_failures"] == 0


def test_run_folder_holds_summary_series_nodes_and_figures(small, tmp_path):
    """``run_rendezvous`` (the CLI's run) writes the issue's summary keys, the truth series,
    one row per node whose impulses add up to the reported MPC dV, and the figures."""
    import json

    from proxops.control.flatness.nlp import NlpResult
    from proxops.scenarios.rendezvous.run import (
        REQUIRED_SUMMARY_KEYS,
        MissionPlan,
        run_rendezvous,
    )
    from proxops.sim.recorder import read_parquet

    sc, plan = small
    p = sc.problem
    lp = solve_lp(p)
    mp = MissionPlan(lp, convert_to_thruster_plan(p, lp), NlpResult(plan, "given", 0, 0.0, 0.0))
    folder, _ = run_rendezvous(sc, tmp_path / "run", quiet=True, plan=mp)
    on_disk = json.loads((folder.path / "summary.json").read_text())
    assert set(REQUIRED_SUMMARY_KEYS) <= set(on_disk)
    # the lightweight vehicle's two thrusters do not span space (it turns to point them)
    assert on_disk["thrusters_span_space"] is False
    nodes = read_parquet(folder.path / "nodes.parquet")
    assert len(nodes["t"]) == p.N + 1
    dv = np.asarray(nodes["dv"], float)
    assert np.isclose(dv.sum(), on_disk["dv_mpc_m_s"], rtol=1e-12)
    # the final (braking) impulse is the last node's
    assert on_disk["final_impulse_m_s"] == pytest.approx(float(dv[-1].sum()), rel=1e-12)
    assert on_disk["terminal_plan_attitude_error_deg"] >= 0.0
    series = read_parquet(folder.path / "timeseries.parquet")
    assert series["t"][-1] == pytest.approx(p.duration)
    for name in ("trajectory", "states", "impulses", "attitude", "wheels"):
        assert (folder.path / "figures" / f"{name}.png").stat().st_size > 10_000
    assert (folder.path / "report.html").exists()


def test_monte_carlo_summary_aggregates_the_realizations(small, tmp_path):
    """Two realizations inline: the study summary's statistics are those of the per-run
    records (read back from campaign.parquet), beside the thesis's Table 3.11 values."""
    import json

    import pyarrow.parquet as pq

    from proxops.control.flatness.nlp import NlpResult
    from proxops.scenarios.rendezvous.run import MissionPlan
    from proxops.scenarios.rendezvous.sweep import run_monte_carlo

    sc, plan = small
    p = sc.problem
    lp = solve_lp(p)
    mp = MissionPlan(lp, convert_to_thruster_plan(p, lp), NlpResult(plan, "given", 0, 0.0, 0.0))
    records, _ = run_monte_carlo(sc, tmp_path / "mc", runs=2, workers=1, progress=False,
                                 plan=mp)
    assert [r["error"] for r in records] == [None, None]
    study = json.loads((tmp_path / "mc" / "study_summary.json").read_text())
    table = pq.read_table(tmp_path / "mc" / "campaign.parquet")
    dv = np.asarray(table.column("result.dv_mpc_m_s").to_pylist(), float)
    assert dv.size == 2 and dv[0] != dv[1]  # different mishap draws per seed
    assert study["measured"]["dv_mpc_m_s"]["mean"] == pytest.approx(dv.mean(), rel=1e-12)
    assert study["measured"]["dv_mpc_m_s"]["std"] == pytest.approx(dv.std(ddof=1), rel=1e-9)
    assert study["thesis"]["dv_mpc_m_s"] == {"mean": 3.1481, "std": 0.0266}
    assert (tmp_path / "mc" / "figures" / "mc_distributions.png").exists()


def test_reference_starts_at_the_measured_attitude_so_a_drifted_attitude_stays_feasible(small):
    """Algorithm 1 step 10 with the truth attitude 0.15 MRP (> dc_max = 0.1) away from the
    plan at t_1: the literal shift (``reference_start = "plan"``) centres the trust region on
    the plan's sigma(t_1), so the pinning equality Dc_1 = 0.15 cannot be met and the QP is
    infeasible; the default refits the reference through the measured attitude, the QP solves
    and its plan starts at the measured sigma, sigma_dot, sigma_ddot (spline evaluated
    independently of the QP's equality rows)."""
    from dataclasses import replace

    sc, plan = small
    p = sc.problem
    sig1 = p.spline.evaluate(plan.c, p.dt)[0]
    meas = (sig1 + np.array([0.15, 0.0, 0.0]), np.array([1e-4, 0.0, 0.0]), np.zeros(3))
    x1, _ = _first_sample(p, plan)
    out = {}
    for start in ("plan", "measured"):
        mpc = FlatnessMpc(p, replace(sc.mpc, reference_start=start))
        ref = mpc.shift(plan, meas[1:], meas[0])
        out[start] = mpc.step(1, x1, meas, ref)
    assert not out["plan"].ok
    st = out["measured"]
    assert st.ok, st.status
    for order in range(3):
        got = p.spline.evaluate(st.plan.c, 0.0, order)[0]
        assert np.abs(got - meas[order]).max() < 1e-9


def test_los_margin_backs_off_the_side_planes_only(small):
    """``los_margin_m`` moves each side plane of the QP's cone inward by the margin (the
    distance along the plane's normal is margin / |normal| = margin / sqrt(2) here) and leaves
    the collision plane ``x >= 0`` alone: the QP's LOS rows, rebuilt from the cone planes
    independently, are those of the backed-off cone."""
    from dataclasses import replace

    sc, _ = small
    p = sc.problem
    base = FlatnessMpc(p, replace(sc.mpc, los_margin_m=0.0))
    tight = FlatnessMpc(p, replace(sc.mpc, los_margin_m=1.2))
    S = p.N * p.n_los
    shift = (base._b_s - tight._b_s).reshape(S, 5)
    assert np.allclose(shift[:, :4], 1.2) and np.allclose(shift[:, 4], 0.0)
    # a point 0.5 m (along the normal) inside a side plane passes the plain cone and fails
    # the backed-off one, whose planes sit 1.2 / sqrt(2) = 0.85 m further in
    n = p.los.A[0, :3] / np.linalg.norm(p.los.A[0, :3])
    on_plane = np.array([10.0, (10.0 + p.los.c_y * p.los.y0) / p.los.c_y, 0.0])
    x = on_plane - 0.5 * n
    assert np.all(p.los.A[:, :3] @ x <= base._b_s[:5])
    assert not np.all(p.los.A[:, :3] @ x <= tight._b_s[:5])


def test_plan_check_example_confirms_the_small_nlp_independently(small, tmp_path):
    """``examples/rendezvous_check_plan.py`` on the small NLP plan: the Tschauner-Hempel
    integration (not the planner's YA STM) lands on x_f and the dense wheel maps stay within
    the sampling's excursions; a plan with one impulse perturbed misses x_f."""
    _, plan = small
    (tmp_path / "small.toml").write_text(
        "[boundary]\nduration_s = 300.0\nposition0_m = [120.0, 40.0, 40.0]\n"
        "velocity0_m_s = [-0.2, 0.0, 0.0]\n[planner]\nn_intervals = 6\nn_rw = 4\n")
    np.savez(tmp_path / "plan_nlp.npz", dv=plan.dv, c=plan.c)
    mod = load_example("rendezvous_check_plan")
    out = mod.check("lightweight", str(tmp_path / "plan_nlp.npz"), str(tmp_path / "small.toml"),
                    los_step=1.0, rw_step=1.0)
    assert out["dv_total_m_s"] == pytest.approx(plan.dv_total)
    assert out["terminal_position_error_m"] < 1e-3
    assert out["terminal_velocity_error_m_s"] < 1e-5
    assert out["thruster_bound_violation_m_s"] < 1e-6
    assert out["wheel_momentum_peak_over_limit"] < 1.05
    assert out["wheel_torque_peak_over_limit"] < 1.05
    # the rule candidates: the two-thruster vehicle does not span space; the spline's MRP norm
    # on the dense grid bounds its node values (evaluated here from the control points)
    assert out["thrusters_span_space"] == 0.0
    assert 0.0 <= out["wheel_time_within_1pct_of_a_limit"] <= 1.0
    sc0, _ = small
    nodes = np.linalg.norm(sc0.problem.basis["node"] @ plan.c, axis=1).max()
    assert nodes - 1e-12 <= out["sigma_norm_max"] < nodes + 0.5
    # the cone margin at the planner's own LOS instants is the planner's (YA) margin there,
    # and the dense grid's is no larger
    pp = sc0.problem
    x = pp.states(pp.lvlh_impulses(plan.dv, pp.basis["node"] @ plan.c).ravel())
    assert out["los_min_margin_at_samples_m"] == pytest.approx(pp.los.margins(x).min(),
                                                               abs=1e-5)
    assert out["los_min_margin_m"] <= out["los_min_margin_at_samples_m"] + 1e-12
    bad = plan.dv.copy()
    bad[:, 2] += 0.01
    np.savez(tmp_path / "plan_nlp.npz", dv=bad, c=plan.c)
    off = mod.check("lightweight", str(tmp_path / "plan_nlp.npz"),
                    str(tmp_path / "small.toml"), los_step=1.0, rw_step=1.0)
    assert off["terminal_position_error_m"] > 0.1


def test_warm_started_daqp_gives_the_cold_and_clarabel_optimum_in_fewer_iterations(small):
    """The shifted-dual warm start and the idle-thruster reduction change only how the optimum
    is found: every step's plan equals the cold full DAQP solve, DAQP's own setup
    (``daqp_form = "daqp"``) and an independent solver (Clarabel, interior point) on the same
    QP to solver tolerance; the warm start needs fewer active-set iterations."""
    from dataclasses import replace

    sc, plan = small
    p = sc.problem
    runs = {}
    full = {"fix_idle_thrusters": False}
    for name, kw in (("default", {}), ("warm", full), ("cold", {**full, "warm_start": False}),
                     ("own_setup", {**full, "daqp_form": "daqp"})):
        log = []

        class Logged(FlatnessMpc):
            def step(self, *a, _log=log):
                st = super().step(*a)
                _log.append((a, st))
                return st

        r = run_closed_loop(p, plan, Logged(p, replace(sc.mpc, **kw)), sc.mishaps, seed=3)
        runs[name] = (r, [x[1] for x in log], [x[0] for x in log])
    (rw, lw, _), (rc, lc, _) = runs["warm"], runs["cold"]
    rd, ld, args = runs["default"]
    ro, lo_, _ = runs["own_setup"]
    indep = FlatnessMpc(p, replace(sc.mpc, backend="clarabel"))
    lk = [indep.step(*a) for a in args]  # the default loop's own QPs, interior point
    assert all(s.ok for s in ld + lw + lc + lo_ + lk)
    assert len(ld) == len(lw) == len(lc) == p.N - 1
    for other in (lw, lc, lo_):  # the same plans, step by step
        for a, b in zip(ld, other):
            assert np.abs(a.plan.dv - b.plan.dv).max() < 1e-6
            assert np.abs(a.plan.c - b.plan.c).max() < 1e-6
    for r in (rw, rc, ro):
        assert abs(rd["dv_mpc_m_s"] - r["dv_mpc_m_s"]) < 1e-7
        assert np.abs(rd["final_state"] - r["final_state"]).max() < 1e-5
    for a, sd, sk in zip(args, ld, lk):  # same QP: DAQP's optimum is Clarabel's (objective)
        H, f, C, lo, up, _, _ = indep.build(*a)
        obj = []
        for st in (sd, sk):
            z = np.concatenate([(st.plan.dv - a[3].dv).ravel("F"),
                                (st.plan.c - a[3].c).ravel("F")])
            assert np.all(C @ z <= up + 1e-6) and np.all(C @ z >= lo - 1e-6)
            obj.append(f @ z + 0.5 * z @ H @ z)
        assert abs(obj[0] - obj[1]) < 1e-6 * max(1.0, abs(obj[1]))
    assert sum(s.iterations for s in lw[1:]) < sum(s.iterations for s in lc[1:])
    # the first step has no previous duals: its guess is the off thrusters' lower bounds
    assert lw[0].iterations < lc[0].iterations


def _impulse_jacobian(p, ref):
    """The independent impulse map ``z -> lvlh_impulses`` of the QP's increments ``z = [dV;
    c]`` (column-major, as the build orders them), its point ``z0`` and its central-difference
    Jacobian ``J``: the dense reference the block-wise builds are checked against."""
    nxi = ref.dv.size
    z0 = np.concatenate([ref.dv.ravel("F"), ref.c.ravel("F")])

    def d_of(z):
        dv = z[:nxi].reshape(ref.dv.shape, order="F")
        c = z[nxi:].reshape(ref.c.shape, order="F")
        return p.lvlh_impulses(dv, p.basis["node"] @ c).ravel()

    h = 1e-6
    J = np.column_stack([(d_of(z0 + h * e) - d_of(z0 - h * e)) / (2 * h)
                         for e in np.eye(z0.size)])
    return d_of, z0, J


def test_qp_build_los_rows_are_the_dense_linearization(small):
    """The block-wise linearization of the build equals the dense chain ``A Gamma [dd/ddV,
    dd/dc]`` with the Jacobians taken by central differences of the independent impulse map
    ``RendezvousProblem.lvlh_impulses``; so do the terminal cost's H and f (dense
    ``2 G_t' Q G_t``, both ``terminal_state`` readings)."""
    from dataclasses import replace

    sc, plan = small
    p = sc.problem
    mpc = FlatnessMpc(p, sc.mpc)
    k = 1
    x1, att = _first_sample(p, plan)
    ref = mpc.shift(plan, att[1:], att[0])
    C = mpc.build(k, x1, att, ref)[2]
    d_of, z0, J = _impulse_jacobian(p, ref)
    nxi = ref.dv.size
    win = p.window(k)
    dense = np.kron(np.eye(win.los_times.size), p.los.A) @ (win.Gamma @ J)
    n_los = int(np.sum(mpc._row_keys[z0.size:] // 10**12 == 1))
    assert n_los > 0
    scale = np.abs(dense).max()
    for row in C[:n_los]:
        assert np.abs(dense - row[None, :]).max(axis=1).min() < 1e-6 * scale
    # the cost: build's H and f (block-wise, Jz' P Jz) against the dense products of the
    # same finite-difference Jacobian, for both readings of a sample on a node
    st = sc.mpc
    tN, tol = p.N * p.dt, 1e-9 * p.dt
    idx = np.flatnonzero(win.los_times >= tN - tol)
    rows = (idx[:, None] * 6 + np.arange(6)[None, :]).ravel()
    q = np.tile(np.r_[np.full(3, st.gamma_rho), np.full(3, st.gamma_rho_dot)], idx.size)
    hn = (win.nodes >= tN - tol).astype(float)
    K0, K1 = p.basis["node"], p.basis["node_d"]
    KK = K0.T @ np.diag(st.gamma_sigma * hn) @ K0 + K1.T @ np.diag(st.gamma_sigma_dot * hn) @ K1
    nc = ref.c.shape[0]
    d0 = d_of(z0)
    Hs = {}
    for reading in ("post_impulse", "pre_impulse"):
        G = win.Gamma[rows].copy()
        if reading == "pre_impulse":  # the sample at t_N does not see node t_N's impulse
            for j, s_ in enumerate(idx):
                i = int(np.argmin(np.abs(win.nodes - win.los_times[s_])))
                if abs(win.nodes[i] - win.los_times[s_]) < tol:
                    G[6 * j:6 * j + 6, 3 * i:3 * i + 3] = 0.0
        Gt = G @ J
        e = win.F[rows] @ x1 + G @ d0 - np.tile(p.xf, idx.size)
        H_ref = 2.0 * Gt.T @ np.diag(q) @ Gt + st.regularization * np.eye(z0.size)
        f_ref = 2.0 * Gt.T @ (q * e)
        f_ref[:nxi] += 1.0
        for a in range(3):
            sl = slice(nxi + a * nc, nxi + (a + 1) * nc)
            H_ref[sl, sl] += 2.0 * KK
            f_ref[sl] += 2.0 * (K0.T @ (st.gamma_sigma * hn * (K0 @ ref.c[:, a] - p.sigmaf[a]))
                                + K1.T @ (st.gamma_sigma_dot * hn * (K1 @ ref.c[:, a])))
        m = FlatnessMpc(p, replace(st, terminal_state=reading))
        H, f = m.build(k, x1, att, ref)[:2]
        assert np.abs(H - H_ref).max() < 1e-6 * np.abs(H_ref).max()
        assert np.abs(f - f_ref).max() < 1e-6 * np.abs(f_ref).max()
        Hs[reading] = H
    assert np.abs(Hs["post_impulse"] - Hs["pre_impulse"]).max() > 1e-3


def test_lifted_qp_is_the_dense_qp(small):
    """``build_lifted`` (diagonal Hessian, ``y = L z`` as extra variables) is an exact
    reformulation of ``build``: ``rho I + L' L`` is build's Hessian, the linear term and the
    constraint rows are build's, at the first step and at the last (where the Heaviside terms
    cover most of the window)."""
    sc, plan = small
    p = sc.problem
    mpc = FlatnessMpc(p, sc.mpc)
    x1, att = _first_sample(p, plan)
    ref = mpc.shift(plan, att[1:], att[0])
    for k in (1, p.N - 1):
        H, f, C, lo, up, lb, ub = mpc.build(k, x1, att, ref)
        h, fl, Cl, lol, upl, lbl, ubl, ny = mpc.build_lifted(k, x1, att, ref)
        nz = H.shape[0]
        m = C.shape[0]
        assert Cl.shape == (m + ny, nz + ny) and h.shape == (nz + ny,)
        L = Cl[m:, :nz]
        assert np.allclose(Cl[m:, nz:], -np.eye(ny)) and np.all(Cl[:m, nz:] == 0.0)
        assert np.abs(np.diag(h[:nz]) + L.T @ L - H).max() < 1e-9 * np.abs(H).max()
        assert np.all(h[nz:] == 1.0) and np.all(fl[nz:] == 0.0)
        assert np.abs(fl[:nz] - f).max() < 1e-9 * np.abs(f).max()
        assert np.array_equal(Cl[:m, :nz], C)
        assert np.array_equal(lol[:m], lo) and np.array_equal(upl[:m], up)
        assert np.all(lol[m:] == 0.0) and np.all(upl[m:] == 0.0)
        assert np.array_equal(lbl, lb) and np.array_equal(ubl, ub)


def test_qp_los_rows_at_extra_samples_are_the_propagated_rows(small):
    """``los_samples_qp = 4``: the QP's cone rows are imposed at the thesis's two samples per
    interval and at the midpoints between them. The rows at ``t_s + dt/4`` (``t_s`` a thesis
    sample, no impulse between) are the rows at ``t_s`` carried by the Yamanaka-Ankersen STM
    over dt/4 (an independent propagation, ``ya_propagate``): both the linear part and the
    reference's constant part; the thesis's own rows are unchanged."""
    from proxops.astro.relative.yamanaka import ya_propagate

    sc, plan = small
    p = sc.problem
    k = 1
    x1, att = _first_sample(p, plan)
    base = FlatnessMpc(p, sc.mpc)
    ref = base.shift(plan, att[1:], att[0])
    mid = FlatnessMpc(p, replace(sc.mpc, los_samples_qp=4))
    lb, lm = base._linearize(k, x1, ref), mid._linearize(k, x1, ref)
    A = p.los.A
    S2 = p.N * p.n_los
    Cb, Cm = lb["C_los"].reshape(S2, 5, -1), lm["C_los"].reshape(2 * S2, 5, -1)
    xb, xm = lb["Ax_ref"].reshape(S2, 5), lm["Ax_ref"].reshape(2 * S2, 5)
    # the thesis's instants are the n = 4 samples 2, 4 (1-based) of every interval
    assert np.allclose(Cm[1::2], Cb, rtol=0, atol=1e-9 * np.abs(Cb).max())
    assert np.allclose(xm[1::2], xb, rtol=0, atol=1e-9 * np.abs(xb).max())
    # rows at t_s + dt/4 from the rows' state Jacobians at t_s (A is invertible on its first
    # three planes' position part only, so carry the states instead): x(t_s) and dx/dz at the
    # thesis samples come from the default window, then the STM over dt/4
    win = p.window(k)
    t_s = win.los_times[0::2]  # the first sample of each interval (t_{j-1} + dt/2)
    nu = p.nu_at(np.concatenate([t_s, t_s + p.dt / 4]))
    n_int = t_s.size
    nu_a, nu_b = nu[:n_int], nu[n_int:]
    d0, Ju, Js = base.model.impulse_blocks(ref.dv, ref.c)
    Jz = base._chain(win.Gamma, Ju, Js)  # (6 S, nz): dx_s/dz at the thesis samples
    x_ref = win.F @ x1 + win.Gamma @ d0
    for j in range(n_int):
        Phi = np.column_stack([ya_propagate(e, nu_a[j], nu_b[j], p.orbit) for e in np.eye(6)])
        s = 2 * j  # index of t_s among the thesis samples
        rows = A @ Phi @ Jz[6 * s:6 * s + 6]
        const = A @ Phi @ x_ref[6 * s:6 * s + 6]
        m = 4 * j + 2  # t_{j} + 3 dt / 4 among the n = 4 samples (0-based)
        assert np.abs(Cm[m] - rows).max() < 1e-8 * np.abs(rows).max()
        assert np.abs(xm[m] - const).max() < 1e-8 * (1.0 + np.abs(const).max())


def test_los_samples_qp_must_be_a_non_negative_integer(small):
    from proxops.validation import InputError

    sc, _ = small
    for bad in (-1, 2.5, True):
        with pytest.raises(InputError, match="los_samples_qp"):
            replace(sc.mpc, los_samples_qp=bad)


def test_ldp_factor_extension_is_the_fresh_factor():
    """The bordered Cholesky update of ``FlatnessMpc._ldp_factor`` (a round that frees
    variables appends their block) gives the factor of the enlarged matrix: ``R^-T H R^-1 =
    I`` on the variables in order, ``C R^-1`` by a plain product, and the fresh
    factorization's values."""
    rng = np.random.default_rng(5)
    n, m = 40, 25
    A = rng.standard_normal((n, n))
    H = A @ A.T + 0.1 * np.eye(n)
    C = rng.standard_normal((m, n))
    first = rng.permutation(n)[:23]
    rest = np.setdiff1d(np.arange(n), first)
    fac = FlatnessMpc._ldp_factor(H, C, first, None)
    for add in (rest[:5], rest[5:6], rest[6:]):  # three rounds, one of a single variable
        order = np.concatenate([fac[0], add])
        fac = FlatnessMpc._ldp_factor(H, C, order, fac)
        o, Ri, X = fac
        assert np.array_equal(o, order)
        assert np.allclose(np.tril(Ri, -1), 0.0)
        assert np.abs(Ri.T @ H[np.ix_(o, o)] @ Ri - np.eye(o.size)).max() < 1e-9
        assert np.abs(X - C[:, o] @ Ri).max() < 1e-9 * (1.0 + np.abs(X).max())
        fresh = FlatnessMpc._ldp_factor(H, C, order, None)
        assert np.abs(fresh[1] - Ri).max() < 1e-9 * (1.0 + np.abs(Ri).max())
    # an order that does not extend the previous one is factorized afresh
    o2 = np.arange(n)[::-1]
    assert np.abs(FlatnessMpc._ldp_factor(H, C, o2, fac)[1]
                  - FlatnessMpc._ldp_factor(H, C, o2, None)[1]).max() == 0.0


def test_partial_pricing_and_factor_updates_give_the_free_all_optimum(small):
    """Freeing at most ``free_per_round`` failing variables per round (here 1, so that every
    step takes several rounds) with the least-distance factor extended between rounds gives,
    on every step of a recorded closed loop with mishaps, the plan of the previous rule
    (every failing variable freed at once, refactored each round) and Clarabel's objective
    on the same QP."""
    from proxops.control.qp_backends import make_backend

    sc, plan = small
    p = sc.problem
    args = []

    class Recorded(FlatnessMpc):
        def step(self, *a):
            args.append(a)
            return super().step(*a)

    run_closed_loop(p, plan, Recorded(p, sc.mpc), sc.mishaps, seed=3)
    assert len(args) == p.N - 1
    capped = FlatnessMpc(p, replace(sc.mpc, free_per_round=1, ldp_update=True))
    old = FlatnessMpc(p, replace(sc.mpc, free_per_round=0, ldp_update=False))
    sizes: list[list[int]] = []
    extended = []
    inner, factor = capped._daqp, capped._ldp_factor

    def spy(Hh, *a, **k):
        sizes[-1].append(Hh.shape[0])
        return inner(Hh, *a, **k)

    def spy_factor(H, C, order, prev):
        extended.append(prev is not None and order.size > prev[0].size)
        return factor(H, C, order, prev)

    capped._daqp, capped._ldp_factor = spy, spy_factor
    for a in args:
        sizes.append([])
        s_new, s_old = capped.step(*a), old.step(*a)
        assert s_new.ok and s_old.ok
        assert np.abs(s_new.plan.dv - s_old.plan.dv).max() < 1e-6
        assert np.abs(s_new.plan.c - s_old.plan.c).max() < 1e-6
        H, f, C, lo, up, lb, ub = capped.build(*a)
        cl = make_backend("clarabel", H, C, lb, ub).solve(f, lo, up)
        assert cl.ok
        z = np.concatenate([(s_new.plan.dv - a[3].dv).ravel("F"),
                            (s_new.plan.c - a[3].c).ravel("F")])
        assert np.all(C @ z <= up + 1e-6) and np.all(C @ z >= lo - 1e-6)
        o_new, o_cl = (float(f @ x + 0.5 * x @ H @ x) for x in (z, cl.z))
        assert abs(o_new - o_cl) < 1e-6 * max(1.0, abs(o_cl))
    # the cap acted: some round grew the reduced QP by exactly one variable, and that round
    # extended the previous factor instead of refactoring
    assert any(b - a_ == 1 for s in sizes for a_, b in itertools.pairwise(s))
    assert any(extended)


def test_qp_replay_example_judges_the_variants_against_clarabel(small):
    """``examples/rendezvous_qp_replay.py``: every variant's step objective is Clarabel's on
    the same QP; a KKT tolerance that accepts any reduced QP shows up as a positive gap (so
    the measure can see a wrong answer), and the module's tolerance is restored after."""
    sc, plan = small
    mod = load_example("rendezvous_qp_replay")
    tol = mpc_mod._KKT_TOL
    variants = ["default:", "free_all:free_per_round=0", "full:fix_idle_thrusters=false"]
    out = mod.main(scenario=sc, nlp_plan=plan, repeats=1, variants=variants)
    assert out["steps"] == sc.problem.N - 1
    for v in out["variants"].values():
        assert v["failures"] == 0
        assert max(abs(g) for g in v["objective_gap_vs_clarabel"]) < 1e-6
        assert len(v["daqp_calls"]) == out["steps"]
    assert out["variants"]["free_all"]["settings"] == {"free_per_round": 0}
    assert all(len(c) == 1 for c in out["variants"]["full"]["daqp_calls"])  # no rounds
    loose = mod.main(scenario=sc, nlp_plan=plan, repeats=1, variants=["default:"],
                     kkt_tol=1e6)
    assert loose["variants"]["default"]["objective_gap_vs_clarabel_max"] > 1e-4
    assert mpc_mod._KKT_TOL == tol
    with pytest.raises(InputError, match="--variant"):
        mod.main(scenario=sc, nlp_plan=plan, variants=["nocolon"])
    with pytest.raises(InputError, match="--variant"):
        mod.main(scenario=sc, nlp_plan=plan, variants=["x:bogus_setting=1"])


def test_softened_wheel_rows_recover_a_qp_the_cone_softening_cannot(small, monkeypatch):
    """The recovery's second stage (``_solve_soft_los(wheels=True)``): a QP made infeasible by
    one wheel row (its lower bound moved 0.3 above the row's largest value over the bounds and
    the pinning, an independent HiGHS LP) is not recovered by softening the cone rows, and is
    by softening the wheel rows too, at the least total row violation of an independent LP;
    and a step whose QP fails everywhere else records that stage."""
    from scipy.optimize import linprog

    sc, plan = small
    mpc, _, (Hs, fs, Cs, lo, up, lbs, ubs) = _first_step_scaled_qp(sc, plan)
    m, r = mpc._n_los_rows, mpc._n_rw_rows
    assert r > 0
    i = m  # the first wheel row
    pin = slice(m + r, Cs.shape[0])
    bounds = list(zip(lbs, ubs))
    lp = linprog(-Cs[i], A_eq=Cs[pin], b_eq=up[pin], bounds=bounds, method="highs")
    assert lp.status == 0
    lo2 = lo.copy()
    lo2[i] = -lp.fun + 0.3
    assert not mpc._solve_daqp(1, Hs, fs, Cs, lo2, up, lbs, ubs).ok
    assert not mpc._solve_soft_los(Hs, fs, Cs, lo2, up, lbs, ubs).ok
    rec = mpc._solve_soft_los(Hs, fs, Cs, lo2, up, lbs, ubs, wheels=True)
    assert rec.ok
    z = rec.z
    tol = 1e-6 * (1.0 + np.abs(Cs).max() * np.abs(z).max())
    assert np.all(z >= lbs - tol) and np.all(z <= ubs + tol)
    assert np.abs(Cs[pin] @ z - up[pin]).max() < tol  # the pinning stays hard
    # least total violation of the cone and wheel rows over bounds + pinning (LP in [z, s, t])
    nz, Cl, Cw = z.size, Cs[:m], Cs[m:m + r]
    A = np.vstack([np.hstack([Cl, -np.eye(m), np.zeros((m, r))]),
                   np.hstack([Cw, np.zeros((r, m)), -np.eye(r)]),
                   np.hstack([-Cw, np.zeros((r, m)), -np.eye(r)])])
    b = np.concatenate([up[:m], up[m:m + r], -lo2[m:m + r]])
    ok = np.isfinite(b)
    lp2 = linprog(np.concatenate([np.zeros(nz), np.ones(m + r)]), A_ub=A[ok], b_ub=b[ok],
                  A_eq=np.hstack([Cs[pin], np.zeros((pin.stop - pin.start, m + r))]),
                  b_eq=up[pin], bounds=bounds + [(0, None)] * (m + r), method="highs")
    assert lp2.status == 0 and lp2.fun >= 0.3 - 1e-6
    rw = Cw @ z
    viol = (np.maximum(Cl @ z - up[:m], 0.0).sum() + np.maximum(rw - up[m:m + r], 0.0).sum()
            + np.maximum(lo2[m:m + r] - rw, 0.0).sum())
    assert viol == pytest.approx(lp2.fun, rel=1e-2)
    # wiring: every solver and the cone-only stage fail, the wheel stage solves the step
    p = sc.problem
    x1, att = _first_sample(p, plan)
    step_mpc = FlatnessMpc(p, replace(sc.mpc, fallback=None))  # no Clarabel stage here
    ref = step_mpc.shift(plan, att[1:], att[0])
    real = FlatnessMpc._solve_soft_los

    def first_stage_fails(self, *a, wheels=False):
        if not wheels:
            return BackendResult(None, False, "forced", 0, 0.0)
        return real(self, *a, wheels=True)

    monkeypatch.setattr(mpc_mod.FlatnessMpc, "_solve_daqp",
                        lambda self, *a: BackendResult(None, False, "forced", 0, 0.0))
    monkeypatch.setattr(mpc_mod.FlatnessMpc, "_solve_soft_los", first_stage_fails)
    st = step_mpc.step(1, x1, att, ref)
    assert st.ok and st.status == "forced->soft_los:forced->soft_wheels:optimal", st.status


def test_execution_backoff_bounds_the_truth_under_the_extreme_mishaps(small):
    """``FlatnessMpc._execution_backoff``: for the cone rows of interval j (here j = 0 and 2),
    ``c @ dV_j`` bounds the change of ``a' rho(t_s)`` that the execution error of node j's
    impulse causes on the nonlinear truth (two-body propagation of both vehicles, the impulse
    fired by ``RendezvousTruth.apply_impulses``), over level errors of +-eps_max per thruster
    and misalignments of angle theta_max about 60 axes; and it is tight (the worst of those
    mishaps reaches >= 80% of it on every row it makes matter), so half of it is exceeded."""
    from proxops.astro.elements import Elements
    from proxops.scenarios.rendezvous.mission import _taylor_rows
    from proxops.sim.truth.rendezvous import RendezvousTruth

    sc, plan = small
    p = sc.problem
    eps, th = 0.17, 5.5
    mpc = FlatnessMpc(p, replace(sc.mpc, los_backoff_level=eps,
                                 los_backoff_misalignment_deg=th))
    c, node = mpc._execution_backoff(0, mpc._linearize(0, p.x0, plan))
    assert c.shape == (5 * p.N * p.n_los, p.vehicle.thrusters.n)
    assert np.array_equal(node, np.repeat(np.arange(p.N), 5 * p.n_los))
    # los_backoff_scope = "first_interval": the first interval's rows alone, the same values
    first = FlatnessMpc(p, replace(mpc.settings, los_backoff_scope="first_interval"))
    c1, node1 = first._execution_backoff(0, first._linearize(0, p.x0, plan))
    assert np.array_equal(c1, c[:5 * p.n_los]) and not node1.any()
    # the window's tail after t_N (the braking impulse at t_N and beyond) is not backed off
    ck, nk = mpc._execution_backoff(p.N - 2, mpc._linearize(p.N - 2, p.x0, plan))
    assert np.array_equal(nk, np.repeat(np.arange(2), 5 * p.n_los)) and ck.shape[0] == nk.size
    w = p.vehicle.wheels
    truth = RendezvousTruth(p.vehicle.inertia, p.h_tot, w.h_max, w.hdot_max, p.orbit.mu,
                            rtol=1e-11)
    y = truth.initial_state(Elements(p.orbit.a, p.orbit.e, 0.0, 0.0, 0.0, float(p.nu0)),
                            p.x0, p.sigma0)
    W, sp = p.vehicle.thrusters.directions, p.spline

    def cmd_at(t):  # the plan's wheel command on the interval starting at t (Taylor rows)
        T = np.stack([sp.basis([t], m)[0] / np.prod(np.arange(1, m + 1)) for m in range(6)])
        return truth.command(t, T @ plan.c)

    i = np.arange(60) + 0.5  # a Fibonacci sphere of rotation axes
    ph, lam = np.arccos(1.0 - 2.0 * i / 60), np.pi * (1.0 + 5.0**0.5) * i
    axes = np.stack([np.cos(lam) * np.sin(ph), np.sin(lam) * np.sin(ph), np.cos(ph)], 1)
    assert np.allclose(cmd_at(0.0), truth.command(0.0, _taylor_rows(p) @ plan.c))
    for j in (0, 2):
        t_j = j * p.dt
        if j == 2:  # the nominal plan flown from t_0 to t_2
            for jj in range(2):
                y, _ = truth.apply_impulses(y, W, plan.dv[:, jj])
                y = truth.propagate(jj * p.dt, y, (jj + 1) * p.dt, cmd_at(jj * p.dt))
        ts = p.window(0).los_times[j * p.n_los:(j + 1) * p.n_los]
        cmd = cmd_at(t_j)

        def rows(y1, t_j=t_j, ts=ts, cmd=cmd):
            out, t0 = [], t_j
            for t1 in ts:
                y1 = truth.propagate(t0, y1, t1, cmd)
                t0 = t1
                out.append(p.los.A[:, :3] @ truth.relative_state(y1)[:3])
            return np.concatenate(out)

        r = slice(5 * p.n_los * j, 5 * p.n_los * (j + 1))
        for dv in (np.array([0.3, 0.0]), np.array([0.2, 0.15])):
            bound = c[r] @ dv
            nominal = rows(truth.apply_impulses(y, W, dv)[0])
            worst = np.full(bound.size, -np.inf)
            for signs in itertools.product((1.0, -1.0), repeat=dv.size):
                for n in axes:
                    y1, _ = truth.apply_impulses(y, W, dv, np.radians(th) * n,
                                                 eps * np.array(signs))
                    worst = np.maximum(worst, rows(y1) - nominal)
            assert np.all(worst <= bound * (1.0 + 1e-3) + 1e-6), (j, dv, worst / bound)
            if dv[1] == 0.0:  # one thruster: tight
                assert np.all(worst >= 0.8 * bound), (j, worst / bound)


def test_heaviside_zero_weights_only_the_terms_at_t_N(small):
    """``heaviside_zero = h(0)``: the QP's Hessian and gradient move, between h(0) = 1 and 0,
    by exactly the t_N terms: on the attitude blocks ``2 (gamma_sigma K0_N' K0_N +
    gamma_sigma_dot K1_N' K1_N)`` and ``2 (gamma_sigma K0_N' (sigma_N - sigma_f) +
    gamma_sigma_dot K1_N' sigma_dot_N)`` (the spline basis at the t_N node, evaluated here),
    and linearly in h(0) (h(0) = 0.5 lies halfway, the state terms included)."""
    sc, plan = small
    p = sc.problem
    x1, att = _first_sample(p, plan)
    out = {}
    for h0 in (1.0, 0.5, 0.0, "1 attitude only", "0 attitude only"):
        # "attitude only": the state weights made negligible, so that the attitude blocks
        # hold the attitude terms alone (the state terms see Dc through the impulses too)
        st = (replace(sc.mpc, heaviside_zero=float(h0[0]), gamma_rho=1e-30,
                      gamma_rho_dot=1e-30) if isinstance(h0, str)
              else replace(sc.mpc, heaviside_zero=h0))
        mpc = FlatnessMpc(p, st)
        ref = mpc.shift(plan, att[1:], att[0])
        out[h0] = mpc.build(1, x1, att, ref)[:2]
    nT, nc = p.vehicle.thrusters.n, p.n_coeffs
    nxi = nT * (p.N + 1)
    t_rel = (p.N - 1) * p.dt  # t_N in the window of step 1
    k0, k1 = (p.spline.basis([t_rel], o)[0] for o in (0, 1))
    s_N, sd_N = (p.spline.evaluate(ref.c, t_rel, o)[0] for o in (0, 1))
    gs, gsd = sc.mpc.gamma_sigma, sc.mpc.gamma_sigma_dot
    dH = out["1 attitude only"][0] - out["0 attitude only"][0]
    df = out["1 attitude only"][1] - out["0 attitude only"][1]
    for a in range(3):
        sl = slice(nxi + a * nc, nxi + (a + 1) * nc)
        assert np.allclose(dH[sl, sl], 2.0 * (gs * np.outer(k0, k0) + gsd * np.outer(k1, k1)),
                           rtol=1e-9, atol=1e-9)
        assert np.allclose(df[sl], 2.0 * (gs * k0 * (s_N[a] - p.sigmaf[a]) + gsd * k1 * sd_N[a]),
                           rtol=1e-9, atol=1e-9)
    assert np.abs((out[1.0][0] - out[0.0][0])[:nxi, :nxi]).max() > 1.0  # t_N state terms
    assert np.allclose(out[0.5][0], 0.5 * (out[1.0][0] + out[0.0][0]), rtol=1e-12, atol=1e-9)
    assert np.allclose(out[0.5][1], 0.5 * (out[1.0][1] + out[0.0][1]), rtol=1e-12, atol=1e-9)
    with pytest.raises(InputError, match="heaviside_zero"):
        replace(sc.mpc, heaviside_zero=1.5)


def test_cone_exits_are_counted_at_the_nodes_the_los_instants_and_in_between(small):
    """The run record splits the truth's cone exits by instant: recounted here from the dense
    samples by their times (nodes: multiples of dt; LOS instants: multiples of dt / n_los),
    on a realization with large mishaps that leaves the cone."""
    sc, plan = small
    p = sc.problem
    big = Mishaps((0.0, 0.0, 0.0), (8.0, 8.0, 8.0), 0.0, 0.4, "std")
    r = run_closed_loop(p, plan, FlatnessMpc(p, sc.mpc), big, seed=3)
    t = np.array([s[0] for s in r["samples"]])
    depth = np.maximum(0.0, -p.los.margins(np.array([s[1][:3] for s in r["samples"]])).min(1))
    out = depth > 1e-6

    def on_grid(step):
        return np.abs(t / step - np.rint(t / step)) < 1e-9

    assert r["los_violations"] == out.sum() > 0
    assert r["los_violations"] > r["los_violations_at_los_instants"] == (
        out & on_grid(p.dt / p.n_los)).sum() > r["los_violations_at_nodes"]
    assert r["los_violations_at_nodes"] == (out & on_grid(p.dt)).sum() > 0
    assert r["los_max_depth_at_nodes_m"] == pytest.approx(
        depth[on_grid(p.dt)].max(), abs=1e-12)


def test_compiled_wheel_map_gives_the_same_qp(small):
    """``jit_wheels``: the wheel function compiled to C gives the interpreted model's wheel
    momentum, torque and Jacobians, and so the same QP data, to rounding (the flatness maps
    themselves are checked against an integration of the attitude in test_rendezvous_models)."""
    sc, plan = small
    p = sc.problem
    x1, att = _first_sample(p, plan)
    out = []
    for jit in (False, True):
        mpc = FlatnessMpc(p, replace(sc.mpc, jit_wheels=jit))
        assert mpc.model.jit is jit
        ref = mpc.shift(plan, att[1:], att[0])
        win = p.window(1)
        out.append((mpc.model.wheels(ref.c, win.omega_li, win.omega_li_dot),
                    mpc.build(1, x1, att, ref)))
    for a, b in zip(out[0][0], out[1][0]):
        assert np.allclose(a, b, rtol=1e-13, atol=1e-15 * np.abs(a).max())
    for a, b in zip(out[0][1], out[1][1]):
        fin = np.isfinite(a)
        assert np.array_equal(fin, np.isfinite(b))
        assert np.allclose(a[fin], b[fin], rtol=1e-12, atol=1e-12 * np.abs(a[fin]).max())


def test_closed_loop_with_the_execution_backoff_still_brakes_at_the_target(small):
    """With the back-off on (the robust NLP plan and the QP's robust rows, bounds of a
    10% / 3 deg mishap model at 3 sigma), a mishap-free loop reaches the target as the thesis
    loop does: the rows of the window's tail after t_N are not backed off, so the braking
    impulse at t_N is not forbidden (it was: 2.7 m off at +60% dV before the tail was
    excluded), and the truth stays inside the cone; also with the inter-sample curvature
    rows on."""
    from proxops.scenarios.rendezvous.config import execution_error_bounds

    sc, _ = small
    p = sc.problem
    eps, th = execution_error_bounds(Mishaps((0.0, 0.0, 0.0), (3.0, 3.0, 3.0), 0.0, 0.1, "std"),
                                     3.0)
    robust = solve_nlp(p, convert_to_thruster_plan(p, solve_lp(p)), los_backoff=(eps, th)).plan
    mpc = FlatnessMpc(p, replace(sc.mpc, los_backoff_level=eps, los_backoff_misalignment_deg=th))
    r = run_closed_loop(p, robust, mpc, Mishaps(), seed=0)
    assert r["qp_failures"] == 0 and r["qp_recoveries"] == 0
    assert r["los_violations"] == 0
    assert r["terminal_position_error_m"] < 1.0
    assert r["dv_mpc_m_s"] < 1.1 * robust.dv_total
    # the same with the inter-sample curvature rows in every QP (the measured combination of
    # docs/RESULTS.md): every QP feasible, the same arrival
    curv = FlatnessMpc(p, replace(mpc.settings, los_intersample_margin=True))
    rc = run_closed_loop(p, robust, curv, Mishaps(), seed=0)
    assert rc["qp_failures"] == 0 and rc["qp_recoveries"] == 0
    assert rc["los_violations"] == 0
    assert rc["terminal_position_error_m"] < 1.0
    assert rc["dv_mpc_m_s"] < 1.1 * robust.dv_total


def _dense_arc_dips(p, plan, k, x_k, n=51):
    """For every arc between consecutive cone instants of window k flown by ``plan`` from
    ``x_k`` (the impulses from ``lvlh_impulses``, the motion from ``ya_propagate``: independent
    of the window matrices and of the acceleration map), the largest dip of each cone row's
    margin below its chord, (S, 5), and the margins at the arc ends (S + 1, 5)."""
    from proxops.astro.relative.yamanaka import ya_propagate

    d = p.lvlh_impulses(plan.dv, p.basis["node"] @ plan.c)
    A, b = p.los.A[:, :3], p.los.b
    h = p.dt / p.n_los
    dips, ends = [], [b - A @ x_k[:3]]
    x = np.asarray(x_k, float).copy()
    for j in range(p.N):
        x = x.copy()
        x[3:] += d[j]
        t_j = (k + j) * p.dt
        for i in range(p.n_los):
            tt = t_j + i * h + np.linspace(0.0, h, n)
            X = np.array([ya_propagate(x, p.nu_at(t_j), p.nu_at(t1), p.orbit) for t1 in tt])
            m = b[None, :] - X[:, :3] @ A.T
            u = np.linspace(0.0, 1.0, n)[:, None]
            dips.append(np.max(m[0] * (1.0 - u) + m[-1] * u - m, axis=0))
            ends.append(m[-1])
        x = X[-1]
    return np.array(dips), np.array(ends)


def test_intersample_margin_bounds_the_dense_arcs_between_the_samples(small):
    """``RendezvousProblem.intersample_maps``: on every arc between two cone instants of the
    plan, each cone row's margin dips below its chord by at most ``(h^2/8) max(0, -a' rho'')``
    over the arc's two ends (bound (*)), measured on a 51-point YA propagation of the same
    arc; and the bound is tight (a near-constant curvature: >= 90% of it is reached wherever
    it exceeds 0.1 mm), so half of it is exceeded."""
    sc, plan = small
    p = sc.problem
    d = p.lvlh_impulses(plan.dv, p.basis["node"] @ plan.c).ravel()
    Fq, Gq = p.intersample_maps(0)
    q = np.einsum("ka,seab,b->ske", p.los.A[:, :3], Fq, p.x0) + np.einsum(
        "ka,seab,b->ske", p.los.A[:, :3], Gq, d)  # (S, 5, 4): the margins at the arc ends
    bound = np.maximum(0.0, q[:, :, :2].max(axis=2))  # arc s ends at sample s
    # the right arc of sample s is the left arc of sample s + 1 (the last repeats its own)
    assert np.array_equal(q[:-1, :, 2:], q[1:, :, :2])
    assert np.array_equal(q[-1, :, 2:], q[-1, :, :2])
    dips, _ = _dense_arc_dips(p, plan, 0, p.x0)
    assert np.all(dips <= bound * (1.0 + 1e-3) + 1e-9), np.max(dips - bound)
    big = bound > 1e-4
    assert big.sum() >= 10
    assert np.all(dips[big] >= 0.9 * bound[big]), np.min(dips[big] / bound[big])


def test_qp_intersample_rows_are_the_sample_rows_tightened_by_the_dense_dip_bound(small):
    """With ``los_intersample_margin`` the step-1 QP holds, beside every cone row, the row
    ``a' rho(t_s) - (h^2/8) a' rho''(tau) <= b`` where the reference's margin (*) is positive,
    ``tau`` its worst arc end: at the reference (``z = 0``) its bound is the sample row's minus
    a dip bound of the two arcs beside t_s between the dip measured on the dense propagation
    of the reference and that dip / 0.9 (the tightness of the bound, test above); its
    gradient is the sample row's plus the map's chain through the impulses'
    finite-difference Jacobian; without the option no such row exists."""
    sc, plan = small
    p = sc.problem
    k = 1
    x1, att = _first_sample(p, plan)
    on = FlatnessMpc(p, replace(sc.mpc, los_intersample_margin=True, dc_max=10.0))
    ref = on.shift(plan, att[1:], att[0])
    _, _, C, _, up, _, _ = on.build(k, x1, att, ref)
    nz = ref.dv.size + ref.c.size
    keys = on._row_keys[nz:]
    curv = np.flatnonzero(keys // 10**12 == 4)
    assert curv.size >= 5
    off = FlatnessMpc(p, replace(sc.mpc, dc_max=10.0))
    off.build(k, x1, att, ref)
    assert not np.any(off._row_keys[nz:] // 10**12 == 4)
    dips, ends = _dense_arc_dips(p, ref, k, x1)
    S = dips.shape[0]
    win = p.window(k)
    J = _impulse_jacobian(p, ref)[2]
    Gq = p.intersample_maps(k)[1]
    code = keys[curv] - 4 * 10**12
    for row, c in zip(curv, code, strict=True):
        t_ms, plane = divmod(int(c), 5)
        s = int(np.argmin(np.abs(win.los_times * 1e3 - t_ms)))
        assert abs(win.los_times[s] * 1e3 - t_ms) < 1.0
        dip = max(dips[s, plane], dips[min(s + 1, S - 1), plane])
        assert dip > 0.0
        # bound at z = 0: b - a' rho(t_s) - dip (ends[s + 1] is the margin at t_s)
        tol = 1e-6 * dip + 1e-9
        assert ends[s + 1, plane] - dip / 0.9 - tol <= up[row] <= ends[s + 1, plane] - dip + tol
        a = p.los.A[plane, :3]
        qg = np.einsum("a,eab->eb", a, Gq[s]) @ J  # (4 ends, nz): the margin's gradient
        los = (p.los.A[plane] @ win.Gamma.reshape(S, 6, -1)[s]) @ J
        err = np.abs(qg + los[None, :] - C[row][None, :]).max(axis=1).min()
        assert err < 1e-6 * np.abs(los).max()


def test_terminal_cost_at_nodes_drops_exactly_the_mid_interval_samples(small):
    """``terminal_cost_at = "nodes"``: the terminal state cost keeps the LOS samples at or
    after t_N that fall on a node, and the step-1 Hessian loses exactly the dense
    ``2 (G_mid J)' Q (G_mid J)`` of the others (``G_mid`` Gamma's rows there, ``J`` the
    finite-difference Jacobian of ``lvlh_impulses``); the attitude terms are unchanged."""
    sc, plan = small
    p = sc.problem
    k = 3  # window [t_3, t_9]: 3 intervals after t_N = t_6, 3 mid-interval samples
    x1, att = _first_sample(p, plan)
    los = FlatnessMpc(p, sc.mpc)
    nodes = FlatnessMpc(p, replace(sc.mpc, terminal_cost_at="nodes"))
    ref = los.shift(plan, att[1:], att[0])
    win = p.window(k)
    tN = p.N * p.dt
    r_los, r_nodes = los._terminal_gamma(k)[0], nodes._terminal_gamma(k)[0]
    s_los, s_nodes = r_los[::6] // 6, r_nodes[::6] // 6
    on_node = np.isclose(np.mod(win.los_times[s_los] + 1e-6, p.dt), 1e-6)
    assert np.array_equal(s_nodes, s_los[on_node]) and (~on_node).sum() >= 2
    assert np.all(win.los_times[s_los] >= tN - 1e-6)
    H1 = los.build(k, x1, att, ref)[0]
    H2 = nodes.build(k, x1, att, ref)[0]
    J = _impulse_jacobian(p, ref)[2]
    mid = s_los[~on_node]
    G = win.Gamma[(mid[:, None] * 6 + np.arange(6)[None, :]).ravel()] @ J
    st = sc.mpc
    q = np.tile(np.r_[np.full(3, st.gamma_rho), np.full(3, st.gamma_rho_dot)], mid.size)
    dense = 2.0 * G.T @ (G * q[:, None])
    assert np.abs((H1 - H2) - dense).max() < 1e-6 * np.abs(dense).max()



def test_terminal_attitude_pin_holds_sigma_f_and_rest_at_t_N_where_the_cost_does_not(small):
    """``terminal_attitude``: at step 1 of the unperturbed plan the thesis's cost alone turns
    the two-thruster body at t_N (its braking impulse there) away from ``sigma_f``; with
    ``pinned`` the solved plan's spline, evaluated at t_N independently of the QP's rows, is at
    ``sigma_f`` (and still rotating); with ``at_rest`` its rate there is zero as well; the
    step's pinning to the measured attitude at t_k holds in every case."""
    sc, plan = small
    p = sc.problem
    k = 1
    x1, att = _first_sample(p, plan)
    ref = FlatnessMpc(p, sc.mpc).shift(plan, att[1:], att[0])
    assert np.abs(p.spline.evaluate(ref.c, (p.N - k) * p.dt)[0] - p.sigmaf).max() < 1e-12
    t_N = (p.N - k) * p.dt  # window time of t_N
    got = {}
    for mode in ("cost", "pinned", "at_rest"):
        st = FlatnessMpc(p, replace(sc.mpc, terminal_attitude=mode)).step(k, x1, att, ref)
        assert st.ok and st.status == "optimal", (mode, st.status)
        got[mode] = [p.spline.evaluate(st.plan.c, t_N, o)[0] for o in (0, 1)]
        for order in range(3):  # the measured attitude at t_k stays pinned
            start = p.spline.evaluate(st.plan.c, 0.0, order)[0]
            assert np.abs(start - att[order]).max() < 1e-9
    assert np.abs(got["cost"][0] - p.sigmaf).max() > 1e-2
    assert np.abs(got["pinned"][0] - p.sigmaf).max() < 1e-9
    assert np.abs(got["pinned"][1]).max() > 1e-5
    assert np.abs(got["at_rest"][0] - p.sigmaf).max() < 1e-9
    assert np.abs(got["at_rest"][1]).max() < 1e-10
    with pytest.raises(InputError, match="terminal_attitude"):
        replace(sc.mpc, terminal_attitude="hard")


def test_closed_loop_with_the_final_attitude_at_rest_ends_at_sigma_f_on_the_truth(small):
    """``terminal_attitude = "at_rest"``, mishap-free loop on the nonlinear truth: the run ends
    at ``sigma_f`` with no rotation relative to LVLH (the truth's own state at t_N, after the
    wheels followed the plans), every QP feasible and inside the cone, at the target; the
    thesis's cost alone (same run) ends turned away from ``sigma_f`` and rotating. (On this
    6-node two-thruster problem the hold costs ~+24% dV, and with the scenario's mishaps it
    misses by 2-14 m: measured, docs/RESULTS.md.)"""
    sc, plan = small
    p = sc.problem
    out = {}
    for mode in ("cost", "at_rest"):
        mpc = FlatnessMpc(p, replace(sc.mpc, terminal_attitude=mode))
        out[mode] = run_closed_loop(p, plan, mpc, Mishaps(), seed=0)
    r = out["at_rest"]
    assert r["qp_failures"] == 0 and r["qp_recoveries"] == 0
    assert r["los_violations"] == 0
    assert r["terminal_attitude_error_deg"] < 1e-3
    assert r["terminal_rate_error_deg_s"] < 1e-3
    assert r["terminal_position_error_m"] < 0.5
    assert out["cost"]["terminal_attitude_error_deg"] > 1.0
    assert out["cost"]["terminal_rate_error_deg_s"] > 0.05


def test_clamped_refit_keeps_the_nlp_plans_rest_at_t_N_where_the_thesis_refit_gives_a_slope(small):
    """``refit_end_slope``: shifting the NLP plan (at rest at t_N, its clamped end) onto the
    window of step k, the thesis's refit (3.39) interpolates the node attitudes and gives t_N a
    slope; ``clamped`` keeps ``sigma_dot(t_N) = 0``, read off the fitted spline independently
    of the refit's rows, and still passes through every node attitude but the one after t_N,
    with the measured start rates and rest at the window's end; the QP then solves on it."""
    sc, plan = small
    p = sc.problem
    x1, att = _first_sample(p, plan)
    assert np.abs(p.spline.evaluate(plan.c, p.N * p.dt, 1)[0]).max() < 1e-12  # NLP: at rest
    node_sig = p.spline.evaluate(plan.c, np.arange(p.N + 1) * p.dt)  # the plan's node attitudes
    for k in (1, 2, p.N - 1):
        t_n = (p.N - k) * p.dt  # window time of t_N
        free = FlatnessMpc(p, sc.mpc).shift(plan, att[1:], att[0], k=k)
        cl_mpc = FlatnessMpc(p, replace(sc.mpc, refit_end_slope="clamped"))
        clamped = cl_mpc.shift(plan, att[1:], att[0], k=k)
        assert np.abs(p.spline.evaluate(free.c, t_n, 1)[0]).max() > 1e-5, k
        assert np.abs(p.spline.evaluate(clamped.c, t_n, 1)[0]).max() < 1e-12, k
        want = np.vstack([att[0], node_sig[2:], np.tile(p.sigmaf, (1, 1))])  # shifted nodes
        got = p.spline.evaluate(clamped.c, np.arange(p.N + 1) * p.dt)
        keep = np.arange(p.N + 1) != p.N - k + 1
        assert np.abs(got[keep] - want[keep]).max() < 1e-10, k
        for order, v in ((1, att[1]), (2, att[2])):
            assert np.abs(p.spline.evaluate(clamped.c, 0.0, order)[0] - v).max() < 1e-10
            assert np.abs(p.spline.evaluate(clamped.c, p.N * p.dt, order)[0]).max() < 1e-12
    st = cl_mpc.step(1, x1, att, cl_mpc.shift(plan, att[1:], att[0], k=1))
    assert st.ok and st.status == "optimal"
    with pytest.raises(InputError, match="refit_end_slope"):
        replace(sc.mpc, refit_end_slope="hermite")
    with pytest.raises(InputError, match="the new window's step"):
        cl_mpc.shift(plan, att[1:], att[0])
