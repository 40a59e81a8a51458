"""Common interface of the atmosphere models and the numba table kernel.

Every model is a subclass of :class:`AtmosphereModel`. Besides the Python-side
``density(h_m)``, every model can be expressed as a *log-density table*: altitude nodes
``h_nodes`` [m] (non-decreasing) and ``log_rho_nodes`` = ln(rho [kg/m^3]) at those nodes, with
``ln rho`` linear in altitude between nodes (that is, piecewise exponential density). A node may
appear twice in a row to encode a jump in density (the Vallado exponential model has small
jumps at its base altitudes): the left copy closes the segment below, the right copy opens the
segment above.

The table is what compiled code uses. A single ``njit`` function, :func:`density_table`, takes
the altitude and the two arrays, so one compiled truth-model right-hand side works with every
model without recompiling per model::

    h_nodes, log_rho_nodes = get_atmosphere("us76").table()

    @numba.njit
    def rhs(t, x, h_nodes, log_rho_nodes):
        ...
        rho = density_table(h, h_nodes, log_rho_nodes)

Outside its range the kernel does one documented thing at each end (it never raises, since it
runs inside compiled integrators):

* above the top node it **extrapolates exponentially with the scale height of the top
  segment**, ``rho(h) = rho_top exp(-(h - h_top) / H_top)``, ``H_top = -1 / (d ln rho / dh)``
  of the highest interval of positive width (an increasing top segment is held constant
  instead: density never grows with altitude). This is the barometric law with the top
  layer's temperature, composition and gravity frozen. For US76, H_top = 236.9 km equals the
  diffusive-equilibrium scale height of its 1000-km mixture (He 91 %, O 7 %, H 2 % by mass,
  T = 1000 K), ``1/H = sum_i w_i M_i g / (R* T)`` = 1/(237.1 km) (tested). The true
  exosphere thins more slowly (gravity falls as 1/r^2, so the scale height grows): the law
  is an underestimate far above, where the density is negligible either way (US76: 12 % of
  the 1000-km value at 1500 km, 1.5 % at 2000 km, 1e-38 at 21,700 km), instead of the
  1000-km density held at every altitude by a clamp;
* below the bottom node (underground) it returns the bottom density (clamped).

The Python-side :meth:`AtmosphereModel.density` refuses altitudes outside ``[h_min, h_max]``
(:class:`~proxops.validation.InputError`) unless asked to ``extrapolate=True``, which applies
the same law as the kernel above ``h_max``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, NamedTuple

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from proxops.validation import InputError, require_finite, require_in_range

__all__ = [
    "AtmosphereModel",
    "DensityTable",
    "TableAtmosphere",
    "density_table",
    "density_table_array",
    "make_table",
    "refine_nodes",
    "top_log_slope",
]


@nb.njit(cache=True)
def _segment(h: float, h_nodes: np.ndarray) -> int:
    """Index ``i`` with ``h_nodes[i] <= h < h_nodes[i + 1]`` (binary search).

    Requires ``h_nodes[0] < h < h_nodes[-1]``. With repeated nodes the search lands on the last
    copy, so the interval found always has positive width.
    """
    lo = 0
    hi = h_nodes.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if h_nodes[mid] <= h:
            lo = mid
        else:
            hi = mid
    return lo


@nb.njit(cache=True)
def top_log_slope(h_nodes: np.ndarray, log_rho_nodes: np.ndarray) -> float:
    """``d ln rho / dh`` [1/m] of the highest table interval of positive width, capped at 0.

    The extrapolation slope above the table: ``-1 / H_top`` with ``H_top`` the top segment's
    density scale height. A repeated top node (a jump) is skipped, so the slope is that of the
    segment below the jump, applied from the jump's upper value.
    """
    n = h_nodes.shape[0]
    j = n - 2
    while j > 0 and h_nodes[j] == h_nodes[n - 1]:
        j -= 1
    k = j + 1  # the lower copy of a repeated top node closes segment j
    slope = (log_rho_nodes[k] - log_rho_nodes[j]) / (h_nodes[k] - h_nodes[j])
    return min(slope, 0.0)


@nb.njit(cache=True)
def density_table(h: float, h_nodes: np.ndarray, log_rho_nodes: np.ndarray) -> float:
    """Density [kg/m^3] at altitude ``h`` [m] from a log-density table.

    ``ln rho`` is interpolated linearly in altitude between the bracketing nodes (binary
    search, O(log n)). Outside ``[h_nodes[0], h_nodes[-1]]`` the end value is returned
    (clamped); no range check is made here.
    """
    n = h_nodes.shape[0]
    if h <= h_nodes[0]:
        return np.exp(log_rho_nodes[0])
    if h >= h_nodes[n - 1]:
        return np.exp(log_rho_nodes[n - 1] + top_log_slope(h_nodes, log_rho_nodes)
                      * (h - h_nodes[n - 1]))
    i = _segment(h, h_nodes)
    w = (h - h_nodes[i]) / (h_nodes[i + 1] - h_nodes[i])
    return np.exp(log_rho_nodes[i] + w * (log_rho_nodes[i + 1] - log_rho_nodes[i]))


@nb.njit(cache=True)
def density_table_array(
    h: np.ndarray, h_nodes: np.ndarray, log_rho_nodes: np.ndarray
) -> np.ndarray:
    """:func:`density_table` applied to every entry of a 1-D array ``h`` [m]."""
    out = np.empty(h.shape[0])
    for k in range(h.shape[0]):
        out[k] = density_table(h[k], h_nodes, log_rho_nodes)
    return out


class DensityTable(NamedTuple):
    """Log-density table: unpacks as ``(h_nodes, log_rho_nodes)``.

    ``h_nodes`` [m] is non-decreasing (a node may repeat once to encode a jump);
    ``log_rho_nodes`` is ln(rho / (kg/m^3)). Both are C-contiguous float64 arrays, ready to be
    passed to :func:`density_table` inside ``njit`` code.
    """

    h_nodes: np.ndarray
    log_rho_nodes: np.ndarray

    def density(self, h_m: ArrayLike) -> float | np.ndarray:
        """Evaluate the table like the kernel (no range check; extrapolated above the top
        node, clamped below the bottom) for a scalar or an array."""
        h = np.asarray(h_m, dtype=float)
        rho = density_table_array(np.ascontiguousarray(h.ravel()), self.h_nodes, self.log_rho_nodes)
        return float(rho[0]) if h.ndim == 0 else rho.reshape(h.shape)


def make_table(h_nodes: ArrayLike, log_rho_nodes: ArrayLike) -> DensityTable:
    """Check and pack table arrays into a :class:`DensityTable` (fresh float64 copies).

    Rules: 1-D, same length >= 2, finite, ``h_nodes`` non-decreasing with at least two
    distinct values, and no node repeated more than twice.
    """
    h = require_finite("h_nodes", h_nodes)
    lr = require_finite("log_rho_nodes", log_rho_nodes)
    if h.ndim != 1 or h.shape[0] < 2:
        raise InputError("h_nodes", h, "must be a 1-D array with at least 2 nodes")
    if lr.shape != h.shape:
        raise InputError("log_rho_nodes", lr, f"must have the shape of h_nodes {h.shape}")
    dh = np.diff(h)
    if np.any(dh < 0.0):
        raise InputError("h_nodes", h, "must be non-decreasing")
    if np.any((dh[:-1] == 0.0) & (dh[1:] == 0.0)):
        raise InputError("h_nodes", h, "a node may appear at most twice (one jump)")
    if h[-1] == h[0]:
        raise InputError("h_nodes", h, "must span a positive altitude range")
    return DensityTable(np.ascontiguousarray(h, dtype=np.float64),
                        np.ascontiguousarray(lr, dtype=np.float64))


def refine_nodes(
    log_rho: Callable[[np.ndarray], np.ndarray],
    nodes: ArrayLike,
    rtol: float,
    max_rounds: int = 12,
) -> tuple[np.ndarray, np.ndarray]:
    """Bisect table intervals until the log-linear interpolation error is below ``rtol``.

    ``log_rho`` maps a 1-D altitude array [m] to ln(rho). Each round evaluates the interval
    midpoints and inserts those whose relative error ``|exp(interp - exact) - 1|`` exceeds
    ``rtol``; it stops when none does or after ``max_rounds``. Returns ``(nodes, log_rho)``.
    """
    h = np.unique(np.asarray(nodes, dtype=float))
    lr = np.asarray(log_rho(h), dtype=float)
    for _ in range(max_rounds):
        mid = 0.5 * (h[:-1] + h[1:])
        lr_mid = np.asarray(log_rho(mid), dtype=float)
        bad = np.abs(np.expm1(0.5 * (lr[:-1] + lr[1:]) - lr_mid)) > rtol
        if not np.any(bad):
            break
        h = np.concatenate([h, mid[bad]])
        lr = np.concatenate([lr, lr_mid[bad]])
        order = np.argsort(h, kind="stable")
        h, lr = h[order], lr[order]
    return h, lr


class AtmosphereModel(ABC):
    """Atmospheric mass density as a function of geometric altitude.

    Subclasses set :attr:`name`, :attr:`h_min`, :attr:`h_max` (validity range, metres of
    geometric altitude) and implement :meth:`_density` (vectorised, no range check) and
    :meth:`_build_table`.
    """

    name: str = "abstract"
    h_min: float = 0.0
    """Lowest valid geometric altitude [m]."""
    h_max: float = 0.0
    """Highest valid geometric altitude [m]."""

    _table_cache: DensityTable | None = None

    def check_altitude(self, h_m: ArrayLike) -> np.ndarray:
        """Return ``h_m`` as a float array; raise :class:`InputError` (field ``altitude``)
        unless every entry is finite and within ``[h_min, h_max]`` metres."""
        return require_in_range("altitude", h_m, self.h_min, self.h_max, units="m")

    def density(self, h_m: ArrayLike, *, extrapolate: bool = False) -> float | np.ndarray:
        """Mass density [kg/m^3] at geometric altitude ``h_m`` [m] (scalar or array).

        Raises :class:`InputError` naming ``altitude`` when any altitude is outside the
        model's range, unless ``extrapolate``: then altitudes above ``h_max`` get the
        exponential extrapolation with the top scale height (what compiled code applies; see
        :meth:`top_scale_height`), those below ``h_min`` are still refused. Returns a float
        for a scalar input, else an array of the input shape.
        """
        if not extrapolate:
            h = self.check_altitude(h_m)
            rho = np.asarray(self._density(np.atleast_1d(h).ravel()), dtype=float)
            return float(rho[0]) if h.ndim == 0 else rho.reshape(h.shape)
        h = require_in_range("altitude", h_m, self.h_min, np.inf, units="m")
        flat = np.atleast_1d(h).ravel()
        rho = np.empty_like(flat)
        inside = flat <= self.h_max
        if np.any(inside):
            rho[inside] = self._density(flat[inside])
        if np.any(~inside):
            top = float(self._density(np.array([self.h_max]))[0])
            rho[~inside] = top * np.exp(-(flat[~inside] - self.h_max) / self.top_scale_height())
        return float(rho[0]) if h.ndim == 0 else rho.reshape(h.shape)

    def top_scale_height(self) -> float:
        """Density scale height [m] used above ``h_max``: ``-1 / (d ln rho / dh)`` of the
        table's top segment (``inf`` if that segment does not decrease)."""
        t = self.table()
        slope = float(top_log_slope(t.h_nodes, t.log_rho_nodes))
        return np.inf if slope == 0.0 else -1.0 / slope

    @abstractmethod
    def _density(self, h: np.ndarray) -> np.ndarray:
        """Density [kg/m^3] for a 1-D float array of in-range altitudes [m]."""

    @abstractmethod
    def _build_table(self) -> DensityTable:
        """Build the log-density table that represents this model."""

    def table(self) -> DensityTable:
        """Log-density table ``(h_nodes [m], log_rho_nodes)`` covering ``[h_min, h_max]``.

        Built once per instance; every call returns fresh copies, so callers may keep or
        modify them. Use with :func:`density_table` inside compiled code.
        """
        if self._table_cache is None:
            self._table_cache = self._build_table()
        t = self._table_cache
        return DensityTable(t.h_nodes.copy(), t.log_rho_nodes.copy())

    @property
    def kernel(self) -> Any:
        """The numba-callable ``density_table(h, h_nodes, log_rho_nodes)`` (same for all
        models); pair it with :meth:`table`."""
        return density_table

    def table_density(self, h_m: ArrayLike) -> float | np.ndarray:
        """Density from the table representation (what compiled code sees), range-checked."""
        h = self.check_altitude(h_m)
        if self._table_cache is None:
            self._table_cache = self._build_table()
        return self._table_cache.density(h)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(name={self.name!r}, h_min={self.h_min:g} m, "
                f"h_max={self.h_max:g} m)")


class TableAtmosphere(AtmosphereModel):
    """A model defined directly by a log-density table (e.g. a vendored or user table)."""

    def __init__(self, h_nodes: ArrayLike, log_rho_nodes: ArrayLike, name: str = "table") -> None:
        self._table_cache = make_table(h_nodes, log_rho_nodes)
        self.name = str(name)
        self.h_min = float(self._table_cache.h_nodes[0])
        self.h_max = float(self._table_cache.h_nodes[-1])

    def _density(self, h: np.ndarray) -> np.ndarray:
        assert self._table_cache is not None
        return density_table_array(np.ascontiguousarray(h), *self._table_cache)

    def _build_table(self) -> DensityTable:
        assert self._table_cache is not None
        return self._table_cache
