"""NRHO scenario: closed loop, results folder, CLI, campaigns and the example (short horizons)."""

import json
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

from proxops.scenarios.nrho import load_scenario, simulate

SHORT = {"controller": {"n_intervals": 8}}


def test_closed_loop_linear_no_mishaps_reaches_target():
    # no mismatch, no mishaps: the open-loop plan is exact and the MPC keeps it
    sc = load_scenario(overrides={**SHORT, "mishaps": {"enabled": False},
                                  "simulation": {"linear_truth": True}})
    r = simulate(sc, "nominal", 1)
    assert r.metrics["terminal_position_error_m"] < 1e-3
    assert r.metrics["qp_infeasible"] == 0
    assert r.metrics["los_min_margin_m"] > -1e-6


def test_robust_and_nominal_with_mishaps_are_reproducible():
    sc = load_scenario(overrides=SHORT)
    a = simulate(sc, "robust", 5)
    b = simulate(sc, "robust", 5)
    assert np.array_equal(a.dv_cmd, b.dv_cmd)
    n = simulate(sc, "nominal", 5)
    # common random numbers: the same additive bias for both controllers
    assert a.metrics["additive_bias_l1_m_s"] == n.metrics["additive_bias_l1_m_s"]
    # the robust controller estimates a non-zero disturbance, the nominal none
    assert a.metrics["disturbance_velocity_mean_m_s"] > 1e-5
    assert n.metrics["disturbance_velocity_mean_m_s"] == 0.0


def test_cli_run_orbit_and_errors(tmp_path, capsys):
    from proxops.cli import main

    assert main(["orbit", "nrho", "--resonance", "4:1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("state0", "period_days", "stability_index", "perilune_altitude_km",
              "apolune_altitude_km"):
        assert k in d
    assert main(["orbit", "nrho", "--period-days", "12"]) == 2
    assert "period_days = 12.0" in capsys.readouterr().err
    # a resonance outside the family names itself and the period it gives
    assert main(["orbit", "nrho", "--resonance", "1:1"]) == 2
    assert "--resonance = '1:1': gives the period 29.5 d: no orbit" in capsys.readouterr().err
    # a scenario file's period outside the family: refused at load, no folder written
    bad = tmp_path / "bad_period.toml"
    bad.write_text("[orbit]\nperiod_days = 12.0\n")
    assert main(["run", "nrho", "--config", str(bad), "--out", str(tmp_path / "nofolder"),
                 "--quiet"]) == 2
    assert "orbit.period_days = 12.0" in capsys.readouterr().err
    assert not (tmp_path / "nofolder").exists()
    cfg = tmp_path / "short.toml"
    cfg.write_text("[controller]\nn_intervals = 6\n")
    out = tmp_path / "run"
    assert main(["run", "nrho", "--config", str(cfg), "--controller", "nominal", "--seed", "2",
                 "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    for k in ("los_satisfied", "los_violations", "dv_l1_m_s", "terminal_position_error_m",
              "qp_infeasible", "qp_solve_median_s", "stm_s"):
        assert k in s
    assert (out / "timeseries.parquet").exists() and (out / "report.html").exists()
    assert len(list((out / "figures").glob("*.png"))) == 4
    with pytest.raises(SystemExit):  # argparse: invalid choice
        main(["run", "nrho", "--controller", "bogus", "--out", str(out)])
    # the run-folder rule: the same folder again is refused before any work
    assert main(["run", "nrho", "--config", str(cfg), "--out", str(out), "--quiet"]) == 2


def test_mc_and_location_campaigns(tmp_path):
    from proxops.scenarios.nrho.sweep import run_location_study, run_mc

    sc = load_scenario(overrides={"controller": {"n_intervals": 6}})
    _records, summary = run_mc(sc, tmp_path / "mc", runs=2, workers=1, progress=False)
    assert summary["failed"] == 0 and summary["robust"]["los_satisfied_ci95_pct"][1] <= 100
    assert (tmp_path / "mc" / "figures" / "fig4_10_mc.png").exists()
    assert (tmp_path / "mc" / "figures" / "fig4_09_mc_nominal_xz.png").exists()
    # the node trace kept per run is the truth at t_0..t_N plus the post-braking point
    xn = np.asarray(_records[0]["result"]["nominal"]["x_nodes_m"])
    assert xn.shape == (6 + 2, 3) and np.allclose(xn[0], sc.x0[:3])
    # the 30 s trace: 6 x 18 + 1 samples and the post-braking one, through the same nodes
    xt = np.asarray(_records[0]["result"]["nominal"]["x_trace_m"])
    assert xt.shape == (6 * 18 + 2, 3)
    assert np.allclose(xt[:-1:18], xn[:-1], atol=6e-3) and np.allclose(xt[-1], xn[-1],
                                                                        atol=6e-3)
    cs = load_scenario(preset="continuous", overrides={"controller": {"n_intervals": 3}})
    recs, csum = run_mc(cs, tmp_path / "mcc", runs=2, workers=1, progress=False)
    eff = [np.mean([r["result"][c]["control_effort_um2_s4"] for r in recs])
           for c in ("robust", "nominal")]
    assert csum["effort_ratio_robust_over_nominal"] == pytest.approx(eff[0] / eff[1])
    assert "dv_ratio_robust_over_nominal" not in csum  # no impulses
    # the ratio's paired-bootstrap interval over the same pairs (the interval itself is
    # checked against an exact enumeration in test_ratio_bootstrap_interval_...)
    from proxops.scenarios.nrho.sweep import ratio_bootstrap_interval
    per = [np.array([r["result"][c]["control_effort_um2_s4"] for r in recs])
           for c in ("robust", "nominal")]
    assert csum["effort_ratio_ci95_bootstrap"] == pytest.approx(list(
        ratio_bootstrap_interval(*per)))
    assert (tmp_path / "mcc" / "figures" / "fig4_16_mc.png").exists()
    assert (tmp_path / "mcc" / "figures" / "fig4_15_mc_nominal_xz.png").exists()
    loc = load_scenario(overrides={"controller": {"n_intervals": 6},
                                   "simulation": {"linear_truth": True},
                                   "mishaps": {"enabled": False}})
    _, s = run_location_study(loc, tmp_path / "loc", cases=4, workers=1, progress=False)
    assert s["solved"] == 4 and s["ratio_l2_perilune_over_apolune"] > 1.0


def test_ratio_bootstrap_interval_against_the_exact_bootstrap_distribution():
    """The Monte Carlo paired bootstrap of mean(a) / mean(b) against the exact bootstrap
    distribution: all 6^6 index tuples enumerated (each of probability 6^-6). The returned
    2.5 / 97.5 % points must be quantiles of that distribution (up to the resampling error of
    20000 draws), and pairing must matter: a and b strongly correlated (b = 2 a + small), so
    an unpaired bootstrap would give a far wider interval."""
    import itertools

    from proxops.scenarios.nrho.sweep import ratio_bootstrap_interval

    a = np.array([1.0, 3.0, 10.0, 0.5, 7.0, 2.0])
    b = 2.0 * a + np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2])
    idx = np.array(list(itertools.product(range(6), repeat=6)))
    r = a[idx].sum(axis=1) / b[idx].sum(axis=1)  # exact bootstrap ratios, equally likely
    lo, hi = ratio_bootstrap_interval(a, b, n_boot=20000)
    tol = 0.006  # ~3 sigma of a proportion at 2.5 % over 20000 draws
    for q, p in ((lo, 0.025), (hi, 0.975)):
        assert np.mean(r < q) <= p + tol and np.mean(r <= q) >= p - tol
    # unpaired reference: a and b resampled independently -> a much wider 95 % range
    rng = np.random.default_rng(1)
    ru = a[rng.integers(0, 6, (20000, 6))].sum(1) / b[rng.integers(0, 6, (20000, 6))].sum(1)
    assert hi - lo < 0.2 * np.subtract(*np.quantile(ru, [0.975, 0.025]))
    assert lo < a.mean() / b.mean() < hi
    # reproducible, and nan when it cannot be formed
    assert ratio_bootstrap_interval(a, b, n_boot=20000) == (lo, hi)
    assert all(np.isnan(ratio_bootstrap_interval(a[:1], b[:1])))
    assert all(np.isnan(ratio_bootstrap_interval(a, np.zeros(6))))


