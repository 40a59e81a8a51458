"""Where the CPU time of one NRHO MPC step goes, per step, inside the closed loop.

    python examples/nrho_step_profile.py [--preset impulsive|continuous] [--repeats 3]
    python examples/nrho_step_profile.py --replay [--preset ...] [--repeats 5] \
        [--set KEY=VALUE ...] [--save file.npz]

What it shows: for every ``plan`` call of the preset's closed loops (seeds 1, 1000, 1001 in one
process, the robust controller, as :func:`proxops.bench.nrho.in_loop_steps`), the thread CPU
time (``time.thread_time_ns``) of the whole call split into: DAQP's ``solve`` (the C active-set
iterations, and the factorization of the starting working set), DAQP's ``update`` (new vectors
and starting working set into the workspace: the LDP refresh ``d = b + M v``), the tightening
(:meth:`~proxops.control.chance.tightening.CompactRows.tightening`), the mirrored start's
prediction (impulsive), and the rest (the Python around: the vectors, the post-solve row check,
the working-set bookkeeping, the plan object). Each timer is a wrapper around the named call;
the timers' own cost (``thread_time_ns`` is a system call here, ~3 us; ~10 per plan) falls
partly in "rest". Prints the p50 / mean / p90 of every part over all plans and the same parts
averaged over the plans at or above the p90 of the total (the tail), the iterations and the
starting working set's size (``start``).

``--replay`` records the programs of those closed loops once, then re-plans them in order
(the warm-start chain as in the loop) ``repeats`` times, under the preset and under the
``--set`` overrides in alternation, and reports per plan the minimum over the repeats (the
least-loaded repeat; load only adds), the largest impulse difference from the preset's plans
and a least-squares fit of the solve CPU to the iterations and the start's size. ``--save``
writes the per-plan minima and every repeat's totals (to combine runs of two code versions
started alternately: the minimum over all of them).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from proxops.control import qp_backends
from proxops.control.chance import impulsive as imp_mod
from proxops.control.chance import tightening as tight_mod

_PARTS = ("solve", "update", "tightening", "mirror")


class _TimedModel:
    """A ``daqp.Model`` proxy timing ``update`` and ``solve`` into ``acc``."""

    def __init__(self, model, acc: dict) -> None:
        object.__setattr__(self, "_m", model)
        object.__setattr__(self, "_acc", acc)

    def __getattr__(self, name):
        return getattr(self._m, name)

    def __setattr__(self, name, value):
        setattr(self._m, name, value)

    def update(self, *a, **kw):
        sense = kw.get("sense")
        self._acc["start"] = 0 if sense is None else int(np.count_nonzero(sense & 1))
        c0 = time.thread_time_ns()
        out = self._m.update(*a, **kw)
        self._acc["update"] += time.thread_time_ns() - c0
        return out

    def solve(self, *a, **kw):
        c0 = time.thread_time_ns()
        out = self._m.solve(*a, **kw)
        self._acc["solve"] += time.thread_time_ns() - c0
        return out


def _wrap(cls, name: str, part: str, acc: dict):
    orig = getattr(cls, name)

    def timed(self, *a, **kw):
        c0 = time.thread_time_ns()
        out = orig(self, *a, **kw)
        acc[part] += time.thread_time_ns() - c0
        return out

    setattr(cls, name, timed)
    return orig


class _Instrumented:
    """Install the timers on ``mp`` (and the DAQP workspaces), collect one row per ``plan``
    call into :attr:`rows`, and remove them on exit."""

    def __init__(self, mp) -> None:
        self.mp = mp
        self.acc = dict.fromkeys((*_PARTS, "start"), 0)
        self.rows: list[list[float]] = []

    def __enter__(self):
        acc, mp = self.acc, self.mp
        self._setup_orig = setup_orig = qp_backends.DaqpBackend._setup

        def setup(be, f):
            setup_orig(be, f)
            be._model = _TimedModel(be._model, acc)

        qp_backends.DaqpBackend._setup = setup
        self._origs = [
            (tight_mod.CompactRows, "tightening",
             _wrap(tight_mod.CompactRows, "tightening", "tightening", acc)),
            (imp_mod.ImpulsiveChanceMpc, "_mirrored",
             _wrap(imp_mod.ImpulsiveChanceMpc, "_mirrored", "mirror", acc))]
        for be in self._backends():  # workspaces built before the patch
            if not isinstance(be._model, _TimedModel):
                be._model = _TimedModel(be._model, acc)
        orig_plan = mp.plan

        def timed_plan(*a, **kw):
            for q in (*_PARTS, "start"):
                acc[q] = 0
            c0 = time.thread_time_ns()
            p = orig_plan(*a, **kw)
            tot = time.thread_time_ns() - c0
            parts = [acc[q] for q in _PARTS]
            self.rows.append([*(v / 1e6 for v in parts), (tot - sum(parts)) / 1e6, tot / 1e6,
                              p.iterations, acc["start"]])
            self.last = p
            return p

        mp.plan = timed_plan
        return self

    def _backends(self):
        for d in self.mp._steps.values():
            for v in d.backends.values():
                if isinstance(v[0], qp_backends.DaqpBackend):
                    yield v[0]

    def __exit__(self, *exc):
        del self.mp.plan
        qp_backends.DaqpBackend._setup = self._setup_orig
        for cls, name, o in self._origs:
            setattr(cls, name, o)
        for be in self._backends():
            if isinstance(be._model, _TimedModel):
                be._model = be._model._m
        return False

    def result(self) -> dict[str, np.ndarray]:
        arr = np.array(self.rows)
        keys = (*_PARTS, "rest", "total", "iterations", "start")
        return {k: arr[:, i] for i, k in enumerate(keys)}


def profile(preset: str = "impulsive", seeds: tuple[int, ...] = (1, 1000, 1001),
            controller: str = "robust",
            overrides: dict | None = None) -> dict[str, np.ndarray]:
    """Per-plan CPU [ms] of each part (keys of ``_PARTS``, ``rest``, ``total``) and the
    solver's ``iterations``, for every ``plan`` call of the closed loops of ``seeds``."""
    from proxops.scenarios.nrho import load_scenario, model, simulate

    sc = load_scenario(None, preset, overrides)
    mp = model(sc).mpc
    with _Instrumented(mp) as ins:
        for s in seeds:
            simulate(sc, controller, s, record=False)
    return ins.result()


