"""Three-body models: the circular restricted three-body problem (CRTBP), its periodic orbits
(halo / NRHO family by differential correction and continuation), the RTBP LVLH frame of
Franzini (thesis (2.52)) and the linearized relative motion along a periodic orbit.

Modules: :mod:`.system` (constants and scaling), :mod:`.dynamics` (compiled equations of motion
and variational equations, non-dimensional), :mod:`.periodic` (corrector, continuation,
monodromy, stability index), :mod:`.lvlh` (the frame and its rates), :mod:`.relative` (the
LVLH state transition matrices along the orbit, computed once and cached).
"""

from proxops.astro.crtbp.dynamics import crtbp_rhs, jacobi_constant, propagate, propagate_stm
from proxops.astro.crtbp.lvlh import LvlhFrame, lvlh_frame
from proxops.astro.crtbp.periodic import (
    PeriodicOrbit,
    correct_halo,
    halo_by_period,
    nrho,
)
from proxops.astro.crtbp.relative import RelativeStmTable, relative_stm_table
from proxops.astro.crtbp.system import EARTH_MOON, CrtbpSystem

__all__ = [
    "EARTH_MOON",
    "CrtbpSystem",
    "LvlhFrame",
    "PeriodicOrbit",
    "RelativeStmTable",
    "correct_halo",
    "crtbp_rhs",
    "halo_by_period",
    "jacobi_constant",
    "lvlh_frame",
    "nrho",
    "propagate",
    "propagate_stm",
    "relative_stm_table",
]