def test_example_runs_short(monkeypatch):
    path = Path(__file__).resolve().parents[1] / "examples" / "nrho_rendezvous.py"
    monkeypatch.setattr(sys, "argv", [str(path), "6"])
    ns = runpy.run_path(str(path), run_name="not_main")
    out = ns["main"](6, 3)
    assert set(out) == {"robust", "nominal"}


@pytest.mark.parametrize("bad,field", [({"orbit": {"resonance": "x"}}, "orbit.resonance"),
                                       ({"controller": {"tightening": "nope"}}, "tightening"),
                                       ({"truth": {"elliptic": 1}}, "elliptic"),
                                       ({"orbit": {"lvlh_j_axis": "up"}}, "orbit.lvlh_j_axis"),
                                       ({"controller": {"horizon_end": "x"}}, "horizon_end"),
                                       ({"controller": {"tightening_end": 1}}, "tightening_end"),
                                       ({"controller": {"warm_start": "hot"}}, "warm_start"),
                                       ({"controller": {"warm_start_mirror": 1}},
                                        r"controller\.warm_start_mirror"),
                                       ({"controller": {"infeasible_action": "retry"}},
                                        "infeasible_action"),
                                       ({"controller": {"infeasible_action":
                                                        "least-violation"}},
                                        r"controller\.infeasible_action.*continuous only"),
                                       ({"orbit": {"period_days": 12.0}},
                                        r"orbit\.period_days = 12\.0: no orbit of the southern"),
                                       ({"orbit": {"resonance": "1:1"}},
                                        r"orbit\.resonance = '1:1': gives the period 29\.5 d: "
                                        r"no orbit"),
                                       ({"controller": {"prior_mean": [0.0] * 5}},
                                        r"controller\.prior_mean = .*list of 6 numbers"),
                                       ({"controller": {"prior_sigma": [0.1] * 5 + [-1e-4]}},
                                        r"controller\.prior_sigma = .*>= 0"),
                                       ({"controller": {"prior_weight": -1.0}},
                                        r"controller\.prior_weight = -1\.0")])
def test_bad_scenarios(bad, field):
    from proxops.validation import InputError

    with pytest.raises(InputError, match=field):
        load_scenario(overrides=bad)