def replay(variants: dict[str, dict], repeats: int = 5, seeds: tuple[int, ...] = (1, 1000, 1001),
           controller: str = "robust",
           preset: str = "impulsive") -> dict[str, dict[str, np.ndarray]]:
    """The programs of the preset's closed loops of ``seeds`` (recorded once),
    re-planned in order (each seed's steps ``k = 0..N-1``, the warm-start chain as in the
    loop) under each variant of the controller's settings (``{name: {field: value}}``),
    ``repeats`` times in alternation; per plan the minimum over the repeats of each part's
    CPU (the least-loaded repeat: the load only adds), and the plans' largest difference
    from the first variant's (``dv_diff_m_s``, max over plans of the largest impulse
    difference)."""
    from dataclasses import replace

    from proxops.scenarios.nrho import load_scenario, model, simulate

    sc = load_scenario(None, preset)
    mp = model(sc).mpc
    calls: list = []
    orig = mp.plan

    def rec(*a, **kw):
        calls.append((a, kw))
        return orig(*a, **kw)

    mp.plan = rec
    try:
        for s in seeds:
            simulate(sc, controller, s, record=False)
    finally:
        del mp.plan
    base = mp.settings
    runs: dict[str, list] = {v: [] for v in variants}
    plans: dict[str, list] = {}
    for _ in range(repeats):
        for name, ov in variants.items():
            mp.settings = replace(base, **ov)
            mp._ws = None
            with _Instrumented(mp) as ins:
                out = [mp.plan(*a, **kw) for a, kw in calls]
            mp.settings = base
            runs[name].append(ins.result())
            plans[name] = [p.control for p in out]
    ref = plans[next(iter(variants))]
    res = {}
    for name, reps in runs.items():
        r = {k: np.min([rr[k] for rr in reps], axis=0) for k in reps[0]}
        r["raw_total"] = np.array([rr["total"] for rr in reps])  # (repeats, plans)
        r["dv_diff_m_s"] = np.array([max(float(np.abs(a - b).max()) for a, b in
                                         zip(ref, plans[name], strict=True)
                                         if a is not None and b is not None)])
        res[name] = r
    return res


