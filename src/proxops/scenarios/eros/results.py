"""Navigation metrics beside the thesis's Tables 6.9-6.12, figures and the results folder."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from proxops.estimation.sensors import DEG_PER_H
from proxops.report.figures import new_figure, save_figure
from proxops.report.html import build_report
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.navigation import NavigationRun
from proxops.scenarios.eros.scenario_file import navigation_tables
from proxops.sim.results import RunFolder

__all__ = ["REQUIRED_SUMMARY_KEYS", "THESIS", "navigation_metrics", "run_eros_navigation",
           "write_navigation_results"]

REQUIRED_SUMMARY_KEYS = ("position_error_mean_m", "position_error_max_m", "radial_error_mean_m",
                         "attitude_error_max_deg", "gyro_bias_error_deg_h", "gravity_error_pct")

RELEVANT = ("C20", "C22", "S22", "C31", "C33", "S31", "S33", "C40", "C42", "C44", "S42", "S44")
"""The thesis's relevant coefficients (|C|, |S| > 2e-3; notes 1.4, P14)."""

THESIS = {
    # Table 6.9 (i0 = 90 deg): mean / max over days 1-14, mean / max over days 13-14 [m]
    "radial": (1.7455, 12.243, 1.3531, 6.2559),
    "tangential": (14.067, 136.37, 9.0449, 33.459),
    "normal": (9.7575, 80.250, 8.4733, 26.227),
    "total": (19.023, 152.53, 13.936, 34.780),
    # Table 6.11 [deg] and [deg/h]
    "pitch": (0.0239, 0.2318, 0.0153, 0.0587),
    "roll": (0.0166, 0.1363, 0.0143, 0.0447),
    "yaw": (0.0426, 0.3857, 0.0191, 0.0899),
    "gyro_bias": (0.0014, 0.1265, 0.0025, 0.0026),
    # Table 6.10: bias / 1-sigma, days 1-14 then 13-14
    "pixel_row": (0.1019, 2.4239, -0.0696, 1.5749),
    "pixel_col": (-0.1121, 1.7373, -0.2088, 1.4419),
    "range": (0.0158, 4.2282, 0.0598, 4.4095),
    # Table 6.12 (the gyro rows are deg/h)
    "star_1": (-2.125e-8, 7.851e-6, -1.052e-7, 9.128e-6),
    "star_2": (8.334e-8, 7.830e-6, -9.768e-8, 8.528e-6),
    "star_3": (-6.633e-8, 7.945e-6, -7.879e-8, 8.469e-6),
    "gyro_1": (-4.345e-4, 0.0510, 5.291e-4, 0.0509),
    "gyro_2": (4.590e-4, 0.0541, -1.160e-3, 0.0548),
    "gyro_3": (-2.734e-3, 0.0559, -4.179e-3, 0.0603),
    # Table 6.14, i0 = 90 deg: final error [%]
    "final_pct": {"C20": 0.1482, "C22": 0.1400, "S22": 7.3956, "C31": 11.943, "C33": 73.011,
                  "S31": 21.608, "S33": 0.1352},
}


def _windows(t: np.ndarray, days: float) -> tuple[np.ndarray, np.ndarray]:
    """All samples, and the last two days (days 13-14 for 14 days; last 1/7 if shorter)."""
    last = 2.0 * 86400.0 if days >= 4.0 else days * 86400.0 / 7.0
    return np.ones(t.shape, bool), t > t[-1] - last