def test_continuous_plan_matches_truth_and_keeps_continuity():
    # the (4.37) integrals against the nonlinear truth driven by the planned B-spline
    from proxops.scenarios.nrho.mission import model
    from proxops.sim.truth.nrho import NrhoTruth

    sc = load_scenario(preset="continuous", overrides={"controller": {"n_intervals": 4},
                                                       "mishaps": {"enabled": False}})
    m = model(sc)
    mpc = m.mpc
    plan = mpc.plan(0, sc.x0)
    assert plan.ok
    truth = NrhoTruth()
    y = truth.initial_state(m.table.target_nd[0], sc.x0)
    n = 540
    for i in range(n):  # 1 s piecewise-constant steps over the first interval
        u = mpc.accel(plan.control, i + 0.5)[0]
        y = truth.propagate(float(i), y, float(i + 1), u)
    x_truth = truth.relative_lvlh(y)
    x_pred = mpc.predict_next_node(0, sc.x0, plan.control)
    assert np.allclose(x_truth[:3], x_pred[:3], atol=2e-3)  # mm over 9 min
    assert np.all(np.abs(mpc.accel(plan.control, np.linspace(0, 540, 50))) <= 1e-4 * (1 + 1e-6))
    # u, u', u'' vanish at t0 (notes 5.4)
    for nu in range(3):
        assert np.allclose(mpc.accel(plan.control, 0.0, nu), 0.0, atol=1e-15)
    # the next plan continues u, u', u'' of this one at t_1
    u_state = np.vstack([mpc.accel(plan.control, 540.0, nu)[0] for nu in range(3)])
    nxt = mpc.plan(1, x_pred, None, None, u_state)
    assert nxt.ok
    for nu in range(3):
        assert np.allclose(mpc.accel(nxt.control, 0.0, nu)[0], u_state[nu],
                           atol=1e-9 * 10.0 ** (-2 * nu))
    # the same program (robust, with a tightening that binds: without the covariance the
    # solution moves by ~100 %) through cvxpy + Clarabel
    from proxops.bench.nrho import _cvxpy_step

    cov = np.diag([1.0, 1.0, 1.0, 4e-5, 4e-5, 4e-5])
    mean = np.array([0.0, 0.0, 0.0, 1e-4, -1e-4, 0.0])
    rob = mpc.plan(1, x_pred, mean, cov, u_state)
    z = _cvxpy_step(mpc.qp_data(1, x_pred, mean, cov, u_state))
    assert rob.ok and z is not None
    assert np.max(np.abs(z * 1e-6 - rob.control.ravel())) < 1e-3 * np.max(np.abs(rob.control))
    loose = mpc.plan(1, x_pred, mean, None, u_state)
    assert np.max(np.abs(loose.control - rob.control)) > 0.1 * np.max(np.abs(rob.control))


