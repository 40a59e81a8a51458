"""Periodic orbits of the CRTBP: differential correction, continuation, monodromy, stability.

Thesis App. B (notes ch. 4 Sec. 10): a trajectory that crosses the ``xz`` plane perpendicularly
twice is periodic (time-reversal symmetry (B.2)). The orbits here start at the apolune crossing
``s0 = [x0, 0, z0, 0, vy0, 0]`` (``z0 < 0``: the southern L2 family) and, with the half period
``T/2`` fixed, a Newton iteration on ``(x0, z0, vy0)`` drives ``(y, vx, vz)(T/2)`` to zero (the
3 x 3 Jacobian comes from the STM rows 1, 3, 5 and columns 0, 2, 4). Fixing the period turns
the family's one parameter into the period itself, so a member is selected by its period and
reached by natural-parameter continuation in the period from a known seed (the 9:2 orbit of
notes 10.2, with a secant predictor).

Monodromy ``M = Phi(T, 0)``; eigenvalues (B.4) ``lambda_1 = 1/lambda_2`` real, a unit pair,
a complex pair on the unit circle; stability index (B.5) ``kappa = (|lambda_1| + |lambda_2|)/2``
(Zimovan 2017). The thesis calls the halo members with ``1 <= kappa <= 3`` NRHOs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from proxops.astro.crtbp.dynamics import jacobi_constant, propagate, propagate_stm
from proxops.astro.crtbp.system import (
    EARTH_MOON,
    MOON_RADIUS_KM,
    SYNODIC_MONTH_DAYS,
    CrtbpSystem,
)
from proxops.validation import InputError

__all__ = [
    "CorrectorError",
    "PeriodicOrbit",
    "correct_halo",
    "halo_by_period",
    "nrho",
    "require_family_period",
    "resonant_period_days",
]

SEED_9_2 = (1.0221, -0.1821, -0.1033)
"""Starting guess ``(x0, z0, vy0)`` of the 9:2 southern L2 NRHO (notes ch. 4 Sec. 10.2)."""
SEED_PERIOD_DAYS = 2 * SYNODIC_MONTH_DAYS / 9
FAMILY_PERIOD_DAYS = (6.0, 11.0)
"""Period span of the southern L2 NRHOs that the thesis considers (App. B: 6-11 d)."""


class CorrectorError(InputError):
    """The differential corrector did not converge (field, value and the residual reached)."""


@dataclass(frozen=True)
class PeriodicOrbit:
    """A symmetric periodic orbit of the CRTBP (non-dimensional synodic state at apolune)."""

    system: CrtbpSystem
    state0: np.ndarray
    period: float
    monodromy: np.ndarray = field(repr=False)
    iterations: int = 0
    residual: float = 0.0

    @property
    def mu(self) -> float:
        return self.system.beta

    @property
    def period_days(self) -> float:
        return self.system.days(self.period)

    @property
    def period_s(self) -> float:
        return self.period * self.system.time_s

    @property
    def eigenvalues(self) -> np.ndarray:
        """Monodromy eigenvalues, sorted by decreasing modulus."""
        ev = np.linalg.eigvals(self.monodromy)
        return ev[np.argsort(-np.abs(ev))]

    @property
    def stability_index(self) -> float:
        """``(|lambda_1| + |lambda_2|) / 2`` of the real reciprocal pair (thesis (B.5))."""
        ev = self.eigenvalues
        lam = ev[0]
        return 0.5 * (abs(lam) + 1.0 / abs(lam))

    @property
    def jacobi(self) -> float:
        return float(jacobi_constant(self.state0, self.mu))

    def state_at(self, t: float) -> np.ndarray:
        """Non-dimensional state at time ``t >= 0`` after the apolune crossing (periodic)."""
        tt = float(t) % self.period
        return propagate(self.state0, 0.0, tt, self.mu, tol=1e-13)

    @property
    def perilune_state(self) -> np.ndarray:
        """State at ``T/2`` (the perilune crossing of the ``xz`` plane)."""
        return propagate(self.state0, 0.0, 0.5 * self.period, self.mu, tol=1e-13)

    def _moon_distance_km(self, state: np.ndarray) -> float:
        d = state[:3] - np.array([1.0 - self.mu, 0.0, 0.0])
        return float(np.linalg.norm(d)) * self.system.distance_km

    @property
    def perilune_altitude_km(self) -> float:
        return self._moon_distance_km(self.perilune_state) - MOON_RADIUS_KM

    @property
    def apolune_altitude_km(self) -> float:
        return self._moon_distance_km(self.state0) - MOON_RADIUS_KM

    def summary(self) -> dict:
        """The orbit's key numbers (the ``proxops orbit nrho --json`` keys)."""
        return {
            "state0": [float(v) for v in self.state0],
            "state0_units": "non-dimensional synodic [x, y, z, vx, vy, vz] at apolune "
                            f"(length {self.system.distance_km} km, time "
                            f"{self.system.time_s:.3f} s)",
            "period_nd": float(self.period),
            "period_days": self.period_days,
            "stability_index": float(self.stability_index),
            "perilune_altitude_km": self.perilune_altitude_km,
            "apolune_altitude_km": self.apolune_altitude_km,
            "jacobi_constant": self.jacobi,
            "monodromy_eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "corrector_iterations": int(self.iterations),
            "corrector_residual": float(self.residual),
        }


