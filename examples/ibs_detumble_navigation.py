"""The beam-torque detumbling loop with raw and with Kalman navigation (issue 10 study).

What it shows: from a target tumbling at ~1 deg/s, the mission of the ``quick`` preset
(840 km, lidar noise, beam noise) runs ``steps`` control steps with and without the detumbling
outer loop
(``detumble_gain = 3.5e-4``, ``detumble_max_offset = 0.10``, as ``zenit2-detumble``), once
with the raw measurement and once with the Kalman filter. Printed: the target's angular
momentum at the end over the initial one, its rate, and the spread of the chaser's true
position (the beam torque about the target's centre is F (x_z, 0, -x_x), so this spread is
what the loop has to work with).

Run: ``python examples/ibs_detumble_navigation.py [steps]`` (default 1080 steps: 1.5 days;
~7 s of CPU per case, synthesis included, measured at load average ~10).
"""

from __future__ import annotations

import sys

import numpy as np

from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission


def main(steps: int = 1080) -> dict[tuple[str, float], float]:
    """Run the four cases; returns ``|H_end| / |H_0|`` per (navigation, gain)."""
    out = {}
    for nav in ("raw", "kalman"):
        for gain in (0.0, 3.5e-4):
            m = IbsMission(load_scenario(preset="quick", overrides={"parameters": {
                "navigation": nav, "detumble_gain": gain, "detumble_max_offset": 0.10,
                "omega_t0_deg": [0.3, 0.0, 1.0]}}))
            h0 = np.linalg.norm(m.target_momentum_clvlh())
            for _ in range(steps):
                m.step()
            x = np.asarray(m.recorder.as_dict(copy=False)["x"])
            ratio = float(np.linalg.norm(m.target_momentum_clvlh()) / h0)
            out[(nav, gain)] = ratio
            print(f"{nav:6s} gain {gain:.1e}: |H|/|H0| = {ratio:.3f}, rate "
                  f"{np.degrees(np.linalg.norm(m.y[16:19])):.3f} deg/s, true position std "
                  f"{np.round(100.0 * x[:, :3].std(axis=0), 2)} cm, outside X "
                  f"{m.counters.outside_x}, QP fallbacks {m.counters.qp_fallbacks}", flush=True)
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1080)
