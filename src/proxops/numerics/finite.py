"""Compiled finiteness test of a float array (the per-step input checks of the closed loops).

``np.all(np.isfinite(v))`` costs ~3 us of numpy dispatch for a 6- or 33-vector; a control
step that checks its state and its QP solution pays that twice per step. :func:`all_finite`
gives the same answer in ~0.2 us.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = ["all_finite"]


@nb.njit(cache=True)
def all_finite(v: np.ndarray) -> bool:
    """``True`` iff every entry of the float array ``v`` is finite (``np.all(np.isfinite(v))``).

    Parameters
    ----------
    v : numpy.ndarray
        Float array of any dimension and strides (a state vector, a covariance matrix).

    Returns
    -------
    bool
        Whether no entry is NaN or infinite (``True`` for an empty array).
    """
    for x in v.flat:
        if not math.isfinite(x):
            return False
    return True
