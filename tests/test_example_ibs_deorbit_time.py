"""The deorbit-time budget example: Table 7's osculating vs orbit-averaged altitude."""

import math

import pytest

from example_module import load_example
from proxops.astro.constants import DAY, MU_EARTH, R_EARTH


def test_example_budget():
    mod = load_example("ibs_deorbit_time_budget")
    out = mod.main()
    assert out["osculating_km"] == pytest.approx(843.39, abs=0.01)
    assert out["orbit_average_no_j2_km"] == pytest.approx(out["osculating_km"], abs=1e-3)
    assert 834.0 < out["orbit_average_km"] < 837.0  # J2 short-period terms
    # the spiral closed form against a direct quadrature of da/dt = 2 a^1.5 F / (m sqrt(mu))
    f, m = 0.16466429, 9000.0
    a = [R_EARTH + 1e3 * (835.0 - i * 0.5) for i in range(991)]
    t = sum((a[i] - a[i + 1]) / (2 * ((a[i] + a[i + 1]) / 2) ** 1.5 * f / (m * math.sqrt(MU_EARTH)))
            for i in range(990))
    assert mod.spiral_days(835.0, 340.0, f, m) == pytest.approx(t / DAY, rel=1e-6)
