"""`proxops bench mission`: the JSON it reports on a very short run (timings not asserted)."""

import pytest

from proxops.bench.mission import run


def test_bench_mission_reports_the_split_and_the_baseline():
    notes: list[str] = []
    out = run(days=0.02, baseline_days=0.005, target_rate_deg_s=30.0, note=notes.append)
    # progress notes (`proxops bench mission` prints them): stages and every quarter
    assert notes[:2] == ["synthesizing the controller",
                         "simulating 0.02 days on the compiled truth"]
    assert notes[2:5] == ["0.005 of 0.02 days", "0.01 of 0.02 days", "0.015 of 0.02 days"]
    assert notes[5].startswith("the SciPy baseline")
    assert out["target_rate_deg_s"] == 30.0
    assert out["control_steps"] >= 14
    for key in ("propagation_s", "beam_kernel_s", "controller_s", "qp_s", "wall_s",
                "navigation_s"):
        assert out[key] >= 0.0
    assert out["propagation_s"] <= out["wall_s"]
    # a tumbling target costs more right-hand-side evaluations than the paper's 0.2 deg/s
    assert out["rhs_evaluations_per_step"] > 100
    assert out["baseline_scipy_dop853"]["simulated_days"] > 0.0
    assert out["sim_days_per_wall_s"] > 0.0
    # the default flies the estimated target attitude: its EKF is timed inside the navigation
    assert out["target_attitude_source"] == "estimated"
    assert 0.0 < out["attitude_filter_s"] <= out["navigation_s"]
    assert out["attitude_filter_call_s"] > 0.0
    split = out["per_step_split_s"]
    assert set(split) == {"truth", "qp", "controller_outside_qp", "navigation_and_w_check",
                          "bookkeeping"}
    assert sum(split.values()) * out["control_steps"] == pytest.approx(
        out["wall_s"], rel=1e-9)
