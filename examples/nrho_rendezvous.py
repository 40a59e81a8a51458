"""NRHO rendezvous with chance-constrained robust MPC (thesis ch. 4), through the Python API.

What it shows: the wiring of model (4:1 NRHO, LVLH STM table), controller (robust and non-
robust impulsive MPC), estimator and nonlinear truth with mishaps: one realization of each
controller with the same seed (common random numbers), printing the LOS outcome, the total dV
and the disturbance estimate. Run with ``python examples/nrho_rendezvous.py [N_INTERVALS]``
(default the thesis's 40 intervals of 9 min). """

import sys

from proxops.astro.crtbp import nrho
from proxops.scenarios.nrho import load_scenario, simulate


def main(n_intervals: int = 40, seed: int = 7) -> dict:
    orbit = nrho("4:1")
    print(f"4:1 NRHO: period {orbit.period_days:.3f} d, stability index "
          f"{orbit.stability_index:.4f}, perilune altitude {orbit.perilune_altitude_km:.1f} km")
    scenario = load_scenario(overrides={"controller": {"n_intervals": n_intervals}})
    out = {}
    for controller in ("robust", "nominal"):
        run = simulate(scenario, controller, seed)
        m = run.metrics
        out[controller] = m
        print(f"{controller:8s} LOS {'ok' if m['los_satisfied'] else 'violated':8s} "
              f"sum|dV|_1 = {m['dv_l1_m_s']:.4f} m/s, final error "
              f"{m['terminal_position_error_m']:.2f} m, estimated disturbance "
              f"{1e3 * m['disturbance_velocity_mean_m_s']:.2f} mm/s")
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
