"""CPU time of one IBS controller synthesis and of its redundancy removal (issue 10, speed).

What it shows: the robust controller is synthesized for the ``zenit2`` parameters at the
given altitude and chaser mass (default 840 km, 500 kg, the mission's first tuning) while
every polytope handed to ``Polytope.remove_redundant`` is kept; then each of them is reduced
again twice, with the warm-started HiGHS model (the code path of the package) and with one
``linprog`` per row (the previous code, the fallback without ``highspy``), and the script
prints one JSON line: the synthesis CPU time, and per polytope its rows, the rows kept by
each path, whether the kept rows are identical, and both CPU times.

Run: ``python examples/ibs_synthesis_timing.py [ALTITUDE_KM MASS_KG]`` (~15 s of CPU).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

import proxops.sets.polytope as polytope
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.controller import tune


def _timed(poly: polytope.Polytope, tol: float, cold: bool) -> tuple[polytope.Polytope, float]:
    saved = sys.modules.get("highspy")
    if cold:
        sys.modules["highspy"] = None  # `import highspy` fails: one linprog per row
    try:
        t0 = time.process_time()
        out = poly.remove_redundant(tol)
        return out, time.process_time() - t0
    finally:
        if cold:
            if saved is None:
                sys.modules.pop("highspy", None)
            else:
                sys.modules["highspy"] = saved


def main(argv: list[str] | None = None) -> dict:
    """Synthesize once, then time every redundancy removal both ways; print and return."""
    argv = list(argv or [])
    altitude, mass = (float(argv[0]), float(argv[1])) if len(argv) >= 2 else (840.0, 500.0)
    params = load_scenario(preset="zenit2").parameters
    captured = []
    original = polytope.Polytope.remove_redundant

    def capture(self, tol=1e-9):
        captured.append((polytope.Polytope(self.A.copy(), self.b.copy()), tol))
        return original(self, tol)

    polytope.Polytope.remove_redundant = capture
    try:
        t0 = time.process_time()
        tune(params, altitude, mass)
        synthesis_s = time.process_time() - t0
    finally:
        polytope.Polytope.remove_redundant = original
    rows = []
    for poly, tol in captured:
        warm, t_warm = _timed(poly, tol, cold=False)
        cold, t_cold = _timed(poly, tol, cold=True)
        rows.append({"rows": int(poly.A.shape[0]), "dim": int(poly.dim),
                     "kept_warm": int(warm.A.shape[0]), "kept_cold": int(cold.A.shape[0]),
                     "identical": bool(np.array_equal(warm.A, cold.A)
                                       and np.array_equal(warm.b, cold.b)),
                     "cpu_warm_s": round(t_warm, 3), "cpu_cold_s": round(t_cold, 3)})
    out = {"altitude_km": altitude, "chaser_mass_kg": mass,
           "synthesis_cpu_s": round(synthesis_s, 2), "remove_redundant": rows}
    print(json.dumps(out), flush=True)
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
