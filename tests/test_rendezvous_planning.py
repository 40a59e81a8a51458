"""Rendezvous planning: the warm-start LP reproduces the thesis, its conversion, the NLP, the
scenario validation (thesis ch. 3, notes Secs. 7, 14-15)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from proxops.astro.mrp import dcm_from_mrp
from proxops.astro.relative.yamanaka import ya_time_stm
from proxops.control.flatness.nlp import solve_nlp
from proxops.control.flatness.warm_start import (
    WarmStartError,
    convert_to_thruster_plan,
    solve_lp,
)
from proxops.scenarios.rendezvous import load_scenario
from proxops.scenarios.rendezvous.run import wheel_profile
from proxops.validation import InputError

EXAMPLES = Path(__file__).parents[1] / "examples"
SMALL = {"boundary": {"duration_s": 300.0, "position0_m": [120.0, 40.0, 40.0],
                      "velocity0_m_s": [-0.2, 0.0, 0.0]},
         "planner": {"n_intervals": 6, "n_rw": 4}}


@pytest.mark.parametrize("vehicle, thesis", [("cargo", 4.0823), ("lightweight", 3.4254)])
def test_lp_warm_start_reproduces_thesis_delta_v(vehicle, thesis):
    sc = load_scenario(preset=vehicle)
    lp = solve_lp(sc.problem)
    assert abs(lp.dv_total - thesis) < 1e-4  # Tables 3.5 / 3.11 ("QCLP")
    # the LP's own L1 objective (notes Sec. 7.1: 5.1179 / 5.1853)
    assert abs(lp.l1_objective - {"cargo": 5.1179, "lightweight": 5.1853}[vehicle]) < 1e-4


def test_lp_solution_is_feasible_by_independent_propagation():
    sc = load_scenario(preset="lightweight")
    p = sc.problem
    lp = solve_lp(p)
    # propagate node to node with the physical-time YA STM (independent of the stacked F/Gamma)
    x = p.x0.copy()
    nu = p.nu0
    for j in range(p.N):
        x[3:] += lp.d[j]
        for m in range(1, p.n_los + 1):  # LOS samples in (t_j, t_j+1]
            xs = ya_time_stm(m * p.dt / p.n_los, 0.0, nu, p.orbit) @ x
            assert not p.los.violations(xs[None, :], tol=1e-7).any()
        x = ya_time_stm(p.dt, 0.0, nu, p.orbit) @ x
        nu = p.orbit.nu_after(nu, p.dt)
    x[3:] += lp.d[p.N]
    assert np.allclose(x, p.xf, atol=1e-6)
    assert np.abs(lp.d).max() <= p.vehicle.thrusters.dv_max.max() / np.sqrt(3) + 1e-9
    # end impulses along thruster 1 at the prescribed attitudes (corrected (3.33))
    w1 = p.vehicle.thrusters.directions[0]
    vN = dcm_from_mrp(p.sigmaf).T @ w1
    assert np.allclose(np.cross(lp.d[p.N], vN), 0.0, atol=1e-9) and lp.d[p.N] @ vN >= 0


def test_conversion_points_thruster_one_along_every_lp_impulse_and_matches_peak():
    sc = load_scenario(preset="lightweight")
    p = sc.problem
    lp = solve_lp(p)
    guess = convert_to_thruster_plan(p, lp)
    sig = p.basis["node"] @ guess.c
    assert np.allclose(p.lvlh_impulses(guess.dv, sig), lp.d, atol=1e-9)
    assert np.allclose(sig[0], p.sigma0) and np.allclose(sig[-1], p.sigmaf)
    H, _ = wheel_profile(p, guess)
    # thesis Sec. 3.5.3: "from 5.6927 N m s (QCLP converted to NLP variables)"
    assert abs(np.abs(H).max() - 5.6927) < 1e-3


def test_infeasible_lp_names_the_stage():
    sc = load_scenario(preset="lightweight", overrides={"vehicle": {"dv_max_m_s": [0.01, 0.01]}})
    with pytest.raises(WarmStartError, match="warm start LP"):
        solve_lp(sc.problem)


def test_small_nlp_satisfies_its_constraints():
    sc = load_scenario(preset="lightweight", overrides=SMALL)
    p = sc.problem
    lp = solve_lp(p)
    guess = convert_to_thruster_plan(p, lp)
    res = solve_nlp(p, guess)
    plan = res.plan
    Hg, _ = wheel_profile(p, guess)
    assert np.abs(Hg).max() > 1.0  # the warm start breaks the wheel limits; the NLP must not
    assert np.all(plan.dv >= -1e-9) and np.all(plan.dv <= 0.5 + 1e-9)
    H, Hd = wheel_profile(p, plan)
    assert np.abs(H).max() <= 1.0 + 1e-6 and np.abs(Hd).max() <= 0.05 + 1e-7
    # terminal state by independent node-to-node propagation
    sig = p.basis["node"] @ plan.c
    d = p.lvlh_impulses(plan.dv, sig)
    x, nu = p.x0.copy(), p.nu0
    for j in range(p.N):
        x[3:] += d[j]
        x = ya_time_stm(p.dt, 0.0, nu, p.orbit) @ x
        nu = p.orbit.nu_after(nu, p.dt)
    x[3:] += d[p.N]
    assert np.allclose(x, p.xf, atol=1e-5)
    assert np.allclose(sig[-1], p.sigmaf, atol=1e-12)


@pytest.mark.parametrize("over, field", [
    ({"vehicle": {"thruster_directions": [[0, 0, -2], [-1, 0, 0]]}},
     "vehicle.thruster_directions[0]"),
    ({"vehicle": {"dv_max_m_s": [0.5, -1.0]}}, "vehicle.dv_max_m_s"),
    ({"vehicle": {"wheel_torque_max_nm": 0.0}}, "vehicle.wheel_torque_max_nm"),
    ({"vehicle": {"wheel_momentum_max_nms": -1.0}}, "vehicle.wheel_momentum_max_nms"),
    ({"vehicle": {"inertia_kg_m2": [[40, 0, 0], [0, -28, 0], [0, 0, 45]]}},
     "vehicle.inertia_kg_m2"),
    # 90 deg in 900 s: 1e-5 N m s of wheel momentum turns the body by < 17 deg (necessary
    # condition of config._check_attitude_reachable)
    ({"vehicle": {"wheel_momentum_max_nms": 1e-5}}, "boundary.sigmaf"),
    ({"boundary": {"sigmaf": [0.0, -2.0, 0.0]}}, "boundary.sigmaf"),
    ({"boundary": {"position0_m": [-50.0, 0.0, 0.0]}}, "boundary.position0_m"),
    ({"orbit": {"eccentricity": 1.2}}, "orbit.eccentricity"),
    ({"mpc": {"backend": "gurobi"}}, "mpc.backend"),
    ({"planner": {"n_intervals": 1}}, "planner.n_intervals"),
    ({"planner": {"bogus": 1}}, "planner.bogus"),
    ({"planner": {"nlp_mu_strategy": "fast"}}, "planner.nlp_mu_strategy"),
    ({"mpc": {"reference_start": "previous"}}, "mpc.reference_start"),
    ({"mpc": {"los_margin_m": -0.1}}, "mpc.los_margin_m"),
    # x_f = [2, 0, 0] lies 4.5 m inside the side planes: a 4.5 m back-off excludes it
    ({"mpc": {"los_margin_m": 4.5}}, "mpc.los_margin_m"),
    ({"mpc": {"warm_start": 1}}, "mpc.warm_start"),
    ({"mpc": {"terminal_state": "after"}}, "mpc.terminal_state"),
    ({"mpc": {"terminal_state": 1}}, "mpc.terminal_state"),
    ({"mpc": {"daqp_form": "sparse"}}, "mpc.daqp_form"),
    ({"mpc": {"fix_idle_thrusters": "yes"}}, "mpc.fix_idle_thrusters"),
    ({"mpc": {"los_samples_qp": -1}}, "mpc.los_samples_qp"),
    ({"mpc": {"los_samples_qp": 4.0}}, "mpc.los_samples_qp"),
    ({"mpc": {"infeasible_recovery": "slack"}}, "mpc.infeasible_recovery"),
    ({"mpc": {"infeasible_recovery": True}}, "mpc.infeasible_recovery"),
    ({"mpc": {"los_slack_weight": 0.0}}, "mpc.los_slack_weight"),
    ({"mpc": {"free_per_round": -1}}, "mpc.free_per_round"),
    ({"mpc": {"free_per_round": 2.5}}, "mpc.free_per_round"),
    ({"mpc": {"free_per_round": True}}, "mpc.free_per_round"),
    ({"mpc": {"ldp_update": "yes"}}, "mpc.ldp_update"),
    ({"mpc": {"los_backoff_sigmas": -1.0}}, "mpc.los_backoff_sigmas"),
    ({"mpc": {"los_backoff_sigmas": 7.0}}, "mpc.los_backoff_sigmas"),
    ({"mpc": {"los_backoff_sigmas": "3"}}, "mpc.los_backoff_sigmas"),
    ({"mpc": {"los_backoff_sigmas": True}}, "mpc.los_backoff_sigmas"),
    # the variance reading of a 0.25 "covariance": level std 0.5, 3 sigma = 1.5 > 1
    ({"mishaps": {"level_variance": 0.25, "level_spread_is": "variance"},
      "mpc": {"los_backoff_sigmas": 3.0}}, "mpc.los_backoff_sigmas"),
    # the std reading (the presets'): a level std of 0.4, 3 sigma = 1.2 > 1
    ({"mishaps": {"level_variance": 0.4}, "mpc": {"los_backoff_sigmas": 3.0}},
     "mpc.los_backoff_sigmas"),
    ({"mpc": {"los_backoff_scope": "first"}}, "mpc.los_backoff_scope"),
    ({"mpc": {"los_intersample_margin": 1}}, "mpc.los_intersample_margin"),
    ({"mpc": {"los_intersample_margin": "true"}}, "mpc.los_intersample_margin"),
    ({"planner": {"nlp_intersample_margin": 1}}, "planner.nlp_intersample_margin"),
    ({"mpc": {"terminal_cost_at": "samples"}}, "mpc.terminal_cost_at"),
    ({"mpc": {"terminal_attitude": "hard"}}, "mpc.terminal_attitude"),
    ({"mpc": {"terminal_attitude": True}}, "mpc.terminal_attitude"),
    # the bounds are derived from [mishaps], not set by hand
    ({"mpc": {"los_backoff_level": 0.1}}, "mpc.los_backoff_level"),
])
def test_bad_scenario_input_names_the_field(over, field):
    with pytest.raises(InputError) as exc:
        load_scenario(preset="lightweight", overrides=over)
    assert field in str(exc.value)


@pytest.mark.parametrize("mishap, value", [
    ("level_bias", 1.0), ("level_variance", 0.4), ("misalignment_bias_deg", [60, 60, 60]),
    ("misalignment_std_deg", [40, 40, 40]),
])
def test_a_mishap_value_the_cargo_back_off_cannot_bound_is_named(mishap, value):
    """The cargo preset backs its cone off by 3 sigmas of the mishap model, so a mishap value
    can be refused by the back-off's rule: the message names the mishap field too (the
    schema property test draws these fields and requires it)."""
    with pytest.raises(InputError) as exc:
        load_scenario(preset="cargo", overrides={"mishaps": {mishap: value}})
    assert exc.value.field == "mpc.los_backoff_sigmas" and f"mishaps.{mishap}" in str(exc.value)


@pytest.mark.parametrize("path", sorted(
    (Path(__file__).parents[1] / "examples").glob("rendezvous_*.toml")), ids=lambda p: p.stem)
def test_rendezvous_example_scenarios_load(path):
    """Every rendezvous example scenario file passes the validation (both vehicles)."""
    for preset in ("cargo", "lightweight"):
        sc = load_scenario(preset=preset, config=path)
        assert sc.name


# what the thesis-literal files change against the presets (session 11: the presets read the
# mishap column as a std; the cargo preset flies the cone-safe configuration)
_CONE_SAFE_KEYS = {("mpc", "los_backoff_sigmas"), ("mpc", "los_intersample_margin"),
                   ("mpc", "terminal_attitude"), ("planner", "nlp_tol")}


@pytest.mark.parametrize("vehicle, column, bias, differs", [
    ("cargo", 0.05, 0.02, _CONE_SAFE_KEYS),
    ("lightweight", 0.01, 0.0, {("mpc", "terminal_attitude")}),
])
def test_presets_read_the_mishap_column_as_a_std_and_the_thesis_files_as_a_variance(
        vehicle, column, bias, differs):
    """Tables 3.3 / 3.9's "covariance" value is the level error's standard deviation in the
    presets and its variance in ``examples/rendezvous_<vehicle>_thesis_qp_variance.toml``
    (sample moments of 4e5 draws, not the reading's own formula); the file differs from the
    preset in the reading, the thesis's QP keys and its name only."""
    preset = load_scenario(preset=vehicle)
    literal = load_scenario(preset=vehicle,
                            config=EXAMPLES / f"rendezvous_{vehicle}_thesis_qp_variance.toml")
    for sc, std in ((preset, column), (literal, np.sqrt(column))):
        eps = sc.mishaps.draw_levels(np.random.default_rng(0), 400_000)
        assert np.std(eps) == pytest.approx(std, rel=0.01)
        assert np.mean(eps) == pytest.approx(bias, abs=3e-3 * std)
    a, b = preset.to_dict(), literal.to_dict()
    changed = {(t, k) for t, tab in a.items() if isinstance(tab, dict) for k in tab
               if tab[k] != b[t][k]}
    assert changed == {("mishaps", "level_spread_is")} | differs
    assert (a["name"], b["name"]) == (vehicle, f"{vehicle}-thesis-qp-variance")
    assert literal.mpc.terminal_attitude == "cost" and literal.mpc.los_backoff_level == 0.0


def test_thesis_qp_example_files_keep_their_meaning_under_the_new_presets():
    """The std-reading files named after one change to the thesis's QP (``_std``, ``_los10``,
    ``_pre_impulse``, ...) still fly the thesis's QP with that one change on the cargo preset
    (which now holds the cone options) and the lightweight preset (``pinned``), and the
    cone-safe file is the cargo preset's QP (planned at the scenario default 1e-8, the preset
    at 1e-6)."""
    preset = load_scenario(preset="cargo").to_dict()["mpc"]
    for stem, own in (("std", {}), ("std_los10", {"los_samples_qp": 10}),
                      ("std_los_mid", {"los_samples_qp": 4}),
                      ("std_los_margin", {"los_margin_m": 1.5}),
                      ("std_pre_impulse", {"terminal_state": "pre_impulse"}),
                      ("std_rate_weight", {"gamma_sigma_dot": 1e4})):
        sc = load_scenario(preset="cargo", config=EXAMPLES / f"rendezvous_cargo_{stem}.toml")
        m = sc.mpc
        assert (m.los_backoff_level, m.los_intersample_margin, m.terminal_attitude,
                m.refit_end_slope) == (0.0, False, "cost", "free"), stem
        assert sc.mishaps.level_spread_is == "std"
        for k, v in own.items():
            assert getattr(m, k) == v != preset[k], (stem, k)
    safe = load_scenario(preset="cargo",
                         config=EXAMPLES / "rendezvous_cargo_std_cone_safe.toml").to_dict()["mpc"]
    assert {k for k in preset if preset[k] != safe[k]} == set()
    # ... planned at IPOPT's 1e-6 (the preset) against the archived file's 1e-8
    for stem in ("std", "std_cone_safe", "thesis_qp_variance", "var_cone_safe"):
        sc = load_scenario(preset="cargo", config=EXAMPLES / f"rendezvous_cargo_{stem}.toml")
        assert sc.nlp_tol == 1e-8, stem
    assert load_scenario(preset="cargo").nlp_tol == 1e-6
    assert load_scenario(preset="lightweight").nlp_tol == 1e-8
    # the lightweight preset holds sigma_f at t_N; its thesis-QP files do not
    assert load_scenario(preset="lightweight").mpc.terminal_attitude == "pinned"
    for stem, state in (("std", "post_impulse"), ("std_pre_impulse", "pre_impulse")):
        m = load_scenario(preset="lightweight",
                          config=EXAMPLES / f"rendezvous_lightweight_{stem}.toml").mpc
        assert (m.terminal_attitude, m.terminal_state) == ("cost", state), stem


def test_warm_start_is_a_scenario_key():
    """``[mpc] warm_start`` reaches the controller settings (default on) and is archived."""
    assert load_scenario(preset="lightweight").mpc.warm_start is True
    sc = load_scenario(preset="lightweight", overrides={"mpc": {"warm_start": False}})
    assert sc.mpc.warm_start is False and sc.to_dict()["mpc"]["warm_start"] is False


def test_cli_reports_an_infeasible_lp_and_a_bad_option(tmp_path, capsys):
    from proxops.cli import main

    cfg = tmp_path / "weak.toml"
    cfg.write_text("[vehicle]\ndv_max_m_s = [0.01, 0.01]\n")
    assert main(["run", "rendezvous", "--vehicle", "lightweight", "--config", str(cfg),
                 "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "warm start LP" in capsys.readouterr().err
    cfg.write_text("[mpc]\ngamma_rho = -1.0\n")
    assert main(["run", "rendezvous", "--vehicle", "lightweight", "--config", str(cfg),
                 "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "gamma_rho" in capsys.readouterr().err
    assert main(["sweep", "rendezvous-mc", "--vehicle", "soyuz", "--runs", "2",
                 "--out", str(tmp_path / "mc"), "--quiet"]) == 2
    assert "--vehicle = 'soyuz': must be one of cargo, lightweight" in capsys.readouterr().err
    # the bench's scenario options are validated before any work
    assert main(["bench", "rendezvous", "--vehicle", "cargo", "--set",
                 "mpc.los_intersample_margin=2"]) == 2
    assert "mpc.los_intersample_margin = 2: must be true or false" in capsys.readouterr().err
    assert main(["bench", "rendezvous", "--vehicle", "cargo", "--config", str(cfg)]) == 2
    assert "gamma_rho" in capsys.readouterr().err


def test_reachability_bound_is_necessary_not_stricter():
    """The attitude-reachability check accepts both thesis vehicles (solved in the other
    tests) and switches at the wheel momentum where the largest body rate allowed by
    ``J omega = H_tot - h_rw`` for the whole duration, plus the LVLH turn, is the 90 deg
    between sigma0 and sigmaf (the angle computed here from the DCMs)."""
    from proxops.astro.mrp import dcm_from_mrp

    for vehicle in ("cargo", "lightweight"):
        sc = load_scenario(preset=vehicle)  # both thesis vehicles pass
        p = sc.problem
        R = dcm_from_mrp(p.sigmaf) @ dcm_from_mrp(p.sigma0).T
        assert np.isclose(np.degrees(np.arccos((np.trace(R) - 1) / 2)), 90.0)
    # just above / below the bound for the lightweight: the momentum giving exactly 90 deg
    p = load_scenario(preset="lightweight").problem
    d_nu = (p.orbit.nu_after(p.nu0, p.duration) - p.nu0) % (2 * np.pi)
    lam = np.linalg.eigvalsh(p.vehicle.inertia).min()
    h_edge = ((np.pi / 2 - d_nu) / p.duration * lam - np.linalg.norm(p.h_tot)) / np.sqrt(3)
    load_scenario(preset="lightweight",
                  overrides={"vehicle": {"wheel_momentum_max_nms": 1.01 * h_edge}})
    with pytest.raises(InputError, match="unreachable"):
        load_scenario(preset="lightweight",
                      overrides={"vehicle": {"wheel_momentum_max_nms": 0.99 * h_edge}})


def test_failed_nlp_and_bad_workers_are_reported_before_or_at_their_stage(tmp_path, capsys,
                                                                        monkeypatch):
    from proxops.cli import main
    from proxops.scenarios.rendezvous import run as run_mod
    from proxops.scenarios.rendezvous.sweep import run_monte_carlo

    cfg = tmp_path / "short.toml"
    cfg.write_text("[boundary]\nduration_s = 300.0\nposition0_m = [120.0, 40.0, 40.0]\n"
                   "velocity0_m_s = [-0.2, 0.0, 0.0]\n"
                   "[planner]\nn_intervals = 6\nn_rw = 4\nnlp_max_iter = 2\n")
    assert main(["run", "rendezvous", "--vehicle", "lightweight", "--config", str(cfg),
                 "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "NLP: IPOPT stopped with Maximum_Iterations_Exceeded" in err
    assert "Traceback" not in err
    # the worker count is checked before the (minute-long) NLP is started
    sc = load_scenario(preset="lightweight")

    def no_planning(*a, **k):
        raise AssertionError("planned before the options were checked")

    monkeypatch.setattr(run_mod, "plan_mission", no_planning)
    with pytest.raises(InputError, match="workers"):
        run_monte_carlo(sc, tmp_path / "mc", runs=2, workers=0)


def test_extra_ipopt_options_reach_the_solver():
    from proxops.control.flatness.nlp import NlpError

    p = load_scenario(preset="lightweight", overrides=SMALL).problem
    guess = convert_to_thruster_plan(p, solve_lp(p))
    with pytest.raises(NlpError, match="Maximum_Iterations_Exceeded after 1 iterations"):
        solve_nlp(p, guess, ipopt_options={"max_iter": 1})


def test_execution_error_bounds_are_the_k_sigma_regions_of_the_mishap_model():
    """``[mpc] los_backoff_sigmas = k`` gives the level bound ``|b| + k s`` and the
    misalignment angle bound ``|b_theta| + r s_max`` with ``r`` the radius holding a 3-D
    standard normal with the two-sided k-sigma probability ``erf(k / sqrt 2)``: checked by
    the chi distribution's closed-form CDF, ``P(|n| <= r) = erf(r / sqrt 2) - sqrt(2 / pi) r
    exp(-r^2 / 2)``."""
    from math import erf, exp, pi, sqrt

    sc = load_scenario(preset="cargo")  # the preset: std reading, k = 3 (the cone-safe file)
    assert sc.to_dict()["mpc"]["los_backoff_sigmas"] == 3.0 and sc.mishaps.level_spread_is == "std"
    assert sc.mpc.los_backoff_level == pytest.approx(0.02 + 3.0 * 0.05, rel=1e-12)
    r = (sc.mpc.los_backoff_misalignment_deg - sqrt(3.0)) / 1.0  # bias [1, 1, 1] deg, std 1
    cdf = erf(r / sqrt(2.0)) - sqrt(2.0 / pi) * r * exp(-r * r / 2.0)
    assert cdf == pytest.approx(erf(3.0 / sqrt(2.0)), abs=1e-9)
    assert 3.7 < r < 3.8
    # the variance reading (level std sqrt(0.05)); off in the thesis's QP
    sc = load_scenario(preset="cargo", overrides={
        "mishaps": {"level_spread_is": "variance"}, "mpc": {"los_backoff_sigmas": 2.0}})
    assert sc.mpc.los_backoff_level == pytest.approx(0.02 + 2.0 * sqrt(0.05), rel=1e-12)
    off = load_scenario(preset="cargo",
                        config=EXAMPLES / "rendezvous_cargo_thesis_qp_variance.toml").mpc
    assert off.los_backoff_level == 0.0 and off.los_backoff_misalignment_deg == 0.0
    off = load_scenario(preset="lightweight").mpc
    assert off.los_backoff_level == 0.0 and off.los_backoff_misalignment_deg == 0.0


def test_nlp_with_the_execution_backoff_keeps_every_impulse_s_worst_drift_inside():
    """``solve_nlp(..., los_backoff=(eps, theta))``: at every LOS sample of interval j the
    plan's cone margin covers ``kappa |Phi_rv(t_s, t_j)' a| sum_p dV_p,j`` (the worst drift of
    node j's impulse under any level error <= eps and misalignment <= theta, ``kappa = eps +
    (1 + eps) 2 sin(theta / 2)``), with ``Phi_rv`` from the YA propagation of a unit impulse
    (independent of the stacked window matrices); the thesis's NLP does not, so the bound is
    active here."""
    from proxops.astro.relative.yamanaka import ya_propagate

    sc = load_scenario(preset="lightweight", overrides=SMALL)
    p = sc.problem
    guess = convert_to_thruster_plan(p, solve_lp(p))
    eps, th = 0.5, 30.0  # large bounds: the small problem's cone is otherwise never active
    kappa = eps + (1.0 + eps) * 2.0 * np.sin(np.radians(th) / 2.0)
    win = p.window(0)
    need_per_dv = np.empty((win.los_times.size, 5))
    for s, t_s in enumerate(win.los_times):
        j = s // p.n_los
        Phi = np.column_stack([ya_propagate(np.r_[0.0, 0.0, 0.0, e], p.nu_at(win.nodes[j]),
                                            p.nu_at(t_s), p.orbit)[:3] for e in np.eye(3)])
        need_per_dv[s] = kappa * np.linalg.norm(p.los.A[:, :3] @ Phi, axis=1)
    node = np.arange(win.los_times.size) // p.n_los
    slack = {}
    for bo in (None, (eps, th)):
        plan = solve_nlp(p, guess, los_backoff=bo).plan
        x = p.states(p.lvlh_impulses(plan.dv, p.basis["node"] @ plan.c).ravel())
        slack[bo] = (p.los.margins(x) - need_per_dv * plan.dv.sum(axis=0)[node][:, None]).min()
        if bo:
            dv_backoff = plan.dv_total
        else:
            dv_thesis = plan.dv_total
    assert slack[None] < -1.0  # the thesis's plan rides closer than its impulses' worst drift
    assert slack[(eps, th)] > -1e-4  # IPOPT tolerance (the need is ~10-40 here)
    assert dv_thesis < dv_backoff < 1.2 * dv_thesis


def test_cli_set_overrides_one_scenario_value_on_top_of_the_file(tmp_path, capsys):
    """``--set TABLE.KEY=VALUE`` (TOML values) reaches the scenario above ``--config`` and is
    archived in the resolved configuration; a malformed item or a bad value is refused with
    its field before any work."""
    import argparse

    from proxops.cli import main
    from proxops.cli.rendezvous import _scenario

    cfg = tmp_path / "file.toml"
    cfg.write_text("[mpc]\ngamma_sigma = 5.0\nbackend = \"clarabel\"\n")
    args = argparse.Namespace(vehicle="lightweight", config=str(cfg), seed=4, overrides=[
        "mpc.gamma_sigma=20", "mpc.backend=daqp", "mpc.terminal_state=\"pre_impulse\"",
        "mishaps.misalignment_bias_deg=[0, 0.5, 0]"])
    sc = _scenario(args)
    assert sc.mpc.gamma_sigma == 20.0 and sc.mpc.backend == "daqp"
    assert sc.mpc.terminal_state == "pre_impulse" and sc.seed == 4
    assert sc.mishaps.misalignment_bias_deg == (0.0, 0.5, 0.0)
    assert sc.to_dict()["mpc"]["gamma_sigma"] == 20.0
    for item, field in (("gamma_sigma=2", "--set"), ("mpc.gamma_sigma", "--set"),
                        ("mpc.gamma_sigma=[1", "--set"), ("mpc.gamma_sigma=-1", "gamma_sigma"),
                        ("mpc.bogus=1", "mpc.bogus")):
        assert main(["sweep", "rendezvous-mc", "--vehicle", "lightweight", "--runs", "1",
                     "--set", item, "--out", str(tmp_path / "mc"), "--quiet"]) == 2
        assert field in capsys.readouterr().err
    assert not (tmp_path / "mc").exists()
