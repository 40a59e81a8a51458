"""examples/eros_bias_vs_radius.py: the unmodelled gravity-gradient torque against an
independent scaling law, and the daily radius / bias table of a results folder."""

import numpy as np


def _mod():
    from example_module import load_example
    return load_example("eros_bias_vs_radius")


def test_unmodelled_torque_scales_as_r_to_the_minus_n_plus_3():
    """With degrees 0..14 modelled the rest is the degree-15 field, whose gravity gradient
    (and so the torque on masses 1-10 m from the centre of mass, to first order in d / r)
    falls as r^-(15 + 3): one sample at t = 0 (same direction) at r and 1.1 r. With every
    degree modelled nothing is left."""
    m = _mod()
    one = 1.0  # days such that arange(0, days * 86400, step) is the single sample t = 0
    a, _ = m.unmodelled_torque(34e3, modelled_degree=14, step_s=1e6, days=one)
    b, _ = m.unmodelled_torque(37.4e3, modelled_degree=14, step_s=1e6, days=one)
    assert a > 0
    np.testing.assert_allclose(b / a, 1.1 ** -18, rtol=5e-3)
    z, _ = m.unmodelled_torque(34e3, modelled_degree=15, step_s=1e6, days=one)
    assert z < 1e-9 * a
    # the 5-15 residual grows as the orbit descends (the example's measurement)
    hi, _ = m.unmodelled_torque(34e3, step_s=3600.0, days=0.5)
    lo, _ = m.unmodelled_torque(32e3, step_s=3600.0, days=0.5)
    assert lo > 1.2 * hi


def test_daily_radius_and_bias_of_a_results_folder(tmp_path):
    from proxops.estimation.sensors import DEG_PER_H
    from proxops.sim.results import RunFolder

    t = np.arange(1, 6 * 2400 + 1) * 36.0
    day = (t - 1e-9) // 86400
    radius = 34e3 - 100.0 * day
    bias = np.zeros((t.size, 3))
    bias[:, 2] = (0.001 + 0.0005 * day) * DEG_PER_H
    RunFolder(tmp_path).write_timeseries({"t": t, "radius": radius, "bias_err": bias})
    out = _mod().daily_radius_and_bias(tmp_path)
    np.testing.assert_allclose(out["radius_km"], 34.0 - 0.1 * np.arange(6), atol=1e-3)
    np.testing.assert_allclose(out["bias_deg_h"], 0.001 + 0.0005 * np.arange(6), atol=1e-5)
    assert out["corr_days_3_on"] < -0.99
