"""proxops.numerics.finite.all_finite against numpy's np.all(np.isfinite(.))."""

import numpy as np
import pytest

from proxops.numerics.finite import all_finite


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_all_finite_is_numpys_test(bad):
    rng = np.random.default_rng(4)
    for n in (0, 1, 6, 33):
        v = rng.normal(size=n) * 1e300
        assert all_finite(v) == bool(np.all(np.isfinite(v))) is True
        for i in range(n):
            w = v.copy()
            w[i] = bad
            assert all_finite(w) is False
            assert all_finite(w[::2]) == bool(np.all(np.isfinite(w[::2])))  # strided views


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_all_finite_takes_a_matrix_and_its_views(bad):
    """A covariance matrix (the attitude filter's health check), transposed and sliced."""
    P = np.random.default_rng(5).normal(size=(9, 9))
    assert all_finite(P) and all_finite(P.T) and all_finite(P[::2, 1::3])
    for i, j in ((0, 0), (4, 7), (8, 8)):
        Q = P.copy()
        Q[i, j] = bad
        assert all_finite(Q) is False and all_finite(Q.T) is False
        assert all_finite(Q[::2, 1::3]) == bool(np.all(np.isfinite(Q[::2, 1::3])))
