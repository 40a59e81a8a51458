"""Plan and run one rendezvous realization into a results folder (``proxops run rendezvous``).

Steps (thesis Algorithm 1): the warm-start LP and its conversion, the NLP from it (IPOPT),
then one closed-loop realization of the QP MPC on the nonlinear truth with thruster mishaps.
The folder holds ``config.toml``, ``summary.json`` (keys :data:`REQUIRED_SUMMARY_KEYS`),
``timeseries.parquet`` (the truth every 4.5 s: ``t``, ``x[6]`` thesis LVLH, ``sigma[3]``,
``sigma_dot[3]``, ``h_rw[3]``), ``nodes.parquet`` (impulses per node), ``plan_nlp.npz``,
``figures/`` (thesis Figs. 3.3-3.12 for the vehicle) and ``report.html``.
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from proxops.astro.reaction_wheels import wheel_momentum_rows, wheel_torque_rows
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.control.flatness.nlp import NlpResult, solve_nlp
from proxops.control.flatness.problem import RendezvousProblem
from proxops.control.flatness.warm_start import (
    LpWarmStart,
    Plan,
    convert_to_thruster_plan,
    solve_lp,
)
from proxops.report.html import build_report
from proxops.scenarios.rendezvous import figures as figs
from proxops.scenarios.rendezvous.config import RendezvousScenario
from proxops.scenarios.rendezvous.mission import run_closed_loop
from proxops.sim.progress import Progress
from proxops.sim.recorder import Recorder
from proxops.sim.results import RunFolder, atomic_write_bytes

__all__ = ["REQUIRED_SUMMARY_KEYS", "MissionPlan", "plan_from_file", "plan_mission",
           "run_rendezvous", "wheel_profile", "write_plan"]

REQUIRED_SUMMARY_KEYS = (
    "dv_lp_m_s", "dv_nlp_m_s", "dv_mpc_m_s", "terminal_position_error_m",
    "terminal_velocity_error_m_s", "terminal_attitude_error_deg", "terminal_rate_error_deg_s",
    "los_violations", "qp_failures", "rw_peak_momentum_nms", "nlp_solve_s",
    "qp_solve_median_s", "qp_solve_max_s")


@dataclass(frozen=True)
class MissionPlan:
    """The offline part: LP, its conversion and the NLP."""

    lp: LpWarmStart
    guess: Plan
    nlp: NlpResult

    def summary(self, problem: RendezvousProblem) -> dict[str, Any]:
        H_g, _ = wheel_profile(problem, self.guess)
        H_n, Hd_n = wheel_profile(problem, self.nlp.plan)
        pk_g, pk_n = float(np.abs(H_g).max()), float(np.abs(H_n).max())
        return {
            "dv_lp_m_s": self.lp.dv_total, "lp_l1_objective_m_s": self.lp.l1_objective,
            "dv_nlp_m_s": self.nlp.plan.dv_total,
            "nlp_reduction_pct": 100.0 * (1.0 - self.nlp.plan.dv_total / self.lp.dv_total),
            "nlp_dv_per_thruster_m_s": self.nlp.plan.dv.sum(axis=1).round(6).tolist(),
            "rw_peak_momentum_nms": {"lp_converted": pk_g, "nlp": pk_n},
            "rw_peak_reduction_pct": 100.0 * (1.0 - pk_n / pk_g),
            "nlp_peak_torque_nm": float(np.abs(Hd_n).max()),
            "nlp_status": self.nlp.status, "nlp_iterations": self.nlp.iterations,
            "nlp_solve_s": self.nlp.solve_s, "nlp_max_violation": self.nlp.max_violation,
            "lp_solve_s": self.lp.solve_s,
            # whether the thrusters push every way at a fixed attitude (the cargo: yes); if
            # not (the lightweight vehicle's two), the plan turns the body to point them
            "thrusters_span_space": problem.vehicle.thrusters.spans_space(),
        }


def wheel_profile(problem: RendezvousProblem, plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """Wheel momentum and torque (n_instants, 3) of a planning-window plan (flatness maps)."""
    B, w = problem.basis, problem.window(0)
    s, sd, sdd = B["rw0"] @ plan.c, B["rw1"] @ plan.c, B["rw2"] @ plan.c
    J, h = problem.vehicle.inertia, problem.h_tot
    return (wheel_momentum_rows(s, sd, w.omega_li, J, h),
            wheel_torque_rows(s, sd, sdd, w.omega_li, w.omega_li_dot, J, h))


def plan_mission(scenario: RendezvousScenario, quiet: bool = True) -> MissionPlan:
    """LP warm start, conversion and NLP (raises on an infeasible LP or a failed NLP)."""
    p = scenario.problem
    lp = solve_lp(p)
    guess = convert_to_thruster_plan(p, lp)
    if not quiet:
        print(f"rendezvous: LP warm start dV = {lp.dv_total:.4f} m/s "
              f"(L1 {lp.l1_objective:.4f}); NLP (IPOPT) ...", flush=True)
    cb = None
    if not quiet:
        def cb(it: int, obj: float) -> None:
            if it % 25 == 0:
                print(f"  NLP iteration {it:4d}  objective {obj:.5f} m/s", flush=True)
    # the controller's execution-error back-off, if any, planned for from the start (the plan
    # then already keeps the margin each of its impulses will need, docs/RESULTS.md)
    bo = (scenario.mpc.los_backoff_level, scenario.mpc.los_backoff_misalignment_deg)
    nlp = solve_nlp(p, guess, tol=scenario.nlp_tol, max_iter=scenario.nlp_max_iter,
                    callback=cb, ipopt_options={"mu_strategy": scenario.nlp_mu_strategy},
                    los_backoff=bo if max(bo) > 0.0 else None,
                    los_intersample=scenario.nlp_intersample_margin)
    if not quiet:
        print(f"rendezvous: NLP {nlp.status}, dV = {nlp.plan.dv_total:.4f} m/s, "
              f"{nlp.iterations} iterations, {nlp.solve_s:.1f} s", flush=True)
    return MissionPlan(lp, guess, nlp)


def write_plan(plan: MissionPlan, path: str | Path) -> None:
    """Write the NLP plan as ``plan_nlp.npz`` (``dv``, ``c``) at ``path``, atomically: the
    file :func:`plan_from_file` reads."""
    buf = io.BytesIO()  # np.savez on a path would append ".npz" to the temporary name
    np.savez(buf, dv=plan.nlp.plan.dv, c=plan.nlp.plan.c)
    atomic_write_bytes(Path(path), buf.getvalue())


def plan_from_file(scenario: RendezvousScenario, path: str | Path) -> MissionPlan:
    """The LP and conversion (recomputed, fast) with the NLP plan of a run folder's
    ``plan_nlp.npz``; the NLP time is read from the folder's ``summary.json`` when present."""
    import json

    from proxops.validation import InputError

    path = Path(path)
    try:
        z = np.load(path)
        nlp_plan = Plan(np.asarray(z["dv"], float), np.asarray(z["c"], float))
    except (OSError, KeyError, ValueError) as exc:
        raise InputError("plan", str(path), f"must be a plan_nlp.npz file ({exc})") from None
    p = scenario.problem
    if nlp_plan.dv.shape != (p.vehicle.thrusters.n, p.N + 1) or nlp_plan.c.shape != (
            p.n_coeffs, 3):
        raise InputError("plan", str(path), "does not match the scenario's vehicle and grid")
    lp = solve_lp(p)
    summ = path.with_name("summary.json")
    info = json.loads(summ.read_text()) if summ.exists() else {}
    nlp = NlpResult(nlp_plan, f"loaded from {path.name}", int(info.get("nlp_iterations", -1)),
                    float(info.get("nlp_solve_s", float("nan"))),
                    float(info.get("nlp_max_violation", float("nan"))))
    return MissionPlan(lp, convert_to_thruster_plan(p, lp), nlp)


