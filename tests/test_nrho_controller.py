"""Chance-constrained MPC of the NRHO rendezvous: tightening, estimator, QP, scenario input."""

import numpy as np
import pytest

from proxops.astro.crtbp import nrho, relative_stm_table
from proxops.control.chance import ImpulsiveChanceMpc, ImpulsiveMpcSettings, chi2_level
from proxops.control.chance.tightening import los_tightening
from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator, batch_statistics
from proxops.sets.los_cone import LosCone
from proxops.validation import InputError

N = 8


@pytest.fixture(scope="module")
def mpc():
    o = nrho("4:1")
    s = ImpulsiveMpcSettings(n_intervals=N)
    tab = relative_stm_table(o, 0.5 * o.period, s.dt_s / s.n_los, 2 * N * s.n_los)
    return ImpulsiveChanceMpc(tab, s, LosCone.from_half_angle(30.0, 5.0))


def _random_cov(rng):
    L = rng.standard_normal((6, 6)) * np.array([0.1, 0.1, 0.1, 1e-4, 1e-4, 1e-4])[:, None]
    return L @ L.T


def _chain_deviations(tab, A, n_int, n_los, dx):
    """LOS-row deviations ``A dx_sum(t_s)`` of the model (4.11), propagated step by step on the
    table's grid (independent of the controller's stacked rows and index set): ``dx_i`` is added
    at the node ``t_i`` before the interval it starts, the final sample also gets ``dx_N``."""
    n_mc, n_s = dx.shape[0], n_int * n_los
    x = np.zeros((n_mc, 6))
    out = np.empty((n_mc, n_s, A.shape[0]))
    for j in range(1, n_int + 1):
        x = x + dx[:, j - 1]
        for ll in range(n_los):
            m = (j - 1) * n_los + ll
            x = x @ tab.step_stm[m].T
            out[:, m] = (x + dx[:, n_int] if m == n_s - 1 else x) @ A.T
    return out


def _reference_tightening(tab, A, n_int, n_los, sigma, alpha, form, p=0.95):
    """(4.26) corrected (notes 4.2 (a)) from the STM table directly: sample ``s`` (grid index
    ``s + 1``) sees the disturbances with ``t_i < t_s``, the final sample also ``i = N``."""
    from scipy.stats import norm

    n_s = n_int * n_los
    b = np.zeros((n_s, A.shape[0]))
    for s in range(n_s):
        dists = [i for i in range(n_int + 1) if i * n_los < s + 1] + ([n_int] if s == n_s - 1
                                                                      else [])
        q = np.array([[a @ tab.phi(s + 1, i * n_los) @ sigma @ tab.phi(s + 1, i * n_los).T @ a
                       for a in A] for i in dists])
        b[s] = (-np.sqrt(alpha * q).sum(axis=0) if form == "thesis"
                else -norm.ppf(p) * np.sqrt(q.sum(axis=0)))
    return b


@pytest.mark.parametrize("form", ["thesis", "gaussian"])
def test_tightening_against_monte_carlo(mpc, form):
    # empirical satisfaction of every row >= p when each dx_i ~ N(0, Sigma) independently,
    # the deviations propagated through the STM chain (not through the controller's rows)
    rng = np.random.default_rng(0)
    d = mpc.step_data(0)
    sigma = _random_cov(rng)
    b = los_tightening(d.rows, d.mask, sigma, mpc.alpha, form, 0.95)  # (nS, 5)
    # the value itself: the per-disturbance sum from the table's STMs (alpha, rows, index set)
    ref = _reference_tightening(mpc.table, mpc.cone.A, N, mpc.settings.n_los, sigma,
                                mpc.alpha, form)
    assert np.allclose(b, ref, rtol=1e-9, atol=0.0)
    # the controllers' compact form (active pairs only) is the same tightening
    for k in (0, 3):
        dk = mpc.step_data(k)
        ref_k = los_tightening(dk.rows, dk.mask, sigma, mpc.alpha, form, 0.95)
        assert np.allclose(dk.compact.tightening(sigma, mpc.alpha, form, 0.95), ref_k,
                           rtol=1e-12, atol=0.0)
    n_mc = 4000
    dx = rng.multivariate_normal(np.zeros(6), sigma, size=(n_mc, N + 1))  # (mc, i, 6)
    dev = _chain_deviations(mpc.table, mpc.cone.A, N, mpc.settings.n_los, dx)
    sat = np.mean(dev <= -b[None], axis=0)
    assert np.all(sat >= 0.95 - 3 * np.sqrt(0.05 * 0.95 / n_mc))
    if form == "gaussian":  # exact: not far above p
        assert np.all(sat <= 0.97)


