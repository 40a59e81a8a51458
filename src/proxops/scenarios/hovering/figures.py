"""Figures of the hovering scenario (thesis Figs. 5.8-5.21).

* :func:`trajectory_figure`: hovering trajectory in the box (Figs. 5.8-5.11, one per e0);
* :func:`indicator_figure`: proximity indicators ``G_xz``, ``G_y`` (eqs. 5.47-5.50) and the
  impulses over the hovering phase (Figs. 5.12-5.13); the indicators are recomputed from the
  recorded states with the osculating leader orbit of each sample;
* :func:`sweep_figures`: the three parametric studies (Figs. 5.14-5.17 eccentricity,
  5.18-5.19 minimum impulse bit, 5.20-5.21 saturation).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from proxops.astro.relative import LeaderOrbit, state_to_d
from proxops.control.impulsive import HoverBox, ImpulseLimits, reach_in_plane, reach_out_of_plane
from proxops.report.figures import new_figure, save_figure

__all__ = ["indicator_figure", "indicators", "sweep_figures", "trajectory_figure"]

LABELS = {"event": "event-based", "event-reactive": "event-based (highly reactive)",
          "global": "global stable, tau_I = 5 deg", "global-30": "global stable, tau_I = 30 deg"}
COLORS = {"event": "tab:blue", "event-reactive": "tab:green", "global": "tab:red",
          "global-30": "tab:orange"}


def _box_edges(ax: Any, box: HoverBox, i: int, j: int) -> None:
    b = box.bounds
    lo_i, hi_i, lo_j, hi_j = b[2 * i], b[2 * i + 1], b[2 * j], b[2 * j + 1]
    ax.plot([lo_i, hi_i, hi_i, lo_i, lo_i], [lo_j, lo_j, hi_j, hi_j, lo_j], "k--", lw=0.8)


def trajectory_figure(t: np.ndarray, states: np.ndarray, impulses: Sequence[Any],
                      box: HoverBox, e0: float, path: str | Path, fig_no: str = "5.8-5.11") -> Path:
    """Hovering trajectory (thesis LVLH) with the box: in-plane x-z, x-y and y-z projections
    and a 3-D view; impulses marked."""
    p = np.asarray(states)[:, :3]
    fig = new_figure(1, 1, size=(11, 8))[0]
    fig.clear()
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], lw=0.7)
    b = box.bounds
    for yy in b[2:4]:
        for zz in b[4:6]:
            ax3.plot(b[0:2], [yy, yy], [zz, zz], "k--", lw=0.6)
    for xx in b[0:2]:
        for yy in b[2:4]:
            ax3.plot([xx, xx], [yy, yy], b[4:6], "k--", lw=0.6)
        for zz in b[4:6]:
            ax3.plot([xx, xx], b[2:4], [zz, zz], "k--", lw=0.6)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.invert_zaxis()
    imp_idx = np.searchsorted(np.asarray(t), [imp[0] - 1e-6 for imp in impulses]).astype(int)
    imp_idx = imp_idx[imp_idx < len(p)]
    for k, (i, j, name) in enumerate(((0, 2, "x-z (in-plane)"), (0, 1, "x-y"),
                                      (1, 2, "y-z"))):
        ax = fig.add_subplot(2, 2, k + 2)
        ax.plot(p[:, i], p[:, j], lw=0.7)
        if imp_idx.size:
            ax.plot(p[imp_idx, i], p[imp_idx, j], "r^", ms=5, label="impulse")
            ax.legend(loc="best")
        _box_edges(ax, box, i, j)
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
        if j == 2:
            ax.invert_yaxis()  # z points to the Earth: radial up is -z
        ax.set_title(name)
    fig.suptitle(f"Fig. {fig_no}: hovering phase trajectory, e0 = {e0:g} (thesis LVLH; "
                 "dashed: box)")
    return save_figure(fig, path)


def indicators(t: np.ndarray, nu: np.ndarray, states: np.ndarray, a: np.ndarray,
               e: np.ndarray, mu: float, box: HoverBox, limits: ImpulseLimits
               ) -> dict[str, np.ndarray]:
    """``G_xz``, ``L_xz``, ``G_y``, ``L_y`` at every sample (osculating orbit per sample)."""
    n = len(t)
    out = {k: np.full(n, np.nan) for k in ("G_xz", "L_xz", "G_y", "L_y")}
    for k in range(n):
        orb = LeaderOrbit(float(a[k]), float(e[k]), mu)
        d = state_to_d(states[k], float(nu[k]), orb)
        rxz = reach_in_plane(d, float(nu[k]), orb, box, limits)
        ry = reach_out_of_plane(d, float(nu[k]), orb, box, limits)
        out["G_xz"][k], out["L_xz"][k] = rxz.G, rxz.L
        out["G_y"][k], out["L_y"][k] = ry.G, ry.L
    return out


def indicator_figure(t: np.ndarray, ind: dict[str, np.ndarray], impulses: Sequence[Any],
                     period: float, e0: float, path: str | Path,
                     fig_no: str = "5.12-5.13") -> Path:
    """Proximity indicators and triggered impulses over the hovering phase (in orbits)."""
    fig, axes = new_figure(3, 1, size=(10, 8), sharex=True)
    orbits = np.asarray(t) / period
    axes[0].plot(orbits, ind["G_xz"], label="G_xz (in-plane)")
    axes[0].plot(orbits, ind["G_y"], label="G_y (out-of-plane)")
    axes[0].set_ylabel("G [m^2]")
    axes[0].legend(loc="best")
    axes[1].plot(orbits, ind["L_xz"], label="L_xz")
    axes[1].plot(orbits, ind["L_y"], label="L_y")
    axes[1].set_ylabel("L (window) [rad]")
    axes[1].legend(loc="best")
    for imp in impulses:
        tt, dv = imp[0], np.asarray(imp[2])
        for c, lab in ((0, "x"), (1, "y"), (2, "z")):
            if abs(dv[c]) > 0:
                axes[2].stem([tt / period], [100.0 * dv[c]], linefmt=f"C{c}-",
                             markerfmt=f"C{c}o", basefmt=" ", label=lab)
    h, lab = axes[2].get_legend_handles_labels()
    uniq = dict(zip(lab, h))
    if uniq:
        axes[2].legend(uniq.values(), uniq.keys(), loc="best")
    axes[2].set_ylabel("impulse [cm/s]")
    axes[2].set_xlabel("time in the hovering phase [leader orbits]")
    fig.suptitle(f"Fig. {fig_no}: admissible-set proximity indicators and impulses, e0 = "
                 f"{e0:g}")
    return save_figure(fig, path)


# ---------------------------------------------------------------------------------------------
# sweeps

def _rows(records: list[dict[str, Any]], key: str) -> tuple[np.ndarray, dict[str, dict]]:
    xs, per = [], {}
    for rec in records:
        res = rec.get("result") or {}
        if not res.get("controllers"):
            continue
        xs.append(rec["params"][key])
        for kind, m in res["controllers"].items():
            per.setdefault(kind, {})
            for mk, mv in m.items():
                if isinstance(mv, int | float) and not isinstance(mv, bool):
                    per[kind].setdefault(mk, []).append(mv)
    return np.asarray(xs, float), {k: {mk: np.asarray(v, float) for mk, v in d.items()}
                                   for k, d in per.items()}


def _lines(ax: Any, x: np.ndarray, per: dict, metric: str, scale: float = 1.0,
           kinds: Sequence[str] | None = None, style: str = "o-", suffix: str = "",
           positive: bool = False) -> int:
    """Plot ``metric`` per controller; with ``positive`` (a log axis) the values <= 0 are left
    out instead of being drawn as spikes to the axis edge. Returns how many were left out."""
    left_out = 0
    for kind in kinds or per:
        if kind in per and metric in per[kind] and len(per[kind][metric]) == len(x):
            y = scale * per[kind][metric]
            if positive:
                left_out += int(np.sum(y <= 0))
                y = np.where(y > 0, y, np.nan)
            ax.plot(x, y, style, ms=3, color=COLORS.get(kind),
                    label=LABELS.get(kind, kind) + suffix)
    return left_out


def sweep_figures(study: str, records: list[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """The figures of one study (see the module docstring); returns the paths."""
    out = Path(out_dir)
    key = {"hovering-eccentricity": "e0", "hovering-min-impulse": "dv_min_m_s",
           "hovering-saturation": "dv_max_m_s"}[study]
    x, per = _rows(records, key)
    if x.size == 0:
        return []
    xs = x if key == "e0" else 100.0 * x
    xlabel = {"e0": "initial leader eccentricity e0",
              "dv_min_m_s": "minimum impulse bit [cm/s]",
              "dv_max_m_s": "saturation [cm/s]"}[key]
    logx = key != "e0"
    ev = ("event", "event-reactive")
    paths = []

    def finish(fig: Any, axes: Any, name: str, title: str) -> None:
        for ax in np.atleast_1d(axes):
            if logx:
                ax.set_xscale("log")
            ax.legend(loc="best")
            ax.grid(alpha=0.3)
        np.atleast_1d(axes)[-1].set_xlabel(xlabel)
        fig.suptitle(title)
        paths.append(save_figure(fig, out / name))

    if study == "hovering-eccentricity":
        fig, ax = new_figure(2, 1, size=(9, 6), sharex=True)
        _lines(ax[0], xs, per, "single_impulse_triggers", kinds=ev)
        ax[0].set_ylabel("single-impulse triggers")
        _lines(ax[1], xs, per, "global_calls", kinds=ev)
        ax[1].set_ylabel("global controller calls")
        finish(fig, ax, "fig5_14_triggers.png",
               "Fig. 5.14: triggers of the event-based controller")
        fig, ax = new_figure(1, 1, size=(9, 4))
        _lines(ax, xs, per, "time_in_box_pct")
        ax.set_ylabel("time inside the box [%]")
        finish(fig, ax, "fig5_15_time_in_box.png",
               "Fig. 5.15: satisfaction of the hovering-box constraints")
        fig, ax = new_figure(2, 1, size=(9, 6), sharex=True)
        _lines(ax[0], xs, per, "impulses_executed")
        ax[0].set_ylabel("impulses executed")
        _lines(ax[1], xs, per, "impulses_computed", kinds=("global", "global-30"))
        ax[1].set_ylabel("impulses computed")
        finish(fig, ax, "fig5_16_impulses.png", "Fig. 5.16: number of impulses")
        fig, ax = new_figure(1, 1, size=(9, 4.5))
        zero = _lines(ax, xs, per, "fuel_m_s", scale=100.0, positive=True)
        zero += _lines(ax, xs, per, "fuel_computed_m_s", scale=100.0,
                       kinds=("global", "global-30"), style="x:",
                       suffix=" (computed, before nullification)", positive=True)
        ax.set_ylabel("sum of impulse L1 norms [cm/s]")
        ax.set_yscale("log")
        if zero:  # a case without any impulse has no point on the log axis: say so
            ax.text(0.99, 0.02, f"{zero} point(s) of 0 cm/s (no impulse) not drawn",
                    transform=ax.transAxes, ha="right", va="bottom", fontsize=8)
        finish(fig, ax, "fig5_17_fuel.png", "Fig. 5.17: fuel consumption")
        return paths
    n1, n2 = ("5.18", "5.19") if study == "hovering-min-impulse" else ("5.20", "5.21")
    fig, ax = new_figure(2, 1, size=(9, 6), sharex=True)
    _lines(ax[0], xs, per, "time_in_box_pct")
    ax[0].set_ylabel("time inside the box [%]")
    _lines(ax[1], xs, per, "fuel_m_s", scale=100.0)
    ax[1].set_ylabel("total dV (L1) [cm/s]")
    finish(fig, ax, f"fig{n1.replace('.', '_')}_box_and_fuel.png",
           f"Fig. {n1}: box-constraint satisfaction and fuel")
    fig, ax = new_figure(2, 1, size=(9, 6), sharex=True)
    _lines(ax[0], xs, per, "single_impulse_triggers", kinds=ev)
    ax[0].set_ylabel("single-impulse triggers")
    _lines(ax[1], xs, per, "global_calls", kinds=ev)
    ax[1].set_ylabel("global controller calls")
    finish(fig, ax, f"fig{n2.replace('.', '_')}_triggers.png",
           f"Fig. {n2}: triggers of the event-based controller")
    return paths
