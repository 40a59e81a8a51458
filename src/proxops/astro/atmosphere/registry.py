"""Name-based factory for the atmosphere models."""

from __future__ import annotations

import importlib
import inspect
from typing import Any

from proxops.astro.atmosphere.base import AtmosphereModel
from proxops.validation import InputError

__all__ = ["ATMOSPHERE_NAMES", "DEFAULT_ATMOSPHERE", "get_atmosphere", "model_range_m"]

# name -> (module, class); modules are imported on demand so that the optional NRLMSIS
# backend never loads unless asked for
_REGISTRY: dict[str, tuple[str, str]] = {
    "us76": ("proxops.astro.atmosphere.us76", "US76Atmosphere"),
    "exponential": ("proxops.astro.atmosphere.exponential", "ExponentialAtmosphere"),
    "nrlmsis": ("proxops.astro.atmosphere.msis", "MSISAtmosphere"),
}

ATMOSPHERE_NAMES: tuple[str, ...] = tuple(_REGISTRY)
"""Names accepted by :func:`get_atmosphere`."""

DEFAULT_ATMOSPHERE = "us76"
"""The default model: US76 contains the paper's ISA (0-86 km) and reaches 1000 km."""


def get_atmosphere(name: str = DEFAULT_ATMOSPHERE, **kwargs: Any) -> AtmosphereModel:
    """Build the atmosphere model called ``name`` ("us76", "exponential" or "nrlmsis").

    ``kwargs`` go to the model's constructor. An unknown name raises :class:`InputError`
    (field ``atmosphere``, listing the known names); an option the model does not take raises
    :class:`InputError` (field ``atmosphere_options``, listing the options it takes).
    """
    if not isinstance(name, str) or name not in _REGISTRY:
        raise InputError("atmosphere", name, f"must be one of {', '.join(ATMOSPHERE_NAMES)}")
    module, cls_name = _REGISTRY[name]
    cls = getattr(importlib.import_module(module), cls_name)
    params = inspect.signature(cls).parameters
    unknown = sorted(set(kwargs) - set(params))
    if unknown:
        raise InputError("atmosphere_options", kwargs,
                         f"{name} does not take {', '.join(unknown)}; it takes "
                         f"{', '.join(params) or 'no options'}")
    return cls(**kwargs)


def model_range_m(name: str = DEFAULT_ATMOSPHERE) -> tuple[float, float]:
    """Valid altitude range ``(h_min, h_max)`` [m] of model ``name`` with its default options.

    Read from the class (or its constructor's ``h_min_m`` / ``h_max_m`` defaults) without
    building the model, so that scenario files can be checked before any work and without the
    optional NRLMSIS backend.
    """
    if not isinstance(name, str) or name not in _REGISTRY:
        raise InputError("atmosphere", name, f"must be one of {', '.join(ATMOSPHERE_NAMES)}")
    module, cls_name = _REGISTRY[name]
    cls = getattr(importlib.import_module(module), cls_name)
    params = inspect.signature(cls).parameters
    lo = params["h_min_m"].default if "h_min_m" in params else cls.h_min
    hi = params["h_max_m"].default if "h_max_m" in params else cls.h_max
    return float(lo), float(hi)
