"""NRHO MPC: the smaller condensed programs and the continuous warm start, in the closed loop.

    python examples/nrho_reduced_program.py            # both actuations, ~1 CPU-minute
    python examples/nrho_reduced_program.py impulsive  # or continuous
    python examples/nrho_reduced_program.py --replay   # same programs, ~80 s CPU
    python examples/nrho_reduced_program.py --divergence  # its last part alone, ~10 s

What it shows: the per-step CPU time and the active-set iterations of the DAQP programs the
closed loop solves (:func:`proxops.bench.nrho.in_loop_steps`: seeds 1, 1000, 1001 in one
process, both controllers) with ``controller.eliminate_fixed`` off (the full program: 123
impulse coordinates, or 132 control-point coordinates with 9 continuity equalities) and on
(120 / 123 variables, no equalities), and, for the continuous program, each
``controller.warm_start`` (``workspace`` was its only behaviour before). Each setting is
measured ``repeats`` times in alternation (the machine is shared; the iterations are the
load-free measurement). The runs' metrics (sum of L1 impulses, control effort) are printed
beside: the programs have the same minimizer, but the robust continuous closed loop amplifies
differences at the solver's tolerance (docs/BENCHMARKS.md). ``--replay`` removes that: the
states, estimates and continuity rows of the preset's own closed loops (seeds 1, 1000, 1001,
both controllers) are recorded once and every continuous setting re-plans exactly those
(twice, each time from fresh workspaces), so the settings are compared on the same programs;
it also prints the impulsive steps of seed 1 that need > 100 active-set iterations, and, for
seed 1000 run alone with each continuous setting, the closed loop's effort beside the largest
difference of the re-planned programs from the full program's plans (the sensitivity), and
the step-by-step divergence of seed 1000's robust loop between two starts of the full program
(``workspace`` vs ``previous-step``). Prints Markdown tables.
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


def replay(seeds: tuple[int, ...] = (1, 1000, 1001), repeats: int = 2) -> list:
    """The continuous settings re-planning the recorded programs of the preset's loops."""
    import time
    from dataclasses import replace

    from proxops.control.chance.continuous import ContinuousChanceMpc
    from proxops.scenarios.nrho import load_scenario, simulate
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(None, "continuous")
    m = model(sc)
    ref = m.mpc
    base = sc.controller.continuous_settings()
    rows = []
    print("| controller | eliminate_fixed | warm_start | iterations mean / p90 / max | "
          "CPU median / mean / p90 / max [ms] |")
    print("|---|---|---|---|---|")
    for ctl in ("robust", "nominal"):
        recorded: list[list] = []
        orig = ref.plan
        for seed in seeds:
            calls: list = []

            def rec(*a, _calls=calls, _orig=orig, **kw):
                _calls.append((a, kw))
                return _orig(*a, **kw)

            ref.plan = rec
            try:
                simulate(sc, ctl, seed, record=False)
            finally:
                del ref.plan
            recorded.append(calls)
        for elim, ws in SETTINGS["continuous"]:
            its, cpu = [], []
            for _ in range(repeats):
                mp = ContinuousChanceMpc(m.table, replace(base, eliminate_fixed=elim,
                                                          warm_start=ws), sc.cone)
                mp._steps = {k: replace(d, backends={}) for k, d in ref._steps.items()}
                mp.prepare()
                for calls in recorded:
                    for a, kw in calls:
                        c0 = time.thread_time()
                        p = mp.plan(*a, **kw)
                        cpu.append(1e3 * (time.thread_time() - c0))
                        its.append(p.iterations)
            it, t = np.array(its), np.array(cpu)
            row = {"controller": ctl, "eliminate_fixed": elim, "warm_start": ws,
                   "iterations": [float(it.mean()), float(np.percentile(it, 90)), int(it.max())],
                   "cpu_ms": [float(np.median(t)), float(t.mean()),
                              float(np.percentile(t, 90)), float(t.max())]}
            rows.append(row)
            print(f"| {ctl} | {elim} | {ws} | {it.mean():.1f} / {np.percentile(it, 90):.0f} / "
                  f"{it.max()} | {np.median(t):.2f} / {t.mean():.2f} / "
                  f"{np.percentile(t, 90):.2f} / {t.max():.2f} |", flush=True)
    return rows


def impulsive_steps(seed: int = 1) -> list[tuple[int, int]]:
    """(k, iterations) of the preset's impulsive robust loop of ``seed`` above 100."""
    from proxops.scenarios.nrho import load_scenario, simulate
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario()
    mpc = model(sc).mpc
    orig, its = mpc.plan, []

    def rec(*a, **kw):
        p = orig(*a, **kw)
        its.append((p.k, p.iterations))
        return p

    mpc.plan = rec
    try:
        simulate(sc, "robust", seed, record=False)
    finally:
        del mpc.plan
    hard = [(k, i) for k, i in its if i > 100]
    print(f"impulsive robust seed {seed}: steps with > 100 iterations (k, iterations): {hard}")
    return hard