def test_tightening_zero_and_sqrt_alpha(mpc):
    d = mpc.step_data(1)
    assert np.all(los_tightening(d.rows, d.mask, np.zeros((6, 6)), 12.6) == 0.0)
    sigma = _random_cov(np.random.default_rng(1))
    b1 = los_tightening(d.rows, d.mask, sigma, 4.0)
    b2 = los_tightening(d.rows, d.mask, sigma, 16.0)
    assert np.allclose(b2, 2 * b1)
    # one disturbance: the worst case over the ellipsoid by brute force on its boundary
    s, r = d.rows.shape[0] - 3, 0
    g = d.rows[s, 0, r]
    z = np.random.default_rng(2).standard_normal((20000, 6))
    z /= np.linalg.norm(z, axis=1)[:, None]
    Lc = np.linalg.cholesky(12.6 * sigma + 1e-30 * np.eye(6))
    bound = np.sqrt(12.6 * g @ sigma @ g)
    assert np.max((z @ Lc.T) @ g) <= bound * (1 + 1e-12)  # no boundary point exceeds it
    z_star = Lc.T @ g / np.linalg.norm(Lc.T @ g)  # thesis (4.24) maximiser
    assert (Lc @ z_star) @ g == pytest.approx(bound, rel=1e-10)


def test_chi2_level_and_bad_p():
    assert chi2_level(0.95) == 12.6
    assert chi2_level(0.95, thesis_rounding=False) == pytest.approx(12.5916, abs=1e-4)
    for bad in (0.0, 1.0, 1.5, -0.1):
        with pytest.raises(InputError, match="p = "):
            chi2_level(bad)


def test_estimator_recursion_equals_batch():
    rng = np.random.default_rng(3)
    xs = rng.standard_normal((15, 6)) + np.linspace(0, 3, 15)[:, None]
    exact = ExpWeightedDisturbanceEstimator(0.25, covariance="exact")
    thesis = ExpWeightedDisturbanceEstimator(0.25, covariance="thesis",
                                             prior_mean=np.ones(6), prior_cov=np.eye(6))
    for k in range(1, 16):
        m_e, c_e = exact.update(xs[k - 1])
        m_t, c_t = thesis.update(xs[k - 1])
        m_b, c_b = batch_statistics(xs[:k], 0.25)
        assert np.allclose(m_e, m_b, atol=1e-12) and np.allclose(m_t, m_b, atol=1e-12)
        assert np.allclose(c_e, c_b, atol=1e-12)
    # the printed covariance recursion omits the mean shift (notes 7.3): it differs
    assert not np.allclose(c_t, c_b, atol=1e-3)
    assert np.allclose(thesis.mean, m_b)  # the prior is forgotten at k = 1

    # a kept prior (S_0 = w > 0, notes 7.3): a sample of weight w e^-lambda k at k = 0 whose
    # scatter about m_k is w e^-lambda k (Sigma_0 + (m_0 - m_k)(.)^T), in the batch form
    m0, c0, w0 = np.full(6, 0.5), 0.3 * np.eye(6), 2.0
    kept = ExpWeightedDisturbanceEstimator(0.25, covariance="exact", prior_mean=m0,
                                           prior_cov=c0, prior_weight=w0)
    for k in range(1, 16):
        m_k, c_k = kept.update(xs[k - 1])
        wp = w0 * np.exp(-0.25 * k)
        wi = np.exp(-0.25 * (k - np.arange(1, k + 1)))
        m_ref = (wp * m0 + wi @ xs[:k]) / (wp + wi.sum())
        e = xs[:k] - m_ref
        c_ref = (wp * (c0 + np.outer(m0 - m_ref, m0 - m_ref)) + (wi[:, None] * e).T @ e) / (
            wp + wi.sum())
        assert np.allclose(m_k, m_ref, atol=1e-12) and np.allclose(c_k, c_ref, atol=1e-12)


