"""Hovering cases of the eccentricity study under the two readings of US76 above 1000 km.

``extrapolate``: the kernel's exponential law with the top segment's scale height (current);
``hold``: the 1000-km density at every altitude above (the old clamp, emulated by appending a
flat table node at 1e9 m, which the kernel holds constant). Same scenario, same case, same
code otherwise: the approach and the four hovering controllers run under each. Adds the
rows to ``compare.json`` next to this file.

    python docs/results/hovering-atmosphere-top/compare.py [E0 ...]   # run, add to compare.json
    python docs/results/hovering-atmosphere-top/compare.py --table     # the table in RESULTS.md
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from proxops.scenarios.hovering import load_scenario
from proxops.scenarios.hovering.mission import approach, build_truth, hover
from proxops.scenarios.hovering.sweep import study_cases

KEYS = ("time_in_box_pct", "impulses_executed", "impulses_computed", "fuel_m_s")


def run_case(case: dict, mode: str) -> dict:
    base = load_scenario(None, "thesis")
    sc = base.with_changes(parameters={k: case[k] for k in ("e0", "dv_min_m_s", "dv_max_m_s")})
    truth = build_truth(sc)[0]
    if mode == "hold":
        p, h, lr = truth._args
        truth._args = (p, np.append(h, 1e9), np.append(lr, lr[-1]))
    t0 = time.perf_counter()
    ap = approach(base.with_changes(parameters={"e0": case["e0"]}), truth)
    out = {"approach_acquired": bool(ap.acquired),
           "approach_end_rel_eci_m": (ap.y[6:9] - ap.y[0:3]).tolist(), "controllers": {}}
    for kind in ("event", "event-reactive", "global", "global-30"):
        h = hover(sc, ap, kind, truth)
        out["controllers"][kind] = {k: h.metrics.get(k) for k in KEYS}
        out["controllers"][kind]["end_state_thesis_lvlh"] = np.asarray(h.run.states[-1]).tolist()
    out["wall_s"] = time.perf_counter() - t0
    return out


def main(e0s: list[float]) -> None:
    cases = study_cases("hovering-eccentricity", load_scenario(None, "thesis"), 50)
    grid = np.array([c["e0"] for c in cases])
    res = []
    for e0 in e0s:
        case = cases[int(np.argmin(np.abs(grid - e0)))]
        row = {"e0": case["e0"], "index": case["index"]}
        for mode in ("extrapolate", "hold"):
            row[mode] = run_case(case, mode)
            print(case["e0"], mode, json.dumps(row[mode]["controllers"]), flush=True)
        res.append(row)
    path = Path(__file__).with_name("compare.json")  # rows of other e0 already there are kept
    old = json.loads(path.read_text()) if path.exists() else []
    done = {r["index"] for r in res}
    rows = sorted([r for r in old if r["index"] not in done] + res, key=lambda r: r["index"])
    path.write_text(json.dumps(rows, indent=1) + "\n")


def table() -> None:
    """Print compare.json as a markdown table (extrapolate / hold per entry)."""
    rows = json.loads(Path(__file__).with_name("compare.json").read_text())
    print("| e0 | controller | time in box [%] | impulses executed | fuel (L1) [cm/s] "
          "| end position apart [m] |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        ex, ho = r["extrapolate"], r["hold"]
        gap = np.linalg.norm(np.subtract(ex["approach_end_rel_eci_m"],
                                         ho["approach_end_rel_eci_m"]))
        print(f"| {r['e0']:.3f} | approach | acquired {ex['approach_acquired']} / "
              f"{ho['approach_acquired']} | | | {gap:.2f} |")
        for kind, a in ex["controllers"].items():
            b = ho["controllers"][kind]
            d = np.linalg.norm(np.subtract(a["end_state_thesis_lvlh"][:3],
                                           b["end_state_thesis_lvlh"][:3]))
            print(f"| | {kind} | {a['time_in_box_pct']:.2f} / {b['time_in_box_pct']:.2f} | "
                  f"{a['impulses_executed']} / {b['impulses_executed']} | "
                  f"{100 * a['fuel_m_s']:.2f} / {100 * b['fuel_m_s']:.2f} | {d:.1f} |")


if __name__ == "__main__":
    if sys.argv[1:] == ["--table"]:
        table()
    else:
        main([float(a) for a in sys.argv[1:]] or [0.2, 0.6])
