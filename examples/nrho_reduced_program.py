"""NRHO MPC: the smaller condensed programs and the continuous warm start, in the closed loop.

    python examples/nrho_reduced_program.py            # both actuations, ~1 CPU-minute
    python examples/nrho_reduced_program.py impulsive  # or continuous
    python examples/nrho_reduced_program.py --replay   # same programs, ~80 s CPU
    python examples/nrho_reduced_program.py --divergence  # its last part alone, ~10 s
    python examples/nrho_reduced_program.py --growth [--delta 1e-6] [--seed 1000] [variant ...]
        # a state difference injected at k = 3: its growth per step in each variant of
        # VARIANTS (all by default, ~3 CPU-minutes), to separate the loop's amplification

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


VARIANTS = {
    # name: (preset, controller, scenario overrides, replay estimate, replay continuity)
    "preset": ("continuous", "robust", {}, False, False),
    "a: estimate replayed": ("continuous", "robust", {}, True, False),
    "a1: mean replayed, own covariance": ("continuous", "robust", {}, "mean", False),
    "a2: covariance replayed, own mean": ("continuous", "robust", {}, "cov", False),
    "b: gamma_rho 1e3": ("continuous", "robust", {"controller": {"gamma_rho": 1e3}},
                         False, False),
    "c: no mishaps": ("continuous", "robust", {"mishaps": {"enabled": False}}, False, False),
    "c2: misalignment only (no additive noise)": (
        "continuous", "robust", {"mishaps": {"additive_bias_halfwidth_m_s": 0.0,
                                             "additive_sigma_m_s": 0.0}}, False, False),
    "c3: additive noise only (no misalignment)": (
        "continuous", "robust", {"mishaps": {"misalignment_bias_deg": [0.0, 0.0, 0.0],
                                             "misalignment_sigma_deg": 0.0}}, False, False),
    "d: non-robust": ("continuous", "nominal", {}, False, False),
    "e: continuity replayed": ("continuous", "robust", {}, False, True),
    "a+e": ("continuous", "robust", {}, True, True),
    "f: horizon_end t_f": ("continuous", "robust", {"controller": {"horizon_end": "t_f"}},
                           False, False),
    "d+e: non-robust, continuity replayed": ("continuous", "nominal", {}, False, True),
    "b+c+d: non-robust, 1e3, no mishaps": (
        "continuous", "nominal", {"controller": {"gamma_rho": 1e3},
                                  "mishaps": {"enabled": False}}, False, False),
    "g: tightening gaussian": ("continuous", "robust", {"controller": {"tightening": "gaussian"}},
                               False, False),
    "h: covariance_form exact": ("continuous", "robust",
                                 {"controller": {"covariance_form": "exact"}}, False, False),
    "i: forgetting 0.05": ("continuous", "robust", {"controller": {"forgetting": 0.05}},
                           False, False),
    "full program (eliminate_fixed false)": (
        "continuous", "robust", {"controller": {"eliminate_fixed": False}}, False, False),
    "impulsive robust": ("impulsive", "robust", {}, False, False),
    "impulsive non-robust": ("impulsive", "nominal", {}, False, False),
}


def _twin_run(preset: str, controller: str, overrides: dict, seed: int, k0: int,
              delta_m: float, ref: list | None, replay_est: bool | str,
              replay_cont: bool) -> list[dict]:
    """One closed loop of ``seed`` from fresh workspaces; at step ``k0`` the state given to
    the controller is displaced by ``delta_m`` along x (``ref`` given: the twin run, which
    may take the estimate ``(mean, cov)`` and/or the continuity rows ``u_state`` of the
    reference run ``ref`` instead of its own). Returns per step the state given to the
    controller, the plan and the working set."""
    from proxops.scenarios.nrho import load_scenario, mission, simulate

    mission._CACHE.clear()
    sc = load_scenario(None, preset, overrides)
    mpc = mission.model(sc).mpc
    orig, rows = mpc.plan, []

    def rec(k, x, mean=None, cov=None, *rest):
        x = np.array(x, float)
        if ref is not None:
            if k == k0:
                x[0] += delta_m
            if replay_est is True:
                mean, cov = ref[k]["mean"], ref[k]["cov"]
            elif replay_est == "mean":
                mean = ref[k]["mean"]
            elif replay_est == "cov":
                cov = ref[k]["cov"]
            if replay_cont and rest:
                rest = (ref[k]["u_state"],)
        p = orig(k, x, mean, cov, *rest)
        ws = getattr(mpc, "_ws", None)
        rows.append({"x": x.copy(), "control": p.control if p.ok else None, "ok": p.ok,
                     "mean": mean, "cov": cov, "u_state": rest[0] if rest else None,
                     "ws": None if ws is None else np.array(ws[1]).copy()})
        return p

    mpc.plan = rec
    try:
        simulate(sc, controller, seed, record=False)
    finally:
        del mpc.plan
    return rows


def growth(seed: int = 1000, k0: int = 3, delta_m: float = 1e-6,
           variants: tuple[str, ...] | None = None) -> list[dict]:
    """Growth per MPC step of a state difference injected at step ``k0`` (``delta_m`` on
    the state the controller is given, once) in each variant of :data:`VARIANTS`: the
    twin's largest position difference ``d_k`` at the nodes after ``k0``, the growth factor
    per step (least-squares slope of ``log d_k`` over the steps ``k >= k0 + 5`` with
    ``1e-9 < d_k < 1`` m: past the transient of the first re-plans, above the solver's noise
    and before saturation) and the number of steps whose
    DAQP working set differs from the reference run's."""
    out = []
    print(f"growth of a {delta_m:g} m difference injected at k = {k0}, seed {seed}")
    print("| variant | d at k0+1 / k0+5 / k0+15 / k0+25 / last [m] | growth per step "
          "(steps fitted) | steps with another working set | failed steps ref / twin |")
    print("|---|---|---|---|---|")
    for name in variants or tuple(VARIANTS):
        preset, ctl, ov, re_est, re_cont = VARIANTS[name]
        ref = _twin_run(preset, ctl, ov, seed, k0, delta_m, None, False, False)
        twin = _twin_run(preset, ctl, ov, seed, k0, delta_m, ref, re_est, re_cont)
        d = np.array([np.max(np.abs(a["x"][:3] - b["x"][:3])) for a, b in zip(ref, twin)])
        ks = np.arange(d.size)
        fit = (ks >= k0 + 5) & (d > 1e-9) & (d < 1.0)  # past the first re-plans' transient
        g = float(np.exp(np.polyfit(ks[fit], np.log(d[fit]), 1)[0])) if fit.sum() > 2 \
            else float("nan")
        nws = sum(1 for a, b in zip(ref, twin) if a["ws"] is not None and b["ws"] is not None
                  and (a["ws"].shape != b["ws"].shape or np.any(a["ws"] != b["ws"])))
        fail = (sum(not a["ok"] for a in ref), sum(not b["ok"] for b in twin))
        pick = [min(k0 + j, d.size - 1) for j in (1, 5, 15, 25)] + [d.size - 1]
        row = {"variant": name, "d": d.tolist(), "growth": g, "fitted": int(fit.sum()),
               "ws_differs": nws, "failed": fail}
        out.append(row)
        print(f"| {name} | {' / '.join(f'{d[i]:.1e}' for i in pick)} | {g:.2f} "
              f"({int(fit.sum())}) | {nws} of {d.size} | {fail[0]} / {fail[1]} |", flush=True)
    return out


if __name__ == "__main__":
    if sys.argv[1:] == ["--replay"]:
        impulsive_steps()
        replay()
        sensitivity()
        divergence()
    elif sys.argv[1:] == ["--divergence"]:
        divergence()
    elif sys.argv[1:2] == ["--growth"]:
        args = sys.argv[2:]
        opt = {"--delta": 1e-6, "--seed": 1000}
        while args[:1] and args[0] in opt:
            opt[args[0]], args = float(args[1]), args[2:]
        growth(int(opt["--seed"]), delta_m=opt["--delta"], variants=tuple(args) or None)
    else:
        main(tuple(sys.argv[1:]) or ("impulsive", "continuous"))
