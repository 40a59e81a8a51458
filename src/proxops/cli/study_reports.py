"""The ``report.html`` each ``proxops sweep STUDY`` writes into its campaign folder.

:func:`write_study_report` gives a study its title, a "Setup" paragraph and, where the seed
states numbers, a run-vs-seed table, then calls
:func:`proxops.report.study.build_study_report` (the generic campaign report: study summary,
case table, figures, provenance). The seed values here are quoted from the thesis (seed 001)
with the section they come from; the rendezvous and Eros studies keep theirs in their own
``THESIS_*`` tables, which are reused, not copied.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from proxops.report.html import unit_for_key

__all__ = [
    "HOVERING_ECCENTRICITY_THESIS",
    "NRHO_MC_THESIS",
    "STUDY_TITLES",
    "eros_comparison",
    "hovering_comparison",
    "nrho_comparison",
    "nrho_location_comparison",
    "print_study_report",
    "write_study_report",
]

STUDY_TITLES: dict[str, str] = {
    "nrho-mc": "NRHO rendezvous Monte Carlo, robust and non-robust MPC (thesis Sec. 4.5, "
               "Figs. 4.10 / 4.16)",
    "nrho-location": "NRHO rendezvous: dV along the orbit (thesis Figs. 4.3-4.4)",
    "hovering-eccentricity": "Hovering over leader eccentricities (thesis Sec. 5.6.2, "
                             "Figs. 5.14-5.17, Table 5.2)",
    "hovering-min-impulse": "Hovering: minimum impulse bit (thesis Sec. 5.6.3, Figs. 5.18-5.19)",
    "hovering-saturation": "Hovering: impulse saturation (thesis Sec. 5.6.4, Figs. 5.20-5.21)",
    "rendezvous-mc": "6-DOF rendezvous Monte Carlo (thesis Tables 3.4-3.6 / 3.10-3.12)",
    "eros-inclination": "Eros station keeping over inclinations (thesis Tables 6.4-6.7)",
    "eros-insertion": "Eros station keeping over insertion radii (thesis Table 6.8)",
    "eros-constellation": "Eros gravity learning: single satellites and constellations "
                          "(thesis Tables 6.14-6.16)",
    "ibs-roa": "IBS robust MPC region of attraction (paper Fig. 16)",
}

#: thesis Sec. 4.5.2 (impulsive, Fig. 4.10) and 4.5.3 (continuous, Fig. 4.16), 100 runs each
NRHO_MC_THESIS: dict[str, dict[str, dict[str, float]]] = {
    "impulsive": {"robust": {"los_satisfied_pct": 100.0, "dv_l1_mean_m_s": 0.4745},
                  "nominal": {"los_satisfied_pct": 5.0, "dv_l1_mean_m_s": 0.4312}},
    # the thesis prints the effort in "m^2/s^4" (notes 9.10: its unit is unknown; ours is
    # (um/s^2)^2), so only the ratio robust / non-robust is comparable
    "continuous": {"robust": {"los_satisfied_pct": 80.0, "control_effort_mean": 0.0779},
                   "nominal": {"los_satisfied_pct": 7.0, "control_effort_mean": 0.2421}},
}

#: thesis Sec. 5.6.2: mean time in the box (Fig. 5.15) and Table 5.2 cumulated CPU means [s]
HOVERING_ECCENTRICITY_THESIS: dict[str, dict[str, float]] = {
    "event": {"time_in_box_pct": 98.66, "controller_cpu_s": 21.223},
    "event-reactive": {"time_in_box_pct": 99.62},
    "global": {"time_in_box_pct": 95.43, "controller_cpu_s": 245.60},
    "global-30": {"time_in_box_pct": 91.38, "controller_cpu_s": 66.500},
}

_HOVERING_STATEMENTS = {
    "hovering-min-impulse": "Thesis Sec. 5.6.3 (50 cases, e0 = 0.004, saturation 10 cm/s, "
                            "minimum bit 0.01-1 cm/s, Figs. 5.18-5.19) states no table: the "
                            "time in the box stays above 97 % and the fuel grows about four "
                            "times from the smallest to the largest bit.",
    "hovering-saturation": "Thesis Sec. 5.6.4 (50 cases, e0 = 0.004, minimum bit 0.1 cm/s, "
                           "saturation 1 mm/s-10 cm/s, Figs. 5.20-5.21) states no table: the fuel "
                           "grows with the saturation and is the same from 1 cm/s on; the time in "
                           "the box grows to a steady value; at low saturations the global "
                           "controller is called often, and from 1 cm/s on the triggers are "
                           "steady.",
}


def _row(quantity: str, run: Any, seed: Any, unit: str, note: str = "") -> dict[str, Any]:
    return {"quantity": quantity, "run": run, "seed (thesis)": seed, "unit": unit,
            "note": note}


def _ratio_ci(ci: Any) -> str:
    """The note of a ratio row: its paired-bootstrap 95 % interval, if the summary has one."""
    if not ci or not all(isinstance(v, (int, float)) and v == v for v in ci):
        return ""
    return f"paired bootstrap 95 % CI {ci[0]:.3g}-{ci[1]:.3g}"


def nrho_comparison(summary: Mapping[str, Any], actuation: str) -> list[dict[str, Any]]:
    """Run-vs-thesis rows of ``proxops sweep nrho-mc`` (``actuation``: impulsive | continuous)."""
    thesis = NRHO_MC_THESIS[actuation]
    n = summary.get("runs")
    rows = []
    for ctl, label in (("robust", "robust"), ("nominal", "non-robust")):
        run = summary.get(ctl) or {}
        ci = run.get("los_satisfied_ci95_pct")
        rows.append(_row(f"{label}: LOS satisfied", run.get("los_satisfied_pct"),
                         thesis[ctl]["los_satisfied_pct"], "%",
                         f"{n} runs; 95 % CI {ci[0]:.1f}-{ci[1]:.1f} %; thesis: 100 runs"
                         if ci else f"{n} runs; thesis: 100 runs"))
        if actuation == "impulsive":
            rows.append(_row(f"{label}: mean sum of L1 impulses", run.get("dv_l1_mean_m_s"),
                             thesis[ctl]["dv_l1_mean_m_s"], "m/s"))
        else:
            rows.append(_row(f"{label}: mean control effort", run.get(
                "control_effort_mean_um2_s4"), thesis[ctl]["control_effort_mean"],
                "run: µm²/s⁴; thesis: printed m²/s⁴", "units differ (notes 9.10): compare "
                "the ratio"))
    if actuation == "impulsive":
        rows.append(_row("dV ratio robust / non-robust", summary.get(
            "dv_ratio_robust_over_nominal"), thesis["robust"]["dv_l1_mean_m_s"]
            / thesis["nominal"]["dv_l1_mean_m_s"], "-", "; ".join(
                filter(None, [_ratio_ci(summary.get("dv_ratio_ci95_bootstrap")),
                              "thesis: 'typically +10 %'"]))))
    else:
        rows.append(_row("effort ratio robust / non-robust", summary.get(
            "effort_ratio_robust_over_nominal"), thesis["robust"]["control_effort_mean"]
            / thesis["nominal"]["control_effort_mean"], "-",
            _ratio_ci(summary.get("effort_ratio_ci95_bootstrap"))))
    return rows


def hovering_comparison(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Run-vs-thesis rows of ``proxops sweep hovering-eccentricity`` (Fig. 5.15, Table 5.2)."""
    ctl = summary.get("controllers") or {}
    n = summary.get("cases_ok")
    preset = f" (scenario '{summary['scenario']}')" if summary.get("scenario") else ""
    rows = []
    for kind, seed in HOVERING_ECCENTRICITY_THESIS.items():
        run = (ctl.get(kind) or {}).get("time_in_box_pct") or {}
        rows.append(_row(f"{kind}: time in the box (mean over the cases)", run.get("mean"),
                         seed["time_in_box_pct"], "%", f"{n} cases{preset}; thesis: 50"))
    for kind in ("event", "global", "global-30"):
        run = (ctl.get(kind) or {}).get("controller_cpu_s") or {}
        rows.append(_row(f"{kind}: cumulated controller CPU (mean)", run.get("mean"),
                         HOVERING_ECCENTRICITY_THESIS[kind]["controller_cpu_s"], "s",
                         "implementation and machine dependent"))
    ev = HOVERING_ECCENTRICITY_THESIS["event"]["controller_cpu_s"]
    for kind in ("global", "global-30"):
        rows.append(_row(f"CPU ratio {kind} / event (Table 5.2)",
                         summary.get(f"cpu_ratio_{kind}_over_event"),
                         HOVERING_ECCENTRICITY_THESIS[kind]["controller_cpu_s"] / ev, "-"))
    return rows


