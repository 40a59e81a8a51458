"""Algorithm 5 with the thesis's two UKFs in the loop, constellations and their gravity indexes.

Independent references: issue 13's own navigation loop (``simulate_navigation``) for the
adapter, hand-written series for the convergence index (6.66), a weighted mean computed here
for the fusion (6.56)-(6.57).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from proxops.scenarios.eros.constellation import CONSTELLATIONS, gravity_convergence
from proxops.scenarios.eros.mission import build_loop, run_eros, satellite_configs
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.validation import InputError


def test_convergence_time_is_the_first_time_after_the_last_violation():
    t = np.arange(6) * 3600.0
    truth = np.array([1.0, -2.0, 0.5])
    # C20: enters the 20% band at 2 h and stays; C22 (-2): leaves it again at the end;
    # S22: always inside
    est = np.array([[2.0, -2.0, 0.55], [1.5, -2.1, 0.45], [1.1, -2.0, 0.5],
                    [0.9, -2.2, 0.5], [1.05, -1.9, 0.52], [1.0, -1.0, 0.5]])
    g = gravity_convergence(t, est, truth, ["C20", "C22", "S22"])
    assert g["convergence_time_h"] == {"C20": 2.0, "C22": None, "S22": 0.0}
    assert g["final_error_pct"] == pytest.approx({"C20": 0.0, "C22": 50.0, "S22": 0.0})
    # exactly 20% counts as converged ((6.66): |δ| <= 0.2)
    g = gravity_convergence(t[:2], np.array([[1.5], [1.2]]), np.array([1.0]), ["C20"])
    assert g["convergence_time_h"]["C20"] == 1.0
    with pytest.raises(InputError, match="estimates"):
        gravity_convergence(t, est[:, :2], truth, ["C20", "C22", "S22"])


def test_ukf_adapter_reproduces_issue_13_navigation_loop():
    """Same seed, same truth, no control: the adapter's filters equal simulate_navigation's."""
    from proxops.astro.smallbody import ErosModel, PointMassSpacecraft
    from proxops.scenarios.eros.config import NavigationConfig
    from proxops.scenarios.eros.navigation import simulate_navigation
    from proxops.scenarios.eros.ukf_navigation import UkfNavigation
    from proxops.sim.truth.eros import ErosTruth

    n_orb = 3
    cfg = NavigationConfig(inclination_deg=60.0, days=n_orb * 36.0 / 86400.0, seed=5,
                           attitude_control="none", orbit_control="none")
    ref = simulate_navigation(cfg)
    eros, sc = ErosModel(), PointMassSpacecraft()
    truth = ErosTruth(eros, sc, degree=cfg.truth_degree, rtol=cfg.truth_rtol)
    y = truth.initial_state(cfg.mee0)
    nav = UkfNavigation(eros, sc, y, cfg)
    z = np.zeros(3)
    t = 0.0
    for _ in range(n_orb):
        for j in range(cfg.attitude_steps_per_orbit_step):
            y = truth.step(t, y, t + cfg.dt_attitude, z, z)
            t += cfg.dt_attitude
            nav.update(t, y, z, z, orbit=j == cfg.attitude_steps_per_orbit_step - 1)
    np.testing.assert_allclose(np.array(nav.history_coef[1:]), ref.coef_orb, rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(nav.history_t[1:], ref.t, rtol=0, atol=1e-9)
    assert nav.coefficient_names == ref.coefficient_names
    np.testing.assert_allclose(nav.truth_coefficients, ref.truth_coefficients)
    np.testing.assert_array_equal(nav.n_landmarks, ref.n_landmarks)
    # the position error the MPC loop logs is the navigation scenario's (thesis Table 6.9)
    np.testing.assert_allclose(np.array(nav.history_pos_err_rtn), ref.pos_err_rtn, rtol=1e-9,
                               atol=1e-9)
    # and so is the attitude filter's error (thesis Table 6.10), not the loop's pointing angles
    np.testing.assert_allclose(np.array(nav.history_att_err), ref.att_err, rtol=1e-9,
                               atol=1e-12)


def test_constellation_configs_follow_the_thesis_table():
    cfgs = satellite_configs(ErosRunConfig(satellites=6, navigation="ukf", days=0.01))
    assert [c.a0_km for c in cfgs] == list(CONSTELLATIONS[6][0])
    assert [c.a_ref_km for c in cfgs] == list(CONSTELLATIONS[6][0])  # ă = a0
    assert [c.inclination_deg for c in cfgs] == [15.0, 45.0, 75.0, 105.0, 135.0, 165.0]
    assert len({c.seed for c in cfgs}) == 6
    with pytest.raises(InputError, match="satellites"):
        ErosRunConfig(satellites=3)  # perfect navigation has no covariance to fuse
    with pytest.raises(InputError, match="satellites"):
        ErosRunConfig(satellites=4, navigation="ukf")


def test_fusion_overwrites_every_filter_mean_and_leaves_the_covariances():
    from proxops.scenarios.eros.mission import _fuse

    cfgs = satellite_configs(ErosRunConfig(satellites=3, navigation="ukf", days=0.01))
    loops = []
    for c in cfgs:
        lp, y = build_loop(c)
        t = 0.0
        for _ in range(3):  # three orbit-filter updates each (no MPC needed here)
            for j in range(10):
                y = lp.truth.step(t, y, t + 3.6, np.zeros(3), np.zeros(3))
                t += 3.6
                lp.nav.update(t, y, np.zeros(3), np.zeros(3), orbit=j == 9)
        loops.append(lp)
    navs = [lp.nav for lp in loops]
    means = np.array([n.orb.x[6:] for n in navs])
    P = [n.orb.P.copy() for n in navs]
    sd = np.array([np.sqrt(np.diag(p)[6:]) for p in P])
    assert np.ptp(means, axis=0).max() > 0  # the satellites disagree before the fusion
    expected = np.empty(means.shape[1])
    for k in range(means.shape[1]):  # (6.56)-(6.57), one coefficient at a time
        w = [1.0 / sd[i, k] ** 2 for i in range(3)]
        expected[k] = sum(w[i] * means[i, k] for i in range(3)) / sum(w)
    fused = _fuse(navs)
    np.testing.assert_allclose(fused, expected, rtol=1e-12)
    for n, p in zip(navs, P):
        np.testing.assert_array_equal(n.orb.x[6:], fused)
        np.testing.assert_array_equal(n.orb.P, p)
        C, _S, deg = n.orbit_gravity()  # what the learning guidance then uses
        # the navigation default's degree 6 (session 13): the fusion takes all 45 coefficients
        assert deg == 6 and means.shape[1] == 45
        assert C[2, 0] == fused[n.coefficient_names.index("C20")]
        assert C[6, 3] == fused[n.coefficient_names.index("C63")]


def test_short_closed_loop_with_both_ukfs_writes_the_gravity_indexes(tmp_path):
    cfg = ErosRunConfig(inclination_deg=90.0, days=0.0125, navigation="ukf", seed=3)
    _, s = run_eros(cfg, tmp_path / "run", quiet=True)  # 3 orbit-MPC periods
    assert s["error"] is None
    assert s["orbit_qp_failures"] == 0 and s["attitude_qp_failures"] == 0
    assert (tmp_path / "run" / "gravity.parquet").exists()
    assert (tmp_path / "run" / "figures" / "fig6_gravity_errors.png").exists()
    g = s["gravity"]
    assert set(g["final_error_pct"]) == {"C20", "C22", "S22", "C31", "C33", "S31", "S33",
                                         "C40", "C42", "C44", "S42", "S44"}
    # the filter starts with zero coefficients (|δ| = 100%); 18 min of landmarks move C20, the
    # best observed one, well into the band (measured 32% here, 34% at 72 min; the thesis's
    # single satellites reach 20% after 1.9-6.4 h)
    assert g["final_error_pct"]["C20"] < 60.0
    assert s["gravity"]["convergence_time_h"]["C20"] is None  # too early to converge
    assert s["dR_max_m"] < 100.0
    # the navigation position error (issue 13's Table 6.9 metrics) in the series and summary,
    # recomputed here from the series against the truth's own radius error
    from proxops.sim.results import RunFolder

    ts = RunFolder(tmp_path / "run").read_timeseries()
    e = ts["nav_pos_err_rtn"]
    assert e.shape == (len(ts["t"]), 3)
    assert s["position_error_mean_m"] == pytest.approx(np.linalg.norm(e, axis=1).mean())
    assert s["position_error_max_m"] == pytest.approx(np.linalg.norm(e, axis=1).max())
    assert s["radial_error_mean_m"] == pytest.approx(np.abs(e[:, 0]).mean())
    assert s["position_error_mean_last2d_m"] == s["position_error_mean_m"]  # < 2 days
    assert 0.1 < s["position_error_mean_m"] < 40.0  # starts at a 20 m (1-sigma/axis) error
    # the attitude filter's error (Table 6.10), recomputed from the series, per B axis
    a = np.degrees(np.abs(ts["nav_att_err"]))
    assert a.shape == (len(ts["t"]), 3)
    assert s["nav_attitude_error_max_deg"] == pytest.approx(a.max())
    assert s["nav_attitude_error_mean_deg"] == pytest.approx(
        {"yaw": a[:, 0].mean(), "pitch": a[:, 1].mean(), "roll": a[:, 2].mean()})
    assert s["nav_attitude_error_axis_max_deg"]["roll"] == pytest.approx(a[:, 2].max())
    # the filter starts 0.01 deg off and tracks to well below the thesis's 0.2 deg
    assert 1e-5 < s["nav_attitude_error_max_deg"] < 0.05
    on_disk = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert on_disk["gravity"]["final_error_pct"]["C20"] == pytest.approx(
        g["final_error_pct"]["C20"])


def test_constellation_run_logs_the_fusion_inputs_that_give_the_fused_series(tmp_path):
    """3 satellites, 3 orbit-MPC periods: ``fusion_inputs.parquet`` holds every satellite's
    pre-fusion means and 1-sigma; the inverse-variance mean of them, computed here, is the
    fused series in ``gravity.parquet``, and the summary's per-satellite signed errors and
    weights give the fused final error."""
    import pyarrow.parquet as pq

    cfg = ErosRunConfig(inclination_deg=90.0, days=0.0125, navigation="ukf", satellites=3)
    _, s = run_eros(cfg, tmp_path / "run", quiet=True)
    assert s["error"] is None
    fi = pq.read_table(tmp_path / "run" / "fusion_inputs.parquet").to_pydict()
    grav = pq.read_table(tmp_path / "run" / "gravity.parquet").to_pydict()
    names = [k for k in grav if k != "t_s"]
    n_f = len(grav["t_s"])
    assert n_f == 4  # t = 0, 360, 720 s and once more at t_f
    assert len(fi["t_s"]) == 3 * n_f and fi["satellite"][:6] == [0, 1, 2, 0, 1, 2]
    np.testing.assert_allclose(fi["t_s"][::3], grav["t_s"], rtol=0, atol=1e-9)
    for name in names:
        m = np.array(fi[name]).reshape(n_f, 3)
        sd = np.array(fi[f"{name}_sigma"]).reshape(n_f, 3)
        fused = [sum(m[j, i] / sd[j, i] ** 2 for i in range(3))
                 / sum(1.0 / sd[j, i] ** 2 for i in range(3)) for j in range(n_f)]
        np.testing.assert_allclose(grav[name], fused, rtol=1e-12, atol=1e-300)
        assert np.ptp(m[0]) == 0.0  # one common prior before the first fusion
        assert np.ptp(m[-1]) > 0.0  # then each filter's own update from the fused mean
    f = s["fusion_inputs"]
    for name in ("C20", "C22", "S22", "C31"):
        w, e = np.array(f["weight"][name]), np.array(f["signed_error_pct"][name])
        assert w.sum() == pytest.approx(1.0) and np.all(w > 0)
        assert np.all(np.array(f["sigma_pct"][name]) > 0)
        assert abs(w @ e) == pytest.approx(s["gravity"]["final_error_pct"][name], rel=1e-9)
        # signed as the estimate minus the truth (the truth's sign does not flip it): the
        # differences between satellites follow their means at t_f in sign and in scale
        m = np.array(fi[name]).reshape(n_f, 3)[-1]
        de, dm = np.diff(e), np.diff(m)
        np.testing.assert_array_equal(np.sign(de), np.sign(dm))
        np.testing.assert_allclose(dm / de, dm[0] / de[0], rtol=1e-9)
