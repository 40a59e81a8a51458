"""Monte Carlo of whole IBS deorbits (``proxops sweep ibs-mc``, issue 10).

Every case is a full mission of the scenario (default ``zenit2``: 840 -> 340 km) run into its
own run folder ``cases/case-NNNN`` with the mission's checkpoints (every ``checkpoint_days`` of
simulated time), so a campaign that is killed and started again over the same ``--out`` resumes
every unfinished case from its last checkpoint (a killed worker loses at most one checkpoint
interval) and reads the finished ones back from their ``summary.json``.

Random per case (generator seeded with ``seed + case index``; the same seed gives the same
campaign):

* simulation seed (lidar noise, beam noise): ``seed + index``;
* target attitude: uniform on SO(3) (a normalized Gaussian quaternion);
* target rate: uniform direction, magnitude uniform in [0.1, 0.3] deg/s (the paper's initial
  0.2 deg/s);
* chaser's initial offset from its station: uniform in the box +-0.5 m per axis, kept when the
  virtual state lies inside X;
* target mass: uniform in [8700, 9300] kg (Zenit-2 second stage ~9 t, +-3.3 %);
* target centre of mass (``target_com_offset``, body axes, drawn after the fields above so
  that they equal those of the campaigns archived before it existed): the paper's estimate of
  up to ~2 m (Sec. 5: structural asymmetries up to 1 m, remaining fuel pushed to one end
  another 1 m) read as a structural part uniform in the ball of radius 1 m plus a fuel part
  along the cylinder's axis uniform in [-1, 1] m, both times ``com_scale`` (default 1; 0: the
  paper's uniform cylinder). The truth takes the beam torque about it
  (:mod:`proxops.sim.truth.ibs`).

Output in ``--out``: ``campaign.json`` / ``campaign.parquet`` (one row per case, every metric),
``figures/mc_*.png`` histograms and ``report.html``. On a Dask cluster: start ``dask scheduler``
on one machine and ``dask worker tcp://HOST:8786 --nthreads 1`` on each, then
``proxops sweep ibs-mc --runs 100 --scheduler tcp://HOST:8786 --out DIR`` (``DIR`` on a
shared file system, so that the case folders and checkpoints are visible to every worker).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from proxops.campaign import run_campaign
from proxops.scenarios.ibs_deorbit.config import IbsScenario, scenario_from_dict
from proxops.validation import InputError

__all__ = ["METRICS", "distribution_table", "mc_cases", "mc_task", "run_mc_sweep"]

METRICS = ("deorbit_days", "fuel_total_kg", "fuel_ion_kg", "fuel_cg_radial_kg",
           "fuel_cg_out_of_plane_kg", "cold_gas_share_pct", "firings_radial",
           "firings_out_of_plane", "max_target_rate_deg_s", "outside_X", "qp_fallbacks",
           "w_margin_min")


def mc_cases(scenario: IbsScenario, runs: int, out_dir: str | Path, *, seed: int = 1,
             max_days: float | None = None, com_scale: float = 1.0) -> list[dict[str, Any]]:
    """The ``runs`` random cases (module docstring), as picklable dicts."""
    from proxops.scenarios.ibs_deorbit.design import state_set

    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InputError("runs", runs, "must be an integer >= 1")
    if (isinstance(com_scale, bool) or not isinstance(com_scale, (int, float))
            or not 0.0 <= com_scale <= 1.9):
        raise InputError("com_scale", com_scale, "must be a number in [0, 1.9] (1: the paper's "
                         "~2-m COM offset bound; the offset must stay inside the 2-m radius)")
    cfg = scenario.to_dict()
    X = state_set(scenario.parameters)
    cases = []
    for i in range(runs):
        rng = np.random.default_rng(seed + i)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        rate = axis * rng.uniform(0.1, 0.3)
        while True:
            off = rng.uniform(-0.5, 0.5, 3)
            if X.contains(np.r_[off, 0.0, 0.0, 0.0]):
                break
        params = {**cfg["parameters"],
                  "q_ib0": q.tolist(), "omega_t0_deg": rate.tolist(),
                  "r_c0_tlvlh": (np.asarray(scenario.parameters.r_c0_tlvlh) + off).tolist(),
                  "m_t": float(rng.uniform(8700.0, 9300.0))}
        # COM offset: structural part uniform in the unit ball + fuel part along the axis
        u = rng.normal(size=3)
        structural = u / np.linalg.norm(u) * rng.uniform() ** (1.0 / 3.0)
        fuel = np.array([0.0, 0.0, rng.uniform(-1.0, 1.0)])
        params["target_com_offset"] = (com_scale * (structural + fuel)).tolist()
        sim = {**cfg["simulation"], "seed": int(seed + i)}
        if max_days is not None:
            sim["max_days"] = float(max_days)
        cases.append({"index": i, "folder": str(Path(out_dir) / "cases" / f"case-{i:04d}"),
                      "config": {"name": f"{scenario.name}-mc{i}", "parameters": params,
                                 "simulation": sim}})
    return cases


def _metrics(summary: dict[str, Any]) -> dict[str, Any]:
    f = summary["fuel_kg"]
    return {"status": summary["status"], "deorbit_days": summary["deorbit_days"],
            "fuel_total_kg": f["total"], "fuel_ion_kg": f["ion"],
            "fuel_cg_radial_kg": f["cg_radial"], "fuel_cg_out_of_plane_kg": f["cg_out_of_plane"],
            "cold_gas_share_pct": summary["cold_gas_share_pct"],
            "firings_radial": summary["cg_firings"]["radial"],
            "firings_out_of_plane": summary["cg_firings"]["out_of_plane"],
            "max_target_rate_deg_s": summary["max_target_rate_deg_s"],
            "outside_X": summary["control_instants_outside_X"],
            "qp_fallbacks": summary["qp_fallbacks"], "w_margin_min": summary.get("w_margin_min"),
            "simulated_days": summary["simulated_days"], "wall_s": summary["wall_s"]}


def mc_task(case: dict[str, Any]) -> dict[str, Any]:
    """Run (or resume, or read back) one case (module-level: the campaign's task)."""
    import json

    from proxops.scenarios.ibs_deorbit.run import CHECKPOINT_NAME, resume_mission, run_mission

    folder = Path(case["folder"])
    summary_path = folder / "summary.json"
    ckpt = folder / "checkpoints" / CHECKPOINT_NAME
    if summary_path.exists():
        summary = json.loads(summary_path.read_text())
        if summary.get("status") in ("deorbited", "time-limit"):
            return _metrics(summary)
    if ckpt.exists():
        _, summary = resume_mission(folder, quiet=True)
    else:
        scenario = scenario_from_dict(case["config"], case["config"]["name"])
        _, summary = run_mission(scenario, folder, quiet=True, overwrite=True)  # no checkpoint
    return _metrics(summary)


COMPLETE = ("deorbited", "time-limit")
"""Mission statuses whose metrics describe a whole case (a failed or interrupted mission's
summary holds the partial values up to its stop, which must not enter the distributions)."""


def _completed(record: dict[str, Any]) -> bool:
    """The case ran to its end: no worker error and a status in COMPLETE."""
    return bool(record["error"] is None and record["result"]
                and record["result"].get("status") in COMPLETE)


def completed_results(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The metrics of the cases that ran to their end."""
    return [r["result"] for r in records if _completed(r)]


def distribution(records: list[dict[str, Any]], scenario: str, runs: int) -> dict[str, Any]:
    """Min / median / mean / max of every metric over the completed cases; the others are
    counted in ``failed`` and listed in ``failed_cases`` with their status or error."""
    ok = completed_results(records)
    failed = [{"case": r["params"]["index"],
               "status": (r["result"] or {}).get("status", "error"), "error": r["error"]}
              for r in records if not _completed(r)]
    dist: dict[str, Any] = {"scenario": scenario, "runs": runs, "failed": len(failed),
                            "failed_cases": failed}
    for key in METRICS:
        vals = np.array([r[key] for r in ok if r.get(key) is not None], float)
        if vals.size:
            dist[key] = {"min": float(vals.min()), "median": float(np.median(vals)),
                         "mean": float(vals.mean()), "max": float(vals.max())}
    dist["constraint_violations_total"] = int(sum(r["outside_X"] for r in ok))
    return dist


def _histograms(records: list[dict[str, Any]], figures_dir: Path) -> list[Path]:
    from matplotlib.ticker import MaxNLocator

    from proxops.report.figures import new_figure, save_figure

    figures_dir.mkdir(parents=True, exist_ok=True)
    ok = completed_results(records)
    paths = []
    for group, keys in (("time_fuel", ("deorbit_days", "fuel_total_kg", "cold_gas_share_pct")),
                        ("firings_rate", ("firings_radial", "firings_out_of_plane",
                                          "max_target_rate_deg_s"))):
        fig, axes = new_figure(1, 3, size=(13, 4))
        for ax, key in zip(axes, keys, strict=True):
            vals = np.array([r[key] for r in ok if r.get(key) is not None], float)
            if vals.size:
                ax.hist(vals, bins=max(5, min(30, vals.size // 2 + 1)), color="tab:blue")
            else:  # e.g. deorbit_days of a short-horizon campaign: say so, not an empty plot
                ax.text(0.5, 0.5, "no case has a value\n(none reached the end altitude)",
                        ha="center", va="center", transform=ax.transAxes)
            ax.set_xlabel(key)
            ax.set_ylabel("cases")
            # at most 5 x labels (firing counts ~1e5 overlapped), whole numbers of cases
            ax.xaxis.set_major_locator(MaxNLocator(5))
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        fig.suptitle(f"IBS deorbit Monte Carlo: {len(ok)} completed cases")
        paths.append(save_figure(fig, figures_dir / f"mc_{group}.png"))
    return paths


def distribution_table(dist: dict[str, Any]) -> list[dict[str, Any]]:
    """The report's rows ``metric | min | median | mean | max | unit`` of :func:`distribution`.

    The unit comes from the metric's name as in the single-run report (``w_margin_min`` is a
    fraction of W, not minutes: ``run.REPORT_UNITS``).
    """
    from proxops.report.html import unit_for_key
    from proxops.scenarios.ibs_deorbit.run import REPORT_UNITS

    return [{"metric": k, **v, "unit": unit_for_key(k, REPORT_UNITS)}
            for k, v in dist.items() if isinstance(v, dict)]


def run_mc_sweep(scenario: IbsScenario, out_dir: str | Path, *, runs: int = 20, seed: int = 1,
                 max_days: float | None = None, workers: int | None = None,
                 scheduler: Any = None, progress: bool = True, com_scale: float = 1.0,
                 resume: bool = False) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run the campaign into ``out_dir``; returns (records, distribution summary).

    ``resume`` continues the campaign in ``out_dir``: finished cases are read back from
    ``checkpoints/`` (:func:`proxops.campaign.run_campaign`), the others continue from their
    mission checkpoints in ``cases/``."""
    from proxops.campaign import write_campaign
    from proxops.report.html import build_report

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cases = mc_cases(scenario, runs, out, seed=seed, max_days=max_days, com_scale=com_scale)
    records = run_campaign(mc_task, cases, workers=workers, scheduler=scheduler, out_dir=None,
                           progress=progress, description="ibs-mc", checkpoint_dir=out,
                           resume=resume)
    slim = []
    for rec in records:
        r = dict(rec)
        r["params"] = {"index": rec["params"]["index"], "folder": rec["params"]["folder"],
                       "m_t": rec["params"]["config"]["parameters"]["m_t"],
                       "com_offset_m": float(np.linalg.norm(
                           rec["params"]["config"]["parameters"]["target_com_offset"])),
                       "seed": rec["params"]["config"]["simulation"]["seed"]}
        slim.append(r)
    dist = distribution(records, scenario.name, runs)
    write_campaign(out, slim, info={"distribution": dist})
    figs = _histograms(records, out / "figures")
    flat = {"runs": runs, "failed": dist["failed"],
            "constraint_violations_total": dist["constraint_violations_total"]}
    build_report(out, "IBS deorbit Monte Carlo", flat, figures=figs, tables=[
        ("Distributions over the cases", distribution_table(dist)),
        ("Cases", [{"case": r["params"]["index"], **(r["result"] or {}), "error": r["error"]}
                   for r in slim])])
    return records, dist
