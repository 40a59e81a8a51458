"""Rendezvous closed loop on the truth (thesis Algorithm 1) at a short horizon, the example
script, and the recorded (never raised) QP failure."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from proxops.control.flatness import mpc as mpc_mod
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.control.flatness.nlp import solve_nlp
from proxops.control.flatness.warm_start import convert_to_thruster_plan, solve_lp
from proxops.control.qp_backends import BackendResult
from proxops.scenarios.rendezvous import Mishaps, load_scenario, run_closed_loop

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"boundary": {"duration_s": 300.0, "position0_m": [120.0, 40.0, 40.0],
                      "velocity0_m_s": [-0.2, 0.0, 0.0]},
         "planner": {"n_intervals": 6, "n_rw": 4}}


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
    # ... and that plan trades attitude accuracy for fuel through the soft terminal cost
    # (gamma_sigma = 2 per MRP^2 against 1 per m/s; docs/RESULTS.md)
    assert r["terminal_attitude_error_deg"] < 30.0
    assert r["dv_mpc_m_s"] < 1.1 * plan.dv_total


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
    r = run_closed_loop(sc.problem, plan, FlatnessMpc(sc.problem, sc.mpc), Mishaps(), seed=0)
    assert r["qp_failures"] == sc.problem.N - 1
    assert set(r["qp_status"]) == {"forced failure->clarabel:forced failure"}  # + fallback
    # the NLP plan flown open loop still arrives (no mishaps)
    assert r["terminal_position_error_m"] < 1.0


def test_example_script_runs_short():
    spec = importlib.util.spec_from_file_location("rv_example",
                                                  ROOT / "examples" / "rendezvous_flatness.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.main(short=True, seed=2)
    assert r["los_violations"] == 0 and r["qp_failures"] == 0
