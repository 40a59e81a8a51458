"""Centred equal-area on-off filter of the cold-gas thrusters (Urrios et al. 2024, Sec. 4.1).

The MPC returns a continuous acceleration ``u_i`` (i = x radial, z out of plane) held over the
control interval ``[0, T_c]``; the cold-gas thrusters can only give 0 or ``u_max = F_CG / m_C^-``.
The filter of paper eq. (29) fires one pulse centred in the interval with the same area::

    u~_i(t) = u_max sgn(u_i)   for T_on <= t <= T_off, 0 otherwise,
    T_on  = T_c/2 (1 - |u_i|/u_max),   T_off = T_c/2 (1 + |u_i|/u_max),

so ``int_0^Tc u~_i dt = u_max (T_off - T_on) = u_i T_c`` (equal area). If the pulse would be
shorter than ``dt_min`` (``T_off - T_on < dt_min``) the thruster does not fire at all. Commands
with ``|u_i| > u_max`` are saturated to ``u_max`` (the MPC keeps u in U, so this only absorbs
solver tolerances).

Filter mismatch (paper eqs. 47-52)
----------------------------------
With the LTI model ``x_dot = A_c x + B_c u`` and ``Phi(t) = e^{A_c t}``,
``Gamma(t) = int_0^t Phi(s) ds B_c``, the ZOH command gives ``x+ = Phi(T_c) x + Gamma(T_c) u``
and the pulse gives (superposition; the pulse is on over [T_on, T_off], then the state coasts
for ``T_c - T_off``)::

    x~+ = Phi(T_c) x + Phi(T_c - T_off) Gamma(T_off - T_on) e_i u_max sgn(u_i).

For a *centred* pulse ``T_c - T_off = T_on``, so this is the paper's form
``A(T_c/2 (1 - |u|/u_max)) B(T_c |u|/u_max)`` of eqs. (49)-(50): both readings agree. (Only a
non-centred pulse would make them differ; e.g. propagating over ``T_off`` instead of
``T_c - T_off`` would give a first-order error of ``u_max tau^2`` in position.) The state error
``Delta x(u) = x+ - x~+`` (eqs. 51-52) does not depend on x, is odd in u, and vanishes to first
order in ``n T_c`` (the double integrator moves the same for both profiles); what is left comes
from the orbital and beam-gradient terms of A_c.

Bound (eqs. 53-55): ``Delta x_max,j = max_{u in [0, u_max]} |Delta x_j(u)|``, by a grid over
u followed by a bounded scalar maximisation (Brent) around the best grid point of every
component. The paper writes ``|max Delta x_j|``; the maximum of the absolute value is used here
(it is the correct bound when a component changes sign over [0, u_max]; by oddness it bounds
u in [-u_max, u_max]). In-plane commands (x thruster) only perturb (x, y, vx, vy), out-of-plane
ones only (z, vz); the bound is the concatenation, ordered (x, y, z, vx, vy, vz).

No-fire limit (eq. 56): a command that is not executed leaves the error ``Gamma(T_c) e_i u``.
The largest ``u_lim,i`` with ``|Gamma(T_c)_{j,i}| u_lim <= Delta x_max,j`` for every state j of
the subsystem is ``min_j Delta x_max,j / |Gamma_{j,i}|``; its equivalent on-time is
``T_c u_lim / u_max`` (paper: ~0.15 s). Skipping commands below that on-time keeps the error in
the same box.

Measured for the paper's scenario (840 km, m_C = 500 kg, u_max = 0.36 m/min^2): the no-fire
on-time is 0.017 s (x and z) with the paper-structure c = 1.66e-6 s^-2 and 0.029 s with c = 0,
not the paper's 0.15 s; the residual stiffness ``-n^2 + c`` of both subsystems sets the
mismatch, and an on-time of 0.15 s would need c ~ 7e-6 s^-2. It stays above the ~10 ms pulse of
cold-gas thrusters, so the paper's conclusion holds, with a smaller margin.

Units: any consistent set. With a :class:`~proxops.control.hcw.DiscreteModel` built with
``time_unit = 60`` the command, ``u_max`` and ``T_c = model.dt`` are in metres and minutes
(m/min^2, min) and the returned on-time is converted to seconds with ``model.time_unit``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from proxops.control.hcw import IN_PLANE, OUT_OF_PLANE, DiscreteModel
from proxops.validation import InputError, require_choice, require_finite, require_positive

__all__ = [
    "FILTER_AXES",
    "FilterBound",
    "NoFireLimit",
    "OnOffCommand",
    "filter_command",
    "filter_mismatch",
    "filtered_profile",
    "mismatch_bound",
    "no_fire_limit",
    "pulse_times",
    "sigma_delta_command",
    "transitions",
]

FILTER_AXES = {"x": 0, "z": 2}
"""Input columns filtered by the on-off filter: radial (x) and out-of-plane (z) thrusters."""
_SUBSYSTEM = {0: IN_PLANE, 2: OUT_OF_PLANE}


def _axis_index(axis: str | int) -> int:
    if isinstance(axis, str):
        return FILTER_AXES[require_choice("axis", axis, tuple(FILTER_AXES))]
    if axis not in (0, 2):
        raise InputError("axis", axis, "must be 'x' (0) or 'z' (2)")
    return int(axis)


@dataclass(frozen=True)
class OnOffCommand:
    """Pulse of the on-off filter for one or many commands (arrays of the command's shape).

    ``t_on``, ``t_off`` [time unit of T_c] are the switching instants of eq. (29), ``level`` the
    thrust level ``u_max sgn(u)`` while on (0 where the thruster does not fire), ``fires``
    whether it fires (``t_off - t_on >= dt_min`` and ``u != 0``), ``on_time = t_off - t_on``
    (0 when it does not fire) and ``u_applied`` the mean acceleration actually delivered over
    the interval (``u`` when it fires, 0 otherwise).
    """

    t_on: np.ndarray
    t_off: np.ndarray
    level: np.ndarray
    fires: np.ndarray
    on_time: np.ndarray
    u_applied: np.ndarray


def pulse_times(u: ArrayLike, u_max: float, t_c: float) -> tuple[np.ndarray, np.ndarray]:
    """``(T_on, T_off)`` of eq. (29) for commands ``u`` (vectorised; saturated at u_max)."""
    u_max = require_positive("u_max", u_max)
    t_c = require_positive("t_c", t_c)
    ratio = np.minimum(np.abs(require_finite("u", u)) / u_max, 1.0)
    return 0.5 * t_c * (1.0 - ratio), 0.5 * t_c * (1.0 + ratio)  # paper eq. (29)


def filter_command(u: ArrayLike, u_max: float, t_c: float, dt_min: float = 0.0) -> OnOffCommand:
    """The filter's pulse for commands ``u`` with the no-fire threshold ``dt_min`` (Sec. 4.1)."""
    u = require_finite("u", u)
    dt_min = float(require_finite("dt_min", dt_min))
    if dt_min < 0.0:
        raise InputError("dt_min", dt_min, "must be >= 0")
    t_on, t_off = pulse_times(u, u_max, t_c)
    width = t_off - t_on
    fires = (width >= dt_min) & (width > 0.0)
    level = np.where(fires, float(u_max) * np.sign(u), 0.0)
    u_sat = np.clip(u, -float(u_max), float(u_max))
    return OnOffCommand(t_on=t_on, t_off=t_off, level=level, fires=fires,
                        on_time=np.where(fires, width, 0.0),
                        u_applied=np.where(fires, u_sat, 0.0))


def sigma_delta_command(u: ArrayLike, acc: ArrayLike, u_max: float, t_c: float,
                        dt_min: float = 0.0) -> tuple[OnOffCommand, np.ndarray]:
    """Impulse-accumulating (sigma-delta) pulse modulation of commands ``u``.

    ``acc`` is the impulse commanded but not yet delivered (units of ``u`` times time, same
    shape as ``u``). The filter fires the centred equal-area pulse of eq. (29) for the
    accumulated command ``u_eff = u + acc / T_c`` when its width reaches ``dt_min``, else
    nothing, and carries what it did not deliver::

        u_eff = u + acc_k / T_c,      u_applied = filter_command(u_eff).u_applied,
        acc_{k+1} = (u_eff - u_applied) T_c.

    So the delivered impulse follows the commanded one with a bounded lag: with
    ``I_th = u_max dt_min`` (the impulse of the threshold pulse) and ``|u| <= u_max``,
    ``|acc_k| <= I_th`` at every step (a skipped ``u_eff`` is below ``I_th / T_c``; a saturated
    pulse leaves ``|u_eff| - u_max <= |acc_k| / T_c``), hence the per-step error
    ``u_applied - u = (acc_k - acc_{k+1}) / T_c`` is bounded by ``2 I_th / T_c``, and by
    ``I_th / T_c`` when the thruster fires. Unlike the plain threshold (whose skipped commands
    are lost), the sum of the delivered impulses never differs from the sum of the commanded
    ones by more than ``I_th``. A command beyond ``u_max`` (solver tolerance) is saturated
    as in :func:`filter_command`: ``acc_{k+1}`` is clipped to ``[-I_th, I_th]``, so the
    excess is dropped, not carried. Returns the command (as :func:`filter_command`) and
    ``acc_{k+1}``.
    """
    u = require_finite("u", u)
    acc = require_finite("acc", acc)
    if np.shape(acc) != np.shape(u):
        raise InputError("acc", acc, f"must have the shape of u {np.shape(u)}")
    t_c = require_positive("t_c", t_c)
    u_eff = u + acc / t_c
    cmd = filter_command(u_eff, u_max, t_c, dt_min)
    i_th = float(u_max) * float(dt_min)
    return cmd, np.clip((u_eff - cmd.u_applied) * t_c, -i_th, i_th)


def filtered_profile(t: ArrayLike, u: float, u_max: float, t_c: float,
                     dt_min: float = 0.0) -> np.ndarray:
    """``u~(t)`` of eq. (29) at times ``t`` in [0, T_c] for one command ``u``."""
    t = require_finite("t", t)
    cmd = filter_command(np.asarray(float(u)), u_max, t_c, dt_min)
    on = (t >= cmd.t_on) & (t <= cmd.t_off)
    return np.where(on, cmd.level, 0.0)


def transitions(model: DiscreteModel, times: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Batched ``(Phi(t), Gamma(t))`` (k, 6, 6) and (k, 6, 3) for times (k,) in model units.

    The same augmented exponential as :meth:`DiscreteModel.transition`, evaluated for many
    times at once by scaling and squaring of an order-18 Taylor series (norm of the scaled
    argument <= 1/2, truncation < 1e-22), with numpy's stacked matmul (no per-call overhead).
    """
    t = np.atleast_1d(require_finite("t", times)).ravel()
    if np.any(t < 0.0):
        raise InputError("t", t, "must be >= 0")
    nx, nu = model.B_c.shape
    M = np.zeros((nx + nu, nx + nu))
    M[:nx, :nx] = model.A_c
    M[:nx, nx:] = model.B_c
    norm = float(np.linalg.norm(M, 1)) * (float(t.max()) if t.size else 0.0)
    squarings = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    X = M[None, :, :] * (t / 2.0**squarings)[:, None, None]
    E = np.broadcast_to(np.eye(nx + nu), X.shape) + X
    term = X
    for k in range(2, 19):
        term = term @ X / k
        E = E + term
    for _ in range(squarings):
        E = E @ E
    return E[:, :nx, :nx], E[:, :nx, nx:]


def filter_mismatch(model: DiscreteModel, u: ArrayLike, u_max: float, axis: str | int = "x",
                    dt_min: float = 0.0) -> np.ndarray:
    """State error ``x+ - x~+`` of eqs. (51)-(52) for commands ``u`` on ``axis`` ('x' or 'z').

    ``u``, ``u_max`` are in the model's units (length / time_unit^2) and T_c = ``model.dt``.
    Returns shape ``u.shape + (6,)``, ordered (x, y, z, vx, vy, vz). A command that does not
    fire (pulse shorter than ``dt_min``) gives ``Gamma(T_c) e_i u`` (eq. 56).
    """
    i = _axis_index(axis)
    u = require_finite("u", u)
    u_max = require_positive("u_max", u_max)
    cmd = filter_command(u, u_max, model.dt, dt_min)
    flat_u = np.clip(np.atleast_1d(u).ravel(), -u_max, u_max)
    t_on = np.atleast_1d(cmd.t_on).ravel()
    width = np.atleast_1d(cmd.t_off - cmd.t_on).ravel()
    level = np.atleast_1d(cmd.level).ravel()
    out = flat_u[:, None] * model.B[:, i][None, :]  # ZOH response; eq. (56) when not fired
    fired = level != 0.0
    if np.any(fired):
        # the pulse ends at T_off, then coasts T_c - T_off = T_on (centred pulse)
        phi_coast, _ = transitions(model, t_on[fired])
        _, gam_on = transitions(model, width[fired])
        pulse = np.einsum("kij,kj->ki", phi_coast, gam_on[:, :, i]) * level[fired, None]
        out[fired] -= pulse  # paper eqs. (51)-(52)
    return out.reshape((*np.shape(u), 6))


@dataclass(frozen=True)
class FilterBound:
    """``Delta x_fil,max`` of eq. (55) and where it is attained.

    ``dx_max`` (6,) half-widths (x, y, z, vx, vy, vz) in the model units, ``u_arg`` (6,) the
    command attaining each (NaN for components the filter does not perturb), ``u_max`` and the
    per-axis parts ``dx_axis = {'x': (6,), 'z': (6,)}``.
    """

    dx_max: np.ndarray
    u_arg: np.ndarray
    u_max: float
    dx_axis: dict[str, np.ndarray]


def _axis_bound(model: DiscreteModel, u_max: float, i: int, n_grid: int
                ) -> tuple[np.ndarray, np.ndarray]:
    grid = np.linspace(0.0, u_max, n_grid)
    vals = np.abs(filter_mismatch(model, grid, u_max, i))
    best = np.zeros(6)
    arg = np.full(6, np.nan)
    step = grid[1] - grid[0]
    for j in _SUBSYSTEM[i]:
        k = int(np.argmax(vals[:, j]))
        best[j], arg[j] = vals[k, j], grid[k]
        lo, hi = max(0.0, grid[k] - step), min(u_max, grid[k] + step)
        if hi > lo:
            res = minimize_scalar(
                lambda s, j=j: -abs(filter_mismatch(model, s, u_max, i)[j]),
                bounds=(lo, hi), method="bounded",
                options={"xatol": 1e-12 * max(u_max, 1.0)})
            if -res.fun > best[j]:
                best[j], arg[j] = -res.fun, float(res.x)
    return best, arg


def mismatch_bound(model: DiscreteModel, u_max: float, n_grid: int = 401) -> FilterBound:
    """``Delta x_fil,max`` (eqs. 53-55): per-component maximum of |Delta x| over [0, u_max].

    Both thrusters (x and z) share ``u_max`` (eq. 43). ``n_grid`` grid points, then a bounded
    scalar refinement around the best one of every component.
    """
    u_max = require_positive("u_max", u_max)
    if int(n_grid) < 3:
        raise InputError("n_grid", n_grid, "must be >= 3")
    bx, ax = _axis_bound(model, u_max, 0, int(n_grid))
    bz, az = _axis_bound(model, u_max, 2, int(n_grid))
    return FilterBound(dx_max=bx + bz, u_arg=np.where(np.isnan(ax), az, ax), u_max=u_max,
                       dx_axis={"x": bx, "z": bz})


@dataclass(frozen=True)
class NoFireLimit:
    """Largest command that may be skipped (eq. 56), per filtered axis.

    ``u_lim`` {'x', 'z'} in the model's acceleration unit, ``on_time`` the equivalent pulse width
    ``T_c u_lim / u_max`` in the model's time unit and ``on_time_s`` in seconds; ``binding`` the
    state component that sets each limit.
    """

    u_lim: dict[str, float]
    on_time: dict[str, float]
    on_time_s: dict[str, float]
    binding: dict[str, int]

    @property
    def min_on_time_s(self) -> float:
        """The smaller of the two on-times [s]: a common no-fire threshold for both axes."""
        return min(self.on_time_s.values())


def no_fire_limit(model: DiscreteModel, u_max: float, dx_max: ArrayLike) -> NoFireLimit:
    """``u_lim`` of eq. (56): ``|Gamma(T_c) e_i| u_lim <= dx_max`` on the axis's subsystem."""
    u_max = require_positive("u_max", u_max)
    dx = require_finite("dx_max", dx_max)
    if dx.shape != (6,) or np.any(dx < 0):
        raise InputError("dx_max", dx, "must be 6 half-widths >= 0")
    u_lim, on, on_s, binding = {}, {}, {}, {}
    for name, i in FILTER_AXES.items():
        idx = np.array(_SUBSYSTEM[i])
        b = np.abs(model.B[idx, i])
        ok = b > 0.0
        ratios = np.where(ok, dx[idx] / np.where(ok, b, 1.0), np.inf)
        k = int(np.argmin(ratios))
        u_lim[name] = float(min(ratios[k], u_max))
        on[name] = model.dt * u_lim[name] / u_max
        on_s[name] = on[name] * model.time_unit
        binding[name] = int(idx[k])
    return NoFireLimit(u_lim=u_lim, on_time=on, on_time_s=on_s, binding=binding)
