"""6-DOF rendezvous with flatness-based planning and the linearized QP MPC (thesis ch. 3).

Model (:mod:`proxops.control.flatness.problem`: vehicle, target orbit, boundary conditions),
planner (LP warm start, NLP), controller (:class:`~proxops.control.flatness.mpc.FlatnessMpc`)
and truth (:class:`~proxops.sim.truth.rendezvous.RendezvousTruth`) are separate objects wired
here: :func:`run_rendezvous` (one realization into a results folder) and
:func:`run_monte_carlo` (the 100-realization campaign, NLP solved once).
"""

from proxops.scenarios.rendezvous.config import PRESETS, RendezvousScenario, load_scenario
from proxops.scenarios.rendezvous.mission import Mishaps, run_closed_loop
from proxops.scenarios.rendezvous.run import MissionPlan, plan_mission, run_rendezvous

__all__ = [
           "PRESETS",
           "Mishaps",
           "MissionPlan",
           "RendezvousScenario",
           "load_scenario",
           "plan_mission",
           "run_closed_loop",
           "run_rendezvous",
]