def test_cli_run_continuous(tmp_path):
    from proxops.cli import main

    cfg = tmp_path / "c.toml"
    cfg.write_text("[controller]\nn_intervals = 3\n")
    out = tmp_path / "runc"
    assert main(["run", "nrho", "--actuation", "continuous", "--config", str(cfg),
                 "--controller", "robust", "--seed", "1", "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["actuation"] == "continuous" and "control_effort_um2_s4" in s
    assert (out / "figures" / "fig4_13_acceleration.png").exists()


def test_continuous_replayed_plan_prediction():
    # (4.48) for a plan replayed after an infeasible QP: predicting interval k' + j from the
    # state at t_{k'+j} with the plan of step k' at local time j dt must equal the plan's own
    # prediction of step k' (the (4.37) blocks, a different code path), by linearity
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(preset="continuous", overrides={"controller": {"n_intervals": 5},
                                                       "mishaps": {"enabled": False}})
    mpc = model(sc).mpc
    plan = mpc.plan(0, sc.x0)
    assert plan.ok
    nl, dt = sc.controller.n_los, sc.controller.dt_s
    d = mpc.step_data(0)
    z = plan.control.ravel() * 1e6
    for j in (1, 2, 3):
        a, b = j * nl - 1, (j + 1) * nl - 1
        x_j = d.F[a] @ sc.x0 + d.Gz[6 * a:6 * a + 6] @ z
        x_next = d.F[b] @ sc.x0 + d.Gz[6 * b:6 * b + 6] @ z
        got = mpc.predict_next_node(j, x_j, plan.control, j * dt)
        assert np.allclose(got, x_next, rtol=1e-9, atol=1e-9 * np.max(np.abs(x_next)))
        # the plan read from its own start instead (the old behaviour) is far off
        wrong = mpc.predict_next_node(j, x_j, plan.control)
        assert np.max(np.abs(wrong[:3] - x_next[:3])) > 1e-3


@pytest.mark.parametrize("preset,seed", [("impulsive", 1000), ("continuous", 1001)])
def test_los_checked_on_the_fine_grid_without_recording(preset, seed):
    # the Monte Carlo runs with record=False: the LOS cone must still be checked on every
    # los_check_step_s sample, so its metrics equal those of a recorded run
    from proxops.scenarios.nrho.mission import simulate

    # (the full preset: these seeds leave the cone between the 9 min nodes)
    sc = load_scenario(preset=preset)
    n = sc.controller.n_intervals
    full = simulate(sc, "nominal", seed, record=True)
    thin = simulate(sc, "nominal", seed, record=False)
    assert len(thin.t) == n + 1 + (preset == "impulsive") < len(full.t)
    for key in ("los_satisfied", "los_violations", "los_min_margin_m",
                "terminal_position_error_m"):
        assert thin.metrics[key] == full.metrics[key], key
    # independent count on the recorded trace
    m = np.min(sc.cone.margins(full.x[:-1] if preset == "impulsive" else full.x), axis=1)
    assert full.metrics["los_min_margin_m"] == pytest.approx(float(m.min()), abs=0.0)
    assert np.all(np.isin(thin.x_nodes, full.x_nodes))


def test_bench_in_loop_steps_times_every_plan():
    # the in-loop timing sees every plan call of the closed loop (N per run and controller),
    # does not change the runs, and leaves the controller's own method in place afterwards
    from proxops.bench.nrho import in_loop_steps
    from proxops.scenarios.nrho import mission

    ov = {"controller": {"n_intervals": 4}}
    out = in_loop_steps("impulsive", seeds=(1, 2), overrides=ov)
    assert out["robust"]["n"] == 2 * 4 and out["nominal"]["n"] == 2 * 4
    assert 0.0 < out["robust"]["median_s"] <= out["robust"]["max_s"]
    assert out["robust"]["iterations_mean"] >= 1.0
    sc = load_scenario(None, "impulsive", ov)
    assert "plan" not in vars(mission.model(sc).mpc)
    assert out["nominal"]["dv_l1_m_s"] == [mission.simulate(sc, "nominal", s, record=False)
                                           .metrics["dv_l1_m_s"] for s in (1, 2)]


def test_continuous_tightening_and_horizon_end_options():
    # tightening_end / horizon_end = "t_f" (notes 9.7 [AMB]): the LOS rows of the samples after
    # t_N lose their tightening (or the rows altogether), the earlier rows are unchanged, and a
    # shrinking horizon penalizes only the node t_N; checked against the default program's
    # rows and the untightened bounds b - A c computed here
    from proxops.scenarios.nrho.mission import model

    N, k, nl = 4, 2, 2
    base = {"controller": {"n_intervals": N}, "mishaps": {"enabled": False}}
    qp, mp = {}, {}
    cov = np.diag([1.0, 1.0, 1.0, 4e-5, 4e-5, 4e-5])
    x = np.array([300.0, 50.0, -40.0, -0.05, 0.0, 0.01])
    u_state = np.zeros((3, 3))
    for name, ov in {"default": {}, "tight": {"tightening_end": "t_f"},
                     "shrink": {"horizon_end": "t_f"}}.items():
        sc = load_scenario(preset="continuous",
                           overrides={**base, "controller": {"n_intervals": N, **ov}})
        mp[name] = model(sc).mpc
        qp[name] = mp[name].qp_data(k, x, None, cov, u_state)
    m0 = mp["default"]
    n_los_rows = 5 * N * nl
    c = m0.step_data(k).F @ x
    untight = (np.tile(m0.b, N * nl) - (c @ m0.A.T).ravel())
    late = np.repeat(k * nl + np.arange(1, N * nl + 1) > N * nl, 5)
    assert late.sum() == 5 * k * nl and np.any(qp["default"]["upper"][:n_los_rows][late]
                                                < untight[late] - 1.0)  # it binds
    up_t = qp["tight"]["upper"][:n_los_rows]
    assert np.allclose(up_t[late], untight[late], rtol=0, atol=1e-9)
    assert np.array_equal(up_t[~late], qp["default"]["upper"][:n_los_rows][~late])
    up_s = qp["shrink"]["upper"][:n_los_rows]
    assert np.all(np.isinf(up_s[late]))
    assert np.array_equal(up_s[~late], qp["default"]["upper"][:n_los_rows][~late])
    # terminal penalty: default on every node at or after t_N, shrinking on t_N only
    node = np.arange(1, N + 1) * nl - 1
    assert np.array_equal(m0.step_data(k).term_idx, node[k + np.arange(1, N + 1) >= N])
    assert np.array_equal(mp["shrink"].step_data(k).term_idx, [node[N - k - 1]])
    assert mp["shrink"].plan(k, x, None, cov, u_state).ok


def test_dv_candidates_example_bounds():
    """examples/nrho_dv_candidates.py: the LP's L1 minimum is a lower bound of the energy
    plan's L1 sum (that plan is feasible for the LP), dropping the cone can only lower it, the
    terminal equality keeps it away from 0, and the preset's level is the documented one."""
    from example_module import load_example

    m = load_example("nrho_dv_candidates")
    r = m.open_loop({})
    assert 0.2 < r["lp_l1_min_no_los"] <= r["lp_l1_min"] + 1e-9
    assert r["lp_l1_min"] <= r["open_loop_l1"] + 1e-9
    assert r["open_loop_l1"] == pytest.approx(0.4443, abs=5e-4)  # docs/RESULTS.md
    assert r["open_loop_l2"] <= r["open_loop_l1"] + 1e-12


def test_misalignment_draw_per_run_keeps_noise_per_impulse():
    """``mishaps.misalignment_draw``: ``"same"`` is the old stream (per impulse with the
    noise); ``"per-run"`` holds one misalignment while the additive noise stays per impulse;
    the draws are re-done here from the generator's documented order."""
    from proxops.scenarios.nrho.mission import _mishap_draws
    from proxops.validation import InputError

    n = 41
    sc = load_scenario(None, "impulsive")
    m = sc.mishaps

    def expected(km, k):
        rng = np.random.default_rng(7)
        bias = rng.uniform(-m.additive_bias_halfwidth_m_s, m.additive_bias_halfwidth_m_s, 3)
        th = np.radians(np.asarray(m.misalignment_bias_deg)
                        + m.misalignment_sigma_deg * rng.standard_normal((km, 3)))
        rng.standard_normal(k)  # the scale error
        add = bias + m.additive_sigma_m_s * rng.standard_normal((k, 3))
        return np.broadcast_to(th, (n, 3)), np.broadcast_to(add, (n, 3))

    th, _, add, _ = _mishap_draws(sc, np.random.default_rng(7), n)
    e_th, e_add = expected(n, n)
    assert np.array_equal(th, e_th) and np.array_equal(add, e_add)
    sc_run = load_scenario(None, "impulsive", {"mishaps": {"misalignment_draw": "per-run"}})
    th, _, add, _ = _mishap_draws(sc_run, np.random.default_rng(7), n)
    e_th, e_add = expected(1, n)
    assert np.array_equal(th, e_th) and np.array_equal(add, e_add)
    assert np.ptp(th, axis=0).max() == 0.0 and np.ptp(add, axis=0).min() > 0.0
    sc_all = load_scenario(None, "impulsive", {"mishaps": {"per_impulse": False,
                                                           "misalignment_draw": "per-impulse"}})
    th, _, add, _ = _mishap_draws(sc_all, np.random.default_rng(7), n)
    assert np.ptp(th, axis=0).min() > 0.0 and np.ptp(add, axis=0).max() == 0.0
    with pytest.raises(InputError, match="misalignment_draw"):
        load_scenario(None, "impulsive", {"mishaps": {"misalignment_draw": "sometimes"}})


def test_per_step_qp_statuses_counted_in_run_and_campaign(monkeypatch):
    """Every program's outcome is recorded per step: a DAQP flag-4 point that passes the row
    check counts as ``optimal_inexact``, one that fails it as ``rejected_optimal_inexact``
    (and the step as infeasible), a failed hard program at k = 0 before the soft one; the
    counts and the campaign totals are compared with a tally of the injected outcomes."""
    from proxops.control.qp_backends import BackendResult, DaqpBackend
    from proxops.scenarios.nrho.sweep import _mc_summary

    orig = DaqpBackend.solve
    calls: list[str] = []

    def solve(self, f, lower, upper, sense=None):
        res = orig(self, f, lower, upper, sense)
        i = len(calls)
        if i == 0:  # k = 0, hard program: reported infeasible -> the soft one is solved
            res = BackendResult(None, False, "infeasible", res.iterations, res.solve_time)
        elif i == 3:  # a genuine optimum relabelled as DAQP flag 4: passes the row check
            res = BackendResult(res.z, True, "optimal_inexact", res.iterations, res.solve_time)
        elif i == 5:  # flag 4 with a point far outside the rows: rejected by the row check
            res = BackendResult(res.z + 1e4, True, "optimal_inexact", res.iterations,
                                res.solve_time)
        calls.append(res.status)
        return res

    monkeypatch.setattr(DaqpBackend, "solve", solve)
    sc = load_scenario(overrides={"controller": {"n_intervals": 6}})
    r = simulate(sc, "robust", 7, record=False)
    m = r.metrics
    # the tally of the injected schedule: 7 solves for 6 steps (k = 0: hard then soft)
    assert calls[:6] == ["infeasible", "optimal", "optimal", "optimal_inexact", "optimal",
                         "optimal_inexact"] and len(calls) == 7
    assert m["qp_attempt_status_counts"] == {"infeasible": 1, "optimal": 4,
                                             "optimal_inexact": 1,
                                             "rejected_optimal_inexact": 1}
    assert m["qp_status_counts"] == {"optimal": 4, "optimal_inexact": 1,
                                     "rejected_optimal_inexact": 1}
    assert m["qp_infeasible"] == 1 and m["qp_first_infeasible_step"] == 4
    assert sum(m["qp_status_counts"].values()) == 6
    # campaign summary: totals over runs and the number of runs with each outcome
    rec = {"error": None, "result": {"robust": m, "nominal": m}}
    other = {**m, "qp_status_counts": {"optimal": 6},
             "qp_attempt_status_counts": {"optimal": 7}}
    s = _mc_summary([rec, {"error": None, "result": {"robust": other, "nominal": other}}])
    assert s["robust"]["qp_status_steps"] == {"optimal": 10, "optimal_inexact": 1,
                                              "rejected_optimal_inexact": 1}
    assert s["robust"]["qp_status_runs"] == {"optimal": 2, "optimal_inexact": 1,
                                             "rejected_optimal_inexact": 1}
    assert s["robust"]["qp_attempt_status_steps"]["optimal"] == 11
    assert s["robust"]["qp_attempt_status_runs"]["infeasible"] == 1


def test_continuous_per_step_qp_statuses():
    """The continuous loop records one outcome per step, agreeing with the plans' own
    statuses (a solved step's outcome is its solver status, a failed one's the last tried)."""
    sc = load_scenario(preset="continuous", overrides={"controller": {"n_intervals": 3}})
    r = simulate(sc, "robust", 3, record=False)
    assert len(r.qp_attempts) == 3
    assert sum(r.metrics["qp_status_counts"].values()) == 3
    for ok, st, att in zip(r.qp_ok, r.qp_status, r.qp_attempts, strict=True):
        assert (att[-1] == st) if ok else (att[-1] != "optimal")
    assert sum(r.metrics["qp_attempt_status_counts"].values()) == sum(map(len, r.qp_attempts))


def test_continuous_fixed_points_eliminated_and_warm_started_same_plans():
    """``eliminate_fixed`` (the continuity rows fix the first 3 control points: 123 of 132
    variables, no equality rows) and the warm starts give the plans of the full program with
    its equalities, built by ``qp_data`` and solved here, along a robust loop whose
    continuity rows are non-zero; the continuity of the reduced plans holds exactly."""
    from dataclasses import replace

    import daqp

    from proxops.control.chance.continuous import ContinuousChanceMpc
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(preset="continuous", overrides={"controller": {"n_intervals": 5}})
    m = model(sc)
    base = sc.controller.continuous_settings()
    assert base.eliminate_fixed
    mpcs = {(e, w): ContinuousChanceMpc(m.table, replace(base, eliminate_fixed=e,
                                                         warm_start=w), sc.cone)
            for e in (True, False) for w in ("previous-step", "shifted", "workspace")}
    mean = np.array([0.0, 0.0, 0.0, 1e-5, -1e-5, 5e-6])
    cov = np.diag([0.05, 0.05, 0.05, 2e-6, 2e-6, 2e-6])
    rng = np.random.default_rng(11)
    x, u_state = sc.x0.copy(), None
    ref = mpcs[(False, "workspace")]
    for k in range(5):
        mk, ck = (None, None) if k == 0 else (mean, cov)
        plans = {key: mp.plan(k, x, mk, ck, u_state) for key, mp in mpcs.items()}
        assert all(p.ok for p in plans.values())
        d = ref.qp_data(k, x, mk, ck, u_state, kind=plans[(False, "workspace")].terminal)
        md = daqp.Model()
        md.settings = {"primal_tol": 1e-8, "iter_limit": 5000}
        md.setup(np.ascontiguousarray(d["H"]), d["f"], np.ascontiguousarray(d["C"]),
                 np.minimum(d["upper"], 1e30), np.maximum(d["lower"], -1e30))
        z, _f, flag, _i = md.solve()
        assert flag > 0
        z = np.asarray(z)
        obj = 0.5 * z @ d["H"] @ z + d["f"] @ z
        for key, p in plans.items():
            zp = p.control.ravel() * 1e6  # um/s^2, the solver unit
            assert np.max(np.abs(zp - z)) < 1e-6 * (1 + np.max(np.abs(z))), key
            assert 0.5 * zp @ d["H"] @ zp + d["f"] @ zp == pytest.approx(obj, rel=1e-9,
                                                                         abs=1e-9)
            if u_state is not None:  # (u, u', u'')(t_k) continue the previous plan
                red = mpcs[(True, "previous-step")]
                for nu in range(3):
                    assert np.allclose(red.accel(p.control, 0.0, nu)[0], u_state[nu],
                                       rtol=1e-9, atol=1e-12 * 10.0 ** (-2 * nu))
        zeta = plans[(False, "workspace")].control
        u_state = np.vstack([ref.accel(zeta, 540.0, nu)[0] for nu in range(3)])
        assert np.abs(u_state).max() > 1e-7  # the continuity rows are not trivial
        x = ref.predict_next_node(k, x, zeta)
        x = x + np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 2e-5, 3)])
    red = mpcs[(True, "previous-step")]._backend(1, "soft")[0]
    assert red.reduction["free"].size == 3 * (mpcs[(True, "workspace")].n_c - 3)


