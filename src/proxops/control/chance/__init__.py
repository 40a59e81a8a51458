"""Chance-constrained robust MPC for rendezvous along an NRHO (thesis ch. 4, notes Secs. 3-6).

* :mod:`.tightening`: the chi-square level ``alpha`` and the LOS tightening ``b_dx`` of thesis
  (4.26)/(4.31) with the notes' corrections (per-disturbance rows, the mean counted once, the
  index set of the samples);
* :mod:`.impulsive`: the condensed stochastic prediction (4.38) on the LOS samples and the
  open-loop (4.44) and receding-horizon (4.47) QPs for impulses, robust or nominal;
* :mod:`.continuous`: the same for B-spline continuous thrust;
* :mod:`.plan`: :class:`ChancePlan`, the outcome of either program.
"""

from proxops.control.chance.impulsive import ImpulsiveChanceMpc, ImpulsiveMpcSettings
from proxops.control.chance.plan import ChancePlan
from proxops.control.chance.tightening import chi2_level, los_tightening

__all__ = [
    "ChancePlan",
    "ImpulsiveChanceMpc",
    "ImpulsiveMpcSettings",
    "chi2_level",
    "los_tightening",
]
