"""Compiled DOP853 against SciPy's DOP853 on a Kepler orbit."""

import numba as nb
import numpy as np
from scipy.integrate import solve_ivp

from proxops.numerics.integrators import TABLEAU, specialize


@nb.njit(cache=True)
def _kepler(t, y, args):
    mu = args[0]
    r = np.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    out = np.empty(6)
    out[:3] = y[3:]
    out[3:] = -mu * y[:3] / r**3
    return out


_dop853_kepler = specialize(_kepler, "dop853_test_kepler")


def _propagate(t0, y0, t1, args, rtol, atol):
    return _dop853_kepler(t0, y0, t1, args, np.full(6, rtol), atol, 0.0, np.inf, TABLEAU)


def test_matches_scipy_step_for_step():
    y0 = np.array([7.2e6, 0.0, 0.0, 0.0, 2420.0, 7029.0])
    args = (3.986e14,)
    y, _, nfev, status = _propagate(0.0, y0, 86400.0, args, 1e-12, np.full(6, 1e-12))
    ref = solve_ivp(lambda t, y: _kepler(t, y, args), (0.0, 86400.0), y0, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    assert status == 0
    assert nfev == ref.nfev  # same tableau, error norm and step control
    assert np.allclose(y[:3], ref.y[:3, -1], rtol=0, atol=1e-5)
    assert np.allclose(y[3:], ref.y[3:, -1], rtol=0, atol=1e-8)


def test_lands_exactly_on_the_end_time_and_splits_consistently():
    y0 = np.array([7.2e6, 0.0, 0.0, 0.0, 2420.0, 7029.0])
    args = (3.986e14,)
    atol = np.full(6, 1e-9)
    whole, *_ = _propagate(0.0, y0, 600.0, args, 1e-11, atol)
    y = y0
    for a, b in ((0.0, 37.5), (37.5, 37.5), (37.5, 420.25), (420.25, 600.0)):
        y, *_ = _propagate(a, y, b, args, 1e-11, atol)
    assert np.allclose(y[:3], whole[:3], rtol=0, atol=1e-4)


@nb.njit(cache=True)
def _kepler_scaled(t, y, args):
    out = _kepler(t, y, args)
    out[3:] *= 2.0
    return out


def test_copy_cache_name_follows_the_right_hand_side_source():
    """The cached copy is named after its right-hand side's source, so an edited right-hand
    side cannot reuse a stale cache entry compiled from the old one."""
    name = _dop853_kepler.py_func.__name__
    assert name.startswith("dop853_test_kepler_") and len(name) > len("dop853_test_kepler_")
    other = specialize(_kepler_scaled, "dop853_test_kepler")
    assert other.py_func.__name__ != name
