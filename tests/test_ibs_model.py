"""User-facing API: beam_force_torque / BeamModel, validation, torque signs and symmetries."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from proxops import InputError
from proxops.ibs import (
    METHODS,
    BeamModel,
    BeamParameters,
    Cylinder,
    Placed,
    Sphere,
    Union,
    beam_force_torque,
    full_impact_force,
)
from proxops.ibs.model import cached_grid

F_FULL = full_impact_force()
S_X = np.diag([-1.0, 1.0, 1.0])
S_Z = np.diag([1.0, 1.0, -1.0])

quat = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 0.2)


def _dcm(q):
    return Rotation.from_quat(np.asarray(q) / np.linalg.norm(q)).as_matrix()


@pytest.mark.parametrize("method", METHODS)
def test_methods_return_force_and_torque(method):
    R = Rotation.from_euler("YXZ", [-45, -30, 0], degrees=True).as_matrix().T
    f, m = beam_force_torque(np.array([2.0, -12.0, 0.0]), R, method=method)
    assert f.shape == (3,) and m.shape == (3,)
    assert f[1] < 0.0 and 0.85 * F_FULL < np.linalg.norm(f) < 0.93 * F_FULL
    f_ref, _ = beam_force_torque([2.0, -12.0, 0.0], R, method="accurate")
    tol = 1e-7 if method == "accurate" else 5e-3  # (100, 20) silhouette error ~0.2 % here
    assert np.linalg.norm(f - f_ref) <= tol * np.linalg.norm(f_ref)


def test_grids_are_cached():
    b = BeamParameters()
    assert cached_grid("accurate", 100, 20, b) is cached_grid("accurate", 100, 20, b)
    assert cached_grid("paper", 100, 20, b) is not cached_grid("accurate", 100, 20, b)
    model = BeamModel(n_alpha=100, n_beta=20)
    assert model.grid is cached_grid("accurate", 100, 20, b)


def test_paper_grid_option():
    f, _ = beam_force_torque([0.0, -12.0, 0.0], np.eye(3), grid="paper")
    assert -f[1] / F_FULL - 1 == pytest.approx(1.522e-3, rel=1e-3)


def test_torque_signs():
    # axis along z (R = I), target offset +x: the beam pushes (-y) the part of the target at
    # x < 1, left of its centre, so it turns about +z
    _, m = beam_force_torque([1.0, -12.0, 0.0], np.eye(3))
    assert m[2] > 0.05 and abs(m[0]) < 1e-15 and abs(m[1]) < 1e-15
    # target offset +z: the beam pushes below the centre: rotation about -x
    _, m = beam_force_torque([0.0, -12.0, 1.0], np.eye(3))
    assert m[0] < -0.1 and abs(m[1]) < 1e-15 and abs(m[2]) < 1e-15
    # the same offset with the body turned 90 deg about z (body y = CLVLH -x): the body-frame
    # torque is the CLVLH torque rotated, here about +y_body
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix().T
    _, m_rot = beam_force_torque([0.0, -12.0, 1.0], R)
    assert np.allclose(m_rot, R @ m, atol=1e-15) and m_rot[1] > 0.1


@settings(max_examples=12, deadline=None)
@given(quat, st.floats(-2.5, 2.5), st.floats(-2.0, 2.0), st.floats(-2.5, 2.5),
       st.sampled_from(["exact", "accurate"]))
def test_mirror_symmetry(q, x, dy, z, method):
    """Mirroring the scene in x (or z) of CLVLH mirrors the force and flips the torque."""
    R = _dcm(q)
    r = np.array([x, -12.0 + dy, z])
    f, m = beam_force_torque(r, R, method=method)
    # exact: to rounding; accurate: to its adaptive quadrature's error (measured 7e-8 of F,
    # docs/BENCHMARKS.md), which is not mirror-symmetric (hypothesis found 4e-9 of F at a
    # 180-deg turn about z): a sign or axis error would be of the order of F
    scale = (1e-12 if method == "exact" else 1e-7) * F_FULL
    for S in (S_X, S_Z):
        f2, m2 = beam_force_torque(S @ r, S @ R @ S, method=method)
        assert np.allclose(f2, S @ f, rtol=0, atol=scale)
        # M'_B = -S M_B (the body of a cylinder is symmetric in its own x and z)
        assert np.allclose(m2, -S @ m, rtol=0, atol=20 * scale)


@settings(max_examples=12, deadline=None)
@given(quat, st.sampled_from(["exact", "raymarch", "accurate"]))
def test_zero_torque_for_centred_full_impacts(q, method):
    f, m = beam_force_torque([0.0, -12.0, 0.0], _dcm(q), method=method)
    assert f[1] == pytest.approx(-F_FULL, rel=1e-12)
    assert np.linalg.norm(m) < 1e-14


def test_composite_target_by_raymarch():
    dumbbell = Union((Placed(Sphere(1.0), (0.0, 0.0, 3.0)),
                      Placed(Sphere(1.0), (0.0, 0.0, -3.0)), Cylinder(0.3, 6.0)))
    f, m = beam_force_torque([0.0, -12.0, 0.0], np.eye(3), method="raymarch", target=dumbbell)
    # the spheres lie outside the beam (1.35 m radius at 11 m): only the bar is hit
    f_bar, _ = beam_force_torque([0.0, -12.0, 0.0], np.eye(3), target=Cylinder(0.3, 6.0))
    assert 0.2 * F_FULL < -f[1] < 0.6 * F_FULL
    assert np.allclose(f, f_bar, rtol=0, atol=1e-14)
    assert np.linalg.norm(m) < 1e-14
    with pytest.raises(InputError, match="method"):
        beam_force_torque([0.0, -12.0, 0.0], np.eye(3), method="exact", target=dumbbell)


def test_other_target_and_vertex_distance():
    f, _ = beam_force_torque([0.0, -6.0, 0.0], np.eye(3), target=Cylinder(0.5, 3.0), d_v=0.5)
    frac = np.linalg.norm(f) / F_FULL
    assert 0.3 < frac < 1.0


@pytest.mark.parametrize("kwargs,field", [
    ({"position_clvlh": [np.nan, -12.0, 0.0]}, "position_clvlh"),
    ({"position_clvlh": [0.0, -12.0]}, "position_clvlh"),
    ({"position_clvlh": [0.0, -1.0, 0.0]}, "position_clvlh"),  # vertex inside the target
    ({"R_clvlh_to_body": 2.0 * np.eye(3)}, "R_clvlh_to_body"),
    ({"R_clvlh_to_body": np.diag([1.0, 1.0, -1.0])}, "R_clvlh_to_body"),
    ({"R_clvlh_to_body": np.eye(2)}, "R_clvlh_to_body"),
    ({"method": "montecarlo"}, "method"),
    ({"n_alpha": 0}, "n_alpha"),
    ({"n_beta": 2.5}, "n_beta"),
    ({"d_v": -1.0}, "d_v"),
    ({"grid": "gauss"}, "grid"),
    ({"beam": "xenon"}, "beam"),
    ({"target": "zenit"}, "target"),
])
def test_bad_inputs_name_the_field(kwargs, field):
    args = {"position_clvlh": [0.0, -12.0, 0.0], "R_clvlh_to_body": np.eye(3)}
    for key in ("position_clvlh", "R_clvlh_to_body"):
        if key in kwargs:
            args[key] = kwargs.pop(key)
    with pytest.raises(InputError) as err:
        beam_force_torque(args["position_clvlh"], args["R_clvlh_to_body"], **kwargs)
    assert err.value.field == field


def test_bad_target_dimensions():
    with pytest.raises(InputError) as err:
        beam_force_torque([0.0, -12.0, 0.0], np.eye(3), target=Cylinder(0.0, 12.0))
    assert err.value.field == "radius"
    with pytest.raises(InputError, match="tol"):
        BeamModel(method="raymarch", tol=0.0)
    with pytest.raises(InputError, match="max_iter"):
        BeamModel(method="raymarch", max_iter=0)
