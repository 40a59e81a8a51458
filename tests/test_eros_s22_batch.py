"""examples/eros_s22_observability.py: the batch least-squares information of the orbit
filter's parameters against the orbit UKF itself run with zero process noise on the same arc,
landmarks and commands (for a linear-Gaussian problem with Q = 0 the Kalman filter's
covariance is the inverse of the batch normal matrix; the UKF at theta = 1e-3 is that filter
to first order). Two independent computations: finite-difference sensitivities of propagated
trajectories summed into ``H^T R^-1 H``, and the UKF's sigma-point recursion."""

from __future__ import annotations

import numpy as np
import pytest

from proxops.astro.smallbody import ErosModel
from proxops.estimation.eros_filters import FilterTuning, OrbitFilter, g_orb_batch


@pytest.fixture(scope="module")
def example():
    from example_module import load_example
    return load_example("eros_s22_observability")


def test_batch_information_equals_the_zero_process_noise_ukf(example):
    tu = FilterTuning(q0_scale=0.0, eta=1.0, orbit_process="rk4")
    epochs: list = []
    info, geo = example.information(30.0, 0.25, every=1, tuning=tu, epochs=epochs)
    assert len(epochs) == 600 and sum(e[1].shape[0] for e in epochs) > 1000  # landmarks seen
    eros = ErosModel()
    f = eros.gravity
    orb = OrbitFilter(geo.x0[:6], f.mu, f.radius, eros.omega, eros.phase, tu,
                      coefficients0=geo.x0[6:])
    np.testing.assert_allclose(np.diag(orb.P), geo.prior_var, rtol=1e-12)
    t = 0.0
    for _k, lmk, u, sig, x_true in epochs:
        if lmk.shape[0]:  # noise-free measurements of the nominal trajectory
            z = g_orb_batch(x_true[None, :], t + 36.0, np.ascontiguousarray(lmk), sig, 0.3,
                            75.8e-6, f.mu, eros.omega, eros.phase, 0.5)[0]
            orb.step(t, 36.0, u, z, lmk, sig)
        else:
            orb.step(t, 36.0, u)
        t += 36.0
    P_batch = np.linalg.inv(info)
    sd_b = np.sqrt(np.diag(P_batch))
    sd_u = np.sqrt(np.diag(orb.P))
    # the coefficients are constants: the batch's covariance of them (the MEE block is the
    # initial state's, the UKF's the current one's) equals the UKF's, S22 included, and so
    # do their correlations
    c = slice(6, None)
    np.testing.assert_allclose(sd_u[c], sd_b[c], rtol=5e-3)
    corr_b = P_batch[c, c] / np.outer(sd_b[c], sd_b[c])
    corr_u = orb.P[c, c] / np.outer(sd_u[c], sd_u[c])
    np.testing.assert_allclose(corr_u, corr_b, atol=5e-3)
    s22 = 6 + geo.names.index("S22")
    assert sd_b[s22] < 0.5 * np.sqrt(geo.prior_var[s22])  # S22 learnt in 6 h, not the prior
    # the estimate stayed on the nominal trajectory (noise-free data, linear regime)
    assert np.max(np.abs(orb.x[c] - geo.x0[c]) / sd_b[c]) < 0.1