def test_open_loop_qp_meets_terminal_and_matches_cvxpy(mpc):
    import cvxpy as cp

    x0 = np.array([400, 200, 200, 0.1, 0, 0.1])
    plan = mpc.plan(0, x0)
    assert plan.ok and plan.terminal == "hard"
    assert np.allclose(plan.predicted[-1], 0.0, atol=1e-6)  # x(t_N) = x_f exactly
    # independent transcription through cvxpy: propagate the linear model step by step
    tab, s = mpc.table, mpc.settings
    dv = cp.Variable((N + 1, 3))
    cons, x = [cp.abs(dv) <= 0.1], x0
    cone = mpc.cone
    for j in range(N):
        for l in range(s.n_los):
            m = j * s.n_los + l
            x = tab.step_stm[m] @ (x + (cp.hstack([np.zeros(3), dv[j]]) if l == 0 else 0))
            if not (j == N - 1 and l == s.n_los - 1):
                cons.append(cone.A @ x <= cone.b)
    x = x + cp.hstack([np.zeros(3), dv[N]])
    cons += [cone.A @ x <= cone.b, x == 0]
    cp.Problem(cp.Minimize(cp.sum_squares(dv)), cons).solve(solver="CLARABEL")
    assert np.allclose(plan.control, dv.value, atol=1e-6)


def test_nominal_equals_zero_estimate_and_robust_is_tighter(mpc):
    x0 = np.array([400, 200, 200, 0.1, 0, 0.1])
    nom = mpc.plan(2, x0)
    same = mpc.plan(2, x0, np.zeros(6), np.zeros((6, 6)))
    assert np.allclose(nom.control, same.control)
    rob = mpc.plan(2, x0, np.zeros(6), 1e-8 * np.eye(6))
    margins = mpc.cone.margins(rob.predicted)
    assert rob.ok and np.min(margins) > 0.01  # strictly inside by the tightening


def test_scenario_input_errors():
    from proxops.scenarios.nrho import load_scenario

    with pytest.raises(InputError, match=r"simulation\.rho0_m"):
        load_scenario(overrides={"simulation": {"rho0_m": [10.0, 50.0, 0.0]}})
    with pytest.raises(InputError, match=r"controller\.p"):
        load_scenario(overrides={"controller": {"p": 1.2}})
    with pytest.raises(InputError, match=r"controller\.bogus"):
        load_scenario(overrides={"controller": {"bogus": 1}})


def test_warm_starts_same_plans_fewer_iterations():
    # warm_start "previous-step" / "shifted" (DAQP starts from step k-1's optimal working set,
    # as it is or moved one interval) must give the plans of the workspace's own warm start
    # (a strictly convex QP has one optimum), in fewer active-set iterations along a closed
    # loop than the cold first run ("workspace"), and "previous-step" in fewer than
    # "shifted" (measured on this sequence: 31 / 35 / 66)
    from dataclasses import replace

    o = nrho("4:1")
    s = ImpulsiveMpcSettings(n_intervals=N)
    tab = relative_stm_table(o, 0.5 * o.period, s.dt_s / s.n_los, 2 * N * s.n_los)
    cone = LosCone.from_half_angle(30.0, 5.0)
    mpcs = {w: ImpulsiveChanceMpc(tab, replace(s, warm_start=w), cone)
            for w in ("previous-step", "shifted", "workspace")}
    rng = np.random.default_rng(3)
    cov = _random_cov(rng) * 0.05
    x = np.array([400.0, 200.0, 200.0, 0.1, 0.0, 0.1])
    iters = {w: 0 for w in mpcs}
    for k in range(N):
        plans = {w: m.plan(k, x, None if k == 0 else np.zeros(6), None if k == 0 else cov)
                 for w, m in mpcs.items()}
        assert all(p.ok for p in plans.values())
        for w in ("previous-step", "shifted"):
            assert np.max(np.abs(plans[w].control - plans["workspace"].control)) < 1e-8
        for w, p in plans.items():
            iters[w] += p.iterations
        # the nominal one-step propagation plus a small disturbance (independent of the plans)
        x = mpcs["workspace"].predict_next_node(k, x, plans["workspace"].control[0])
        x = x + np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 2e-5, 3)])
    assert iters["previous-step"] < iters["shifted"] < iters["workspace"]
    with pytest.raises(InputError, match="warm_start"):
        ImpulsiveMpcSettings(warm_start="hot")


