"""Figures of an IBS deorbit run, after the paper's Figs. 11-15."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from proxops.report.figures import new_figure, save_figure

__all__ = ["CAPTIONS", "captioned", "mission_figures"]

#: report caption of each figure file (stem), naming the paper's figure it reproduces
CAPTIONS: dict[str, str] = {
    "fig11_altitude_force": "Target altitude, osculating and full-orbit mean, and beam force "
                            "with its noise (paper Fig. 11)",
    "fig12_relative": "Virtual relative state x_V at the control instants inside the position "
                      "polytope X (paper Fig. 12)",
    "fig13_controls": "Cold-gas on-times and in-track control around an out-of-plane firing "
                      "(paper Fig. 13: a 500-min window)",
    "fig14_rate": "Target angular rate |omega_T| (paper Fig. 14)",
    "fig15_fuel": "Fuel used by the ion beams and the two cold-gas thrusters (paper Fig. 15)",
}


def centred_orbit_average(t_days: np.ndarray, trailing_mean_km: np.ndarray,
                          record_every: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Centred full-orbit average of the semi-major axis from the mission's trailing mean.

    The mission's ``mean_altitude_km`` at sample i is the mean of the last k osculating
    values (k samples per orbit, the window of its re-tune and end criteria); that is the
    centred average at the window's middle, ``t_i - (k - 1) dt / 2``. The first k - 1 samples
    (window still filling: it starts at the osculating 843 km of Table 7 and falls ~9 km in
    the first orbit) have no complete window and are dropped. ``record_every``: samples kept
    by the recorder (one control instant in ``record_every``).
    """
    from proxops.astro.constants import DAY, MU_EARTH, R_EARTH

    t = np.asarray(t_days, float)
    h = np.asarray(trailing_mean_km, float)
    if t.size < 2:
        return t[:0], h[:0]
    dt = float(np.median(np.diff(t))) * DAY / max(int(record_every), 1)  # control interval
    a = R_EARTH + 1e3 * float(h[-1] if h.size < 50 else np.median(h[:50]))
    k = max(1, round(2.0 * np.pi * np.sqrt(a**3 / MU_EARTH) / dt))
    start = int(np.searchsorted(t, t[0] + (k - 1) * dt / DAY - 1e-12))
    return t[start:] - 0.5 * (k - 1) * dt / DAY, h[start:]


_ENVELOPE_BINS = 1500  # a long series is drawn as its min-max band per bin (finer than pixels)


