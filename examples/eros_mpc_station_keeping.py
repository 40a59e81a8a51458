"""Eros station keeping with the learning-based orbit and attitude LTV MPC (thesis ch. 6).

What it shows, with the Python API: build the Algorithm 5 loop (truth, navigation, guidance,
the two MPCs) for a circular 34 km orbit at i0 = 90 deg, run a few orbit-MPC periods and print
the tracking error, the commands and the MPC step times. Navigation is `perfect` here (truth
state, converged 4x4/2x2 gravity); ``ErosRunConfig(navigation="ukf")`` (``proxops run eros
--navigation ukf``) flies the thesis's two UKFs instead.

    python examples/eros_mpc_station_keeping.py [hours]
"""

from __future__ import annotations

import sys

import numpy as np

from proxops.scenarios.eros.mission import build_loop, summarize
from proxops.scenarios.eros.mission_config import ErosRunConfig


def main(hours: float = 2.0) -> dict:
    cfg = ErosRunConfig(inclination_deg=90.0, controller="learning", days=hours / 24.0)
    loop, y = build_loop(cfg)
    t = 0.0
    for _ in range(max(1, int(hours * 3600 / loop.om.mpc.dt))):
        y = loop.orbit_period(t, y)  # one orbit-MPC period = 10 attitude periods
        t += loop.om.mpc.dt
        print(f"t = {t / 3600:5.2f} h  |r| - a = {loop.log.radius[-1] - 34e3:8.2f} m  "
              f"u_O = {np.array2string(loop.log.u[-1] * 1e6, precision=1)} um/s^2  "
              f"T_B = {np.array2string(loop.log.torque[-1] * 1e3, precision=4)} mN m")
    s = summarize(cfg, loop.log)
    print(f"fuel {s['fuel_kg']:.4f} kg, dR mean {s['dR_mean_m']:.2f} m, orbit MPC step "
          f"{1e3 * s['orbit_mpc_step_median_s']:.1f} ms, attitude MPC step "
          f"{1e3 * s['attitude_mpc_step_median_s']:.1f} ms (medians)")
    return s


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 2.0)