def test_controller_section_defaults_are_the_settings_defaults():
    # one source of truth: the scenario's [controller] defaults are the settings classes'
    from dataclasses import fields

    from proxops.control.chance.continuous import ContinuousMpcSettings
    from proxops.scenarios.nrho.config import ControllerSection

    sec = ControllerSection()
    for cls in (ImpulsiveMpcSettings, ContinuousMpcSettings):
        ref = cls()
        for f in fields(cls):
            assert getattr(sec, f.name) == getattr(ref, f.name), f.name
    assert sec.impulsive_settings() == ImpulsiveMpcSettings()
    assert sec.continuous_settings() == ContinuousMpcSettings()


def test_bench_replay_and_cvxpy_baseline(mpc):
    # proxops bench nrho: the replay times the same plans a direct call gives, and the cvxpy
    # baseline built from qp_data (with the impulsive box) solves the program DAQP solves
    from proxops.bench.nrho import _cvxpy_step, _replay

    x0 = np.array([400.0, 200.0, 200.0, 0.1, 0.0, 0.1])
    rng = np.random.default_rng(5)
    cov = _random_cov(rng) * 0.05
    steps = [(0, x0, None, None)] + [(k, x0 + np.r_[rng.normal(0, 1.0, 3), np.zeros(3)],
                                      np.zeros(6), cov) for k in (1, 2, 3)]
    stats, sols = _replay(mpc, steps)
    assert stats["n"] == 4 and stats["solved"] == 4 and stats["cpu"]["n"] == 4
    assert stats["solve_only"]["max_s"] <= stats["max_s"]
    for st, sol in zip(steps, sols, strict=True):
        assert np.allclose(sol, mpc.plan(*st).control, atol=1e-9)
    d = mpc.qp_data(*steps[2])
    z = _cvxpy_step(d)
    assert z is not None and np.all(np.abs(z) <= d["ub"] + 1e-6)
    # the soft program is flat along the terminal directions: compare the optimal costs
    cost = [0.5 * v @ d["H"] @ v + d["f"] @ v for v in (z, sols[2].ravel() / 1e-3)]
    assert cost[0] == pytest.approx(cost[1], rel=1e-5, abs=1e-6 * abs(cost[1]))
    # the box is part of the baseline's program: a 1 mm/s box binds (the optimum above
    # needs more) and is kept
    tight = {**d, "lb": -np.ones_like(d["lb"]), "ub": np.ones_like(d["ub"])}
    assert np.max(np.abs(z)) > 1.5
    z2 = _cvxpy_step(tight)
    assert z2 is not None and np.max(np.abs(z2)) <= 1.0 + 1e-6


def test_daqp_flag_4_is_optimal_inexact_with_its_violation_measured():
    """DAQP exit flag 4 (DAQP_EXIT_OPTIMAL_INEXACT: optimal after cycling, a hard constraint
    still violated by more than primal_tol) is reported by name, counted as solved, and the
    returned point's violation is measured (against the bounds and rows, computed here)."""
    from proxops.control.qp_backends import DaqpBackend

    rng = np.random.default_rng(3)
    H = np.eye(4) * 2.0
    C = rng.normal(size=(5, 4))
    lb, ub = -np.ones(4), np.ones(4)
    be = DaqpBackend(H, C, lb, ub)
    f = rng.normal(size=4)
    lower, upper = np.full(5, -np.inf), np.full(5, 0.5)
    res = be.solve(f, lower, upper)  # a real solve: flag 1, nothing measured
    assert res.ok and res.status == "optimal" and be.last_violation == 0.0
    # the point DAQP would return with flag 4: slightly outside one bound and one row
    z = res.z.copy()
    z[0] = 1.0 + 3e-6
    r = C @ z
    expect = max(z[0] - 1.0, float(np.max(r - upper)), 0.0)
    class _Flag4Model:  # stands in for daqp.Model (its methods are read-only)
        def update(self, **_kw):
            return 0

        def solve(self):
            return z, 0.0, 4, {"iterations": 900}

    be._model = _Flag4Model()
    res4 = be.solve(f, lower, upper)
    assert res4.ok and res4.status == "optimal_inexact" and res4.iterations == 900
    assert be.last_violation == pytest.approx(expect, rel=1e-12)
    assert be.last_violation >= 3e-6
    # every flag DAQP documents (and the undocumented 4) has a name, none falls back to digits
    for flag in (1, 2, 4, -1, -2, -3, -4, -5, -6, -7, -8):
        assert not DaqpBackend._FLAGS[flag].lstrip("-").isdigit()