def _twin_loop(seed, k0, delta, ref=None, replay_cov=False):
    """The preset's robust continuous loop from fresh workspaces; ``ref`` given: the state
    the controller gets at step ``k0`` is moved by ``delta`` m along x, and with
    ``replay_cov`` every step takes the reference run's covariance. Returns per step the
    state given to the controller and the covariance used."""
    from proxops.scenarios.nrho import mission

    mission._CACHE.clear()
    sc = load_scenario(None, "continuous")
    mpc = mission.model(sc).mpc
    orig, rows = mpc.plan, []

    def rec(k, x, mean, cov, u_state):
        x = np.array(x, float)
        if ref is not None:
            x[0] += delta if k == k0 else 0.0
            cov = ref[k][1] if replay_cov else cov
        rows.append((x, cov))
        return orig(k, x, mean, cov, u_state)

    mpc.plan = rec
    try:
        simulate(sc, "robust", seed, record=False)
    finally:
        del mpc.plan
        mission._CACHE.clear()
    return rows


def test_robust_continuous_loop_amplifies_through_the_covariance_tightening():
    # docs/RESULTS.md "Why a single robust continuous run is not reproducible": a 1e-6 m
    # difference given to the controller once (k = 3) grows ~1.6x per 9-min step through
    # (4.48) -> (4.51) -> the tightening (the misalignment makes the measured disturbance
    # depend on the commanded control); with the reference run's covariance replayed the
    # same difference stays bounded (measured 2e-5 m at k = 28 vs 6.7e-2 m).
    k0 = 3
    ref = _twin_loop(1000, k0, 0.0)
    d = {}
    for name, rc in (("preset", False), ("cov replayed", True)):
        twin = _twin_loop(1000, k0, 1e-6, ref, rc)
        d[name] = np.array([np.max(np.abs(a[0][:3] - b[0][:3])) for a, b in zip(ref, twin)])
        assert np.all(d[name][:k0] == 0.0)  # the same loop until the difference
        assert d[name][k0] == pytest.approx(1e-6)
        assert 1e-9 < d[name][k0 + 5] < 1e-4    # the first re-plans' response
    g = {n: v[k0 + 25] / v[k0 + 5] for n, v in d.items()}
    assert g["preset"] > 100.0, g          # measured 5.6e3 (1.6 per step)
    assert g["cov replayed"] < 10.0, g     # measured 2.1


