"""The five-plane LOS cone against its defining inequalities (thesis (3.4))."""

import numpy as np
import pytest

from proxops import InputError
from proxops.sets.los_cone import LosCone, los_sample_times


def _inside_by_definition(p, c, y0):
    x, y, z = p
    return (x >= c * (y - y0) and x >= -c * (y + y0) and x >= c * (z - y0)
            and x >= -c * (z + y0) and x >= 0.0)


@pytest.mark.parametrize("half_angle,y0", [(45.0, 2.5), (30.0, 5.0)])
def test_cone_matches_inequalities(half_angle, y0):
    cone = LosCone.from_half_angle(half_angle, y0)
    c = 1.0 / np.tan(np.radians(half_angle))
    rng = np.random.default_rng(1)
    P = rng.uniform(-20.0, 20.0, (4000, 3))
    mask = ~cone.violations(P)
    ref = np.array([_inside_by_definition(p, c, y0) for p in P])
    assert np.array_equal(mask, ref)
    assert mask.any() and (~mask).any()


def test_thesis_ch4_vector_and_corridor():
    cone = LosCone.from_half_angle(30.0, 5.0)
    np.testing.assert_allclose(cone.b, [8.660254, 8.660254, 8.660254, 8.660254, 0.0], atol=1e-6)
    assert not cone.violations([[0.0, 5.0, 5.0]])[0]         # port corner
    assert cone.violations([[0.0, 5.01, 0.0]], tol=1e-3)[0]  # just outside the corridor
    assert cone.violations([[-0.1, 0.0, 0.0]], tol=1e-3)[0]  # behind the port
    assert cone.polytope().contains(np.array([10.0, 0.0, 0.0, 1.0, 2.0, 3.0]))


def test_sample_times():
    t = los_sample_times(0.0, 45.0, 20, 2)
    assert t.size == 40 and t[0] == pytest.approx(22.5) and t[-1] == pytest.approx(900.0)
    assert np.all(np.diff(t) > 0)
    with pytest.raises(InputError, match="n_los"):
        los_sample_times(0.0, 45.0, 20, 0)
    with pytest.raises(InputError, match="half_angle_deg"):
        LosCone.from_half_angle(90.0, 1.0)
