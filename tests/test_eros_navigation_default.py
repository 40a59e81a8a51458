"""The navigation default of session 13 (issue 13): the orbit UKF of degree 6 with the truth's
0.1 1/s thrust lag and the RK4 process in every Eros entry point that runs the UKFs, the
thesis's filter one file away, and the configs and campaigns written before the flip still
meaning what they meant (docs/RESULTS.md, "Thesis ch. 6: Eros navigation", session 13)."""

from __future__ import annotations

import itertools
import json
import tomllib
from dataclasses import asdict, replace
from pathlib import Path

import pytest

from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.eros.scenario_file import (
    load_eros_navigation,
    load_eros_run,
    load_eros_sweep_base,
    run_tables,
)
from proxops.validation import InputError

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
# the run that recommended the default (session 10, degree 6 + lag + RK4 written out by hand)
OPTION_RUN = RESULTS / "eros-navigation-orbit-degree" / "n6-s1-i90" / "config.toml"
THESIS_NAV = ROOT / "examples" / "eros_thesis_navigation.toml"
THESIS_MPC = ROOT / "examples" / "eros_thesis_navigation_mpc.toml"


def _orbit_filter(cfg) -> tuple[int, float, str]:
    """(degree, thrust lag, process) of a NavigationConfig or an ErosRunConfig."""
    if isinstance(cfg, NavigationConfig):
        return cfg.n_orbit_filter, cfg.orbit_actuator_lag, cfg.tuning.orbit_process
    return cfg.orbit_filter_degree, cfg.orbit_actuator_lag, cfg.filter_tuning().orbit_process


def test_the_default_is_the_session_10_option_run():
    # the archived config of the explicit-option run, read as written: the default with its
    # inclination / days / seed must be the same configuration, field by field
    _, archived = load_eros_navigation(OPTION_RUN)
    _, default = load_eros_navigation(None, inclination_deg=90.0, days=14.0, seed=1)
    assert asdict(default) == asdict(archived)
    assert _orbit_filter(default) == (6, 0.1, "rk4")
    assert _orbit_filter(ErosRunConfig(navigation="ukf")) == (6, 0.1, "rk4")


def test_the_thesis_files_are_the_thesis_filter():
    name, nav = load_eros_navigation(THESIS_NAV)
    assert name == "thesis-navigation" and _orbit_filter(nav) == (4, 0.0, "euler")
    # everything else is the default
    assert asdict(replace(nav, n_orbit_filter=6, orbit_actuator_lag=0.1,
                          tuning=replace(nav.tuning, orbit_process="rk4"))) == \
        asdict(NavigationConfig())
    _, run = load_eros_run(THESIS_MPC, navigation="ukf")
    assert _orbit_filter(run) == (4, 0.0, "euler")
    # the sweeps take the same file (it sets no study field)
    assert _orbit_filter(load_eros_sweep_base(THESIS_MPC)) == (4, 0.0, "euler")
    with pytest.raises(InputError, match=r"filters.*need navigation = 'ukf'"):
        load_eros_run(THESIS_MPC)  # perfect navigation has no filters


def test_the_default_reaches_every_loop_filter_and_constellation_member():
    from proxops.scenarios.eros.mission import build_loop, satellite_configs

    cfg = ErosRunConfig(navigation="ukf", satellites=3, days=0.01)
    members = satellite_configs(cfg)
    assert len(members) == 3
    for member in members:
        assert _orbit_filter(member) == (6, 0.1, "rk4")
    loop, _ = build_loop(members[1])
    nav = loop.nav
    assert nav.orb.n_max == 6 and nav.orb.n == 51  # 6 MEE + 45 coefficients of degree 2-6
    assert nav.cfg.orbit_actuator_lag == 0.1 and nav.orb.tuning.orbit_process == "rk4"
    thesis, _ = build_loop(replace(members[1], orbit_actuator_lag=0.0, orbit_filter_degree=4,
                                   filters={"orbit_process": "euler"}))
    assert thesis.nav.orb.n == 27 and thesis.nav.orb.tuning.orbit_process == "euler"