def test_effort_estimate_readings_example_records_the_estimators_input():
    # examples/nrho_effort_estimate_readings.py reads the raw (4.48) disturbances the
    # estimator is given: their batch form (4.49) must be the run's own last estimate, and
    # the impulsive dV readings must be the run's metrics
    from example_module import load_example
    from proxops.estimation.disturbance import batch_statistics
    from proxops.scenarios.nrho import load_scenario

    ex = load_example("nrho_effort_estimate_readings")
    sc = load_scenario(None, "impulsive")
    o = ex._run(sc, "robust", 1000)
    run, dx = o["run"], o["dx"]
    assert dx.shape == (sc.controller.n_intervals - 1, 6)
    m, _ = batch_statistics(dx, sc.controller.forgetting)  # (4.51) as printed is not batch
    assert np.allclose(m, run.est_mean[-1], rtol=1e-10, atol=1e-15)
    assert len(o["plans"]) == sc.controller.n_intervals
    assert np.isclose(np.abs(run.dv_cmd).sum(), run.metrics["dv_l1_m_s"], rtol=1e-12)


def test_least_violation_plan_is_the_minimax_relaxation_by_lp():
    """``infeasible_action = "least-violation"``: on the first failed program of a preset
    non-robust continuous run (seed 1039, step 16: infeasible), the relaxation found by
    bisection is the LP's minimax LOS violation (scipy HiGHS, an independent solver) to the
    bisection's tolerance, and the plan returned satisfies the rows relaxed by it."""
    from scipy.optimize import linprog

    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(None, "continuous",
                       {"controller": {"infeasible_action": "least-violation"}})
    mpc = model(sc).mpc
    orig, failed = mpc.plan, []

    class _Stop(Exception):
        pass

    def spy(*a, **kw):
        p = orig(*a, **kw)
        if not p.ok and not kw.get("relax_m"):
            failed.append(a)
            raise _Stop
        return p

    mpc.plan = spy
    try:
        with pytest.raises(_Stop):
            simulate(sc, "nominal", 1039, record=False)
    finally:
        del mpc.plan
    k, x, mean, cov, u_state = failed[0]
    lv, s = mpc.plan_least_violation(k, x, mean, cov, u_state)
    q = mpc.qp_data(k, x, mean, cov, u_state)
    C, lo, hi = q["C"], q["lower"], q["upper"]
    n_los = mpc.n_samples * mpc.A.shape[0]
    # LP: min t  s.t.  C_los z - t <= hi_los,  lo <= C_other z <= hi (equalities as such)
    nz = C.shape[1]
    eq = lo == hi
    eq[:n_los] = False
    ub_rows, ub_b = [], []
    A_los = np.hstack([C[:n_los], -np.ones((n_los, 1))])
    fin = np.isfinite(hi[:n_los])
    ub_rows.append(A_los[fin])
    ub_b.append(hi[:n_los][fin])
    other = np.arange(n_los, C.shape[0])
    other = other[~eq[other]]
    for sign, bound in ((1.0, hi), (-1.0, lo)):
        f2 = np.isfinite(bound[other])
        ub_rows.append(np.hstack([sign * C[other[f2]], np.zeros((f2.sum(), 1))]))
        ub_b.append(sign * bound[other[f2]])
    res = linprog(np.r_[np.zeros(nz), 1.0], A_ub=np.vstack(ub_rows), b_ub=np.concatenate(ub_b),
                  A_eq=np.hstack([C[eq], np.zeros((eq.sum(), 1))]), b_eq=hi[eq],
                  bounds=[(None, None)] * nz + [(0, None)], method="highs")
    assert res.status == 0
    s_lp = res.x[-1]
    assert s_lp > 0.1  # the program is infeasible, not a solver failure
    assert lv.ok
    assert s_lp - 1e-6 <= s <= s_lp * (1 + 2e-3) + 2e-3
    r = C @ (lv.control.ravel() / 1e-6)  # control points in um/s^2, as qp_data
    assert np.max(r[:n_los] - hi[:n_los] - s) <= 1e-6 * (1 + np.max(np.abs(hi[:n_los][fin])))
    print(f"relaxation {s:.6g} m, LP {s_lp:.6g} m")


