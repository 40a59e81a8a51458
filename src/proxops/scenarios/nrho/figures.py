"""Figures of the NRHO rendezvous in the style of thesis Figs. 4.3-4.10."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from proxops.report.figures import new_figure, save_figure

__all__ = ["accel_figure", "disturbance_figure", "impulses_figure", "location_figure",
           "los_margin_figure", "mc_figure", "mc_trajectories_figure", "trajectory_figure"]


def _cone_lines(ax, cone, plane: str, xmax: float) -> None:
    c = cone.c_z if plane == "z" else cone.c_y
    w0 = cone.z0 if plane == "z" else cone.y0
    x = np.array([0.0, xmax])
    ax.plot(x, w0 + x / c, "k--", lw=0.7)
    ax.plot(x, -w0 - x / c, "k--", lw=0.7)
    ax.axvline(0.0, color="k", lw=0.7)


def trajectory_figure(runs: list[Any], cone, path: Path, title: str = "") -> Path:
    """x-z and x-y projections of one or more runs with the LOS cone (Figs. 4.5-4.6, 4.9)."""
    fig, axes = new_figure(1, 2, size=(10, 4.2))
    xmax = max(float(np.max(r.x[:, 0])) for r in runs) * 1.05
    for ax, k, plane in ((axes[0], 2, "z"), (axes[1], 1, "y")):
        for r in runs:
            bad = not r.metrics.get("los_satisfied", True)
            ax.plot(r.x[:, 0], r.x[:, k], color="tab:red" if bad else "tab:blue",
                    lw=0.8, alpha=0.8 if len(runs) > 1 else 1.0)
        if len(runs) == 1:
            r = runs[0]
            ax.plot(r.x_nodes[:, 0], r.x_nodes[:, k], "o", ms=2.5, color="tab:orange",
                    label="MPC nodes")
            ax.legend(loc="best")
        _cone_lines(ax, cone, plane, xmax)
        ax.set_xlabel("x (LVLH) [m]")
        ax.set_ylabel(f"{plane} (LVLH) [m]")
        ax.set_xlim(-20, xmax)
    axes[0].set_title(title or "trajectory (red: LOS violated)")
    return save_figure(fig, path)


def impulses_figure(run: Any, path: Path) -> Path:
    """Commanded impulses per axis vs time (Fig. 4.7)."""
    fig, axes = new_figure(3, 1, size=(8, 6), sharex=True)
    t = run.t_nodes / 3600.0
    for k, ax in enumerate(axes):
        ax.bar(t, 1e3 * run.dv_cmd[:, k], width=0.08, color="tab:blue", label="commanded")
        ax.plot(t, 1e3 * run.dv_true[:, k], ".", color="tab:red", ms=3, label="applied")
        ax.set_ylabel(f"dV_{'xyz'[k]} [mm/s]")
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time [h]")
    return save_figure(fig, path)


def accel_figure(run: Any, path: Path) -> Path:
    """Commanded B-spline acceleration per axis vs time (Fig. 4.13)."""
    fig, axes = new_figure(3, 1, size=(8, 6), sharex=True)
    t = run.t[1:1 + len(run.u)] / 3600.0
    for k, ax in enumerate(axes):
        ax.plot(t, 1e6 * run.u[:, k], color="tab:blue")
        ax.set_ylabel(f"u_{'xyz'[k]} [um/s^2]")
    axes[-1].set_xlabel("time [h]")
    return save_figure(fig, path)


def disturbance_figure(run: Any, path: Path) -> Path:
    """Estimated velocity-disturbance mean and 1-sigma per axis (Fig. 4.8)."""
    fig, axes = new_figure(3, 1, size=(8, 6), sharex=True)
    t = run.t_nodes[:-1] / 3600.0
    for k, ax in enumerate(axes):
        m = 1e3 * run.est_mean[:, 3 + k]
        s = 1e3 * run.est_std[:, 3 + k]
        ax.plot(t, m, color="tab:blue", label="mean")
        ax.fill_between(t, m - s, m + s, color="tab:blue", alpha=0.25, label="1 sigma")
        ax.set_ylabel(f"dv_{'xyz'[k]} [mm/s]")
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time [h]")
    return save_figure(fig, path)


def los_margin_figure(runs: list[Any], path: Path) -> Path:
    """Smallest LOS margin over the five planes vs time (< 0: outside the cone)."""
    fig, ax = new_figure(1, 1, size=(8, 3.2))
    for r in runs:
        ax.plot(r.t[:len(r.los_margin)] / 3600.0, r.los_margin, lw=0.8, label=r.controller)
    ax.axhline(0.0, color="k", lw=0.7)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlabel("time [h]")
    ax.set_ylabel("min LOS margin [m]")
    ax.legend(loc="best")
    return save_figure(fig, path)


def mc_figure(rows: list[dict], path: Path, continuous: bool = False) -> Path:
    """Total dV (impulsive, Fig. 4.10) or control effort (continuous, Fig. 4.16) vs the
    additive-bias magnitude, LOS satisfied or not, per controller."""
    effort_key = "control_effort_um2_s4" if continuous else "dv_l1_m_s"
    bias_key = "additive_bias_l1_m_s2" if continuous else "additive_bias_l1_m_s"
    fig, axes = new_figure(1, 2, size=(10, 3.8))
    for ax, ctl in zip(axes, ("robust", "nominal"), strict=True):
        sel = [r for r in rows if r["controller"] == ctl]
        if not sel:
            continue
        b = (1e6 if continuous else 1e3) * np.array([r[bias_key] for r in sel])
        v = np.array([r[effort_key] for r in sel])
        ok = np.array([r["los_satisfied"] for r in sel])
        ax.plot(b[ok], v[ok], "o", ms=3, color="tab:blue", label="LOS satisfied")
        ax.plot(b[~ok], v[~ok], "x", ms=4, color="tab:red", label="LOS violated")
        unit = "(um/s^2)^2" if continuous else "m/s"  # the mean of the plotted quantity
        ax.set_title(f"{ctl}: {100 * ok.mean():.0f} % satisfied, mean {v.mean():.4g} {unit}")
        ax.set_xlabel("|additive bias|_1 [um/s^2]" if continuous else
                      "|additive bias|_1 [mm/s]")
        ax.set_ylabel("mean u'u [(um/s^2)^2]" if continuous else "sum |dV|_1 [m/s]")
        ax.legend(loc="best")
    return save_figure(fig, path)


def mc_trajectories_figure(rows: list[dict], cone, controller: str, path: Path) -> Path:
    """All Monte Carlo trajectories of one controller in the x-z and x-y planes with the LOS
    cone (thesis Figs. 4.6 / 4.9 impulsive, 4.12 / 4.15 continuous), and x-z near the target;
    red: LOS violated (the minority class is drawn on top). The lines follow the truth trace
    the campaign keeps (``x_trace_m``, 30 s apart; the LOS check itself is on the 10 s
    grid), or the MPC nodes (9 min apart, ``x_nodes_m``) for rows without it."""
    sel = [r for r in rows if r["controller"] == controller
           and ("x_trace_m" in r or "x_nodes_m" in r)]
    fig, axes = new_figure(1, 3, size=(14, 4.2))
    if not sel:
        return save_figure(fig, path)
    traced = all("x_trace_m" in r for r in sel)
    xs = [np.asarray(r["x_trace_m"] if traced else r["x_nodes_m"], float) for r in sel]
    xmax = max(float(np.max(x[:, 0])) for x in xs) * 1.05
    ok = np.array([bool(r["los_satisfied"]) for r in sel])
    order = sorted(range(len(sel)), key=lambda i: ok[i] == (ok.mean() < 0.5))
    for ax, k, plane, xm in ((axes[0], 2, "z", xmax), (axes[1], 1, "y", xmax),
                             (axes[2], 2, "z", 50.0)):
        for i in order:
            ax.plot(xs[i][:, 0], xs[i][:, k], color="tab:blue" if ok[i] else "tab:red",
                    lw=0.6, alpha=0.6)
        _cone_lines(ax, cone, plane, xm)
        ax.set_xlabel("x (LVLH) [m]")
        ax.set_ylabel(f"{plane} (LVLH) [m]")
    axes[2].set_xlim(-5.0, 50.0)
    axes[2].set_ylim(-35.0, 35.0)
    axes[2].set_title("near the target (30 s trace)" if traced else "near the target (nodes)")
    axes[0].set_title(f"{controller}: {len(sel)} runs, {100 * ok.mean():.0f} % LOS satisfied "
                      "(red: violated)")
    return save_figure(fig, path)


def location_figure(rows: list[dict], path: Path) -> Path:
    """Total dV vs the target's initial location along the orbit (Fig. 4.4)."""
    fig, ax = new_figure(1, 1, size=(8, 3.6))
    f = np.array([r["orbit_fraction"] for r in rows])
    o = np.argsort(f)
    ax.plot(f[o], [rows[i]["dv_l1_m_s"] for i in o], "o-", label="sum |dV|_1")
    ax.plot(f[o], [rows[i]["dv_l2_m_s"] for i in o], "s-", label="sum |dV|_2")
    ax.axvline(0.5, color="k", lw=0.7, ls="--")
    ax.text(0.5, ax.get_ylim()[1] * 0.95, " perilune", va="top")
    ax.set_xlabel("initial orbit fraction (0 = apolune, 0.5 = perilune)")
    ax.set_ylabel("total dV [m/s]")
    ax.legend(loc="best")
    return save_figure(fig, path)