def run_rendezvous(scenario: RendezvousScenario, out_dir: str | Path, quiet: bool = False,
                   plan: MissionPlan | None = None) -> tuple[RunFolder, dict[str, Any]]:
    """Plan (unless ``plan`` is given) and run one closed loop into ``out_dir``."""
    w0 = time.perf_counter()
    p = scenario.problem
    folder = RunFolder(out_dir)
    folder.write_config(scenario.to_dict())
    plan = plan or plan_mission(scenario, quiet)
    summary: dict[str, Any] = {"scenario": scenario.name, "seed": scenario.seed,
                               **plan.summary(p)}
    mpc = FlatnessMpc(p, scenario.mpc)
    if not quiet and not summary["thrusters_span_space"]:
        print("rendezvous: the thrusters (vehicle.thruster_directions) do not span space: "
              "impulses along other directions need the body turned (the planner steers "
              "thruster 1, as for the lightweight vehicle)", flush=True)

    # progress over the MPC nodes, on stderr through the shared display (a bar on a terminal,
    # plain lines in a log, nothing with quiet); Ctrl-C keeps its usual meaning
    # (handle_sigint=False): the closed loop has no stop point
    with Progress(p.N, description="rendezvous closed loop", unit="nodes", scale=1.0,
                  quiet=quiet, handle_sigint=False) as bar:
        cl = run_closed_loop(p, plan.nlp.plan, mpc, scenario.mishaps, scenario.seed,
                             truth_rtol=scenario.truth_rtol,
                             progress=lambda k, n: bar.update(k))
    keys = ("dv_mpc_m_s", "dv_per_thruster_m_s", "terminal_position_error_m",
            "terminal_velocity_error_m_s", "terminal_attitude_error_deg",
            "terminal_attitude_error_vector_deg", "terminal_rate_error_deg_s",
            "los_violations", "los_max_depth_m", "los_violations_at_los_instants",
            "los_max_depth_at_los_instants_m", "los_violations_at_nodes",
            "los_max_depth_at_nodes_m", "qp_failures", "qp_recoveries", "qp_solve_median_s",
            "qp_solve_max_s", "terminal_attitude_vs_plan_deg",
            "terminal_plan_attitude_error_deg", "final_impulse_m_s",
            "attitude_error_after_tail_deg", "rate_error_after_tail_deg_s")
    summary.update({k: cl[k] for k in keys})
    summary["mpc_vs_nlp_pct"] = 100.0 * (cl["dv_mpc_m_s"] / plan.nlp.plan.dv_total - 1.0)
    summary["qp_status"] = cl["qp_status"]
    summary["qp_backend"] = scenario.mpc.backend
    summary["wall_s"] = time.perf_counter() - w0

    def plan_file() -> None:
        write_plan(plan, folder.path / "plan_nlp.npz")

    def series() -> None:
        rec = Recorder(512, units={"t": "s", "x": "m, m/s", "sigma": "MRP",
                                   "sigma_dot": "1/s", "h_rw": "N m s"})
        for t, x, s, sd, h in cl["samples"]:
            rec.append(t=float(t), x=np.asarray(x), sigma=np.asarray(s),
                       sigma_dot=np.asarray(sd), h_rw=np.asarray(h))
        folder.write_timeseries(rec)
        nrec = Recorder(32, units={"t": "s", "x": "m, m/s", "sigma": "MRP", "dv": "m/s",
                                   "dv_lvlh": "m/s", "h_rw": "N m s"})
        for n in cl["nodes"]:  # state before and impulses fired at every node, on the truth
            nrec.append(t=float(n["t_s"]), x=np.asarray(n["x"]), sigma=np.asarray(n["sigma"]),
                        dv=np.asarray(n["dv"]), dv_lvlh=np.asarray(n["dv_lvlh"]),
                        h_rw=np.asarray(n["h_rw"]))
        nrec.write_parquet(folder.path / "nodes.parquet")

    def report() -> None:
        _figures(scenario, plan, cl, folder)
        build_report(folder.path, f"6-DOF rendezvous, {scenario.name} vehicle (thesis ch. 3)",
                     summary, sections=[("Scenario", _SCENARIO_TEXT.format(name=scenario.name))])

    # outputs first, summary.json last (the run-folder rule of proxops.sim.results)
    folder.write_outputs(summary, [plan_file, series, report],
                         required_keys=REQUIRED_SUMMARY_KEYS)
    if not quiet:
        print(f"rendezvous: MPC dV = {cl['dv_mpc_m_s']:.4f} m/s, terminal error "
              f"{cl['terminal_position_error_m']:.3f} m / "
              f"{100 * cl['terminal_velocity_error_m_s']:.2f} cm/s / "
              f"{cl['terminal_attitude_error_deg']:.2f} deg, LOS violations "
              f"{cl['los_violations']}, QP failures {cl['qp_failures']}", flush=True)
    return folder, summary


