"""IBS deorbit mission in closed loop: short runs asserting the mission's real properties."""

import math

import numpy as np
import pytest

from proxops import InputError
from proxops.astro.constants import MU_EARTH, R_EARTH
from proxops.ibs import full_impact_force
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.scenarios.ibs_deorbit.run import REQUIRED_SUMMARY_KEYS, resume_mission, run_mission

N_STEPS = 156  # about three orbits of 102 min at T_c = 120 s


@pytest.fixture(scope="module")
def quick():
    return load_scenario(preset="quick")


@pytest.fixture(scope="module")
def mission(quick):
    m = IbsMission(quick)
    for _ in range(N_STEPS):
        m.step()
    return m


def test_stays_in_the_state_polytope(mission):
    c = mission.counters
    assert c.steps == N_STEPS
    assert c.outside_x == 0 and mission.recorder["in_x"].all()
    assert c.qp_fallbacks == 0
    # full impact at every control instant: the beam force is the full-impact force
    f_full = full_impact_force(mission.params.beam_parameters())
    assert np.allclose(mission.recorder["beam_force"], f_full, rtol=1e-9)


def test_fuel_equals_mass_flow_integral(mission):
    s = mission.summary(0.0)
    assert s["fuel_kg"]["total"] == pytest.approx(mission.params.m_c0 - mission.y[19],
                                                  rel=1e-9)
    # the ion part is the eq. (15) flow integrated over the intervals
    p = mission.params
    ts = mission.recorder
    ion = np.sum((p.f_itt + ts["f_ict"]) / (9.80665 * p.isp_ib)) * p.t_c
    assert s["fuel_kg"]["ion"] == pytest.approx(ion, rel=1e-12)
    cg = p.f_cg / (9.80665 * p.isp_cg)
    assert s["fuel_kg"]["cg_radial"] == pytest.approx(cg * ts["on_time_x"].sum(), rel=1e-12)
    assert s["fuel_kg"]["cg_out_of_plane"] == pytest.approx(cg * ts["on_time_z"].sum(),
                                                            rel=1e-12)


def test_altitude_decreases_at_the_beam_rate(mission):
    # low-thrust spiral: da/dt = 2 a^(3/2) F / (m_T sqrt(mu)) (drag ~1e-4 of it at 840 km)
    ts = mission.recorder
    k = mission._orbit_samples
    a1 = R_EARTH + 1e3 * ts["mean_altitude_km"][k]
    a2 = R_EARTH + 1e3 * ts["mean_altitude_km"][2 * k]
    dt = k * mission.params.t_c
    f = full_impact_force(mission.params.beam_parameters())
    expected = 2.0 * a1**1.5 * f / (mission.params.m_t * np.sqrt(MU_EARTH))
    assert (a1 - a2) / dt == pytest.approx(expected, rel=0.012)  # measured agreement 0.7 %


