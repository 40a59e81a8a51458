"""DAQP exit flag 4 in the continuous runs with ``tightening_end = "t_f"`` (docs/RESULTS.md).

What it shows: how far from feasible DAQP's flag-4 points are in those runs. Flag 4 is
``DAQP_EXIT_OPTIMAL_INEXACT`` (``proxops.control.qp_backends.DaqpBackend``): the
active-set iteration cycled, DAQP then only added constraints violated above the rounding
level of its iterate, and the optimal point it returns still violates a hard constraint by
more than ``primal_tol``. This script runs the pathological reading (the tightening stopped at
``t_N`` while the horizon slides on) for the given seeds, both controllers, and prints for each
flag-4 solve the point's largest violation (solver units: m for the LOS rows, um/s^2 for the
acceleration bounds), the same relative to the program's own acceptance check (which rejects a
point violating its rows by more than 1e-6 relative), and DAQP's iterations (limit 1000).

    python examples/nrho_daqp_flag4.py 1000 1001 1002     # ~25 s CPU
"""

from __future__ import annotations

import json
import sys

import numpy as np

from proxops.control import qp_backends
from proxops.scenarios.nrho.config import load_scenario
from proxops.scenarios.nrho.mission import simulate

_LOG: list[dict] = []
_SOLVE = qp_backends.DaqpBackend.solve


def _logged_solve(self, f, lower, upper, sense=None):
    r = _SOLVE(self, f, lower, upper, sense)
    if r.status == "optimal_inexact":
        scale = 1.0 + float(np.max(np.abs(upper[np.isfinite(upper)])))
        _LOG.append({"violation": self.last_violation,
                     "relative_to_check": self.last_violation / scale,
                     "iterations": r.iterations})
    return r


def main() -> None:
    qp_backends.DaqpBackend.solve = _logged_solve
    seeds = [int(a) for a in sys.argv[1:]] or [1000]
    # the program and start this measurement was made on (before eliminate_fixed and the
    # continuous warm start existed): the full program, each workspace's own last state
    sc = load_scenario(None, "continuous", {"controller": {
        "tightening_end": "t_f", "eliminate_fixed": False, "warm_start": "workspace"}})
    for seed in seeds:
        for ctrl in ("robust", "nominal"):
            _LOG.clear()
            run = simulate(sc, ctrl, seed)
            st = run.qp_status
            print(json.dumps({
                "seed": seed, "controller": ctrl,
                "steps_flag4": [k for k, s in enumerate(st) if s == "optimal_inexact"],
                "flag4_solves": list(_LOG),
                "steps_failed": {k: s for k, s in enumerate(st)
                                 if s not in ("optimal", "optimal_inexact", "soft_optimal")},
                "los_satisfied": run.metrics["los_satisfied"],
                "final_error_m": round(run.metrics["terminal_position_error_m"], 1)}),
                flush=True)


if __name__ == "__main__":
    main()
