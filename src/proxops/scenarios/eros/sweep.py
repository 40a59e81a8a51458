"""The thesis's Eros studies through the campaign runner (thesis Tables 6.4-6.8).

* ``eros-inclination``: i0 in {30, 60, 90, 120, 150} deg x {learning (u_n nullified),
  keplerian, learning with u_n free} (Tables 6.4-6.7);
* ``eros-insertion``: a0 in {33, 33.5, 34, 34.5, 35} km x the 5 inclinations x {learning,
  keplerian} (Table 6.8, 25 runs per controller).

Each case is one :func:`proxops.scenarios.eros.mission.run_eros` (local processes or Dask);
``study_summary.json`` holds the per-case metrics, the averages per controller and the thesis's
tables side by side. Navigation is the configured one (today: perfect).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from proxops.campaign.runner import run_campaign
from proxops.validation import InputError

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
}
METRICS = ("fuel_kg", "dR_mean_m", "dR_max_m", "torque_mean_mNm", "pitch_mean_signed_deg",
           "cpu_s_per_day")


def eros_case(case: dict[str, Any]) -> dict[str, Any]:
    """Campaign task: one closed-loop run; returns its metrics (module level, picklable)."""
    from proxops.scenarios.eros.mission import run_eros
    from proxops.scenarios.eros.mission_config import ErosRunConfig

    controller, oop = _VARIANTS[case["variant"]]
    cfg = ErosRunConfig(inclination_deg=case["inclination_deg"], a0_km=case["a0_km"],
                        controller=controller, out_of_plane=oop, days=case["days"])
    _, s = run_eros(cfg, case["out"], quiet=True)
    if s.get("error"):
        raise RuntimeError(s["error"])
    return {k: s[k] for k in METRICS}


def run_eros_sweep(study: str, out_dir: str | Path, days: float = 14.0,
                   workers: int | None = None, scheduler: Any = None,
                   inclinations: tuple[float, ...] = INCLINATIONS, progress: bool = True
                   ) -> tuple[list[dict], dict]:
    """Run a study; writes ``campaign.json``/``.parquet`` and ``study_summary.json``."""
    if study not in STUDIES:
        raise InputError("study", study, f"must be one of {', '.join(STUDIES)}")
    if not 0 < days <= 60:
        raise InputError("days", days, "must lie in (0, 60]")
    out = Path(out_dir)
    spec = STUDIES[study]
    cases = [{"variant": v, "inclination_deg": float(i), "a0_km": float(a), "days": days,
              "out": str(out / "runs" / f"{v}-i{i:g}-a{a:g}")}
             for v in spec["variants"] for i in inclinations for a in spec["a0"]]
    records = run_campaign(eros_case, cases, workers=workers, scheduler=scheduler,
                           out_dir=out, progress=progress, description=study)
    summary: dict[str, Any] = {"study": study, "days": days, "navigation": "perfect",
                               "inclinations_deg": list(inclinations), "measured": {},
                               "thesis": THESIS_TABLES,
                               "failed_cases": [r["params"] for r in records if r["error"]]}
    for v in spec["variants"]:
        rows = [r for r in records if r["params"]["variant"] == v and not r["error"]]
        per_inc = {}
        for i in inclinations:
            sel = [r["result"] for r in rows if r["params"]["inclination_deg"] == i]
            if sel:
                per_inc[f"{i:g}"] = {k: float(np.mean([s[k] for s in sel])) for k in METRICS}
        avg = ({k: float(np.mean([p[k] for p in per_inc.values()])) for k in METRICS}
               if per_inc else {})
        summary["measured"][v] = {"per_inclination": per_inc, "average": avg}
    (out / "study_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return records, summary
