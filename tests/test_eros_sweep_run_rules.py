"""A sweep's runs and a single run obey one rule (review leftover, issue 14 session 11).

``proxops sweep eros-*`` checks its shared settings and its days before the output folder is
claimed; a case then builds its own :class:`ErosRunConfig`. Before, the sweep wrote both rules
again: the UKF-only settings (``shared_settings``) and the days, which it took in (0, 60]
where every case refused days < 0.001 (a sweep of 0.0005 d claimed its folder and failed
every case). Each case below is written out by hand, not read from the code under test.
"""

from __future__ import annotations

import pytest

from proxops.scenarios.eros import sweep
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.eros.scenario_file import load_eros_sweep_base
from proxops.validation import InputError

# the settings of the two UKFs away from their defaults (0.1 1/s, degree 6 since session 13)
# and the thesis's values (0, 4), the field each place names, the rule
UKF_ONLY = [
    ("orbit_actuator_lag", 0.2, "run.orbit_actuator_lag",
     "needs navigation = 'ukf' (a setting of the orbit filter; with perfect navigation only "
     "its default 0.1 or the thesis's 0.0)"),
    ("orbit_filter_degree", 5, "run.orbit_filter_degree",
     "needs navigation = 'ukf' (a setting of the orbit filter; perfect navigation knows the "
     "degree-4 field: only the default 6 or the thesis's 4)"),
    ("filters", {"orbit_process": "rk4"}, "filters",
     "filter settings need navigation = 'ukf'"),
]


@pytest.mark.parametrize(("key", "value", "sweep_field", "rule"), UKF_ONLY)
def test_a_ukf_setting_is_refused_alike_by_a_run_and_by_a_sweep(key, value, sweep_field, rule):
    with pytest.raises(InputError) as run:
        ErosRunConfig(navigation="perfect", **{key: value})
    assert (run.value.field, run.value.value, run.value.rule) == (key, value, rule)
    base = ErosRunConfig(navigation="ukf", **{key: value})  # the UKFs take it
    with pytest.raises(InputError) as swept:
        sweep.shared_settings(base, "perfect")
    assert (swept.value.field, swept.value.value, swept.value.rule) == (sweep_field, value, rule)
    shared = sweep.shared_settings(base, "ukf")
    assert (shared[key] == value if key != "filters"
            else shared[key] == {**value, "orbit_process": "rk4"})


@pytest.mark.parametrize(("lag", "degree"), [(0.1, 6), (0.0, 4)])
def test_the_ukf_settings_at_the_default_or_thesis_value_pass_with_perfect_navigation(lag,
                                                                                    degree):
    # written at the defaults (0.1 1/s, degree 6) or at the thesis's (0, 4: every config
    # before session 13), no [filters]: nothing to refuse, and unused: left out of the cases
    cfg = ErosRunConfig(navigation="perfect", orbit_actuator_lag=lag,
                        orbit_filter_degree=degree, filters={})
    assert sweep.shared_settings(cfg, "perfect") == {
        k: v for k, v in cfg.to_dict().items()
        if k not in sweep.STUDY_FIELDS and k not in ("orbit_filter_degree",
                                                     "orbit_actuator_lag")}


def test_a_sweep_file_with_a_filter_setting_and_perfect_navigation_is_refused(tmp_path):
    f = tmp_path / "rk4.toml"
    f.write_text('[run]\norbit_actuator_lag = 0.2\n[filters]\norbit_process = "rk4"\n')
    with pytest.raises(InputError, match=r"^run.orbit_actuator_lag = 0.2: needs navigation"):
        sweep.run_eros_sweep("eros-inclination", tmp_path / "s", base=load_eros_sweep_base(f))
    assert not (tmp_path / "s").exists()


class _Started(Exception):
    pass


