"""The one interface of every truth plant.

A truth plant is the high-fidelity model a closed loop propagates; controllers never see it,
only measurements of it. Every plant in :mod:`proxops.sim.truth` has the same shape:

* a state vector ``y`` whose layout the plant names in :attr:`TruthPlant.state_layout`
  (``{"r_chaser": slice(0, 3), ...}``, SI units, frames in the names);
* a compiled right-hand side ``rhs(t, y, args)`` where ``args`` is a tuple of float arrays:
  the parameters (built once per plant) followed by the input vector held constant over one
  propagation call (thrust, torques, ...), so one compiled propagator serves every
  configuration;
* a compiled DOP853 copy made by :func:`proxops.numerics.integrators.specialize`, called by
  :meth:`TruthPlant.integrate`, which keeps the next step size between calls, counts the
  right-hand-side evaluations and turns an integrator failure into :class:`TruthPropagationError`.

A subclass sets ``_propagator`` (the specialised DOP853), :attr:`rtol` and :attr:`atol`
(per-component arrays), implements :meth:`args` and may add named helpers (packing states,
impulses, outputs). Inputs are held constant per call: a caller splits an interval at the
switching instants of its actuators.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from proxops.numerics.integrators import TABLEAU
from proxops.validation import InputError

__all__ = ["TruthPlant", "TruthPropagationError"]


class TruthPropagationError(RuntimeError):
    """The truth integrator failed (step-size underflow or a non-finite state)."""


class TruthPlant:
    """Base class of the compiled truth plants (see the module docstring)."""

    state_layout: ClassVar[Mapping[str, slice | int]] = {}
    """Named parts of the state vector."""
    name: ClassVar[str] = "truth"

    _propagator: Any = None

    def __init__(self, rtol: np.ndarray, atol: np.ndarray) -> None:
        n = self.state_size
        self.rtol = np.ascontiguousarray(np.broadcast_to(np.asarray(rtol, float), (n,)))
        self.atol = np.ascontiguousarray(np.broadcast_to(np.asarray(atol, float), (n,)))
        if np.any(self.rtol <= 0) or np.any(self.atol <= 0):
            raise InputError("rtol/atol", (self.rtol, self.atol), "must be > 0")
        self.h_next = 0.0
        """Step size the integrator proposes for the next call [s]."""
        self.n_rhs = 0
        """Right-hand-side evaluations so far."""

    @property
    def state_size(self) -> int:
        """Length of the state vector."""
        stop = 0
        for part in self.state_layout.values():
            stop = max(stop, part.stop if isinstance(part, slice) else part + 1)
        return stop

    def unpack(self, y: np.ndarray) -> dict[str, np.ndarray | float]:
        """Named views of a state vector (scalars as floats)."""
        return {k: (y[s] if isinstance(s, slice) else float(y[s]))
                for k, s in self.state_layout.items()}

    def args(self, inputs: Any = None) -> tuple:
        """The right-hand side's argument tuple for inputs held over one call."""
        raise NotImplementedError

    def integrate(self, t0: float, y0: np.ndarray, t1: float, args: tuple,
                  max_step: float = np.inf) -> np.ndarray:
        """State at ``t1`` from ``y0`` at ``t0`` with the argument tuple ``args`` (the fast
        path: no input checks)."""
        y, h, nfev, status = self._propagator(float(t0), np.asarray(y0, float), float(t1), args,
                                              self.rtol, self.atol, self.h_next,
                                              float(max_step), TABLEAU)
        self.n_rhs += nfev
        if status != 0:
            why = "step-size underflow" if status == 1 else "non-finite state"
            raise TruthPropagationError(
                f"{self.name} propagation failed in t = [{t0}, {t1}] s: {why}")
        self.h_next = h
        return y

    def reset_step(self) -> None:
        """Forget the proposed step (after a discontinuity of the state, e.g. an impulse)."""
        self.h_next = 0.0
