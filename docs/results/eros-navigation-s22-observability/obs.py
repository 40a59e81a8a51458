"""Focus 1b: the orbit filter's own S22 (and C20, C22) 1-sigma by inclination, relative to the
truth, at days 1, 3, 7, 14, and the end error in sigma; from the archived hold runs."""
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
print("run | coef | sd/|true| [%] at day 1 / 3 / 7 / 14 | end error [%] | end error / sd")
for d in sys.argv[1:]:
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"]) / 86400
    for n, m, cs in ((2, 0, "C"), (2, 2, "C"), (2, 2, "S")):
        true = (f.C if cs == "C" else f.S)[n, m]
        e = np.asarray(ts[f"est_{cs}{n}{m}"]) - true
        sd = np.asarray(ts[f"sd_{cs}{n}{m}"])
        idx = [np.searchsorted(t, x) - 1 for x in (1, 3, 7, 14)]
        rel = " / ".join(f"{100 * sd[i] / abs(true):.3f}" for i in idx)
        print(f"{d.split('/')[-1]} | {cs}{n}{m} | {rel} | {100 * e[-1] / abs(true):+.2f} |"
              f" {e[-1] / sd[-1]:+.1f}")