def navigation_metrics(run: NavigationRun, days: float) -> dict[str, Any]:
    """The navigation errors and residual statistics of Tables 6.9-6.12 (this run)."""
    full, tail = _windows(run.t, days)
    out: dict[str, Any] = {}
    rtn = np.abs(run.pos_err_rtn)
    tot = np.linalg.norm(run.pos_err_rtn, axis=1)
    cols = {"radial": rtn[:, 0], "tangential": rtn[:, 1], "normal": rtn[:, 2], "total": tot}
    # attitude error components about the body axes; with sigma_B/O ~ 0, x_B is radial (yaw,
    # about the boresight), y_B in-track (pitch), z_B orbit normal (roll) (notes P28)
    ang = np.degrees(np.abs(run.att_err))
    cols.update({"yaw": ang[:, 0], "pitch": ang[:, 1], "roll": ang[:, 2],
                 "gyro_bias": np.linalg.norm(run.bias_err, axis=1) / DEG_PER_H})
    for k, v in cols.items():
        out[k] = (float(v[full].mean()), float(v[full].max()), float(v[tail].mean()),
                  float(v[tail].max()))
    rt = run.orb_residuals["t"]
    pf, pt = _windows(rt, days) if len(rt) else (np.zeros(0, bool),) * 2
    pix, rng = run.orb_residuals["pixel"], run.orb_residuals["range"]
    for name, v in (("pixel_row", pix[:, 0] if len(pix) else pix), ("pixel_col", pix[:, 1]
                                                                      if len(pix) else pix),
                    ("range", rng)):
        out[name] = ((float(v[pf].mean()), float(v[pf].std()), float(v[pt].mean()),
                      float(v[pt].std())) if len(v) else (np.nan,) * 4)
    af, at = _windows(run.t_att, days)
    for i in range(3):
        s = run.att_residuals[:, i]
        g = run.att_residuals[:, 3 + i] / DEG_PER_H
        out[f"star_{i + 1}"] = (float(s[af].mean()), float(s[af].std()), float(s[at].mean()),
                                float(s[at].std()))
        out[f"gyro_{i + 1}"] = (float(g[af].mean()), float(g[af].std()), float(g[at].mean()),
                                float(g[at].std()))
        if run.star_scale is not None and len(run.star_scale) == len(s):
            # in the noise MRP's units: divided by 1 + |sigma|^2 (star_noise_scale)
            sn = s / run.star_scale
            out[f"star_scaled_{i + 1}"] = (float(sn[af].mean()), float(sn[af].std()),
                                           float(sn[at].mean()), float(sn[at].std()))
    names = run.coefficient_names
    final = run.coef_orb[-1]
    out["gravity_error_pct"] = {n: float(100 * abs(final[i] - run.truth_coefficients[i])
                                         / abs(run.truth_coefficients[i]))
                                for i, n in enumerate(names) if n in RELEVANT}
    att_names = ("C20", "C21", "C22", "S21", "S22")
    out["gravity_error_pct_attitude_filter"] = {
        n: float(100 * abs(run.coef_att[-1, i] - run.truth_coefficients_att[i])
                 / abs(run.truth_coefficients_att[i])) for i, n in enumerate(att_names)
        if n in RELEVANT}
    return out


def _fig_position(run: NavigationRun, path: Path) -> Path:
    fig, axes = new_figure(4, 1, size=(10, 8), sharex=True)
    d = run.t / 86400.0
    for k, lab in enumerate(("radial", "tangential", "normal")):
        axes[k].plot(d, run.pos_err_rtn[:, k], lw=0.5)
        axes[k].set_ylabel(f"{lab} [m]")
    axes[3].plot(d, np.linalg.norm(run.pos_err_rtn, axis=1), lw=0.5, color="k")
    axes[3].set_ylabel("total [m]")
    axes[3].set_xlabel("time [days]")
    axes[0].set_title("Position navigation error in the orbital frame O (thesis Fig. 6.14)")
    return save_figure(fig, path)


def _fig_attitude(run: NavigationRun, path: Path) -> Path:
    fig, axes = new_figure(4, 1, size=(10, 8), sharex=True)
    d = run.t / 86400.0
    for k, lab in enumerate(("yaw (x_B)", "pitch (y_B)", "roll (z_B)")):
        axes[k].plot(d, np.degrees(run.att_err[:, k]), lw=0.5)
        axes[k].set_ylabel(f"{lab} [deg]")
    axes[3].plot(d, run.bias_err / DEG_PER_H, lw=0.7)
    axes[3].set_ylabel("gyro bias err [deg/h]")
    axes[3].set_xlabel("time [days]")
    axes[0].set_title("Attitude navigation error and gyro-bias error (thesis Fig. 6.16)")
    return save_figure(fig, path)


