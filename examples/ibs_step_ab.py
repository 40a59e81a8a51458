"""In-process A/B of the IBS control step: two versions of the package, one process.

What it shows: the CPU per control step of the ``zenit2`` mission on a base version of
``proxops`` (A, a source tree given on the command line, e.g. a ``git archive`` of main)
against this checkout (B), and whether the two give the same trajectory to the last bit.
Both versions are imported into the same process (each with its own ``sys.modules`` entries,
swapped in before it runs), each builds the default mission from the same scenario, and the
two are stepped in alternating chunks of ``CHUNK`` steps, so that both see the same machine
load; ``time.process_time`` is summed per version over the chunks. At the end every recorded
time-series column (except ``qp_s``, the solve time), the truth state, the counters that are
not timings, the navigation prior and the attitude filter's state and covariance are compared
exactly.

Run: ``python examples/ibs_step_ab.py BASE_SRC [STEPS [CHUNK]]``, e.g. after
``git archive main src | tar -x -C results/ab-base``: ``python examples/ibs_step_ab.py
results/ab-base/src 2880 40`` (4 days; the base's numba kernels compile on its first use).
Prints one JSON object.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

_TIMINGS = {"qp_time_s", "qp_time_max_s", "wall_propagation_s", "wall_controller_s",
            "wall_navigation_s", "wall_attitude_s", "wall_s", "retunes"}


def _purge() -> None:
    for name in [k for k in sys.modules if k == "proxops" or k.startswith("proxops.")]:
        del sys.modules[name]


def _load(src: str | None) -> dict[str, Any]:
    """Import the mission modules from ``src`` (None: the installed checkout); return that
    version's ``sys.modules`` entries."""
    _purge()
    if src is not None:
        sys.path.insert(0, src)
    importlib.invalidate_caches()
    try:
        importlib.import_module("proxops.scenarios.ibs_deorbit.config")
        importlib.import_module("proxops.scenarios.ibs_deorbit.mission")
    finally:
        if src is not None:
            sys.path.remove(src)
    return {k: v for k, v in sys.modules.items() if k == "proxops" or k.startswith("proxops.")}


def _activate(mods: dict[str, Any]) -> None:
    _purge()
    sys.modules.update(mods)


def _build(mods: dict[str, Any], warmup: int) -> Any:
    _activate(mods)
    cfg = mods["proxops.scenarios.ibs_deorbit.config"]
    mis = mods["proxops.scenarios.ibs_deorbit.mission"]
    m = mis.IbsMission(cfg.load_scenario(preset="zenit2"))
    for _ in range(warmup):
        m.step()
    return m


def _differences(a: Any, b: Any) -> list[str]:
    """Names of the compared quantities that differ (exact comparison)."""
    out = []
    if not np.array_equal(a.y, b.y):
        out.append("y")
    cb = vars(b.counters)
    for k, va in vars(a.counters).items():
        if k not in _TIMINGS and not np.array_equal(np.asarray(va), np.asarray(cb[k])):
            out.append(f"counters.{k}")
    if not np.array_equal(a._x_prior, b._x_prior):
        out.append("x_prior")
    fa, fb = a._att_filter, b._att_filter
    for k in ("q", "omega", "d", "P"):
        if not np.array_equal(getattr(fa, k), getattr(fb, k)):
            out.append(f"attitude_filter.{k}")
    ta, tb = a.recorder.as_dict(copy=False), b.recorder.as_dict(copy=False)
    for k in ta:
        if k != "qp_s" and not np.array_equal(ta[k], tb[k]):
            out.append(f"timeseries.{k}")
    return out


def main(argv: list[str]) -> dict[str, Any]:
    base = str(Path(argv[0]).resolve())
    steps = int(argv[1]) if len(argv) > 1 else 2880
    chunk = int(argv[2]) if len(argv) > 2 else 40
    mods_a = _load(base)
    mods_b = _load(None)
    a = _build(mods_a, 20)
    b = _build(mods_b, 20)
    cpu = {"A": 0.0, "B": 0.0}
    done = 0
    while done < steps:
        n = min(chunk, steps - done)
        for key, m, mods in (("A", a, mods_a), ("B", b, mods_b)):
            _activate(mods)
            t0 = time.process_time()
            for _ in range(n):
                m.step()
            cpu[key] += time.process_time() - t0
        done += n
    diff = _differences(a, b)
    out = {"base": base, "steps": steps, "chunk": chunk,
           "cpu_per_step_us": {k: 1e6 * v / steps for k, v in cpu.items()},
           "ratio_B_over_A": cpu["B"] / cpu["A"],
           "identical": not diff, "differences": diff,
           "recorded_rows": int(b.recorder.as_dict(copy=False)["t_days"].size)}
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