def test_infeasible_action_example_archive_subsets():
    """``examples/nrho_infeasible_action.py --archives``: the all-runs ratio of each archived
    continuous campaign is its summary's ``effort_ratio_robust_over_nominal`` (written by the
    campaign runner, not by the example), and a subset's run count matches its definition."""
    root = Path(__file__).resolve().parents[1]
    ns = runpy.run_path(str(root / "examples" / "nrho_infeasible_action.py"), run_name="x")
    rows = ns["archives"](str(root / "docs" / "results"))
    imp = [row for row in rows if "dv_ratio" in row]
    rows = [row for row in rows if "dv_ratio" not in row]
    assert len(rows) >= 3 and len(imp) >= 3
    for row in imp:  # the impulsive dV ratio: the campaign's summary, inside its interval
        summ = json.loads((root / "docs" / "results" / row["campaign"]
                           / "study_summary.json").read_text())
        assert row["runs"] == summ["runs"]
        assert row["dv_ratio"] == pytest.approx(summ["dv_ratio_robust_over_nominal"],
                                                rel=1e-9)
        assert row["ci95"][0] < row["dv_ratio"] < row["ci95"][1]
    for row in rows:
        summ = json.loads((root / "docs" / "results" / row["campaign"]
                           / "study_summary.json").read_text())
        n, r = row["all"]
        assert n == summ["runs"]
        assert r == pytest.approx(summ["effort_ratio_robust_over_nominal"], rel=1e-9)
        n_fail = row["non-robust QP fails"][0]
        assert n_fail == summ["nominal"]["qp_infeasible_runs"]
        assert n_fail + row["non-robust QP never fails"][0] == n
        lo, hi = row["ci95"]
        assert lo < r < hi
        if "effort_ratio_ci95_bootstrap" in summ:  # campaigns run since the interval exists
            assert [lo, hi] == pytest.approx(summ["effort_ratio_ci95_bootstrap"], rel=1e-12)


