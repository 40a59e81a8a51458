"""examples/ibs_mission_split.py: a short mission's CPU split adds up and restores the code."""

from __future__ import annotations

import json

import pytest

from example_module import load_example
from proxops.control import mpc_tracking
from proxops.scenarios.ibs_deorbit import controller


def test_mission_split_adds_up(tmp_path):
    tune, step = controller.tune, mpc_tracking.RobustMpcTracking.step
    out = load_example("ibs_mission_split").split(str(tmp_path / "run"), "quick", 0.02)
    assert controller.tune is tune and mpc_tracking.RobustMpcTracking.step is step
    cpu, parts = out["cpu_s"], out["step_parts_cpu_s"]
    assert out["syntheses"] == len(out["synthesis_cpu_each_s"]) == 1  # no re-tuning in 0.02 d
    assert out["calls"]["step: truth"] == out["control_instants"] > 0
    assert sum(parts.values()) == pytest.approx(out["cpu_steps_without_retunes_s"], rel=1e-9)
    assert all(parts[k] > 0.0 for k in ("step: truth", "step: MPC step", "step: recorder"))
    stages = [v for k, v in cpu.items() if k.startswith("synthesis: ") and "[" not in k
              and k.count(":") == 1]
    assert 0.0 < sum(stages) <= cpu["synthesis"]
    assert cpu["certificate: invariance LPs"] <= cpu["certificate"]
    assert out["cpu_setup_other_s"] >= 0.0
    assert json.loads((tmp_path / "run" / "split.json").read_text()) == out
