"""Flatness-based 6-DOF rendezvous (thesis ch. 3) through the Python API.

What it shows: how the pieces are wired: the scenario's planning problem (vehicle, target orbit,
boundary conditions), the warm-start LP and its conversion, the flatness NLP (IPOPT), the QP
MPC and the nonlinear truth with thruster mishaps, for one closed-loop realization. With
``--short`` the lightweight vehicle flies a 5-minute, 6-interval version (seconds to run);
without it, the thesis's 15-minute lightweight scenario (minutes: the NLP dominates).

    python examples/rendezvous_flatness.py [--short] [--seed S]
"""

from __future__ import annotations

import argparse

from proxops.control.flatness.mpc import FlatnessMpc
from proxops.control.flatness.nlp import solve_nlp
from proxops.control.flatness.warm_start import convert_to_thruster_plan, solve_lp
from proxops.scenarios.rendezvous import load_scenario, run_closed_loop

SHORT = {"boundary": {"duration_s": 300.0, "position0_m": [120.0, 40.0, 40.0],
                      "velocity0_m_s": [-0.2, 0.0, 0.0]},
         "planner": {"n_intervals": 6, "n_rw": 4}}


def main(short: bool = True, seed: int = 1) -> dict:
    scenario = load_scenario(preset="lightweight", overrides=SHORT if short else None)
    problem = scenario.problem                       # model: vehicle, orbit, boundary values
    lp = solve_lp(problem)                           # 3-axis warm start (HiGHS)
    guess = convert_to_thruster_plan(problem, lp)    # thruster-1 impulses + attitude spline
    nlp = solve_nlp(problem, guess)                  # flatness NLP (CasADi + IPOPT)
    mpc = FlatnessMpc(problem, scenario.mpc)         # on-board QP controller
    result = run_closed_loop(problem, nlp.plan, mpc, scenario.mishaps, seed)  # truth + loop
    print(f"LP dV {lp.dv_total:.4f} m/s, NLP dV {nlp.plan.dv_total:.4f} m/s, "
          f"MPC dV {result['dv_mpc_m_s']:.4f} m/s")
    print(f"terminal errors: {result['terminal_position_error_m']:.3f} m, "
          f"{100 * result['terminal_velocity_error_m_s']:.2f} cm/s, "
          f"{result['terminal_attitude_error_deg']:.2f} deg; LOS violations "
          f"{result['los_violations']}, QP failures {result['qp_failures']}")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--short", action="store_true")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    main(a.short, a.seed)
