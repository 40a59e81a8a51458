"""``proxops run eros``: one closed-loop station-keeping run at 433 Eros (thesis Sec. 6.5).

Setup (thesis Sec. 6.5.1): truth = 15x15 NEAR15A gravity + Sun + SRP + five-mass gravity
torque + actuator transients (:class:`proxops.sim.truth.eros.ErosTruth`); GNC = Algorithm 5
(:mod:`.scheduler`) with the orbit MPC (N = 40, 360 s) and attitude MPC (N = 10, 36 s) of
:mod:`.control` on the guidance of :mod:`.guidance`; navigation as configured.

Outputs (results folder): ``config.toml``, ``summary.json`` with the metrics of notes 4.2
(``fuel_kg``, ``dR_mean_m``, ``dR_max_m``, ``torque_mean_mNm``, ``attitude_error_mean_deg``,
``attitude_error_max_deg`` as [pitch, roll, yaw], QP failures, step timings; with
``--navigation ukf`` also the filters' ``gyro_bias_error_*`` and ``position_error_*`` /
``radial_error_*``, issue 13's Table 6.9 metrics), ``timeseries.parquet`` (every 36 s; with
the UKFs ``nav_pos_err_rtn``, the orbit filter's position error in the truth's RTN frame, and
``nav_att_err``, the attitude filter's error [rad] in B axes, summarized as
``nav_attitude_error_*``: the loop's ``attitude_error_*`` are pointing angles),
figures (radius vs time as Fig. 6.7, a/e as Fig. 6.9, u_r/u_t as Fig. 6.10, Euler angles
as Fig. 6.11, torque as Fig. 6.12) and ``report.html``.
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
from proxops.scenarios.eros.scenario_file import run_tables
from proxops.sim.progress import Progress
from proxops.sim.results import RunFolder

__all__ = ["build_loop", "run_eros", "satellite_configs", "summarize"]

G0, ISP, M0 = 9.8066, 2900.0, 1000.0  # thesis Sec. 6.5.1


def build_loop(cfg: ErosRunConfig):
    """Truth, navigation, guidance and MPCs wired for ``cfg``; returns (loop, y0)."""
    from proxops.astro.smallbody.eros import ErosModel
    from proxops.scenarios.eros.control import AttitudeMpc, OrbitMpc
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
    inc = np.radians(cfg.inclination_deg)
    y0 = truth.initial_state(np.array([cfg.a0_km * 1e3, 0, 0, np.tan(inc / 2), 0, 0]))
    if cfg.navigation == "perfect":
        nav = PerfectNavigation(f.mu, F4.C, F4.S, no, na)
        nav.update(0.0, y0, np.zeros(3), np.zeros(3), True)
    else:  # the thesis's two UKFs (issue 13), seeded
        from proxops.astro.smallbody import PointMassSpacecraft
        from proxops.scenarios.eros.config import NavigationConfig
        from proxops.scenarios.eros.ukf_navigation import UkfNavigation

        nav = UkfNavigation(eros, PointMassSpacecraft(), y0, NavigationConfig(
            seed=cfg.seed, actuator_lag=truth.tau if cfg.attitude_filter_lag else 0.0,
            orbit_actuator_lag=cfg.orbit_actuator_lag, n_orbit_filter=cfg.orbit_filter_degree,
            tuning=cfg.filter_tuning()))
    tun = cfg.mpc_tuning(actuator_lag=truth.tau if cfg.attitude_mpc_lag else None)
    a_ref = cfg.a_ref_km * 1e3
    og = OrbitGuidance(ast, a_ref, F4.C, F4.S, no)
    ag = AttitudeGuidance(ast, og)
    om = OrbitMpc(ast, a_ref, tun, F4.C, F4.S, no)
    am = AttitudeMpc(ast, tun, F4.C, F4.S, na)
    loop = GncLoop(truth, nav, og, ag, om, am, learning, attitude_frame=cfg.attitude_frame)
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


def satellite_configs(cfg: ErosRunConfig) -> list[ErosRunConfig]:
    """One config per satellite: ``cfg`` itself, or the thesis's constellation (notes 4.9:
    satellite k at the k-th radius and inclination, ă = a0, its own sensor seed)."""
    from dataclasses import replace

    from proxops.scenarios.eros.constellation import CONSTELLATIONS

    if cfg.satellites == 1:
        return [cfg]
    radii, incs = CONSTELLATIONS[cfg.satellites]
    return [replace(cfg, inclination_deg=i, a0_km=a, a_ref_km=a, satellites=1,
                    seed=cfg.seed + k) for k, (a, i) in enumerate(zip(radii, incs))]


def _fuse(navs, inputs: list | None = None) -> np.ndarray:
    """Algorithm 5 steps 13-14: inverse-variance fusion (6.56)-(6.57) of the orbit filters'
    coefficient means, written back into every filter (covariances untouched). With
    ``inputs`` (a list), the fusion's inputs, the (n_sat, n_coef) means and 1-sigma before
    the fusion, are appended to it."""
    from proxops.scenarios.eros.constellation import fuse_inverse_variance

    means, sds = (np.array(v) for v in zip(*(n.coefficients() for n in navs)))
    if inputs is not None:
        inputs.append((means, sds))
    fused = fuse_inverse_variance(means, sds)
    for n in navs:
        n.set_coefficients(fused)
    return fused


def _fusion_summary(navs, fusion_in: list) -> dict[str, Any]:
    """The last fusion's inputs per satellite, for the relevant coefficients: the signed
    error of each satellite's own estimate before the fusion, (Ĉ_ι - C) / |C| [%], its
    1-sigma [% of |true|] and its weight σ_ι^-2 / Σ σ^-2 of (6.57) (the series of every
    fusion are in ``fusion_inputs.parquet``)."""
    from proxops.scenarios.eros.constellation import RELEVANT

    means, sds = fusion_in[-1]
    names, truth = navs[0].coefficient_names, navs[0].truth_coefficients
    w = sds**-2.0 / (sds**-2.0).sum(axis=0)  # (6.57)
    out: dict[str, Any] = {"signed_error_pct": {}, "sigma_pct": {}, "weight": {}}
    for k, name in enumerate(names):
        if name in RELEVANT:
            out["signed_error_pct"][name] = (100 * (means[:, k] - truth[k])
                                             / abs(truth[k])).tolist()
            out["sigma_pct"][name] = (100 * sds[:, k] / abs(truth[k])).tolist()
            out["weight"][name] = w[:, k].tolist()
    return out


def _gravity_summary(navs, fused_t, fused_c) -> tuple[dict | None, dict | None]:
    """Final errors and convergence times (notes 4.2) of the relevant coefficients, with the
    gravity series: one satellite's filter after every orbit update, or the fused means of a
    constellation at every orbit-MPC period (and once more at t_f)."""
    from proxops.scenarios.eros.constellation import gravity_convergence

    if not hasattr(navs[0], "history_coef"):
        return None, None
    nav = navs[0]
    if len(navs) == 1:
        t, c = np.array(nav.history_t), np.array(nav.history_coef)
    else:
        t, c = np.array(fused_t), np.array(fused_c)
    g = gravity_convergence(t, c, nav.truth_coefficients, nav.coefficient_names)
    return g, {"t": t, "coefficients": c, "truth": nav.truth_coefficients,
               "names": nav.coefficient_names}


def _bias_summary(nav) -> dict[str, Any]:
    """Gyro-bias error of the attitude filter (issue 13's ``gyro_bias_error_deg_h``: mean norm
    over the last 2 days, the thesis's days 13-14, or the whole run if shorter; its max
    there; daily means)."""
    b = getattr(nav, "history_bias_error", None)
    if not b:
        return {}
    t = np.array(nav.history_t[1:1 + len(b)])
    e = np.linalg.norm(np.array(b), axis=1) * (180.0 / np.pi * 3600.0)
    tail = t > t[-1] - 2 * 86400.0
    day = np.minimum((t // 86400.0).astype(int), max(int(np.ceil(t[-1] / 86400.0)) - 1, 0))
    return {"gyro_bias_error_deg_h": float(e[tail].mean()),
            "gyro_bias_error_max_deg_h": float(e[tail].max()),
            "gyro_bias_error_daily_deg_h": [float(e[day == d].mean())
                                            for d in range(day.max() + 1) if np.any(day == d)]}


def _nav_history(nav, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """A navigation error series logged after every orbit update (``nav.<name>``): its times
    [s], its values and the mask of the last 2 days; ``None`` when it was not logged."""
    values = getattr(nav, name, None)
    if not values:
        return None
    t = np.array(nav.history_t[1:1 + len(values)])
    return t, np.array(values), t > t[-1] - 2 * 86400.0


def _position_summary(nav) -> dict[str, Any]:
    """Orbit-filter position error (issue 13's Table 6.9 metrics, as ``run eros-navigation``):
    mean / max of the RTN error norm and mean |radial| over the run and over the last 2 days
    (the thesis's days 13-14, or the whole run if shorter); daily means of the norm."""
    series = _nav_history(nav, "history_pos_err_rtn")
    if series is None:
        return {}
    t, e, tail = series
    tot = np.linalg.norm(e, axis=1)
    rad = np.abs(e[:, 0])
    day = np.minimum((t // 86400.0).astype(int), max(int(np.ceil(t[-1] / 86400.0)) - 1, 0))
    return {"position_error_mean_m": float(tot.mean()), "position_error_max_m": float(tot.max()),
            "radial_error_mean_m": float(rad.mean()),
            "position_error_mean_last2d_m": float(tot[tail].mean()),
            "position_error_max_last2d_m": float(tot[tail].max()),
            "radial_error_mean_last2d_m": float(rad[tail].mean()),
            "position_error_daily_m": [float(tot[day == d].mean())
                                       for d in range(day.max() + 1) if np.any(day == d)]}


def _nav_attitude_summary(nav) -> dict[str, Any]:
    """Attitude-filter error (issue 13's Table 6.10 metrics, as ``run eros-navigation``'s
    ``attitude_error_*``; the loop's ``attitude_error_*`` are the pointing error): per axis
    (yaw x_B, pitch y_B, roll z_B) mean and max of |error| [deg] over the run and over the
    last 2 days, and the max over the axes."""
    series = _nav_history(nav, "history_att_err")
    if series is None:
        return {}
    _, a, tail = series
    ang = np.degrees(np.abs(a))
    axes = ("yaw", "pitch", "roll")
    return {"nav_attitude_error_max_deg": float(ang.max()),
            "nav_attitude_error_mean_deg": {k: float(ang[:, i].mean())
                                            for i, k in enumerate(axes)},
            "nav_attitude_error_axis_max_deg": {k: float(ang[:, i].max())
                                                for i, k in enumerate(axes)},
            "nav_attitude_error_mean_last2d_deg": {k: float(ang[tail, i].mean())
                                                   for i, k in enumerate(axes)}}


def _collect(cfg, cfgs, loops, navs, fused_t, fused_c, error, w0, c0, fusion_in=()):
    """(summary, gravity series, ok) of the run so far."""
    ok = all(lp.log.t for lp in loops)
    if len(loops) == 1:
        summary = summarize(cfg, loops[0].log) if ok else {}
        if ok:
            summary.update(_bias_summary(navs[0]))
            summary.update(_position_summary(navs[0]))
            summary.update(_nav_attitude_summary(navs[0]))
    else:
        per = [dict(summarize(c, lp.log), a0_km=c.a0_km, inclination_deg=c.inclination_deg)
               for c, lp in zip(cfgs, loops)] if ok else []
        summary = {"satellites": per}
        if per:
            for k in ("fuel_kg", "dR_mean_m", "dR_max_m", "torque_mean_mNm",
                      "pitch_mean_signed_deg", "simulated_days"):
                summary[k] = float(np.mean([p[k] for p in per]))
            summary["fuel_kg_total"] = float(np.sum([p["fuel_kg"] for p in per]))
    grav, series = ((None, None) if len(loops) > 1 and not fused_t
                    else _gravity_summary(navs, fused_t, fused_c))
    summary["gravity"] = grav
    if fusion_in:
        summary["fusion_inputs"] = _fusion_summary(navs, fusion_in)
    summary.update({"config": cfg.to_record(), "error": error,
                    "wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0,
                    "load_average": list(os.getloadavg())})
    if ok:  # CPU seconds per simulated day (wall time is meaningless on a loaded machine)
        summary["cpu_s_per_day"] = summary["cpu_s"] / max(summary["simulated_days"], 1e-9)
    return summary, series, ok


def run_eros(cfg: ErosRunConfig, out_dir: str | Path, quiet: bool = False,
             snapshot_days: float = 1.0) -> tuple[RunFolder, dict[str, Any]]:
    """Run ``cfg`` (one satellite or a constellation) into ``out_dir``; returns (folder,
    summary). Every ``snapshot_days`` simulated days ``summary.json`` is rewritten with the
    metrics so far (``complete = false``), so a long run keeps what it computed."""
    w0 = time.perf_counter()
    c0 = time.process_time()
    folder = RunFolder(out_dir)
    folder.write_config(run_tables(cfg))  # re-runnable with --config
    cfgs = satellite_configs(cfg)
    built = [build_loop(c) for c in cfgs]
    loops, ys = [b[0] for b in built], [b[1] for b in built]
    navs = [lp.nav for lp in loops]
    dt = loops[0].om.mpc.dt
    t_end = cfg.days * 86400.0
    n_periods = int(np.ceil(t_end / dt))
    t = 0.0
    error = None
    fused_t: list[float] = []
    fused_c: list[np.ndarray] = []
    fusion_in: list[tuple[np.ndarray, np.ndarray]] = []  # (means, 1-sigma) before each fusion
    snapshot_every = max(1, round(snapshot_days * 86400.0 / dt))
    try:
        with Progress(t_end, description=f"eros {cfg.controller} x{len(loops)}", quiet=quiet,
                      fields={"dR": "dR {:.0f} m"}) as prog:
            for _ in range(n_periods):
                if prog.stop_requested:
                    error = "interrupted"
                    break
                if len(loops) > 1:  # steps 13-14, before the guidance of step 15
                    fused_t.append(t)
                    fused_c.append(_fuse(navs, fusion_in))
                for k, lp in enumerate(loops):
                    ys[k] = lp.orbit_period(t, ys[k])
                t += dt
                prog.update(t, dR=max(abs(lp.log.radius[-1] - c.a_ref_km * 1e3)
                                      for lp, c in zip(loops, cfgs)))
                if round(t / dt) % snapshot_every == 0 and t < t_end:  # a long run keeps
                    part, _, _ = _collect(cfg, cfgs, loops, navs, fused_t, fused_c,
                                          "running", w0, c0, fusion_in)  # what it has so far
                    part["complete"] = False
                    folder.write_summary(part)
    except Exception as exc:  # keep what was computed and say why it stopped
        error = f"{type(exc).__name__}: {exc}"
    if len(loops) > 1 and fused_t:
        fused_t.append(t)
        fused_c.append(_fuse(navs, fusion_in))
    summary, series, ok = _collect(cfg, cfgs, loops, navs, fused_t, fused_c, error, w0, c0,
                                   fusion_in)
    summary["complete"] = error is None
    if not ok:
        folder.write_summary(summary)
        return folder, summary

    def outputs() -> None:
        figs = []
        if series is not None:
            _write_gravity(folder, series)
            figs.append(_fig_gravity(folder, series, len(loops)))
        if fusion_in:
            _write_fusion_inputs(folder, fused_t, fusion_in, navs[0].coefficient_names)
        if len(loops) == 1:
            log = loops[0].log
            cols = {"t": np.asarray(log.t), "radius": np.asarray(log.radius),
                    "mee": np.asarray(log.mee), "u_O": np.asarray(log.u),
                    "T_B": np.asarray(log.torque), "euler_deg": np.asarray(log.euler)}
            pe = getattr(navs[0], "history_pos_err_rtn", None)
            if pe and len(pe) == len(log.t):  # one orbit-filter update per 36-s sample
                cols["nav_pos_err_rtn"] = np.asarray(pe)
            ae = getattr(navs[0], "history_att_err", None)
            if ae and len(ae) == len(log.t):  # the attitude filter's error, B axes
                cols["nav_att_err"] = np.asarray(ae)
            folder.write_timeseries(cols, units={"t": "s", "radius": "m", "u_O": "m/s^2",
                                                 "T_B": "N m", "euler_deg": "deg",
                                                 "nav_pos_err_rtn": "m", "nav_att_err": "rad"})
            figs = _figures(folder, cfg, log) + figs
            title = (f"Eros station keeping: {cfg.controller} MPC, i0 = {cfg.inclination_deg:g} "
                     f"deg, {cfg.days:g} days, navigation {cfg.navigation}")
        else:
            logs = [lp.log for lp in loops]
            n = min(len(lg.t) for lg in logs)
            folder.write_timeseries(
                {"t": np.asarray(logs[0].t[:n]),
                 "radius": np.array([lg.radius[:n] for lg in logs]).T,
                 "u_O": np.array([np.asarray(lg.u[:n]) for lg in logs]).transpose(1, 0, 2)
                 .reshape(n, -1),
                 "euler_deg": np.array([np.asarray(lg.euler[:n]) for lg in logs])
                 .transpose(1, 0, 2).reshape(n, -1)},
                units={"t": "s", "radius": "m", "u_O": "m/s^2", "euler_deg": "deg"})
            figs = _figures_constellation(folder, cfgs, logs) + figs
            title = (f"Eros constellation of {len(loops)}: {cfg.controller} MPC, "
                     f"{cfg.days:g} days, fused gravity (6.56)-(6.57)")
        build_report(folder.path, title, summary, figures=figs, sections=[("Setup", _SETUP)],
                     units=SUMMARY_UNITS)

    # outputs first, summary.json last (the run-folder rule of proxops.sim.results)
    folder.write_outputs(summary, [outputs])
    return folder, summary


def _write_gravity(folder: RunFolder, series: dict) -> None:
    """``gravity.parquet``: the coefficient series behind ``summary['gravity']``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = {"t_s": series["t"]}
    for k, name in enumerate(series["names"]):
        cols[name] = series["coefficients"][:, k]
    pq.write_table(pa.table(cols), folder.path / "gravity.parquet", compression="zstd")


def _write_fusion_inputs(folder: RunFolder, t: list[float], fusion_in: list,
                         names: list[str]) -> None:
    """``fusion_inputs.parquet``: one row per fusion and satellite, ``t_s``, ``satellite``
    (0-based, the order of ``summary['satellites']``), then each coefficient's mean before
    the fusion and its 1-sigma (``<name>_sigma``), the inputs of (6.56)-(6.57)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    means = np.array([m for m, _ in fusion_in])  # (n_fusions, n_sat, n_coef)
    sds = np.array([s for _, s in fusion_in])
    n_f, n_sat, _ = means.shape
    cols: dict[str, Any] = {"t_s": np.repeat(np.asarray(t, float)[:n_f], n_sat),
                            "satellite": np.tile(np.arange(n_sat), n_f)}
    for k, name in enumerate(names):
        cols[name] = means[:, :, k].ravel()
        cols[f"{name}_sigma"] = sds[:, :, k].ravel()
    pq.write_table(pa.table(cols), folder.path / "fusion_inputs.parquet", compression="zstd")


def _fig_gravity(folder: RunFolder, series: dict, n_sat: int) -> tuple[Path, str]:
    from proxops.scenarios.eros.constellation import RELEVANT

    th = series["t"] / 3600.0
    fig, axes = new_figure(3, 1, size=(9, 8), sharex=True)
    for name_k, name in enumerate(series["names"]):
        if name not in RELEVANT:
            continue
        k = name_k
        d = 100 * np.abs((series["coefficients"][:, k] - series["truth"][k]) / series["truth"][k])
        axes[int(name[1]) - 2].semilogy(th, np.maximum(d, 1e-4), lw=0.8, label=name)
    for d, ax in zip((2, 3, 4), axes):
        ax.axhline(20.0, color="k", lw=0.6, ls="--")
        ax.set_ylabel(f"degree {d}: |δ| [%]")
        ax.legend(fontsize=7, ncol=5)
    axes[-1].set_xlabel("time [h]")
    what = "fused (6.56)-(6.57)" if n_sat > 1 else "orbit UKF"
    return (save_figure(fig, folder.figure_path("fig6_gravity_errors")),
            f"Relative errors of the relevant coefficients, {what}; dashed: the 20% "
            "convergence bound of (6.66) (thesis Figs. 6.13-6.17 / 6.21-6.23)")


def _figures_constellation(folder: RunFolder, cfgs, logs) -> list[tuple[Path, str]]:
    out = []
    fig, axes = new_figure(2, 1, size=(9, 7), sharex=True)
    for c, lg in zip(cfgs, logs):
        th = np.asarray(lg.t) / 86400.0
        lab = f"{c.a0_km:g} km, {c.inclination_deg:g} deg"
        axes[0].plot(th, np.asarray(lg.radius) / 1e3 - c.a_ref_km, lw=0.7, label=lab)
        axes[1].plot(th, np.asarray(lg.euler)[:, 0], lw=0.7, label=lab)
    axes[0].set_ylabel("r - ă [km]")
    axes[1].set_ylabel("pitch [deg]")
    axes[1].set_xlabel("time [days]")
    axes[0].legend(fontsize=7, ncol=3)
    out.append((save_figure(fig, folder.figure_path("fig6_20_radius_pitch")),
                "Radius error and pitch of every satellite (thesis Figs. 6.19-6.20)"))
    return out


#: units of the summary entries the key suffix does not say fully (vectors: their order)
SUMMARY_UNITS = {"attitude_error_mean_deg": "deg [pitch, roll, yaw]",
                 "attitude_error_max_deg": "deg [pitch, roll, yaw]"}

_SETUP = ("Thesis Sec. 6.5.1: circular orbit at a0 (Ω = ω = ν = 0), reference ă; truth "
          "15x15 NEAR15A + Sun + SRP + five-mass gravity torque + actuator transients; "
          "Algorithm 5 with the orbit MPC (N = 40, 360 s, γ = 1000) and attitude MPC (N = 10, "
          "36 s, γ = 1000). Navigation `perfect`: the truth state is the estimate and the "
          "learning controller knows the 4x4 (orbit) / 2x2 (attitude) truth coefficients, i.e. "
          "the limit of fully converged learning. Navigation `ukf`: the thesis's two adaptive UKFs "
          "with camera/LIDAR landmarks, star tracker and gyro (the estimators of "
          "`proxops run eros-navigation`). "
          "Fuel is the 2-norm of the commanded acceleration (notes P29).")
