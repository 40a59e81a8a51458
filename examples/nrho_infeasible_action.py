"""Continuous NRHO effort ratio: what the controller flies after a failed QP, and over which runs.

    python examples/nrho_infeasible_action.py [--seeds 20] [--first-seed 1000]
        [--actions previous-plan,least-violation] [--config scenario.toml]
    python examples/nrho_infeasible_action.py --archives   # no simulation, < 1 s

What it shows: two readings of the thesis's effort ratio robust / non-robust (0.32; ours 3.77
on the preset, docs/RESULTS.md) that earlier sessions did not measure:

* what the controller does after its program fails (the thesis: the non-robust controller
  "cannot recover" after its LOS violation, and does not say what it flies; notes 11.10 [AMB]).
  ``controller.infeasible_action``: ``previous-plan`` (the preset: the last plan replayed at its
  own local time), ``zero`` (no thrust), ``least-violation`` (the program with its LOS rows
  relaxed uniformly by the smallest amount that makes it solve, bisection to 0.1 %: the plan
  that fights its way back toward the cone at whatever thrust the bounds allow, the principled
  form of "thrust at its bound"). Runs seeds ``first .. first + seeds - 1`` with both controllers
  (common random numbers) for each action and prints the mean commanded effort
  ``(1 / (t_f - t_0)) int u'u dt`` [(um/s^2)^2], the ratio, the LOS rates, the runs with a failed
  program, the effort of the non-robust runs with and without one, and the relaxation's size.
* ``--archives``: the ratio of the mean efforts over subsets of the runs of every archived
  100-run continuous campaign (``docs/results/nrho-mc-continuous*/campaign.parquet``): all runs,
  the runs where both controllers keep the cone, where neither program fails, both, where the
  non-robust program fails / does not; and the paired-bootstrap 95 % interval of the all-runs
  ratio (``proxops.scenarios.nrho.sweep.ratio_bootstrap_interval``, the one the sweep now
  writes to ``study_summary.json``; 10000 resamples, seed 0); then the same interval of the
  dV ratio of every archived impulsive campaign. Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import glob
import os
import time

import numpy as np

SUBSETS = ("all", "both keep LOS", "neither QP fails", "both keep LOS, neither fails",
           "non-robust QP fails", "non-robust QP never fails")


def _subsets(lR, lN, iR, iN) -> dict[str, np.ndarray]:
    return dict(zip(SUBSETS, (np.ones_like(lR), lR & lN, ~iR & ~iN, lR & lN & ~iR & ~iN,
                              iN, ~iN), strict=True))


def archives(root: str = "docs/results") -> list[dict]:
    """Effort ratio over subsets of each archived continuous campaign's runs."""
    import pyarrow.parquet as pq

    from proxops.scenarios.nrho.sweep import ratio_bootstrap_interval

    rows = []
    print("| campaign | LOS R / NR % | all-runs ratio 95 % CI | " + " | ".join(SUBSETS) + " |")
    print("|---|---|---|" + "---|" * len(SUBSETS))
    for f in sorted(glob.glob(os.path.join(root, "nrho-mc-continuous*", "campaign.parquet"))):
        t = pq.read_table(f).to_pydict()

        def g(col, _t=t):
            return np.asarray(_t[col], float)

        eR = g("result.robust.control_effort_um2_s4")
        eN = g("result.nominal.control_effort_um2_s4")
        lR, lN = g("result.robust.los_satisfied") > 0, g("result.nominal.los_satisfied") > 0
        iR, iN = g("result.robust.qp_infeasible") > 0, g("result.nominal.qp_infeasible") > 0
        ci = ratio_bootstrap_interval(eR, eN)
        cells, row = [], {"campaign": os.path.basename(os.path.dirname(f)), "ci95": ci}
        for name, sel in _subsets(lR, lN, iR, iN).items():
            n = int(sel.sum())
            r = float(eR[sel].mean() / eN[sel].mean()) if n else float("nan")
            row[name] = (n, r)
            cells.append(f"{r:.2f} (n = {n})" if n else "-")
        rows.append(row)
        print(f"| {row['campaign']} | {100 * lR.mean():.0f} / {100 * lN.mean():.0f} | "
              f"{ci[0]:.2f}-{ci[1]:.2f} | " + " | ".join(cells) + " |")
    # the impulsive campaigns' dV ratio (thesis 0.4745 / 0.4312 = 1.100) with its interval
    print("\n| impulsive campaign | LOS R / NR % | dV ratio R / NR | paired bootstrap 95 % CI |")
    print("|---|---|---|---|")
    for f in sorted(glob.glob(os.path.join(root, "nrho-mc-impulsive*", "campaign.parquet"))):
        t = pq.read_table(f).to_pydict()
        dR = np.asarray(t["result.robust.dv_l1_m_s"], float)
        dN = np.asarray(t["result.nominal.dv_l1_m_s"], float)
        lR = np.asarray(t["result.robust.los_satisfied"], float)
        lN = np.asarray(t["result.nominal.los_satisfied"], float)
        ci, r = ratio_bootstrap_interval(dR, dN), float(dR.mean() / dN.mean())
        rows.append({"campaign": os.path.basename(os.path.dirname(f)), "dv_ratio": r,
                     "ci95": ci, "runs": dR.size})
        print(f"| {rows[-1]['campaign']} | {100 * lR.mean():.0f} / {100 * lN.mean():.0f} | "
              f"{r:.4f} | {ci[0]:.4f}-{ci[1]:.4f} |")
    return rows


