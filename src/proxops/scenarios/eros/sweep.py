"""The thesis's Eros studies through the campaign runner (thesis Tables 6.4-6.8).

* ``eros-inclination``: i0 in {30, 60, 90, 120, 150} deg x {learning (u_n nullified),
  keplerian, learning with u_n free} (Tables 6.4-6.7);
* ``eros-insertion``: a0 in {33, 33.5, 34, 34.5, 35} km x the 5 inclinations x {learning,
  keplerian} (Table 6.8, 25 runs per controller).

Each case is one :func:`proxops.scenarios.eros.mission.run_eros` (local processes or Dask);
``study_summary.json`` holds the per-case metrics, the averages per controller and the thesis's
tables side by side. Navigation is ``perfect`` or ``ukf`` (the thesis's two filters).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from proxops.campaign.runner import check_resumable, run_campaign
from proxops.scenarios.eros.config import LEGACY_NAVIGATION
from proxops.scenarios.eros.mission_config import (
    NAVIGATIONS,
    ErosRunConfig,
    require_run_days,
    require_ukf_navigation,
)
from proxops.validation import InputError, require_choice

__all__ = ["STUDIES", "THESIS_TABLES", "eros_case", "run_eros_sweep"]

INCLINATIONS = (30.0, 60.0, 90.0, 120.0, 150.0)

# thesis Tables 6.4-6.8 (notes ch. 6 Sec. 4): per inclination, then the average
THESIS_TABLES = {
    "table_6_5_learning": {"fuel_kg": [1.7962, 1.3505, 1.3926, 1.3392, 1.7338, 1.5225],
                           "dR_mean_m": [160.12, 251.39, 298.72, 155.36, 123.90, 197.90],
                           "dR_max_m": [615.16, 609.87, 811.80, 485.75, 465.42, 597.60]},
    "table_6_5_keplerian": {"fuel_kg": [1.9958, 1.3788, 1.2560, 1.2886, 1.9121, 1.5663],
                            "dR_mean_m": [1023.0, 341.06, 562.58, 201.06, 1099.2, 645.38],
                            "dR_max_m": [1533.4, 704.45, 1043.1, 443.44, 1437.5, 1032.4]},
    "table_6_4_free": {"fuel_kg": [1.8458, 2.4677, 2.4366, 1.4218, 1.8441, 2.0032],
                       "dR_mean_m": [146.39, 319.78, 314.82, 95.206, 85.028, 192.25],
                       "dR_max_m": [636.14, 583.50, 1026.7, 475.35, 459.81, 636.30]},
    "table_6_6_learning_torque_mNm": [0.6346, 0.5996, 0.5005, 0.6027, 0.6011, 0.5877],
    "table_6_7_keplerian_torque_mNm": [1.0519, 0.9424, 0.7773, 0.9671, 1.0465, 0.9570],
    "table_6_8_learning": {"fuel_kg": [1.7943, 1.3547, 1.4034, 1.3378, 1.7447, 1.5270],
                           "dR_mean_m": [159.17, 264.84, 316.38, 167.35, 129.85, 207.52]},
    "table_6_8_keplerian": {"fuel_kg": [1.9668, 1.2640, 1.0903, 1.1330, 1.6742, 1.4257],
                            "dR_mean_m": [1280.5, 284.90, 797.04, 241.13, 1390.8, 798.87]},
}

_VARIANTS = {"learning": ("learning", "nullified"), "keplerian": ("keplerian", "nullified"),
             "free": ("learning", "free")}
STUDIES = {
    "eros-inclination": {"variants": ("learning", "keplerian", "free"), "a0": (34.0,)},
    "eros-insertion": {"variants": ("learning", "keplerian"),
                       "a0": (33.0, 33.5, 34.0, 34.5, 35.0)},
    "eros-constellation": {"variants": ("learning",), "a0": (34.0,), "satellites": (3, 6, 9)},
}

# thesis Tables 6.14-6.16 (notes 4.9): final |δ| [%] and convergence time [h] (None = "no")
_T14_NAMES = ("C20", "C22", "S22", "C31", "C33", "S31", "S33", "C40", "C42", "C44", "S42",
              "S44")
_T14 = {  # rows: i0 = 30, 60, 90, 120, 150, 3 sats, 6 sats, 9 sats; pairs (δ, t) per name
    "30": [0.2027, 6.4, 0.5796, 6.5, 2.2642, 74.8, 13.712, 279.0, 18.729, 320.3, 10.179, 187.1,
           0.0732, 80.9, 2.4286, 180.9, 11.680, 93.0, 17.764, 204.7, 4.0302, 187.1, 1.6548,
           152.7],
    "60": [0.6010, 2.0, 0.0815, 1.3, 1.3459, 7.8, 4.7739, 104.2, 55.491, None, 14.222, 172.6,
           0.0951, 159.7, 15.562, 268.9, 3.3268, 84.4, 14.513, 197.6, 2.2619, 39.1, 31.160,
           None],
    "90": [0.1482, 1.9, 0.1400, 1.7, 7.3956, 193.1, 11.943, 140.2, 73.011, None, 21.608, None,
           0.1352, 185.3, 8.1015, 125.0, 3.3383, 114.6, 32.887, None, 14.194, 329.5, 56.613,
           None],
    "120": [0.1856, 2.5, 0.5236, 0.6, 0.6305, 38.5, 30.669, None, 45.803, None, 5.9831, 248.5,
            8.4806, 134.7, 3.8394, 80.6, 0.3583, 97.2, 24.283, None, 26.187, None, 26.900,
            None],
    "150": [0.3760, 3.5, 0.2751, 0.5, 2.2060, 34.1, 47.641, None, 31.365, None, 0.0857, 156.6,
            1.4666, 37.3, 12.150, 145.9, 3.9113, 168.7, 25.408, None, 32.276, None, 7.2245,
            142.7],
    "3 sats": [0.3490, 1.7, 0.6779, 0.8, 2.4628, 43.2, 1.3464, 122.9, 40.868, None, 1.2289,
               120.0, 10.096, 180.9, 6.0512, 172.6, 1.6459, 113.3, 24.165, None, 3.0307, 99.7,
               22.265, None],
    "6 sats": [0.5284, 1.7, 0.3093, 1.0, 1.1560, 5.7, 10.7600, 117.0, 5.9992, 254.9, 9.6157,
               31.2, 4.6747, 82.9, 3.9950, 105.1, 4.9765, 106.6, 5.8115, 198.8, 3.2776, 150.2,
               7.2308, 225.4],
    "9 sats": [0.4747, 1.7, 1.6169, 1.0, 0.2184, 6.0, 7.2493, 109.7, 0.3219, 176.0, 4.5998,
               26.6, 3.4082, 61.7, 10.202, 99.3, 12.684, 73.2, 3.1098, 171.7, 11.797, 57.4,
               1.0366, 92.5],
}
THESIS_GRAVITY = {row: {"final_error_pct": dict(zip(_T14_NAMES, v[0::2])),
                        "convergence_time_h": dict(zip(_T14_NAMES, v[1::2]))}
                  for row, v in _T14.items()}
METRICS = ("fuel_kg", "dR_mean_m", "dR_max_m", "torque_mean_mNm", "pitch_mean_signed_deg",
           "cpu_s_per_day")
VECTOR_METRICS = ("attitude_error_mean_deg", "attitude_error_max_deg")
"""Per-component [pitch, roll, yaw] metrics (Tables 6.6-6.7), averaged component-wise."""

STUDY_FIELDS = ("inclination_deg", "a0_km", "a_ref_km", "controller", "out_of_plane", "days",
                "navigation", "satellites")
"""ErosRunConfig fields every study sets per run (the rest may come from a scenario file)."""

_ORBIT_FILTER_RUN_KEYS = ("orbit_actuator_lag", "orbit_filter_degree")
"""The orbit filter's [run] settings a case's ``base`` carries explicitly with UKF navigation
(with ``filters.orbit_process``); a case without them was made before session 13 and means
:data:`~proxops.scenarios.eros.config.LEGACY_NAVIGATION`."""


def case_config(case: dict[str, Any]) -> ErosRunConfig:
    """The :class:`ErosRunConfig` one campaign case runs (what :func:`eros_case` flies).

    With UKF navigation an orbit-filter setting the case's ``base`` leaves out
    (``orbit_actuator_lag``, ``orbit_filter_degree``, ``filters.orbit_process``) takes the
    value it had when such cases were written, the thesis's
    (:data:`~proxops.scenarios.eros.config.LEGACY_NAVIGATION`): campaigns before session 13
    left them out at their then default. With perfect navigation they are unused and dropped.
    """
    base = dict(case.get("base", {}))
    navigation = case.get("navigation", "perfect")
    if navigation == "ukf":
        for key in _ORBIT_FILTER_RUN_KEYS:
            base.setdefault(key, LEGACY_NAVIGATION[key])
        base["filters"] = {"orbit_process": LEGACY_NAVIGATION["orbit_process"],
                           **base.get("filters", {})}
    else:
        for key in _ORBIT_FILTER_RUN_KEYS:
            base.pop(key, None)
    controller, oop = _VARIANTS[case["variant"]]
    return ErosRunConfig(**{"seed": case.get("seed", 0), **base},
                         inclination_deg=case["inclination_deg"], a0_km=case["a0_km"],
                         a_ref_km=case["a0_km"] if case.get("satellites", 1) > 1 else 34.0,
                         controller=controller, out_of_plane=oop, days=case["days"],
                         navigation=navigation, satellites=case.get("satellites", 1))


def eros_case(case: dict[str, Any]) -> dict[str, Any]:
    """Campaign task: one closed-loop run; returns its metrics (module level, picklable)."""
    from proxops.scenarios.eros.mission import run_eros

    _, s = run_eros(case_config(case), case["out"], quiet=True)
    if s.get("error"):
        raise RuntimeError(s["error"])
    out = {k: s[k] for k in METRICS}
    out.update({k: s[k] for k in VECTOR_METRICS if k in s})  # single satellites only
    if s.get("gravity"):
        out["gravity"] = s["gravity"]
    return out


def shared_settings(base: ErosRunConfig | None, navigation: str) -> dict[str, Any]:
    """The ErosRunConfig fields of ``base`` every run of a study takes (all but
    :data:`STUDY_FIELDS`); a [filters] table needs the study's navigation to be "ukf"."""
    shared = {} if base is None else {k: v for k, v in base.to_dict().items()
                                      if k not in STUDY_FIELDS}
    # the UKFs' settings refused here (before any folder is claimed) by the rule ErosRunConfig
    # applies in every case
    require_ukf_navigation(shared, navigation, table="run")
    if navigation == "ukf":  # the orbit filter written out: a case means what it says
        run = base if base is not None else ErosRunConfig(navigation="ukf")
        shared.update({k: getattr(run, k) for k in _ORBIT_FILTER_RUN_KEYS})
        shared["filters"] = {**run.filters,
                             "orbit_process": run.filter_tuning().orbit_process}
    else:  # unused by perfect navigation
        for key in _ORBIT_FILTER_RUN_KEYS:
            shared.pop(key, None)
    return shared


