"""Run one NRHO rendezvous realization into a results folder (``proxops run nrho``).

The folder holds ``config.toml`` (resolved scenario), ``summary.json`` (keys
:data:`REQUIRED_SUMMARY_KEYS` and more), ``timeseries.parquet`` (the fine-grid LVLH truth
trajectory ``t``, ``x[6]`` and the LOS margin), ``figures/`` (trajectory = Figs. 4.5-4.6 /
4.9, impulses = Fig. 4.7, disturbance estimate = Fig. 4.8, LOS margin) and ``report.html``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from proxops.report.html import build_report
from proxops.scenarios.nrho.config import NrhoScenario
from proxops.scenarios.nrho.figures import (
    accel_figure,
    disturbance_figure,
    impulses_figure,
    los_margin_figure,
    trajectory_figure,
)
from proxops.scenarios.nrho.mission import model, simulate
from proxops.sim.progress import Progress
from proxops.sim.results import RunFolder

__all__ = ["REQUIRED_SUMMARY_KEYS", "run_nrho"]

REQUIRED_SUMMARY_KEYS = ("los_satisfied", "los_violations", "dv_l1_m_s",
                         "terminal_position_error_m", "qp_infeasible", "qp_solve_median_s",
                         "stm_s")


def run_nrho(scenario: NrhoScenario, out_dir: str | Path, controller: str = "robust",
             seed: int | None = None, quiet: bool = False) -> tuple[RunFolder, dict[str, Any]]:
    """One realization of ``scenario`` with ``controller`` into ``out_dir``."""
    w0 = time.perf_counter()
    folder = RunFolder(out_dir)
    folder.write_config(scenario.to_dict())
    if not quiet:
        print("nrho: orbit, STM table and QP workspaces ...", flush=True)
    m = model(scenario)
    seed = scenario.simulation.seed if seed is None else int(seed)
    n = scenario.controller.n_intervals
    # progress over the control nodes, on stderr (a bar on a terminal, plain lines in a log);
    # Ctrl-C keeps its usual meaning (handle_sigint=False): the loop has no stop point
    with Progress(n, description=f"nrho {controller}", unit="nodes", scale=1.0, quiet=quiet,
                  handle_sigint=False) as prog:
        run = simulate(scenario, controller, seed, progress=prog.update)
        prog.update(n)
    summary: dict[str, Any] = {
        "scenario": scenario.name, "actuation": scenario.actuation, "seed": seed,
        **run.metrics,
        "stm_s": m.stm_s, "qp_prepare_s": m.prepare_s,
        "orbit_period_days": m.orbit.period_days,
        "orbit_stability_index": m.orbit.stability_index,
        "wall_s": time.perf_counter() - w0,
    }
    def outputs() -> None:
        n = len(run.los_margin)
        folder.write_timeseries({"t": run.t[:n], "x": run.x[:n], "los_margin": run.los_margin},
                                units={"t": "s", "x": "m, m/s (LVLH)", "los_margin": "m"})
        cone = scenario.cone
        figs = [
            (trajectory_figure([run], cone, folder.figure_path("fig4_05_06_trajectory"),
                               f"{controller} MPC, seed {seed}"),
             "Trajectory in the LVLH frame, x-z and x-y projections, with the LOS cone "
             + ("(thesis Figs. 4.5-4.6 robust, 4.9 non-robust)"
                if scenario.actuation == "impulsive" else
                "(thesis Figs. 4.11-4.12 robust, 4.15 non-robust)")),
            ((impulses_figure(run, folder.figure_path("fig4_07_impulses")),
              "Commanded (bars) and applied (dots, with mishaps) impulses (thesis Fig. 4.7)")
             if scenario.actuation == "impulsive" else
             (accel_figure(run, folder.figure_path("fig4_13_acceleration")),
              "Commanded B-spline acceleration (thesis Fig. 4.13)")),
            (disturbance_figure(run, folder.figure_path("fig4_08_disturbance")),
             "Estimated velocity disturbance, mean and 1 sigma (thesis Fig. "
             f"{'4.8' if scenario.actuation == 'impulsive' else '4.14'}; zero for the "
             "non-robust controller, which does not estimate)"),
            (los_margin_figure([run], folder.figure_path("los_margin")),
             "Smallest margin to the five LOS planes on the 10 s truth grid"),
        ]
        c = scenario.controller
        text = (f"Scenario `{scenario.name}` ({scenario.actuation}), thesis Sec. 4.5: target on "
                f"the {m.orbit.period_days:.3f} d L2 southern NRHO (kappa = "
                f"{m.orbit.stability_index:.4f}) starting at {scenario.orbit.start}; N = "
                f"{c.n_intervals}, dt = {c.dt_s:g} s, n_LOS = {c.n_los}, p = {c.p:g}, tightening "
                f"`{c.tightening}`, QP on {c.backend}. Truth: "
                f"{'elliptic primaries' if scenario.truth.elliptic else 'CRTBP'} nonlinear "
                "relative motion with the mishaps of Table 4.2. Resolved configuration in "
                "config.toml.")
        build_report(folder.path, f"NRHO rendezvous, {controller} MPC", summary, figures=figs,
                     sections=[("Scenario", text)])

    # outputs first, summary.json last (the run-folder rule of proxops.sim.results)
    folder.write_outputs(summary, [outputs], required_keys=REQUIRED_SUMMARY_KEYS)
    if not quiet:
        mm = run.metrics
        cost = (f"mean u'u = {mm['control_effort_um2_s4']:.1f} (um/s^2)^2"
                if scenario.actuation == "continuous" else
                f"sum|dV|_1 = {mm['dv_l1_m_s']:.4f} m/s")
        print(f"nrho: LOS {'satisfied' if mm['los_satisfied'] else 'VIOLATED'}, {cost}; "
              f"results in {folder.path}", flush=True)
    _ = np
    return folder, summary
