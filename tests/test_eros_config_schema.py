"""Property-based test of the Eros run configurations (the analogue of test_scenario_schemas).

``NavigationConfig`` (``run eros-navigation``), its ``FilterTuning``, ``ErosRunConfig``
(``run eros``) and its ``MpcTuning`` (a scenario file's ``[mpc]``) are frozen dataclasses
built from CLI options, scenario files, sweeps and Python: for every
field, a wrong type, NaN and +-inf are rejected with an :class:`InputError` naming the field;
any other number (extremes, zero, negatives, boundary neighbours) is accepted -- and the config
rebuilds equal from its own ``to_dict`` -- or rejected naming the field (or a rule that
mentions it), never by another exception. All of it in the constructor, before any work.
"""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from proxops.estimation.eros_filters import FilterTuning
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.control import MpcTuning
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.validation import InputError
from test_scenario_schemas import _EXTREMES, WRONG_TYPE, _kind, _numbers


def _navigation_rebuilt(cfg: NavigationConfig) -> NavigationConfig:
    d = cfg.to_dict()
    return NavigationConfig(**{**d, "tuning": FilterTuning(**d["tuning"])})


CONFIGS = {
    "navigation": (NavigationConfig, _navigation_rebuilt),
    "tuning": (FilterTuning, lambda c: FilterTuning(**dataclasses.asdict(c))),
    "eros": (ErosRunConfig, lambda c: ErosRunConfig(**c.to_dict())),
    "mpc": (MpcTuning, lambda c: MpcTuning(**dataclasses.asdict(c))),
}

FIELDS = [(name, f.name, f.default) for name, (cls, _) in CONFIGS.items()
          for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING]
_NUMERIC = [f for f in FIELDS if _kind(f[2]) in ("int", "float")]


def _build(config: str, field: str, value):
    return CONFIGS[config][0](**{field: value})


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_wrong_types_and_non_finite_values_are_rejected_naming_the_field(data):
    config, name, default = data.draw(st.sampled_from(FIELDS), label="field")
    value = data.draw(WRONG_TYPE[_kind(default)], label="value")
    with pytest.raises(InputError) as exc:
        _build(config, name, value)
    assert exc.value.field == name, str(exc.value)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_number_is_accepted_or_rejected_naming_the_field(data):
    config, name, default = data.draw(st.sampled_from(_NUMERIC), label="field")
    if _kind(default) == "int":
        value = data.draw(st.one_of(st.sampled_from([default, default - 1, default + 1, 0, -1,
                                                     1, 2**31]), st.integers()), label="value")
    else:
        value = data.draw(_numbers(default), label="value")
    try:
        cfg = _build(config, name, value)
    except InputError as err:
        assert err.field == name or name in str(err), (name, str(err))
        return
    assert getattr(cfg, name) == value
    assert CONFIGS[config][1](cfg) == cfg


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_text_is_accepted_or_rejected_naming_the_field(data):
    config, name, default = data.draw(
        st.sampled_from([f for f in FIELDS if _kind(f[2]) == "str"]), label="field")
    value = data.draw(st.one_of(st.text(max_size=6), st.sampled_from(["", default.upper()])),
                      label="value")
    try:
        cfg = _build(config, name, value)
    except InputError as err:
        assert err.field == name, str(err)
        return
    assert getattr(cfg, name) == value


@pytest.mark.parametrize("config, name, default", _NUMERIC,
                         ids=[f"{f[0]}.{f[1]}" for f in _NUMERIC])
def test_extreme_magnitudes_never_escape_as_another_exception(config, name, default):
    for value in _EXTREMES[_kind(default)]:
        try:
            _build(config, name, value)
        except InputError as err:
            assert err.field == name or name in str(err), str(err)


BOUNDARIES = [
    ("navigation", "inclination_deg", 0.0, -1e-9),
    ("navigation", "inclination_deg", 179.9, 180.0),
    ("navigation", "radius_m", 20e3, 20e3 - 1e-6),
    ("navigation", "radius_m", 200e3, 200e3 + 1e-6),
    ("navigation", "days", 36.0 / 86400.0, 35.0 / 86400.0),
    ("navigation", "n_orbit_filter", 15, 16),
    ("navigation", "truth_degree", 0, -1),
    ("navigation", "landmarks", 1708, 1709),
    ("navigation", "max_landmarks", 1, 0),
    ("navigation", "max_landmarks", 500, 501),  # <= landmarks (500)
    ("navigation", "truth_rtol", 1e-6, 1.1e-6),
    ("navigation", "seed", 0, -1),
    ("navigation", "thrust_limit", 1e-300, 0.0),
    ("navigation", "pd_damping", 0.0, -1e-12),
    ("navigation", "orbit_hold_period_s", 720.0, 720.0 - 1e-9),  # 20 x dt_orbit
    ("navigation", "orbit_hold_damping", 0.0, -1e-12),
    ("tuning", "eta", 1.0, 1.0 + 1e-12),
    ("tuning", "q0_scale", 0.0, -1e-300),
    ("eros", "inclination_deg", 179.9, 180.0),  # the same rule as navigation's (QA round 8)
    ("eros", "a_ref_km", 200.0, 200.0 + 1e-9),
    ("navigation", "orbit_actuator_lag", 10.0, 10.0 + 1e-9),  # [0, 10] 1/s as run eros's
    ("navigation", "actuator_lag", 10.0, 10.0 + 1e-9),
    ("navigation", "actuator_lag", 0.0, -1e-12),
    ("eros", "a0_km", 20.0, 20.0 - 1e-9),
    ("eros", "days", 60.0, 60.0 + 1e-9),
    ("eros", "satellites", 1, 2),
    ("eros", "seed", 0, -1),
    ("mpc", "orbit_horizon", 1, 0),
    ("mpc", "substeps_attitude_lag", 1, 0),
    ("mpc", "u_max", 1e-300, 0.0),
    ("mpc", "length_unit", 1e-300, 0.0),
]


@pytest.mark.parametrize("config, name, ok, bad", BOUNDARIES,
                         ids=[f"{b[0]}.{b[1]}={b[3]}" for b in BOUNDARIES])
def test_boundaries(config, name, ok, bad):
    assert getattr(_build(config, name, ok), name) == ok
    with pytest.raises(InputError) as exc:
        _build(config, name, bad)
    assert exc.value.field == name


def test_every_numeric_field_is_covered():
    # every field but the nested tables (NavigationConfig.tuning, ErosRunConfig.mpc/filters)
    assert len(FIELDS) == len(dataclasses.fields(NavigationConfig)) - 1 + len(
        dataclasses.fields(FilterTuning)) + len(dataclasses.fields(ErosRunConfig)) - 2 + len(
        dataclasses.fields(MpcTuning))
    assert len(_NUMERIC) > 30
