"""The three parametric studies of thesis Sec. 5.6.2-5.6.3 (50 cases each, Figs. 5.14-5.21).

The commands (:mod:`proxops.cli.hovering`)::

    proxops sweep hovering-eccentricity|hovering-min-impulse|hovering-saturation
                  [--config FILE] [--cases N] [--workers W] [--scheduler ADDR] [--out DIR]
                  [--overwrite]
        -> run_hovering_sweep(study, load_scenario(config), out_dir, workers=W,
                              scheduler=ADDR, cases=N, overwrite=...)

* ``hovering-eccentricity``: ``e0`` linear in [0, 0.6] (the range is not printed; notes 9.2),
  ``dV_min = 0.1 cm/s``, ``dV_max = 10 cm/s``;
* ``hovering-min-impulse``: ``e0 = 0.004``, ``dV_max = 10 cm/s``, ``dV_min`` log-spaced in
  [0.01, 1] cm/s;
* ``hovering-saturation``: ``e0 = 0.004``, ``dV_min = 0.1 cm/s``, ``dV_max`` log-spaced in
  [1 mm/s, 10 cm/s] (the first case has ``dV_max = dV_min``).

A case is one value of the swept parameter: the approach by the global controller runs once
(with the scenario's thruster limits: the swept limits apply to the hovering phase, the thesis
does not say) and the four hovering controllers (event, event-reactive, global at tau_I = 5
deg, global at 30 deg) start from the same acquired state. Cases run through
:func:`proxops.campaign.run_campaign`
(local processes, or Dask with ``scheduler``). The output folder gets ``campaign.parquet`` /
``campaign.json`` (one row per case, metrics flattened as ``result.controllers.<kind>.<key>``),
``study_summary.json`` (averages and ranges per controller, the Table 5.2 cost ratios) and the
figures; the eccentricity study also draws Figs. 5.8-5.13 for the cases nearest
``e0 = 0, 0.2, 0.4, 0.6``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from proxops.campaign import run_campaign, write_campaign
from proxops.scenarios.hovering.config import CONTROLLERS, HoverScenario, scenario_from_dict
from proxops.sim.results import atomic_write_text, output_dir, to_jsonable
from proxops.validation import InputError

__all__ = ["STUDIES", "hover_task", "run_hovering_sweep", "study_cases", "study_summary"]

STUDIES = ("hovering-eccentricity", "hovering-min-impulse", "hovering-saturation")
_SHOW_E0 = (0.0, 0.2, 0.4, 0.6)


def study_cases(study: str, scenario: HoverScenario, n: int = 50,
                controllers: tuple[str, ...] = CONTROLLERS) -> list[dict[str, Any]]:
    """The cases of ``study`` (``n`` values of the swept parameter, see the module docstring)."""
    if study not in STUDIES:
        raise InputError("study", study, f"must be one of {', '.join(STUDIES)}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError("cases", n, "must be an integer >= 1")
    for c in controllers:
        if c not in CONTROLLERS:
            raise InputError("controllers", c, f"must be among {', '.join(CONTROLLERS)}")
    if study == "hovering-eccentricity":
        vals = np.linspace(0.0, 0.6, n) if n > 1 else np.array([0.0])
        rows = [{"e0": float(v), "dv_min_m_s": 1e-3, "dv_max_m_s": 0.1} for v in vals]
        keep = {int(np.argmin(np.abs(vals - s))) for s in _SHOW_E0 if n > 1 or s == 0.0}
    elif study == "hovering-min-impulse":
        vals = np.logspace(-4, -2, n)
        rows = [{"e0": 0.004, "dv_min_m_s": float(v), "dv_max_m_s": 0.1} for v in vals]
        keep = set()
    else:
        vals = np.logspace(-3, -1, n)
        rows = [{"e0": 0.004, "dv_min_m_s": 1e-3, "dv_max_m_s": float(v)} for v in vals]
        keep = set()
    cfg = scenario.to_dict()
    return [{"study": study, "index": i, **r, "controllers": list(controllers),
             "keep_series": i in keep, "config": cfg} for i, r in enumerate(rows)]


def hover_task(case: dict[str, Any]) -> dict[str, Any]:
    """One case: approach once, then every controller (module-level: the campaign's task)."""
    from proxops.scenarios.hovering.mission import approach, build_truth, hover

    base = scenario_from_dict(case["config"])
    sc = base.with_changes(parameters={k: case[k] for k in ("e0", "dv_min_m_s", "dv_max_m_s")})
    truth = build_truth(sc)[0]
    # the approach keeps the scenario's thruster limits: the swept limits are those of the
    # hovering phase (with dV_max = 1 mm/s no approach from 400 m ends within a few orbits)
    ap = approach(base.with_changes(parameters={"e0": case["e0"]}), truth)
    out: dict[str, Any] = {"approach_acquired": ap.acquired,
                           "approach_orbits": ap.t / (2 * np.pi * np.sqrt(
                               ap.a[0] ** 3 / truth.params.mu)),
                           "approach_wall_s": ap.wall_s, "controllers": {}}
    for kind in case["controllers"]:
        h = hover(sc, ap, kind, truth)
        out["controllers"][kind] = h.metrics
        if case.get("keep_series") and kind == "event":
            r = h.run
            out["series"] = {"t": r.t.tolist(), "nu": r.nu.tolist(),
                             "states": r.states.tolist(), "a": h.a.tolist(),
                             "e": h.e.tolist(),
                             "impulses": [[float(i[0]), float(i[1]), np.asarray(i[2]).tolist(),
                                           str(i[3])] for i in r.impulses]}
    return out


def study_summary(records: list[dict[str, Any]], acquired_only: bool = False
                  ) -> dict[str, Any]:
    """Per controller: mean / min / max of every metric over the successful cases (only those
    whose approach reached S_D if ``acquired_only``), plus the Table 5.2 ratios of mean
    controller CPU time (global / event-based); ``acquired`` holds the same over the cases
    whose approach reached S_D."""
    per: dict[str, dict[str, list[float]]] = {}
    ok = 0
    for rec in records:
        res = rec.get("result") or {}
        if rec.get("error") or not res.get("controllers"):
            continue
        if acquired_only and not res.get("approach_acquired"):
            continue
        ok += 1
        for kind, m in res["controllers"].items():
            for k, v in m.items():
                if isinstance(v, int | float) and not isinstance(v, bool):
                    per.setdefault(kind, {}).setdefault(k, []).append(float(v))
    out: dict[str, Any] = {"cases_ok": ok, "cases": len(records), "controllers": {}}
    for kind, d in per.items():
        out["controllers"][kind] = {k: {"mean": float(np.mean(v)), "min": float(np.min(v)),
                                        "max": float(np.max(v)), "std": float(np.std(v))}
                                    for k, v in d.items()}
    c = out["controllers"]
    if "event" in c:
        ev = c["event"]["controller_cpu_s"]["mean"]
        for kind in ("global", "global-30", "event-reactive"):
            if kind in c and ev > 0:
                out[f"cpu_ratio_{kind}_over_event"] = c[kind]["controller_cpu_s"]["mean"] / ev
    if not acquired_only:
        out["acquired"] = study_summary(records, acquired_only=True)
    return out


def run_hovering_sweep(study: str, scenario: HoverScenario, out_dir: str | Path, *,
                       workers: int | None = None, scheduler: Any = None,
                       cases: int | None = None, progress: bool = True,
                       controllers: tuple[str, ...] = CONTROLLERS, overwrite: bool = False,
                       resume: bool = False) -> tuple[list[dict[str, Any]], list[Path]]:
    """Run ``study`` with ``cases`` values (default 50); returns (records, figure paths).

    ``out_dir`` must not hold files unless ``overwrite``; it is created only once the cases
    are valid and removed again if the sweep fails before writing anything. ``resume``
    continues the campaign in ``out_dir`` (:func:`proxops.campaign.run_campaign`)."""

    case_list = study_cases(study, scenario, 50 if cases is None else cases, controllers)
    with output_dir(out_dir, overwrite=overwrite, resume=resume) as out:
        records = run_campaign(hover_task, case_list, workers=workers, scheduler=scheduler,
                               out_dir=None, progress=progress, description=study,
                               checkpoint_dir=out, resume=resume)
        return records, _write_study(study, scenario, out, case_list, records, workers)


def _write_study(study: str, scenario: HoverScenario, out: Path, case_list: list[dict[str, Any]],
                 records: list[dict[str, Any]], workers: int | None) -> list[Path]:
    from proxops.scenarios.hovering.figures import (
        indicator_figure,
        indicators,
        sweep_figures,
        trajectory_figure,
    )
    from proxops.scenarios.hovering.mission import box_and_limits

    slim = []
    for rec in records:
        r = dict(rec)
        r["params"] = {k: v for k, v in rec["params"].items() if k != "config"}
        if rec["result"]:
            r["result"] = {k: v for k, v in rec["result"].items() if k != "series"}
        slim.append(r)
    summ = study_summary(slim)
    summ.update(study=study, scenario=scenario.name, workers=workers,
                wall_s=float(np.nansum([r["wall_s"] for r in records])))
    write_campaign(out, slim, info={"study": study, "scenario": scenario.name,
                                    "cases": len(case_list)})
    figs = sweep_figures(study, slim, out)
    box, lim = box_and_limits(scenario)
    mu = scenario.parameters.mu_km3_s2 * 1e9
    for rec in records:
        s = (rec["result"] or {}).get("series")
        if not s:
            continue
        e0 = rec["params"]["e0"]
        tag = f"e0_{e0:.3f}".replace(".", "p")
        t, st = np.asarray(s["t"]), np.asarray(s["states"])
        imps = [(i[0], i[1], np.asarray(i[2]), i[3]) for i in s["impulses"]]
        figs.append(trajectory_figure(t, st, imps, box, e0, out / f"fig5_08_11_traj_{tag}.png"))
        if min(abs(e0 - 0.0), abs(e0 - 0.6)) < 0.05:
            ind = indicators(t, np.asarray(s["nu"]), st, np.asarray(s["a"]),
                             np.asarray(s["e"]), mu, box, lim)
            period = 2 * np.pi * np.sqrt(s["a"][0] ** 3 / mu)
            figs.append(indicator_figure(t, ind, imps, period, e0,
                                         out / f"fig5_12_13_indicators_{tag}.png"))
    # the study summary last: it never describes figures that are missing
    atomic_write_text(out / "study_summary.json", json.dumps(to_jsonable(summ), indent=2) + "\n")
    return figs