def _effective(case: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """What a case runs: its other keys, its ErosRunConfig and the UKFs' full tuning."""
    from dataclasses import asdict

    cfg = case_config(case)
    return ({k: v for k, v in case.items() if k != "base"}, cfg.to_dict() | {"filters": {}},
            asdict(cfg.filter_tuning()))


def _as_started(cases: list[dict[str, Any]], out: Path) -> list[dict[str, Any]]:
    """A resume's cases: each case the campaign in ``out`` was started with where it runs the
    same configuration as the new one (:func:`case_config`; e.g. a campaign of before session
    13 whose cases leave the orbit filter's settings out), so that its resume is accepted and
    keeps the meaning it had; the new case elsewhere (the runner then names the difference)."""
    import json

    try:
        started = json.loads(check_resumable(out).read_text(encoding="utf-8")).get("cases")
    except (InputError, OSError, ValueError):
        return cases  # the runner's own check says what is wrong
    if not isinstance(started, list) or len(started) != len(cases):
        return cases
    out_cases = []
    for new, old in zip(cases, started):
        try:
            same = isinstance(old, dict) and _effective(new) == _effective(old)
            left_out = _left_out(old) if not same and new.get("navigation") == "ukf" else {}
            legacy = bool(left_out) and (_effective(_with_settings(new, left_out))
                                         == _effective(old))
        except (InputError, KeyError, TypeError):
            same = legacy = False
        if legacy:
            then = ", ".join(f"{k} = {v!r}" for k, v in left_out.items())
            raise InputError("--resume", str(out), "holds a campaign started before session 13 "
                             f"whose cases leave out the orbit UKF's {then} (the then default), "
                             "which this command's settings no longer mean: resume it with "
                             "them written out, e.g. --config "
                             "examples/eros_thesis_navigation_mpc.toml, or in the campaign's "
                             "own --config file ([run] / [filters])")
        out_cases.append(old if same else new)
    return out_cases


def _left_out(case: dict[str, Any]) -> dict[str, Any]:
    """The orbit filter's settings a UKF case of before session 13 leaves out, at the value
    they then had (:data:`LEGACY_NAVIGATION`)."""
    base = case.get("base", {})
    out = {k: LEGACY_NAVIGATION[k] for k in _ORBIT_FILTER_RUN_KEYS if k not in base}
    if "orbit_process" not in base.get("filters", {}):
        out["orbit_process"] = LEGACY_NAVIGATION["orbit_process"]
    return out


def _with_settings(case: dict[str, Any], settings: dict[str, Any]) -> dict[str, Any]:
    """``case`` with the orbit filter's ``settings`` (run keys and ``orbit_process``)."""
    base = dict(case.get("base", {}))
    base.update({k: v for k, v in settings.items() if k != "orbit_process"})
    if "orbit_process" in settings:
        base["filters"] = {**base.get("filters", {}),
                           "orbit_process": settings["orbit_process"]}
    return {**case, "base": base}


def run_eros_sweep(study: str, out_dir: str | Path, days: float = 14.0,
                   workers: int | None = None, scheduler: Any = None,
                   inclinations: tuple[float, ...] = INCLINATIONS, progress: bool = True,
                   navigation: str = "perfect", satellites: tuple[int, ...] = (3, 6, 9),
                   variants: tuple[str, ...] | None = None,
                   a0_km: tuple[float, ...] | None = None,
                   base: ErosRunConfig | None = None, resume: bool = False
                   ) -> tuple[list[dict], dict]:
    """Run a study; writes ``campaign.json``/``.parquet`` and ``study_summary.json``.

    ``base`` (e.g. a scenario file's, :func:`proxops.scenarios.eros.scenario_file.
    load_eros_sweep_base`) gives every run the settings the study does not vary: the
    ``[mpc]`` and ``[filters]`` tables, the seed, torque unit, solver and attitude options.

    ``a0_km`` selects a subset of the study's initial radii (eros-insertion: 33, 33.5, 34,
    34.5, 35 km; default all); the per-inclination rows then average over that subset only.

    ``variants`` selects a subset of the study's controller variants (default all; e.g.
    ("learning", "keplerian") is Table 6.5 without the u_n-free column). The cases run
    inclination by inclination (all variants of one i0, then the next), so that a study cut
    short has complete learning / Keplerian pairs. ``resume`` continues the campaign in
    ``out_dir`` (:func:`proxops.campaign.run_campaign`)."""
    if study not in STUDIES:
        raise InputError("study", study, f"must be one of {', '.join(STUDIES)}")
    require_run_days("days", days)  # every case's ErosRunConfig rule
    require_choice("navigation", navigation, NAVIGATIONS)  # every case's ErosRunConfig rule
    if study == "eros-constellation" and navigation != "ukf":
        raise InputError("navigation", navigation,
                         "eros-constellation fuses the UKFs' estimates: must be ukf")
    for i in inclinations:
        if float(i) not in INCLINATIONS:
            raise InputError("inclinations", i, "must be among 30, 60, 90, 120, 150")
    for n in satellites:
        if n not in (3, 6, 9):
            raise InputError("satellites", n, "must be among 3, 6, 9")
    out = Path(out_dir)
    shared = shared_settings(base, navigation)
    spec = dict(STUDIES[study])
    if variants is not None:
        bad = [v for v in variants if v not in spec["variants"]]
        if bad or not variants:
            raise InputError("variants", variants,
                             f"must be a non-empty subset of {', '.join(spec['variants'])}")
        spec["variants"] = tuple(v for v in spec["variants"] if v in variants)
    if a0_km is not None:
        bad = [a for a in a0_km if float(a) not in spec["a0"]]
        if bad or not a0_km:
            raise InputError("a0_km", a0_km, "must be a non-empty subset of "
                             + ", ".join(f"{a:g}" for a in spec["a0"]) + " [km]")
        spec["a0"] = tuple(a for a in spec["a0"] if a in {float(v) for v in a0_km})
    cases = [{"variant": v, "inclination_deg": float(i), "a0_km": float(a), "days": days,
              "navigation": navigation, "out": str(out / "runs" / f"{v}-i{i:g}-a{a:g}")}
             for i in inclinations for a in spec["a0"] for v in spec["variants"]]
    if study == "eros-constellation":
        cases += [{"variant": "learning", "inclination_deg": 90.0, "a0_km": 34.0,
                   "days": days, "navigation": "ukf", "satellites": n,
                   "out": str(out / "runs" / f"constellation-{n}")} for n in satellites]
    if shared:
        for c in cases:
            c["base"] = shared
    if resume:
        cases = _as_started(cases, out)
    records = run_campaign(eros_case, cases, workers=workers, scheduler=scheduler,
                           out_dir=out, progress=progress, description=study,
                           checkpoint_dir=out, resume=resume)
    summary: dict[str, Any] = {"study": study, "days": days, "navigation": navigation,
                               "shared_settings": shared,
                               "inclinations_deg": list(inclinations),
                               "a0_km": list(spec["a0"]), "measured": {},
                               "thesis": THESIS_TABLES,
                               "failed_cases": [r["params"] for r in records if r["error"]]}
    if study == "eros-constellation":
        summary["thesis"] = {"tables_6_14_6_16": THESIS_GRAVITY}
        summary["gravity"] = _gravity_table(records)
    for v in spec["variants"]:
        rows = [r for r in records if r["params"]["variant"] == v and not r["error"]
                and r["params"].get("satellites", 1) == 1]
        per_inc = {}
        for i in inclinations:
            sel = [r["result"] for r in rows if r["params"]["inclination_deg"] == i]
            if sel:
                per_inc[f"{i:g}"] = {k: float(np.mean([s[k] for s in sel])) for k in METRICS}
                per_inc[f"{i:g}"].update({k: np.mean([s[k] for s in sel], axis=0).tolist()
                                          for k in VECTOR_METRICS if k in sel[0]})
        avg = ({k: float(np.mean([p[k] for p in per_inc.values()])) for k in METRICS}
               if per_inc else {})
        if per_inc:
            avg.update({k: np.mean([p[k] for p in per_inc.values()], axis=0).tolist()
                        for k in VECTOR_METRICS if all(k in p for p in per_inc.values())})
        summary["measured"][v] = {"per_inclination": per_inc, "average": avg}
    if study == "eros-constellation":
        summary["measured"]["constellations"] = {
            f"{r['params']['satellites']} sats": {k: r["result"][k] for k in METRICS}
            for r in records if r["params"].get("satellites", 1) > 1 and not r["error"]}
    (out / "study_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return records, summary


def _gravity_table(records: list[dict]) -> dict[str, Any]:
    """Rows of Tables 6.14-6.16 measured: per single satellite (i0) and per constellation,
    beside the thesis's row."""
    rows: dict[str, Any] = {}
    for r in records:
        if r["error"] or not r["result"].get("gravity"):
            continue
        n = r["params"].get("satellites", 1)
        key = f"{n} sats" if n > 1 else f"{r['params']['inclination_deg']:g}"
        rows[key] = {"measured": r["result"]["gravity"], "thesis": THESIS_GRAVITY.get(key)}
    return rows
