"""The eros-navigation command and the example at a short horizon: results folder contents,
summary keys, bad input, and seeded reproducibility."""

import json
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

from proxops.cli import main
from proxops.scenarios.eros import NavigationConfig, simulate_navigation
from proxops.validation import InputError

ROOT = Path(__file__).resolve().parents[1]


def test_run_eros_navigation_cli(tmp_path, capsys):
    out = tmp_path / "nav"
    rc = main(["run", "eros-navigation", "--days", "0.02", "--out", str(out), "--quiet"])
    assert rc == 0
    for f in ("config.toml", "summary.json", "timeseries.parquet", "report.html"):
        assert (out / f).is_file()
    assert len(list((out / "figures").glob("*.png"))) == 5
    s = json.loads((out / "summary.json").read_text())
    for k in ("position_error_mean_m", "position_error_max_m", "radial_error_mean_m",
              "attitude_error_max_deg", "gyro_bias_error_deg_h", "gravity_error_pct"):
        assert k in s
    assert set(s["gravity_error_pct"]) >= {"C20", "C22", "S22"}
    assert s["position_error_mean_m"] < 30.0
    # the time series carries the attitude filter's rate error, degree-2 means and repairs
    from proxops.sim.results import RunFolder
    ts = RunFolder(out).read_timeseries()
    n = len(ts["t"])
    assert ts["rate_err"].shape == (n, 3) and ts["repairs"].shape == (n, 2)
    assert np.all(np.abs(ts["rate_err"]) < 1e-5)             # rad/s: the filter tracks the rate
    assert ts["est_att_C20"].shape == (n,)
    # the field's rule, before any work, reported under the flag
    assert main(["run", "eros-navigation", "--inclination", "180", "--quiet",
                 "--out", str(tmp_path / "bad")]) == 2
    assert "--inclination = 180.0: must lie in [0, 180) deg" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
    # the run-folder rule: the finished run's folder is refused before any work
    assert main(["run", "eros-navigation", "--days", "0.01", "--quiet", "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_bad_configuration_and_seeds():
    with pytest.raises(InputError, match="radius_m"):
        NavigationConfig(radius_m=10e3)
    with pytest.raises(InputError, match="sync"):
        NavigationConfig(sync="both")
    snaps = []
    a = simulate_navigation(NavigationConfig(days=0.005, seed=4),
                            snapshot=lambda p: snaps.append(p), snapshot_every_s=180.0)
    b = simulate_navigation(NavigationConfig(days=0.005, seed=4))
    # snapshots of a long run hold the series so far (here after 180 s and 360 s)
    assert [len(p.t) for p in snaps] == [5, 10]
    np.testing.assert_array_equal(snaps[0].pos_err_rtn, a.pos_err_rtn[:5])
    np.testing.assert_array_equal(a.pos_err_rtn, b.pos_err_rtn)
    np.testing.assert_array_equal(a.att_residuals, b.att_residuals)


def test_example_runs(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["eros_navigation.py", "0.3"])
    runpy.run_path(str(ROOT / "examples" / "eros_navigation.py"), run_name="__main__")
    assert "C20" in capsys.readouterr().out
