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