def envelope(t: np.ndarray, y: np.ndarray, bins: int = _ENVELOPE_BINS
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t_edges, lo, hi)``: the min and max of ``y`` over ``bins`` consecutive runs of
    samples, each run drawn from its first to its last time (``t_edges`` repeats them, so a
    ``fill_between`` of the result covers every sample's value at its time to within a bin).

    What a 0.3-pt line through 120k noisy samples draws at screen resolution, at a small
    fraction of the drawing cost (issue 10, session 6: Fig. 11 took 1.9 s per mission).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    n = t.size
    idx = np.linspace(0, n, min(bins, n) + 1).astype(int)
    lo = np.minimum.reduceat(y, idx[:-1])
    hi = np.maximum.reduceat(y, idx[:-1])
    t0, t1 = t[idx[:-1]], t[idx[1:] - 1]
    return (np.column_stack([t0, t1]).ravel(), np.repeat(lo, 2), np.repeat(hi, 2))


def _band_or_line(ax: Any, t: np.ndarray, y: np.ndarray, *, lw: float, **kw: Any) -> None:
    """A line for a short series, its min-max band (:func:`envelope`) for a long one."""
    if t.size <= 4 * _ENVELOPE_BINS:
        ax.plot(t, y, lw=lw, **kw)
        return
    te, lo, hi = envelope(t, y)
    ax.fill_between(te, lo, hi, lw=lw, edgecolor=kw.get("color"), **kw)


def _fig11(ts: dict[str, np.ndarray], path: Path) -> Path:
    fig, (a1, a2) = new_figure(2, 1, size=(9, 6), sharex=True)
    t = ts["t_days"]
    _band_or_line(a1, t, ts["altitude_km"], lw=0.4, color="0.6", label="osculating")
    tc, avg = centred_orbit_average(t, ts["mean_altitude_km"])
    if tc.size:
        a1.plot(tc, avg, lw=1.2, label="mean (centred full-orbit average of a)")
    else:  # a run shorter than one orbit has no complete averaging window
        a1.text(0.5, 0.05, "no full-orbit mean: the run is shorter than one orbit",
                transform=a1.transAxes, ha="center", fontsize=8, color="0.3")
    a1.set_ylabel("target altitude [km]")
    a1.legend()
    force = ts["beam_force"] * ts.get("beam_scale", 1.0)  # with the +-5 % beam noise
    _band_or_line(a2, t, 1e3 * force, lw=0.3, color="tab:blue")
    a2.set_ylabel("beam force on target [mN]")
    a2.set_xlabel("time [days]")
    a1.set_title("Fig. 11: target altitude and beam force")
    return save_figure(fig, path)


def _fig12(ts: dict[str, np.ndarray], X: Any, path: Path) -> Path:
    fig, (a1, a2) = new_figure(1, 2, size=(11, 5))
    x = ts["x"]
    a1.scatter(x[:, 1], x[:, 0], s=0.5, alpha=0.3)
    a1.set_xlabel("x_V in-track [m]")
    a1.set_ylabel("x_V radial [m]")
    a2.scatter(x[:, 1], x[:, 2], s=0.5, alpha=0.3)
    a2.set_xlabel("x_V in-track [m]")
    a2.set_ylabel("x_V out-of-plane [m]")
    if X is not None:
        _draw_cone_section(a1, X, (1, 0))
        _draw_cone_section(a2, X, (1, 2))
    for a in (a1, a2):
        a.set_aspect("equal", adjustable="datalim")
    fig.suptitle("Fig. 12: virtual state at the control instants, with the position polytope")
    return save_figure(fig, path)


def _draw_cone_section(ax: Any, X: Any, axes: tuple[int, int]) -> None:
    """Outline of the section of the position polytope in a coordinate plane (by support)."""
    angles = np.linspace(0.0, 2.0 * np.pi, 181)
    pts = []
    for a in angles:
        d = np.zeros(6)
        d[axes[0]], d[axes[1]] = np.cos(a), np.sin(a)
        # maximise along d within X restricted to the plane (other positions 0, velocity free)
        _, arg = X.support(d)
        if arg is not None:
            pts.append((arg[axes[0]], arg[axes[1]]))
    if pts:
        p = np.array([*pts, pts[0]])
        ax.plot(p[:, 0], p[:, 1], color="tab:red", lw=1.0, label="X (projection)")
        ax.legend(loc="upper right")


def _fig13(ts: dict[str, np.ndarray], path: Path) -> Path:
    fig, axes = new_figure(3, 1, size=(9, 7), sharex=True)
    t_min = ts["t_days"] * 1440.0
    fired = np.flatnonzero(ts["on_time_z"] > 0)
    centre = t_min[fired[len(fired) // 2]] if fired.size else t_min[len(t_min) // 2]
    sel = np.abs(t_min - centre) <= 250.0
    tt = t_min[sel] - centre
    axes[0].step(tt, ts["on_time_x"][sel], where="post")
    axes[0].set_ylabel("radial CGT on [s]")
    axes[1].step(tt, ts["u"][sel, 1], where="post")
    axes[1].set_ylabel("u_y [m/min^2]")
    axes[2].step(tt, ts["on_time_z"][sel], where="post")
    axes[2].set_ylabel("out-of-plane CGT on [s]")
    axes[2].set_xlabel("time from the centre of the window [min]")
    # the paper's window is 500 min; a shorter run shows what it has
    span = float(tt.max() - tt.min()) if tt.size else 0.0
    where = "an out-of-plane firing" if fired.size else "the run's middle (no out-of-plane firing)"
    axes[0].set_title(f"Fig. 13: control over {span:.0f} min around {where} "
                      "(paper: 500 min)")
    return save_figure(fig, path)


def _fig14(ts: dict[str, np.ndarray], path: Path) -> Path:
    fig, ax = new_figure(1, 1, size=(9, 4))
    ax.plot(ts["t_days"], ts["target_rate_deg_s"], lw=0.5)
    ax.set_xlabel("time [days]")
    ax.set_ylabel("|omega_T| [deg/s]")
    ax.set_title("Fig. 14: target angular rate")
    return save_figure(fig, path)


def _fig15(ts: dict[str, np.ndarray], path: Path) -> Path:
    fig, ax = new_figure(1, 1, size=(9, 4))
    t = ts["t_days"]
    ax.plot(t, ts["fuel_ion_kg"], label="ion beams (ITT + ICT)")
    ax.plot(t, ts["fuel_cg_radial_kg"], label="radial CGT")
    ax.plot(t, ts["fuel_cg_out_of_plane_kg"], label="out-of-plane CGT")
    ax.set_xlabel("time [days]")
    ax.set_ylabel("fuel used [kg]")
    ax.legend()
    ax.set_title("Fig. 15: fuel consumption")
    return save_figure(fig, path)


def captioned(paths: list[Path]) -> list[tuple[Path, str]]:
    """``(path, caption)`` pairs for :func:`proxops.report.html.build_report` (see
    :data:`CAPTIONS`; an unknown file keeps its name)."""
    return [(p, CAPTIONS.get(Path(p).stem, Path(p).stem.replace("_", " "))) for p in paths]


def mission_figures(ts: dict[str, np.ndarray], figures_dir: str | Path, X: Any = None
                    ) -> list[Path]:
    """Write the five figures of a run; returns their paths."""
    d = Path(figures_dir)
    d.mkdir(parents=True, exist_ok=True)
    if len(ts.get("t_days", ())) == 0:
        return []
    return [_fig11(ts, d / "fig11_altitude_force.png"), _fig12(ts, X, d / "fig12_relative.png"),
            _fig13(ts, d / "fig13_controls.png"), _fig14(ts, d / "fig14_rate.png"),
            _fig15(ts, d / "fig15_fuel.png")]
