"""Hovering scenario (thesis Sec. 5.6): validated config, a short run into a results folder."""

import json

import numpy as np
import pytest

from proxops.scenarios.hovering import (
    CONTROLLERS,
    REQUIRED_SUMMARY_KEYS,
    load_scenario,
    run_hovering,
    scenario_from_dict,
)
from proxops.sim.results import RunFolder
from proxops.validation import InputError


def test_presets_hold_the_thesis_parameters():
    sc = load_scenario()
    p = sc.parameters
    assert sc.name == "thesis"
    assert (p.mu_km3_s2, p.j2, p.r_earth_km) == (398600.4, 1.08264e-3, 6378.14)
    assert (p.ballistic_leader_kg_m2, p.ballistic_follower_kg_m2) == (139.80, 175.90)
    assert p.perigee_altitude_km == 650.0 and p.inclination_deg == 98.0
    assert p.rho0_m == (400.0, 300.0, -40.0) and p.box_m == (50, 150, -25, 25, -25, 25)
    assert (p.dv_min_m_s, p.dv_max_m_s) == (1e-3, 0.1)
    assert sc.controller.kind == "event" and sc.controller.dnu_deg == 1.0
    assert sc.controller.n_nu == 100 and sc.simulation.hover_orbits == 10.0
    assert load_scenario(preset="quick").simulation.hover_orbits == 2.0
    g = load_scenario(controller="global", e0=0.2)
    assert g.controller.global_tau_i_deg == 5.0 and g.parameters.e0 == 0.2
    assert load_scenario(controller="global-30").controller.global_tau_i_deg == 30.0
    assert scenario_from_dict(sc.to_dict()) == sc  # round trip of config.toml data
    assert set(CONTROLLERS) == {"event", "event-reactive", "global", "global-30"}


@pytest.mark.parametrize(("data", "field", "rule"), [
    ({"parameters": {"e0": 1.2}}, "parameters.e0", "[0, 0.9]"),
    ({"parameters": {"e0": "x"}}, "parameters.e0", "must be a number"),
    ({"parameters": {"dv_min_m_s": 0.2}}, "parameters.dv_min_m_s", "<= dv_max"),
    ({"parameters": {"box_m": [50, 150, 1, 25, -25, 25]}}, "parameters.box_m", "straddle"),
    ({"parameters": {"rho0_m": [1, 2]}}, "parameters.rho0_m", "3 numbers"),
    ({"parameters": {"atmosphere": "jacchia"}}, "parameters.atmosphere", "one of"),
    ({"parameters": {"bogus": 1}}, "parameters.bogus", "not a parameters setting"),
    ({"controller": {"kind": "mpc"}}, "controller.kind", "one of"),
    ({"controller": {"tau_i_deg": 180.0}}, "controller.tau_i_deg", "multiple of 180"),
    ({"controller": {"n_impulses": 2}}, "controller.n_impulses", ">= 3"),
    ({"controller": {"delta_y": 5.0}}, "controller.delta_y", "< 0"),
    ({"simulation": {"hover_orbits": -1.0}}, "simulation.hover_orbits", "> 0"),
    ({"simulation": {"truth_rtol": 1e-3}}, "simulation.truth_rtol", "<= 1e-6"),
    ({"simulation": {"n_sub": 0}}, "simulation.n_sub", ">= 1"),
    ({"extra": {}}, "extra", "not a table"),
])
def test_bad_values_fail_up_front(data, field, rule):
    with pytest.raises(InputError) as exc:
        scenario_from_dict(data)
    assert exc.value.field == field
    assert rule in str(exc.value)


def test_load_errors(tmp_path):
    with pytest.raises(InputError, match="preset"):
        load_scenario(preset="nope")
    with pytest.raises(InputError, match="file not found"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[parameters]\ne0 = 0.95\n")
    with pytest.raises(InputError, match=r"parameters\.e0"):
        load_scenario(bad)
    with pytest.raises(InputError, match=r"controller\.kind"):
        load_scenario(controller="lqr")


def test_short_hovering_run_writes_every_output_and_stays_in_box(tmp_path):
    sc = load_scenario(preset="quick")  # thesis scenario, 2 hovering orbits
    folder, summary = run_hovering(sc, tmp_path / "run", quiet=True)
    for p in (folder.config_path, folder.summary_path, folder.timeseries_path,
              folder.report_path):
        assert p.is_file()
    names = {p.name for p in folder.figures()}
    assert {"fig5_08_11_trajectory.png", "fig5_12_13_indicators.png"} <= names
    stored = json.loads(folder.summary_path.read_text())
    for k in REQUIRED_SUMMARY_KEYS:
        assert k in stored
    assert summary["approach_acquired"]
    assert summary["time_in_box_pct"] >= 99.0
    assert summary["global_calls"] == 0
    assert 1 <= summary["impulses_executed"] <= summary["impulses_computed"]
    assert summary["fuel_m_s"] < 0.05
    assert summary["controller_cpu_s"] > 0.0
    ts = RunFolder(folder.path, create=False).read_timeseries()
    hov = ts["phase"] == 1
    assert ts["x"].shape[1] == 6 and hov.sum() == summary["samples"]
    assert np.isfinite(ts["G_xz"][hov]).all()
    assert "time_in_box_pct" in folder.report_path.read_text()
    back = scenario_from_dict(RunFolder(folder.path, create=False).read_config())
    assert back == sc
