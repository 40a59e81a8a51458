"""Region-of-attraction sweep of the IBS controller (the paper's Fig. 16).

The chaser starts at points of a circle of radius 1.5 m around its station, in the CLVLH XY
plane (radial / in-track) or YZ plane (in-track / out-of-plane), with zero relative velocity,
and the closed loop runs for one orbit. Many starting points lie outside the state polytope X:
the MPC asks only x(1) to be inside (constraint (68) starts at i = 1), and when even that is
infeasible the recursive-feasibility candidate / terminal law is applied (counted as
fallbacks). A case has *converged* when the state is inside X at every control instant of
the second half of the orbit and the last QP was feasible; it is *feasible from the start*
when no QP was ever infeasible. The paper's controller has no fallback, so its non-converged
points (the farthest from X, "since the controller enforces that in just one iteration the
relative state must be within that polytope") correspond to our cases that need one.

Cases run through :func:`proxops.campaign.run_campaign` (local processes, or a Dask cluster
with ``scheduler``); each worker process synthesizes the controller once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from proxops.astro.constants import DAY, MU_EARTH
from proxops.campaign import run_campaign
from proxops.scenarios.ibs_deorbit.config import IbsScenario, scenario_from_dict
from proxops.sim.results import output_dir
from proxops.validation import InputError, require_positive

__all__ = ["roa_cases", "roa_figure", "roa_task", "run_roa_sweep"]

_TUNING_CACHE: dict[str, Any] = {}


def roa_cases(scenario: IbsScenario, n_points: int = 12, radius: float = 1.5,
              orbits: float = 1.0) -> list[dict[str, Any]]:
    """One case per starting point: ``plane`` ("XY" or "YZ"), angle, offset of the chaser."""
    if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < 1:
        raise InputError("n_points", n_points, "must be an integer >= 1")
    require_positive("radius", radius)
    require_positive("orbits", orbits)
    cfg = scenario.to_dict()
    p = scenario.parameters
    a = float(np.linalg.norm(p.r_t0_eci))
    period = 2.0 * np.pi * np.sqrt(a**3 / MU_EARTH)
    cases = []
    for plane, axes in (("XY", (0, 1)), ("YZ", (1, 2))):
        for k in range(n_points):
            ang = 2.0 * np.pi * k / n_points
            dx = np.zeros(3)
            dx[axes[0]], dx[axes[1]] = radius * np.cos(ang), radius * np.sin(ang)
            cases.append({"plane": plane, "angle_deg": float(np.degrees(ang)),
                          "offset": dx.tolist(), "days": orbits * period / DAY,
                          "config": cfg})
    return cases


def roa_task(case: dict[str, Any]) -> dict[str, Any]:
    """Run one starting point (module-level, picklable: the campaign's task)."""
    from proxops.scenarios.ibs_deorbit.mission import IbsMission

    base = scenario_from_dict(case["config"])
    p = base.parameters
    # the virtual state x = r_ref - r_T^C grows with the chaser's displacement: moving the
    # chaser by dx in TLVLH starts the loop at x ~ dx (frames aligned to 2e-6 rad at 12 m)
    start = tuple(np.asarray(p.r_c0_tlvlh) + np.asarray(case["offset"]))
    scenario = scenario_from_dict(
        {"parameters": {**case["config"]["parameters"], "r_c0_tlvlh": list(start)},
         "simulation": {**case["config"]["simulation"], "max_days": case["days"],
                        "checkpoint_days": 0.0}})
    key = repr(sorted(case["config"]["parameters"].items()))
    if key not in _TUNING_CACHE:  # tune once per process, at the nominal initial state
        _TUNING_CACHE[key] = IbsMission(base).tuning
    mission = IbsMission(scenario, tuning=_TUNING_CACHE[key])
    steps = 0
    while not mission.done():
        mission.step()
        steps += 1
    ts = mission.recorder.as_dict()
    in_x = ts["in_x"]
    half = len(in_x) // 2
    converged = bool(in_x[half:].all() and not ts["fallback"][-1])
    return {"converged": converged, "feasible_from_start": mission.counters.qp_fallbacks == 0,
            "steps": steps, "fallbacks": mission.counters.qp_fallbacks,
            "outside_x": mission.counters.outside_x, "x": ts["x"][:, :3].tolist(),
            "x0": ts["x"][0, :3].tolist()}


def roa_figure(records: list[dict[str, Any]], X: Any, path: str | Path,
               orbits: float = 1.0) -> Path:
    """Fig. 16: trajectories from the two circles, green if converged, red if not.

    ``orbits`` is the simulated length of each case, named in the title."""
    from proxops.report.figures import new_figure, save_figure

    fig, axes = new_figure(1, 2, size=(12, 5.5))
    for ax, plane, (i, j), labels in ((axes[0], "XY", (1, 0), ("in-track y", "radial x")),
                                      (axes[1], "YZ", (1, 2), ("in-track y", "out-of-plane z"))):
        # the position polytope's section in the plane (other coordinates zero)
        grid = np.linspace(-2.5, 6.0, 341)
        gx, gy = np.meshgrid(grid, np.linspace(-2.2, 2.2, 177))
        pts = np.zeros((gx.size, 6))
        pts[:, i], pts[:, j] = gx.ravel(), gy.ravel()
        inside = X.contains(pts).reshape(gx.shape)
        ax.contourf(gx, gy, inside.astype(float), levels=[0.5, 1.5], colors=["tab:red"],
                    alpha=0.2)
        for rec in records:
            if rec["params"]["plane"] != plane or rec["error"] is not None:
                continue
            x = np.asarray(rec["result"]["x"])
            res = rec["result"]
            color = ("tab:red" if not res["converged"] else
                     "tab:green" if res["feasible_from_start"] else "tab:orange")
            ax.plot(x[:, i], x[:, j], "-", color=color, lw=0.8)
            ax.plot(x[:, i], x[:, j], "*", color=color, ms=3)
            ax.plot(x[0, i], x[0, j], "o", color=color, ms=5)
        ax.set_xlabel(f"x_V {labels[0]} [m]")
        ax.set_ylabel(f"x_V {labels[1]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"start on a 1.5 m circle in the CLVLH {plane} plane")
    length = "one orbit" if orbits == 1.0 else f"{orbits:g} orbits"
    fig.suptitle(f"Fig. 16: {length} from 1.5 m offsets. Green: converged, every QP feasible; "
                 "orange: converged after an infeasible first QP (fallback); red: not "
                 "converged. Stars: control instants; shaded: X", fontsize=10)
    return save_figure(fig, path)


def run_roa_sweep(scenario: IbsScenario, out_dir: str | Path, *, n_points: int = 12,
                  orbits: float = 1.0, workers: int | None = None, scheduler: Any = None,
                  progress: bool = True, overwrite: bool = False, resume: bool = False
                  ) -> tuple[list[dict[str, Any]], Path]:
    """Run the sweep, write ``campaign.parquet``/``campaign.json`` and ``fig16_roa.png``.

    ``out_dir`` must not hold files unless ``overwrite``; it is created once the cases are
    valid and removed again if the sweep fails before writing anything. ``resume`` continues
    the campaign in ``out_dir`` (:func:`proxops.campaign.run_campaign`)."""
    cases = roa_cases(scenario, n_points=n_points, orbits=orbits)
    with output_dir(out_dir, overwrite=overwrite, resume=resume) as out:
        records = run_campaign(roa_task, cases, workers=workers, scheduler=scheduler,
                               out_dir=None, progress=progress, description="ibs-roa",
                               checkpoint_dir=out, resume=resume)
        return records, _write_roa(scenario, out, records, n_points, orbits)


def _write_roa(scenario: IbsScenario, out: Path, records: list[dict[str, Any]], n_points: int,
               orbits: float) -> Path:
    from proxops.scenarios.ibs_deorbit.design import state_set

    slim = []
    for rec in records:
        r = dict(rec)
        r["params"] = {k: v for k, v in rec["params"].items() if k != "config"}
        r["result"] = {k: v for k, v in (rec["result"] or {}).items() if k != "x"}
        slim.append(r)
    from proxops.campaign import write_campaign

    fig = roa_figure(records, state_set(scenario.parameters), out / "fig16_roa.png",
                     orbits=orbits)
    write_campaign(out, slim, info={"scenario": scenario.name, "n_points": n_points,
                                    "orbits": orbits})
    return fig