def test_perfect_navigation_takes_the_default_and_the_thesis_value_only():
    # the default and the value every config before the flip records pass (both unused)
    for lag, degree in ((0.1, 6), (0.0, 4), (0.1, 4), (0.0, 6)):
        ErosRunConfig(orbit_actuator_lag=lag, orbit_filter_degree=degree)
    with pytest.raises(InputError, match=r"orbit_actuator_lag = 0.2: needs navigation = 'ukf'"
                       r".*default 0.1 or the thesis's 0.0"):
        ErosRunConfig(orbit_actuator_lag=0.2)
    with pytest.raises(InputError, match=r"orbit_filter_degree = 5: needs navigation = 'ukf'"):
        ErosRunConfig(orbit_filter_degree=5)
    with pytest.raises(InputError, match=r"run.orbit_filter_degree = 5"):
        from proxops.scenarios.eros.sweep import shared_settings

        shared_settings(ErosRunConfig(navigation="ukf", orbit_filter_degree=5), "perfect")


def test_a_run_folder_config_states_the_orbit_filter(tmp_path):
    cfg = ErosRunConfig(navigation="ukf", days=0.01)
    tables = run_tables(cfg)
    assert tables["run"]["orbit_filter_degree"] == 6
    assert tables["run"]["orbit_actuator_lag"] == 0.1
    assert tables["filters"] == {"orbit_process": "rk4"}
    assert "filters" not in run_tables(ErosRunConfig())  # perfect: no filters
    # the run's summary.json records the same (its "config")
    assert cfg.to_record()["filters"] == {"orbit_process": "rk4"}
    assert cfg.to_record() == {**tables["run"], "mpc": {}, "filters": tables["filters"]}


