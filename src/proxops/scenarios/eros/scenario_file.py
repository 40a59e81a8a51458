"""Eros scenario files (thesis ch. 6): one TOML for ``proxops run eros`` and
``proxops run eros-navigation``, validated before any work.

Layout (every table optional; command-line flags given explicitly override the file)::

    name = "eros-i60-short"     # optional; default: the file name

    [run]                       # ErosRunConfig (run eros): inclination_deg, a0_km, a_ref_km,
    inclination_deg = 60.0      # controller, out_of_plane, days, navigation, satellites,
    days = 1.0                  # torque_unit, solver, seed, attitude_frame, attitude_*_lag,
    navigation = "ukf"          # orbit_actuator_lag, orbit_filter_degree

    [mpc]                       # MpcTuning (thesis Table 6.3): orbit_horizon, orbit_dt,
    orbit_horizon = 30          # orbit_gamma, u_max, attitude_horizon, attitude_dt, ...

    [filters]                   # FilterTuning of both UKFs (navigation = "ukf")
    star_noise = "fixed"

    [navigation]                # NavigationConfig (run eros-navigation only): radius_m,
    sync = "orb_to_att"         # sync, truth_degree, landmarks, orbit_control, ...

Each table becomes its frozen dataclass through
:func:`proxops.scenarios.scenario_file.build_table`: unknown keys, wrong TOML types and the
dataclass's own rules fail with an error naming ``table.field``, the value and the rule.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.scenario_file import build_table, read_toml
from proxops.validation import InputError

__all__ = ["load_eros_navigation", "load_eros_run", "load_eros_sweep_base", "navigation_tables",
           "run_tables"]

_RUN_TABLES = ("run", "mpc", "filters")
_NAVIGATION_TABLES = ("navigation", "filters")


def _read(config: str | Path | None, tables: tuple[str, ...], command: str
          ) -> tuple[str | None, dict[str, Any]]:
    """The file's tables (each a dict) and its name; unknown top-level keys are refused."""
    if config is None:
        return None, {}
    data = read_toml(config, "config")
    name = data.pop("name", Path(config).stem)
    if not isinstance(name, str) or not name:
        raise InputError("name", name, "must be a non-empty string")
    for key, value in data.items():
        if key not in tables:
            raise InputError(key, value, f"is not a table of a {command} scenario file "
                             f"(known: name, {', '.join(tables)})")
        if not isinstance(value, dict):
            raise InputError(key, value, "must be a table ([" + key + "])")
    return name, data


def load_eros_run(config: str | Path | None = None, **overrides: Any
                  ) -> tuple[str | None, ErosRunConfig]:
    """``(name, ErosRunConfig)`` of ``proxops run eros``: the file's ``[run]``, ``[mpc]`` and
    ``[filters]`` tables, then ``overrides`` (ErosRunConfig fields; None means "not given")."""
    name, data = _read(config, _RUN_TABLES, "run eros")
    return name, _run_config(data, overrides)


def _run_config(data: dict[str, Any], overrides: dict[str, Any]) -> ErosRunConfig:
    """ErosRunConfig of a run file's tables ``data`` with ``overrides`` on its [run]."""
    run = dict(data.get("run", {}))
    for key in ("mpc", "filters"):
        if key in run:
            raise InputError(f"run.{key}", run[key], f"goes in its own [{key}] table")
    run.update({k: v for k, v in overrides.items() if v is not None})
    run["mpc"] = data.get("mpc", {})
    run["filters"] = data.get("filters", {})
    try:
        return build_table(ErosRunConfig, run, "run")
    except InputError as exc:  # [mpc] / [filters] errors are already named "mpc.x" / ...
        if exc.field.split(".")[:2] in (["run", "mpc"], ["run", "filters"]):
            raise InputError(exc.field[4:], exc.value, exc.rule) from None
        raise


def load_eros_sweep_base(config: str | Path | None) -> ErosRunConfig | None:
    """The settings a scenario file gives every run of ``proxops sweep eros-*``: its
    ``[mpc]`` and ``[filters]`` tables and the ``[run]`` fields the study does not vary
    (seed, torque_unit, solver, attitude_*); the study's own fields are refused."""
    from proxops.scenarios.eros.sweep import STUDY_FIELDS

    if config is None:
        return None
    _, data = _read(config, _RUN_TABLES, "sweep eros-*")
    run = dict(data.get("run", {}))
    for key in run:
        if key in STUDY_FIELDS:
            raise InputError(f"run.{key}", run[key], "is set by the study (use its options: "
                             "--days, --navigation, --inclinations, --variants, --a0-km, "
                             "--satellites), not by the file")
    # navigation "ukf" only so that a [filters] table passes here; the sweep checks its own
    return _run_config(data, {"navigation": "ukf"})


def load_eros_navigation(config: str | Path | None = None, **overrides: Any
                         ) -> tuple[str | None, NavigationConfig]:
    """``(name, NavigationConfig)`` of ``proxops run eros-navigation``: the file's
    ``[navigation]`` and ``[filters]`` tables, then ``overrides`` (NavigationConfig fields, or
    FilterTuning fields under ``filters``; None means "not given")."""
    name, data = _read(config, _NAVIGATION_TABLES, "run eros-navigation")
    nav = dict(data.get("navigation", {}))
    if "tuning" in nav:
        raise InputError("navigation.tuning", nav["tuning"], "goes in the [filters] table")
    filters = {**data.get("filters", {}), **{k: v for k, v in
                                             overrides.pop("filters", {}).items()
                                             if v is not None}}
    nav.update({k: v for k, v in overrides.items() if v is not None})
    from proxops.estimation.eros_filters import FilterTuning

    tuning = build_table(FilterTuning, filters, "filters")
    return name, replace(build_table(NavigationConfig, nav, "navigation"), tuning=tuning)


def run_tables(cfg: ErosRunConfig) -> dict[str, Any]:
    """``cfg`` in the scenario-file layout (what a run folder's ``config.toml`` holds, so
    ``--config results/.../config.toml`` repeats the run). With UKF navigation the orbit
    filter's process integration is written out (``[filters] orbit_process``, beside the
    [run] table's lag and degree: :meth:`ErosRunConfig.to_record`), so that the file does not
    depend on the defaults."""
    d = cfg.to_record()
    out: dict[str, Any] = {"run": {k: v for k, v in d.items() if k not in ("mpc", "filters")}}
    for key in ("mpc", "filters"):
        if d[key]:
            out[key] = d[key]
    return out


def navigation_tables(cfg: NavigationConfig) -> dict[str, Any]:
    """``cfg`` in the scenario-file layout of ``run eros-navigation`` (see :func:`run_tables`)."""
    d = cfg.to_dict()
    return {"navigation": {k: v for k, v in d.items() if k != "tuning"}, "filters": d["tuning"]}