def _fig_gravity(run: NavigationRun, names: tuple[str, ...], path: Path, title: str) -> Path:
    fig, axes = new_figure(len(names), 1, size=(10, 2.0 * len(names)), sharex=True)
    axes = np.atleast_1d(axes)
    d = run.t / 86400.0
    for ax, n in zip(axes, names, strict=True):
        i = run.coefficient_names.index(n)
        m, s = run.coef_orb[:, i], run.coef_orb_sd[:, i]
        ax.plot(d, m, label="orbit UKF")
        ax.plot(d, m + s, "k-.", lw=0.5)
        ax.plot(d, m - s, "k-.", lw=0.5, label="1-sigma")
        ax.axhline(run.truth_coefficients[i], color="r", ls="--", label="NEAR15A")
        if n in ("C20", "C22", "S22"):
            j = ("C20", "C21", "C22", "S21", "S22").index(n)
            ax.plot(d, run.coef_att[:, j], lw=0.6, alpha=0.7, label="attitude UKF")
        ax.set_ylabel(n)
        tv = run.truth_coefficients[i]
        ax.set_ylim(tv - 4 * max(abs(tv), 2e-3), tv + 4 * max(abs(tv), 2e-3))
    axes[0].legend(loc="upper right", fontsize=7, ncol=4)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time [days]")
    return save_figure(fig, path)


def _fig_residuals(run: NavigationRun, path: Path) -> Path:
    fig, axes = new_figure(2, 2, size=(10, 6))
    pix, rng = run.orb_residuals["pixel"], run.orb_residuals["range"]
    axes[0, 0].hist(pix.ravel(), bins=60)
    axes[0, 0].set_xlabel("pixel residual [px]")
    axes[0, 1].hist(rng, bins=60)
    axes[0, 1].set_xlabel("range residual [m]")
    # the attitude histograms span the central 99.9 % (the first minutes' transient would
    # otherwise set the range); the count outside is named in the label
    star, star_label = run.att_residuals[:, :3], "star-tracker MRP residual [1e-6]"
    if run.star_scale is not None and len(run.star_scale) == len(star):
        # in the noise MRP's units (sd 7.0e-6 for Table 6.2): the raw residual's spread
        # varies with the attitude by (1 + |sigma|^2), which makes its histogram heavy-tailed
        star = star / run.star_scale[:, None]
        star_label = "star-tracker residual / (1 + |sigma|^2) [1e-6]"
    for ax, vals, label in ((axes[1, 0], star.ravel() * 1e6, star_label),
                            (axes[1, 1], run.att_residuals[:, 3:].ravel() / DEG_PER_H,
                             "gyro residual [deg/h]")):
        if vals.size:
            lo, hi = np.percentile(vals, [0.05, 99.95])
            out = int(np.sum((vals < lo) | (vals > hi)))
            ax.hist(vals, bins=60, range=(lo, hi))
            label += f" ({out} outside)"
        ax.set_xlabel(label)
    for ax in axes[:, 0]:
        ax.set_ylabel("count")
    axes[0, 0].set_title("Filter innovations (thesis Figs. 6.15, 6.17)")
    return save_figure(fig, path)


#: unit and statistic of each row of the thesis comparison table (Tables 6.9-6.12)
TABLE_UNITS: dict[str, tuple[str, str]] = {
    **{k: ("m", "mean / max") for k in ("radial", "tangential", "normal", "total")},
    **{k: ("deg", "mean / max") for k in ("pitch", "roll", "yaw")},
    "gyro_bias": ("deg/h", "mean / max"),
    "pixel_row": ("px", "bias / 1-sigma"), "pixel_col": ("px", "bias / 1-sigma"),
    "range": ("m", "bias / 1-sigma"),
    **{f"star_{i}": ("MRP (-)", "bias / 1-sigma") for i in (1, 2, 3)},
    **{f"gyro_{i}": ("deg/h", "bias / 1-sigma") for i in (1, 2, 3)},
}


def _last_window_label(days: float) -> str:
    """The span of :func:`_windows`'s second window, as the table heading states it."""
    last = 2.0 if days >= 4.0 else days / 7.0
    return f"last {last:g} days" if last >= 0.1 else f"last {last * 24.0:.2g} h"


