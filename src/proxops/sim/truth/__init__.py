"""Truth plants: the high-fidelity models a closed loop propagates, one interface for all
(:class:`~proxops.sim.truth.base.TruthPlant`).

* :mod:`~proxops.sim.truth.ibs`: Ion Beam Shepherd chaser and tumbling target (paper Sec. 2);
* :mod:`~proxops.sim.truth.hovering`: leader and follower in ECI with J2 and drag (thesis
  Sec. 5.6.1).
"""

from proxops.sim.truth.base import TruthPlant, TruthPropagationError
from proxops.sim.truth.hovering import HoverTruth, HoverTruthParameters
from proxops.sim.truth.ibs import IbsTruth, IbsTruthParameters, TruthInputs

__all__ = [
    "HoverTruth",
    "HoverTruthParameters",
    "IbsTruth",
    "IbsTruthParameters",
    "TruthInputs",
    "TruthPlant",
    "TruthPropagationError",
]