_SCENARIO_TEXT = (
    "Vehicle `{name}` (thesis Sec. 3.5). Offline: the 3-axis LP warm start (HiGHS), its "
    "conversion to thruster-1 impulses and an attitude spline, and the flatness NLP "
    "(CasADi + IPOPT). On board: 19 QPs in the increments around the shifted plan "
    "(Algorithm 1), the first impulse fired on the nonlinear two-body truth with thruster "
    "mishaps and the flatness wheel torque commanded (saturated) until the next node. "
    "Perfect full-state measurements. Resolved configuration in config.toml.")


def _figures(scenario: RendezvousScenario, plan: MissionPlan, cl: dict, folder: RunFolder
             ) -> None:
    p = scenario.problem
    name = scenario.name
    numbers = {"cargo": ("3.3", "3.4", "3.5", "3.6", "3.7"),
               "lightweight": ("3.8", "3.9", "3.10", "3.11", "3.12")}
    # variants named after their vehicle ("cargo-std") get its figure numbers; others none
    fig_no = next(([f" (thesis Fig. {n})" for n in v] for k, v in numbers.items()
                   if name == k or name.startswith(k + "-")), [""] * 5)
    t = np.array([s[0] for s in cl["samples"]])
    x = np.array([s[1] for s in cl["samples"]])
    sig = np.array([s[2] for s in cl["samples"]])
    sd = np.array([s[3] for s in cl["samples"]])
    nlp = plan.nlp.plan
    d = p.lvlh_impulses(nlp.dv, p.basis["node"] @ nlp.c)
    plan_x = p.states(d)
    figs.trajectory_figure(np.vstack([p.x0, plan_x]), x[:, :3], p.los,
                           folder.figure_path("trajectory"),
                           f"Approach in LVLH{fig_no[0]}")
    figs.states_figure(t, x, folder.figure_path("states"),
                       f"Relative position and velocity{fig_no[1]}")
    nodes_t = np.arange(p.N + 1) * p.dt
    dv_mpc = np.array([n["dv"] for n in cl["nodes"]]).T
    figs.impulses_figure(nodes_t, nlp.dv, dv_mpc, folder.figure_path("impulses"),
                         f"Thruster impulses{fig_no[2]}")
    # body rate relative to LVLH from sigma, sigma_dot: omega_BL = C^-1 sigma_dot
    from proxops.astro.reaction_wheels import body_rate_from_mrp

    zero = np.zeros(len(t))
    w_bl, _ = body_rate_from_mrp(tuple(sig.T), tuple(sd.T), (zero, zero, zero))
    t_rw = p.window(0).rw_times
    figs.attitude_figure(t, sig, np.degrees(np.stack(w_bl, axis=1)), t_rw,
                         p.basis["rw0"] @ nlp.c, p.sigmaf, folder.figure_path("attitude"),
                         f"Attitude{fig_no[3]}")
    Hg, Hdg = wheel_profile(p, plan.guess)
    Hn, Hdn = wheel_profile(p, nlp)
    h_cl = np.array([s[4] for s in cl["samples"]])
    hd_cl = np.gradient(h_cl, t, axis=0)
    figs.wheels_figure(t_rw, {"LP converted": (Hg, Hdg), "NLP": (Hn, Hdn),
                              "closed loop": (t, h_cl, hd_cl)},
                       float(p.vehicle.wheels.h_max[0]), float(p.vehicle.wheels.hdot_max[0]),
                       folder.figure_path("wheels"),
                       f"Reaction-wheel momentum and torque{fig_no[4]}")
