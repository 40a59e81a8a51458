"""Run the IBS deorbit mission into a results folder (the ``proxops run ibs-deorbit`` command).

A run folder holds ``config.toml`` (the resolved scenario), ``summary.json``,
``timeseries.parquet`` (one row per control instant), ``figures/`` (the paper's Figs. 11-15),
``report.html`` and ``checkpoints/``. Checkpoints are written every ``checkpoint_days`` of
simulated time, on Ctrl-C, on a failure and when the run stops (time limit included);
``resume`` continues from the latest one and gives the same numbers as an uninterrupted run,
with ``wall_s`` accumulated over every part. ``summary.json`` is written last. A new run
refuses a folder that already holds files unless ``overwrite`` (:meth:`RunFolder.new`).
"""

from __future__ import annotations

import resource
import sys
import time
import traceback
from pathlib import Path
from typing import Any

from proxops.astro.constants import DAY
from proxops.report.html import build_report
from proxops.scenarios.ibs_deorbit.certificate import write_certificate
from proxops.scenarios.ibs_deorbit.config import IbsScenario, scenario_from_dict
from proxops.scenarios.ibs_deorbit.figures import captioned, mission_figures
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
    def wall() -> float:
        return wall_before + time.perf_counter() - wall_start

    def save() -> None:
        mission.counters.wall_s = wall()  # carried by the checkpoint: resumed runs add to it
        mission.save(ckpt_path)

    with Progress(total, description="ibs-deorbit", quiet=quiet,
                  fields={"alt": "alt {:.1f} km"}) as bar:
        try:
            while not mission.done():
                mission.step()
                if mission.t >= next_ckpt:
                    save()
                    next_ckpt += ckpt_every
                if mission.counters.steps % 30 == 0:
                    bar.update(mission.t, alt=mission.mean_altitude_km)
                if bar.stop_requested:
                    mission.status = "interrupted"
                    break
        except Exception as exc:  # keep what was computed, and say why it stopped
            mission.status = "failed"
            error = f"{type(exc).__name__}: {exc}"
            (folder.path / "error.txt").write_text(traceback.format_exc())
        bar.update(mission.t, alt=mission.mean_altitude_km)
    if mission.status == "running":
        mission.status = "time-limit"
    # always checkpoint where the run stopped: a resume (e.g. with a longer --days) continues
    # from here, with this run's configuration (issue 9: a time-limited run left none)
    save()
    # the wall time the checkpoint carries, so that a resumed run's total (checkpoint + its own
    # part) always exceeds this one's (the final save's own time is not counted)
    summary = mission.summary(mission.counters.wall_s)
    summary["error"] = error
    # peak resident memory of this process (Linux reports ru_maxrss in KiB)
    summary["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return summary


#: report units of the summary entries whose key suffix misleads (``_min`` = minimum) or
#: that are 6-vectors of the virtual state x_V (order as in Fig. 12: radial, in-track,
#: out-of-plane positions, then the velocities)
_XV = "[r, t, n, v_r, v_t, v_n]"
REPORT_UNITS = {"w_margin_min": "", "nav_error_max_m_m_per_min": f"m, m/min {_XV}",
                "w_usage_max": f"fraction of W {_XV}",
                "w_truth_usage_max": f"fraction of W {_XV}",
                "nav_error_usage_max": f"fraction of the bound {_XV}"}


def _write_outputs(mission: IbsMission, folder: RunFolder, summary: dict[str, Any]) -> None:
    """Time series, figures, report, then the summary (last), a first Ctrl-C held meanwhile."""
    figs: list[Any] = []

    def figures() -> None:
        ts = mission.recorder.as_dict(copy=False)
        figs.extend(captioned(mission_figures(ts, folder.figures_dir,
                                              mission.tuning.design.X)))

    def report() -> None:
        table = [{"tuning": r["index"], "t_days": r["t_days"], "mean_altitude_km":
                  r["mean_altitude_km"], "chaser_mass_kg": r["chaser_mass_kg"],
                  "synthesis_s": r["synthesis_s"], "omega_a_rows": r["omega_a_rows"],
                  "no_fire_on_time_s": r["no_fire_on_time_s"]} for r in summary["retunes"]]
        flat = {k: v for k, v in summary.items() if k != "retunes"}
        build_report(folder.path, "IBS deorbit of a Zenit-2 second stage", flat, figures=figs,
                     sections=[("Scenario", f"Scenario `{mission.scenario.name}`; resolved "
                                "configuration in config.toml.")],
                     tables=[("Controller tunings", table)] if table else None,
                     units=REPORT_UNITS)

    # a Ctrl-C held during the writes changes nothing: the run had already stopped
    # issue 10: one certificate entry per synthesis
    folder.write_outputs(summary, [lambda: write_certificate(folder.path, mission.certificates),
                                   lambda: folder.write_timeseries(mission.recorder), figures,
                                   report], required_keys=REQUIRED_SUMMARY_KEYS)


def _note(quiet: bool, text: str) -> None:
    """One progress line on stderr (the stages around the progress bar), unless ``quiet``."""
    if not quiet:
        print(f"ibs-deorbit: {text}", file=sys.stderr, flush=True)


def run_mission(scenario: IbsScenario, out_dir: str | Path, *, quiet: bool = False,
                overwrite: bool = False) -> tuple[RunFolder, dict[str, Any]]:
    """Run a scenario from its initial state into ``out_dir``; returns (folder, summary).

    ``out_dir`` must not hold files unless ``overwrite`` (then they are removed first)."""
    folder = RunFolder.new(out_dir, overwrite=overwrite, resume=True)
    folder.write_config(scenario.to_dict())
    wall = time.perf_counter()
    _note(quiet, "synthesizing the controller (sets, W, Omega_a; ~10-30 s)")
    mission = IbsMission(scenario)
    summary = _loop(mission, folder, quiet=quiet, wall_start=wall, wall_before=0.0)
    _note(quiet, "writing the time series, figures and report")
    _write_outputs(mission, folder, summary)
    return folder, summary


def resume_mission(run_dir: str | Path, *, quiet: bool = False,
                   max_days: float | None = None) -> tuple[RunFolder, dict[str, Any]]:
    """Continue the run in ``run_dir`` from its checkpoint (optionally to a new max_days)."""
    if not Path(run_dir).is_dir():
        raise InputError("resume", str(run_dir), "must be the folder of an earlier run")
    folder = RunFolder(run_dir, create=False)
    ckpt = folder.checkpoints_dir / CHECKPOINT_NAME
    if not ckpt.exists():
        raise InputError("resume", str(run_dir), "holds no checkpoint to resume from")
    scenario = scenario_from_dict(folder.read_config())
    if max_days is not None:
        # max_days is run control (it does not change the trajectory): the checkpoint of the
        # same configuration with another time limit continues it (IbsMission.load)
        scenario = scenario.replace_simulation(max_days=float(max_days))
    _note(quiet, f"loading the checkpoint of {run_dir}")
    mission = IbsMission.load(ckpt, scenario)
    if mission.status == "deorbited":
        raise InputError("resume", str(run_dir), "holds a finished run (deorbited): "
                         "nothing to continue")
    if mission.status in ("interrupted", "failed", "time-limit"):
        mission.status = "running"
    folder.write_config(scenario.to_dict())
    # the wall time of every earlier part (older checkpoints lack it: propagation + control)
    c = mission.counters
    wall_before = float(getattr(c, "wall_s", 0.0) or (c.wall_propagation_s
                                                     + c.wall_controller_s))
    summary = _loop(mission, folder, quiet=quiet, wall_start=time.perf_counter(),
                    wall_before=wall_before)
    _note(quiet, "writing the time series, figures and report")
    _write_outputs(mission, folder, summary)
    return folder, summary
