"""Monte Carlo of the rendezvous closed loop (thesis Tables 3.4-3.6 and 3.10-3.12).

The LP and the NLP are solved once in this process (deterministic: their 1-sigma is 0 in the
tables); the realizations (seeds ``seed0 .. seed0 + runs - 1``) run through
:func:`proxops.campaign.run_campaign` (local processes or Dask), each worker process building
its MPC once. ``study_summary.json`` puts the mean / 1-sigma / max of every table beside the
thesis's values; figures: the distributions of the Delta-V and of the terminal errors.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from proxops.campaign import run_campaign, write_campaign
from proxops.report.figures import new_figure, save_figure
from proxops.scenarios.rendezvous.config import RendezvousScenario, scenario_from_dict
from proxops.sim.results import atomic_write_text, to_jsonable
from proxops.validation import InputError

__all__ = ["THESIS_TABLES", "rendezvous_mc_task", "run_monte_carlo", "study_summary"]

THESIS_TABLES: dict[str, dict[str, Any]] = {
    "cargo": {
        "dv_lp_m_s": 4.0823, "dv_nlp_m_s": 3.1988,
        "dv_mpc_m_s": {"mean": 3.3488, "std": 0.0748},
        "terminal_position_error_m": {"mean": 1.2258, "std": 0.6056},
        "terminal_velocity_error_m_s": {"mean": 0.028354, "std": 0.010597},
        "terminal_rate_error_deg_s": {"mean": 0.1382, "std": 0.0178},
        "terminal_euler_deg": {"mean": [90.554, 91.498, 90.057], "std": [1.0720, 1.0840,
                                                                        0.5884]},
        "nlp_solve_s": 118.28, "qp_solve_s": {"mean": 1.6470, "std": 0.3636, "max": 1.8806},
        "rw_peak_reduction_pct": 80.31,
    },
    "lightweight": {
        "dv_lp_m_s": 3.4254, "dv_nlp_m_s": 3.1102,
        "dv_mpc_m_s": {"mean": 3.1481, "std": 0.0266},
        "terminal_position_error_m": {"mean": 0.6962, "std": 0.2798},
        "terminal_velocity_error_m_s": {"mean": 0.011286, "std": 0.005897},
        "terminal_rate_error_deg_s": {"mean": 0.3138, "std": 0.1499},
        "terminal_euler_deg": {"mean": [94.658, 94.197, 89.313], "std": [5.5401, 2.5801,
                                                                        1.8416]},
        "nlp_solve_s": 68.930, "qp_solve_s": {"mean": 1.1158, "std": 0.1791, "max": 2.0403},
        "rw_peak_momentum_nms": {"lp_converted": 5.6927, "nlp": 1.0},
    },
}
"""Published values (thesis Sec. 3.5.2-3.5.3, notes ch. 3 Sec. 13)."""

_WORKER: dict[str, Any] = {}


def rendezvous_mc_task(case: dict[str, Any]) -> dict[str, Any]:
    """One realization (module-level: the campaign's task); the MPC is built once per process."""
    from proxops.control.flatness.mpc import FlatnessMpc
    from proxops.control.flatness.warm_start import Plan
    from proxops.scenarios.rendezvous.mission import run_closed_loop

    key = json.dumps(to_jsonable(case["config"]), sort_keys=True)
    if _WORKER.get("key") != key:
        sc = scenario_from_dict(case["config"])
        _WORKER.update(key=key, scenario=sc, mpc=FlatnessMpc(sc.problem, sc.mpc))
    sc, mpc = _WORKER["scenario"], _WORKER["mpc"]
    plan = Plan(np.asarray(case["plan_dv"], float), np.asarray(case["plan_c"], float))
    r = run_closed_loop(sc.problem, plan, mpc, sc.mishaps, int(case["seed"]),
                        truth_rtol=sc.truth_rtol)
    keys = ("seed", "dv_mpc_m_s", "terminal_position_error_m", "terminal_velocity_error_m_s",
            "terminal_attitude_error_deg", "terminal_rate_error_deg_s", "los_violations",
            "los_max_depth_m", "los_violations_at_los_instants",
            "los_max_depth_at_los_instants_m", "los_violations_at_nodes",
            "los_max_depth_at_nodes_m", "qp_failures", "qp_recoveries", "qp_solve_median_s",
            "qp_solve_max_s",
            "terminal_attitude_vs_plan_deg", "terminal_plan_attitude_error_deg",
            "final_impulse_m_s", "attitude_error_after_tail_deg", "rate_error_after_tail_deg_s")
    out = {k: r[k] for k in keys}
    out["terminal_attitude_error_vector_deg"] = r["terminal_attitude_error_vector_deg"]
    out["attitude_error_after_tail_vector_deg"] = r["attitude_error_after_tail_vector_deg"]
    out["qp_times_s"] = r["qp_times_s"]
    out["dv_per_thruster_m_s"] = r["dv_per_thruster_m_s"]
    return out


def _thesis_table(name: str) -> dict[str, Any]:
    """The thesis's tables for a scenario named after a vehicle (``lightweight``,
    ``lightweight-std``, ``cargo-...``); empty for any other name."""
    for vehicle, table in THESIS_TABLES.items():
        if name == vehicle or name.startswith(vehicle + "-"):
            return table
    return {}


def _stats(v: np.ndarray) -> dict[str, float]:
    return {"mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if v.size > 1 else 0.0,
            "min": float(np.min(v)), "max": float(np.max(v))}


def study_summary(scenario: RendezvousScenario, plan_summary: dict[str, Any],
                  records: list[dict[str, Any]]) -> dict[str, Any]:
    """Tables 3.4-3.6 / 3.10-3.12 (measured) beside the thesis's values."""
    ok = [r["result"] for r in records if r["error"] is None]
    col = lambda k: np.array([r[k] for r in ok], float)  # noqa: E731
    qp = np.concatenate([np.asarray(r["qp_times_s"], float) for r in ok]) if ok else np.array(
        [np.nan])
    meas = {
        "runs": len(records), "failed_runs": len(records) - len(ok),
        "dv_lp_m_s": plan_summary["dv_lp_m_s"], "dv_nlp_m_s": plan_summary["dv_nlp_m_s"],
        "dv_mpc_m_s": _stats(col("dv_mpc_m_s")),
        "terminal_position_error_m": _stats(col("terminal_position_error_m")),
        "terminal_velocity_error_m_s": _stats(col("terminal_velocity_error_m_s")),
        "terminal_attitude_error_deg": _stats(col("terminal_attitude_error_deg")),
        "terminal_rate_error_deg_s": _stats(col("terminal_rate_error_deg_s")),
        # one interval after t_N on the last plan's tail (a reading of "terminal")
        "attitude_error_after_tail_deg": _stats(col("attitude_error_after_tail_deg")),
        "rate_error_after_tail_deg_s": _stats(col("rate_error_after_tail_deg_s")),
        "los_violations_total": int(col("los_violations").sum()),
        "los_runs_with_exit": int((col("los_violations") > 0).sum()),
        "los_max_depth_m": _stats(col("los_max_depth_m")),
        "los_runs_with_exit_at_los_instants": int(
            (col("los_violations_at_los_instants") > 0).sum()),
        "los_max_depth_at_los_instants_m": _stats(col("los_max_depth_at_los_instants_m")),
        "los_runs_with_exit_at_nodes": int((col("los_violations_at_nodes") > 0).sum()),
        "los_max_depth_at_nodes_m": _stats(col("los_max_depth_at_nodes_m")),
        "qp_failures_total": int(col("qp_failures").sum()),
        "qp_recoveries_total": int(col("qp_recoveries").sum()),
        "nlp_solve_s": plan_summary["nlp_solve_s"],
        "qp_solve_s": _stats(qp),
        "rw_peak_momentum_nms": plan_summary["rw_peak_momentum_nms"],
        "rw_peak_reduction_pct": plan_summary["rw_peak_reduction_pct"],
    }
    return {"scenario": scenario.name, "measured": meas,
            "thesis": _thesis_table(scenario.name),
            "notes": ("terminal_attitude_error_deg is the rotation angle between the final and "
                      "the desired attitude; the thesis's Tables 3.4 / 3.10 print achieved "
                      "Euler angles whose convention cannot be reconstructed (notes ch. 3, "
                      "pitfall 14.1): their mean errors are ~[0.55, 1.50, 0.06] deg (cargo) "
                      "and ~[4.66, 4.20, -0.69] deg (lightweight).")}


def run_monte_carlo(scenario: RendezvousScenario, out_dir: str | Path, runs: int = 100,
                    workers: int | None = None, scheduler: Any = None, progress: bool = True,
                    seed0: int | None = None, plan=None, resume: bool = False
                    ) -> tuple[list[dict], dict]:
    """Plan once, run ``runs`` realizations, write the campaign, study summary and figures.

    ``resume`` continues the campaign in ``out_dir`` (:func:`proxops.campaign.run_campaign`;
    the plan is computed again and must be the same)."""
    from proxops.scenarios.rendezvous.run import plan_mission

    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InputError("runs", runs, "must be an integer >= 1")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # checked before the NLP, not after it
        raise InputError("workers", workers, "must be an integer >= 1")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = plan or plan_mission(scenario, quiet=not progress)
    ps = plan.summary(scenario.problem)
    s0 = scenario.seed if seed0 is None else int(seed0)
    cases = [{"seed": s0 + i, "config": scenario.to_dict(),
              "plan_dv": plan.nlp.plan.dv.tolist(), "plan_c": plan.nlp.plan.c.tolist()}
             for i in range(runs)]
    records = run_campaign(rendezvous_mc_task, cases, workers=workers, scheduler=scheduler,
                           progress=progress, description=f"rendezvous MC ({scenario.name})",
                           checkpoint_dir=out, resume=resume)
    for r in records:  # keep the campaign files small: the plan is in study_summary
        r["params"] = {"seed": r["params"]["seed"]}
    write_campaign(out, records, {"scenario": scenario.name, "plan": ps})
    study = study_summary(scenario, ps, records)
    atomic_write_text(out / "study_summary.json",
                      json.dumps(to_jsonable(study), indent=1) + "\n")
    _figures(study, records, out)
    return records, study


def _figures(study: dict, records: list[dict], out: Path) -> None:
    ok = [r["result"] for r in records if r["error"] is None]
    if not ok:
        return
    th = study["thesis"]
    fig, axes = new_figure(2, 2, size=(11, 7))
    items = (("dv_mpc_m_s", "MPC dV [m/s]"), ("terminal_position_error_m", "|drho(tf)| [m]"),
             ("terminal_velocity_error_m_s", "|drho_dot(tf)| [m/s]"),
             ("terminal_attitude_error_deg", "attitude error at tf [deg]"))
    for ax, (k, lab) in zip(np.ravel(axes), items, strict=True):
        ax.hist([r[k] for r in ok], bins=20, color="tab:blue", alpha=0.8)
        if isinstance(th.get(k), dict):
            ax.axvline(th[k]["mean"], color="tab:red", ls="--", label="thesis mean")
            ax.legend(fontsize=8)
        else:  # e.g. the attitude error: the thesis prints Euler angles instead (notes)
            ax.text(0.98, 0.95, "no thesis value of this quantity", transform=ax.transAxes,
                    ha="right", va="top", fontsize=8)
        ax.set_xlabel(lab)
        ax.set_ylabel("realizations")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Monte Carlo, {study['scenario']}: {len(ok)} realizations")
    (out / "figures").mkdir(exist_ok=True)
    save_figure(fig, out / "figures" / "mc_distributions.png")
