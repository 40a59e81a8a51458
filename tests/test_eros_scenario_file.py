"""Eros scenario files (``proxops run eros --config``, ``run eros-navigation --config``,
``sweep eros-* --config``): the tables reach the controller and the filters, a run folder's
config.toml repeats the run, flags override the file, and bad files fail before any work."""

from __future__ import annotations

from dataclasses import replace

import pytest

from proxops.cli import main
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.mission import build_loop
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.eros.scenario_file import (
    load_eros_navigation,
    load_eros_run,
    load_eros_sweep_base,
    navigation_tables,
    run_tables,
)
from proxops.sim.results import RunFolder
from proxops.validation import InputError

_FILE = """
name = "short-i60"
[run]
inclination_deg = 60.0
days = 0.5
navigation = "ukf"
seed = 4
[mpc]
orbit_horizon = 30
attitude_gamma = 500.0
[filters]
eta = 0.9
star_noise = "fixed"
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_tables_reach_the_controllers_and_the_filters(tmp_path):
    name, cfg = load_eros_run(_write(tmp_path, _FILE))
    assert name == "short-i60"
    assert (cfg.inclination_deg, cfg.days, cfg.seed) == (60.0, 0.5, 4)
    loop, _ = build_loop(cfg)
    assert loop.om.mpc.N == 30 and loop.om.tuning.orbit_gamma == 1000.0  # default kept
    assert loop.am.mpc.Q[0, 0] == 500.0 and loop.om.mpc.Q[1, 1] == 1000.0  # gamma (Table 6.3)
    assert loop.am.lag == pytest.approx(0.1)  # the run's attitude_mpc_lag rule, not [mpc]
    assert loop.nav.cfg.tuning.eta == 0.9 and loop.nav.cfg.tuning.star_noise == "fixed"
    assert loop.nav.cfg.seed == 4
    # without a file: the thesis's Table 6.3 horizon and the default filters
    loop0, _ = build_loop(ErosRunConfig(navigation="ukf", days=0.5))
    assert loop0.om.mpc.N == 40 and loop0.nav.cfg.tuning.eta == 0.98


def test_flags_override_the_file(tmp_path):
    _, cfg = load_eros_run(_write(tmp_path, _FILE), days=2.0, controller="keplerian",
                           inclination_deg=None)
    assert (cfg.days, cfg.controller, cfg.inclination_deg) == (2.0, "keplerian", 60.0)
    assert cfg.mpc == {"orbit_horizon": 30, "attitude_gamma": 500.0}


def test_run_folder_config_repeats_the_run(tmp_path):
    _, cfg = load_eros_run(_write(tmp_path, _FILE))
    RunFolder(tmp_path / "a").write_config(run_tables(cfg))
    _, again = load_eros_run(tmp_path / "a" / "config.toml")
    # the same run; the UKF run's folder writes its orbit process out (session 13)
    assert cfg.navigation == "ukf"
    assert again == replace(cfg, filters={**cfg.filters, "orbit_process": "rk4"})
    assert again.filter_tuning() == cfg.filter_tuning()
    nav = NavigationConfig(days=2.0, sync="orb_to_att", seed=7)
    RunFolder(tmp_path / "b").write_config(navigation_tables(nav))
    _, nav2 = load_eros_navigation(tmp_path / "b" / "config.toml")
    assert nav2 == nav


def test_navigation_file_and_flags(tmp_path):
    p = _write(tmp_path, '[navigation]\nsync = "none"\nlandmarks = 200\n'
                         '[filters]\nadapt_orbit = "dynamics"\n')
    _, cfg = load_eros_navigation(p, days=1.0, filters={"star_noise": None})
    assert (cfg.sync, cfg.landmarks, cfg.days) == ("none", 200, 1.0)
    assert cfg.tuning.adapt_orbit == "dynamics" and cfg.tuning.star_noise == "mapped"


@pytest.mark.parametrize("text, field", [
    ("[mpc]\norbit_horizon = 0\n", "mpc.orbit_horizon"),
    ("[mpc]\norbit_horizon = 2.5\n", "mpc.orbit_horizon"),
    ("[mpc]\nu_max = -1.0\n", "mpc.u_max"),
    ("[mpc]\nu_max = true\n", "mpc.u_max"),
    ("[mpc]\nhorizon = 3\n", "mpc.horizon"),
    ("[mpc]\nsolver = \"osqp\"\n", "mpc.solver"),
    ("[filters]\neta = 2.0\n[run]\nnavigation = \"ukf\"\n", "filters.eta"),
    ("[filters]\neta = 0.5\n", "filters"),
    ("[run]\ndays = \"1\"\n", "run.days"),
    ("[run]\ncontroller = \"pid\"\n", "run.controller"),
    ("[run]\nmpc = 3\n", "run.mpc"),
    ("[runn]\ndays = 1\n", "runn"),
    ("days = 1\n", "days"),
    ("[run\n", "config"),
])
def test_bad_run_files_name_the_field(tmp_path, text, field):
    with pytest.raises(InputError) as exc:
        load_eros_run(_write(tmp_path, text))
    assert exc.value.field == field


def test_bad_navigation_files_name_the_field(tmp_path):
    for text, field in (("[navigation]\nsync = \"x\"\n", "navigation.sync"),
                        ("[navigation]\ntuning = 1\n", "navigation.tuning"),
                        ("[filters]\ntheta = -1.0\n", "filters.theta"),
                        ("[run]\ndays = 1\n", "run")):
        with pytest.raises(InputError) as exc:
            load_eros_navigation(_write(tmp_path, text))
        assert exc.value.field == field


def test_sweep_base_takes_only_what_the_study_does_not_vary(tmp_path, monkeypatch):
    with pytest.raises(InputError, match="set by the study") as exc:
        load_eros_sweep_base(_write(tmp_path, "[run]\ndays = 2.0\n"))
    assert exc.value.field == "run.days"
    base = load_eros_sweep_base(_write(tmp_path, "[run]\nseed = 3\n[mpc]\norbit_horizon = 20\n"
                                                 "[filters]\neta = 0.9\n"))
    import proxops.scenarios.eros.sweep as sweep

    seen = {}

    def fake_campaign(task, cases, **kw):
        seen["cases"] = cases
        kw["out_dir"].mkdir(parents=True)
        return []

    monkeypatch.setattr(sweep, "run_campaign", fake_campaign)
    sweep.run_eros_sweep("eros-inclination", tmp_path / "out", days=1.0, inclinations=(30.0,),
                         navigation="ukf", base=base, progress=False)
    cases = seen["cases"]
    assert len(cases) == 3
    for c in cases:
        assert c["base"]["mpc"] == {"orbit_horizon": 20} and c["base"]["seed"] == 3
        assert "days" not in c["base"] and "inclination_deg" not in c["base"]
    with pytest.raises(InputError, match="filters"):
        sweep.run_eros_sweep("eros-inclination", tmp_path / "out2", days=1.0,
                             inclinations=(30.0,), navigation="perfect", base=base,
                             progress=False)


def test_cli_refuses_bad_files_before_any_work(tmp_path, capsys):
    bad = _write(tmp_path, "[mpc]\norbit_dt = 0.0\n")
    for argv in (["run", "eros", "--config", str(bad), "--out", str(tmp_path / "r")],
                 ["sweep", "eros-inclination", "--config", str(bad),
                  "--out", str(tmp_path / "w")],
                 ["run", "eros-navigation", "--config", str(tmp_path / "missing.toml"),
                  "--out", str(tmp_path / "n")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err
        assert ("mpc.orbit_dt = 0.0" in err) or ("config = " in err and "not found" in err)
    assert not any((tmp_path / d).exists() for d in ("r", "w", "n"))


def test_shipped_example_file_is_valid():
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "eros_i60_ukf_short.toml"
    name, cfg = load_eros_run(path)
    assert name == "i60-ukf-short" and cfg.navigation == "ukf" and cfg.mpc["orbit_horizon"] == 30
