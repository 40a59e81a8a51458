"""The star tracker's noise in the measured MRP and the attitude filter's R (issue 13).

The star tracker returns ``sigma (+) d`` with a small noise MRP ``d`` of per-component
variance ``tan(10"/4)^2 / 3`` (Table 6.2, (2.86)). Composed onto ``sigma`` that noise is
``(1 + |sigma|^2)`` times larger in the measured MRP, up to 2x (4x in variance) on the
shadow-switching sphere. The filter's ``R`` must carry that factor (``star_noise="mapped"``,
default); with the unmapped ``R`` (``"fixed"``) the filter over-trusts the star tracker at
large ``|sigma|``: its attitude error is 3x larger than with the mapped R and 1.6x larger than
its own covariance says, and the innovations exceed the noise (docs/RESULTS.md).
"""

import numpy as np
import pytest

from proxops.astro.mrp import dcm_from_mrp, mrp_from_dcm, mrp_shadow
from proxops.astro.smallbody import ErosModel, PointMassSpacecraft
from proxops.estimation.eros_filters import AttitudeFilter, FilterTuning, star_noise_scale
from proxops.estimation.sensors import Gyro, StarTracker
from proxops.validation import InputError

EROS = ErosModel()
MU, RE, WA = EROS.mu, EROS.gravity.radius, EROS.omega
S_BIG = np.array([0.5, -0.5, 0.55])          # |sigma| = 0.91: (1 + |s|^2)^2 = 3.3


@pytest.mark.parametrize("s0", [np.zeros(3), S_BIG,
                                np.array([0.6, 0.6, -0.52])])
def test_sensor_noise_covariance_in_the_measured_mrp(s0):
    """Sample covariance of the sensor's own output (composition by ``mrp_compose``, taken in
    the set nearer the truth) against ``star_noise_scale`` x the noise-MRP variance:
    isotropic, and the factor is the sensor's, not 1."""
    st = StarTracker(rng=np.random.default_rng(11))
    n = 8000
    z = np.array([st.measure(s0) for _ in range(n)])
    for k in range(n):
        zs = mrp_shadow(z[k]) if z[k] @ z[k] > 0 else z[k]
        if np.sum((zs - s0) ** 2) < np.sum((z[k] - s0) ** 2):
            z[k] = zs
    C = np.cov((z - s0).T)
    v = star_noise_scale(s0) * st.variance
    # sampling error of a variance from 8000 draws: ~1.6 % (1-sigma)
    np.testing.assert_allclose(np.diag(C), v, rtol=0.07)
    assert np.abs(C - np.diag(np.diag(C))).max() < 0.07 * v
    np.testing.assert_allclose(star_noise_scale(s0), (1.0 + s0 @ s0) ** 2, rtol=1e-15)


def _static_run(mode: str, s0: np.ndarray, steps: int = 2400):
    """Attitude UKF at a fixed attitude, far from any gravity, Table 6.2 sensors. Returns the
    rotation-vector error sd, the filter's own sd of it and the star innovation divided by
    ``1 + |s|^2`` (in the noise MRP's units), over the last two thirds [rad, rad, -]."""
    sc = PointMassSpacecraft()
    star, gyro = StarTracker(rng=np.random.default_rng(6)), Gyro(rng=np.random.default_rng(7))
    f = AttitudeFilter(s0 + 1e-5, np.zeros(3), sc.inertia, sc.offsets_B, sc.masses, MU, RE,
                       WA, 0.0, FilterTuning(star_noise=mode))
    r_far = np.array([1e12, 0.0, 0.0])
    R0 = dcm_from_mrp(s0)
    fac = 1.0 + s0 @ s0
    e, sd, nu = [], [], []
    for k in range(steps):
        f.step(k * 3.6, 3.6, r_far, np.zeros(3), star.measure(s0), gyro.measure(np.zeros(3)))
        if k >= steps // 3:
            e.append(4.0 * mrp_from_dcm(dcm_from_mrp(f.x[:3]) @ R0.T))
            # MRP sd -> rotation angle: d(theta) = 4 d(sigma) / (1 + |s|^2)
            sd.append(4.0 * np.sqrt(np.diag(f.P)[:3]) / fac)
            nu.append(f.ukf.innovation[:3] / fac)
    return np.array(e).std(axis=0), np.array(sd).mean(axis=0), np.array(nu).std(axis=0)


