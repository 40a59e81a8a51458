"""NRHO rendezvous: the thesis's effort ratio (~0.32) and disturbance estimates (~1 / ~5 mm/s)
read every way, from the same closed-loop runs.

    python examples/nrho_effort_estimate_readings.py [--seeds 20] [--first 1000]
    python examples/nrho_effort_estimate_readings.py --seeds 100 --only impulsive  # ~1 CPU-min

What it shows: the preset closed loops of both controllers on seeds ``first ..`` (common random
numbers, as the Monte Carlo), and, from those same runs,

* the continuous "control effort" in five readings: the thesis's ``(1/T) int u'u dt`` of the
  commanded ``u``; the same of the applied ``u*`` (mishaps included); ``(1/T) int |u|_2 dt``;
  ``(1/T) int |u|_1 dt``; and the B-spline control points, ``sum zeta'zeta`` of every plan the
  loop applied (the QP's control term, per step, averaged over the steps), each as the ratio
  robust / non-robust of the means, of the medians, and the mean and median of the per-seed
  ratios (paired by the common random numbers);
* the robust velocity-disturbance estimate (thesis Figs. 4.8 / 4.14) in six readings: the mean
  norm over the steps of the estimated mean (the campaign's metric), its largest value in the
  run, its value at the last step, the same three for the raw measured disturbance (4.48),
  the mean 1-sigma norm and the ``sqrt(alpha)``-scaled 1-sigma norm (the ellipsoid the
  tightening uses);
* the measured relation of the disturbance to the thrust (continuous): the velocity part of
  each raw (4.48) disturbance against the commanded acceleration of its interval, as an
  effective angle ``|dv| / (|u| dt)``, and the mean thrust a ~5 mm/s disturbance would need
  at that angle.

Prints Markdown tables. ~2 CPU-minutes for 20 seeds (both presets, both controllers).
"""

from __future__ import annotations

import argparse
from typing import Any, ClassVar

import numpy as np

from proxops.control.chance.tightening import chi2_level
from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator
from proxops.scenarios.nrho import load_scenario, mission


class _Recording(ExpWeightedDisturbanceEstimator):
    """The estimator, recording every measured disturbance it is given (4.48)."""

    log: ClassVar[list[np.ndarray]] = []

    def update(self, dx):  # type: ignore[override]
        _Recording.log.append(np.asarray(dx, float).copy())
        return super().update(dx)


def _run(sc: Any, ctl: str, seed: int) -> dict[str, Any]:
    """One closed loop with its raw disturbances and applied plans recorded."""
    mpc = mission.model(sc).mpc
    orig = mpc.plan
    plans: list[Any] = []

    def rec(*a, **kw):
        p = orig(*a, **kw)
        plans.append(p)
        return p

    _Recording.log = []
    mission.ExpWeightedDisturbanceEstimator = _Recording  # type: ignore[misc]
    mpc.plan = rec
    try:
        run = mission.simulate(sc, ctl, seed, record=True)
    finally:
        del mpc.plan
        mission.ExpWeightedDisturbanceEstimator = ExpWeightedDisturbanceEstimator  # type: ignore[misc]
    return {"run": run, "plans": plans, "dx": np.array(_Recording.log)}


def _ratios(r: np.ndarray, n: np.ndarray) -> str:
    q = r / n
    return (f"{r.mean() / n.mean():.3g} | {np.median(r) / np.median(n):.3g} | "
            f"{q.mean():.3g} | {np.median(q):.3g}")


