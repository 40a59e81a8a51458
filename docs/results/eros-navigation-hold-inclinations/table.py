"""Headline figures of `proxops run eros-navigation` results folders as markdown rows
(one column per folder), for docs/RESULTS.md's inclination table.

Usage: python table.py DIR [DIR ...]
"""
import json
import sys

S = [json.load(open(f"{d}/summary.json")) for d in sys.argv[1:]]


def row(name, f):
    print(f"| {name} | " + " | ".join(f(s) for s in S) + " |")


print("| figure | " + " | ".join(f"i0 = {s['inclination_deg']:g} deg" for s in S) + " |")
print("|---|" + "---|" * len(S))
row("seed / complete", lambda s: f"{s['seed']} / {s['complete']}")
row("position mean days 1-14 / 13-14 [m]",
    lambda s: f"{s['position_error_mean_m']:.3f} / {s['position_error_mean_last2d_m']:.3f}")
row("position max [m]", lambda s: f"{s['position_error_max_m']:.2f}")
row("radial mean days 1-14 / 13-14 [m]", lambda s: (
    f"{s['radial_error_mean_m']:.3f} / {s['metrics_vs_thesis']['radial']['run'][2]:.3f}"))
row("attitude max [deg]", lambda s: f"{s['attitude_error_max_deg']:.5f}")
row("gyro bias days 13-14 mean / max [deg/h]", lambda s: (
    f"{s['gyro_bias_error_deg_h']:.4f} / {s['metrics_vs_thesis']['gyro_bias']['run'][3]:.4f}"))
row("gyro bias days 1-14 [deg/h]", lambda s: f"{s['gyro_bias_error_mean_all_deg_h']:.4f}")
row("C20 / C22 / S22 at the end [%]", lambda s: " / ".join(
    f"{s['gravity_error_pct'][k]:.2f}" for k in ("C20", "C22", "S22")))


def deg34(s):
    v = [x for k, x in s["gravity_error_pct"].items() if k[1] in "34"]
    return f"{min(v):.2f}-{max(v):.1f}"


row("degree 3-4 at the end [%]", deg34)
row("star innovations, noise units [1e-6]", lambda s: "-".join(
    f"{v[1] * 1e6:.2f}" for v in s["star_residuals_noise_units"].values()))
row("gyro innovations [deg/h]", lambda s: ", ".join(
    f"{s['residuals'][f'gyro_{i}'][1]:.4f}" for i in (1, 2, 3)))
row("pixel row / col [px], range [m]", lambda s: (
    f"{s['residuals']['pixel_row'][1]:.3f} / {s['residuals']['pixel_col'][1]:.3f} / "
    f"{s['residuals']['range'][1]:.2f}"))
row("radius min / max [km]", lambda s: (
    f"{s['radius_min_m'] / 1e3:.3f} / {s['radius_max_m'] / 1e3:.3f}"))
row("covariance repairs orbit / attitude", lambda s: (
    f"{s['covariance_repairs']['orbit']} / {s['covariance_repairs']['attitude']}"))
