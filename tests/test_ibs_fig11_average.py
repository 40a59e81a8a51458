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