def nrho_location_comparison(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Run-vs-thesis rows of ``proxops sweep nrho-location`` (thesis Sec. 4.5.1, Fig. 4.4:
    near perilune the consumption "doubles the one for the apolune"; norm not stated)."""
    note = "thesis: 'doubles' (Fig. 4.4; the norm of its total dV is not stated)"
    return [_row(f"dV ratio perilune / apolune, sum of {n} norms",
                 summary.get(f"ratio_{n.lower()}_perilune_over_apolune"), 2.0, "-", note)
            for n in ("L2", "L1")]


_EROS_TABLES = {"eros-inclination": {"learning": "table_6_5_learning",
                                     "keplerian": "table_6_5_keplerian",
                                     "free": "table_6_4_free"},
                "eros-inclination-torque": {"learning": "table_6_6_learning_torque_mNm",
                                            "keplerian": "table_6_7_keplerian_torque_mNm"},
                "eros-insertion": {"learning": "table_6_8_learning",
                                   "keplerian": "table_6_8_keplerian"},
                "eros-constellation": {}}


def eros_comparison(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Run-vs-thesis rows of the Eros studies: per variant and inclination (and the thesis's
    average over the five inclinations, beside the average over the run's), the fuel and
    radius-error metrics of Tables 6.4-6.8, and the gravity rows of Tables 6.14-6.16."""
    from proxops.scenarios.eros.sweep import INCLINATIONS, THESIS_TABLES

    study = summary.get("study", "")
    days = summary.get("days")
    rows: list[dict[str, Any]] = []
    measured = summary.get("measured") or {}
    note = f"run: {days:g} days; thesis: 14 days" if isinstance(days, int | float) else ""
    if study == "eros-insertion":  # Table 6.8 averages each i0 over the five radii
        radii = ", ".join(f"{a:g}" for a in summary.get("a0_km") or [])
        note += f"; run: mean over a0 = {radii} km; thesis: over 33-35 km"
    tables = [*_EROS_TABLES.get(study, {}).items()]
    if study == "eros-inclination":  # Tables 6.6 / 6.7: the mean torque, one list each
        tables += _EROS_TABLES["eros-inclination-torque"].items()
    for variant, table in tables:
        seed = THESIS_TABLES.get(table)
        if isinstance(seed, list):
            seed = {"torque_mean_mNm": seed}
        got = measured.get(variant)
        if not seed or not got:
            continue
        cols = [*((f"{i:g}", j) for j, i in enumerate(INCLINATIONS)), ("average", 5)]
        for inc, j in cols:
            run = (got.get("average") if inc == "average"
                   else (got.get("per_inclination") or {}).get(inc))
            if not run:
                continue
            where = "average over the run's inclinations" if inc == "average" else \
                f"i0 = {inc} deg"
            for key, values in seed.items():
                rows.append(_row(f"{variant}, {where}: {key} ({table})", run.get(key),
                                 values[j], unit_for_key(key),
                                 note + ("; thesis: average over all five" if inc == "average"
                                         else "")))
    gravity = summary.get("gravity") or {}
    for row, both in gravity.items():
        got, seed = both.get("measured") or {}, both.get("thesis") or {}
        for key, unit in (("final_error_pct", "%"), ("convergence_time_h", "h")):
            for name, value in (seed.get(key) or {}).items():
                mine = got.get(key) if isinstance(got.get(key), Mapping) else {}
                run = mine.get(name)
                if run is None and name in mine and key == "convergence_time_h":
                    run = "no convergence"
                label = row if row.endswith("sats") else f"i0 = {row} deg"
                rows.append(_row(f"{label}: {name} {key}", run,
                                 "no convergence" if value is None else value, unit, note))
    return rows


def write_study_report(study: str, out: str | Path, *,
                       actuation: str | None = None,
                       summary: dict[str, Any] | None = None,
                       command: str | None = None, rebuilt: str | None = None) -> Path:
    """Write the campaign report of ``study`` into ``out`` (after the sweep wrote its files).

    Parameters
    ----------
    study : str
        The ``proxops sweep`` study name, e.g. ``"nrho-mc"``.
    out : path
        The campaign folder.
    actuation : str, optional
        ``impulsive`` | ``continuous`` for ``nrho-mc`` (which thesis figure it compares with).
    summary : dict, optional
        The study summary, for a study that writes no ``study_summary.json`` (``ibs-roa``);
        default: read from that file.
    command : str, optional
        The command line named in the report (default: the running ``proxops`` command);
        for a report rebuilt from an archived folder, the command that produced the folder.
    rebuilt : str, optional
        For such a report: how it was rebuilt (a sentence shown in an "About this report"
        section, with the note that the numbers are those of the archived files).

    Returns
    -------
    Path
        The report's path.
    """
    import json
    import shlex

    from proxops.report.study import build_study_report

    out = Path(out)
    if summary is None:
        summary = json.loads((out / "study_summary.json").read_text(encoding="utf-8"))
    comparison: list[dict[str, Any]] | None = None
    sections: list[tuple[str, str]] = []
    builders: dict[str, Callable[[], list[dict[str, Any]]]] = {
        "nrho-mc": lambda: nrho_comparison(summary, actuation or "impulsive"),
        "nrho-location": lambda: nrho_location_comparison(summary),
        "hovering-eccentricity": lambda: hovering_comparison(summary),
        "eros-inclination": lambda: eros_comparison(summary),
        "eros-insertion": lambda: eros_comparison(summary),
        "eros-constellation": lambda: eros_comparison(summary),
    }
    if study in builders:
        comparison = builders[study]()
    if study in _HOVERING_STATEMENTS:
        sections.append(("Seed (thesis)", _HOVERING_STATEMENTS[study]))
    about = (f"{rebuilt} The numbers and figures are those of the archived files of this "
             "folder; the command named here is the one that produced them.") if rebuilt else None
    title = STUDY_TITLES.get(study, f"proxops sweep {study}")
    if study == "nrho-mc" and actuation:
        title += f", {actuation} actuation"
    return build_study_report(out, title, summary=summary, comparison=comparison,
                              sections=sections or None, units={"days": "days"},
                              command=command, about=about,
                              argv=shlex.split(command)[1:] if command else None)


def print_study_report(study: str, out: str | Path, **options: Any) -> Path | None:
    """:func:`write_study_report`, then print ``report:  PATH`` (or why there is none: a sweep
    whose every case failed may have written no ``study_summary.json``)."""
    out = Path(out)
    if options.get("summary") is None and not (out / "study_summary.json").is_file():
        print(f"report:  not written ({out / 'study_summary.json'} is missing)")
        return None
    path = write_study_report(study, out, **options)
    print(f"report:  {path}")
    return path
