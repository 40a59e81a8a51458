"""How much can constellation fusion speed up the degree-2 convergence? (thesis Sec. 6.5.4)

What it shows: whether N-fold information explains the thesis's constellation speed-up.
Reads a single satellite's ``gravity.parquet`` (from ``proxops run eros --navigation ukf``)
and fits the decay of the relative error |δ(t)| of C20, C22 and S22 as a power law
|δ| ~ t^-p over the window where |δ| falls through the thesis's 20% threshold (6.66)
(between 8% and 60%, the last time each is crossed). If fusing N equal satellites acts as N
times the information, the fused error is the single one divided by sqrt(N), and the time to
reach 20% shrinks by N^(1/(2p)). Printed: p per coefficient and that speed-up for N = 3, 6, 9,
to compare with the measured constellation speed-ups (1.2-1.3x at 6 h) and the thesis's (2-3.5x),
and |δ| at a few times of the first 6 h (the decay is not monotone).

    python examples/eros_fusion_speedup.py RUN_FOLDER
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def fit_decay(t_h: np.ndarray, err: np.ndarray, lo: float = 0.08, hi: float = 0.60
              ) -> dict[str, float]:
    """Least-squares slope of log|δ| vs log t between the last crossings of ``hi`` and
    ``lo`` (or the end of the series); returns p, the window and the number of points."""
    above_hi = np.nonzero(err > hi)[0]
    i0 = above_hi[-1] + 1 if above_hi.size else 0
    above_lo = np.nonzero(err > lo)[0]
    i1 = above_lo[-1] + 1 if above_lo.size else err.size
    sel = slice(i0, max(i1, i0 + 2))
    tt, ee = t_h[sel], err[sel]
    ok = (tt > 0) & (ee > 0)
    slope = np.polyfit(np.log(tt[ok]), np.log(ee[ok]), 1)[0]
    return {"p": float(-slope), "t0_h": float(tt[ok][0]), "t1_h": float(tt[ok][-1]),
            "points": int(ok.sum())}


def main(folder: str) -> dict:
    import pyarrow.parquet as pq

    from proxops.astro.smallbody.eros import ErosModel

    tab = pq.read_table(Path(folder) / "gravity.parquet").to_pydict()
    t_h = np.asarray(tab["t_s"]) / 3600.0
    f = ErosModel().gravity
    truth = {"C20": f.C[2, 0], "C22": f.C[2, 2], "S22": f.S[2, 2]}
    out = {}
    for name, c in truth.items():
        err = np.abs(np.asarray(tab[name]) / c - 1.0)
        fit = fit_decay(t_h, err)
        fit["speedup_N"] = {n: float(n ** (1.0 / (2.0 * fit["p"]))) if fit["p"] > 0 else None
                            for n in (3, 6, 9)}
        # the decay is not monotone: |δ| at a few times shows the excursions above 20%
        fit["abs_error_at_h"] = {h: round(float(np.interp(h, t_h, err)), 3)
                                 for h in (0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 5, 6)}
        out[name] = fit
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main(sys.argv[1])
