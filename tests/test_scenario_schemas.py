"""Property-based test over every scenario schema (issue 9).

For every field of every table of every scenario file: a wrong TOML type, NaN and +-inf are
rejected with an :class:`InputError` naming ``table.field``; any other number (hypothesis
draws extremes, zero, negatives and boundary neighbours) is either accepted -- and then the
scenario survives a round trip through its own ``to_dict`` -- or rejected naming the field (or
a rule that mentions it), never by another exception. All of it happens in
``scenario_from_dict``, i.e. before any work starts.

A new scenario adds one line to :data:`SCHEMAS`: its ``scenario_from_dict`` (taking the plain
data only) and its tables, each a frozen dataclass with defaults or, for a file without
dataclasses (rendezvous), a dict of the fields' defaults. The Eros run configurations (flat
dataclasses from CLI options) have the analogous ``test_eros_config_schema.py``.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from proxops.scenarios.hovering import config as hovering
from proxops.scenarios.ibs_deorbit import config as ibs
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters
from proxops.scenarios.nrho import config as nrho
from proxops.scenarios.rendezvous import config as rendezvous
from proxops.scenarios.scenario_file import layered_config, merge_tables
from proxops.validation import InputError

# the rendezvous file has required tables (orbit, vehicle, boundary) and no dataclasses: a
# table is changed on top of the cargo preset, whose resolved values are the fields' defaults
_CARGO = layered_config(rendezvous.PRESET_DIR, rendezvous.PRESETS, "cargo")
_CARGO_TABLES = {t: dict(v) for t, v in rendezvous.scenario_from_dict(_CARGO).to_dict().items()
                 if isinstance(v, dict)}


def _rendezvous(data: dict):
    return rendezvous.scenario_from_dict(merge_tables(_CARGO, data))


SCHEMAS = {
    "ibs-deorbit": (ibs.scenario_from_dict, {"parameters": IBSDeorbitParameters,
                                             "simulation": ibs.SimulationSettings}),
    "hovering": (hovering.scenario_from_dict, {"parameters": hovering.HoverParameters,
                                               "controller": hovering.ControllerSettings,
                                               "simulation": hovering.HoverSimulation}),
    "nrho": (nrho.scenario_from_dict, dict(nrho._SECTIONS)),
    "rendezvous": (_rendezvous, _CARGO_TABLES),
}


def _default(f: dataclasses.Field):
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def _fields(spec) -> list[tuple[str, object]]:
    """(field, default) of a table: a dataclass, or a dict of the defaults."""
    if isinstance(spec, dict):
        return list(spec.items())
    return [(f.name, _default(f)) for f in dataclasses.fields(spec)]


FIELDS = [(name, table, field, default)
          for name, (_, tables) in SCHEMAS.items()
          for table, spec in tables.items() for field, default in _fields(spec)]


def _kind(default) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float) or default is None:  # None: an optional number
        return "float"
    if isinstance(default, str):
        return "str"
    return "vector"


_TEXT = st.text(max_size=4)
_TABLE = st.dictionaries(st.text(max_size=2), st.integers(), max_size=1)
WRONG_TYPE = {
    "bool": st.one_of(st.integers(), st.floats(allow_nan=False), _TEXT, _TABLE),
    "int": st.one_of(st.booleans(), _TEXT, _TABLE, st.lists(st.integers(), max_size=2),
                     st.floats().filter(lambda x: not (math.isfinite(x) and x.is_integer()))),
    "float": st.one_of(st.booleans(), _TEXT, _TABLE, st.lists(st.floats(), max_size=2),
                       st.sampled_from([math.nan, math.inf, -math.inf])),
    "str": st.one_of(st.booleans(), st.integers(), st.floats(), _TABLE),
    "vector": st.one_of(st.booleans(), st.floats(), _TEXT, _TABLE,
                        st.lists(st.one_of(st.booleans(), _TEXT,
                                           st.sampled_from([math.nan, math.inf, -math.inf])),
                                 min_size=1, max_size=3)),
}


def _numbers(default):
    """Numbers around the default and the usual boundaries (0, +-1, extremes)."""
    base = [0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 0.5, 0.9, 1.0 - 1e-12,
            1000.0, 1000.0 + 1e-9, 100.0, 100.0 - 1e-9]
    if isinstance(default, int | float) and not isinstance(default, bool):
        d = float(default)
        base += [d, -d, d * (1 + 1e-12), d * (1 - 1e-12), 2 * d, d / 2]
    return st.one_of(st.sampled_from(base), st.floats(allow_nan=False, allow_infinity=False))


def _reject(schema: str, data: dict, field: str, rule_mentions: str | None = None) -> InputError:
    build = SCHEMAS[schema][0]
    with pytest.raises(InputError) as exc:
        build(data)
    err = exc.value
    ok = err.field == field or (rule_mentions is not None and rule_mentions in str(err))
    assert ok, f"{field}: error names {err.field!r}: {err}"
    return err


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_wrong_types_and_non_finite_values_are_rejected_naming_the_field(data):
    schema, table, name, default = data.draw(st.sampled_from(FIELDS), label="field")
    value = data.draw(WRONG_TYPE[_kind(default)], label="value")
    _reject(schema, {table: {name: value}}, f"{table}.{name}")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_number_is_accepted_or_rejected_naming_the_field(data):
    schema, table, name, default = data.draw(
        st.sampled_from([f for f in FIELDS if _kind(f[3]) in ("int", "float", "vector")]),
        label="field")
    kind = _kind(default)
    if kind == "vector":
        size = data.draw(st.sampled_from([len(default), 0, 1, len(default) + 1]), label="n")
        value = data.draw(st.lists(_numbers(default[0] if default else 1.0), min_size=size,
                                   max_size=size), label="value")
    elif kind == "int":
        value = data.draw(st.one_of(st.sampled_from([default, default - 1, default + 1, 0, -1,
                                                     1, 2**31]), st.integers()), label="value")
    else:
        value = data.draw(_numbers(default), label="value")
    build = SCHEMAS[schema][0]
    try:
        scenario = build({table: {name: value}})
    except InputError as err:  # rejected: the error names the field or its rule mentions it
        assert err.field == f"{table}.{name}" or name in str(err), (name, str(err))
        return
    # accepted: the value is kept and the scenario reloads from its own config
    assert build(scenario.to_dict()) == scenario
    stored = scenario.to_dict()[table][name]
    if kind != "vector":
        assert stored == value


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_any_text_is_accepted_or_rejected_naming_the_field(data):
    """A string field (a choice, a resonance, a fraction) takes any text: accepted and kept,
    or refused naming the field, never another exception."""
    schema, table, name, default = data.draw(
        st.sampled_from([f for f in FIELDS if _kind(f[3]) == "str"]), label="field")
    value = data.draw(st.one_of(st.text(max_size=6), st.sampled_from(
        ["", "nan", "inf", "-1", "1.0", "0:1", "1e999", "4:1:2", default.upper()])),
        label="value")
    build = SCHEMAS[schema][0]
    try:
        scenario = build({table: {name: value}})
    except InputError as err:
        assert err.field == f"{table}.{name}", (name, str(err))
        return
    assert scenario.to_dict()[table][name] == value


@pytest.mark.parametrize("schema", sorted(SCHEMAS))
def test_a_table_that_is_not_a_table_or_an_unknown_table_is_rejected_naming_it(schema):
    tables = SCHEMAS[schema][1]
    for table in tables:
        for value in (5, "x", [1.0], True):
            _reject(schema, {table: value}, table)
    _reject(schema, {"no_such_table": {}}, "no_such_table")


# explicit boundaries of the documented rules (each side of the bound)
BOUNDARIES = [
    ("ibs-deorbit", "parameters", "initial_altitude_km", 1000.0, 1000.0 + 1e-6),
    ("ibs-deorbit", "parameters", "mission_end_altitude_km", 100.0, 100.0 - 1e-6),
    ("ibs-deorbit", "parameters", "lambda_t", 0.999999, 1.0),
    ("ibs-deorbit", "parameters", "horizon", 1, 0),
    ("ibs-deorbit", "parameters", "horizon", 200, 201),
    ("ibs-deorbit", "parameters", "n_alpha", 5000, 5001),
    ("ibs-deorbit", "parameters", "n_beta", 5000, 5001),
    ("hovering", "parameters", "j2", 0.0, -1e-12),
    ("hovering", "parameters", "inclination_deg", 180.0, 180.0 + 1e-9),
    ("hovering", "parameters", "inclination_deg", 0.0, -1e-9),
    ("ibs-deorbit", "parameters", "m_t", 1e-9, 0.0),
    ("ibs-deorbit", "parameters", "m_c0", 1e-9, -1.0),
    ("ibs-deorbit", "parameters", "inclination_deg", 180.0, 180.0 + 1e-9),
    ("ibs-deorbit", "simulation", "truth_rtol", 1e-6, 1.1e-6),
    ("ibs-deorbit", "simulation", "checkpoint_days", 0.0, -1e-9),
    ("ibs-deorbit", "simulation", "record_every", 1, 0),
    ("hovering", "parameters", "e0", 0.9, 0.9 + 1e-9),
    ("hovering", "parameters", "e0", 0.0, -1e-12),
    ("hovering", "parameters", "perigee_altitude_km", 100.0, 100.0 - 1e-9),
    ("hovering", "controller", "dnu_deg", 30.0, 30.0 + 1e-9),
    ("hovering", "controller", "n_impulses", 3, 2),
    ("hovering", "simulation", "truth_rtol", 1e-6, 1.1e-6),
    ("hovering", "simulation", "n_sub", 1, 0),
    ("nrho", "controller", "p", 0.999, 1.0),
    ("nrho", "controller", "p", 1e-9, 0.0),
    ("nrho", "controller", "dt_s", 1e-9, 0.0),
    ("nrho", "controller", "forgetting", 0.0, -1e-12),
    ("nrho", "controller", "n_intervals", 1, 0),
    ("nrho", "controller", "n_quad", 2, 3),
    ("nrho", "controller", "degree", 3, 2),
    ("nrho", "controller", "gamma_rho", 0.0, -1e-9),
    ("nrho", "controller", "gamma_zeta", 1e-9, 0.0),
    ("nrho", "controller", "dv_cost_unit_m_s", 1e-9, 0.0),
    ("nrho", "truth", "eccentricity", 0.0, -1e-12),
    ("nrho", "truth", "eccentricity", 0.999, 1.0),
    ("nrho", "orbit", "period_days", 6.0, 6.0 - 1e-6),  # the family span, thesis App. B
    ("nrho", "orbit", "period_days", 11.0, 11.0 + 1e-6),
    ("nrho", "orbit", "start", "0.999", "1.0"),
    ("nrho", "mishaps", "misalignment_sigma_deg", 0.0, -1e-12),
    ("nrho", "simulation", "los_check_step_s", 1e-9, 0.0),
    ("nrho", "simulation", "seed", 0, -1),
    ("nrho", "simulation", "rho0_m", [1e8, 0.0, 0.0], [1e8 + 1.0, 0.0, 0.0]),
    ("rendezvous", "orbit", "eccentricity", 0.0, -1e-12),
    ("rendezvous", "orbit", "eccentricity", 0.9, 1.0),
    ("rendezvous", "orbit", "perigee_altitude_m", 1e9 - 6378e3, 1e9 - 6378e3 + 1.0),
    ("rendezvous", "orbit", "perigee_altitude_m", 1e-9, 0.0),
    ("rendezvous", "orbit", "earth_radius_m", 1e-9, 0.0),
    ("rendezvous", "orbit", "mu_m3_s2", 1e-9, 0.0),
    ("rendezvous", "planner", "los_slope", 1e-9, 0.0),
    ("rendezvous", "planner", "los_half_width_m", 1e-9, 0.0),
    ("rendezvous", "planner", "n_intervals", 2, 1),
    ("rendezvous", "mpc", "dc_max", 1e-9, 0.0),
    ("rendezvous", "mishaps", "level_variance", 0.0, -1e-12),
    ("rendezvous", "simulation", "seed", 0, -1),
    ("rendezvous", "simulation", "truth_rtol", 1e-6, 1.1e-6),
    ("rendezvous", "simulation", "truth_rtol", 1e-300, 0.0),
    ("rendezvous", "planner", "nlp_tol", 1e-300, 0.0),
]


@pytest.mark.parametrize("schema, table, name, ok, bad", BOUNDARIES,
                         ids=[f"{b[0]}.{b[1]}.{b[2]}={b[4]}" for b in BOUNDARIES])
def test_boundaries(schema, table, name, ok, bad):
    build = SCHEMAS[schema][0]
    extra = {}
    if (table, name) == ("parameters", "mission_end_altitude_km"):
        extra = {"retune_altitudes_km": [740.0, 640.0, 540.0, 440.0]}
    assert build({table: {name: ok, **extra}}).to_dict()[table][name] == ok
    _reject(schema, {table: {name: bad, **extra}}, f"{table}.{name}")


def test_the_schema_list_covers_every_scenario_table():
    # a table added to a scenario without being listed here would escape the properties
    assert set(SCHEMAS["hovering"][1]) == set(hovering._TABLES)
    assert set(SCHEMAS["ibs-deorbit"][1]) == {"parameters", "simulation"}
    assert set(SCHEMAS["nrho"][1]) == set(nrho._SECTIONS)
    assert set(SCHEMAS["rendezvous"][1]) == {"orbit", "vehicle", "boundary", "planner", "mpc",
                                             "mishaps", "simulation"}
    assert len(FIELDS) > 90


_EXTREMES = {"float": [1e308, -1e308, 1e300, -1e300, 5e-324, -5e-324],
             "int": [2**63, -(2**63), 10**30]}


@pytest.mark.parametrize("schema, table, name, default",
                         [f for f in FIELDS if _kind(f[3]) in ("int", "float", "vector")],
                         ids=[f"{f[0]}.{f[1]}.{f[2]}" for f in FIELDS
                              if _kind(f[3]) in ("int", "float", "vector")])
def test_extreme_magnitudes_never_escape_as_another_exception(schema, table, name, default):
    """Every numeric field at the ends of the float range (overflow, underflow to 0 in a
    rule's arithmetic) is accepted or refused with InputError, never e.g. OverflowError (a
    traceback for the user). Exhaustive, so no field depends on hypothesis's draws."""
    kind = _kind(default)
    values = ([[v] * len(default) for v in _EXTREMES["float"]] if kind == "vector"
              else _EXTREMES[kind])
    build = SCHEMAS[schema][0]
    for value in values:
        try:
            build({table: {name: value}})
        except InputError:
            pass


def test_archived_run_configs_still_load():
    """The config.toml of every archived IBS run (docs/results) is a valid scenario file: a
    parameter removed from the schema is removed from the records too."""
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "docs" / "results"
    configs = []
    for cfg in sorted(root.glob("*/config.toml")):
        with cfg.open("rb") as f:
            data = tomllib.load(f)
        if set(data) <= {"name", "parameters", "simulation"} and "m_t" in data.get(
                "parameters", {}):  # an IBS run (the other systems archive their own)
            configs.append(data)
    assert len(configs) >= 2
    for data in configs:
        ibs.scenario_from_dict(data)
