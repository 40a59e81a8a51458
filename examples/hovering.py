"""Event-based impulsive hovering in an eccentric orbit (thesis ch. 5), from the Python API.

What it shows: the pieces of a hovering experiment as separate objects a script wires
together: the scenario (``HoverScenario``, thesis Sec. 5.6.1), the truth plant (ECI J2 + drag
for leader and follower, ``build_truth``), the approach by the global stable controller
(Algorithm 7) until the relative state is in the admissible set S_D, then the hovering phase
with a chosen controller; the metrics are those of the thesis's studies (time in the box,
impulses, fuel). ``run_hovering`` would also write the results folder.

Run: ``python examples/hovering.py [orbits] [e0]``.
"""

from __future__ import annotations

import sys

from proxops.scenarios.hovering.config import load_scenario
from proxops.scenarios.hovering.mission import approach, build_truth, hover


def main(orbits: float = 2.0, e0: float = 0.1, controller: str = "event") -> dict[str, object]:
    scenario = load_scenario(preset="thesis", controller=controller, e0=e0,
                             overrides={"simulation": {"hover_orbits": orbits}})
    truth, orbit0, _ = build_truth(scenario)
    ap = approach(scenario, truth)
    print(f"approach: {'in S_D' if ap.acquired else 'NOT in S_D'} after "
          f"{ap.t / orbit0.period:.2f} orbits, {ap.run.n_impulses} impulses")
    h = hover(scenario, ap, scenario.controller.kind, truth)
    m = h.metrics
    print(f"{orbits:g} orbits with '{controller}' at e0 = {e0:g}: "
          f"{m['time_in_box_pct']:.2f} % in the box, {m['impulses_executed']} impulses, "
          f"{100 * m['fuel_m_s']:.2f} cm/s")
    return {"approach_acquired": ap.acquired, **m}


if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 2.0, float(args[1]) if len(args) > 1 else 0.1)
