"""The closed loop of issue 14 (``proxops run eros --navigation ukf``) with a chosen
``FilterTuning`` for the two UKFs (issue 13's filter options in the thesis's experiment).

What it shows: ``run eros`` builds the navigation with the default :class:`FilterTuning`;
this script runs the same ``run_eros`` with ``FilterTuning(star_noise=..., adapt_orbit=...)``
instead and writes the usual results folder (plus ``summary_script.json``). docs/RESULTS.md
(issue 13 section) has the 2-day comparison at i0 = 90 deg made with it.

    python examples/eros_filter_tuning_mpc_check.py OUT [--star-noise mapped|fixed]
        [--adapt-orbit all|dynamics] [--days 2] [--inclination 90] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import proxops.scenarios.eros.config as eros_config
from proxops.estimation.eros_filters import FilterTuning
from proxops.scenarios.eros.mission import run_eros
from proxops.scenarios.eros.mission_config import ErosRunConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--star-noise", default="mapped", choices=("mapped", "fixed"))
    ap.add_argument("--adapt-orbit", default="all", choices=("all", "dynamics"))
    ap.add_argument("--days", type=float, default=2.0)
    ap.add_argument("--inclination", type=float, default=90.0)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    tuning = FilterTuning(star_noise=a.star_noise, adapt_orbit=a.adapt_orbit)
    cfg = ErosRunConfig(inclination_deg=a.inclination, days=a.days, navigation="ukf",
                        seed=a.seed)  # checked before any work
    original = eros_config.NavigationConfig

    def with_tuning(*args, **kw):  # build_loop imports NavigationConfig from this module
        kw.setdefault("tuning", tuning)
        return original(*args, **kw)

    eros_config.NavigationConfig = with_tuning
    try:
        c0 = time.process_time()
        _, s = run_eros(cfg, a.out, quiet=True)
    finally:
        eros_config.NavigationConfig = original
    s["script_cpu_s"] = time.process_time() - c0
    s["filter_tuning"] = {"star_noise": a.star_noise, "adapt_orbit": a.adapt_orbit}
    Path(a.out, "summary_script.json").write_text(json.dumps(s, indent=1, default=str))
    g = s.get("gravity", {}).get("final_error_pct", {})
    deg2 = [round(g.get(k, float("nan")), 3) for k in ("C20", "C22", "S22")]
    print(f"fuel {s['fuel_kg']:.4f} kg, dR {s['dR_mean_m']:.1f} / {s['dR_max_m']:.1f} m, "
          f"T_U {s['torque_mean_mNm']:.3f} mN m, bias daily {s['gyro_bias_error_daily_deg_h']}"
          f" deg/h, C20 / C22 / S22 {deg2} %")


if __name__ == "__main__":
    main()
