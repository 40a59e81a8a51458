"""Tests of proxops.astro.atmosphere: US76, Vallado exponential, table kernel, registry."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from proxops.astro.atmosphere import (
    ATMOSPHERE_NAMES,
    AtmosphereModel,
    DensityTable,
    ExponentialAtmosphere,
    TableAtmosphere,
    US76Atmosphere,
    density_table,
    get_atmosphere,
    make_table,
)
from proxops.astro.atmosphere import us76 as us76_mod
from proxops.astro.atmosphere.exponential import VALLADO_TABLE_8_4
from proxops.validation import InputError


@pytest.fixture(scope="module")
def us76() -> US76Atmosphere:
    return US76Atmosphere()


@pytest.fixture(scope="module")
def expo() -> ExponentialAtmosphere:
    return ExponentialAtmosphere()


# --- US76 against the published tables ------------------------------------------------------

# U.S. Standard Atmosphere 1976, Table I (geometric altitude Z) [kg/m^3]
US76_PUBLISHED_GEOMETRIC = [
    (0.0, 1.2250),
    (11.0, 3.6480e-1),
    (20.0, 8.8910e-2),
    (50.0, 1.0269e-3),
    (86.0, 6.958e-6),
    (100.0, 5.604e-7),
    (150.0, 2.076e-9),
    (200.0, 2.541e-10),
    (300.0, 1.916e-11),
    (400.0, 2.803e-12),
    (500.0, 5.215e-13),
    (600.0, 1.137e-13),
    (700.0, 3.070e-14),
    (800.0, 1.136e-14),
    (900.0, 5.759e-15),
    (1000.0, 3.561e-15),
]
# Values quoted at *geopotential* altitude H (tropopause and 20 km'): 3.6392e-1 at 11 km' and
# 8.8035e-2 at 20 km' are the standard's densities at the layer bases, i.e. at geometric
# 11.019 km and 20.063 km.
US76_PUBLISHED_GEOPOTENTIAL = [(11.0, 3.6392e-1), (20.0, 8.8035e-2)]


@pytest.mark.parametrize(("z_km", "rho_pub"), US76_PUBLISHED_GEOMETRIC)
def test_us76_matches_published_geometric(us76: US76Atmosphere, z_km: float, rho_pub: float):
    rho = us76.density(z_km * 1e3)
    # the tables print 4-5 significant digits; the model reproduces them to < 0.03 %
    assert rho == pytest.approx(rho_pub, rel=1e-3)


@pytest.mark.parametrize(("h_km", "rho_pub"), US76_PUBLISHED_GEOPOTENTIAL)
def test_us76_matches_published_geopotential(us76: US76Atmosphere, h_km: float, rho_pub: float):
    z = float(us76_mod.geometric_from_geopotential(h_km * 1e3))
    assert us76.density(z) == pytest.approx(rho_pub, rel=1e-4)


def test_us76_number_densities_and_temperature(us76: US76Atmosphere):
    prof = us76_mod.upper_atmosphere()
    # boundary values of the standard at 86 km, H at 500 km
    np.testing.assert_allclose(prof.n[:5, 0], [1.129794e20, 8.6e16, 3.030898e19, 1.3514e18,
                                               7.5817e14])
    i500 = int(np.searchsorted(prof.z, 500e3))
    assert prof.n[5, i500] == pytest.approx(8.0e10)
    assert np.all(prof.n[5, prof.z < 150e3] == 0.0)
    assert us76.temperature(0.0) == pytest.approx(288.15)
    assert us76.temperature(120e3) == pytest.approx(360.0)
    assert us76.temperature(500e3) == pytest.approx(999.2356, abs=1e-4)
    assert us76.temperature(1000e3) == pytest.approx(1000.0, abs=1e-3)
    # lower closed form and upper integration agree at 86 km
    rho_low = us76_mod.lower_atmosphere(86e3)[2]
    assert float(rho_low) == pytest.approx(prof.rho[0], rel=2e-5)


def test_us76_integration_converged():
    p10 = us76_mod.upper_atmosphere(10.0)
    p5 = us76_mod.upper_atmosphere(5.0)
    lr10 = np.interp(p5.z, p10.z, np.log(p10.rho))
    assert np.max(np.abs(lr10 - np.log(p5.rho))) < 1e-5


def test_us76_profile_is_read_only():
    prof = us76_mod.upper_atmosphere()
    with pytest.raises(ValueError):
        prof.rho[0] = 1.0


# --- shape of the profiles ------------------------------------------------------------------


def test_us76_monotonic(us76: US76Atmosphere):
    h = np.linspace(0.0, 1000e3, 100_001)
    rho = us76.density(h)
    assert np.all(np.diff(rho) < 0.0)
    assert np.all(np.diff(us76.table().density(h)) < 0.0)


def test_exponential_monotonic_within_bands(expo: ExponentialAtmosphere):
    h = np.linspace(0.0, 1000e3, 100_001)
    rho = expo.density(h)
    band = np.searchsorted([r[0] * 1e3 for r in VALLADO_TABLE_8_4], h, side="right")
    same = band[1:] == band[:-1]
    assert np.all(np.diff(rho)[same] < 0.0)
    # the bands are fitted separately: density jumps at base altitudes stay below 0.2 %
    h0 = np.array([r[0] for r in VALLADO_TABLE_8_4[1:]]) * 1e3
    jump = expo.density(h0) / expo.density(h0 - 1e-3) - 1.0
    assert np.max(np.abs(jump)) < 2e-3


@pytest.mark.parametrize(("h0_km", "rho0", "_scale"), VALLADO_TABLE_8_4)
def test_exponential_base_values(expo: ExponentialAtmosphere, h0_km, rho0, _scale):
    assert expo.density(h0_km * 1e3) == pytest.approx(rho0, rel=1e-12)
    assert expo.table_density(h0_km * 1e3) == pytest.approx(rho0, rel=1e-12)


def test_exponential_scale_height(expo: ExponentialAtmosphere):
    # 400-450 km band: rho0 = 3.725e-12, H = 58.515 km
    assert expo.density(425e3) == pytest.approx(3.725e-12 * np.exp(-25.0 / 58.515), rel=1e-12)


def test_exponential_extension():
    m = ExponentialAtmosphere(h_max_m=1500e3)
    assert m.h_max == 1500e3
    assert m.density(1268e3) == pytest.approx(3.019e-15 * np.exp(-1.0), rel=1e-12)
    assert m.table_density(1268e3) == pytest.approx(3.019e-15 * np.exp(-1.0), rel=1e-12)
    with pytest.raises(InputError) as exc:
        ExponentialAtmosphere(h_max_m=3000e3)
    assert exc.value.field == "h_max_m"


# --- table representation ---------------------------------------------------------------


def test_us76_table_interpolation_error(us76: US76Atmosphere):
    rng = np.random.default_rng(1)
    h = np.concatenate([rng.uniform(0.0, 1000e3, 200_000), np.linspace(0, 1000e3, 20_001)])
    rel = np.abs(us76.table().density(h) / us76.density(h) - 1.0)
    assert rel.max() < 1e-4
    band = (h >= 340e3) & (h <= 840e3)
    assert rel[band].max() < 1e-5


def test_exponential_table_is_exact(expo: ExponentialAtmosphere):
    h = np.linspace(0.0, 1000e3, 50_001)
    np.testing.assert_allclose(expo.table().density(h), expo.density(h), rtol=1e-12)


def test_table_arrays(us76: US76Atmosphere):
    tab = us76.table()
    assert isinstance(tab, DensityTable)
    h_nodes, log_rho = tab  # unpacks as a pair
    assert h_nodes.dtype == np.float64 and log_rho.dtype == np.float64
    assert h_nodes.flags.c_contiguous and log_rho.flags.c_contiguous
    assert h_nodes[0] == us76.h_min and h_nodes[-1] == us76.h_max
    assert np.all(np.diff(h_nodes) > 0.0)
    # 1 km grid and the layer boundaries are nodes
    assert np.all(np.isin(np.arange(0.0, 1000e3 + 1, 1000.0), h_nodes))
    assert np.any(np.isclose(h_nodes, 11019.0678, atol=1e-3))
    # fresh copies: modifying them does not corrupt the model
    h_nodes[:] = 0.0
    assert us76.table().h_nodes[-1] == 1000e3


def test_table_atmosphere_and_make_table_checks():
    m = TableAtmosphere([0.0, 1e3, 2e3], np.log([1.0, 0.5, 0.25]), name="toy")
    assert m.density(500.0) == pytest.approx(np.sqrt(0.5))
    assert (m.h_min, m.h_max) == (0.0, 2e3)
    with pytest.raises(InputError) as exc:
        make_table([0.0, 2.0, 1.0], [0.0, 0.0, 0.0])
    assert exc.value.field == "h_nodes"
    with pytest.raises(InputError):
        make_table([0.0, 1.0, 1.0, 1.0, 2.0], np.zeros(5))  # node repeated three times
    with pytest.raises(InputError) as exc:
        make_table([0.0, 1.0], [0.0, np.nan])
    assert exc.value.field == "log_rho_nodes"
    with pytest.raises(InputError):
        make_table([0.0, 1.0], [0.0, 1.0, 2.0])


# --- numba kernel -------------------------------------------------------------------------


@nb.njit(cache=False)
def _mean_density(h: np.ndarray, h_nodes: np.ndarray, log_rho_nodes: np.ndarray) -> float:
    s = 0.0
    for k in range(h.shape[0]):
        s += density_table(h[k], h_nodes, log_rho_nodes)
    return s / h.shape[0]


def test_kernel_inside_njit(us76: US76Atmosphere, expo: ExponentialAtmosphere):
    h = np.linspace(340e3, 840e3, 501)
    for model in (us76, expo):
        h_nodes, log_rho = model.table()
        got = _mean_density(h, h_nodes, log_rho)
        assert got == pytest.approx(np.mean(model.density(h)), rel=1e-5)
        assert model.kernel is density_table
    # one compiled function serves every model (same argument types, one signature)
    assert len(_mean_density.signatures) == 1


def test_kernel_clamps_below_and_extrapolates_above(us76: US76Atmosphere):
    h_nodes, log_rho = us76.table()
    assert density_table(-5e3, h_nodes, log_rho) == pytest.approx(1.225, rel=1e-6)
    # above 1000 km: exponential with the top segment's scale height (written out by hand)
    rho_top = np.exp(log_rho[-1])
    h_top = -(h_nodes[-1] - h_nodes[-2]) / (log_rho[-1] - log_rho[-2])
    for h in (1000e3, 1001e3, 1500e3, 21_700e3):
        want = rho_top * np.exp(-(h - 1000e3) / h_top)
        assert density_table(h, h_nodes, log_rho) == pytest.approx(want, rel=1e-12)
    # continuous at the top and decreasing above it (a clamp would hold 3.56e-15)
    assert density_table(1000e3 + 1e-3, h_nodes, log_rho) == pytest.approx(rho_top, rel=1e-9)
    assert density_table(2000e3, h_nodes, log_rho) < 0.02 * rho_top
    # exact node values
    assert density_table(400e3, h_nodes, log_rho) == pytest.approx(us76.density(400e3),
                                                                   rel=1e-14)


def test_kernel_at_jump_nodes():
    # a jump at 1 km: the right value applies from the node on
    h_nodes = np.array([0.0, 1e3, 1e3, 2e3])
    log_rho = np.log([4.0, 2.0, 3.0, 1.5])
    assert density_table(1e3, h_nodes, log_rho) == pytest.approx(3.0)
    assert density_table(999.999, h_nodes, log_rho) == pytest.approx(2.0, rel=1e-5)
    assert density_table(1.5e3, h_nodes, log_rho) == pytest.approx(np.sqrt(4.5))


# --- inputs ----------------------------------------------------------------------------------


@pytest.mark.parametrize("h_bad", [-1e3, 1200e3, np.nan])
def test_us76_out_of_range_altitude(us76: US76Atmosphere, h_bad: float):
    with pytest.raises(InputError) as exc:
        us76.density(h_bad)
    assert exc.value.field == "altitude"
    assert "altitude" in str(exc.value)
    if np.isfinite(h_bad):
        assert exc.value.value == h_bad
        assert "[0.0, 1000000.0]" in exc.value.rule


def test_out_of_range_in_array_and_table_density(us76, expo):
    for model in (us76, expo):
        with pytest.raises(InputError) as exc:
            model.density(np.array([400e3, 1200e3]))
        assert exc.value.field == "altitude"
        with pytest.raises(InputError):
            model.table_density(-1.0)
        with pytest.raises(InputError):
            model.check_altitude([0.0, -1e3])


def test_scalar_and_array_returns(us76: US76Atmosphere):
    assert isinstance(us76.density(400e3), float)
    assert isinstance(us76.density(np.float64(400e3)), float)
    arr = us76.density(np.full((2, 3), 400e3))
    assert arr.shape == (2, 3)
    assert np.all(arr == us76.density(400e3))
    assert us76.density([0.0])[0] == pytest.approx(1.225, rel=1e-6)


def test_registry(us76: US76Atmosphere):
    assert ATMOSPHERE_NAMES == ("us76", "exponential", "nrlmsis")
    m = get_atmosphere("us76")
    assert isinstance(m, US76Atmosphere) and isinstance(m, AtmosphereModel)
    assert m.name == "us76" and m.h_min == 0.0 and m.h_max == 1000e3
    assert isinstance(get_atmosphere(), US76Atmosphere)
    e = get_atmosphere("exponential", h_max_m=1200e3)
    assert isinstance(e, ExponentialAtmosphere) and e.h_max == 1200e3


@pytest.mark.parametrize("bad", ["isa", "US76", "", None])
def test_registry_unknown_name(bad):
    with pytest.raises(InputError) as exc:
        get_atmosphere(bad)
    assert exc.value.field == "atmosphere"
    assert exc.value.value == bad
    for name in ATMOSPHERE_NAMES:
        assert name in exc.value.rule


def test_registry_unknown_option():
    with pytest.raises(InputError) as exc:
        get_atmosphere("us76", f107=150.0)
    assert exc.value.field == "atmosphere_options"
    assert "f107" in exc.value.rule and "table_step_m" in exc.value.rule


def test_model_options_validated():
    with pytest.raises(InputError) as exc:
        US76Atmosphere(table_step_m=0.0)
    assert exc.value.field == "table_step_m"
    with pytest.raises(InputError) as exc:
        us76_mod.upper_atmosphere(0.1)
    assert exc.value.field == "step_m"


# --- above the models' range (issue 9, sec. 8) -----------------------------------------------


def test_us76_top_scale_height_is_the_diffusive_mixture_scale_height(us76: US76Atmosphere):
    """The extrapolation's scale height is the physical one of the 1000-km gas: for species in
    diffusive equilibrium at dT/dz = 0, d ln rho / dz = -sum_i w_i M_i g / (R* T) (w_i mass
    fractions), computed here from the standard's number densities, independently of the
    table's finite difference."""
    from proxops.astro.atmosphere.us76 import _M_I, G0, R0, R_STAR, upper_atmosphere

    prof = upper_atmosphere()
    n, t, z = prof.n[:, -1], prof.temperature[-1], prof.z[-1]
    w = _M_I * n / np.sum(_M_I * n)
    g = G0 * (R0 / (R0 + z)) ** 2
    h_phys = 1.0 / np.sum(w * _M_I * g / (R_STAR * t))
    assert us76.top_scale_height() == pytest.approx(h_phys, rel=5e-3)
    assert 230e3 < h_phys < 245e3


