"""proxops.ibs: ion-beam plume, target geometry and force/torque kernels (IBS paper Sec. 3).

* :mod:`~proxops.ibs.plume`: self-similar plume (eqs. 18-21), analytic full-impact force;
* :mod:`~proxops.ibs.geometry`: targets as signed distance functions (eq. 22);
* :mod:`~proxops.ibs.grid`: beam discretization (eqs. 24-25), paper and accurate rules;
* :mod:`~proxops.ibs.kernels`: compiled kernels (exact intersection, ray marching, accurate);
* :mod:`~proxops.ibs.model`: :func:`beam_force_torque` and :class:`BeamModel`;
* :mod:`~proxops.ibs.baseline`: plain-numpy ray marching (benchmark baseline).
"""

from proxops.ibs.geometry import Box, Cylinder, Placed, Sphere, Union
from proxops.ibs.grid import ALPHA_RULES, GRID_RULES, BeamGrid, make_grid
from proxops.ibs.kernels import (
    force_torque_accurate,
    force_torque_exact,
    force_torque_exact_hull,
    force_torque_raymarch,
    force_torque_raymarch_scene,
)
from proxops.ibs.model import METHODS, BeamModel, beam_force_torque
from proxops.ibs.plume import (
    BeamParameters,
    axial_force_integral,
    force_density,
    full_impact_force,
    radial_force_integral,
)

__all__ = [
    "ALPHA_RULES",
    "GRID_RULES",
    "METHODS",
    "BeamGrid",
    "BeamModel",
    "BeamParameters",
    "Box",
    "Cylinder",
    "Placed",
    "Sphere",
    "Union",
    "axial_force_integral",
    "beam_force_torque",
    "force_density",
    "force_torque_accurate",
    "force_torque_exact",
    "force_torque_exact_hull",
    "force_torque_raymarch",
    "force_torque_raymarch_scene",
    "full_impact_force",
    "make_grid",
    "radial_force_integral",
]
