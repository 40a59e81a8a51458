"""Input checks shared by every layer.

Every check raises :class:`InputError`, whose message names the field, the offending value and
the rule it breaks, so that bad input fails before any work starts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "InputError",
    "require_choice",
    "require_finite",
    "require_in_range",
    "require_positive",
    "require_rotation",
    "require_shape",
]


class InputError(ValueError):
    """A bad input value: carries ``field``, ``value`` and ``rule``."""

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} = {_short(value)}: {rule}")


def _short(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=6, threshold=12, separator=", ")
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def require_finite(field: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float array; fail if any entry is NaN or infinite."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(field, value, "must be numeric") from exc
    if not np.all(np.isfinite(arr)):
        raise InputError(field, arr, "must be finite (no NaN or inf)")
    return arr


def require_shape(field: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Return a finite float array of the given shape."""
    arr = require_finite(field, value)
    if arr.shape != shape:
        raise InputError(field, arr, f"must have shape {shape}, got {arr.shape}")
    return arr


def require_positive(field: str, value: Any) -> float:
    """Return ``value`` as a float; fail unless it is finite and > 0."""
    x = float(require_finite(field, value))
    if not x > 0.0:
        raise InputError(field, x, "must be > 0")
    return x


def require_in_range(
    field: str, value: Any, lo: float, hi: float, *, units: str = ""
) -> np.ndarray:
    """Return ``value`` (scalar or array) if every entry lies in [lo, hi]."""
    arr = require_finite(field, value)
    if np.any(arr < lo) or np.any(arr > hi):
        u = f" {units}" if units else ""
        raise InputError(field, arr if arr.ndim else float(arr), f"must lie in [{lo}, {hi}]{u}")
    return arr


def require_choice(field: str, value: Any, choices: tuple[str, ...] | list[str], *,
                   separators_alike: bool = False) -> str:
    """Return ``value`` if it is one of ``choices``.

    With ``separators_alike``, ``-`` and ``_`` are the same letter (``per-run`` is
    ``per_run``) and the choice is returned as ``choices`` spells it: for a field that two
    scenario files share (``[mishaps] misalignment_draw`` of NRHO and rendezvous), so that
    either file takes the other's spelling.
    """
    if separators_alike and isinstance(value, str):
        found = [c for c in choices if c.replace("-", "_") == value.replace("-", "_")]
        if found:
            return found[0]
        raise InputError(field, value, f"must be one of {', '.join(map(str, choices))} "
                         "(- and _ alike)")
    if value not in choices:
        raise InputError(field, value, f"must be one of {', '.join(map(str, choices))}")
    return str(value)


def require_rotation(field: str, value: Any, tol: float = 1e-6) -> np.ndarray:
    """Return a 3x3 proper rotation matrix: R R^T = I within ``tol`` and det R = +1."""
    R = require_shape(field, value, (3, 3))
    err = float(np.max(np.abs(R @ R.T - np.eye(3))))
    if err > tol:
        raise InputError(field, R, f"must be orthonormal (max |R R^T - I| = {err:.3g} > {tol:g})")
    if np.linalg.det(R) < 0.0:
        raise InputError(field, R, "must be a proper rotation (det = +1), got a reflection")
    return R
