"""Benchmark of the hovering controllers (thesis Table 5.1 / 5.2; intended ``proxops bench
hovering --json``).

One run of the thesis scenario (Sec. 5.6.1) per leader eccentricity (default 0.004 and 0.6):
approach by the global controller, then 10 orbits of hovering with the nominal event-based
controller and, from the same state, with the periodic global stable controller (tau_I = 5 deg).
Reported per evaluation: the trigger rules (Algorithm 3, every 1 deg sample: membership of S_D,
indicators and the region-of-attraction check when outside), the single-impulse laws and the
global controller's SDP (D.5, cvxpy + Clarabel), as median / p99 / mean / max in seconds, with
the cumulated controller CPU over the hovering phase and the global / event-based ratio
(Table 5.2). Also the time of one region-of-attraction evaluation (eq. 5.62, n_nu = 100) for a
state outside S_D, the thesis's worst case.

Thesis (MATLAB, i7-8700): trigger 5.895 ms mean (sd 15.91, max 118.6 ms), in-plane law
0.0299 ms, out-of-plane 0.1314 ms; cumulated event-based 21.2 s, global 245.6 s (5 deg).
Target here: trigger median <= 0.5 ms.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["THESIS", "run"]

THESIS = {"trigger_mean_s": 5.895e-3, "trigger_std_s": 15.91e-3, "trigger_max_s": 118.6e-3,
          "in_plane_law_mean_s": 0.0299e-3, "out_of_plane_law_mean_s": 0.1314e-3,
          "event_cumulated_mean_s": 21.223, "global_5deg_cumulated_mean_s": 245.60,
          "global_30deg_cumulated_mean_s": 66.500, "cpu": "Intel i7-8700 3.2 GHz, MATLAB"}


def _stats(prefix: str, v: list[float] | np.ndarray) -> dict[str, float]:
    a = np.asarray(v, float)
    if a.size == 0:
        return {f"{prefix}_n": 0}
    return {f"{prefix}_n": int(a.size), f"{prefix}_median_s": float(np.median(a)),
            f"{prefix}_p99_s": float(np.percentile(a, 99)), f"{prefix}_mean_s": float(a.mean()),
            f"{prefix}_max_s": float(a.max())}


def run(e0s: tuple[float, ...] = (0.004, 0.6), hover_orbits: float = 10.0, *,
        note: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Time the controllers in closed loop; returns the JSON-ready result.

    ``note``, if given, is called with a one-line description as each stage starts.
    """
    note = note or (lambda _step: None)
    from proxops.astro.relative import state_to_d
    from proxops.control.impulsive import region_of_attraction
    from proxops.scenarios.hovering.config import load_scenario
    from proxops.scenarios.hovering.mission import approach, box_and_limits, build_truth, hover

    out: dict[str, Any] = {"thesis": THESIS, "cases": {}}
    trig_all: list[float] = []
    law_all: list[float] = []
    sdp_all: list[float] = []
    for e0 in e0s:
        sc = load_scenario(e0=e0, overrides={"simulation": {"hover_orbits": hover_orbits}})
        truth = build_truth(sc)[0]
        note(f"e0 = {e0:g}: approach")
        ap = approach(sc, truth)
        note(f"e0 = {e0:g}: {hover_orbits:g} orbits of event-based hovering")
        w0 = time.perf_counter()
        ev = hover(sc, ap, "event", truth)
        w_ev = time.perf_counter() - w0
        note(f"e0 = {e0:g}: {hover_orbits:g} orbits of global (SDP) hovering")
        w0 = time.perf_counter()
        gl = hover(sc, ap, "global", truth)
        w_gl = time.perf_counter() - w0
        tm = ev.controller.timings
        laws = tm["in_plane"] + tm["out_of_plane"] + tm["coupled"]
        sdp = gl.controller.timings["sdp"] + ev.controller.global_controller.timings["sdp"]
        trig_all += tm["trigger"]
        law_all += laws
        sdp_all += sdp
        case = {**_stats("trigger", tm["trigger"]), **_stats("law", laws),
                **_stats("sdp", sdp),
                "event_cumulated_cpu_s": ev.run.cpu_time,
                "global_5deg_cumulated_cpu_s": gl.run.cpu_time,
                "cpu_ratio_global_over_event": gl.run.cpu_time / max(ev.run.cpu_time, 1e-12),
                "event_hover_wall_s": w_ev, "global_hover_wall_s": w_gl,
                "event_impulses": ev.run.n_impulses}
        # one region-of-attraction check for a state outside S_D (the slow trigger branch)
        box, lim = box_and_limits(sc)
        orb, nu = truth.leader_orbit(ap.y)
        x = truth.relative_state(ap.y)
        d = state_to_d(x, nu, orb) + np.array([0.0, 30.0, 0.0, 0.0, 40.0, 0.0])
        region_of_attraction(d, nu, orb, box, lim, 100)
        ts = []
        for _ in range(20):
            t0 = time.perf_counter()
            region_of_attraction(d, nu, orb, box, lim, 100)
            ts.append(time.perf_counter() - t0)
        case.update(_stats("roa", ts))
        out["cases"][f"e0={e0:g}"] = case
    out.update({**_stats("trigger", trig_all), **_stats("law", law_all),
                **_stats("sdp", sdp_all)})
    out["trigger_target_median_s"] = 0.5e-3
    out["trigger_target_met"] = bool(out.get("trigger_median_s", 1.0) <= 0.5e-3)
    out["trigger_speedup_vs_thesis_mean"] = THESIS["trigger_mean_s"] / out["trigger_mean_s"]
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=2))
