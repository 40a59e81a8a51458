"""Impulsive NRHO MPC: DAQP's starting working set, measured inside the closed loop.

    python examples/nrho_warm_start.py

What it shows: for each ``controller.warm_start`` (``workspace``: the step's own workspace, i.e.
the previous run's solve of the same step; ``shifted``: the previous step's optimal working set
moved one interval forward; ``previous-step``: that set as it is, the preset), the mean active-
set iterations and the thread CPU per ``plan`` call over seeds 1, 1000, 1001 in one process,
both controllers (:func:`proxops.bench.nrho.in_loop_steps`), and the runs' sums of L1 impulses,
which a warm start must not change (a strictly convex QP has one optimum; the soft program's
conditioning moves the 5th digit at most). Prints a Markdown table.
"""

from __future__ import annotations

from proxops.bench.nrho import in_loop_steps


def main() -> None:
    print("| warm_start | controller | iterations per plan | CPU median / mean / p90 [ms] | "
          "sum of L1 impulses per seed [m/s] |")
    print("|---|---|---|---|---|")
    for ws in ("workspace", "shifted", "previous-step"):
        out = in_loop_steps("impulsive", overrides={"controller": {"warm_start": ws}})
        for ctl in ("robust", "nominal"):
            r = out[ctl]
            dv = " / ".join(f"{v:.6f}" for v in r["dv_l1_m_s"])
            print(f"| {ws} | {ctl} | {r['iterations_mean']:.1f} | {1e3 * r['median_s']:.2f} / "
                  f"{1e3 * r['mean_s']:.2f} / {1e3 * r['p90_s']:.2f} | {dv} |", flush=True)


if __name__ == "__main__":
    main()
