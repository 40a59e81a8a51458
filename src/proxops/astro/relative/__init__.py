"""Keplerian linear relative motion in true anomaly (thesis Ch. 2.5-2.7), in the THESIS LVLH
frame (x along-track, y opposite the orbit normal, z radial towards the Earth).

* :mod:`~proxops.astro.relative.orbit`: :class:`LeaderOrbit` (``k^2``, anomalies, drift integral);
* :mod:`~proxops.astro.relative.yamanaka`: Tschauner-Hempel scaling, Yamanaka-Ankersen STM, the
  relative-parameter vector ``d`` with ``W``, ``W^-1``, ``A_D``, ``Phi_D`` and ``B_D``;
* :mod:`~proxops.astro.relative.inertial`: inertial states of a follower given in the
  leader's thesis LVLH frame, and the Earth constants of thesis Sec. 5.6.1.

The hovering truth plant (both spacecraft in ECI with J2 and drag) is
:class:`proxops.sim.truth.HoverTruth`.
"""

from proxops.astro.relative.inertial import (
    THESIS_J2,
    THESIS_MU,
    THESIS_R_EARTH,
    relative_state_thesis,
    thesis_state_to_eci,
)
from proxops.astro.relative.orbit import LeaderOrbit, mean_from_true, true_from_mean
from proxops.astro.relative.yamanaka import (
    a_d_matrix,
    apply_impulse_d,
    b_d_input_matrix,
    b_d_matrix,
    d_to_state,
    drift_integral,
    from_scaled,
    phi_d,
    positions_from_d,
    propagate_d,
    scaling_matrix,
    state_to_d,
    th_matrix,
    to_scaled,
    w_inverse,
    w_matrix,
    ya_fundamental,
    ya_propagate,
    ya_stm,
    ya_time_factors,
    ya_time_stm,
)

__all__ = [
    "THESIS_J2",
    "THESIS_MU",
    "THESIS_R_EARTH",
    "LeaderOrbit",
    "a_d_matrix",
    "apply_impulse_d",
    "b_d_input_matrix",
    "b_d_matrix",
    "d_to_state",
    "drift_integral",
    "from_scaled",
    "mean_from_true",
    "phi_d",
    "positions_from_d",
    "propagate_d",
    "relative_state_thesis",
    "scaling_matrix",
    "state_to_d",
    "th_matrix",
    "thesis_state_to_eci",
    "to_scaled",
    "true_from_mean",
    "w_inverse",
    "w_matrix",
    "ya_fundamental",
    "ya_propagate",
    "ya_stm",
    "ya_time_factors",
    "ya_time_stm",
]
