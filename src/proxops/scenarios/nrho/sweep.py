"""Campaigns of the NRHO rendezvous (``proxops sweep nrho-mc`` / ``nrho-location``).

* ``nrho-mc`` (thesis Sec. 4.5.2-4.5.3, Figs. 4.10 / 4.16): ``runs`` realizations of the
  mishaps; each case runs the robust and the non-robust controller with the same seed (common
  random numbers, notes 9.7). Output: ``campaign.parquet`` / ``campaign.json``,
  ``study_summary.json`` (LOS satisfaction rates with 95 % Wilson intervals, mean dV / effort,
  the robust / non-robust ratio with its paired-bootstrap 95 % interval, mean disturbance
  estimate, QP times) and the Fig. 4.10 / 4.16 figures.
* ``nrho-location`` (Figs. 4.3-4.4, notes 9.8): no model mismatch (linear prediction = linear
  simulation), no mishaps, ``rho0 = [500, 0, 0] m``, zero velocity, 6 h, the 41-impulse
  open-loop program (4.44) from ``cases`` initial target locations along the orbit.

Both go through :func:`proxops.campaign.run_campaign` (local processes or Dask).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from proxops.campaign import run_campaign
from proxops.scenarios.nrho.config import NrhoScenario, scenario_from_dict
from proxops.sim.results import to_jsonable
from proxops.validation import InputError

__all__ = ["MC_TRACE_STEP_S", "location_task", "mc_task", "ratio_bootstrap_interval",
           "run_location_study", "run_mc", "wilson_interval"]

MC_TRACE_STEP_S = 30.0
"""Spacing of the truth trace a Monte Carlo run keeps for the all-runs figures [s] (the LOS
check itself is on every ``los_check_step_s`` sample; the full 10 s trace of 200 runs would
make ``campaign.json`` ~10 MB)."""


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial rate ``k / n``."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (float(c - h), float(c + h))


def ratio_bootstrap_interval(a: np.ndarray, b: np.ndarray, n_boot: int = 10000,
                             seed: int = 0, level: float = 0.95) -> tuple[float, float]:
    """Paired percentile-bootstrap interval of the ratio of means ``mean(a) / mean(b)``.

    Parameters
    ----------
    a, b : numpy.ndarray
        Per-run values of the two controllers on the same seeds (common random numbers):
        a resample draws run indices with replacement and keeps each run's pair together.
    n_boot : int
        Bootstrap resamples.
    seed : int
        Seed of the resampling generator (the interval of a campaign is reproducible).
    level : float
        Coverage of the interval.

    Returns
    -------
    tuple of float
        The ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles of the resampled ratios
        (nan when fewer than two runs or a resample with ``mean(b) = 0``).
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = a.size
    if n < 2 or b.size != n:
        return (float("nan"), float("nan"))
    # Efron & Tibshirani (1993) ch. 13: R*_j = sum_i a[I_ji] / sum_i b[I_ji], I_ji ~ U{0..n-1}
    idx = np.random.default_rng(seed).integers(0, n, size=(n_boot, n))
    den = b[idx].sum(axis=1)
    if np.any(den == 0):
        return (float("nan"), float("nan"))
    r = a[idx].sum(axis=1) / den
    q = np.quantile(r, [(1 - level) / 2, (1 + level) / 2])
    return (float(q[0]), float(q[1]))


def _multiples(t: np.ndarray, step: float) -> np.ndarray:
    """Indices of the samples at multiples of ``step`` and of the last sample."""
    q = t / step
    return np.unique(np.append(np.flatnonzero(np.abs(q - np.round(q)) < 1e-6), t.size - 1))


def mc_task(case: dict[str, Any]) -> dict[str, Any]:
    """Both controllers on one mishap realization (top-level: picklable for the workers)."""
    from proxops.scenarios.nrho.mission import simulate

    sc = scenario_from_dict(case["scenario"])
    out = {}
    for ctl in ("robust", "nominal"):
        run = simulate(sc, ctl, int(case["seed"]), record=True)
        # the truth positions at the nodes and on the truth trace thinned to MC_TRACE_STEP_S
        # (and its last sample), for the all-runs Figs. 4.6 / 4.9 / 4.12 / 4.15
        nodes, trace = (_multiples(run.t, step) for step in (sc.controller.dt_s,
                                                              MC_TRACE_STEP_S))
        out[ctl] = {**run.metrics, "x_nodes_m": np.round(run.x[nodes, :3], 4).tolist(),
                    "x_trace_m": np.round(run.x[trace, :3], 2).tolist()}
    return out


def _sum_counts(counts: Iterable[dict[str, int]]) -> dict[str, int]:
    """The sum of ``{status: count}`` dicts, sorted by status."""
    out: dict[str, int] = {}
    for c in counts:
        for k, v in c.items():
            out[k] = out.get(k, 0) + int(v)
    return dict(sorted(out.items()))


