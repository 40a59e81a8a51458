"""``examples/eros_out_of_plane_budget.py`` (thesis Table 6.4): the gravity budget's
inequalities and the run statistics against hand-computed values."""

import numpy as np
import pytest

from example_module import load_example
from proxops.sim.results import RunFolder

OOP = load_example("eros_out_of_plane_budget")


def test_cancelling_the_normal_gravity_costs_between_zero_and_its_own_integral():
    r = OOP.gravity_budget(90.0, days=0.5, step=300.0)
    k = 1000.0 / (9.8066 * 2900.0)
    # ||(a_r, a_t, a_n)|| - ||(a_r, a_t)|| lies in [0, |a_n|] pointwise (triangle inequality)
    assert 0.0 < r["cancel_a_n_adds_kg"] <= k * r["mean_abs_a_n"] * 0.5 * 86400.0 * 1.05
    assert r["thesis_free_minus_nullified_kg"] == pytest.approx(2.4366 - 1.3926)


def test_run_controls_reads_the_loop_log(tmp_path):
    t = 36.0 * np.arange(1, 101)
    u = np.zeros((100, 3))
    u[:, 0], u[:, 1], u[:, 2] = 3e-6, 1e-6, 4e-6
    mee = np.zeros((100, 6))
    mee[:, 0], mee[:, 1], mee[:, 3] = 34e3, 0.01, np.tan(np.radians(45.0))  # e = 0.01, i = 90
    mee[:, 5] = np.pi / 2  # L: q = h sin L - k cos L = 1
    mee[-1, 3] = np.tan(np.radians(44.0))  # i = 88 deg at the end
    RunFolder(tmp_path).write_timeseries({"t": t, "mee": mee, "u_O": u})
    r = OOP.run_controls(tmp_path)
    k = 1000.0 / (9.8066 * 2900.0) * 36.0 * 100
    assert r["fuel_kg"] == pytest.approx(k * np.sqrt(26.0) * 1e-6, rel=1e-12)
    assert r["fuel_without_u_n_kg"] == pytest.approx(k * np.sqrt(10.0) * 1e-6, rel=1e-12)
    assert r["mean_abs_u_rtn"] == pytest.approx([3e-6, 1e-6, 4e-6])
    assert r["inclination_start_end_deg"] == pytest.approx([90.0, 88.0])
    assert r["mean_abs_u_n_over_u_t"] == pytest.approx(4.0)
    assert r["mean_e"] == pytest.approx(0.01)
    # (2.8) at L = 90 deg, f = e, g = 0 (w = 1): u_n moves (f, g) by (0, f q / w) = (0, e),
    # u_t by (((1 + w) cos L + f) / w, ((1 + w) sin L + g) / w) = (e, 2): the lever is ~e / 2
    assert r["lever_fg_n_over_t"] == pytest.approx(0.01 / np.hypot(0.01, 2.0), rel=1e-9)


def test_window_metrics_use_only_the_window(tmp_path):
    win = load_example("eros_window_metrics")
    t = 36.0 * np.arange(1, 4801)  # 2 days
    r = np.where(t < 86400.0, 35e3, 34e3 + 10.0 * np.sin(t / 1e4))  # 1 km off on day 1
    u = np.zeros((t.size, 3))
    u[t >= 86400.0, 1] = 2e-6
    RunFolder(tmp_path).write_timeseries({"t": t, "radius": r, "u_O": u})
    m = win.window_metrics(tmp_path, from_days=1.0)
    day2 = t >= 86400.0
    assert m["dR_max_m"] == pytest.approx(np.abs(10.0 * np.sin(t[day2] / 1e4)).max())
    assert m["dR_mean_m"] < 10.0
    assert m["fuel_kg"] == pytest.approx(1000.0 / (9.8066 * 2900.0) * 36.0 * 2e-6 * day2.sum())
    assert win.window_metrics(tmp_path, from_days=0.0)["dR_max_m"] == pytest.approx(1000.0)
    with pytest.raises(ValueError, match="from_days"):
        win.window_metrics(tmp_path, from_days=3.0)