def _solve_full(d):
    """The full program of ``qp_data`` (``min 1/2 z'Hz + f'z``, ``lb <= z <= ub`` if given,
    ``lower <= C z <= upper``) solved here in a fresh DAQP model (its first ``len(bupper) -
    rows`` constraints are bounds on the first variables): the point and the objective."""
    import daqp

    bu = np.minimum(np.concatenate([d.get("ub", np.zeros(0)), d["upper"]]), 1e30)
    bl = np.maximum(np.concatenate([d.get("lb", np.zeros(0)), d["lower"]]), -1e30)
    m = daqp.Model()
    m.settings = {"primal_tol": 1e-8, "iter_limit": 5000}
    m.setup(np.ascontiguousarray(d["H"]), np.asarray(d["f"], float),
            np.ascontiguousarray(d["C"]), bu, bl)
    z, _fval, flag, _info = m.solve()
    assert flag > 0
    z = np.asarray(z)
    return z, 0.5 * z @ d["H"] @ z + d["f"] @ z


def test_eliminated_braking_impulse_gives_the_full_programs_plans():
    """``eliminate_fixed`` (default) solves the soft program without dV_{k+N} (120 of 123
    variables); the plans and objective values equal those of the full program, built by
    ``qp_data`` and solved here, along a robust closed loop."""
    from dataclasses import replace

    o = nrho("4:1")
    s = ImpulsiveMpcSettings(n_intervals=N)
    tab = relative_stm_table(o, 0.5 * o.period, s.dt_s / s.n_los, 2 * N * s.n_los)
    cone = LosCone.from_half_angle(30.0, 5.0)
    red = ImpulsiveChanceMpc(tab, s, cone)
    full = ImpulsiveChanceMpc(tab, replace(s, eliminate_fixed=False), cone)
    rng = np.random.default_rng(5)
    cov = _random_cov(rng) * 0.05
    mean = np.array([0.0, 0.0, 0.0, 2e-5, -1e-5, 1e-5])
    x = np.array([400.0, 200.0, 200.0, 0.1, 0.0, 0.1])
    for k in range(N):
        m_k, c_k = (None, None) if k == 0 else (mean, cov)
        p = red.plan(k, x, m_k, c_k)
        q = full.plan(k, x, m_k, c_k)
        assert p.ok and q.ok
        if k >= 1:
            be = red._backend(k, "soft")[0]
            assert be.keep.size == 3 * N and np.array_equal(be.keep, np.arange(3 * N))
            assert np.all(p.control[N] == 0.0)
            d = red.qp_data(k, x, m_k, c_k)
            assert d["H"].shape == (3 * (N + 1),) * 2  # the full program
            z, fval = _solve_full(d)
            zp = p.control.ravel() * 1e3  # mm/s, the solver unit
            assert np.max(np.abs(zp - z)) < 1e-5  # mm/s (impulses ~50 mm/s)
            assert 0.5 * zp @ d["H"] @ zp + d["f"] @ zp == pytest.approx(fval, rel=1e-9,
                                                                         abs=1e-9)
        assert np.max(np.abs(p.control - q.control)) < 1e-9  # m/s
        x = full.predict_next_node(k, x, q.control[0])
        x = x + np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 2e-5, 3)])


