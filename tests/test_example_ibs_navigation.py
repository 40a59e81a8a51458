"""The relative-navigation example runs and shows what its header says (short run)."""

import importlib.util
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ibs_relative_navigation.py"


def test_example_runs():
    spec = importlib.util.spec_from_file_location("ibs_relative_navigation", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(steps=300)
    assert np.all(out["e_max"] <= out["e_bound"]) and np.all(out["e_max"] > 0.3 * out["e_bound"])
    assert np.all(out["w_hat_max"] <= out["W"])