def actions(seeds: int, names: list[str], first: int = 1000,
            config: str | None = None) -> dict[str, dict]:
    """Both controllers on seeds ``first ..`` for each ``infeasible_action`` (on the
    continuous preset, or ``config`` layered on it)."""
    from proxops.scenarios.nrho import load_scenario, simulate

    out: dict[str, dict] = {}
    print("| infeasible_action | effort R / NR (mean) | ratio | LOS R / NR % | runs with a failed "
          "QP, R / NR | NR effort, runs with / without a failed QP | relaxed steps R / NR, "
          "largest relaxation [m] | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for act in names:
        sc = load_scenario(config, "continuous", {"controller": {"infeasible_action": act}})
        t0 = time.process_time()
        m: dict[str, dict[str, list]] = {"robust": {}, "nominal": {}}
        for seed in range(first, first + seeds):
            for ctl in ("robust", "nominal"):
                r = simulate(sc, ctl, seed, record=False).metrics
                for key in ("control_effort_um2_s4", "los_satisfied", "qp_infeasible",
                            "los_relaxation_steps", "los_relaxation_max_m"):
                    m[ctl].setdefault(key, []).append(r.get(key, 0))
        cpu = time.process_time() - t0
        e = {c: np.asarray(m[c]["control_effort_um2_s4"], float) for c in m}
        los = {c: 100 * np.mean(m[c]["los_satisfied"]) for c in m}
        fail = {c: np.asarray(m[c]["qp_infeasible"]) > 0 for c in m}
        nr_f = e["nominal"][fail["nominal"]]
        nr_ok = e["nominal"][~fail["nominal"]]
        relax = {c: (int(np.sum(m[c]["los_relaxation_steps"])),
                     float(np.max(m[c]["los_relaxation_max_m"]))) for c in m}
        out[act] = {"effort": {c: float(e[c].mean()) for c in e},
                    "ratio": float(e["robust"].mean() / e["nominal"].mean()), "los": los,
                    "failed_runs": {c: int(fail[c].sum()) for c in fail},
                    "nominal_effort_failed": float(nr_f.mean()) if nr_f.size else None,
                    "nominal_effort_not_failed": float(nr_ok.mean()) if nr_ok.size else None,
                    "relaxation": relax, "cpu_s": cpu, "seeds": seeds,
                    "per_seed": {c: e[c].tolist() for c in e},
                    "failed": {c: fail[c].tolist() for c in fail}}
        o = out[act]
        print(f"| {act} | {o['effort']['robust']:.0f} / {o['effort']['nominal']:.0f} | "
              f"{o['ratio']:.2f} | {los['robust']:.0f} / {los['nominal']:.0f} | "
              f"{o['failed_runs']['robust']} / {o['failed_runs']['nominal']} | "
              f"{_fmt(o['nominal_effort_failed'])} / {_fmt(o['nominal_effort_not_failed'])} | "
              f"{relax['robust'][0]} / {relax['nominal'][0]}, "
              f"{max(relax['robust'][1], relax['nominal'][1]):.1f} | {cpu:.1f} |", flush=True)
    return out


def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.0f}"


def main(argv: list[str] | None = None) -> object:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--actions", default="previous-plan,least-violation")
    ap.add_argument("--archives", action="store_true")
    ap.add_argument("--config", default=None)
    a = ap.parse_args(argv)
    if a.archives:
        return archives()
    return actions(a.seeds, [s.strip() for s in a.actions.split(",") if s.strip()],
                   a.first_seed, a.config)


if __name__ == "__main__":
    main()
