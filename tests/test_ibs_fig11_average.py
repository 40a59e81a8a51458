"""Fig. 11's orbit-averaged altitude: centred full-orbit average, no filling transient."""

import math

import numpy as np

from proxops.astro.constants import DAY, MU_EARTH, R_EARTH
from proxops.scenarios.ibs_deorbit.figures import centred_orbit_average


def test_centred_average_has_no_transient():
    t_c = 120.0
    a0 = R_EARTH + 835e3
    period = 2 * math.pi * math.sqrt(a0**3 / MU_EARTH)
    k = round(period / t_c)
    n = 6 * k
    t = np.arange(n) * t_c
    trend = 835.0 - 3.05 * t / DAY  # km: the spiral
    osc = trend + 8.0 * np.cos(2 * math.pi * 2 * t / period + 0.3)  # J2 short-period, 2/rev
    osc[0] = 843.0  # the Table 7 osculating value
    trailing = np.array([osc[max(0, i - k + 1): i + 1].mean() for i in range(n)])  # mission
    assert trailing[0] - trailing[k] > 7.0  # the transient the issue reports
    tc, avg = centred_orbit_average(t / DAY, trailing)
    ref = 835.0 - 3.05 * tc  # the trend at the window centres
    assert tc[0] > 0 and np.max(np.abs(avg - ref)) < 0.05


def test_envelope_is_the_min_max_per_run_of_samples():
    """Fig. 11 draws a long series as its min-max band (issue 10 session 6): every sample lies
    in its bin's band, and each band's ends are a sample's values (brute force here)."""
    from proxops.scenarios.ibs_deorbit.figures import envelope

    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.5, 1.5, 10007))
    y = np.sin(t / 50.0) + 0.1 * rng.normal(size=t.size)
    te, lo, hi = envelope(t, y, bins=300)
    assert te.size == lo.size == hi.size == 600 and np.all(np.diff(te) >= 0.0)
    assert te[0] == t[0] and te[-1] == t[-1]
    idx = np.linspace(0, t.size, 301).astype(int)
    for k in range(300):
        seg = y[idx[k]:idx[k + 1]]
        assert lo[2 * k] == seg.min() and hi[2 * k] == seg.max()
        assert te[2 * k] == t[idx[k]] and te[2 * k + 1] == t[idx[k + 1] - 1]
    _, short_lo, _ = envelope(t[:50], y[:50], bins=300)  # fewer samples than bins
    np.testing.assert_array_equal(short_lo, np.repeat(y[:50], 2))