def _mc_summary(records: list[dict]) -> dict[str, Any]:
    rows = {c: [r["result"][c] for r in records if r["error"] is None] for c in
            ("robust", "nominal")}
    out: dict[str, Any] = {"runs": len(records),
                           "failed": sum(r["error"] is not None for r in records)}
    for c, rs in rows.items():
        n = len(rs)
        k = sum(bool(r["los_satisfied"]) for r in rs)
        dv = np.array([r["dv_l1_m_s"] for r in rs])
        eff = np.array([r.get("control_effort_um2_s4", np.nan) for r in rs])
        dist = np.array([r["disturbance_velocity_mean_m_s"] for r in rs])
        out[c] = {
            "los_satisfied_pct": 100.0 * k / max(n, 1),
            "los_satisfied_ci95_pct": [100 * v for v in wilson_interval(k, n)],
            "dv_l1_mean_m_s": float(dv.mean()) if n else None,
            "dv_l1_std_m_s": float(dv.std(ddof=1)) if n > 1 else None,
            "control_effort_mean_um2_s4": float(eff.mean()) if n else None,
            "control_effort_std_um2_s4": float(eff.std(ddof=1)) if n > 1 else None,
            "terminal_error_median_m": float(np.median([r["terminal_position_error_m"]
                                                        for r in rs])) if n else None,
            "qp_infeasible_runs": int(sum(r["qp_infeasible"] > 0 for r in rs)),
            "disturbance_velocity_mean_m_s": float(dist.mean()) if n else None,
            "qp_solve_median_s": float(np.median([r["qp_solve_median_s"] for r in rs]))
            if n else None,
            "qp_step_median_s": float(np.median([r["qp_step_median_s"] for r in rs]))
            if n else None,
            # per-step QP outcomes summed over the runs (steps) and runs with >= 1 of each
            "qp_status_steps": _sum_counts(r.get("qp_status_counts", {}) for r in rs),
            "qp_status_runs": _sum_counts({k: 1 for k in r.get("qp_status_counts", {})}
                                          for r in rs),
            "qp_attempt_status_steps": _sum_counts(r.get("qp_attempt_status_counts", {})
                                                   for r in rs),
            "qp_attempt_status_runs": _sum_counts(
                {k: 1 for k in r.get("qp_attempt_status_counts", {})} for r in rs),
        }
    if rows["robust"] and rows["nominal"]:
        # the runs where both controllers finished, paired by seed for the bootstrap
        pairs = [r["result"] for r in records if r["error"] is None]
        if out["nominal"]["dv_l1_mean_m_s"] > 0:
            out["dv_ratio_robust_over_nominal"] = (out["robust"]["dv_l1_mean_m_s"]
                                                   / out["nominal"]["dv_l1_mean_m_s"])
            out["dv_ratio_ci95_bootstrap"] = list(ratio_bootstrap_interval(
                np.array([p["robust"]["dv_l1_m_s"] for p in pairs]),
                np.array([p["nominal"]["dv_l1_m_s"] for p in pairs])))
        if np.isfinite(out["nominal"]["control_effort_mean_um2_s4"]):
            # thesis Sec. 4.5.3: effort = (1 / (t_f - t_0)) int u'u dt, ratio ~0.32
            out["effort_ratio_robust_over_nominal"] = (
                out["robust"]["control_effort_mean_um2_s4"]
                / out["nominal"]["control_effort_mean_um2_s4"])
            out["effort_ratio_ci95_bootstrap"] = list(ratio_bootstrap_interval(
                np.array([p["robust"]["control_effort_um2_s4"] for p in pairs]),
                np.array([p["nominal"]["control_effort_um2_s4"] for p in pairs])))
    return out


def run_mc(scenario: NrhoScenario, out_dir: str | Path, runs: int = 100,
           workers: int | None = None, scheduler: Any = None, progress: bool = True,
           seed0: int = 1000, resume: bool = False) -> tuple[list[dict], dict[str, Any]]:
    """The Monte Carlo of both controllers (see the module docstring); ``resume`` continues
    the campaign in ``out_dir`` (:func:`proxops.campaign.run_campaign`)."""
    from proxops.scenarios.nrho.figures import mc_figure, mc_trajectories_figure

    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InputError("runs", runs, "must be an integer >= 1")
    cases = [{"scenario": scenario.to_dict(), "seed": seed0 + i} for i in range(runs)]
    out = Path(out_dir)
    records = run_campaign(mc_task, cases, workers=workers, scheduler=scheduler,
                           out_dir=out, progress=progress, description="nrho-mc",
                           checkpoint_dir=out, resume=resume)
    summary = _mc_summary(records)
    summary["scenario"] = scenario.name
    summary["seeds"] = [seed0, seed0 + runs - 1]
    (out / "study_summary.json").write_text(json.dumps(to_jsonable(summary), indent=2) + "\n")
    flat = [{"controller": c, **r["result"][c]} for r in records if r["error"] is None
            for c in ("robust", "nominal")]
    if flat:
        if scenario.actuation == "continuous":
            mc_figure(flat, out / "figures" / "fig4_16_mc.png", continuous=True)
            names = {"robust": "fig4_12_mc_robust_xz.png", "nominal": "fig4_15_mc_nominal_xz.png"}
        else:
            mc_figure(flat, out / "figures" / "fig4_10_mc.png")
            names = {"robust": "fig4_06_mc_robust_xz.png", "nominal": "fig4_09_mc_nominal_xz.png"}
        for ctl, name in names.items():
            mc_trajectories_figure(flat, scenario.cone, ctl, out / "figures" / name)
    return records, summary