def test_final_faces_are_the_projection_and_the_cone_mirror(mpc):
    # the faces predicted for the mirrored warm start: the active faces of the Euclidean
    # projection of rho_f onto the tightened final-sample cone, against cvxpy's projection
    import cvxpy as cp

    from proxops.control.chance.impulsive import _cone_mirror

    cone = LosCone.from_half_angle(30.0, 5.0)
    assert list(_cone_mirror(cone.A, cone.b)) == [2, 3, 0, 1, 4]  # (+y, -y) <-> (+z, -z)
    A = cone.A.copy()
    A[0, 1] *= 1.1  # no longer symmetric
    assert _cone_mirror(A, cone.b) is None
    assert not mpc._final_faces(cone.b).any()  # rho_f = 0 inside the untightened cone
    A3 = cone.A[:, :3]
    rng = np.random.default_rng(11)
    for _ in range(25):
        g = cone.b - rng.uniform(0.0, 2000.0, 5) * (rng.random(5) < 0.9)
        r = cp.Variable(3)
        prob = cp.Problem(cp.Minimize(cp.sum_squares(r)), [A3 @ r <= g])
        prob.solve(solver="CLARABEL")
        lam = prob.constraints[0].dual_value
        ref = lam > 1e-6 * np.max(lam)  # the faces with a positive multiplier
        assert np.array_equal(mpc._final_faces(g), ref), (g, lam)
        for hint in (ref, ~ref, rng.random(5) < 0.5):  # a hint only orders the search
            assert np.array_equal(mpc._final_faces(g, hint), ref), (g, hint)


def test_mirrored_warm_start_same_plans_fewer_iterations():
    # warm_start_mirror (the preset): the robust programs of a recorded closed loop (preset,
    # seed 1) re-planned from fresh workspaces with and without the mirror give the same
    # plans (one optimum; independent of the start) in fewer active-set iterations, and
    # the steps of > 100 iterations (the y/z ridge flips) go (measured: 2041 -> 759 in
    # all, 7 -> 0 such steps)
    from dataclasses import replace

    from proxops.scenarios.nrho import load_scenario, simulate
    from proxops.scenarios.nrho.mission import model

    sc = load_scenario(None, "impulsive")
    m = model(sc)
    ref = m.mpc
    calls = []
    orig = ref.plan

    def rec(*a, **kw):
        calls.append((a, kw))
        return orig(*a, **kw)

    ref.plan = rec
    try:
        simulate(sc, "robust", 1, record=False)
    finally:
        del ref.plan
    its, plans = {}, {}
    for mir in (False, True):
        mp = ImpulsiveChanceMpc(m.table, replace(sc.controller.impulsive_settings(),
                                                 warm_start_mirror=mir), sc.cone)
        ps = [mp.plan(*a, **kw) for a, kw in calls]
        assert all(p.ok for p in ps)
        its[mir] = np.array([p.iterations for p in ps])
        plans[mir] = [p.control for p in ps]
    for a, b in zip(plans[True], plans[False], strict=True):
        assert np.max(np.abs(a - b)) < 1e-9  # m/s
    assert its[True].sum() < 0.6 * its[False].sum()
    assert np.sum(its[True] > 100) < np.sum(its[False] > 100)


def test_warm_start_refused_by_daqp_is_solved_cold():
    # a working set DAQP refuses (exit flag -6, overdetermined initial set) is a bad start,
    # not a bad program: the plan is solved again from the empty set, the same plan as a
    # controller without warm start, and both attempts are recorded
    from dataclasses import replace

    from proxops.control.qp_backends import BackendResult

    o = nrho("4:1")
    s = ImpulsiveMpcSettings(n_intervals=N)
    tab = relative_stm_table(o, 0.5 * o.period, s.dt_s / s.n_los, 2 * N * s.n_los)
    cone = LosCone.from_half_angle(30.0, 5.0)
    mp = ImpulsiveChanceMpc(tab, s, cone)
    ref = ImpulsiveChanceMpc(tab, replace(s, warm_start="workspace"), cone)
    x = np.array([400.0, 200.0, 200.0, 0.1, 0.0, 0.1])
    cov = _random_cov(np.random.default_rng(4)) * 0.05
    mp.plan(0, x)
    be = mp._backend(1, "soft")[0]
    real = be.solve

    def refusing(f, lower, upper, sense=None):
        if sense is not None:
            be._setup(f)
            return BackendResult(None, False, "overdetermined_initial_set", 0, 0.0)
        return real(f, lower, upper)

    be.solve = refusing
    p = mp.plan(1, x, np.zeros(6), cov)
    q = ref.plan(1, x, np.zeros(6), cov)
    assert p.ok and p.attempts == ("overdetermined_initial_set", "optimal")
    assert np.max(np.abs(p.control - q.control)) < 1e-9