def test_mapped_star_noise_makes_the_attitude_filter_consistent():
    noise = np.sqrt(StarTracker().variance)                      # 7.0e-6
    e_m, sd_m, nu_m = _static_run("mapped", S_BIG)
    e_f, sd_f, nu_f = _static_run("fixed", S_BIG)
    # mapped: innovations at the sensor noise, error within its own covariance
    assert np.all(nu_m > 0.97 * noise) and np.all(nu_m < 1.08 * noise)
    assert np.all(e_m < 1.1 * sd_m) and np.all(e_m > 0.5 * sd_m)
    # fixed: innovations above the noise, error beyond its covariance and 3x the mapped one
    assert np.all(nu_f > 1.12 * noise)
    assert np.all(e_f > 1.3 * sd_f)
    assert np.all(e_f > 2.0 * e_m)
    # near sigma = 0 the two agree (the factor is ~1 there)
    e0_m, _, _ = _static_run("mapped", np.array([0.02, -0.01, 0.03]), 900)
    e0_f, _, _ = _static_run("fixed", np.array([0.02, -0.01, 0.03]), 900)
    np.testing.assert_allclose(e0_m, e0_f, rtol=0.05)


def test_generic_update_uses_the_mapped_noise():
    """The generic (numpy) predict + update and the compiled step agree at |sigma| = 0.9,
    where the mapped and the fixed R differ by 3.3x."""
    sc = PointMassSpacecraft()
    args = (sc.inertia, sc.offsets_B, sc.masses, MU, RE, WA, 0.0)
    r = np.array([34e3, 0.0, 0.0])
    zs, zg = S_BIG + 3e-6, np.array([1e-6, 0.0, 0.0])
    out = {}
    for mode in ("mapped", "fixed"):
        a = AttitudeFilter(S_BIG, np.zeros(3), *args, FilterTuning(star_noise=mode))
        b = AttitudeFilter(S_BIG, np.zeros(3), *args, FilterTuning(star_noise=mode))
        a.step(0.0, 3.6, r, np.zeros(3), zs, zg)
        b.predict(0.0, 3.6, r, np.zeros(3))
        np.testing.assert_allclose(np.diag(b.measurement_noise())[:3],
                                   (star_noise_scale(b.x[:3]) if mode == "mapped" else 1.0)
                                   * b.tuning.star_variance, rtol=1e-12)
        b.update(zs, zg)
        np.testing.assert_allclose(a.x, b.x, rtol=1e-9, atol=1e-14)
        out[mode] = a.P[:3, :3]
    assert np.trace(out["mapped"]) > 1.2 * np.trace(out["fixed"])


def test_star_noise_option_is_checked():
    with pytest.raises(InputError, match="star_noise"):
        FilterTuning(star_noise="exact")


def test_cli_filter_options_reach_the_tuning(tmp_path, capsys, monkeypatch):
    """``--adapt-orbit`` / ``--star-noise`` of ``run eros-navigation`` set the FilterTuning
    (checked on the config the run receives); a wrong choice stops before any work."""
    from eros_cli_capture import navigation_config_of
    from proxops.cli import main

    config_of = navigation_config_of(monkeypatch)
    tuning = config_of(["run", "eros-navigation", "--adapt-orbit", "dynamics", "--star-noise",
                        "fixed", "--quiet", "--out", str(tmp_path / "a")]).tuning
    assert tuning.adapt_orbit == "dynamics" and tuning.star_noise == "fixed"
    assert config_of(["run", "eros-navigation", "--quiet", "--out",
                      str(tmp_path / "b")]).tuning == FilterTuning()
    with pytest.raises(SystemExit) as exc:
        main(["run", "eros-navigation", "--star-noise", "exact", "--quiet",
              "--out", str(tmp_path / "c")])
    assert exc.value.code == 2 and "--star-noise" in capsys.readouterr().err
