"""The additive acceleration mishap held for a run, against the robust LOS outcome (Fig. 4.16).

    python examples/nrho_held_additive.py docs/results/nrho-mc-continuous-per-run-mishaps

What it shows: for a continuous campaign folder run with ``mishaps.per_impulse = false`` (its
config TOML and ``campaign.parquet``), the L1 norm of the additive term each seed draws and
holds for the whole run (the uniform bias plus the Gaussian part, re-drawn here by the
scenario's own ``_mishap_draws`` from the seed, as the closed loop does), its range over the
campaign, the norms of the runs whose robust controller violated the cone, and the robust LOS
rate above and below a few thresholds, among them the thesis's 2.2 um/s^2 (Sec. 4.5.3:
"violations occur for |du|_1 > 2.2 um/s^2").
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from proxops.scenarios.nrho.config import load_scenario
from proxops.scenarios.nrho.mission import _mishap_draws


def main(folder: str) -> dict[str, float]:
    d = Path(folder)
    sc = load_scenario(next(d.glob("*.toml")), "continuous")
    t = pq.read_table(d / "campaign.parquet").to_pydict()
    seeds = np.array(t["param.seed"])
    ok = np.array(t["result.robust.los_satisfied"], bool)
    n = sc.controller.n_intervals + 1
    l1 = np.array([np.abs(_mishap_draws(sc, np.random.default_rng(int(s)), n)[2][0]).sum()
                   for s in seeds]) * 1e6  # um/s^2
    print(f"held additive |du|_1 [um/s^2]: min {l1.min():.2f}, median {np.median(l1):.2f}, "
          f"max {l1.max():.2f}")
    print(f"robust violating runs: {(~ok).sum()}, their |du|_1: {np.sort(l1[~ok]).round(2)}")
    for thr in (1.0, 1.5, 2.2):
        hi = l1 > thr
        print(f"|du|_1 > {thr}: {hi.sum()} runs, robust LOS satisfied "
              f"{100 * ok[hi].mean() if hi.any() else float('nan'):.0f} %; "
              f"<= {thr}: {(~hi).sum()} runs, {100 * ok[~hi].mean():.0f} %")
    return {"min": float(l1.min()), "max": float(l1.max()), "median": float(np.median(l1))}


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/results/nrho-mc-continuous-per-run-mishaps")