def _archived_configs() -> list[Path]:
    out = []
    for path in sorted(RESULTS.rglob("config.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        if isinstance(data.get("navigation"), dict) or (
                isinstance(data.get("run"), dict) and "a0_km" in data["run"]):
            out.append(path)
    return out


def test_every_archived_eros_config_loads_and_means_what_its_run_ran():
    """Each archived ``run eros`` / ``run eros-navigation`` config in the scenario layout loads,
    states the orbit filter's three settings itself (so no default decides them), and says
    what the run's own ``summary.json`` (written by the run) records: the [run] settings and
    [filters] overrides of ``run eros`` (a setting it leaves out was then the thesis's), the
    estimated degree of ``run eros-navigation`` (its coefficients' names)."""
    from proxops.scenarios.eros.config import LEGACY_NAVIGATION

    paths = _archived_configs()
    assert len(paths) >= 80  # 52 run eros + 34 run eros-navigation at the flip
    for path in paths:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        summary = json.loads((path.parent / "summary.json").read_text(encoding="utf-8"))
        if "navigation" in data:
            # its summary does not record the filter; a key written out in session 13 (the
            # field did not exist when the run was made) carries the thesis's value
            _, cfg = load_eros_navigation(path)
            assert {"n_orbit_filter", "orbit_actuator_lag"} <= set(data["navigation"]), path
            assert "orbit_process" in data["filters"], path
            lines = path.read_text(encoding="utf-8").splitlines()
            for note, entry in itertools.pairwise(lines):
                if note.startswith("# written out in session 13"):
                    key, value = (v.strip() for v in entry.split("="))
                    legacy = {"n_orbit_filter": "4", "orbit_actuator_lag": "0.0",
                              "orbit_process": '"euler"'}
                    assert value == legacy[key], path
            assert set(summary) >= {"position_error_mean_m", "gravity_error_pct"}, path
            continue
        _, cfg = load_eros_run(path)
        if cfg.navigation != "ukf":
            continue
        assert {"orbit_filter_degree", "orbit_actuator_lag"} <= set(data["run"]), path
        assert "orbit_process" in data["filters"], path
        ran = summary["config"]
        expected = (ran.get("orbit_filter_degree", LEGACY_NAVIGATION["orbit_filter_degree"]),
                    ran.get("orbit_actuator_lag", LEGACY_NAVIGATION["orbit_actuator_lag"]),
                    ran["filters"].get("orbit_process", LEGACY_NAVIGATION["orbit_process"]))
        assert _orbit_filter(cfg) == expected, path


# --- the sweeps: a case states its orbit filter; a case of before the flip keeps its meaning


def _fake_run(seen):
    def run_eros(cfg, out, quiet=False):
        seen.append(cfg)
        metrics = dict.fromkeys(("fuel_kg", "dR_mean_m", "dR_max_m", "torque_mean_mNm",
                                 "pitch_mean_signed_deg", "cpu_s_per_day"), 1.0)
        return None, {**metrics, "gravity": None, "error": None}
    return run_eros


def test_sweep_cases_state_the_orbit_filter_and_old_cases_mean_the_thesis_filter():
    from proxops.scenarios.eros.sweep import case_config, shared_settings

    assert shared_settings(None, "ukf") == {"orbit_actuator_lag": 0.1, "orbit_filter_degree": 6,
                                            "filters": {"orbit_process": "rk4"}}
    assert shared_settings(None, "perfect") == {}
    thesis = shared_settings(load_eros_sweep_base(THESIS_MPC), "ukf")
    assert (thesis["orbit_filter_degree"], thesis["orbit_actuator_lag"],
            thesis["filters"]) == (4, 0.0, {"orbit_process": "euler"})
    case = {"variant": "learning", "inclination_deg": 90.0, "a0_km": 34.0, "days": 0.01,
            "navigation": "ukf", "out": "x"}
    # a case of a campaign before session 13 (no base: the then defaults)
    assert _orbit_filter(case_config(case)) == (4, 0.0, "euler")
    # a case of before session 13 with a --config (the lag written, degree 4 left out)
    old = {**case, "base": {"seed": 0, "orbit_actuator_lag": 0.1, "filters": {}}}
    assert _orbit_filter(case_config(old)) == (4, 0.1, "euler")
    new = {**case, "base": shared_settings(None, "ukf")}
    assert _orbit_filter(case_config(new)) == (6, 0.1, "rk4")
    # perfect navigation: an old case's lag 0.0 is dropped, not refused
    perfect = {**case, "navigation": "perfect", "base": {"orbit_actuator_lag": 0.0}}
    assert case_config(perfect).navigation == "perfect"


def _old_campaign(folder: Path, cases: list[dict]) -> None:
    """A campaign as the code before session 13 left it: its cases as that code wrote them,
    the first finished, the others not (their checkpoints removed)."""
    from proxops.campaign.runner import run_campaign
    from proxops.scenarios.eros import sweep

    run_campaign(sweep.eros_case, cases, workers=1, out_dir=folder, progress=False,
                 description="eros-inclination", checkpoint_dir=folder)
    for ckpt in (folder / "checkpoints").glob("ckpt-*.*"):
        if not ckpt.name.startswith("ckpt-000000000000."):
            ckpt.unlink()


def test_an_old_ukf_campaign_resumes_at_its_own_filter_or_is_refused(tmp_path, monkeypatch):
    import proxops.scenarios.eros.mission as mission
    from proxops.scenarios.eros.sweep import run_eros_sweep

    seen: list = []
    monkeypatch.setattr(mission, "run_eros", _fake_run(seen))
    out = (tmp_path / "study").absolute()
    cases = [{"variant": v, "inclination_deg": 90.0, "a0_km": 34.0, "days": 0.01,
              "navigation": "ukf", "out": str(out / "runs" / f"{v}-i90-a34")}
             for v in ("learning", "keplerian", "free")]
    _old_campaign(out, cases)
    assert len(seen) == 3 and all(_orbit_filter(c) == (4, 0.0, "euler") for c in seen)
    seen.clear()
    kwargs = dict(days=0.01, workers=1, inclinations=(90.0,), progress=False,
                  navigation="ukf", resume=True)
    # the same command now means the new default: refused, naming the way to resume
    with pytest.raises(InputError, match=r"--resume.*before session 13.*orbit_actuator_lag = "
                       r"0.0, orbit_filter_degree = 4, orbit_process = 'euler'.*"
                       r"eros_thesis_navigation_mpc.toml"):
        run_eros_sweep("eros-inclination", out, **kwargs)
    assert seen == []
    # with the thesis's settings written out: accepted, case 0 read back, 1-2 run as then
    records, _ = run_eros_sweep("eros-inclination", out, base=load_eros_sweep_base(THESIS_MPC),
                                **kwargs)
    assert [r["error"] for r in records] == [None] * 3
    assert len(seen) == 2 and all(_orbit_filter(c) == (4, 0.0, "euler") for c in seen)
    campaign = json.loads((out / "campaign.json").read_text(encoding="utf-8"))
    assert campaign["resumed_cases"] == 1


def test_an_old_lag_rk4_campaign_at_degree_4_is_refused_naming_the_degree(tmp_path,
                                                                          monkeypatch):
    # before session 13 with a --config of lag + RK4 (issue 14's campaigns): degree 4 left out
    import proxops.scenarios.eros.mission as mission
    from proxops.scenarios.eros.sweep import run_eros_sweep

    seen: list = []
    monkeypatch.setattr(mission, "run_eros", _fake_run(seen))
    out = (tmp_path / "lagrk4").absolute()
    f = tmp_path / "lagrk4.toml"
    f.write_text('[run]\norbit_actuator_lag = 0.1\n[filters]\norbit_process = "rk4"\n')
    old_base = {k: v for k, v in load_eros_sweep_base(f).to_dict().items()
                if k not in ("inclination_deg", "a0_km", "a_ref_km", "controller",
                             "out_of_plane", "days", "navigation", "satellites",
                             "orbit_filter_degree")}  # as the code before the flip wrote it
    cases = [{"variant": "learning", "inclination_deg": 60.0, "a0_km": 34.0, "days": 0.01,
              "navigation": "ukf", "out": str(out / "runs" / "learning-i60-a34"),
              "base": old_base}]
    _old_campaign(out, cases)
    assert _orbit_filter(seen[0]) == (4, 0.1, "rk4")
    kwargs = dict(days=0.01, workers=1, inclinations=(60.0,), progress=False,
                  navigation="ukf", variants=("learning",), resume=True)
    with pytest.raises(InputError, match=r"leave out the orbit UKF's orbit_filter_degree = 4 "
                       r"\(the then default\)"):
        run_eros_sweep("eros-inclination", out, base=load_eros_sweep_base(f), **kwargs)
    f.write_text('[run]\norbit_actuator_lag = 0.1\norbit_filter_degree = 4\n'
                 '[filters]\norbit_process = "rk4"\n')
    records, _ = run_eros_sweep("eros-inclination", out, base=load_eros_sweep_base(f), **kwargs)
    assert [r["error"] for r in records] == [None] and len(seen) == 1  # read back, not run


def test_an_old_perfect_campaign_resumes_and_a_new_ukf_one_too(tmp_path, monkeypatch):
    import proxops.scenarios.eros.mission as mission
    from proxops.scenarios.eros.sweep import run_eros_sweep, shared_settings

    seen: list = []
    monkeypatch.setattr(mission, "run_eros", _fake_run(seen))
    # perfect navigation with a --config before the flip: its cases carried lag 0.0
    out = (tmp_path / "perfect").absolute()
    base = shared_settings(ErosRunConfig(torque_unit=2.0), "perfect")
    old_base = {**base, "orbit_actuator_lag": 0.0}
    cases = [{"variant": v, "inclination_deg": 30.0, "a0_km": 34.0, "days": 0.01,
              "navigation": "perfect", "out": str(out / "runs" / f"{v}-i30-a34"),
              "base": old_base} for v in ("learning", "keplerian", "free")]
    _old_campaign(out, cases)
    seen.clear()
    records, _ = run_eros_sweep("eros-inclination", out, days=0.01, workers=1,
                                inclinations=(30.0,), progress=False,
                                base=ErosRunConfig(torque_unit=2.0), resume=True)
    assert len(seen) == 2 and all(c.torque_unit == 2.0 for c in seen)
    assert [r["error"] for r in records] == [None] * 3
    # a campaign of today's default resumes with its own command
    out2 = (tmp_path / "ukf").absolute()
    kwargs = dict(days=0.01, workers=1, inclinations=(150.0,), progress=False,
                  navigation="ukf", variants=("learning", "keplerian"))
    run_eros_sweep("eros-inclination", out2, **kwargs)
    for ckpt in (out2 / "checkpoints").glob("ckpt-000000000001.*"):
        ckpt.unlink()
    seen.clear()
    run_eros_sweep("eros-inclination", out2, resume=True, **kwargs)
    assert len(seen) == 1 and _orbit_filter(seen[0]) == (6, 0.1, "rk4")
