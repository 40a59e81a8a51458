"""Figures of the rendezvous scenario (thesis Figs. 3.3-3.12, one set per vehicle).

* :func:`trajectory_figure`: the approach in the LVLH x-y and x-z planes inside the LOS cone
  (Figs. 3.3 / 3.8), truth of the closed loop against the NLP plan;
* :func:`states_figure`: position and velocity against time (Figs. 3.4 / 3.9);
* :func:`impulses_figure`: impulses per thruster at the nodes, NLP and closed loop
  (Figs. 3.5 / 3.10);
* :func:`attitude_figure`: MRP attitude and the body rate relative to LVLH (Figs. 3.6 / 3.11);
* :func:`wheels_figure`: wheel momentum and torque of the LP-converted warm start, the NLP plan
  and the closed loop (Figs. 3.7 / 3.12).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from proxops.report.figures import new_figure, save_figure

__all__ = ["attitude_figure", "impulses_figure", "states_figure", "trajectory_figure",
           "wheels_figure"]


def trajectory_figure(plan_states: np.ndarray, truth_pos: np.ndarray, los, path: Path,
                      title: str) -> Path:
    """LVLH x-y and x-z projections with the LOS cone."""
    fig, axes = new_figure(1, 2, size=(11, 4.5))
    xmax = max(float(np.max(truth_pos[:, 0])), float(np.max(plan_states[:, 0]))) * 1.05
    xs = np.linspace(0.0, xmax, 50)
    for ax, k, lab, c, w in ((axes[0], 1, "y", los.c_y, los.y0),
                             (axes[1], 2, "z", los.c_z, los.z0)):
        half = xs / c + w
        ax.fill_between(xs, -half, half, color="0.92", label="LOS cone")
        ax.plot(plan_states[:, 0], plan_states[:, k], "--", color="tab:orange", label="NLP plan")
        ax.plot(truth_pos[:, 0], truth_pos[:, k], color="tab:blue", label="closed loop (truth)")
        ax.plot(truth_pos[0, 0], truth_pos[0, k], "o", color="k")
        ax.set_xlabel("x LVLH [m]")
        ax.set_ylabel(f"{lab} LVLH [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path)


def states_figure(t: np.ndarray, x: np.ndarray, path: Path, title: str) -> Path:
    fig, axes = new_figure(2, 1, size=(10, 6), sharex=True)
    for k in range(3):
        axes[0].plot(t / 60.0, x[:, k], label="xyz"[k])
        axes[1].plot(t / 60.0, x[:, 3 + k], label="xyz"[k])
    axes[0].set_ylabel("position [m]")
    axes[1].set_ylabel("velocity [m/s]")
    axes[1].set_xlabel("time [min]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path)


def impulses_figure(nodes_t: np.ndarray, dv_nlp: np.ndarray, dv_mpc: np.ndarray, path: Path,
                    title: str) -> Path:
    nT = dv_nlp.shape[0]
    fig, axes = new_figure(nT, 1, size=(10, 1.2 + 1.1 * nT), sharex=True)
    axes = np.atleast_1d(axes)
    w = 0.35 * (nodes_t[1] - nodes_t[0]) / 60.0
    for p in range(nT):
        ax = axes[p]
        ax.bar(nodes_t / 60.0 - w / 2, dv_nlp[p], width=w, color="tab:orange", label="NLP")
        ax.bar(nodes_t / 60.0 + w / 2, dv_mpc[p], width=w, color="tab:blue", label="MPC")
        ax.set_ylabel(f"thruster #{p + 1}\ndV_p [m/s]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [min]")
    fig.suptitle(title)
    return save_figure(fig, path)


def attitude_figure(t: np.ndarray, sigma: np.ndarray, w_bl_deg: np.ndarray, t_plan: np.ndarray,
                    sigma_plan: np.ndarray, sigmaf: np.ndarray, path: Path, title: str) -> Path:
    fig, axes = new_figure(2, 1, size=(10, 6), sharex=True)
    for k in range(3):
        ln, = axes[0].plot(t / 60.0, sigma[:, k], label=f"sigma_{k + 1} (truth)")
        axes[0].plot(t_plan / 60.0, sigma_plan[:, k], "--", color=ln.get_color(), lw=0.8)
        axes[0].axhline(sigmaf[k], color=ln.get_color(), ls=":", lw=0.7)
        axes[1].plot(t / 60.0, w_bl_deg[:, k], label=f"omega_B/L,{k + 1}")
    axes[0].set_ylabel("MRP sigma_B/L [-]\n(dashed: NLP; dotted: final target)")
    axes[1].set_ylabel("body rate [deg/s]")
    axes[1].set_xlabel("time [min]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path)


def wheels_figure(t_rw: np.ndarray, series: dict[str, tuple[np.ndarray, np.ndarray]],
                  h_max: float, hdot_max: float, path: Path, title: str) -> Path:
    """``series``: label -> (H (n, 3), Hdot (n, 3)) at ``t_rw`` (or (t, H, Hdot))."""
    fig, axes = new_figure(2, 1, size=(10, 6.5), sharex=True)
    styles = {0: "-", 1: "--", 2: ":"}
    for j, (label, val) in enumerate(series.items()):
        tt, H, Hd = val if len(val) == 3 else (t_rw, *val)
        for k in range(3):
            axes[0].plot(tt / 60.0, H[:, k], styles[j % 3], color=f"C{k}",
                         label=f"{label} axis {k + 1}")
            axes[1].plot(tt / 60.0, Hd[:, k], styles[j % 3], color=f"C{k}")
    for ax, lim, lab in ((axes[0], h_max, "H_rw [N m s]"), (axes[1], hdot_max,
                                                             "dH_rw/dt [N m]")):
        ax.axhline(lim, color="k", lw=0.7)
        ax.axhline(-lim, color="k", lw=0.7)
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylim(-3 * h_max, 3 * h_max)
    axes[1].set_ylim(-2 * hdot_max, 2 * hdot_max)
    # the axes keep the thesis's scale (3x / 2x the limits, black lines): say which curves
    # leave it, with their peaks, instead of clipping them silently
    for ax, idx, bound, unit in ((axes[0], 1, 3 * h_max, "N m s"),
                                 (axes[1], 2, 2 * hdot_max, "N m")):
        off = []
        for label, val in series.items():
            arr = np.asarray((val if len(val) == 3 else (t_rw, *val))[idx])
            peak = float(np.nanmax(np.abs(arr))) if arr.size else 0.0
            if peak > bound:
                off.append(f"{label} peak {peak:.3g} {unit}")
        if off:
            ax.text(0.99, 0.02, "off scale: " + "; ".join(off), transform=ax.transAxes,
                    ha="right", va="bottom", fontsize=7, color="0.25",
                    bbox={"facecolor": "white", "edgecolor": "0.8", "alpha": 0.85})
    axes[0].legend(loc="best", fontsize=6, ncol=3)
    axes[1].set_xlabel("time [min]")
    fig.suptitle(title)
    return save_figure(fig, path)