def test_density_extrapolate_matches_kernel_and_refuses_by_default(us76, expo):
    h = np.array([500e3, 1000e3, 1200e3, 5000e3])
    for model in (us76, expo):
        got = model.density(h, extrapolate=True)
        np.testing.assert_allclose(got, model.table().density(h), rtol=2e-5)
        with pytest.raises(InputError, match="altitude"):
            model.density(1200e3)
        with pytest.raises(InputError, match="altitude"):
            model.density(-1.0, extrapolate=True)
    # Vallado's open-ended last band keeps its own H = 268 km above 1000 km
    assert expo.top_scale_height() == pytest.approx(268e3, rel=1e-12)
    assert expo.density(1268e3, extrapolate=True) == pytest.approx(3.019e-15 / np.e, rel=1e-12)


def test_kernel_top_jump_uses_segment_below_and_never_grows():
    # a jump at the top node: the slope of the segment below, from the jump's upper value
    h_nodes = np.array([0.0, 1e3, 1e3])
    log_rho = np.log([4.0, 2.0, 3.0])
    slope = np.log(0.5) / 1e3
    assert density_table(2e3, h_nodes, log_rho) == pytest.approx(3.0 * np.exp(slope * 1e3))
    # an increasing top segment is held constant
    up = np.log([1.0, 2.0])
    assert density_table(5e3, np.array([0.0, 1e3]), up) == pytest.approx(2.0)
