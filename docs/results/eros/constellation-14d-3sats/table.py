"""Tables 6.14-6.16 side by side from runs' summary.json (final |error| % / convergence h).

    python table.py LABEL=RUN_FOLDER ... [--single LABEL]   (RUN_FOLDER holds summary.json)

Prints one row per run, the count of degree-3-4 coefficients below 20 % at the end, the
degree-2 speed-up of every run against --single (t_single / t_run), each run's mean control
figures per satellite, its QP failures and CPU, and, for constellations, each member's signed
pre-fusion S22 error and weight at the last fusion.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

COEFS = ["C20", "C22", "S22", "C31", "C33", "S31", "S33", "C40", "C42", "C44", "S42", "S44"]
DEG34 = COEFS[3:]


def main(argv: list[str]) -> None:
    single = None
    if "--single" in argv:
        i = argv.index("--single")
        single = argv[i + 1]
        argv = argv[:i] + argv[i + 2 :]
    runs = {}
    for a in argv:
        label, folder = a.split("=", 1)
        runs[label] = json.loads((Path(folder) / "summary.json").read_text())
    print("| final δ [%] / t conv [h] | " + " | ".join(COEFS) + " | deg 3-4 < 20 % |")
    print("|---" * (len(COEFS) + 2) + "|")
    for label, s in runs.items():
        e, t = s["gravity"]["final_error_pct"], s["gravity"]["convergence_time_h"]
        cells = [f"{e[c]:.3g} / {'n/c' if t[c] is None else f'{t[c]:.3g}'}" for c in COEFS]
        above = [f"{c} {e[c]:.1f}" for c in DEG34 if e[c] >= 20.0]
        n = len(DEG34) - len(above)
        print(f"| {label} | " + " | ".join(cells) + f" | {n} ({', '.join(above) or '-'}) |")
    if single:
        ts = runs[single]["gravity"]["convergence_time_h"]
        for label, s in runs.items():
            if label == single:
                continue
            t = s["gravity"]["convergence_time_h"]
            sp = [f"{c} {ts[c] / t[c]:.2f}x" if ts[c] and t[c] else f"{c} -" for c in COEFS[:3]]
            print(f"speed-up {single} / {label}: " + ", ".join(sp))
    for label, s in runs.items():
        sats = s.get("satellites") or [s]
        qo = sum(x.get("orbit_qp_failures", 0) or 0 for x in sats)
        qa = sum(x.get("attitude_qp_failures", 0) or 0 for x in sats)
        print(f"{label}: fuel {s['fuel_kg']:.4f} kg, dR mean / max {s['dR_mean_m']:.2f} / "
              f"{s['dR_max_m']:.2f} m, T_U {s['torque_mean_mNm']:.3f} mN m per satellite; "
              f"QP failures orbit / attitude {qo} / {qa}; CPU {s['cpu_s']:.0f} s "
              f"({s['cpu_s'] / s['simulated_days'] / len(sats):.1f} s per satellite-day), "
              f"load {', '.join(f'{x:.1f}' for x in s.get('load_average', []))}")
        fi = s.get("fusion_inputs")
        if fi:
            orb = [(x["a0_km"], x["inclination_deg"]) for x in sats]
            mem = ", ".join(
                f"{a:.0f} km {i:.0f}°: {err:+.2f} % (w {w:.2f})"
                for (a, i), err, w in zip(orb, fi["signed_error_pct"]["S22"], fi["weight"]["S22"])
            )
            print(f"  S22 at the last fusion, signed pre-fusion error (weight): {mem}")


if __name__ == "__main__":
    main(sys.argv[1:])
