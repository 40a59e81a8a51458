"""Orbit filter of estimated degree 5-6 (``NavigationConfig.n_orbit_filter``): with the extra
coefficients pinned at zero it is the thesis's degree-4 filter; its process model carries the
degree 5-6 field of a direct Legendre evaluation; the degree-2 exchange and the CLI flag reach
the right states."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.special import lpmv

from proxops.astro.gravity_sh import load_near15a
from proxops.astro.mee import mee_rate, rtn_dcm, rv_from_mee
from proxops.astro.mrp import mrp_from_dcm
from proxops.astro.smallbody import ErosModel, PointMassSpacecraft, asteroid_dcm
from proxops.estimation.eros_filters import (
    AttitudeFilter,
    FilterTuning,
    OrbitFilter,
    coefficient_layout,
    f_orb_batch,
    f_orb_batch_rk4,
    g_orb_batch,
    sync_gravity,
)
from proxops.scenarios.eros.config import NavigationConfig
from proxops.validation import InputError

EROS = ErosModel()
MU, RE, WA = EROS.mu, EROS.gravity.radius, EROS.omega
FIELD = load_near15a()
MEE0 = np.array([34e3, 1e-3, -2e-3, 1.0, 0.01, 0.3])


def _names(n_max):
    c, s = coefficient_layout(n_max)
    return [("C", int(n), int(m)) for n, m in c] + [("S", int(n), int(m)) for n, m in s]


def _embed(n_max):
    """Index in the degree-``n_max`` state of each state of the degree-4 filter (by name,
    built here from the layout rule (6.11)-(6.12), not from the filter)."""
    big = {k: 6 + i for i, k in enumerate(_names(n_max))}
    return np.array(list(range(6)) + [big[k] for k in _names(4)])


def _pinned_pair(n_max, theta, steps=12):
    """A degree-4 filter and a degree-``n_max`` one whose extra coefficients are pinned at 0
    (variance 1e-30, no process noise), both stepped on the same landmark data."""
    rng = np.random.default_rng(3)
    tu = FilterTuning(orbit_process="rk4")
    f4 = OrbitFilter(MEE0, MU, RE, WA, 0.0, tu, n_max=4)
    fn = OrbitFilter(MEE0, MU, RE, WA, 0.0, replace(tu, theta=theta), n_max=n_max)
    idx = _embed(n_max)
    extra = np.setdiff1d(np.arange(fn.n), idx)
    # the extension: every extra coefficient has the degree 2-4 prior and process noise
    np.testing.assert_array_equal(np.diag(fn.P)[extra], tu.sigma_coefficient ** 2)
    np.testing.assert_array_equal(np.diag(fn.ukf.Q)[extra], tu.sigma_coefficient ** 2
                                  * tu.q0_scale)
    np.testing.assert_array_equal(fn.ukf.adapt[extra], True)
    f4.ukf.x[6:] = rng.normal(scale=0.02, size=21)  # a non-zero degree 2-4 field, shared
    fn.ukf.x[idx] = f4.ukf.x
    P = np.zeros((fn.n, fn.n))
    P[np.ix_(idx, idx)] = f4.P
    P[extra, extra] = 1e-30
    fn.ukf.P = P
    Q = np.zeros((fn.n, fn.n))
    Q[np.ix_(idx, idx)] = f4.ukf.Q
    fn.ukf.Q = Q
    start = f4.x.copy()
    t = 0.0
    nus = []
    for k in range(steps):
        r, v = rv_from_mee(f4.x[:6], MU)
        R_IA = asteroid_dcm(t + 36.0, WA, 0.0)
        lmk = R_IA @ (0.5 * r) + rng.normal(scale=400.0, size=(3, 3))
        s_bi = mrp_from_dcm(rtn_dcm(r, v))
        z = g_orb_batch(f4.x[None, :], t + 36.0, lmk, s_bi, 0.3, 75.8e-6, MU, WA, 0.0,
                        0.5)[0] + rng.normal(scale=[0.5] * 6 + [5.0] * 3)
        u = np.array([2e-6, -1e-6, 5e-7]) * (k % 3)
        nus.append((f4.step(t, 36.0, u, z, lmk, s_bi), fn.step(t, 36.0, u, z, lmk, s_bi)))
        t += 36.0
    assert fn.ukf.repairs == f4.ukf.repairs == 0
    return f4, fn, idx, extra, start, nus


@pytest.mark.parametrize("n_max, n_states", [(5, 38), (6, 51)])
def test_pinned_extra_coefficients_give_the_degree_4_filter(n_max, n_states):
    """With the extra coefficients pinned the degree-n filter is the degree-4 one to the
    rounding floor of the theta = 1e-3 unscented transform: its weights ~1e4 amplify the last
    bits of the sigma points, and a 1e-15 relative change of P alone moves a degree-4 filter's
    mean by 1.3e-6 sigma after these 12 steps (measured); 1e-5 sigma is the bound here."""
    f4, fn, idx, extra, x0, nus = _pinned_pair(n_max, FilterTuning().theta)
    assert (f4.n, fn.n) == (27, n_states) == (27, (n_max + 1) ** 2 + 2)
    for nu4, nun in nus:
        np.testing.assert_allclose(nun, nu4, rtol=1e-5, atol=1e-5)
    sd = np.sqrt(np.diag(f4.P))
    assert np.abs((fn.x[idx] - f4.x) / sd).max() < 1e-5
    assert np.abs((fn.P[np.ix_(idx, idx)] - f4.P) / np.outer(sd, sd)).max() < 1e-7
    assert np.all(np.abs(fn.x[extra]) < 1e-12)
    # the filters moved: the comparison is not of two untouched priors
    assert np.abs(f4.x[6:] - x0[6:]).max() > 1e-4
    assert not np.allclose(f4.P[6:, 6:], np.diag(np.diag(f4.P[6:, 6:])))  # correlated


def _direct_acceleration(r, n_min, n_max, h=0.5):
    """-grad of the slow (2.14) potential (SciPy's associated Legendre), central differences."""
    from math import factorial

    def U(x):
        rn = np.linalg.norm(x)
        sl, lon = x[2] / rn, np.arctan2(x[1], x[0])
        out = 0.0
        for n in range(n_min, n_max + 1):
            for m in range(n + 1):
                P = (-1) ** m * lpmv(m, n, sl)  # without the Condon-Shortley phase
                N = np.sqrt((1 if m == 0 else 2) * (2 * n + 1) * factorial(n - m)
                            / factorial(n + m))
                out += (RE / rn) ** n * N * P * (FIELD.C[n, m] * np.cos(m * lon)
                                                 + FIELD.S[n, m] * np.sin(m * lon))
        return MU / rn * out

    # acceleration = +grad U (U = mu/r (...) is the potential with the sign of (2.14))
    return np.array([(U(r + h * e) - U(r - h * e)) / (2 * h) for e in np.eye(3)])


@pytest.mark.parametrize("n_max", [5, 6])
def test_process_carries_the_degree_5_6_field(n_max):
    """One Euler step of a sigma row holding NEAR15A's degree 2..n_max against the GVE with a
    direct-Legendre acceleration; the degree-4 truncation misses it by far more than the
    tolerance (the test sees the extra degrees)."""
    cidx, sidx = coefficient_layout(n_max)
    row = np.concatenate([MEE0, [FIELD.C[n, m] for n, m in cidx],
                          [FIELD.S[n, m] for n, m in sidx]])[None, :]
    t, dt, u = 500.0, 36.0, np.array([1e-6, 0.0, -2e-6])
    Y = f_orb_batch(row, t, dt, u, MU, RE, WA, 0.0, cidx, sidx, n_max)[0]
    r, v = rv_from_mee(MEE0, MU)
    R_IA = asteroid_dcm(t, WA, 0.0)

    def euler(deg):
        a_I = R_IA.T @ _direct_acceleration(R_IA @ r, 2, deg)
        return MEE0 + dt * mee_rate(MEE0, MU, rtn_dcm(r, v) @ a_I + u)

    ref, ref4 = euler(n_max), euler(4)
    tol = 1e-6 * np.abs(ref - MEE0)  # of each element's increment over the step
    assert np.all(np.abs(Y[:6] - ref) <= tol)
    assert np.all(np.abs(ref4 - ref)[[0, 5]] > 100 * tol[[0, 5]])
    # the extra coefficients are constants of the process (6.14); RK4 keeps them too
    np.testing.assert_array_equal(Y[6:], row[0, 6:])
    Yr = f_orb_batch_rk4(row, t, dt, u, MU, RE, WA, 0.0, cidx, sidx, n_max)[0]
    np.testing.assert_array_equal(Yr[6:], row[0, 6:])

    def rate(mee, tk):  # the GVE with the direct field rotating with the asteroid
        rk, vk = rv_from_mee(mee, MU)
        Rk = asteroid_dcm(tk, WA, 0.0)
        a_I = Rk.T @ _direct_acceleration(Rk @ rk, 2, n_max)
        return mee_rate(mee, MU, rtn_dcm(rk, vk) @ a_I + u)

    k1 = rate(MEE0, t)
    k2 = rate(MEE0 + dt / 2 * k1, t + dt / 2)
    k3 = rate(MEE0 + dt / 2 * k2, t + dt / 2)
    k4 = rate(MEE0 + dt * k3, t + dt)
    ref_rk4 = MEE0 + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    tol = 1e-6 * np.abs(ref_rk4 - MEE0)
    assert np.all(np.abs(Yr[:6] - ref_rk4) <= tol)


@pytest.mark.parametrize("n_max", [4, 5, 6])
def test_degree_2_exchange_and_field_read_by_name(n_max):
    rng = np.random.default_rng(n_max)
    sc = PointMassSpacecraft()
    orb = OrbitFilter(MEE0, MU, RE, WA, 0.0, n_max=n_max)
    orb.ukf.x[6:] = rng.normal(scale=0.02, size=orb.n - 6)
    att = AttitudeFilter(np.zeros(3), np.zeros(3), sc.inertia, sc.offsets_B, sc.masses, MU,
                         RE, WA, 0.0)
    sync_gravity(orb, att, "orb_to_att_cov")
    byname = dict(zip(_names(n_max), orb.x[6:]))
    want = [byname[("C", 2, 0)], byname[("C", 2, 1)], byname[("C", 2, 2)],
            byname[("S", 2, 1)], byname[("S", 2, 2)]]
    np.testing.assert_array_equal(att.x[6:11], want)
    C, S = orb.field()
    assert C.shape == (n_max + 1, n_max + 1)
    for (cs, n, m), val in byname.items():
        assert (C if cs == "C" else S)[n, m] == val
        assert orb.coefficients()[(cs, n, m)][0] == val


def test_degree_option_validation_and_cli_flag(tmp_path, capsys, monkeypatch):
    """``n_orbit_filter`` is refused outside [2, 15] with the field named; the CLI's
    ``--orbit-filter-degree`` reaches the run's config (default 6 without it since session 13,
    4 with the thesis's file) and a wrong value stops before any work."""
    assert NavigationConfig(n_orbit_filter=6).n_orbit_filter == 6
    for bad in (1, 16):
        with pytest.raises(InputError, match=r"n_orbit_filter = .*must be an integer in \[2, 15\]"):
            NavigationConfig(n_orbit_filter=bad)
    with pytest.raises(InputError, match="n_orbit_filter"):
        NavigationConfig(n_orbit_filter=5.0)
    from eros_cli_capture import navigation_config_of
    from proxops.cli import main

    config_of = navigation_config_of(monkeypatch)
    cfg = config_of(["run", "eros-navigation", "--orbit-filter-degree", "6",
                     "--attitude-torque-degree", "5", "--quiet", "--out", str(tmp_path / "a")])
    assert (cfg.n_orbit_filter, cfg.attitude_torque_degree) == (6, 5)
    cfg = config_of(["run", "eros-navigation", "--quiet", "--out", str(tmp_path / "b")])
    assert (cfg.n_orbit_filter, cfg.attitude_torque_degree) == (6, 4)
    cfg = config_of(["run", "eros-navigation", "--config", "examples/eros_thesis_navigation.toml",
                     "--quiet", "--out", str(tmp_path / "b4")])
    assert (cfg.n_orbit_filter, cfg.attitude_torque_degree) == (4, 4)
    cfg = config_of(["run", "eros-navigation", "--config", "examples/eros_thesis_navigation.toml",
                     "--orbit-filter-degree", "5", "--quiet", "--out", str(tmp_path / "b5")])
    assert cfg.n_orbit_filter == 5  # the flag overrides the file
    with pytest.raises(SystemExit) as exc:
        main(["run", "eros-navigation", "--orbit-filter-degree", "16", "--quiet",
              "--out", str(tmp_path / "c")])
    assert exc.value.code == 2 and "--orbit-filter-degree = 16: must be an integer <= 15" in \
        capsys.readouterr().err
