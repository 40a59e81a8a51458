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
    ``attempts`` names the outcome of every program tried at this step, in order (at ``k = 0``
    the hard program, then the soft one if the first failed): the solver's status
    (``"optimal"``, DAQP's ``"optimal_inexact"`` (flag 4), ``"infeasible"``,
    ``"iteration_limit"``, ...), or ``"rejected_<status>"`` when the solver reported success
    but the point failed the post-solve row check; the last entry is the step's outcome.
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
    attempts: tuple[str, ...] = ()