def location_task(case: dict[str, Any]) -> dict[str, Any]:
    """Open-loop 41-impulse transfer from one initial orbit location (no mismatch)."""
    from proxops.astro.crtbp import nrho, relative_stm_table
    from proxops.control.chance import ImpulsiveChanceMpc

    sc = scenario_from_dict(case["scenario"])
    c = sc.controller
    orbit = nrho(sc.orbit.resonance, sc.orbit.period_days)
    tab = relative_stm_table(orbit, float(case["orbit_fraction"]) * orbit.period,
                             c.dt_s / c.n_los, 2 * c.n_intervals * c.n_los,
                             j_axis=sc.orbit.lvlh_j_axis)
    mpc = ImpulsiveChanceMpc(tab, sc.controller.impulsive_settings(), sc.cone)
    x0 = np.array(case["x0"], float)
    plan = mpc.plan(0, x0)
    if not plan.ok:
        return {"ok": False, "status": plan.status}
    return {"ok": True, "orbit_fraction": float(case["orbit_fraction"]),
            "dv_l1_m_s": float(np.abs(plan.control).sum()),
            "dv_l2_m_s": float(np.linalg.norm(plan.control, axis=1).sum()),
            "terminal": plan.terminal,
            "x_samples": plan.predicted[:, :3].tolist()}


def run_location_study(scenario: NrhoScenario, out_dir: str | Path, cases: int = 24,
                       workers: int | None = None, scheduler: Any = None,
                       progress: bool = True, resume: bool = False
                       ) -> tuple[list[dict], dict[str, Any]]:
    """The Fig. 4.3-4.4 study (see the module docstring); ``resume`` continues the campaign
    in ``out_dir``."""
    from proxops.report.figures import new_figure, save_figure
    from proxops.scenarios.nrho.figures import location_figure

    if isinstance(cases, bool) or not isinstance(cases, int) or cases < 2:
        raise InputError("cases", cases, "must be an integer >= 2")
    fr = np.arange(cases) / cases
    x0 = [500.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    sc = scenario.to_dict()
    task_cases = [{"scenario": sc, "orbit_fraction": float(f), "x0": x0} for f in fr]
    out = Path(out_dir)
    records = run_campaign(location_task, task_cases, workers=workers, scheduler=scheduler,
                           out_dir=out, progress=progress, description="nrho-location",
                           checkpoint_dir=out, resume=resume)
    rows = [r["result"] for r in records if r["error"] is None and r["result"].get("ok")]
    peri = [r for r in rows if abs(r["orbit_fraction"] - 0.5) < 1e-9]
    apo = [r for r in rows if abs(r["orbit_fraction"]) < 1e-9]
    summary: dict[str, Any] = {"cases": cases, "solved": len(rows)}
    if peri and apo:
        summary.update({
            "dv_l1_perilune_m_s": peri[0]["dv_l1_m_s"], "dv_l1_apolune_m_s": apo[0]["dv_l1_m_s"],
            "dv_l2_perilune_m_s": peri[0]["dv_l2_m_s"], "dv_l2_apolune_m_s": apo[0]["dv_l2_m_s"],
            "ratio_l1_perilune_over_apolune": peri[0]["dv_l1_m_s"] / apo[0]["dv_l1_m_s"],
            "ratio_l2_perilune_over_apolune": peri[0]["dv_l2_m_s"] / apo[0]["dv_l2_m_s"],
        })
    (out / "study_summary.json").write_text(json.dumps(to_jsonable(summary), indent=2) + "\n")
    if rows:
        location_figure(rows, out / "figures" / "fig4_04_dv_vs_location.png")
        fig, ax = new_figure(1, 1, size=(7, 4.5))
        for r in rows:
            xs = np.array([x0[:3]] + r["x_samples"])
            f = r["orbit_fraction"]
            ax.plot(xs[:, 0], xs[:, 2], color=("tab:red" if abs(f - 0.5) < 0.13 else
                                               "tab:blue"), lw=0.8)
        ax.set_xlabel("x (LVLH) [m]")
        ax.set_ylabel("z (LVLH) [m]")
        ax.set_title("xz transfers; red: starts within 0.125 of perilune (Fig. 4.3)")
        save_figure(fig, out / "figures" / "fig4_03_xz_transfers.png")
    return records, summary