def test_compiled_tightening_equals_numpy_for_any_covariance(mpc):
    # the impulsive controller's compiled one-pass kernel against los_tightening (numpy):
    # a rank-deficient PSD covariance, a non-symmetric matrix (the same quadratic form as its
    # symmetric part), zero, both forms
    from proxops.control.chance.tightening import CompactRows

    rng = np.random.default_rng(5)
    d = mpc.step_data(2)
    cr = CompactRows(d.rows, d.mask, compiled=True)
    assert cr.compiled and d.compact.compiled  # the controller's own rows use the kernel
    L = rng.standard_normal((6, 3)) * np.array([0.1, 0.1, 0.1, 1e-4, 1e-4, 1e-4])[:, None]
    low_rank = L @ L.T
    skew = np.triu(_random_cov(rng)) * 2.0  # upper triangle only: x' S x = x' sym(S) x
    for sigma, ref_sigma in ((low_rank, low_rank), (skew, 0.5 * (skew + skew.T)),
                             (np.zeros((6, 6)), np.zeros((6, 6)))):
        for form in ("thesis", "gaussian"):
            ref = los_tightening(d.rows, d.mask, ref_sigma, mpc.alpha, form, 0.9)
            got = cr.tightening(sigma, mpc.alpha, form, 0.9)
            assert got.shape == ref.shape
            assert np.allclose(got, ref, rtol=1e-12, atol=1e-15 * np.abs(ref).max())
    with pytest.raises(InputError, match="form"):
        cr.tightening(low_rank, mpc.alpha, "worst")


def test_compiled_step_vectors_equal_the_matrix_forms(mpc):
    # plan's compiled data (free response c, LOS bounds, terminal residuals) against numpy
    # matrix products, and its post-solve check (A G dV - up, from the prediction) against
    # the solver's own rows C z
    from proxops.control.chance.impulsive import _SV, _step_vectors

    rng = np.random.default_rng(6)
    for k in (0, 3, N - 1):
        d = mpc.step_data(k)
        x = np.array([400, 200, 200, 0.1, 0, 0.1]) * rng.uniform(0.5, 1.5, 6)
        mean = rng.standard_normal(6) * 1e-4
        bt = rng.uniform(-50, 0, mpc.n_samples * 5)
        comp, w = mpc._terminal_weights()
        c, up, r = _step_vectors(d.F, d.Gdx, x, mean, mpc.A, mpc._b_tiled, bt, d.term_idx,
                                 comp, w**2, mpc.settings.x_f)
        c_ref = np.einsum("sab,b->sa", d.F, x) + np.einsum("sab,b->sa", d.Gdx, mean)
        assert np.allclose(c, c_ref, rtol=1e-13, atol=1e-12)
        up_ref = mpc._b_tiled + bt - (c_ref @ mpc.A.T).ravel()
        assert np.allclose(up, up_ref, rtol=1e-12, atol=1e-9)
        r_ref = (w**2 * (c_ref[d.term_idx][:, comp] - mpc.settings.x_f[comp])).ravel()
        assert np.allclose(r, r_ref, rtol=1e-12, atol=1e-6)
        _c2, up0, _r2 = _step_vectors(d.F, d.Gdx, x, mean, mpc.A, mpc._b_tiled, np.zeros(0),
                                      d.term_idx, comp, w**2, mpc.settings.x_f)
        assert np.allclose(up0, up_ref - bt, rtol=1e-12, atol=1e-9)  # empty: no tightening
        # the plan's vectors are these (and the solver's rows C z are A G dV)
        f, _lo, up_plan, c_plan = mpc._vectors(k, x, mean, None, "soft", None, 0, True)
        assert np.allclose(c_plan, c_ref, rtol=1e-13, atol=1e-12)
        assert np.allclose(up_plan, up_ref - bt, rtol=1e-12, atol=1e-9)  # no covariance
        assert np.allclose(f, 2.0 * _SV * (d.term_G.T @ r_ref), rtol=1e-12, atol=1e-12)
        dv = rng.uniform(-0.1, 0.1, 3 * (N + 1))
        gz = (d.G @ dv).reshape(-1, 6)
        C = mpc._backend(k, "soft")[0].rows_full
        assert np.allclose((gz @ mpc.A.T).ravel(), C @ (dv / _SV), rtol=1e-9, atol=1e-9)