def test_step_profile_example_times_the_solver_and_keeps_the_plans():
    """``examples/nrho_step_profile.py --replay``: every warm-started plan's DAQP solve is
    timed through the workspace wrapper (nonzero CPU whenever DAQP iterated), the parts do
    not exceed the plan's total, the iterations are the plans' own (the preset's start: 26.0
    per plan over the three seeds, docs/BENCHMARKS.md), and re-planning with the mirror off
    gives the same plans with more iterations (the warm start moves the path only)."""
    root = Path(__file__).resolve().parents[1]
    ns = runpy.run_path(str(root / "examples" / "nrho_step_profile.py"), run_name="x")
    res = ns["replay"]({"preset": {}, "no mirror": {"warm_start_mirror": False}},
                       repeats=1, seeds=(1,))
    pre, off = res["preset"], res["no mirror"]
    assert pre["total"].size == off["total"].size == 40
    it = pre["iterations"]
    assert np.all(pre["solve"][it > 0] > 0.0)
    parts = pre["solve"] + pre["update"] + pre["tightening"] + pre["mirror"]
    assert np.all(parts <= pre["total"] + 1e-9) and np.all(pre["rest"] >= 0.0)
    assert np.all(pre["tightening"][2:] > 0.0)  # robust: k >= 2 (the estimate has a covariance)
    assert np.all(pre["start"][1:] > 0)  # warm-started from step k - 1's working set
    assert off["dv_diff_m_s"][0] < 1e-9 and off["iterations"].sum() > it.sum()


def test_estimator_prior_reaches_the_first_program_and_is_forgotten_or_kept():
    # notes 7.3 / 9.7 [AMB]: the prior (dx_0, Sigma_0) is the robust k = 0 program's estimate;
    # with S_0 = 0 (the thesis's, default) it is forgotten at k = 1, with S_0 = w it is kept
    from proxops.scenarios.nrho import mission

    m0 = [0.0, 0.0, 0.0, 1e-4, -1e-4, 0.0]
    sig = [0.05, 0.05, 0.05, 2e-4, 2e-4, 2e-4]
    sc = load_scenario(overrides={"controller": {"n_intervals": 8, "prior_mean": m0,
                                                 "prior_sigma": sig}})
    r = simulate(sc, "robust", 5)
    assert np.array_equal(r.est_mean[0], m0) and np.allclose(r.est_std[0], sig, rtol=1e-15)
    # the first impulse is the program (4.44) solved with that estimate, called directly
    mpc = mission.model(sc).mpc
    direct = mpc.plan(0, sc.x0, np.array(m0), np.diag(np.square(sig)))
    assert np.allclose(r.dv_cmd[0], direct.control[0], rtol=0, atol=1e-9)
    base = simulate(load_scenario(overrides=SHORT), "robust", 5)
    assert np.max(np.abs(r.dv_cmd[0] - base.dv_cmd[0])) > 1e-5  # the prior changes it
    assert not np.allclose(r.est_mean[1], m0, atol=1e-6)  # S_0 = 0: forgotten at k = 1
    kept = simulate(load_scenario(overrides={"controller": {
        "n_intervals": 8, "prior_mean": m0, "prior_sigma": sig, "prior_weight": 1e9}}),
        "robust", 5)
    # weight 1e9: kept (dx_1, metres, enters with 1 / (1 + 1e9 e^-lambda))
    assert np.allclose(kept.est_mean[1], m0, rtol=0, atol=1e-7)
    # the baseline does not estimate: the prior does not reach it
    nom = simulate(sc, "nominal", 5)
    assert np.array_equal(nom.dv_cmd, simulate(load_scenario(overrides=SHORT), "nominal",
                                               5).dv_cmd)
    assert np.all(nom.est_mean == 0.0)
