"""Inertial states of a follower given relative to a leader in the thesis LVLH frame, and the
Earth constants of thesis Sec. 5.6.1.

The thesis LVLH frame (x along-track, y opposite the orbit normal, z radial towards the
Earth) is related to the paper LVLH of :mod:`proxops.astro.frames` by ``R_LVLH_TO_THESIS``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.frames import R_LVLH_TO_THESIS, eci_to_lvlh, lvlh_to_eci
from proxops.validation import require_shape

__all__ = [
    "THESIS_J2",
    "THESIS_MU",
    "THESIS_R_EARTH",
    "relative_state_thesis",
    "thesis_state_to_eci",
]

THESIS_MU = 398600.4e9
"""Gravitational parameter of thesis Sec. 5.6.1 [m^3/s^2]."""
THESIS_J2 = 1.08264e-3
"""J2 of thesis Sec. 5.6.1."""
THESIS_R_EARTH = 6378.14e3
"""Normalization (equatorial) radius of thesis Sec. 5.6.1 [m]."""


def relative_state_thesis(
    r_leader: ArrayLike, v_leader: ArrayLike, r_follower: ArrayLike, v_follower: ArrayLike,
    a_leader: ArrayLike | None = None,
) -> np.ndarray:
    """Follower state relative to the leader in the thesis LVLH frame, ``[x, y, z, vx, vy, vz]``.

    The velocity is the derivative of the LVLH coordinates; pass the leader's acceleration
    ``a_leader`` to include the frame's roll rate due to out-of-plane perturbations.
    """
    rho, rho_dot = eci_to_lvlh(np.asarray(r_follower, float), np.asarray(v_follower, float),
                               np.asarray(r_leader, float), np.asarray(v_leader, float),
                               None if a_leader is None else np.asarray(a_leader, float))
    return np.concatenate([R_LVLH_TO_THESIS @ rho, R_LVLH_TO_THESIS @ rho_dot])


def thesis_state_to_eci(
    state_thesis: ArrayLike, r_leader: ArrayLike, v_leader: ArrayLike,
    a_leader: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """ECI position and velocity of a follower given relative to the leader in thesis LVLH."""
    x = require_shape("state_thesis", state_thesis, (6,))
    return lvlh_to_eci(R_LVLH_TO_THESIS.T @ x[0:3], R_LVLH_TO_THESIS.T @ x[3:6],
                       np.asarray(r_leader, float), np.asarray(v_leader, float),
                       None if a_leader is None else np.asarray(a_leader, float))