def sensitivity(seed: int = 1000) -> list[dict]:
    """Seed ``seed`` run alone with each continuous setting (effort, LOS, failed steps) and
    the largest relative difference of each setting's plans from the full program's on the
    full program's recorded robust loop."""
    from dataclasses import replace

    from proxops.control.chance.continuous import ContinuousChanceMpc
    from proxops.scenarios.nrho import load_scenario, mission, simulate
    from proxops.scenarios.nrho.mission import model

    full = load_scenario(None, "continuous", {"controller": {"eliminate_fixed": False,
                                                             "warm_start": "workspace"}})
    m = model(full)
    ref = m.mpc
    calls: list = []
    orig = ref.plan

    def rec(*a, **kw):
        p = orig(*a, **kw)
        calls.append((a, kw, p))
        return p

    ref.plan = rec
    try:
        simulate(full, "robust", seed, record=False)
    finally:
        del ref.plan
    base = full.controller.continuous_settings()
    rows = []
    print("| eliminate_fixed | warm_start | re-planned: max / median relative difference | "
          "robust effort, LOS, min margin [m], failed steps | non-robust effort |")
    print("|---|---|---|---|---|")
    for elim, ws in SETTINGS["continuous"]:
        mp = ContinuousChanceMpc(m.table, replace(base, eliminate_fixed=elim, warm_start=ws),
                                 full.cone)
        dev = []
        for a, kw, p in calls:
            q = mp.plan(*a, **kw)
            if p.ok and q.ok:
                dev.append(float(np.max(np.abs(q.control - p.control))
                                 / np.max(np.abs(p.control))))
        sc = load_scenario(None, "continuous", {"controller": {"eliminate_fixed": elim,
                                                               "warm_start": ws}})
        r = {}
        for c in ("robust", "nominal"):
            mission._CACHE.clear()  # the run alone: fresh workspaces (rebuilt, ~2 s CPU)
            r[c] = simulate(sc, c, seed, record=False)
        mr = r["robust"].metrics
        failed = int(np.sum(~r["robust"].qp_ok))
        rows.append({"eliminate_fixed": elim, "warm_start": ws, "max_rel_dev": max(dev),
                     "effort": mr["control_effort_um2_s4"], "los": mr["los_satisfied"]})
        print(f"| {elim} | {ws} | {max(dev):.1e} / {np.median(dev):.1e} | "
              f"{mr['control_effort_um2_s4']:.1f}, {mr['los_satisfied']}, "
              f"{mr['los_min_margin_m']:.2f}, {failed} | "
              f"{r['nominal'].metrics['control_effort_um2_s4']:.1f} |", flush=True)
    return rows


def divergence(seed: int = 1000) -> list[tuple[int, float, float]]:
    """(k, largest position difference [m], largest relative plan difference) between the
    robust loops of ``seed`` on the full program started from ``workspace`` and from
    ``previous-step`` (each run alone)."""
    from proxops.scenarios.nrho import load_scenario, mission, simulate

    recs = {}
    for ws in ("workspace", "previous-step"):
        mission._CACHE.clear()
        sc = load_scenario(None, "continuous", {"controller": {"eliminate_fixed": False,
                                                               "warm_start": ws}})
        mpc = mission.model(sc).mpc
        orig, rows = mpc.plan, []

        def rec(*a, _rows=rows, _orig=orig, **kw):
            p = _orig(*a, **kw)
            _rows.append((a[1].copy(), p.control if p.ok else None))
            return p

        mpc.plan = rec
        try:
            simulate(sc, "robust", seed, record=False)
        finally:
            del mpc.plan
        recs[ws] = rows
    out = []
    for k, (ra, rb) in enumerate(zip(recs["workspace"], recs["previous-step"], strict=True)):
        dz = (float(np.max(np.abs(ra[1] - rb[1])) / np.max(np.abs(ra[1])))
              if ra[1] is not None and rb[1] is not None else float("nan"))
        out.append((k, float(np.max(np.abs(ra[0][:3] - rb[0][:3]))), dz))
    print("divergence, seed", seed, "(k, position difference [m], plan difference):",
          [(k, f"{d:.1e}", f"{z:.1e}") for k, d, z in out])
    return out


if __name__ == "__main__":
    if sys.argv[1:] == ["--replay"]:
        impulsive_steps()
        replay()
        sensitivity()
        divergence()
    elif sys.argv[1:] == ["--divergence"]:
        divergence()
    else:
        main(tuple(sys.argv[1:]) or ("impulsive", "continuous"))