def correct_halo(guess: tuple[float, float, float] | np.ndarray, period: float,
                 system: CrtbpSystem = EARTH_MOON, *, tol: float = 1e-11, max_iter: int = 25
                 ) -> PeriodicOrbit:
    """Newton corrector at fixed period (non-dimensional) from ``guess = (x0, z0, vy0)``.

    Raises :class:`CorrectorError` (an :class:`InputError`) naming the period, the number of
    iterations and the residual if it does not converge to ``tol``.
    """
    mu = system.beta
    p = np.array(guess, dtype=float)
    half = 0.5 * float(period)
    res_norm = np.inf
    for it in range(1, max_iter + 1):
        s0 = np.array([p[0], 0.0, p[1], 0.0, p[2], 0.0])
        try:
            s, Phi = propagate_stm(s0, 0.0, half, mu, tol=1e-13)
        except InputError:
            break
        res = s[[1, 3, 5]]
        res_norm = float(np.max(np.abs(res)))
        if not np.isfinite(res_norm):
            break
        if res_norm < tol:
            Phi_half = Phi
            # monodromy by the symmetry (B.2): M = G Phi_h^-1 G Phi_h, G = diag(1,-1,1,-1,1,-1)
            G = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
            M = G @ np.linalg.solve(Phi_half, G @ Phi_half)
            return PeriodicOrbit(system, s0, float(period), M, it, res_norm)
        J = Phi[np.ix_([1, 3, 5], [0, 2, 4])]
        try:
            step = np.linalg.solve(J, res)
        except np.linalg.LinAlgError:
            break
        # damp steps that would leave the neighbourhood of the guess
        scale = min(1.0, 0.02 / max(float(np.max(np.abs(step))), 1e-300))
        p = p - scale * step
    raise CorrectorError(
        "period", float(period),
        f"(non-dimensional, {system.days(float(period)):.4g} d) halo corrector did not "
        f"converge after {it} iterations (residual "
        f"{res_norm:.3e} > tol {tol:g}): no periodic orbit near x0, z0, vy0 = "
        f"{np.array2string(p, precision=6, separator=', ')}")


def resonant_period_days(resonance: str, month_days: float = SYNODIC_MONTH_DAYS) -> float:
    """Period of an ``M:N`` resonant orbit: ``N * month / M`` days (``"4:1"`` -> 7.375 d)."""
    try:
        m, n = (int(v) for v in str(resonance).split(":"))
    except ValueError as exc:
        raise InputError("resonance", resonance, "must look like 'M:N' (e.g. '4:1')") from exc
    if m <= 0 or n <= 0:
        raise InputError("resonance", resonance, "M and N must be positive integers")
    return n * month_days / m


def require_family_period(period_days: float, field: str = "period_days",
                          value: object = None) -> float:
    """``period_days`` [d] as a float if it lies in :data:`FAMILY_PERIOD_DAYS`, else an
    :class:`InputError` naming ``field = value`` (``value`` defaults to the period; a
    resonance names itself and the period it gives)."""
    try:
        target = float(period_days)
    except (TypeError, ValueError) as exc:
        raise InputError(field, period_days, "must be a number") from exc
    lo, hi = FAMILY_PERIOD_DAYS
    if not (np.isfinite(target) and lo <= target <= hi):
        given = "" if value is None else f"gives the period {target:g} d: "
        raise InputError(field, period_days if value is None else value,
                         f"{given}no orbit of the southern L2 NRHO family: the period must lie "
                         f"in [{lo}, {hi}] days (thesis App. B)")
    return target


@lru_cache(maxsize=16)
def halo_by_period(period_days: float, system: CrtbpSystem = EARTH_MOON, *,
                   step_days: float = 0.1, tol: float = 1e-11) -> PeriodicOrbit:
    """The southern L2 NRHO of the given period, by continuation in the period from the 9:2
    seed (:data:`SEED_9_2`).

    The period must lie in :data:`FAMILY_PERIOD_DAYS` (the thesis's NRHO span) and the result
    must have ``1 <= kappa <= 3`` (the thesis's NRHO definition); otherwise an
    :class:`InputError`. A failed corrector raises :class:`CorrectorError`. Results are
    cached per (period, system).
    """
    target = require_family_period(period_days)
    day = 86400.0 / system.time_s
    orbit = correct_halo(SEED_9_2, SEED_PERIOD_DAYS * day, system, tol=tol)
    n_steps = max(1, int(np.ceil(abs(target - SEED_PERIOD_DAYS) / step_days)))
    periods = np.linspace(SEED_PERIOD_DAYS, target, n_steps + 1)[1:] * day
    # natural-parameter continuation in the period with a secant predictor
    hist = [(orbit.period, np.array(orbit.state0[[0, 2, 4]]))]
    for T in periods:
        if len(hist) >= 2:
            (T1, p1), (T2, p2) = hist[-2], hist[-1]
            guess = p2 + (p2 - p1) * (T - T2) / (T2 - T1)
        else:
            guess = hist[-1][1]
        orbit = correct_halo(guess, T, system, tol=tol)
        hist.append((T, np.array(orbit.state0[[0, 2, 4]])))
    kappa = orbit.stability_index
    if not 1.0 <= kappa <= 3.0:
        raise InputError("period_days", period_days,
                         f"the L2 halo of this period has stability index {kappa:.3f}, "
                         "outside [1, 3]: not an NRHO (thesis App. B)")
    return orbit


def nrho(resonance: str | None = "4:1", period_days: float | None = None,
         system: CrtbpSystem = EARTH_MOON) -> PeriodicOrbit:
    """The southern L2 NRHO by resonance with the 29.5 d synodic month (``"4:1"``: Table 4.1)
    or by period [d] (one of the two)."""
    if period_days is not None:
        return halo_by_period(period_days, system)
    res = resonance or "4:1"
    return halo_by_period(require_family_period(resonant_period_days(res), "resonance", res),
                          system)
