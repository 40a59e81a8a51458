"""proxops.sets: polytopes, boxes, zonotopes and (robust) invariant sets.

Everything works through support functions and LPs (scipy ``linprog`` with HiGHS); no vertex is
ever enumerated, so the 6-D state sets of the MPC (Urrios et al. 2024, Sec. 4.3-4.5) stay cheap.

* :class:`Polytope` -- H-representation {x : A x <= b}
* :class:`Box`, :class:`Zonotope` -- closed-form support functions
* :class:`ConvexSet` protocol, lazy :class:`MinkowskiSum` and :class:`LinearMap`
* :class:`LosCone` -- the five-plane line-of-sight cone of a docking port (thesis (3.4))
* :func:`tightened_sets`, :func:`max_positive_invariant`, :func:`is_invariant`
"""

from proxops.sets.box import Box
from proxops.sets.errors import EmptySetError, NotFinitelyDeterminedError, UnboundedSetError
from proxops.sets.invariant import (
    TightenedSets,
    disturbance_reach_set,
    is_invariant,
    max_positive_invariant,
    tightened_sets,
    tightening_margins,
)
from proxops.sets.los_cone import LosCone, los_sample_times
from proxops.sets.polytope import Polytope
from proxops.sets.support import ConvexSet, LinearMap, MinkowskiSum, support_values
from proxops.sets.zonotope import Zonotope

__all__ = [
    "Box",
    "ConvexSet",
    "EmptySetError",
    "LinearMap",
    "LosCone",
    "MinkowskiSum",
    "NotFinitelyDeterminedError",
    "Polytope",
    "TightenedSets",
    "UnboundedSetError",
    "Zonotope",
    "disturbance_reach_set",
    "is_invariant",
    "los_sample_times",
    "max_positive_invariant",
    "support_values",
    "tightened_sets",
    "tightening_margins",
]
