"""Piecewise exponential atmosphere of Vallado, *Fundamentals of Astrodynamics and
Applications* (4th ed., 2013), Table 8-4.

What it is
    Density ``rho = rho0_i * exp(-(h - h0_i) / H_i)`` for ``h0_i <= h < h0_{i+1}``, with 28
    base altitudes 0, 25, 30, 40, ..., 150, 180, 200, 250, ..., 500, 600, ..., 1000 km and the
    tabulated nominal density ``rho0_i`` and scale height ``H_i`` of each band (Vallado builds
    it from the U.S. Standard Atmosphere 1976 for 0-25 km and CIRA-72 above, for moderate
    solar activity). Between bands ``ln rho`` is linear, so the model *is* a log-density table;
    it has small jumps at the base altitudes (the bands are fitted separately), encoded as
    repeated table nodes.

Validity
    0-1000 km. Vallado's last band (base 1000 km, H = 268 km) is open-ended; it is used up to
    ``h_max_m`` (default 1000 km, at most 2000 km) as a documented extrapolation. The
    table always carries that last band to 2000 km, so compiled code (which extrapolates
    above the table with the top segment's scale height) applies H = 268 km above 1000 km
    whatever ``h_max_m``.

Why this model
    It is the usual textbook alternative to US76 at IBS altitudes (340-840 km), fast and
    simple; comparing runs with it and with US76 bounds the sensitivity of the deorbit time to
    the atmosphere model that the paper (which only says "ISA") leaves open.
"""

from __future__ import annotations

import numpy as np

from proxops.astro.atmosphere.base import AtmosphereModel, DensityTable, make_table
from proxops.validation import require_in_range

__all__ = ["VALLADO_TABLE_8_4", "ExponentialAtmosphere"]

# Vallado (2013) Table 8-4: base altitude h0 [km], nominal density rho0 [kg/m^3],
# scale height H [km].
VALLADO_TABLE_8_4: tuple[tuple[float, float, float], ...] = (
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
)

_H0 = np.array([r[0] for r in VALLADO_TABLE_8_4]) * 1e3  # [m]
_RHO0 = np.array([r[1] for r in VALLADO_TABLE_8_4])  # [kg/m^3]
_SCALE = np.array([r[2] for r in VALLADO_TABLE_8_4]) * 1e3  # [m]
_H_MAX_EXTENSION = 2000.0e3  # largest h_max accepted for the open-ended last band [m]


class ExponentialAtmosphere(AtmosphereModel):
    """Vallado Table 8-4 piecewise exponential density.

    Parameters
    ----------
    h_max_m:
        Upper end of the valid range [m], in [1000 km, 2000 km]; above 1000 km the last band
        (H = 268 km) is extrapolated.
    """

    name = "exponential"
    h_min = 0.0

    def __init__(self, h_max_m: float = 1000.0e3) -> None:
        self.h_max = float(require_in_range("h_max_m", h_max_m, 1000.0e3, _H_MAX_EXTENSION,
                                            units="m"))

    def _density(self, h: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(_H0, h, side="right") - 1, 0, _H0.size - 1)
        return _RHO0[i] * np.exp(-(h - _H0[i]) / _SCALE[i])

    def _build_table(self) -> DensityTable:
        # each band contributes its two end nodes; interior base altitudes appear twice
        # (left copy closes the band below, right copy opens the band above)
        # the open-ended last band always runs to 2000 km in the table: above the table the
        # kernel continues with the top segment's scale height, i.e. Vallado's H = 268 km
        tops = np.append(_H0[1:], _H_MAX_EXTENSION)
        h = np.empty(2 * _H0.size)
        lr = np.empty(2 * _H0.size)
        h[0::2], h[1::2] = _H0, tops
        lr[0::2] = np.log(_RHO0)
        lr[1::2] = np.log(_RHO0) - (tops - _H0) / _SCALE
        return make_table(h, lr)
