"""Beam discretization: ray directions and per-ray force weights (paper Sec. 3.4).

A :class:`BeamGrid` holds C-contiguous float64 arrays ``dirs`` (N, 3), unit ray directions in
CLVLH (paper eq. 24: ``[cos b sin a, -cos a, sin b sin a]``, the beam points along ``-y``), and
``weights`` (N,), the force magnitude [N] carried by each ray, so that the force on the target is

    F = sum_k weights[k] * dirs[k] * hit[k]                                   # paper eq. (26)

Two rules are provided.

``"paper"`` (:meth:`BeamGrid.paper`)
    The paper's "simple linear spacings in both alpha and beta" with the weight of eq. (25),
    ``w_ij = dF(alpha_i) dalpha dbeta``. The paper does not say which linear rule; we use the
    right-endpoint rule ``alpha_i = i alpha0 / N_alpha, i = 1..N_alpha`` with
    ``dalpha = alpha0 / N_alpha``, and ``beta_j = j 2 pi / N_beta, j = 0..N_beta-1`` with
    ``dbeta = 2 pi / N_beta``. Its full-impact force errs by +0.93, +0.63, +0.29, +0.152,
    +0.0158 % for ``N_alpha`` = 10, 20, 50, 100, 1000 (first order in ``1/N_alpha``). Evidence:
    Table 5 gives 2.979e-2 N (beam marching) against 2.975e-2 N (central projection) at full
    impact, a ratio in [1.0010, 1.0017] after rounding, which the right rule (+0.152 %) and
    MATLAB-style ``linspace(0, alpha0, N)`` with ``dalpha = alpha0 / (N - 1)`` (+0.154 %) meet
    and the left rule (-0.165 %) and the midpoint rule (+0.003 %) do not; and the
    ``N_beta = 10000`` column of Table 2 (0.76, 0.53, 0.26, 0.136, 0.0124 %) follows the right
    rule's sequence scaled by ~0.85 (its case is a near-full impact), whereas the left rule would
    give 2.24 % at ``N_alpha = 10``. The other rules stay selectable through ``alpha_rule``
    (``"right"``, ``"left"``, ``"midpoint"``, ``"linspace"``).

``"accurate"`` (:meth:`BeamGrid.accurate`)
    Cells ``[alpha_i, alpha_{i+1}] x [beta_j, beta_{j+1}]`` on uniform partitions, one ray per cell
    at ``beta`` mid-cell and at the cell's force centroid in ``alpha`` (``tan a_c = R_i / A_i``),
    weighted with the exact closed-form cell integrals (:mod:`proxops.ibs.plume`) so that the
    axial and radial forces of every fully hit alpha ring are exact: a full impact gives
    ``F_full`` to rounding for any ``N_alpha`` and the lateral force cancels for
    ``N_beta >= 2``. Only the silhouette remains discretized; :func:`proxops.ibs.kernels.
    force_torque_accurate` removes that error too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from proxops.ibs.plume import BeamParameters, axial_cum_t, force_density, radial_cum_t
from proxops.validation import InputError, require_choice

__all__ = ["ALPHA_RULES", "GRID_RULES", "BeamGrid", "make_grid"]

GRID_RULES = ("paper", "accurate")
ALPHA_RULES = ("right", "left", "midpoint", "linspace")


def _require_count(field_name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(field_name, value, "must be an integer >= 1")
    if value < 1:
        raise InputError(field_name, value, "must be an integer >= 1")
    return int(value)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class BeamGrid:
    """Ray directions (CLVLH, unit) and force weights [N] discretizing the beam cone."""

    dirs: np.ndarray
    weights: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    rule: str
    n_alpha: int
    n_beta: int
    beam: BeamParameters = field(default_factory=BeamParameters)

    @property
    def size(self) -> int:
        return int(self.weights.shape[0])

    def full_impact(self) -> np.ndarray:
        """Force [N, CLVLH] if every ray hits: ``sum_k w_k d_k``."""
        return self.weights @ self.dirs

    @property
    def hull(self) -> np.ndarray:
        """Indices of rays whose convex cone contains every ray of the grid (int64).

        Every ring shares the same ``beta`` values, so ray ``(alpha_i, beta_j)`` lies on the
        arc from the beam axis to the outer-ring ray ``(alpha_max, beta_j)``, and for
        ``n_beta >= 3`` uniformly spaced ``beta`` the axis lies in the cone of the outer ring:
        the outer ring is a hull. With ``n_beta < 3`` every ray is returned. Used by
        :func:`proxops.ibs.kernels.force_torque_exact_hull`.
        """
        if self.n_beta < 3:
            return np.arange(self.size, dtype=np.int64)
        return np.arange(self.size - self.n_beta, self.size, dtype=np.int64)

    @classmethod
    def paper(cls, n_alpha: int = 100, n_beta: int = 20, beam: BeamParameters | None = None,
              alpha_rule: str = "right") -> BeamGrid:
        """The paper's linear rule, eqs. (24)-(25) (see the module docstring for the choice)."""
        n_alpha = _require_count("n_alpha", n_alpha)
        n_beta = _require_count("n_beta", n_beta)
        alpha_rule = require_choice("alpha_rule", alpha_rule, ALPHA_RULES)
        beam = beam or BeamParameters()
        a0 = beam.alpha0
        i = np.arange(n_alpha, dtype=float)
        if alpha_rule == "right":
            alpha, da = (i + 1.0) * a0 / n_alpha, a0 / n_alpha
        elif alpha_rule == "left":
            alpha, da = i * a0 / n_alpha, a0 / n_alpha
        elif alpha_rule == "midpoint":
            alpha, da = (i + 0.5) * a0 / n_alpha, a0 / n_alpha
        else:  # MATLAB linspace(0, alpha0, N) with dalpha = alpha0 / (N - 1)
            if n_alpha < 2:
                raise InputError("n_alpha", n_alpha, "must be >= 2 for alpha_rule 'linspace'")
            alpha, da = np.linspace(0.0, a0, n_alpha), a0 / (n_alpha - 1)
        db = 2.0 * math.pi / n_beta
        beta = np.arange(n_beta, dtype=float) * db
        w_alpha = force_density(alpha, beam) * da * db  # paper eq. (25) without rho_hat
        return cls._build(alpha, beta, np.repeat(w_alpha, n_beta), "paper", beam)

    @classmethod
    def accurate(cls, n_alpha: int = 100, n_beta: int = 20,
                 beam: BeamParameters | None = None) -> BeamGrid:
        """Exact cell-integral weights, one ray per cell (see the module docstring)."""
        n_alpha = _require_count("n_alpha", n_alpha)
        n_beta = _require_count("n_beta", n_beta)
        beam = beam or BeamParameters()
        ta0, c = beam.tan_alpha0, beam.c
        edges = np.linspace(0.0, beam.alpha0, n_alpha + 1)
        t = np.tan(edges) ** 2 / (2.0 * ta0**2)  # t = tan^2 a / (2 tan^2 a0)
        ax = np.array([axial_cum_t(x, c) for x in t])
        rad = np.array([radial_cum_t(x, c, ta0) for x in t])
        a_i = beam.k * np.diff(ax)  # axial force per unit beta of ring i [N/rad]
        r_i = beam.k * np.diff(rad)  # radial force per unit beta of ring i [N/rad]
        alpha = np.arctan(r_i / a_i)  # force centroid: tan a_c = R_i / A_i
        db = 2.0 * math.pi / n_beta
        beta = (np.arange(n_beta, dtype=float) + 0.5) * db
        w_alpha = a_i * db / np.cos(alpha)  # axial part w cos a_c = A_i dbeta exactly
        return cls._build(alpha, beta, np.repeat(w_alpha, n_beta), "accurate", beam)

    @classmethod
    def _build(cls, alpha: np.ndarray, beta: np.ndarray, weights: np.ndarray, rule: str,
               beam: BeamParameters) -> BeamGrid:
        aa = np.repeat(alpha, beta.size)
        bb = np.tile(beta, alpha.size)
        sa = np.sin(aa)
        dirs = np.column_stack((np.cos(bb) * sa, -np.cos(aa), np.sin(bb) * sa))  # eq. (24)
        return cls(dirs=_frozen(dirs), weights=_frozen(weights), alpha=_frozen(aa),
                   beta=_frozen(bb), rule=rule, n_alpha=int(alpha.size), n_beta=int(beta.size),
                   beam=beam)


def make_grid(n_alpha: int = 100, n_beta: int = 20, rule: str = "accurate",
              beam: BeamParameters | None = None) -> BeamGrid:
    """Build a :class:`BeamGrid` with the ``"paper"`` or ``"accurate"`` rule."""
    rule = require_choice("rule", rule, GRID_RULES)
    if rule == "paper":
        return BeamGrid.paper(n_alpha, n_beta, beam)
    return BeamGrid.accurate(n_alpha, n_beta, beam)
