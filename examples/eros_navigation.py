"""Eros navigation in a few lines of the Python API (thesis ch. 6, navigation half).

What it shows: how the pieces are wired: the 15x15 NEAR15A truth with Sun and SRP, the camera +
LIDAR landmark sensors on the 1708-plate shape model, the star tracker and gyro, the orbit UKF
(the default's 51 states: degree 6 + thrust lag + RK4; ``NavigationConfig(n_orbit_filter=4,
orbit_actuator_lag=0.0, tuning=FilterTuning(orbit_process="euler"))`` is the thesis's 27) and
the 14-state attitude UKF (thesis Algorithm 4 with adaptive process noise), run
for a few hours at i0 = 90 deg; prints the navigation errors and the degree-2 gravity
estimates. The full 14-day study is ``proxops run eros-navigation`` (see docs/RESULTS.md).

    PYTHONPATH=src python examples/eros_navigation.py [hours]
"""

import sys

import numpy as np

from proxops.scenarios.eros import NavigationConfig, navigation_metrics, simulate_navigation


def main(hours: float = 2.0) -> dict:
    cfg = NavigationConfig(inclination_deg=90.0, days=hours / 24.0, seed=7)
    run = simulate_navigation(cfg)
    m = navigation_metrics(run, cfg.days)
    print(f"{hours:g} h at i0 = {cfg.inclination_deg:g} deg, {len(run.t)} orbit-UKF steps")
    print(f"position error mean / max: {m['total'][0]:.2f} / {m['total'][1]:.2f} m "
          f"(radial mean {m['radial'][0]:.2f} m)")
    print(f"attitude error max: {max(m['pitch'][1], m['roll'][1], m['yaw'][1]):.4f} deg")
    for name in ("C20", "C22", "S22"):
        i = run.coefficient_names.index(name)
        print(f"{name}: estimate {run.coef_orb[-1, i]: .5f} +- {run.coef_orb_sd[-1, i]:.5f}"
              f"  (NEAR15A {run.truth_coefficients[i]: .5f})")
    assert np.all(np.isfinite(run.pos_err_rtn))
    return m


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 2.0)
