"""The out-of-plane channel's own process-noise scale in the navigation filter (issue 10,
session 5: ``navigation_q_scale_z``)."""

import numpy as np
import pytest

from proxops import InputError
from proxops.scenarios.ibs_deorbit.certificate import (
    build_certificate,
    check_certificate,
    write_certificate,
)
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.controller import tune
from proxops.scenarios.ibs_deorbit.design import build_design
from proxops.scenarios.ibs_deorbit.disturbances import disturbance_set

Z = [2, 5]  # z, v_z


def _dset(**params):
    sc = load_scenario(preset="zenit2", overrides={"parameters": params})
    return disturbance_set(design=build_design(sc.parameters))


def _riccati_gain(A, q, r, steps=20000):
    """Measurement-update gain of the 2-state z filter by iterating the Riccati recursion
    (independent of the library's DARE solver): P <- A (P - P (P + R)^-1 P) A^T + Q."""
    Q, R = np.diag(q), np.diag(r)
    P = np.eye(2)
    for _ in range(steps):
        P_new = A @ (P - P @ np.linalg.solve(P + R, P)) @ A.T + Q
        if np.allclose(P_new, P, rtol=1e-14, atol=0.0):
            break
        P = P_new
    return P @ np.linalg.inv(P + R)


def test_z_scale_changes_only_the_out_of_plane_gain():
    base = _dset()  # the zenit2 preset: q = 0.1 on every axis
    same = _dset(navigation_q_scale_z=0.1)
    low = _dset(navigation_q_scale_z=0.01)
    assert np.array_equal(base.navigation.L, same.navigation.L)
    L0, L1 = base.navigation.L, low.navigation.L
    inplane = [0, 1, 3, 4]
    assert np.allclose(L1[np.ix_(inplane, inplane)], L0[np.ix_(inplane, inplane)],
                       rtol=1e-9, atol=1e-12)
    assert np.allclose(L1[np.ix_(inplane, Z)], 0.0, atol=1e-12)
    assert L1[2, 2] < 0.5 * L0[2, 2]
    # the z block is the 2-state steady-state Kalman gain with Q_z = (q_z h_w)^2 / 3
    p = low.design.params
    A = low.design.model.A[np.ix_(Z, Z)]
    hw = sum((s.half_widths(low.time_unit) for s in low.sources
              if s.name not in ("sensors", "filter")), np.zeros(6)) + low.filter_bound.dx_max
    dr, dv = p.sensor_bounds
    ref = _riccati_gain(A, (0.01 * hw[Z]) ** 2 / 3.0, np.array([dr, dv]) ** 2 / 3.0)
    assert np.allclose(L1[np.ix_(Z, Z)], ref, rtol=1e-6, atol=1e-12)


def test_the_guarantee_is_recomputed_with_the_smaller_gain(tmp_path):
    """A smaller z gain enlarges the guaranteed estimation error E on z (the bound uses the
    unscaled W sources) and the certificate of the tuning still checks."""
    base, low = _dset(), _dset(navigation_q_scale_z=0.01)
    assert np.all(low.navigation.e_sup[Z] > 2.0 * base.navigation.e_sup[Z])
    assert np.allclose(low.navigation.e_sup[[0, 1, 3, 4]], base.navigation.e_sup[[0, 1, 3, 4]],
                       rtol=1e-6)
    sc = load_scenario(preset="zenit2", overrides={"parameters": {"navigation_q_scale_z": 0.01}})
    cert = build_certificate(tune(sc.parameters, 840.0, 500.0))
    ok, lines = check_certificate(write_certificate(tmp_path, [cert]))
    assert ok, lines


@pytest.mark.parametrize("bad", [-0.1, True, float("inf"), "0.1"])
def test_bad_z_scale(bad):
    with pytest.raises(InputError, match="navigation_q_scale_z"):
        load_scenario(preset="quick", overrides={"parameters": {"navigation_q_scale_z": bad}})
