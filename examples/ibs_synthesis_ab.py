"""In-process A/B of the IBS syntheses: the five re-tunings of a seed-1 mission on two versions.

What it shows: the CPU of the five syntheses of the seed-1 ``zenit2`` mission (``tune`` at
each re-tuning's mean altitude and chaser mass, as the mission's summary lists them) and of
their certificates, on a base version of ``proxops`` (A, a source tree given on the command
line, e.g. a ``git archive`` of main) against this checkout (B). Both versions are imported
into one process (:mod:`ibs_step_ab`'s module swap) and run in alternating rounds (A B, then
B A, ...), so that both see the same machine load; ``time.process_time`` is summed per version
and stage. Then every set, gain and condensed-QP array of each tuning is compared exactly
between the two, and every number of its certificate (max absolute difference where not
identical).

Run: ``python examples/ibs_synthesis_ab.py BASE_SRC [ROUNDS]``, e.g. after ``git archive main
src | tar -x -C results/main-src``: ``python examples/ibs_synthesis_ab.py results/main-src/src
2``. Prints one JSON object.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ibs_step_ab import _activate, _load

#: (mean altitude [km], chaser mass [kg]) of the five tunings of the seed-1 mission
SEED1_TUNINGS = ((843.389705137373, 500.0), (739.9924964335123, 473.87503159242425),
                 (639.9888623194611, 445.97005544679615), (539.9862910642652, 417.5453060722325),
                 (439.99575027099996, 388.82313428835806))
_QP = ("H", "F", "Y", "G", "w", "E", "lb", "ub", "C", "wu", "Eu", "wl", "El")


def _arrays(tuning: Any) -> dict[str, np.ndarray]:
    d, q = tuning.mpc.design, tuning.mpc.qp
    out = {"K_c": d.K_c, "K_t": d.K_t, "P": d.P, "omega_A": d.omega_a.A,
           "omega_b": d.omega_a.b, "terminal_A": d.terminal.A, "terminal_b": d.terminal.b,
           "W": np.asarray(tuning.disturbances.W.radius), "no_fire_s": np.array(tuning.no_fire_s)}
    for i, S in enumerate(d.state_sets):
        out[f"X{i}_b"] = S.b
    for i, S in enumerate(d.input_sets):
        out[f"U{i}_b"] = S.b
    out.update({f"qp_{k}": getattr(q, k) for k in _QP})
    return out


def _flat(x: Any, pre: str = "") -> Any:
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _flat(v, f"{pre}.{k}")
    elif isinstance(x, list) and x and isinstance(x[0], dict):
        for i, v in enumerate(x):
            yield from _flat(v, f"{pre}[{i}]")
    else:
        yield pre, x


def _cert_differences(a: dict, b: dict) -> dict[str, float | str]:
    fa, fb = dict(_flat(a)), dict(_flat(b))
    out: dict[str, float | str] = {}
    for k, x in fa.items():
        y = fb.get(k)
        if x == y:
            continue
        try:
            out[k] = float(np.max(np.abs(np.asarray(x, float) - np.asarray(y, float))))
        except (TypeError, ValueError):
            out[k] = "differs"
    return out


def _load_all(src: str | None) -> dict[str, Any]:
    """:func:`ibs_step_ab._load` plus the certificate module (the mission imports it lazily)."""
    if src is not None:
        sys.path.insert(0, src)
    try:
        _load(None)  # the mission modules, from ``src`` (first on the path) or the checkout
        importlib.import_module("proxops.scenarios.ibs_deorbit.certificate")
    finally:
        if src is not None:
            sys.path.remove(src)
    return {k: v for k, v in sys.modules.items() if k == "proxops" or k.startswith("proxops.")}


def _run(mods: dict[str, Any], tunings: tuple, acc: dict[str, float]) -> list[tuple]:
    _activate(mods)
    ctl = mods["proxops.scenarios.ibs_deorbit.controller"]
    cert = mods["proxops.scenarios.ibs_deorbit.certificate"]
    params = mods["proxops.scenarios.ibs_deorbit.config"].load_scenario(
        preset="zenit2").parameters
    out = []
    for alt, m in tunings:
        t0 = time.process_time()
        t = ctl.tune(params, alt, m)
        t1 = time.process_time()
        c = cert.build_certificate(t)
        t2 = time.process_time()
        acc["synthesis"] += t1 - t0
        acc["certificate"] += t2 - t1
        out.append((t, c))
    return out


def main(argv: list[str]) -> dict[str, Any]:
    if not argv:
        raise SystemExit("usage: python examples/ibs_synthesis_ab.py BASE_SRC [ROUNDS]")
    rounds = int(argv[1]) if len(argv) > 1 else 2
    mods = {"A": _load_all(argv[0]), "B": _load_all(None)}
    files = {k: v["proxops"].__file__ for k, v in mods.items()}
    for k in ("A", "B"):  # warm-up: imports inside the solvers, first-use compilation
        _run(mods[k], SEED1_TUNINGS[:1], {"synthesis": 0.0, "certificate": 0.0})
    acc = {k: {"synthesis": 0.0, "certificate": 0.0} for k in ("A", "B")}
    last: dict[str, list] = {}
    for r in range(rounds):
        for k in (("A", "B") if r % 2 == 0 else ("B", "A")):
            last[k] = _run(mods[k], SEED1_TUNINGS, acc[k])
    per = []
    for (ta, ca), (tb, cb) in zip(last["A"], last["B"]):
        xa, xb = _arrays(ta), _arrays(tb)
        differing = [k for k in xa if not (xa[k].shape == xb[k].shape
                                           and np.array_equal(xa[k], xb[k]))]
        per.append({"altitude_km": ta.altitude_km, "arrays": len(xa),
                    "arrays_differing": differing,
                    "certificate_differences": _cert_differences(ca, cb)})
    n = rounds * len(SEED1_TUNINGS)
    res = {"files": files, "rounds": rounds,
           "cpu_per_tuning_s": {k: {s: v / n for s, v in a.items()} for k, a in acc.items()},
           "cpu_five_tunings_s": {k: sum(a.values()) / rounds for k, a in acc.items()},
           "tunings": per}
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main(sys.argv[1:])