def continuous(seeds: list[int]) -> dict[str, Any]:
    """Effort readings, estimate readings and the thrust relation of the continuous preset."""
    sc = load_scenario(None, "continuous")
    c = sc.controller
    T, dt = c.n_intervals * c.dt_s, c.dt_s
    eff: dict[str, dict[str, list[float]]] = {}
    est_rows: list[dict[str, float]] = []
    ang, umean = [], []
    for ctl in ("robust", "nominal"):
        e = eff.setdefault(ctl, {k: [] for k in ("uu", "uu_applied", "u2", "u1", "zeta")})
        for seed in seeds:
            o = _run(sc, ctl, seed)
            run, m = o["run"], o["run"].metrics
            u = run.u  # (N * n_sub, 3) commanded, constant over each sub-step
            h = T / u.shape[0]
            e["uu"].append(m["control_effort_um2_s4"])
            e["uu_applied"].append(m["control_effort_applied_um2_s4"])
            e["u2"].append(1e6 * float(np.sum(np.linalg.norm(u, axis=1))) * h / T)
            e["u1"].append(1e6 * m["control_l1_m_s"] / T)
            zz = [float(np.sum((1e6 * p.control) ** 2)) for p in o["plans"] if p.ok]
            e["zeta"].append(float(np.mean(zz)) if zz else 0.0)
            if ctl == "robust":
                est_rows.append(_estimate_readings(run, o["dx"], c))
                # (4.48) of interval k-1 (measured at t_k) against its commanded thrust
                n_sub = u.shape[0] // c.n_intervals
                ui = np.linalg.norm(u, axis=1).reshape(c.n_intervals, n_sub).mean(axis=1)
                dv = np.linalg.norm(o["dx"][:, 3:6], axis=1)  # dx_k, k = 1..N-1
                a = ui[:dv.size]
                ok = a > 1e-6
                ang.extend(dv[ok] / (a[ok] * dt))
                umean.extend(a[ok])
    print("\n#### Continuous effort, robust / non-robust (seeds "
          f"{seeds[0]}-{seeds[-1]})\n")
    print("| reading | robust mean | non-robust mean | ratio of means | ratio of medians | "
          "mean of per-seed ratios | median of per-seed ratios |")
    print("|---|---|---|---|---|---|---|")
    names = {"uu": "(1/T) int u'u dt, commanded [(um/s^2)^2] (thesis)",
             "uu_applied": "(1/T) int u*'u* dt, applied [(um/s^2)^2]",
             "u2": "(1/T) int |u|_2 dt [um/s^2]", "u1": "(1/T) int |u|_1 dt [um/s^2]",
             "zeta": "mean over steps of sum zeta'zeta of the plan [(um/s^2)^2]"}
    for k, name in names.items():
        r, n = np.array(eff["robust"][k]), np.array(eff["nominal"][k])
        print(f"| {name} | {r.mean():.4g} | {n.mean():.4g} | {_ratios(r, n)} |")
    _print_estimates("continuous", est_rows)
    ang_a = np.array(ang)
    th = float(np.median(ang_a))
    print(f"\nThrust relation (robust, {ang_a.size} intervals): |dv| / (|u| dt) median "
          f"{th:.4f} rad ({np.degrees(th):.2f} deg), p10-p90 {np.percentile(ang_a, 10):.4f}-"
          f"{np.percentile(ang_a, 90):.4f}; mean commanded |u| per interval "
          f"{1e6 * np.mean(umean):.1f} um/s^2; a 5 mm/s disturbance at the median angle needs "
          f"|u| = {1e6 * 5e-3 / (th * dt):.0f} um/s^2 over the interval (bound 100 per axis).")
    return {"effort": eff, "estimate": est_rows, "angle_median_rad": th}


def _estimate_readings(run: Any, dx: np.ndarray, c: Any) -> dict[str, float]:
    mv = np.linalg.norm(run.est_mean[1:, 3:6], axis=1)
    sv = np.linalg.norm(run.est_std[1:, 3:6], axis=1)
    dv = np.linalg.norm(dx[:, 3:6], axis=1) if dx.size else np.zeros(1)
    alpha = chi2_level(c.p)
    return {"mean": mv.mean(), "max": mv.max(), "last": mv[-1], "raw_mean": dv.mean(),
            "raw_max": dv.max(), "raw_last": dv[-1], "std": sv.mean(),
            "std_alpha": np.sqrt(alpha) * sv.mean()}


