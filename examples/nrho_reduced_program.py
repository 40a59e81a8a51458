"""NRHO MPC: the smaller condensed programs and the continuous warm start, in the closed loop.

    python examples/nrho_reduced_program.py            # both actuations, ~2 CPU-minutes
    python examples/nrho_reduced_program.py impulsive  # or continuous

What it shows: the per-step CPU time and the active-set iterations of the DAQP programs the
closed loop solves (:func:`proxops.bench.nrho.in_loop_steps`: seeds 1, 1000, 1001 in one
process, both controllers) with ``controller.eliminate_fixed`` off (the full program: 123
impulse coordinates, or 132 control-point coordinates with 9 continuity equalities) and on
(120 / 123 variables, no equalities), and, for the continuous program, each
``controller.warm_start`` (``workspace`` was its only behaviour before). Each setting is
measured ``repeats`` times in alternation (the machine is shared; the iterations are the
load-free measurement). The runs' metrics (sum of L1 impulses, control effort) must not
change: the programs have the same minimizer. Prints a Markdown table.
"""

from __future__ import annotations

import sys

import numpy as np

from proxops.bench.nrho import in_loop_steps

SETTINGS = {
    "impulsive": [(False, "previous-step"), (True, "previous-step")],
    "continuous": [(False, "workspace"), (False, "previous-step"), (True, "workspace"),
                   (True, "previous-step"), (True, "shifted")],
}


def main(presets: tuple[str, ...] = ("impulsive", "continuous"), repeats: int = 2) -> list:
    """Measure every setting of ``presets``; returns the rows printed."""
    rows = []
    print("| preset | eliminate_fixed | warm_start | controller | iterations per plan | "
          "CPU median / mean / p90 / max [ms] (best repeat by p90) | metric per seed |")
    print("|---|---|---|---|---|---|---|")
    for preset in presets:
        res: dict = {}
        for _ in range(repeats):
            for elim, ws in SETTINGS[preset]:
                o = in_loop_steps(preset, overrides={"controller": {
                    "eliminate_fixed": elim, "warm_start": ws}})
                res.setdefault((elim, ws), []).append(o)
        key = "dv_l1_m_s" if preset == "impulsive" else "control_effort_um2_s4"
        for (elim, ws), outs in res.items():
            for ctl in ("robust", "nominal"):
                best = min((o[ctl] for o in outs), key=lambda r: r["p90_s"])
                met = " / ".join(f"{v:.6g}" for v in best[key])
                t = 1e3 * np.array([best["median_s"], best["mean_s"], best["p90_s"],
                                    best["max_s"]])
                row = {"preset": preset, "eliminate_fixed": elim, "warm_start": ws,
                       "controller": ctl, "iterations": best["iterations_mean"],
                       "cpu_ms": t.tolist(), key: best[key],
                       "p90_ms_all_repeats": [1e3 * o[ctl]["p90_s"] for o in outs]}
                rows.append(row)
                print(f"| {preset} | {elim} | {ws} | {ctl} | {best['iterations_mean']:.1f} | "
                      f"{t[0]:.2f} / {t[1]:.2f} / {t[2]:.2f} / {t[3]:.2f} | {met} |",
                      flush=True)
    return rows


if __name__ == "__main__":
    main(tuple(sys.argv[1:]) or ("impulsive", "continuous"))