def summary(r: dict[str, np.ndarray]) -> list[str]:
    """Markdown rows: p50 / mean / p90 of every part, then the tail's mean."""
    tot = r["total"]
    tail = tot >= np.quantile(tot, 0.9)
    out = []
    for k in (*_PARTS, "rest", "total", "iterations", "start"):
        if k not in r:
            continue
        v = r[k]
        out.append(f"| {k} | {np.median(v):.3f} | {v.mean():.3f} | {np.quantile(v, 0.9):.3f} "
                   f"| {v[tail].mean():.3f} |")
    return out


def solve_fit(r: dict[str, np.ndarray]) -> str:
    """Least-squares fit of DAQP's solve CPU to ``a + b iterations + c start^2`` (``start``:
    the constraints in the starting working set, each added with a rank-one update of the
    factorization, O(n start) each), over the plans with a start."""
    sel = r["start"] > 0
    X = np.column_stack([np.ones(sel.sum()), r["iterations"][sel], r["start"][sel] ** 2])
    coef, *_ = np.linalg.lstsq(X, r["solve"][sel], rcond=None)
    pred = X @ coef
    ss = float(((r["solve"][sel] - pred) ** 2).sum())
    st = float(((r["solve"][sel] - r["solve"][sel].mean()) ** 2).sum())
    it_part = float((coef[1] * r["iterations"][sel]).sum() / r["solve"][sel].sum())
    st_part = float((coef[2] * r["start"][sel] ** 2).sum() / r["solve"][sel].sum())
    return (f"solve ~ {coef[0] * 1e3:.1f} us + {coef[1] * 1e3:.2f} us x iterations + "
            f"{coef[2] * 1e6:.2f} ns x start^2 (R^2 {1 - ss / st:.3f}, {sel.sum()} plans; "
            f"shares of the solve CPU: iterations {it_part:.0%}, start {st_part:.0%})")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", choices=("impulsive", "continuous"), default="impulsive")
    ap.add_argument("--controller", choices=("robust", "nominal"), default="robust")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a [controller] override, e.g. screen_redundant_rows=false; "
                         "repeatable")
    ap.add_argument("--replay", action="store_true",
                    help="re-plan the recorded programs under the preset and "
                         "under the --set overrides in alternation, minimum CPU per plan")
    ap.add_argument("--save", metavar="NPZ", help="--replay: also write the per-plan "
                    "minima and every repeat's totals to this file")
    a = ap.parse_args(argv)
    ov = {}
    for kv in a.set:
        key, _, val = kv.partition("=")
        ov[key] = {"true": True, "false": False}.get(val.lower(), val)
    if a.replay:
        variants = {"preset": {}, **({", ".join(f"{k}={v}" for k, v in ov.items()): ov}
                                     if ov else {})}
        res = replay(variants, a.repeats, controller=a.controller, preset=a.preset)
        if a.save:
            np.savez(a.save, **{f"{n}:{k}": v for n, r in res.items() for k, v in r.items()})
        for name, r in res.items():
            print(f"\n{name}: {a.controller}, {r['total'].size} plans, minimum CPU over "
                  f"{a.repeats} repeats [ms]; largest impulse difference from the preset's "
                  f"plans {r['dv_diff_m_s'][0]:.3g} m/s")
            print("| part | p50 | mean | p90 | mean over the tail (>= p90 of total) |")
            print("|---|---|---|---|---|")
            print("\n".join(summary(r)))
            print(solve_fit(r))
        return
    overrides = {"controller": ov} if ov else None
    for i in range(a.repeats):
        r = profile(a.preset, controller=a.controller, overrides=overrides)
        print(f"\nrepeat {i + 1}: {a.preset} {a.controller} {ov or ''}, {r['total'].size} "
              "plans, CPU [ms] (iterations: count)")
        print("| part | p50 | mean | p90 | mean over the tail (>= p90 of total) |")
        print("|---|---|---|---|---|")
        print("\n".join(summary(r)))


if __name__ == "__main__":
    main()
