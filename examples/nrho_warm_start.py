"""Impulsive NRHO MPC: DAQP's starting working set, measured inside the closed loop.

    python examples/nrho_warm_start.py                 # every start, once
    python examples/nrho_warm_start.py --mirror [--repeats 3]
        # the preset's start with and without warm_start_mirror, in alternation

What it shows: for each ``controller.warm_start`` (``workspace``: the step's own workspace, i.e.
the previous run's solve of the same step; ``shifted``: the previous step's optimal working set
moved one interval forward; ``previous-step``: that set as it is, the preset) and each
``controller.warm_start_mirror`` (that set mirrored ``y <-> z`` through the LOS cone when the
final sample's predicted faces say the ridge pair flipped; on in the preset), the mean
active-set iterations and the thread CPU per ``plan`` call over seeds 1, 1000, 1001 in one
process, both controllers (:func:`proxops.bench.nrho.in_loop_steps`), and the runs' sums of L1
impulses, which a warm start must not change (a strictly convex QP has one optimum; the soft
program's conditioning moves the 5th digit at most). ``--mirror`` measures the preset's start
with the mirror off and on, ``repeats`` times in alternation (the machine is shared: the
iterations are the load-free measurement, the CPU times move with the load). Prints a
Markdown table.
"""

from __future__ import annotations

import argparse
import os

from proxops.bench.nrho import in_loop_steps


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mirror", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    if a.mirror:
        cases = [("previous-step", m) for _ in range(a.repeats) for m in (False, True)]
    else:
        cases = [(ws, m) for ws in ("workspace", "shifted", "previous-step")
                 for m in (False, True)]
    print("| warm_start | warm_start_mirror | controller | iterations per plan | "
          "CPU median / mean / p90 / max [ms] | load (1 min) | sum of L1 impulses per seed "
          "[m/s] |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for ws, mirror in cases:
        load = os.getloadavg()[0]
        out = in_loop_steps("impulsive", overrides={"controller": {
            "warm_start": ws, "warm_start_mirror": mirror}})
        for ctl in ("robust", "nominal"):
            r = out[ctl]
            dv = " / ".join(f"{v:.6f}" for v in r["dv_l1_m_s"])
            t = [1e3 * r[k] for k in ("median_s", "mean_s", "p90_s", "max_s")]
            rows.append({"warm_start": ws, "mirror": mirror, "controller": ctl,
                         "iterations": r["iterations_mean"], "cpu_ms": t, "load": load,
                         "dv_l1_m_s": r["dv_l1_m_s"]})
            print(f"| {ws} | {mirror} | {ctl} | {r['iterations_mean']:.1f} | "
                  + " / ".join(f"{v:.2f}" for v in t) + f" | {load:.1f} | {dv} |", flush=True)
    return rows


if __name__ == "__main__":
    main()
