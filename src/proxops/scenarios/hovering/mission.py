"""One hovering experiment on the nonlinear truth (thesis Sec. 5.6.1): approach, then hovering.

1. Approach: the global stable controller (Algorithm 7, ``tau_I = 30 deg``) from the thesis
   initial state until ``d`` is in the admissible set S_D (thesis: "until a constrained
   periodic orbit in the box is acquired"), at most ``approach_max_orbits``.
2. Hovering: a fresh controller (event-based nominal / highly reactive, or the periodic global
   stable controller at ``tau_I = 5`` or ``30 deg``) for ``hover_orbits`` leader periods (the
   osculating period at the start of the phase). Every metric is for this phase only.

:func:`approach` and :func:`hover` are separate so that a sweep runs the approach once and the
four controllers from the same acquired state. Metrics (:func:`hover_metrics`): time in the box
[%] (box checked ``n_sub`` times per 1 deg sample), impulses executed (non-zero, i.e. above the
minimum impulse bit) and computed (global controller: every impulse of every SDP and d0 step,
before nullification; event-based: the single-impulse laws), fuel = sum of the impulses' L1
norms [m/s] (thesis Fig. 5.17), the event-based global-controller calls and the controller's
process time over the phase [s] (thesis Table 5.2).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from proxops.astro.elements import Elements
from proxops.astro.relative import LeaderOrbit, state_to_d
from proxops.control.impulsive import (
    EventBasedConfig,
    EventBasedController,
    GlobalStableConfig,
    GlobalStableController,
    HoverBox,
    HoverRun,
    ImpulseLimits,
    in_admissible_set,
    simulate_truth,
)
from proxops.scenarios.hovering.config import HoverScenario
from proxops.sim.truth import HoverTruth, HoverTruthParameters

__all__ = ["Approach", "Hovering", "approach", "build_truth", "hover", "hover_metrics",
           "make_controller"]


def build_truth(scenario: HoverScenario) -> tuple[HoverTruth, LeaderOrbit, np.ndarray]:
    """The truth model, the initial leader orbit and the initial 12-state (ECI)."""
    p = scenario.parameters
    tp = HoverTruthParameters(mu=p.mu_km3_s2 * 1e9, j2=p.j2, r_earth=p.r_earth_km * 1e3,
                              ballistic_leader=p.ballistic_leader_kg_m2,
                              ballistic_follower=p.ballistic_follower_kg_m2,
                              use_j2=p.use_j2, use_drag=p.use_drag, atmosphere=p.atmosphere)
    truth = HoverTruth(tp, rtol=scenario.simulation.truth_rtol)
    orbit = LeaderOrbit.from_perigee_altitude(p.perigee_altitude_km * 1e3, p.e0,
                                              r_e=tp.r_earth, mu=tp.mu)
    el = Elements(orbit.a, orbit.e, np.radians(p.inclination_deg), np.radians(p.raan_deg),
                  np.radians(p.argp_deg), np.radians(p.nu0_deg))
    y0 = truth.initial_state(el, np.concatenate([p.rho0_m, p.rho_dot0_m_s]))
    return truth, orbit, y0


def box_and_limits(scenario: HoverScenario) -> tuple[HoverBox, ImpulseLimits]:
    p = scenario.parameters
    return HoverBox(*p.box_m), ImpulseLimits(p.dv_min_m_s, p.dv_max_m_s)


def _plan_options(scenario: HoverScenario) -> dict[str, bool]:
    """Algorithm 7 options of the approach and of the event-based fallback
    (``controller.approach_plan``): ``"limits"`` plans with the thruster limits and nulls the
    residual d0 in the plan (see :class:`GlobalStableController`), ``"thesis"`` is the printed
    algorithm (unconstrained SDP, every impulse clipped afterwards)."""
    on = scenario.controller.approach_plan == "limits"
    return {"plan_limits": on, "null_d0_in_plan": on}


def make_controller(scenario: HoverScenario, orbit: LeaderOrbit, kind: str | None = None
                    ) -> EventBasedController | GlobalStableController:
    """The hovering controller ``kind`` (default: the scenario's) for the leader ``orbit``."""
    c = scenario.controller if kind is None else scenario.with_controller(kind).controller
    box, lim = box_and_limits(scenario)
    if c.kind in ("event", "event-reactive"):
        over = {k: v for k, v in (("delta_xz", c.delta_xz), ("delta_y", c.delta_y)) if v}
        make = EventBasedConfig.nominal if c.kind == "event" else EventBasedConfig.highly_reactive
        cfg = make(n_nu=c.n_nu, dnu_derivative=np.radians(c.dnu_deg))
        if over:
            cfg = EventBasedConfig(**{**cfg.__dict__, **over})
        fallback = GlobalStableController(orbit, box, lim, GlobalStableConfig(
            n_impulses=c.n_impulses, tau_i=np.radians(c.approach_tau_i_deg),
            tau_p=np.radians(c.tau_p_deg), **_plan_options(scenario)))
        return EventBasedController(orbit, box, lim, cfg, global_controller=fallback)
    return GlobalStableController(orbit, box, lim, GlobalStableConfig(
        n_impulses=c.n_impulses, tau_i=np.radians(c.global_tau_i_deg),
        tau_p=np.radians(c.tau_p_deg), always_run=True, null_d0_in_plan=c.global_d0_in_plan))


class _Recording:
    """Wraps a controller: records the osculating orbit at every sample, times ``decide`` and
    can ask the run to stop once the approach controller reports the state in S_D."""

    def __init__(self, ctrl: Any, stop_in_set: bool = False, box: HoverBox | None = None
                 ) -> None:
        self.ctrl = ctrl
        self.stop_in_set = stop_in_set
        self.box = box
        self.acquired = False
        self.a: list[float] = []
        self.e: list[float] = []
        self.cpu = 0.0

    def decide(self, nu: float, x: np.ndarray, orb: LeaderOrbit) -> tuple[np.ndarray, dict]:
        self.a.append(orb.a)
        self.e.append(orb.e)
        c0 = time.process_time()
        dv, info = self.ctrl.decide(nu, x, orb)
        self.cpu += time.process_time() - c0
        if info.get("mode") == "in_set":
            self.acquired = True
        elif (self.stop_in_set and self.box is not None and not np.any(dv)
              and self.ctrl.sequences_completed > 0 and not self.ctrl.busy):
            # Algorithm 7 under J2 + drag may cycle (d0 step, SDP) long after landing; the
            # phase ends as soon as d is in S_D (d0 ignored, as the event-based rule 1) with no
            # sequence or wait pending
            d = state_to_d(x, nu, orb)
            if in_admissible_set(d, self.box, orb.e, tol=1e-6):
                self.acquired = True
        return dv, info

    def stop(self, t: float) -> bool:
        return self.stop_in_set and self.acquired


@dataclass
class Approach:
    """Result of :func:`approach`: the run, whether S_D was reached, final truth state/time."""

    run: HoverRun
    acquired: bool
    y: np.ndarray
    t: float
    a: np.ndarray
    e: np.ndarray
    wall_s: float


@dataclass
class Hovering:
    """Result of :func:`hover`: the run, the controller, osculating a/e per sample, metrics."""

    kind: str
    run: HoverRun
    controller: Any
    a: np.ndarray
    e: np.ndarray
    t_offset: float
    metrics: dict[str, Any] = field(default_factory=dict)


def approach(scenario: HoverScenario, truth: HoverTruth | None = None, *,
             progress: Callable[[float], None] | None = None) -> Approach:
    """Approach by Algorithm 7 (``approach_tau_i_deg``) from the initial state until in S_D.

    ``progress(t)``, if given, is told the simulated time [s] before every sample."""
    w0 = time.perf_counter()
    if truth is None:
        truth, orbit, y0 = build_truth(scenario)
    else:
        _, orbit, y0 = build_truth(scenario)
    box, lim = box_and_limits(scenario)
    c = scenario.controller
    g = GlobalStableController(orbit, box, lim, GlobalStableConfig(
        n_impulses=c.n_impulses, tau_i=np.radians(c.approach_tau_i_deg),
        tau_p=np.radians(c.tau_p_deg), **_plan_options(scenario)))
    rec = _Recording(g, stop_in_set=True, box=box)
    sim = scenario.simulation
    run = simulate_truth(rec, truth, y0, sim.approach_max_orbits, box,
                         dnu=np.radians(c.dnu_deg), n_sub=sim.n_sub, anomaly=sim.anomaly,
                         stop=rec.stop if progress is None else _telling(progress, rec.stop))
    return Approach(run, rec.acquired, run.y_final, run.t_final, np.array(rec.a),
                    np.array(rec.e), time.perf_counter() - w0)


def hover(scenario: HoverScenario, start: Approach, kind: str | None = None,
          truth: HoverTruth | None = None, *,
          progress: Callable[[float], None] | None = None) -> Hovering:
    """Hovering phase of ``hover_orbits`` from the end of the approach with controller ``kind``.

    ``progress(t)``, if given, is told the simulated time [s] of the phase before every
    sample."""
    kind = scenario.controller.kind if kind is None else kind
    if truth is None:
        truth = build_truth(scenario)[0]
    orbit, _ = truth.leader_orbit(start.y)
    ctrl = make_controller(scenario, orbit, kind)
    rec = _Recording(ctrl)
    box, _ = box_and_limits(scenario)
    sim = scenario.simulation
    run = simulate_truth(rec, truth, start.y, sim.hover_orbits, box,
                         dnu=np.radians(scenario.controller.dnu_deg), n_sub=sim.n_sub,
                         anomaly=sim.anomaly,
                         stop=None if progress is None else _telling(progress, None))
    run.cpu_time = rec.cpu
    h = Hovering(kind, run, ctrl, np.array(rec.a), np.array(rec.e), start.t)
    h.metrics = hover_metrics(h, box)
    return h


def _telling(progress: Callable[[float], None],
             stop: Callable[[float], bool] | None) -> Callable[[float], bool]:
    """The ``stop(t)`` of :func:`simulate_truth` that first tells ``progress`` the time."""

    def ask(t: float) -> bool:
        progress(t)
        return False if stop is None else stop(t)

    return ask


def hover_metrics(h: Hovering, box: HoverBox) -> dict[str, Any]:
    """The summary metrics of a hovering phase (see the module docstring)."""
    run, ctrl = h.run, h.controller
    out: dict[str, Any] = {
        "controller": h.kind,
        "time_in_box_pct": 100.0 * run.fraction_in_box,
        "impulses_executed": run.n_impulses,
        "fuel_m_s": run.fuel_l1,
        "fuel_l2_m_s": run.fuel_l2,
        "controller_cpu_s": run.cpu_time,
        "hover_duration_s": run.total_time,
        "samples": len(run.t),
        "max_box_violation_m": _max_violation(run, box),
    }
    if isinstance(ctrl, EventBasedController):
        n_laws = sum(ctrl.counts[k] for k in ("in_plane", "out_of_plane", "coupled"))
        g = ctrl.global_controller
        out.update(impulses_computed=n_laws + g.n_computed, single_impulse_triggers=n_laws,
                   in_plane=ctrl.counts["in_plane"], out_of_plane=ctrl.counts["out_of_plane"],
                   coupled=ctrl.counts["coupled"], global_calls=ctrl.counts["global_calls"],
                   global_impulses=ctrl.counts["global_impulses"], sdp_solves=g.n_sdp)
        tm = ctrl.timings
        tr = np.asarray(tm["trigger"])
        laws = np.asarray(tm["in_plane"] + tm["out_of_plane"] + tm["coupled"])
        out.update(trigger_median_s=float(np.median(tr)) if tr.size else 0.0,
                   trigger_mean_s=float(tr.mean()) if tr.size else 0.0,
                   trigger_max_s=float(tr.max()) if tr.size else 0.0,
                   law_mean_s=float(laws.mean()) if laws.size else 0.0)
        comp_fuel = run.fuel_l1
    else:
        out.update(impulses_computed=ctrl.n_computed, single_impulse_triggers=0,
                   global_calls=ctrl.n_sdp, sdp_solves=ctrl.n_sdp,
                   sdp_mean_s=float(np.mean(ctrl.timings["sdp"])) if ctrl.timings["sdp"]
                   else 0.0)
        comp_fuel = ctrl.fuel_computed_l1
    out["fuel_computed_m_s"] = comp_fuel
    return out


def _max_violation(run: HoverRun, box: HoverBox) -> float:
    p = run.states[:, :3]
    b = box.bounds
    v = np.maximum(b[0::2] - p, p - b[1::2]).max(axis=1) if len(p) else np.zeros(1)
    return float(max(0.0, v.max()))
