"""Run one hovering experiment into a results folder (intended command ``proxops run hovering``).

The command ``proxops run hovering`` (:mod:`proxops.cli.hovering`)::

    proxops run hovering [--config FILE] [--preset thesis|quick]
                         [--controller event|event-reactive|global|global-30] [--e0 E]
                         [--out DIR] [--overwrite] [--quiet]
        -> scenario = load_scenario(config, preset, controller=..., e0=...)
           run_hovering(scenario, out_dir, quiet=quiet, overwrite=overwrite)

The folder holds ``config.toml`` (resolved scenario), ``summary.json`` (keys
:data:`REQUIRED_SUMMARY_KEYS` and more), ``timeseries.parquet`` (one row per 1 deg sample of
the approach and hovering phases: ``phase`` 0/1, ``t``, ``nu``, ``x[6]``, ``dv[3]``,
``in_box``, osculating ``a``/``e``, proximity indicators ``G_xz``, ``G_y``, ``L_xz``, ``L_y``),
``figures/`` (trajectory = Figs. 5.8-5.11 style, indicators = Figs. 5.12-5.13 style, position
vs time) and ``report.html``; ``summary.json`` is written last. A folder that already holds
files is refused unless ``overwrite`` (:meth:`RunFolder.new`).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from proxops.report.figures import new_figure, save_figure
from proxops.report.html import build_report
from proxops.scenarios.hovering.config import HoverScenario
from proxops.scenarios.hovering.figures import indicator_figure, indicators, trajectory_figure
from proxops.scenarios.hovering.mission import approach, box_and_limits, build_truth, hover
from proxops.sim.progress import Progress
from proxops.sim.recorder import Recorder
from proxops.sim.results import RunFolder

__all__ = ["REQUIRED_SUMMARY_KEYS", "run_hovering"]

REQUIRED_SUMMARY_KEYS = ("time_in_box_pct", "impulses_executed", "impulses_computed",
                         "fuel_m_s", "global_calls", "controller_cpu_s", "wall_s")


def _series(rec: Recorder, phase: int, run: Any, a: np.ndarray, e: np.ndarray, t_off: float,
            box: Any, ind: dict[str, np.ndarray] | None) -> None:
    dvs = np.zeros((len(run.t), 3))
    if len(run.t):
        for imp in run.impulses:
            k = min(int(np.searchsorted(run.t, imp[0] - 1e-6)), len(run.t) - 1)
            dvs[k] += imp[2]
    for k in range(len(run.t)):
        rec.append(phase=phase, t=float(run.t[k] + t_off), nu=float(run.nu[k]),
                   x=np.asarray(run.states[k], float), dv=dvs[k],
                   in_box=bool(box.contains(run.states[k][:3])), a=float(a[k]),
                   e=float(e[k]), **{n: float(ind[n][k]) if ind else np.nan
                                     for n in ("G_xz", "G_y", "L_xz", "L_y")})


def run_hovering(scenario: HoverScenario, out_dir: str | Path, quiet: bool = False, *,
                 overwrite: bool = False) -> tuple[RunFolder, dict[str, Any]]:
    """Approach + hovering phase of ``scenario`` into ``out_dir``; returns (folder, summary).

    ``out_dir`` must not hold files unless ``overwrite`` (then they are removed first)."""
    w0 = time.perf_counter()
    folder = RunFolder.new(out_dir, overwrite=overwrite)
    folder.write_config(scenario.to_dict())
    truth, orbit0, _ = build_truth(scenario)
    box, lim = box_and_limits(scenario)
    kind = scenario.controller.kind
    if not quiet:
        print(f"hovering: approach by the global controller (e0 = {scenario.parameters.e0:g})",
              flush=True)
    sim = scenario.simulation
    # progress over simulated orbits, on stderr (a bar on a terminal, plain lines in a log);
    # Ctrl-C keeps its usual meaning (handle_sigint=False): the loops have no stop point
    with Progress(sim.approach_max_orbits * orbit0.period, description="hovering approach",
                  unit="orbits", scale=1.0 / orbit0.period, quiet=quiet,
                  handle_sigint=False) as prog:
        ap = approach(scenario, truth, progress=prog.update)
        prog.update(ap.t)
        prog.finish()  # in S_D (or at its longest duration): the approach is done
    if not quiet:
        print(f"hovering: {'acquired S_D' if ap.acquired else 'NOT acquired'} after "
              f"{ap.t / orbit0.period:.2f} orbits; {scenario.simulation.hover_orbits:g} orbits "
              f"with '{kind}'", flush=True)
    period0 = truth.leader_orbit(ap.y)[0].period
    with Progress(sim.hover_orbits * period0, description="hovering", unit="orbits",
                  scale=1.0 / period0, quiet=quiet, handle_sigint=False) as prog:
        h = hover(scenario, ap, kind, truth, progress=prog.update)
        prog.update(h.run.t_final)
        prog.finish()
    run = h.run
    mu = truth.params.mu
    ind = indicators(run.t, run.nu, run.states, h.a, h.e, mu, box, lim)
    period = float(np.mean([2 * np.pi * np.sqrt(a**3 / mu) for a in h.a[:1]]))
    summary: dict[str, Any] = {
        "scenario": scenario.name, "e0": scenario.parameters.e0,
        **h.metrics,
        "approach_acquired": ap.acquired, "approach_orbits": ap.t / orbit0.period,
        "approach_impulses": ap.run.n_impulses, "approach_fuel_m_s": ap.run.fuel_l1,
        "hover_orbits": scenario.simulation.hover_orbits,
        "leader_period_s": period,
        "wall_s": time.perf_counter() - w0,
    }
    rec = Recorder(4096, units={"t": "s", "nu": "rad", "x": "m, m/s", "dv": "m/s", "a": "m",
                                "G_xz": "m^2", "G_y": "m^2", "L_xz": "rad", "L_y": "rad"})
    _series(rec, 0, ap.run, ap.a, ap.e, 0.0, box, None)
    _series(rec, 1, run, h.a, h.e, ap.t, box, ind)
    e0 = scenario.parameters.e0
    figs: list[Any] = []

    def figures() -> None:
        figs.extend([
            (trajectory_figure(run.t, run.states, run.impulses, box, e0,
                               folder.figure_path("fig5_08_11_trajectory")),
             "Hovering trajectory (thesis Figs. 5.8-5.11 show e0 = 0, 0.2, 0.4, 0.6)"),
            (indicator_figure(run.t, ind, run.impulses, period, e0,
                              folder.figure_path("fig5_12_13_indicators")),
             "Proximity indicators and impulses (thesis Figs. 5.12-5.13: e0 = 0 and 0.6)"),
            (_position_figure(ap, h, box, folder.figure_path("position_vs_time")),
             "Relative position over the approach (grey) and the hovering phase"),
        ])

    def report() -> None:
        build_report(folder.path, f"Hovering phase, controller '{kind}', e0 = {e0:g}", summary,
                     figures=figs,
                     sections=[("Scenario", f"Scenario `{scenario.name}` (thesis Sec. 5.6.1); "
                                "resolved configuration in config.toml. Approach by the global "
                                "stable controller (Algorithm 7, tau_I = "
                                f"{scenario.controller.approach_tau_i_deg:g} deg) until d is in "
                                "S_D, then the hovering phase on the J2 + drag truth. Metrics "
                                "are for the hovering phase only.")])

    folder.write_outputs(summary, [lambda: folder.write_timeseries(rec), figures, report],
                         required_keys=REQUIRED_SUMMARY_KEYS)
    if not quiet:
        print(f"hovering: {summary['time_in_box_pct']:.2f} % in the box, "
              f"{summary['impulses_executed']} impulses, {100 * summary['fuel_m_s']:.2f} cm/s; "
              f"results in {folder.path}", flush=True)
    return folder, summary


def _position_figure(ap: Any, h: Any, box: Any, path: Path) -> Path:
    fig, axes = new_figure(3, 1, size=(10, 7), sharex=True)
    b = box.bounds
    for k, ax in enumerate(axes):
        ax.plot(ap.run.t / 3600.0, ap.run.states[:, k], color="0.6", label="approach")
        ax.plot((h.run.t + ap.t) / 3600.0, h.run.states[:, k], label="hovering")
        ax.axhline(b[2 * k], color="k", ls="--", lw=0.7)
        ax.axhline(b[2 * k + 1], color="k", ls="--", lw=0.7)
        ax.set_ylabel("xyz"[k] + " [m]")
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time [h]")
    return save_figure(fig, path)