def test_checkpoint_and_resume_identical(quick, tmp_path):
    n = 60
    a = IbsMission(quick)
    for _ in range(n // 2):
        a.step()
    path = a.save(tmp_path / "m.ckpt")
    for _ in range(n - n // 2):
        a.step()
    b = IbsMission.load(path, quick)
    for _ in range(n - n // 2):
        b.step()
    assert np.array_equal(a.y, b.y)
    ra, rb = a.recorder.as_dict(), b.recorder.as_dict()
    assert ra.keys() == rb.keys()
    for key in set(ra) - {"qp_s"}:  # everything but the measured solve times
        assert np.array_equal(ra[key], rb[key], equal_nan=True), key
    # a checkpoint of another configuration is refused
    other = quick.replace_simulation(seed=quick.simulation.seed + 1)
    with pytest.raises(InputError, match="different scenario"):
        IbsMission.load(path, other)


def test_resume_across_a_retune_is_identical(quick, tmp_path):
    """A re-tune (a new synthesis) after a resume gives the uninterrupted run's results."""
    ref = IbsMission(quick)
    for _ in range(500):
        ref.step()
    alt = np.asarray(ref.recorder["mean_altitude_km"])
    threshold = float(alt[450])
    assert alt[:300].min() > threshold  # the re-tune comes after the checkpoint at step 300
    sc = load_scenario(preset="quick",
                       overrides={"parameters": {"retune_altitudes_km": [threshold]}})
    a = IbsMission(sc)
    for _ in range(300):
        a.step()
    path = a.save(tmp_path / "m.ckpt")
    for _ in range(200):
        a.step()
    b = IbsMission.load(path, sc)
    for _ in range(200):
        b.step()
    assert len(a.counters.retunes) == len(b.counters.retunes) == 2
    assert a.tuning.index == b.tuning.index == 1
    assert np.array_equal(a.y, b.y)
    for key in ("x", "u", "on_time_x", "on_time_z", "f_ict"):
        assert np.array_equal(a.recorder[key], b.recorder[key]), key


def test_run_folder_and_resume(quick, tmp_path):
    sc = quick.replace_simulation(max_days=0.04, checkpoint_days=0.02)
    folder, summary = run_mission(sc, tmp_path / "run", quiet=True)
    for key in REQUIRED_SUMMARY_KEYS:
        assert key in summary
    for name in ("config.toml", "summary.json", "timeseries.parquet", "report.html"):
        assert (folder.path / name).exists(), name
    assert len(list(folder.figures_dir.glob("*.png"))) == 5
    ts = folder.read_timeseries()
    assert len(ts["t_days"]) == summary["control_instants"] == 29
    # extend the finished run by resuming from its checkpoint
    folder2, s2 = resume_mission(tmp_path / "run", quiet=True, max_days=0.06)
    assert s2["control_instants"] == 44
    assert len(folder2.read_timeseries()["t_days"]) == 44
    with pytest.raises(InputError, match=r"already holds results.*--resume.*--overwrite"):
        run_mission(sc, tmp_path / "run", quiet=True)


@pytest.mark.parametrize("overrides, field", [
    ({"parameters": {"m_t": -9000.0}}, "parameters.m_t"),
    ({"parameters": {"t_c": 0.0}}, "parameters.t_c"),
    ({"parameters": {"lambda_t": 1.5}}, "parameters.lambda_t"),
    ({"parameters": {"warp_drive": 1}}, "parameters.warp_drive"),
    ({"parameters": {"atmosphere": 3}}, "parameters.atmosphere"),
    ({"simulation": {"max_days": -1.0}}, "simulation.max_days"),
    ({"simulation": {"qp_backend": "gurobi"}}, "simulation.qp_backend"),
    ({"simulation": {"seed": 1.5}}, "simulation.seed"),
    ({"orbit": {}}, "orbit"),
    ({"parameters": {"out_of_plane_dead_band_s": -1.0}}, "parameters.out_of_plane_dead_band_s"),
    ({"parameters": {"radial_dead_band_s": 120.0}}, "parameters.radial_dead_band_s"),
    ({"parameters": {"w_drag_axes": "diagonal"}}, "parameters.w_drag_axes"),
    ({"parameters": {"drag_feedforward_gain": 2.0}}, "parameters.drag_feedforward_gain"),
])
def test_scenario_errors(overrides, field):
    with pytest.raises(InputError) as err:
        load_scenario(preset="quick", overrides=overrides)
    assert err.value.field == field


def test_scenario_file_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[parameters]\nm_c0 = 'heavy'\n")
    with pytest.raises(InputError, match=r"parameters\.m_c0"):
        load_scenario(bad)
    bad.write_text("[parameters\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_scenario(bad)
    with pytest.raises(InputError, match="file not found"):
        load_scenario(tmp_path / "missing.toml")
    with pytest.raises(InputError, match="preset"):
        load_scenario(preset="apollo")
    good = tmp_path / "good.toml"
    good.write_text("[parameters]\nm_t = 8000.0\n[simulation]\nseed = 7\n")
    sc = load_scenario(good, preset="quick")
    assert sc.parameters.m_t == 8000.0 and sc.simulation.seed == 7 and sc.name == "good"


def test_detumbling_loop_damps_the_target():
    """The beam-torque outer loop (not in the paper) damps a tumbling target.

    Noise-free sensing and beam (the loop's effect alone): from 1 deg/s the target's angular
    momentum falls by an order of magnitude in 1.5 days, and stays put without the loop.
    """
    over = {"detumble_max_offset": 0.05, "sensor_model": "none", "beam_noise_fraction": 1e-6,
            "omega_t0_deg": [0.3, 0.0, 1.0]}
    runs = {}
    for k in (0.0, 3.5e-4):
        m = IbsMission(load_scenario(preset="quick", overrides={
            "parameters": {**over, "detumble_gain": k}}))
        h0 = np.linalg.norm(m.target_momentum_clvlh())
        if k > 0:  # the reference follows the torque law M = F (x_z, 0, -x_x)
            h, x_r = m.target_momentum_clvlh(), m.detumble_reference()
            assert x_r[0] == pytest.approx(np.clip(k * h[2], -0.05, 0.05))
            assert x_r[2] == pytest.approx(np.clip(-k * h[0], -0.05, 0.05))
        for _ in range(1080):  # 1.5 days
            m.step()
        assert m.counters.outside_x == 0 and m.counters.qp_fallbacks == 0
        runs[k] = np.linalg.norm(m.target_momentum_clvlh()) / h0
    assert runs[0.0] > 0.9
    assert runs[3.5e-4] < 0.2


def test_one_step_mismatch_inside_W_and_navigation_error_bounded(mission):
    """W covers what the controller sees: w_hat = x_c+ - (A x_c + B u), recomputed here from
    the recorded states and commands (one tuning over these steps), and the Kalman error
    stays inside its guaranteed bound."""
    assert mission.params.navigation == "kalman"
    ts = mission.recorder
    tun = mission.tuning
    assert set(ts["tuning"]) == {tun.index}
    A, B = tun.design.model.A, tun.design.model.B
    xc, x, u = ts["x_ctrl"], ts["x"], ts["u"]
    w_hat = xc[1:] - (xc[:-1] @ A.T + u[:-1] @ B.T)
    usage = np.abs(w_hat).max(axis=0) / tun.disturbances.W.radius
    assert np.all(usage <= 1.0)
    np.testing.assert_allclose(usage, mission.counters.w_usage_max, rtol=1e-12)
    err = np.abs(xc - x).max(axis=0)
    assert np.all(err <= tun.disturbances.navigation.e_sup)
    # the filter does filter: the estimate's velocity error is below the raw lidar noise
    raw = np.abs(ts["x_meas"] - x).max(axis=0)
    assert np.all(np.std(xc - x, axis=0)[3:] < np.std(ts["x_meas"] - x, axis=0)[3:])
    assert raw[3:].max() <= 0.05 + 1e-12
    s = mission.summary(0.0)
    assert s["w_margin_min"] == pytest.approx(1.0 - usage.max())


def test_thrusters_respect_their_dead_bands():
    """No pulse shorter than the thruster's threshold is fired (the no-fire threshold, or the
    dead band when larger, issue 10), and the skipped commands stay inside W."""
    m = IbsMission(load_scenario(preset="quick", overrides={"parameters": {
        "radial_dead_band_s": 0.5, "out_of_plane_dead_band_s": 1.0}}))
    for _ in range(120):
        m.step()
    tun = m.tuning
    t_x, t_z = (max(tun.no_fire_s, t) for t in tun.disturbances.thruster_on_times_s)
    assert (t_x, t_z) == (0.5, 1.0)
    ts = m.recorder
    for on, thr in ((ts["on_time_x"], t_x), (ts["on_time_z"], t_z)):
        on = np.asarray(on)
        assert np.all((on == 0.0) | (on >= thr - 1e-12))
    assert np.count_nonzero(ts["on_time_x"]) == m.counters.firings[0] > 0
    assert np.count_nonzero(ts["on_time_z"]) == m.counters.firings[1]
    # commands the dead bands skipped: below the threshold but above the no-fire one
    u_thr = np.abs(np.asarray(ts["u"])) / (tun.u_max_cg * 3600.0) * m.params.t_c
    assert np.any((u_thr[:, 0] > tun.no_fire_s) & (u_thr[:, 0] < t_x))
    assert np.all(m.counters.w_usage_max <= 1.0) and m.counters.outside_x == 0


def test_drag_feedforward_removes_the_drag_offsets():
    """Offset-free along-track control (issue 10): at 400 km the differential drag holds the
    chaser off its station under the MPC's proportional action; the feed-forward of the
    integrated along-track mismatch removes most of that offset, inside X and W."""
    r = R_EARTH + 400e3
    v = math.sqrt(MU_EARTH / r)
    inc = math.radians(71.0)
    orbit = {"r_t0_eci": [r, 0.0, 0.0], "v_t0_eci": [0.0, v * math.cos(inc), v * math.sin(inc)],
             "sensor_model": "none", "beam_noise_fraction": 1e-6}
    off = {}
    for g in (0.0, 0.01):
        m = IbsMission(load_scenario(preset="quick", overrides={"parameters": {
            **orbit, "drag_feedforward_gain": g}}))
        for _ in range(400):
            m.step()
        x = np.asarray(m.recorder["x"])[200:]
        off[g] = np.abs(x[:, :2].mean(axis=0))
        assert m.counters.outside_x == 0 and np.all(m.counters.w_usage_max <= 1.0)
        if g > 0:
            d = m.summary(0.0)["drag_feedforward_m_per_s2"]
            assert 0.0 < abs(d) < m._drag_lim / 3600.0
    print(f"mean |offset| (x, y) [cm], no feed-forward {100 * off[0.0]}, with {100 * off[0.01]}")
    assert off[0.0][1] > 0.01  # the drag offset exists (> 1 cm along-track)
    assert np.all(off[0.01] < 0.3 * off[0.0])


def test_feedforward_disturbance_in_the_navigation_filter():
    """Session 4: with the lidar the navigation filter's gain is small; a filter whose
    prediction has the feed-forward's -d but not the drag it cancels makes the state the MPC
    sees carry -d as a constant disturbance, which the MPC's proportional action answers with
    a station offset of the truth. With the estimated disturbance in the filter's time update
    (the default) the truth's mean offsets shrink (400 km, lidar and beam noise, seed 1,
    means over the second half of 500 steps)."""
    r = R_EARTH + 400e3
    v = math.sqrt(MU_EARTH / r)
    inc = math.radians(71.0)
    orbit = {"r_t0_eci": [r, 0.0, 0.0], "v_t0_eci": [0.0, v * math.cos(inc), v * math.sin(inc)],
             "drag_feedforward_gain": 0.01}
    res = {}
    for in_nav in (False, True):
        m = IbsMission(load_scenario(preset="quick", overrides={"parameters": {
            **orbit, "drag_feedforward_in_navigation": in_nav}}))
        for _ in range(500):
            m.step()
        x = np.asarray(m.recorder["x"])[250:]
        xc = np.asarray(m.recorder["x_ctrl"])[250:]
        res[in_nav] = (np.abs(x[:, :2].mean(axis=0)), np.abs((xc - x).mean(axis=0)))
        assert m.counters.outside_x == 0 and np.all(m.counters.w_usage_max <= 1.0)
        assert np.all(m.counters.nav_error_usage_max <= 1.0)
    print(f"mean |offset| (x, y) [cm], mean |estimate error| [cm, cm/min]: without "
          f"{100 * res[False][0]}, {100 * res[False][1]}; with {100 * res[True][0]}, "
          f"{100 * res[True][1]}")
    assert np.all(res[False][0] > 0.01)  # without: > 1 cm radial and along-track
    assert np.all(res[True][0] < 0.3 * res[False][0])


def test_pulse_edges_closer_than_a_microsecond_are_merged():
    """Regression (ibs-mc case 2, day 108): two pulses whose edges fall 1.4e-8 s apart made a
    piece the truth integrator cannot step at t ~ 9.3e6 s (step-size underflow)."""
    m = IbsMission(load_scenario(preset="quick"))
    m.t = 9344640.0
    real = m.tuning.mpc.step
    u_max = m.params.f_cg / float(m.y[19]) * 3600.0  # m/min^2
    widths = (0.045, 0.045 + 2.8e-8)  # s, both above the no-fire threshold

    def step(x):
        _, info = real(x)
        return np.array([widths[0], 0.0, widths[1]]) / m.params.t_c * u_max, info

    m.tuning.mpc.step = step
    m.step()  # raised TruthPropagationError before the merge
    assert m.counters.firings.tolist() == [1, 1]
    assert np.all(np.isfinite(m.y))