def _table_rows(m: dict[str, Any], days: float = 14.0) -> list[dict[str, Any]]:
    rows = []
    tail = f"run: {_last_window_label(days)}"
    for k in ("radial", "tangential", "normal", "total", "pitch", "roll", "yaw", "gyro_bias",
              "pixel_row", "pixel_col", "range", "star_1", "star_2", "star_3", "gyro_1",
              "gyro_2", "gyro_3"):
        a, b = m[k], THESIS[k]
        unit, stat = TABLE_UNITS[k]
        rows.append({"quantity": k, "unit": unit, "statistic": stat,
                     f"run: all {days:g} days": f"{a[0]:.4g} / {a[1]:.4g}",
                     "thesis: days 1-14": f"{b[0]:.4g} / {b[1]:.4g}",
                     tail: f"{a[2]:.4g} / {a[3]:.4g}",
                     "thesis: days 13-14": f"{b[2]:.4g} / {b[3]:.4g}"})
    return rows


def write_navigation_results(cfg: NavigationConfig, run: NavigationRun, out_dir: str | Path,
                             wall_s: float, complete: bool = True, figures: bool = True
                             ) -> tuple[RunFolder, dict[str, Any]]:
    """Results folder of one navigation run: config, summary, time series, figures, report.
    ``complete=False`` marks a snapshot of a run still going (``days_completed``);
    ``figures=False`` writes only config, summary and time series (the daily snapshots)."""
    folder = RunFolder(out_dir)
    folder.write_config(navigation_tables(cfg))  # re-runnable with --config
    done_days = float(run.t[-1] / 86400.0)
    m = navigation_metrics(run, done_days if not complete else cfg.days)
    to = run.timing
    summary: dict[str, Any] = {
        "scenario": "eros-navigation", "inclination_deg": cfg.inclination_deg,
        "days": cfg.days, "seed": cfg.seed, "complete": complete,
        "days_completed": done_days,
        "position_error_mean_m": m["total"][0], "position_error_max_m": m["total"][1],
        "position_error_mean_last2d_m": m["total"][2],
        "radial_error_mean_m": m["radial"][0],
        "attitude_error_max_deg": max(m["pitch"][1], m["roll"][1], m["yaw"][1]),
        "attitude_error_mean_deg": {k: m[k][0] for k in ("pitch", "roll", "yaw")},
        "gyro_bias_error_deg_h": m["gyro_bias"][2],
        "gyro_bias_error_mean_all_deg_h": m["gyro_bias"][0],
        "gravity_error_pct": m["gravity_error_pct"],
        "gravity_error_pct_attitude_filter": m["gravity_error_pct_attitude_filter"],
        "residuals": {k: m[k] for k in ("pixel_row", "pixel_col", "range", "star_1", "star_2",
                                        "star_3", "gyro_1", "gyro_2", "gyro_3")},
        "star_residuals_noise_units": {k: m[k] for k in ("star_scaled_1", "star_scaled_2",
                                                         "star_scaled_3") if k in m},
        "star_noise_sd": float(np.sqrt(cfg.tuning.star_variance)),
        "metrics_vs_thesis": {k: {"run": m[k], "thesis": THESIS[k]} for k in THESIS
                              if k != "final_pct"},
        "landmarks_per_update_mean": float(run.n_landmarks.mean()),
        "updates_without_landmarks": int((run.n_landmarks == 0).sum()),
        "radius_min_m": float(run.radius.min()), "radius_max_m": float(run.radius.max()),
        "orbit_ukf_ms": {"median": 1e3 * float(np.median(to["orbit_ukf"])),
                         "max": 1e3 * float(to["orbit_ukf"].max())},
        "attitude_ukf_ms": {"median": 1e3 * float(np.median(to["attitude_ukf"])),
                            "max": 1e3 * float(to["attitude_ukf"].max())},
        "covariance_repairs": run.repairs,
        "wall_s": wall_s,
    }
    def series() -> None:
        cols: dict[str, np.ndarray] = {"t": run.t, "pos_err_rtn": run.pos_err_rtn,
                                       "att_err": run.att_err, "bias_err": run.bias_err,
                                       "n_landmarks": run.n_landmarks, "radius": run.radius,
                                       "torque": run.torque, "thrust": run.thrust}
        for i, n in enumerate(run.coefficient_names):
            cols[f"est_{n}"] = run.coef_orb[:, i]
            cols[f"sd_{n}"] = run.coef_orb_sd[:, i]
        for i, n in enumerate(("C20", "C21", "C22", "S21", "S22")):
            cols[f"est_att_{n}"] = run.coef_att[:, i]
            cols[f"sd_att_{n}"] = run.coef_att_sd[:, i]
        if run.rate_err is not None:
            cols["rate_err"] = run.rate_err
        if run.repairs_series is not None:
            cols["repairs"] = run.repairs_series
        folder.write_timeseries(cols, units={"t": "s", "pos_err_rtn": "m", "att_err": "rad",
                                             "bias_err": "rad/s", "radius": "m", "torque": "N m",
                                             "thrust": "m/s^2", "rate_err": "rad/s"})

    def report() -> None:
        figs = [
            (_fig_position(run, folder.figure_path("fig6_14_position_error")),
             "Position navigation error in RTN (thesis Fig. 6.14, Table 6.9)"),
            (_fig_attitude(run, folder.figure_path("fig6_16_attitude_error")),
             "Attitude error and gyro-bias error (thesis Fig. 6.16, Table 6.11)"),
            (_fig_gravity(run, ("C20", "C22", "S22"), folder.figure_path("fig6_22_gravity_deg2"),
                          "Second-order coefficients (thesis Fig. 6.22 right)"),
             "Degree-2 coefficients: estimate, 1-sigma, NEAR15A truth"),
            (_fig_gravity(run, ("C31", "C33", "S31", "S33", "C40", "C42", "C44", "S42", "S44"),
                          folder.figure_path("fig6_23_gravity_deg34"),
                          "Relevant third- and fourth-order coefficients (thesis Fig. 6.23)"),
             "Relevant degree-3 and 4 coefficients"),
            (_fig_residuals(run, folder.figure_path("fig6_15_17_residuals")),
             "Innovation histograms (thesis Figs. 6.15, 6.17)"),
        ]
        text = ("Truth: NEAR15A 15x15 gravity, Sun, SRP, five-mass gravity-gradient torque, "
                f"first-order actuator transient. Orbit UKF ({(cfg.n_orbit_filter + 1) ** 2 + 2} "
                f"states, degree {cfg.n_orbit_filter} field, {cfg.tuning.orbit_process} process, "
                f"thrust lag {cfg.orbit_actuator_lag:g} 1/s; the thesis's: 27, 4, euler, 0) every "
                f"{cfg.dt_orbit:g} s with up to {cfg.max_landmarks} landmarks (camera + LIDAR) of "
                f"{cfg.landmarks} on the 1708-plate model; attitude UKF (14 states) every "
                f"{cfg.dt_attitude:g} s. Control: {cfg.attitude_control} attitude hold and "
                f"{cfg.orbit_control} orbit guidance on the estimates (not the thesis's MPC). "
                "Table: mean / max of the errors and bias / 1-sigma of the residuals.")
        build_report(folder.path, f"Eros navigation, i0 = {cfg.inclination_deg:g} deg, "
                     f"{cfg.days:g} days", {k: v for k, v in summary.items()
                                             if k != "metrics_vs_thesis"}, figures=figs,
                     sections=[("Scenario", text)],
                     tables=[("Navigation errors and residuals vs thesis Tables 6.9-6.12",
                              _table_rows(m, cfg.days))])

    # outputs first, summary.json last (the run-folder rule of proxops.sim.results)
    folder.write_outputs(summary, [series, report] if figures else [series],
                         required_keys=REQUIRED_SUMMARY_KEYS)
    return folder, summary


def run_eros_navigation(cfg: NavigationConfig, out_dir: str | Path, quiet: bool = False
                        ) -> tuple[RunFolder, dict[str, Any]]:
    """Simulate and write the results folder."""
    import time

    from proxops.scenarios.eros.navigation import simulate_navigation

    w0 = time.perf_counter()

    def progress(i: int, n: int) -> None:
        if not quiet and (i % 2400 == 0 or i == n):
            print(f"eros-navigation: {i}/{n} orbit-filter steps, "
                  f"{time.perf_counter() - w0:.0f} s", flush=True)

    def snapshot(partial) -> None:
        # a long run keeps what it computed: the folder is rewritten every simulated day
        # (summary and time series only: the figures and report are drawn at the end)
        write_navigation_results(cfg, partial, out_dir, time.perf_counter() - w0,
                                 complete=False, figures=False)

    run = simulate_navigation(cfg, progress=progress, snapshot=snapshot)
    return write_navigation_results(cfg, run, out_dir, time.perf_counter() - w0)
