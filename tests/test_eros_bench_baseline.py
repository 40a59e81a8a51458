"""``proxops bench eros``'s plain-numpy baseline of the SH acceleration runs interpreted code
all the way down: since session 12 ``sh_acceleration`` is a wrapper of the compiled
``sh_acceleration_into``, so its ``py_func`` alone ran compiled code (1.4x "speed-up")."""

from __future__ import annotations

import numpy as np

from proxops.astro import gravity_sh
from proxops.astro.smallbody import ErosModel
from proxops.bench.eros import _interpreted


def test_the_baseline_interprets_every_kernel_and_restores_them():
    eros = ErosModel()
    C, S, mu, Re = eros.gravity.C, eros.gravity.S, eros.mu, eros.gravity.radius
    r = np.array([30e3, 5e3, 8e3])
    compiled = gravity_sh.sh_acceleration(r, mu, Re, C, S, 0, 15)
    kernels = ("sh_acceleration_into", "solid_harmonics_into")
    before = {n: getattr(gravity_sh, n) for n in kernels}
    seen = []
    with _interpreted(gravity_sh, kernels):
        for n in kernels:  # plain Python functions, not numba dispatchers
            seen.append(getattr(gravity_sh, n))
            assert getattr(gravity_sh, n) is before[n].py_func
            assert not hasattr(getattr(gravity_sh, n), "py_func")
        interpreted = gravity_sh.sh_acceleration.py_func(r, mu, Re, C, S, 0, 15)
    assert all(getattr(gravity_sh, n) is before[n] for n in kernels)  # restored
    np.testing.assert_allclose(interpreted, compiled, rtol=1e-13)