def _run_and_sweep(monkeypatch, tmp_path, taken: bool, **setting) -> tuple[str, str] | None:
    """A run's config and a sweep with ``setting``: both taken (the sweep reaches its
    campaign, stopped there), or the two errors' texts."""
    def started(*args, **kwargs):
        raise _Started

    monkeypatch.setattr(sweep, "run_campaign", started)
    if taken:
        ErosRunConfig(**setting)
        with pytest.raises(_Started):
            sweep.run_eros_sweep("eros-inclination", tmp_path / "s", **setting)
        return None
    with pytest.raises(InputError) as run:
        ErosRunConfig(**setting)
    with pytest.raises(InputError) as swept:
        sweep.run_eros_sweep("eros-inclination", tmp_path / "s", **setting)
    return str(run.value), str(swept.value)


@pytest.mark.parametrize(("days", "taken"), [(0.0005, False), (0.001, True), (1.0, True),
                                             (60.0, True), (60.5, False), (0.0, False)])
def test_a_sweep_takes_the_days_a_run_takes(monkeypatch, tmp_path, days, taken):
    # a run takes [0.001, 60] days (thesis: 14); the sweep must take the same, and refuse the
    # rest before its campaign starts
    errors = _run_and_sweep(monkeypatch, tmp_path, taken, days=days)
    if errors:
        assert errors == (f"days = {days}: must lie in [0.001, 60.0] days",) * 2


def test_the_sweep_command_refuses_too_few_days_before_claiming_its_folder(tmp_path, capsys):
    from proxops.cli import main

    out = tmp_path / "sweep"
    assert main(["sweep", "eros-inclination", "--days", "0.0005", "--inclinations", "30",
                 "--variants", "learning", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--days = 0.0005: must lie in [0.001, 60.0] days" in err, err
    assert not out.exists()


def _accepts(build, value) -> bool:
    try:
        build(value)
    except InputError:
        return False
    return True


# (field, probes, the values the thesis's setup takes, written out): a run's field and the
# component it feeds take the same values
CHOICES = [
    ("solver", ("daqp", "osqp", "piqp", "DAQP", ""), ["daqp", "osqp"]),
    ("out_of_plane", ("nullified", "free", "Free", "off"), ["nullified", "free"]),
]


@pytest.mark.parametrize(("name", "probes", "expected"), CHOICES)
def test_a_run_and_its_mpc_tuning_take_the_same_choices(name, probes, expected):
    from proxops.scenarios.eros.control import MpcTuning

    run = [p for p in probes if _accepts(lambda v: ErosRunConfig(**{name: v}), p)]
    mpc = [p for p in probes if _accepts(lambda v: MpcTuning(**{name: v}), p)]
    assert run == mpc == expected


def test_the_loop_and_the_run_refuse_an_attitude_frame_alike():
    from proxops.scenarios.eros.scheduler import GncLoop

    assert [p for p in ("estimate", "reference", "Estimate", "orbit")
            if _accepts(lambda v: ErosRunConfig(attitude_frame=v), p)] == ["estimate", "reference"]
    for bad in ("Estimate", "orbit"):
        with pytest.raises(InputError) as run:
            ErosRunConfig(attitude_frame=bad)
        with pytest.raises(InputError) as loop:  # the first check of GncLoop
            GncLoop(None, None, None, None, None, None, True, attitude_frame=bad)
        assert str(run.value) == str(loop.value)


def test_a_seed_has_one_rule_in_a_run_and_in_a_navigation_run():
    from proxops.scenarios.eros.config import NavigationConfig

    errors = []
    for build in (ErosRunConfig, NavigationConfig):
        build(seed=0)
        with pytest.raises(InputError) as exc:
            build(seed=-1)
        errors.append(str(exc.value))
    assert errors == ["seed = -1: must be an integer >= 0"] * 2


@pytest.mark.parametrize("navigation", ["perfect", "ukf", "kalman", "UKF"])
def test_a_sweep_takes_the_navigations_a_run_takes(monkeypatch, tmp_path, navigation):
    errors = _run_and_sweep(monkeypatch, tmp_path, navigation in ("perfect", "ukf"),
                            navigation=navigation)
    if errors:
        assert errors == (f"navigation = '{navigation}': must be one of perfect, ukf",) * 2
