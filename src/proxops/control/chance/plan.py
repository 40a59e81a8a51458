"""The outcome of one chance-constrained MPC program (impulsive or B-spline, thesis (4.47))."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ChancePlan"]


@dataclass
class ChancePlan:
    """One solved (or failed) program of step ``k``.

    ``control`` is ``None`` unless ``ok``; otherwise the impulses ``(N+1, 3)`` [m/s] at
    ``t_k .. t_{k+N}`` (:class:`~proxops.control.chance.ImpulsiveChanceMpc`) or the B-spline
    control points ``(n_c, 3)`` [m/s^2] (:class:`~proxops.control.chance.continuous.
    ContinuousChanceMpc`). ``terminal`` names the program solved (``"hard"``: the (4.44)
    equality at ``k = 0``; ``"soft"``: the gated penalty); ``predicted`` holds the predicted
    mean states at the LOS samples ``(n_samples, 6)``; ``iterations`` the solver's iterations
    on the program that gave the plan (or the last one tried; -1 if not reported).
    """

    k: int
    control: np.ndarray | None
    ok: bool
    status: str
    solve_s: float
    build_s: float
    terminal: str = "soft"
    predicted: np.ndarray | None = field(default=None, repr=False)
    iterations: int = -1
