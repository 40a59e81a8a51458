"""The IBS deorbit mission (IBS paper Sec. 5), built from the Python API.

What it shows: a scenario is data (``IbsScenario``: the paper's parameters plus run control,
loadable from TOML or built in code); the mission object wires the truth plant (compiled
J2 + drag + beam dynamics of both spacecraft), the sensor model and the robust MPC together
and is advanced one control instant (T_c = 120 s) at a time. Here the scenario is changed in
code (a heavier target), run for a fraction of a day, and the headline numbers are printed;
``run_mission`` would also write the results folder (what ``proxops run ibs-deorbit`` does).

Run: ``python examples/ibs_mission.py [days]`` (the paper's mission is 165 days, ~2.5 min).
"""

from __future__ import annotations

import sys

from proxops.scenarios.ibs_deorbit.config import IbsScenario, load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission


def build_scenario(days: float) -> IbsScenario:
    base = load_scenario(preset="zenit2")  # the paper's numbers
    params = base.parameters.replace(m_t=9500.0)  # validated again (InputError if wrong)
    return IbsScenario(params, base.simulation, name="heavier-target").replace_simulation(
        max_days=days, checkpoint_days=0.0)


def main(days: float = 0.1, tuning=None) -> dict[str, object]:
    """Run ``days`` of the mission; ``tuning`` reuses an earlier synthesis (same parameters)."""
    mission = IbsMission(build_scenario(days), tuning=tuning)
    print(f"controller tuned at {mission.tuning.altitude_km:.1f} km, "
          f"{mission.tuning.m_c:.1f} kg (synthesis {mission.tuning.synthesis_s:.1f} s)")
    while not mission.done():
        mission.step()
    s = mission.summary(wall_s=0.0)
    print(f"{s['simulated_days']:.3f} days: mean altitude {s['final_altitude_km']:.2f} km, "
          f"fuel {1e3 * s['fuel_kg']['total']:.1f} g, {s['control_instants']} control "
          f"instants, {s['control_instants_outside_X']} outside X, "
          f"{s['qp_fallbacks']} QP fallbacks")
    return s


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 0.1)
