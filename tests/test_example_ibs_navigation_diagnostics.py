"""examples/ibs_navigation_diagnostics.py (issue 10): short runs of the variants it compares."""

import numpy as np

from example_module import load_example

diag = load_example("ibs_navigation_diagnostics")


def test_filter_smooths_the_lidar_and_perfect_sensors_have_no_error():
    raw_sigma = 0.05 / np.sqrt(3.0)  # lidar velocity noise, uniform +-5 cm/min
    k = diag.run(60)
    assert k["outside_x"] == 0 and k["qp_fallbacks"] == 0 and k["w_usage_max"] <= 1.0
    # the default filter's out-of-plane velocity error is far below the lidar's (issue 10)
    assert k["est_error_std"][5] < 0.2 * raw_sigma
    assert k["L_diag"][5] < 0.1
    p = diag.run(60, sensor_model="none", navigation="raw")
    assert np.allclose(p["est_error_std"], 0.0) and "L_diag" not in p
    cg = sum(p["cold_gas_kg"])
    assert p["cold_gas_share_pct"] == 100.0 * cg / (cg + p["ion_kg"])
