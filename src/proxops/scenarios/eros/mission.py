"""``proxops run eros``: one closed-loop station-keeping run at 433 Eros (thesis Sec. 6.5).

Setup (thesis Sec. 6.5.1): truth = 15x15 NEAR15A gravity + Sun + SRP + five-mass gravity
torque + actuator transients (:class:`proxops.sim.truth.eros.ErosTruth`); GNC = Algorithm 5
(:mod:`.scheduler`) with the orbit MPC (N = 40, 360 s) and attitude MPC (N = 10, 36 s) of
:mod:`.control` on the guidance of :mod:`.guidance`; navigation as configured.

Outputs (results folder): ``config.toml``, ``summary.json`` with the metrics of notes 4.2
(``fuel_kg``, ``dR_mean_m``, ``dR_max_m``, ``torque_mean_mNm``, ``attitude_error_mean_deg``,
``attitude_error_max_deg`` as [pitch, roll, yaw], QP failures, step timings),
``timeseries.parquet`` (every 36 s), figures (radius vs time as Fig. 6.7, a/e as Fig. 6.9,
u_r/u_t as Fig. 6.10, Euler angles as Fig. 6.11, torque as Fig. 6.12) and ``report.html``.
A run that fails or is interrupted still writes what it computed, with the reason.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from proxops.report.figures import new_figure, save_figure
from proxops.report.html import build_report
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.sim.progress import Progress
from proxops.sim.results import RunFolder

__all__ = ["build_loop", "run_eros", "summarize"]

G0, ISP, M0 = 9.8066, 2900.0, 1000.0  # thesis Sec. 6.5.1


def build_loop(cfg: ErosRunConfig):
    """Truth, navigation, guidance and MPCs wired for ``cfg``; returns (loop, y0)."""
    from proxops.astro.smallbody.eros import ErosModel
    from proxops.scenarios.eros.control import AttitudeMpc, MpcTuning, OrbitMpc
    from proxops.scenarios.eros.gnc_models import Asteroid
    from proxops.scenarios.eros.guidance import AttitudeGuidance, OrbitGuidance
    from proxops.scenarios.eros.scheduler import GncLoop, PerfectNavigation
    from proxops.sim.truth.eros import ErosTruth

    eros = ErosModel()
    truth = ErosTruth(eros)
    f = eros.gravity
    ast = Asteroid(f.mu, f.radius, eros.omega, eros.phase)
    learning = cfg.controller == "learning"
    no, na = (4, 2) if learning else (0, 0)
    F4 = f.truncated(4)
    nav = PerfectNavigation(f.mu, F4.C, F4.S, no, na)
    tun = MpcTuning(out_of_plane=cfg.out_of_plane, torque_unit=cfg.torque_unit,
                    solver=cfg.solver)
    a_ref = cfg.a_ref_km * 1e3
    og = OrbitGuidance(ast, a_ref, F4.C, F4.S, no)
    ag = AttitudeGuidance(ast, og)
    om = OrbitMpc(ast, a_ref, tun, F4.C, F4.S, no)
    am = AttitudeMpc(ast, tun, F4.C, F4.S, na)
    loop = GncLoop(truth, nav, og, ag, om, am, learning)
    inc = np.radians(cfg.inclination_deg)
    y0 = truth.initial_state(np.array([cfg.a0_km * 1e3, 0, 0, np.tan(inc / 2), 0, 0]))
    nav.update(0.0, y0, np.zeros(3), np.zeros(3), True)
    return loop, y0


def summarize(cfg: ErosRunConfig, log) -> dict[str, Any]:
    """Metrics of notes ch. 6 Sec. 4.2 from a loop log (sampled every 36 s)."""
    t = np.asarray(log.t)
    dt = 36.0
    dR = np.abs(np.asarray(log.radius) - cfg.a_ref_km * 1e3)
    u = np.asarray(log.u)
    T = np.asarray(log.torque)
    eul = np.abs(np.asarray(log.euler))
    return {
        "fuel_kg": float(M0 / (G0 * ISP) * dt * np.linalg.norm(u, axis=1).sum()),
        "dR_mean_m": float(dR.mean()), "dR_max_m": float(dR.max()),
        "torque_mean_mNm": float(1e3 * np.linalg.norm(T, axis=1).mean()),
        "attitude_error_mean_deg": eul.mean(axis=0).tolist(),
        "attitude_error_max_deg": eul.max(axis=0).tolist(),
        "pitch_mean_signed_deg": float(np.asarray(log.euler)[:, 0].mean()),
        "simulated_days": float(t[-1] / 86400.0),
        "orbit_qp_failures": int(log.orbit_qp_fail),
        "attitude_qp_failures": int(log.attitude_qp_fail),
        "orbit_mpc_step_median_s": float(np.median(log.orbit_step_s)),
        "orbit_mpc_step_max_s": float(np.max(log.orbit_step_s)),
        "attitude_mpc_step_median_s": float(np.median(log.attitude_step_s)),
        "attitude_mpc_step_max_s": float(np.max(log.attitude_step_s)),
        "truth_wall_s": float(log.truth_s),
        "gravity_errors": None if cfg.navigation == "perfect" else "see navigation",
    }


def _figures(folder: RunFolder, cfg: ErosRunConfig, log) -> list[tuple[Path, str]]:
    th = np.asarray(log.t) / 86400.0
    out = []
    fig, ax = new_figure(1, 1, size=(9, 4))
    ax.plot(th, np.asarray(log.radius) / 1e3, lw=0.8, label=cfg.controller)
    ax.axhline(cfg.a_ref_km, color="k", lw=0.8, label="reference")
    ax.set_xlabel("time [days]")
    ax.set_ylabel("orbital radius [km]")
    ax.legend()
    out.append((save_figure(fig, folder.figure_path("fig6_07_radius")),
                f"Orbital radius (thesis Fig. 6.7), i0 = {cfg.inclination_deg:g} deg"))
    mee = np.asarray(log.mee)
    e = np.hypot(mee[:, 1], mee[:, 2])
    a = mee[:, 0] / (1 - e**2)
    fig, axes = new_figure(2, 1, size=(9, 5), sharex=True)
    axes[0].plot(th, a / 1e3, lw=0.8)
    axes[0].axhline(cfg.a_ref_km, color="k", lw=0.8)
    axes[0].set_ylabel("a [km]")
    axes[1].plot(th, e, lw=0.8)
    axes[1].set_ylabel("e [-]")
    axes[1].set_xlabel("time [days]")
    out.append((save_figure(fig, folder.figure_path("fig6_09_a_e")),
                "Semi-major axis and eccentricity (thesis Fig. 6.9)"))
    u = np.asarray(log.u)
    fig, axes = new_figure(2, 1, size=(9, 5), sharex=True)
    for k, name in enumerate(("u_r", "u_t")):
        axes[k].plot(th, u[:, k] * 1e3, lw=0.6)
        axes[k].set_ylabel(f"{name} [mm/s^2]")
    axes[1].set_xlabel("time [days]")
    out.append((save_figure(fig, folder.figure_path("fig6_10_thrust")),
                "Radial and tangential thrust acceleration (thesis Fig. 6.10)"))
    eul = np.asarray(log.euler)
    fig, axes = new_figure(3, 1, size=(9, 6), sharex=True)
    for k, name in enumerate(("pitch (about y_O)", "roll (about z_O)", "yaw (about x_O)")):
        axes[k].plot(th, eul[:, k], lw=0.6)
        axes[k].set_ylabel(f"{name} [deg]", fontsize=8)
    axes[2].set_xlabel("time [days]")
    out.append((save_figure(fig, folder.figure_path("fig6_11_euler")),
                "Attitude of B relative to O (thesis Fig. 6.11; axis labels of notes P28)"))
    T = np.asarray(log.torque)
    fig, ax = new_figure(1, 1, size=(9, 4))
    for k in range(3):
        ax.plot(th, T[:, k] * 1e3, lw=0.6, label=f"T_{k + 1}")
    ax.set_xlabel("time [days]")
    ax.set_ylabel("torque [mN m]")
    ax.legend()
    out.append((save_figure(fig, folder.figure_path("fig6_12_torque")),
                "Control torque in B (thesis Fig. 6.12)"))
    return out


def run_eros(cfg: ErosRunConfig, out_dir: str | Path, quiet: bool = False
             ) -> tuple[RunFolder, dict[str, Any]]:
    """Run ``cfg`` into ``out_dir``; returns (folder, summary)."""
    w0 = time.perf_counter()
    c0 = time.process_time()
    folder = RunFolder(out_dir)
    folder.write_config(cfg.to_dict())
    loop, y = build_loop(cfg)
    t_end = cfg.days * 86400.0
    n_periods = int(np.ceil(t_end / loop.om.mpc.dt))
    t = 0.0
    error = None
    try:
        with Progress(t_end, description=f"eros {cfg.controller}", quiet=quiet,
                      fields={"dR": "dR {:.0f} m"}) as prog:
            for _ in range(n_periods):
                if prog.stop_requested:
                    error = "interrupted"
                    break
                y = loop.orbit_period(t, y)
                t += loop.om.mpc.dt
                prog.update(t, dR=abs(loop.log.radius[-1] - cfg.a_ref_km * 1e3))
    except Exception as exc:  # keep what was computed and say why it stopped
        error = f"{type(exc).__name__}: {exc}"
    log = loop.log
    summary = summarize(cfg, log) if log.t else {}
    summary.update({"config": cfg.to_dict(), "error": error,
                    "wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0,
                    "load_average": list(os.getloadavg())})
    if log.t:  # CPU seconds per simulated day (wall time is meaningless on a loaded machine)
        summary["cpu_s_per_day"] = summary["cpu_s"] / max(summary["simulated_days"], 1e-9)
    folder.write_summary(summary)
    if log.t:
        folder.write_timeseries({"t": np.asarray(log.t), "radius": np.asarray(log.radius),
                                 "mee": np.asarray(log.mee), "u_O": np.asarray(log.u),
                                 "T_B": np.asarray(log.torque),
                                 "euler_deg": np.asarray(log.euler)},
                                units={"t": "s", "radius": "m", "u_O": "m/s^2",
                                       "T_B": "N m", "euler_deg": "deg"})
        figs = _figures(folder, cfg, log)
        build_report(folder.path, f"Eros station keeping: {cfg.controller} MPC, "
                     f"i0 = {cfg.inclination_deg:g} deg, {cfg.days:g} days", summary,
                     figures=figs, sections=[("Setup", _SETUP)])
    return folder, summary


_SETUP = ("Thesis Sec. 6.5.1: circular orbit at a0 (Ω = ω = ν = 0), reference ă; truth "
          "15x15 NEAR15A + Sun + SRP + five-mass gravity torque + actuator transients; "
          "Algorithm 5 with the orbit MPC (N = 40, 360 s, γ = 1000) and attitude MPC (N = 10, "
          "36 s, γ = 1000). Navigation `perfect`: the truth state is the estimate and the "
          "learning controller knows the 4x4 (orbit) / 2x2 (attitude) truth coefficients, i.e. "
          "the limit of fully converged learning; the thesis's UKFs are not in this run. "
          "Fuel is the 2-norm of the commanded acceleration (notes P29).")
