"""Impulsive NRHO MPC: DAQP's starting working set, measured inside the closed loop.

    python examples/nrho_warm_start.py                 # every start, once
    python examples/nrho_warm_start.py --mirror [--repeats 3]
        # the preset's start with and without warm_start_mirror, in alternation
    python examples/nrho_warm_start.py --tail   # the steps that set the p90, ~15 s CPU
    python examples/nrho_warm_start.py --tail-starts   # other starts for those steps, ~25 s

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
iterations are the load-free measurement, the CPU times move with the load). ``--tail``
records the robust programs of the preset's closed loops (seeds 1, 1000, 1001), re-plans them
from fresh controllers without and with the mirror, and prints every step that needs > 100
active-set iterations in either: the LOS rows in the optimal working set, the faces active
at the final sample in step ``k - 1``'s optimal set (the start) and in step ``k``'s, and the
final sample's tightening of the ``y`` and ``z`` face pairs. ``--tail-starts`` re-plans the
same recorded programs from other starting working sets (the preset's, i.e. the mirrored one,
beside: step ``k - 1``'s set shifted one interval, empty (cold), unmirrored, the rows active
or violated under step ``k - 1``'s plan shifted one interval (slack <= 0, 1, 10 m), and the
unions of the preset's start with the last two), and the iterations of a second start tried
after a first one stopped at an iteration budget ``B`` (budget + second start's iterations,
from the same table). Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from proxops.bench.nrho import in_loop_steps


def _faces(rows: np.ndarray) -> str:
    return "".join(str(j) for j in np.flatnonzero(rows)) or "-"


def _recorded_plans(sc, m, seed: int) -> list:
    """The ``(args, kwargs)`` of every robust program ``m.mpc.plan`` receives in the
    closed-loop realization ``seed`` (the realization itself runs as usual)."""
    from proxops.scenarios.nrho import simulate

    ref, orig = m.mpc, m.mpc.plan
    calls: list = []

    def rec(*a, **kw):
        calls.append((a, kw))
        return orig(*a, **kw)

    ref.plan = rec
    try:
        simulate(sc, "robust", seed, record=False)
    finally:
        del ref.plan
    return calls


def tail(seeds: tuple[int, ...] = (1, 1000, 1001)) -> list[dict]:
    """The steps of > 100 iterations, without and with ``warm_start_mirror``."""
    from dataclasses import replace

    from proxops.control.chance import ImpulsiveChanceMpc
    from proxops.scenarios.nrho import load_scenario
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(None, "impulsive")
    m = model(sc)
    recorded = {seed: _recorded_plans(sc, m, seed) for seed in seeds}
    out: dict[bool, dict] = {}
    for mirror in (False, True):
        mp = ImpulsiveChanceMpc(m.table, replace(sc.controller.impulsive_settings(),
                                                 warm_start_mirror=mirror), sc.cone)
        nvf, nS = 3 * (mp.settings.n_intervals + 1), mp.n_samples
        for seed, calls in recorded.items():
            mp._ws = None
            prev = None
            for a, kw in calls:
                k, cov = a[0], a[3]
                p = mp.plan(*a, **kw)
                rows = mp._ws[1][nvf:].reshape(nS, 5) != 0
                tight = (-mp.step_data(k).compact.tightening(np.asarray(cov, float), mp.alpha)
                         [-1] if cov is not None and np.any(cov) else np.zeros(5))
                out.setdefault(mirror, {})[(seed, k)] = {
                    "iterations": p.iterations, "rows": int(rows.sum()),
                    "start": "-" if prev is None else _faces(prev[-1]), "final": _faces(rows[-1]),
                    "tight_y": float(tight[:2].mean()), "tight_z": float(tight[2:4].mean())}
                prev = rows
    print("| seed | k | iterations, mirror off / on | LOS rows active | final faces: start "
          "(k - 1) -> optimum (k) | final tightening, y / z pair [m] |")
    print("|---|---|---|---|---|---|")
    rows_out = []
    for key, o in out[False].items():
        w = out[True][key]
        if max(o["iterations"], w["iterations"]) > 100:
            rows_out.append({"seed": key[0], "k": key[1], "off": o, "on": w})
            print(f"| {key[0]} | {key[1]} | {o['iterations']} / {w['iterations']} | {o['rows']} | "
                  f"{o['start']} -> {o['final']} | {o['tight_y']:.0f} / {o['tight_z']:.0f} |")
    its = {mm: np.array([v["iterations"] for v in out[mm].values()]) for mm in out}
    for mm, v in its.items():
        print(f"\nmirror {mm}: iterations mean {v.mean():.1f}, p90 {np.percentile(v, 90):.0f}, "
              f"max {v.max()}, steps > 100: {int(np.sum(v > 100))} of {v.size}")
    return rows_out


def tail_starts(seeds: tuple[int, ...] = (1, 1000, 1001),
                budgets: tuple[int, ...] = (40, 60, 100)) -> dict:
    """Active-set iterations of the recorded robust programs from other starting working sets
    (module docstring): ``{(seed, k): {start: iterations}}``, printed for the steps the
    preset's start needs > 60 iterations, with each start's mean / p90 / max over all."""
    from dataclasses import replace

    from proxops.control.chance import ImpulsiveChanceMpc
    from proxops.scenarios.nrho import load_scenario
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(None, "impulsive")
    m = model(sc)
    s = sc.controller.impulsive_settings()
    mp = ImpulsiveChanceMpc(m.table, s, sc.cone)  # the preset (mirrored start)
    alt = ImpulsiveChanceMpc(m.table, replace(s, warm_start_mirror=False), sc.cone)
    nvf = 3 * (s.n_intervals + 1)
    out: dict = {}
    changed: dict = {}  # LOS rows removed / added from the preset's start to the optimum

    def from_start(a, kw, start):
        alt._warm_working_set = lambda _k: start.copy()  # the start under test, as it is
        p = alt.plan(*a, **kw)
        return p.iterations if p.attempts[0] == "optimal" else p.iterations + 10_000

    for seed in seeds:
        calls = _recorded_plans(sc, m, seed)
        mp._ws, prev_plan = None, None
        for a, kw in calls:
            k = a[0]
            prev = None if mp._ws is None else mp._ws[1].copy()
            start = None if prev is None else mp._warm_working_set(k)
            if start is not None:
                start = mp._mirrored(start, _final_bounds(mp, k, a))
            p = mp.plan(*a, **kw)
            if prev is not None:
                c = {"preset (mirrored)": p.iterations}
                opt = mp._ws[1][nvf:] != 0
                st0 = start[nvf:] != 0
                changed[(seed, k)] = (int(np.sum(st0 & ~opt)), int(np.sum(~st0 & opt)))
                sh = np.zeros_like(prev)
                sh[:nvf - 3] = prev[3:nvf]
                sh[nvf:prev.size - 5 * s.n_los] = prev[nvf + 5 * s.n_los:]
                c["shifted"] = from_start(a, kw, sh)
                c["cold"] = from_start(a, kw, np.zeros_like(prev))
                c["unmirrored"] = from_start(a, kw, prev)
                # rows active or violated under step k - 1's plan shifted one interval
                dvp = np.zeros((s.n_intervals + 1, 3))
                dvp[:-1] = prev_plan.control[1:]
                be, scale, extra = alt._backend(k, "soft")
                _f, _lo, up = alt._vectors(k, a[1], a[2], a[3], "soft", scale, extra)
                slack = up - be.rows_full @ (dvp.ravel() / 1e-3)
                for tol in (0.0, 1.0, 10.0):
                    st = np.zeros_like(prev)
                    st[nvf:] = slack <= tol
                    c[f"plan rows, slack <= {tol:g} m"] = from_start(a, kw, st)
                un = start.copy()
                un[nvf:] |= (slack <= 0.0).astype(un.dtype)
                c["preset + plan rows"] = from_start(a, kw, un)
                un = start.copy()
                un[nvf:] |= sh[nvf:]
                c["preset + shifted"] = from_start(a, kw, un)
                for b in budgets:
                    for second in ("shifted", "cold"):
                        it = c["preset (mirrored)"]
                        c[f"budget {b}, then {second}"] = it if it <= b else b + c[second]
                out[(seed, k)] = c
            prev_plan = p
    names = list(next(iter(out.values())))
    heavy = [key for key, c in out.items() if c["preset (mirrored)"] > 60]
    print("| start | " + " | ".join(f"{sd}/{k}" for sd, k in heavy)
          + " | mean / p90 / max, all | steps > 100 |")
    print("|---|" + "---|" * (len(heavy) + 2))
    for n in names:
        v = np.array([c[n] for c in out.values()])
        print(f"| {n} | " + " | ".join(str(out[key][n]) for key in heavy)
              + f" | {v.mean():.1f} / {np.percentile(v, 90):.0f} / {v.max()} | "
              f"{int(np.sum(v > 100))} |")
    print("| LOS rows removed + added, preset's start -> optimum | "
          + " | ".join(f"{changed[key][0]} + {changed[key][1]}" for key in heavy) + " | | |")
    v = np.array([c["preset (mirrored)"] for c in out.values()])
    cut = np.where(v > 100, 0, v)
    print(f"\npreset's start with every step > 100 solved in 0 iterations (a perfect start for "
          f"them): mean {cut.mean():.1f}, p90 {np.percentile(cut, 90):.0f} (as is: "
          f"{v.mean():.1f}, p90 {np.percentile(v, 90):.0f})")
    return out


def _final_bounds(mp, k: int, a: tuple) -> np.ndarray:
    """The final sample's tightened row bounds ``b_s`` of step ``k`` (as ``plan`` computes
    them for the mirror's prediction)."""
    x, mean, cov = a[1], a[2], a[3]
    _be, scale, extra = mp._backend(k, "soft")
    _f, _lo, up, c = mp._vectors(k, x, mean, cov, "soft", scale, extra, with_c=True)
    return up[-5:] + mp.A @ c[-1]


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mirror", action="store_true")
    ap.add_argument("--tail", action="store_true")
    ap.add_argument("--tail-starts", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    if a.tail:
        return tail()
    if a.tail_starts:
        return tail_starts()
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
