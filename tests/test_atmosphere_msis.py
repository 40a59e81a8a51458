"""Tests of the optional NRLMSIS backend (proxops.astro.atmosphere.msis).

The wrapper logic is tested against a fake ``pymsis`` module (always runs); the real model is
tested only when pymsis is installed (``pip install proxops[msis]``).
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from proxops.astro.atmosphere import (
    MSISAtmosphere,
    MSISUnavailableError,
    density_table,
    get_atmosphere,
)
from proxops.validation import InputError


class _FakeMsis:
    """Stand-in for pymsis.calculate: rho = 1e-12 exp(-(h-400)/60) (1 + 0.2 cos lon)."""

    def __init__(self) -> None:
        self.calls: list[dict] = []

    def __call__(self, dates, lons, lats, alts, f107s=None, f107as=None, aps=None, *,
                 options=None, version=2.1, **kwargs):
        # the wrapper must never let pymsis fetch indices: all three are always given
        assert f107s is not None and f107as is not None and aps is not None
        n = len(alts)
        assert len(dates) == len(lons) == len(lats) == n == len(f107s) == len(f107as)
        assert np.shape(aps) == (n, 7)
        self.calls.append({"f107": np.unique(f107s), "f107a": np.unique(f107as),
                           "ap": np.unique(aps), "version": version, "dates": np.unique(dates)})
        alts = np.asarray(alts, dtype=float)
        out = np.zeros((n, 11))
        out[:, 0] = 1e-12 * np.exp(-(alts - 400.0) / 60.0) * (
            1.0 + 0.2 * np.cos(np.radians(lons)))
        return out


@pytest.fixture
def fake_pymsis(monkeypatch):
    fake = _FakeMsis()
    module = types.ModuleType("pymsis")
    module.calculate = fake
    monkeypatch.setitem(sys.modules, "pymsis", module)
    return fake


def test_fake_backend_fixed_inputs(fake_pymsis):
    m = get_atmosphere("nrlmsis", f107=120.0, f107a=110.0, ap=7.0, average="none",
                       lon_deg=90.0, date="2021-06-01T06:00", version="2.0")
    assert isinstance(m, MSISAtmosphere) and m.name == "nrlmsis"
    # at lon = 90 deg the fake's longitude factor is 1
    assert m.density(400e3) == pytest.approx(1e-12, rel=1e-12)
    call = fake_pymsis.calls[-1]
    assert call["f107"].tolist() == [120.0] and call["f107a"].tolist() == [110.0]
    assert call["ap"].tolist() == [7.0] and call["version"] == "2.0"
    assert call["dates"].tolist() == [np.datetime64("2021-06-01T06:00", "s")]


def test_fake_backend_averaging_and_table(fake_pymsis):
    m = MSISAtmosphere(average="band", h_min_m=100e3, h_max_m=900e3, table_step_m=5e3)
    lons, lats = m.horizontal_samples()
    assert lons.size == lats.size == 84
    assert np.max(np.abs(lats)) == pytest.approx(71.0)
    # equally spaced longitudes: the cos(lon) term averages out
    assert m.density(460e3) == pytest.approx(1e-12 * np.exp(-1.0), rel=1e-12)
    h_nodes, log_rho = m.table()
    assert h_nodes[0] == 100e3 and h_nodes[-1] == 900e3
    assert density_table(460e3, h_nodes, log_rho) == pytest.approx(
        1e-12 * np.exp(-1.0), rel=1e-9)
    with pytest.raises(InputError) as exc:
        m.density(950e3)
    assert exc.value.field == "altitude"


def test_zonal_samples(fake_pymsis):
    m = MSISAtmosphere(average="zonal", lat_deg=45.0)
    lons, lats = m.horizontal_samples()
    assert lons.size == 12 and np.all(lats == 45.0)


def test_missing_pymsis_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymsis", None)  # makes `import pymsis` fail
    with pytest.raises(MSISUnavailableError, match=r"proxops\[msis\]"):
        get_atmosphere("nrlmsis")
    assert issubclass(MSISUnavailableError, ImportError)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"f107": -1.0}, "f107"),
        ({"f107a": 1000.0}, "f107a"),
        ({"ap": -5.0}, "ap"),
        ({"average": "orbit"}, "average"),
        ({"version": "0"}, "version"),
        ({"date": "not a date"}, "date"),
        ({"lat_deg": 95.0}, "lat_deg"),
        ({"h_min_m": 500e3, "h_max_m": 400e3}, "h_max_m"),
    ],
)
def test_msis_options_validated(fake_pymsis, kwargs, field):
    with pytest.raises(InputError) as exc:
        MSISAtmosphere(**kwargs)
    assert exc.value.field == field


def test_real_pymsis():
    pytest.importorskip("pymsis")
    m = get_atmosphere("nrlmsis", f107=150.0, f107a=150.0, ap=4.0, average="none",
                       h_min_m=300e3, h_max_m=900e3, table_step_m=2e3)
    h = np.linspace(300e3, 900e3, 301)
    rho = m.density(h)
    assert np.all(np.diff(rho) < 0.0)
    # the wrapper against pymsis called directly at the same point and inputs (independent of
    # our chunking, fly-through arrays and index handling)
    pymsis = pytest.importorskip("pymsis")
    direct = pymsis.calculate(np.array([np.datetime64("2020-03-20T12:00")]), np.array([0.0]),
                              np.array([0.0]), np.array([400.0]), np.array([150.0]),
                              np.array([150.0]), np.full((1, 7), 4.0), version=2.1)
    assert m.density(400e3) == pytest.approx(float(np.ravel(direct)[0]), rel=1e-9)
    # and a physical window of a factor 2 around moderate-activity 400-km densities
    # (Vallado Table 8-4: 2.8e-12 kg/m^3; US76: 2.8e-12)
    assert 2.0e-12 < m.density(400e3) < 8.0e-12
    rel = np.abs(m.table().density(h) / rho - 1.0)
    assert rel.max() < 1e-3
