"""proxops: model predictive guidance and control of spacecraft proximity operations.

Layers (a lower layer never imports a higher one): ``astro`` (physics kernels), ``ibs``
(ion-beam force/torque), ``sets`` (polytopes and invariant sets), ``control`` (MPC and
actuators), ``estimation``, ``sim`` (integrators and closed loop), ``scenarios``, ``campaign``,
``report`` and the ``proxops`` command line.
"""

from proxops.numerics.kernel_cache import configure as _configure_kernel_cache

# before anything imports numba: one compiled-kernel cache per source version (the module's
# docstring says why)
_configure_kernel_cache()

from proxops.validation import InputError  # noqa: E402

__all__ = ["InputError", "__version__"]
__version__ = "0.1.0"
