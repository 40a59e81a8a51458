"""Run the IBS deorbit mission into a results folder (the ``proxops run ibs-deorbit`` command).

A run folder holds ``config.toml`` (the resolved scenario), ``summary.json``,
``timeseries.parquet`` (one row per control instant), ``figures/`` (the paper's Figs. 11-15),
``report.html`` and ``checkpoints/``. Checkpoints are written every ``checkpoint_days`` of
simulated time (and on Ctrl-C or on a failure); ``resume`` continues from the latest one and
gives the same numbers as an uninterrupted run.
"""

from __future__ import annotations

import resource
import time
import traceback
from pathlib import Path
from typing import Any

from proxops.astro.constants import DAY
from proxops.report.html import build_report
from proxops.scenarios.ibs_deorbit.certificate import write_certificate
from proxops.scenarios.ibs_deorbit.config import IbsScenario, scenario_from_dict
from proxops.scenarios.ibs_deorbit.figures import mission_figures
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.sim.progress import Progress
from proxops.sim.results import RunFolder
from proxops.validation import InputError

__all__ = ["REQUIRED_SUMMARY_KEYS", "resume_mission", "run_mission"]

REQUIRED_SUMMARY_KEYS = (
    "deorbit_days", "final_altitude_km", "fuel_kg", "control_instants",
    "control_instants_outside_X", "qp_fallbacks", "cg_firings", "max_target_rate_deg_s",
    "wall_s",
)
CHECKPOINT_NAME = "mission.ckpt"


def _loop(mission: IbsMission, folder: RunFolder, *, quiet: bool, wall_start: float,
          wall_before: float) -> dict[str, Any]:
    sim = mission.scenario.simulation
    total = sim.max_days * DAY
    ckpt_every = sim.checkpoint_days * DAY
    next_ckpt = (mission.t // ckpt_every + 1) * ckpt_every if ckpt_every > 0 else float("inf")
    ckpt_path = folder.checkpoints_dir / CHECKPOINT_NAME
    error = None
    with Progress(total, description="ibs-deorbit", quiet=quiet,
                  fields={"alt": "alt {:.1f} km", "speed": "{:.2f} sim-d/s"}) as bar:
        try:
            while not mission.done():
                mission.step()
                if mission.t >= next_ckpt:
                    mission.save(ckpt_path)
                    next_ckpt += ckpt_every
                if mission.counters.steps % 30 == 0:
                    elapsed = time.perf_counter() - wall_start
                    bar.update(mission.t, alt=mission.mean_altitude_km,
                               speed=mission.t / DAY / max(elapsed + wall_before, 1e-9))
                if bar.stop_requested:
                    mission.status = "interrupted"
                    break
        except Exception as exc:  # keep what was computed, and say why it stopped
            mission.status = "failed"
            error = f"{type(exc).__name__}: {exc}"
            (folder.path / "error.txt").write_text(traceback.format_exc())
        bar.update(mission.t, alt=mission.mean_altitude_km)
    if mission.status in ("interrupted", "failed"):
        mission.save(ckpt_path)
    elif mission.status == "running":
        mission.status = "time-limit"
    summary = mission.summary(wall_before + time.perf_counter() - wall_start)
    summary["error"] = error
    # peak resident memory of this process (Linux reports ru_maxrss in KiB)
    summary["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return summary


def _write_outputs(mission: IbsMission, folder: RunFolder, summary: dict[str, Any]) -> None:
    folder.write_summary(summary, required_keys=REQUIRED_SUMMARY_KEYS)
    write_certificate(folder.path, mission.certificates)  # issue 10: one entry per synthesis
    folder.write_timeseries(mission.recorder)
    ts = mission.recorder.as_dict(copy=False)
    figs = mission_figures(ts, folder.figures_dir, mission.tuning.design.X)
    table = [{"tuning": r["index"], "t_days": r["t_days"], "mean_altitude_km":
              r["mean_altitude_km"], "chaser_mass_kg": r["chaser_mass_kg"],
              "synthesis_s": r["synthesis_s"], "omega_a_rows": r["omega_a_rows"],
              "no_fire_on_time_s": r["no_fire_on_time_s"]} for r in summary["retunes"]]
    flat = {k: v for k, v in summary.items() if k != "retunes"}
    build_report(folder.path, "IBS deorbit of a Zenit-2 second stage", flat, figures=figs,
                 sections=[("Scenario", f"Scenario `{mission.scenario.name}`; resolved "
                            "configuration in config.toml.")],
                 tables=[("Controller tunings", table)] if table else None)


def run_mission(scenario: IbsScenario, out_dir: str | Path, *, quiet: bool = False
                ) -> tuple[RunFolder, dict[str, Any]]:
    """Run a scenario from its initial state into ``out_dir``; returns (folder, summary)."""
    folder = RunFolder(out_dir)
    if (folder.checkpoints_dir / CHECKPOINT_NAME).exists():
        raise InputError("out", str(out_dir), "already holds a run with a checkpoint: "
                         "use --resume to continue it, or choose another folder")
    folder.write_config(scenario.to_dict())
    wall = time.perf_counter()
    mission = IbsMission(scenario)
    summary = _loop(mission, folder, quiet=quiet, wall_start=wall, wall_before=0.0)
    _write_outputs(mission, folder, summary)
    return folder, summary


def resume_mission(run_dir: str | Path, *, quiet: bool = False,
                   max_days: float | None = None) -> tuple[RunFolder, dict[str, Any]]:
    """Continue the run in ``run_dir`` from its checkpoint (optionally to a new max_days)."""
    folder = RunFolder(run_dir, create=False)
    ckpt = folder.checkpoints_dir / CHECKPOINT_NAME
    if not ckpt.exists():
        raise InputError("resume", str(run_dir), "holds no checkpoint to resume from")
    scenario = scenario_from_dict(folder.read_config())
    mission = IbsMission.load(ckpt, scenario)
    if max_days is not None:
        scenario = scenario.replace_simulation(max_days=float(max_days))
        folder.write_config(scenario.to_dict())
        mission.scenario = scenario
    if mission.status in ("interrupted", "failed", "time-limit"):
        mission.status = "running"
    wall_before = float(mission.counters.wall_propagation_s + mission.counters.wall_controller_s)
    summary = _loop(mission, folder, quiet=quiet, wall_start=time.perf_counter(),
                    wall_before=wall_before)
    _write_outputs(mission, folder, summary)
    return folder, summary
