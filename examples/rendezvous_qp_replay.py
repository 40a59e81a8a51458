"""Replay the rendezvous MPC's QPs of one closed loop under controller variants (thesis ch. 3).

What it shows: the 19 QPs of one closed-loop realization (captured once, default controller),
replayed step by step by each variant of the controller settings (``name:key=value,...`` of
:class:`~proxops.control.flatness.mpc.MpcSettings`), the variants interleaved and each step's
fastest of ``--repeats`` repetitions kept (CPU time of this process, one BLAS thread as in the
controller): per variant the median / p90 / max / mean step CPU, the DAQP calls of every step
(reduced-QP sizes and iterations), and every step's objective against Clarabel's optimum of
the same QP (relative, ``(J - J_clarabel) / max(1, |J_clarabel|)``). ``--kkt-tol`` sets the
reduction's KKT tolerance (``mpc._KKT_TOL``, default 1e-9; 1e-7 before the sixth session)
for every variant. This is the committed form of the fifth and sixth sessions' replays
(docs/BENCHMARKS.md).

    python examples/rendezvous_qp_replay.py --vehicle cargo \
        --plan results/rendezvous-cargo/plan_nlp.npz --repeats 7 \
        --variant default: --variant free_all:free_per_round=0 \
        --variant full:fix_idle_thrusters=false [--kkt-tol 1e-9] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from typing import Any

import numpy as np

from proxops.control.flatness import mpc as mpc_mod
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.control.qp_backends import make_backend
from proxops.scenarios.rendezvous import load_scenario, run_closed_loop
from proxops.scenarios.rendezvous.run import plan_from_file
from proxops.validation import InputError


def parse_variant(text: str) -> tuple[str, dict[str, Any]]:
    """``name:key=value,...`` -> ``(name, settings)``; values: true/false, int, float, str."""
    name, sep, body = text.partition(":")
    if not name or not sep:
        raise InputError("--variant", text, "must be name:key=value,... (empty after ':')")
    kw: dict[str, Any] = {}
    for item in filter(None, body.split(",")):
        key, eq, val = item.partition("=")
        if not eq:
            raise InputError("--variant", text, f"item {item!r} must be key=value")
        low = val.lower()
        if low in ("true", "false"):
            kw[key] = low == "true"
            continue
        for cast in (int, float):
            try:
                kw[key] = cast(val)
                break
            except ValueError:
                pass
        else:
            kw[key] = val
    return name, kw


def main(vehicle: str = "cargo", plan: str | None = None, config: str | None = None,
         seed: int = 1, repeats: int = 5, variants: list[str] | None = None,
         kkt_tol: float | None = None, scenario=None, nlp_plan=None) -> dict[str, Any]:
    """Capture one closed loop, replay it under each variant (module docstring). ``scenario``
    and ``nlp_plan`` (a :class:`~proxops.control.flatness.warm_start.Plan`) replace
    ``vehicle``/``config`` and ``plan`` (tests)."""
    sc = scenario or load_scenario(config, vehicle)
    if nlp_plan is None:
        if plan is None:
            raise InputError("--plan", None, "is required (a plan_nlp.npz of a run folder)")
        nlp_plan = plan_from_file(sc, plan).nlp.plan
    if repeats < 1:
        raise InputError("--repeats", repeats, "must be an integer >= 1")
    parsed = [parse_variant(v) for v in (variants or ["default:"])]
    settings = {}
    for name, kw in parsed:
        try:
            settings[name] = replace(sc.mpc, **kw)
        except TypeError as exc:
            raise InputError("--variant", name, f"unknown setting ({exc})") from None
    p = sc.problem
    captured: list[tuple] = []

    class Capturing(FlatnessMpc):
        def step(self, *a):
            captured.append(a)
            return super().step(*a)

    run_closed_loop(p, nlp_plan, Capturing(p, sc.mpc), sc.mishaps, seed)
    old_tol = mpc_mod._KKT_TOL
    if kkt_tol is not None:
        mpc_mod._KKT_TOL = float(kkt_tol)
    try:
        cpu = {n: np.full((repeats, len(captured)), np.inf) for n in settings}
        first: dict[str, list] = {n: [] for n in settings}
        calls: dict[str, list] = {n: [] for n in settings}
        for rep in range(repeats):
            for name, st in settings.items():
                ctl = FlatnessMpc(p, st)
                if rep == 0:
                    inner = ctl._daqp

                    def spy(H, *a, _inner=inner, _log=calls[name], **k):
                        r = _inner(H, *a, **k)
                        _log[-1].append([int(H.shape[0]), int(r[3])])
                        return r

                    ctl._daqp = spy
                for j, a in enumerate(captured):
                    if rep == 0:
                        calls[name].append([])
                    t = time.process_time()
                    step = ctl.step(*a)
                    cpu[name][rep, j] = time.process_time() - t
                    if rep == 0:
                        first[name].append(step)
    finally:
        mpc_mod._KKT_TOL = old_tol
    # every step's QP, unscaled, and Clarabel's optimum of it (the independent reference)
    ref = FlatnessMpc(p, sc.mpc)
    out: dict[str, Any] = {"vehicle": vehicle if scenario is None else sc.name, "seed": seed,
                           "repeats": repeats, "kkt_tol": kkt_tol or old_tol,
                           "steps": len(captured), "variants": {}}
    gaps = {n: [] for n in settings}
    for j, a in enumerate(captured):
        H, f, C, lo, up, lb, ub = ref.build(*a)
        cl = make_backend("clarabel", H, C, lb, ub).solve(f, lo, up)
        jc = float(f @ cl.z + 0.5 * cl.z @ H @ cl.z) if cl.ok else None
        for name in settings:
            s = first[name][j]
            z = np.concatenate([(s.plan.dv - a[3].dv).ravel("F"),
                                (s.plan.c - a[3].c).ravel("F")])
            jv = float(f @ z + 0.5 * z @ H @ z)
            gaps[name].append(None if (jc is None or not s.ok)
                              else (jv - jc) / max(1.0, abs(jc)))
    for name in settings:
        t = cpu[name].min(axis=0)
        g = [x for x in gaps[name] if x is not None]
        out["variants"][name] = {
            "settings": dict(parsed)[name],
            "step_cpu_median_s": float(np.median(t)),
            "step_cpu_p90_s": float(np.percentile(t, 90)),
            "step_cpu_max_s": float(t.max()), "step_cpu_mean_s": float(t.mean()),
            "step_cpu_s": t.tolist(),
            "iterations_total": int(sum(s.iterations for s in first[name])),
            "failures": int(sum(not s.ok for s in first[name])),
            "objective_gap_vs_clarabel": gaps[name],
            "objective_gap_vs_clarabel_max": float(max(g)) if g else None,
            "daqp_calls": calls[name]}
    return out


def _print(out: dict[str, Any]) -> None:
    print(f"{out['vehicle']}, seed {out['seed']}: {out['steps']} QPs, fastest of "
          f"{out['repeats']} repetitions, KKT tolerance {out['kkt_tol']:g}")
    print(f"{'variant':16s} {'p50':>7s} {'p90':>7s} {'max':>7s} {'mean':>7s} [ms CPU]"
          f" {'iters':>6s} {'fail':>4s} {'max gap vs Clarabel':>20s}")
    for name, v in out["variants"].items():
        gap = v["objective_gap_vs_clarabel_max"]
        print(f"{name:16s} {1e3 * v['step_cpu_median_s']:7.2f} {1e3 * v['step_cpu_p90_s']:7.2f}"
              f" {1e3 * v['step_cpu_max_s']:7.2f} {1e3 * v['step_cpu_mean_s']:7.2f}         "
              f" {v['iterations_total']:6d} {v['failures']:4d} "
              f"{'-' if gap is None else f'{gap:+.1e}':>20s}")
    for name, v in out["variants"].items():
        print(f"{name}: DAQP calls per step (variables, iterations):")
        for j, c in enumerate(v["daqp_calls"]):
            print(f"  step {j + 1:2d} {1e3 * v['step_cpu_s'][j]:6.2f} ms  " + " ".join(
                f"({n}, {i})" for n, i in c))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default="cargo", choices=("cargo", "lightweight"))
    ap.add_argument("--plan", required=True, help="plan_nlp.npz of a run folder")
    ap.add_argument("--config", default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--variant", action="append", default=None,
                    help="name:key=value,... (MpcSettings fields); repeatable")
    ap.add_argument("--kkt-tol", type=float, default=None)
    ap.add_argument("--json", default=None, help="write the result here")
    a = ap.parse_args()
    try:
        res = main(a.vehicle, a.plan, a.config, a.seed, a.repeats, a.variant, a.kkt_tol)
    except InputError as exc:
        raise SystemExit(f"error: {exc}") from None
    _print(res)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
