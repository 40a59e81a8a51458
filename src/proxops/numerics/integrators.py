"""Compiled explicit Runge-Kutta integrators for the truth models.

``dop853`` is the Dormand-Prince 8(5,3) embedded pair (Hairer, Norsett & Wanner, *Solving
ODEs I*, Sec. II.10) with the same error norm and step-size control as SciPy's ``DOP853``,
compiled with numba. It integrates ``dy/dt = rhs(t, y, args)`` from ``t0`` to ``t1`` exactly
(the last step is shortened to land on ``t1``), so a caller can split an interval at the
switching instants of on-off actuators and keep the inputs constant on each piece.

Each truth model takes its own compiled copy with :func:`specialize`, which binds its
right-hand side as a global of the copy (a static call, not a first-class function value,
so that numba can cache it: a function passed as an argument gets a new type in every process
and never hits the on-disk cache)::

    propagate = specialize(my_rhs, "dop853_my_model")
    y1, h_next, n_rhs, status = propagate(t0, y0, t1, args, rtol, atol, h, hmax, TABLEAU)

The Butcher tableau is an argument rather than a global array, which
keeps every copy cacheable. The copy's cache name carries a hash of the right-hand side's
source, so editing the right-hand side compiles a new copy (numba keys a cache entry on the
copy's own file, ``integrators.py``, which does not change). As with any numba cache, an edit
to a function the right-hand side calls from another file is not seen: clear ``__pycache__``
after editing one.
"""

from __future__ import annotations

import hashlib
import inspect
import types

import numba as nb
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _c

__all__ = ["TABLEAU", "specialize"]

# Butcher tableau of DOP853 (the 12 stages used by the step; FSAL stage 13 gives f(t+h, y_new)).
_NS = 12
_A = np.ascontiguousarray(_c.A[:_NS, :_NS], dtype=np.float64)
_B = np.ascontiguousarray(_c.B, dtype=np.float64)
_C = np.ascontiguousarray(_c.C[:_NS], dtype=np.float64)
_E3 = np.ascontiguousarray(_c.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_c.E5, dtype=np.float64)
TABLEAU = (_A, _B, _C, _E3, _E5)
"""The DOP853 coefficients (A, B, C, E3, E5), passed to :func:`dop853`."""

RHS = None  # bound per copy by specialize(); the templates below call it as a global

_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_ERR_EXP = -1.0 / 8.0  # error estimator of order 7


def _initial_step_bound(t0, y0, f0, t1, args, rtol, atol):
    # Hairer-Norsett-Wanner Sec. II.4 starting step, as in SciPy.
    n = y0.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol[i] + abs(y0[i]) * rtol[i]
        d0 += (y0[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t1 - t0)
    y1 = y0 + h0 * f0
    f1 = RHS(t0 + h0, y1, args)
    d2 = 0.0
    for i in range(n):
        sc = atol[i] + abs(y0[i]) * rtol[i]
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1)