def _print_estimates(preset: str, rows: list[dict[str, float]]) -> None:
    print(f"\n#### {preset}: robust velocity-disturbance estimate [mm/s], mean over seeds "
          "(in brackets the largest seed)\n")
    print("| reading | value |")
    print("|---|---|")
    names = {"mean": "estimated mean, norm, mean over steps (campaign metric)",
             "max": "estimated mean, norm, largest step", "last": "estimated mean, last step",
             "raw_mean": "raw (4.48) disturbance, norm, mean over steps",
             "raw_max": "raw (4.48), largest step", "raw_last": "raw (4.48), last step",
             "std": "1-sigma norm, mean over steps",
             "std_alpha": "sqrt(alpha) x 1-sigma norm (the tightening's ellipsoid)"}
    for k, name in names.items():
        v = 1e3 * np.array([r[k] for r in rows])
        print(f"| {name} | {v.mean():.3f} ({v.max():.3f}) |")


def impulsive(seeds: list[int]) -> dict[str, Any]:
    """The estimate readings of the impulsive preset (thesis Fig. 4.8: ~1 mm/s) and the
    total dV in five readings (thesis Fig. 4.10: ``sum_{k=0}^{N} |dV_k|_1``, 0.4745 / 0.4312
    m/s): commanded L1 (the metric), applied L1 (mishaps included), commanded L2 per impulse,
    L1 without the first impulse ``dV_0`` and without the braking impulse ``dV_N``."""
    sc = load_scenario(None, "impulsive")
    rows, dv = [], {}
    for ctl in ("robust", "nominal"):
        d = dv.setdefault(ctl, {k: [] for k in ("l1", "l1_applied", "l2", "no_first",
                                                "no_last")})
        for seed in seeds:
            o = _run(sc, ctl, seed)
            run = o["run"]
            a = np.abs(run.dv_cmd).sum(axis=1)
            d["l1"].append(a.sum())
            d["l1_applied"].append(float(np.abs(run.dv_true).sum()))
            d["l2"].append(float(np.linalg.norm(run.dv_cmd, axis=1).sum()))
            d["no_first"].append(a[1:].sum())
            d["no_last"].append(a[:-1].sum())
            if ctl == "robust":
                rows.append(_estimate_readings(run, o["dx"], sc.controller))
    _print_estimates("impulsive", rows)
    print(f"\n#### Impulsive total dV [m/s], mean over seeds {seeds[0]}-{seeds[-1]} "
          "(thesis 0.4745 / 0.4312)\n")
    print("| reading | robust | non-robust | ratio | robust / thesis | non-robust / thesis |")
    print("|---|---|---|---|---|---|")
    names = {"l1": "sum |dV_k|_1, commanded (the metric)", "l1_applied": "sum |dV_k|_1, applied",
             "l2": "sum |dV_k|_2, commanded", "no_first": "sum |dV_k|_1 without dV_0",
             "no_last": "sum |dV_k|_1 without dV_N (braking)"}
    for k, name in names.items():
        r, n = float(np.mean(dv["robust"][k])), float(np.mean(dv["nominal"][k]))
        print(f"| {name} | {r:.4f} | {n:.4f} | {r / n:.3f} | {r / 0.4745:.3f} | "
              f"{n / 0.4312:.3f} |")
    return {"estimate": rows, "dv": dv}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first", type=int, default=1000)
    ap.add_argument("--only", choices=("continuous", "impulsive"), default=None)
    a = ap.parse_args(argv)
    seeds = list(range(a.first, a.first + a.seeds))
    out: dict[str, Any] = {}
    if a.only in (None, "continuous"):
        out["continuous"] = continuous(seeds)
    if a.only in (None, "impulsive"):
        out["impulsive"] = impulsive(seeds)
    return out


if __name__ == "__main__":
    main()
