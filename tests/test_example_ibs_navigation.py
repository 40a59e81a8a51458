"""The relative-navigation example runs and shows what its header says (short run)."""

import numpy as np

from example_module import load_example


def test_example_runs():
    out = load_example("ibs_relative_navigation").main(steps=300)
    assert np.all(out["e_max"] <= out["e_bound"]) and np.all(out["e_max"] > 0.3 * out["e_bound"])
    assert np.all(out["w_hat_max"] <= out["W"])
