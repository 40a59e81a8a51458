"""Clamped B-splines: knot vectors, basis matrices, derivatives and integrals.

Thesis Appendix A: ``s(t) = sum_i B_{i,q}(t) c_i`` with the Cox-de Boor basis (A.1). A clamped
knot vector repeats each end point ``q + 1`` times (notes ch. 3 Sec. 6.1 [FIX]: the printed
"q/2 + 3" copies cannot be right), so ``s(t0) = c_1`` and ``s(tf) = c_{n_c}``, and
``n_knots = n_c + q + 1`` (thesis Remark A2). Used by the flatness planner (attitude MRPs,
q = 5, thesis ch. 3) and the continuous-thrust NRHO controller (accelerations, q = 4, ch. 4).

The basis matrices come from :class:`scipy.interpolate.BSpline`, which evaluates the right end
``tf`` in the last non-empty span (with half-open spans every basis function would vanish
there, notes ch. 3 Sec. 6.1 pitfall).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline

from proxops.validation import InputError, require_finite

__all__ = ["ClampedBSpline", "clamped_knots"]


def clamped_knots(breakpoints: ArrayLike, degree: int) -> np.ndarray:
    """Clamped knot vector: the first and last breakpoints repeated ``degree + 1`` times, the
    interior ones once. ``breakpoints`` must be strictly increasing (at least two)."""
    b = require_finite("breakpoints", breakpoints).ravel()
    if b.size < 2 or np.any(np.diff(b) <= 0.0):
        raise InputError("breakpoints", b, "must be at least two strictly increasing times")
    q = _degree(degree)
    return np.concatenate([np.full(q, b[0]), b, np.full(q, b[-1])])


def _degree(degree: int) -> int:
    if isinstance(degree, bool) or int(degree) != degree or degree < 0:
        raise InputError("degree", degree, "must be an integer >= 0")
    return int(degree)


@dataclass(frozen=True)
class ClampedBSpline:
    """A clamped B-spline space of degree ``degree`` on ``breakpoints``.

    ``n_coeffs = len(breakpoints) + degree - 1`` control points. Every method works on the
    whole basis at once: ``basis(t, nu)`` is the ``(len(t), n_coeffs)`` matrix
    ``[d^nu B_j / dt^nu (t_i)]``, so ``basis(t, nu) @ C`` evaluates a spline with control
    points ``C`` (shape ``(n_coeffs,)`` or ``(n_coeffs, dim)``).
    """

    breakpoints: np.ndarray
    degree: int
    knots: np.ndarray = field(init=False, repr=False)
    _splines: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        q = _degree(self.degree)
        object.__setattr__(self, "degree", q)
        knots = clamped_knots(self.breakpoints, q)
        object.__setattr__(self, "breakpoints", np.asarray(self.breakpoints, float).ravel())
        object.__setattr__(self, "knots", knots)
        base = BSpline(knots, np.eye(knots.size - q - 1), q, extrapolate=False)
        object.__setattr__(self, "_splines", {0: base})

    @property
    def n_coeffs(self) -> int:
        """Number of control points (``n_knots - degree - 1``)."""
        return self.knots.size - self.degree - 1

    @property
    def t0(self) -> float:
        return float(self.breakpoints[0])

    @property
    def tf(self) -> float:
        return float(self.breakpoints[-1])

    def _spline(self, nu: int) -> BSpline:
        if nu not in self._splines:
            base = self._splines[0]
            self._splines[nu] = base.derivative(nu) if nu > 0 else base.antiderivative(-nu)
        return self._splines[nu]

    def _times(self, t: ArrayLike) -> np.ndarray:
        tt = np.atleast_1d(require_finite("t", t)).astype(float).ravel()
        span = self.tf - self.t0
        tol = 1e-12 * max(1.0, abs(self.t0), abs(self.tf), span)
        if np.any(tt < self.t0 - tol) or np.any(tt > self.tf + tol):
            raise InputError("t", tt, f"must lie in [{self.t0}, {self.tf}]")
        return np.clip(tt, self.t0, self.tf)

    def basis(self, t: ArrayLike, nu: int = 0) -> np.ndarray:
        """``(len(t), n_coeffs)`` matrix of the ``nu``-th derivatives of the basis functions.

        ``nu`` may be negative: ``-1`` gives ``int_{t0}^{t} B_j``, the integrals of the basis
        (thesis eq. (4.37) integrates them against the STM).
        """
        if isinstance(nu, bool) or int(nu) != nu or nu < -1 or nu > self.degree:
            raise InputError("nu", nu, f"must be an integer in [-1, {self.degree}]")
        tt = self._times(t)
        out = self._spline(int(nu))(tt)
        if nu < 0:
            out = out - self._spline(-1)(np.array([self.t0]))
        return np.nan_to_num(np.asarray(out, float), nan=0.0)

    def evaluate(self, coeffs: ArrayLike, t: ArrayLike, nu: int = 0) -> np.ndarray:
        """The spline with control points ``coeffs`` (or its ``nu``-th derivative) at ``t``."""
        c = require_finite("coeffs", coeffs)
        if c.shape[0] != self.n_coeffs:
            raise InputError("coeffs", c.shape, f"must have {self.n_coeffs} rows")
        return self.basis(t, nu) @ c
