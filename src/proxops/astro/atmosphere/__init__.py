"""Atmosphere density models behind one interface (IBS paper Sec. 2.1.3, eq. 5).

The paper computes drag density with the "ISA", which is only defined up to 86 km, while the
mission flies at 340-840 km. This package offers thermosphere models that share the
:class:`AtmosphereModel` interface:

* ``"us76"`` (default) - U.S. Standard Atmosphere 1976, 0-1000 km; identical to the ISA below
  86 km, so it is the closest faithful reading of the paper;
* ``"exponential"`` - Vallado's piecewise exponential table (Table 8-4), 0-1000 km;
* ``"nrlmsis"`` - NRLMSIS 2.x via the optional ``pymsis`` (fixed indices, date and
  horizontal averaging), 0-1000 km.

Outside its range each model says what it does: ``density(h)`` refuses with an
:class:`~proxops.validation.InputError` (or, with ``extrapolate=True``, continues above
``h_max`` with the top layer's scale height), and the compiled kernel extrapolates the same way
(see :mod:`proxops.astro.atmosphere.base`). Every model exports a log-density table
(:meth:`AtmosphereModel.table`) evaluated in compiled code by the single numba kernel
:func:`density_table`, so one compiled right-hand side serves every model. Altitudes are
geometric, in metres.
"""

from proxops.astro.atmosphere.base import (
    AtmosphereModel,
    DensityTable,
    TableAtmosphere,
    density_table,
    density_table_array,
    make_table,
)
from proxops.astro.atmosphere.exponential import ExponentialAtmosphere
from proxops.astro.atmosphere.msis import MSISAtmosphere, MSISUnavailableError, pymsis_available
from proxops.astro.atmosphere.registry import (
    ATMOSPHERE_NAMES,
    DEFAULT_ATMOSPHERE,
    get_atmosphere,
    model_range_m,
)
from proxops.astro.atmosphere.us76 import US76Atmosphere

__all__ = [
    "ATMOSPHERE_NAMES",
    "DEFAULT_ATMOSPHERE",
    "AtmosphereModel",
    "DensityTable",
    "ExponentialAtmosphere",
    "MSISAtmosphere",
    "MSISUnavailableError",
    "TableAtmosphere",
    "US76Atmosphere",
    "density_table",
    "density_table_array",
    "get_atmosphere",
    "make_table",
    "model_range_m",
    "pymsis_available",
]
