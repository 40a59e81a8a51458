"""2-day window means of a constellation's fused coefficient errors (signed, % of |C|), and
their statistics over every fusion of days 4 to the end.

    python windows3.py LABEL=RUN_FOLDER ...   (RUN_FOLDER holds fusion_inputs.parquet)

The fused value at each fusion is recomputed from the logged inputs by (6.56)-(6.57),
F = Σ σ^-2 m / Σ σ^-2 (the run itself only logs the inputs), so the windows are comparable
with the single satellite's windows.txt of docs/results/eros-navigation-mpc-i90-lag-rk4/.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from proxops.astro.smallbody.eros import ErosModel


def main(argv: list[str]) -> None:
    grav = ErosModel().gravity
    for arg in argv:
        label, folder = arg.split("=", 1)
        tab = pq.read_table(Path(folder) / "fusion_inputs.parquet").to_pydict()
        sat = np.asarray(tab["satellite"])
        n_sat = int(sat.max()) + 1
        t_d = np.asarray(tab["t_s"])[::n_sat] / 86400.0
        for coef in ("C20", "C22", "S22"):
            c = (grav.C if coef[0] == "C" else grav.S)[int(coef[1]), int(coef[2])]
            m = np.asarray(tab[coef]).reshape(-1, n_sat)
            w = np.asarray(tab[f"{coef}_sigma"]).reshape(-1, n_sat) ** -2.0
            fused = 100.0 * ((w * m).sum(1) / w.sum(1) - c) / abs(c)  # (6.56)-(6.57)
            cells = []
            for d0 in range(0, int(np.ceil(t_d[-1])), 2):
                sel = (t_d >= d0) & (t_d < d0 + 2)
                if sel.any():
                    end = min(d0 + 2, t_d[-1])
                    cells.append(f"d{d0}-{end:g}: {fused[sel].mean():+.2f}")
            print(f"{label:10s} {coef} " + "  ".join(cells))
            s = t_d >= 4.0  # every fusion of days 4-14
            print(f"{label:10s} {coef} days 4-end: mean {fused[s].mean():+.2f}, sd "
                  f"{fused[s].std():.2f}, range {fused[s].min():+.2f} to {fused[s].max():+.2f}, "
                  f"|error| < 2.5 % {100 * (abs(fused[s]) < 2.5).mean():.0f} % of the time, "
                  f"mean |error| {abs(fused[s]).mean():.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
