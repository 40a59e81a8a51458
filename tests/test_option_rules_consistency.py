"""One quantity, one rule: a field that several commands, scenario files or flags share takes
the same values everywhere (QA round 8, focus 2).

Every numeric field of every scenario schema (IBS, hovering, NRHO, rendezvous, and the Eros
``[run]``, ``[navigation]``, ``[filters]``, ``[mpc]`` tables) and every bounded numeric CLI
flag is probed with the same values; the values each place accepts are compared:

* within each group of :data:`SAME_QUANTITY` (the same physical quantity under one or more
  names and units), the accepted values must be the same;
* any other name that two scenario tables share must have the same accepted values unless it
  is listed in :data:`DIFFERENT_QUANTITIES` with the reason (another quantity of another
  system under the same thesis symbol);
* a flag that feeds a scenario field parses the number only, so that the field's rule is the
  one rule (``cli.main`` reports it under the flag).

Before this round ``orbit_actuator_lag`` took any rate >= 0 in ``run eros-navigation`` and
[0, 10] 1/s in ``run eros``; the Eros inclination [0, 180) there and [0, 179] here;
``bench beam --repeats`` took 0 ("the default") where ``bench eros --repeats`` needs >= 1;
the atmosphere names were listed twice; ``misalignment_draw`` was ``per-run`` in the NRHO file
and ``per_run`` in the rendezvous one, each refusing the other's.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses

import pytest

from proxops.cli import build_parser
from proxops.estimation.eros_filters import FilterTuning
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.control import MpcTuning
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.validation import InputError
from test_scenario_schemas import SCHEMAS

FLOATS = (-1e6, -10.0, -1.0, -1e-9, 0.0, 1e-9, 1e-3, 0.1, 0.5, 0.9, 1.0, 1.5, 2.0, 6.0, 7.0,
          10.0, 10.5, 15.0, 20.0, 30.0, 60.0, 61.0, 100.0, 179.0, 179.5, 180.0, 200.0, 201.0,
          1e3, 2e4, 1e5, 2e5, 3e5, 1e6, 1e9)
INTS = (-10, -1, 0, 1, 2, 3, 4, 5, 10, 15, 16, 20, 100, 200, 201, 1000, 5000, 5001, 10**6)

# the Eros tables as the commands build them ([run] with navigation = "ukf": the orbit filter's
# settings need it)
EROS = {"navigation": (NavigationConfig, {}), "filters": (FilterTuning, {}),
        "run": (ErosRunConfig, {"navigation": "ukf"}), "mpc": (MpcTuning, {})}


def _kind(default: object) -> str | None:
    if isinstance(default, bool):
        return None
    if isinstance(default, int):
        return "int"
    if isinstance(default, float) or default is None:
        return "float"
    return None


def _accepted(build, kind: str, scale: float = 1.0) -> tuple[float, ...]:
    """The probe values (in the group's unit; ``scale`` converts to the field's) accepted."""
    out = []
    for v in INTS if kind == "int" else FLOATS:
        try:
            build(v * scale if kind == "float" else v)
        except InputError:
            continue
        out.append(v)
    return tuple(out)


def _toml_fields() -> dict[str, tuple[str, object]]:
    """``"schema [table] field"`` -> (kind, builder taking the field's value)."""
    found = {}
    for schema, (build, tables) in SCHEMAS.items():
        for table, spec in tables.items():
            items = (spec.items() if isinstance(spec, dict) else
                     [(f.name, f.default if f.default is not dataclasses.MISSING
                       else f.default_factory()) for f in dataclasses.fields(spec)])
            for name, default in items:
                if (kind := _kind(default)) is not None:
                    found[f"{schema} [{table}] {name}"] = (
                        kind, lambda v, b=build, t=table, n=name: b({t: {n: v}}))
    for table, (cls, base) in EROS.items():
        for f in dataclasses.fields(cls):
            if f.default is not dataclasses.MISSING and (kind := _kind(f.default)) is not None:
                found[f"eros [{table}] {f.name}"] = (
                    kind, lambda v, c=cls, n=f.name, b=base: c(**{**b, n: v}))
    return found


def _flags() -> dict[str, argparse.Action]:
    """``"command --flag"`` -> the argparse action of every numeric flag."""
    out = {}

    def walk(parser, path):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sub in a.choices.items():
                    walk(sub, [*path, name])
            elif a.option_strings and getattr(a.type, "__name__", "") in ("number", "count"):
                out[f"{' '.join(path)} {a.option_strings[-1]}"] = a

    walk(build_parser(), [])
    return out


TOML = _toml_fields()
FLAGS = _flags()


def _flag_accepted(key: str) -> tuple[float, ...]:
    action = FLAGS[key]
    kind = "int" if action.type.__name__ == "count" else "float"
    out = []
    for v in INTS if kind == "int" else FLOATS:
        try:
            action.type(repr(v))
        except argparse.ArgumentTypeError:
            continue
        out.append(v)
    return tuple(out)


# one physical quantity: (place, scale from the group's unit to the place's); a place is a
# scenario field ("schema [table] field") or a flag ("command --flag")
SAME_QUANTITY = {
    "Eros initial inclination [deg]": [("eros [run] inclination_deg", 1.0),
                                       ("eros [navigation] inclination_deg", 1.0)],
    "Eros orbit radius [km]": [("eros [run] a0_km", 1.0), ("eros [run] a_ref_km", 1.0),
                               ("eros [navigation] radius_m", 1e3)],
    "rate of a filter's actuator transient (2.63) [1/s]": [
        ("eros [run] orbit_actuator_lag", 1.0), ("eros [navigation] orbit_actuator_lag", 1.0),
        ("eros [navigation] actuator_lag", 1.0)],
    "Earth orbit inclination [deg]": [("ibs-deorbit [parameters] inclination_deg", 1.0),
                                      ("hovering [parameters] inclination_deg", 1.0)],
    "seed": [("nrho [simulation] seed", 1.0), ("rendezvous [simulation] seed", 1.0),
             ("ibs-deorbit [simulation] seed", 1.0), ("eros [run] seed", 1.0),
             ("eros [navigation] seed", 1.0), *((k, 1.0) for k in FLAGS
                                                  if k.endswith(" --seed"))],
    "timed repetitions of a benchmark": [("bench beam --repeats", 1.0),
                                        ("bench eros --repeats", 1.0)],
    "truth integrator's relative tolerance": [
        (k, 1.0) for k in TOML if k.endswith("] truth_rtol")],
}

# names two scenario tables share for different quantities (each system's thesis symbol)
DIFFERENT_QUANTITIES = {
    "gamma_rho": "NRHO: terminal position weight of the chance MPC (0 = none, thesis (4.40)); "
                 "rendezvous: the QP's position tracking weight (> 0, thesis (3.40))",
    "n_intervals": "NRHO: MPC horizon in steps (>= 1); rendezvous: B-spline intervals of the "
                   "flat plan (>= 2)",
    "days": "run eros: the MPC loop's length, [0.001, 60] d; run eros-navigation: 1 to 1e7 "
            "orbit-filter steps of 36 s",
    "inclination_deg": "IBS and hovering (Earth orbits, classical elements): [0, 180] deg, "
                       "the same there; Eros (MEE, singular at 180): [0, 180), one rule for "
                       "[run] and [navigation] (SAME_QUANTITY above)",
    "actuator_lag": "[navigation]: the attitude filter's transient rate (0 = off, the rule of "
                    "the transient-rate group above); [mpc]: MpcTuning's, set by run eros "
                    "itself from attitude_mpc_lag (None = off, a rate > 0), not a file key",
}


def _place(key: str, scale: float) -> tuple[float, ...]:
    if key in FLAGS:
        return _flag_accepted(key)
    kind, build = TOML[key]
    return _accepted(build, kind, scale)


@pytest.mark.parametrize("quantity", sorted(SAME_QUANTITY))
def test_one_quantity_takes_the_same_values_everywhere(quantity: str) -> None:
    places = SAME_QUANTITY[quantity]
    assert len(places) >= 2 and all(k in TOML or k in FLAGS for k, _ in places), places
    accepted = {key: _place(key, scale) for key, scale in places}
    first = accepted[places[0][0]]
    assert first, quantity  # a rule that refuses everything is no rule
    differ = {k: v for k, v in accepted.items() if v != first}
    assert not differ, f"{quantity}: {places[0][0]} accepts {first}; {differ}"


def test_a_name_two_scenario_tables_share_has_one_rule_or_a_stated_reason() -> None:
    by_name = collections.defaultdict(list)
    for key in TOML:
        by_name[key.rsplit(" ", 1)[-1]].append(key)
    differ = {}
    for name, keys in by_name.items():
        if len(keys) < 2 or name in DIFFERENT_QUANTITIES:
            continue
        rules = {k: _accepted(TOML[k][1], TOML[k][0]) for k in keys}
        if len(set(rules.values())) > 1:
            differ[name] = rules
    assert not differ, differ
    # the stated exceptions are still real (a name dropped from a schema leaves the list)
    assert all(len(by_name[n]) >= 2 for n in DIFFERENT_QUANTITIES), DIFFERENT_QUANTITIES


# flags whose value goes to a scenario field of the same name: the field holds the rule
FIELD_FLAGS = ["run eros --inclination", "run eros --a0-km", "run eros --days",
               "run eros --torque-unit", "run eros-navigation --inclination",
               "run eros-navigation --radius", "run eros-navigation --days",
               "run eros-navigation --orbit-actuator-lag", "sweep eros-inclination --days",
               "sweep eros-insertion --days", "sweep eros-constellation --days"]


@pytest.mark.parametrize("flag", FIELD_FLAGS)
def test_a_flag_of_a_field_leaves_the_bounds_to_the_field(flag: str) -> None:
    assert _flag_accepted(flag) == FLOATS  # any finite number: the field's rule decides
    with pytest.raises(argparse.ArgumentTypeError):
        FLAGS[flag].type("nan")


@pytest.mark.parametrize(("argv", "expected"), [
    (["run", "eros", "--inclination", "179.5", "--a0-km", "1"],
     "--a0-km = 1.0: must lie in [20, 200] km"),
    (["run", "eros", "--inclination", "180"],
     "--inclination = 180.0: must lie in [0, 180) deg (MEE are singular at 180) (checked as "
     "run.inclination_deg = 180.0)"),
    (["run", "eros-navigation", "--inclination", "180"],
     "--inclination = 180.0: must lie in [0, 180) deg (MEE are singular at 180) (checked as "
     "navigation.inclination_deg = 180.0)"),
    (["run", "eros-navigation", "--orbit-actuator-lag", "1e6"],
     "--orbit-actuator-lag = 1000000.0: must lie in [0, 10] 1/s (0: the command itself; the "
     "truth's rate is 0.1) (checked as navigation.orbit_actuator_lag = 1000000.0)"),
    (["run", "eros-navigation", "--radius", "34"],
     "--radius = 34.0: must lie in [20000, 200000] m"),
    (["run", "eros", "--a0-km", "0"], "--a0-km = 0.0: must lie in [20, 200] km"),
])
def test_the_one_rule_is_reported_under_the_flag(tmp_path, capsys, argv, expected) -> None:
    from proxops.cli import main

    # --days 0.001: were the value taken, the run would be a short one (and the test red)
    days = [] if "--days" in argv else ["--days", "0.001"]
    assert main([*argv, *days, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"proxops: error: {expected}") and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_the_atmosphere_names_are_the_registrys_in_both_files() -> None:
    from proxops.astro.atmosphere.registry import ATMOSPHERE_NAMES
    from proxops.scenarios.hovering import config as hovering
    from proxops.scenarios.ibs_deorbit import config as ibs

    assert hovering.ATMOSPHERES == ATMOSPHERE_NAMES
    rules = set()
    for build, table in ((ibs.scenario_from_dict, "parameters"),
                         (hovering.scenario_from_dict, "parameters")):
        for name in ATMOSPHERE_NAMES:
            if name != "nrlmsis":  # the optional backend: accepted by name, built on use
                build({table: {"atmosphere": name}})
        with pytest.raises(InputError) as exc:
            build({table: {"atmosphere": "msis"}})
        rules.add(exc.value.rule)
    assert rules == {"must be one of us76, exponential, nrlmsis"}


@pytest.mark.parametrize("spelling", ["per-run", "per_run"])
def test_misalignment_draw_takes_either_spelling_in_both_files(spelling: str) -> None:
    from proxops.scenarios.nrho.config import MishapSection
    from proxops.scenarios.rendezvous.mission import Mishaps

    assert MishapSection(misalignment_draw=spelling).misalignment_draw == "per-run"
    assert Mishaps(misalignment_draw=spelling).misalignment_draw == "per_run"
    assert MishapSection(misalignment_draw="per_impulse").misalignment_draw == "per-impulse"
    for cls in (MishapSection, Mishaps):
        with pytest.raises(InputError, match=r"must be one of .* \(- and _ alike\)"):
            cls(misalignment_draw="per run")