def _dop853_bound(t0, y0, t1, args, rtol, atol, h_init, max_step, tableau):
    """Integrate from ``t0`` to ``t1 >= t0``.

    Parameters: ``rhs(t, y, args) -> dy`` (a numba function), ``y0`` float64[n], ``rtol``
    and ``atol`` float64[n] (per component), ``h_init`` a first step guess (<= 0 selects one),
    ``max_step`` an upper bound on the step, ``tableau`` = :data:`TABLEAU`.

    Returns ``(y1, h_next, n_rhs, status)``: the state at ``t1``, the step to try next, the
    number of right-hand-side evaluations and 0 on success, 1 if the step size underflowed,
    2 if the state became non-finite.
    """
    A, Bw, C, E3, E5 = tableau
    n = y0.shape[0]
    y = y0.copy()
    t = t0
    if t1 <= t0:
        return y, h_init, 0, 0
    f = RHS(t, y, args)
    nfev = 1
    if h_init > 0.0:
        h = h_init
    else:
        h = _initial_step_bound(t0, y0, f, t1, args, rtol, atol)
        nfev += 1
    K = np.empty((_NS + 1, n))
    ynew = np.empty(n)
    ytmp = np.empty(n)
    h_next = h
    while t < t1:
        h = min(h, max_step)
        min_step = 10.0 * (np.abs(np.nextafter(t, np.inf) - t))
        if h < min_step:
            return y, h, nfev, 1
        last = False
        if t + h >= t1:
            h_try = h
            h = t1 - t
            last = True
        accepted = False
        rejected = False
        while not accepted:
            if h < min_step:
                return y, h, nfev, 1
            K[0, :] = f
            for s in range(1, _NS):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, i]
                    ytmp[i] = y[i] + h * acc
                K[s, :] = RHS(t + C[s] * h, ytmp, args)
            for i in range(n):
                acc = 0.0
                for j in range(_NS):
                    acc += Bw[j] * K[j, i]
                ynew[i] = y[i] + h * acc
            fnew = RHS(t + h, ynew, args)
            K[_NS, :] = fnew
            nfev += _NS
            # SciPy's DOP853 error norm: combines the 5th- and 3rd-order estimates.
            e5 = 0.0
            e3 = 0.0
            finite = True
            for i in range(n):
                sc = atol[i] + rtol[i] * max(abs(y[i]), abs(ynew[i]))
                a5 = 0.0
                a3 = 0.0
                for j in range(_NS + 1):
                    a5 += E5[j] * K[j, i]
                    a3 += E3[j] * K[j, i]
                e5 += (a5 / sc) ** 2
                e3 += (a3 / sc) ** 2
                if not np.isfinite(ynew[i]):
                    finite = False
            if not finite:
                if h < 1e-6:
                    return y, h, nfev, 2
                h *= _MIN_FACTOR
                last = False
                rejected = True
                continue
            if e5 == 0.0 and e3 == 0.0:
                err = 0.0
            else:
                err = h * e5 / np.sqrt((e5 + 0.01 * e3) * n)
            if err < 1.0:
                if err == 0.0:
                    factor = _MAX_FACTOR
                else:
                    factor = min(_MAX_FACTOR, _SAFETY * err**_ERR_EXP)
                if rejected:
                    factor = min(1.0, factor)
                h_next = h * factor
                accepted = True
            else:
                h *= max(_MIN_FACTOR, _SAFETY * err**_ERR_EXP)
                last = False
                rejected = True
        t = t1 if last else t + h
        y[:] = ynew
        f = fnew
        if last:
            # keep the unshortened step for the next call when the last one was clipped
            h_next = max(h_next, h_try) if not rejected else h_next
        h = h_next
    return y, h_next, nfev, 0

def _copy(fn, name: str, namespace: dict):
    py = types.FunctionType(fn.__code__, namespace, name)
    py.__qualname__ = name
    py.__doc__ = fn.__doc__
    return py


def _source_tag(rhs) -> str:
    """Short hash of the right-hand side's source (its bytecode if the source is missing)."""
    fn = getattr(rhs, "py_func", rhs)
    try:
        text = inspect.getsource(fn).encode()
    except (OSError, TypeError):
        text = fn.__code__.co_code
    return hashlib.sha1(text).hexdigest()[:12]


def specialize(rhs, name: str):
    """A cached DOP853 for one right-hand side ``rhs(t, y, args)`` (a numba function).

    Returns ``propagate(t0, y0, t1, args, rtol, atol, h_init, max_step, tableau)`` with the
    results of :func:`dop853`. ``name`` must be unique per right-hand side: it names the
    copy's cache files, together with a hash of ``rhs``'s source (see the module docstring).
    """
    name = f"{name}_{_source_tag(rhs)}"
    namespace = dict(globals())
    namespace["RHS"] = rhs
    namespace["_initial_step_bound"] = nb.njit(cache=True)(
        _copy(_initial_step_bound, f"{name}_initial_step", namespace))
    return nb.njit(cache=True)(_copy(_dop853_bound, name, namespace))
