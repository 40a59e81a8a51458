"""The generic LTV reference-tracking MPC (thesis (6.35)-(6.52)) against independent computations.

Test system: the Keplerian two-body problem in inertial Cartesian coordinates (canonical units,
mu = 1), whose gravity gradient has a closed form, integrated by SciPy for the nonlinear truth;
an LTI oscillator whose Φ, Γ and drift response have matrix-exponential closed forms; and the
QP checked against cvxpy on the uncondensed (state + input variables) formulation.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from proxops.control.ltv_mpc import LtvMpc, ReferenceSamples, jacobians
from proxops.control.qp_backends import BackendResult
from proxops.validation import InputError


def kepler(t, x, u):
    """Two-body dynamics with an acceleration input, vectorized and complex-safe."""
    r = x[:, :3]
    rn3 = (r[:, 0] ** 2 + r[:, 1] ** 2 + r[:, 2] ** 2) ** 1.5
    return np.concatenate([x[:, 3:], -r / rn3[:, None] + u], axis=1)


def kepler_rhs(u_of_t):
    def rhs(t, y):
        return kepler(np.array([t]), y[None, :], u_of_t(t)[None, :])[0]
    return rhs


def circular_ref(t, radius=1.0, rate=None, inc=0.3):
    """Circular orbit of ``radius`` (rate sqrt(1/r^3) unless given), inclined by ``inc``."""
    w = radius ** -1.5 if rate is None else rate
    c, s = np.cos(w * t), np.sin(w * t)
    ci, si = np.cos(inc), np.sin(inc)
    r = radius * np.stack([c, s * ci, s * si], axis=1)
    v = radius * w * np.stack([-s, c * ci, c * si], axis=1)
    a = -radius * w**2 * np.stack([c, s * ci, s * si], axis=1)
    return np.concatenate([r, v], 1), np.concatenate([v, a], 1)


def ref_samples(mpc, t0, **kw):
    t = mpc.nodes(t0)
    x, xd = circular_ref(t, **kw)
    return ReferenceSamples(t, x, xd, np.zeros((t.size, 3)))


def make_mpc(N=10, dt=0.1, gamma=1000.0, umax=0.05, **kw):
    Q = gamma * np.diag([1.0, 1, 1, 0, 0, 0])
    return LtvMpc(kepler, 6, 3, N, dt, Q, u_min=-umax * np.ones(3), u_max=umax * np.ones(3),
                  **kw)


def test_complex_step_jacobian_matches_closed_form_gravity_gradient():
    rng = np.random.default_rng(1)
    r0 = rng.normal(size=(5, 3)) + np.array([2.0, 0.0, 0.0])
    x = np.concatenate([r0, rng.normal(size=(5, 3))], 1)
    u = rng.normal(size=(5, 3))
    A, B, f = jacobians(kepler, np.zeros(5), x, u, "complex")
    Ac, Bc, _ = jacobians(kepler, np.zeros(5), x, u, "central")
    for k in range(5):
        r = x[k, :3]
        rn = np.linalg.norm(r)
        Gg = (3 * np.outer(r, r) - rn**2 * np.eye(3)) / rn**5  # d(-r/|r|^3)/dr
        ref = np.block([[np.zeros((3, 3)), np.eye(3)], [Gg, np.zeros((3, 3))]])
        np.testing.assert_allclose(A[k], ref, atol=1e-14)
        np.testing.assert_allclose(Ac[k], ref, atol=1e-8)
        np.testing.assert_allclose(Bc[k], B[k], atol=1e-8)
        np.testing.assert_allclose(B[k], np.vstack([np.zeros((3, 3)), np.eye(3)]), atol=1e-14)
    np.testing.assert_allclose(f, kepler(np.zeros(5), x, u), rtol=1e-14)
    # control-affine shortcut: B given, only the state directions perturbed
    Bk = np.broadcast_to(np.vstack([np.zeros((3, 3)), np.eye(3)]), (5, 6, 3))
    for method in ("complex", "central"):
        A2, B2, f2 = jacobians(kepler, np.zeros(5), x, u, method,
                               input_matrix=lambda t, x: Bk)
        np.testing.assert_allclose(A2, A, atol=1e-8)
        np.testing.assert_allclose(f2, f, rtol=1e-14)
        assert B2 is Bk or np.array_equal(B2, Bk)


def test_transition_input_matrix_and_drift_match_matrix_exponential():
    # LTI damped oscillator x' = A x + B u + c with a reference x̆ = 0, ŭ = 0: the drift is c
    Ac = np.array([[0.0, 1.0], [-4.0, -0.3]])
    Bc = np.array([[0.0], [1.0]])
    c = np.array([0.2, -0.1])

    def lti(t, x, u):
        return x @ Ac.T + u @ Bc.T + c

    mpc = LtvMpc(lti, 2, 1, 5, 0.4, np.eye(2), u_min=[-1], u_max=[1], substeps=8)
    t = mpc.nodes(0.0)
    ref = ReferenceSamples(t, np.zeros((t.size, 2)), np.zeros((t.size, 2)),
                           np.zeros((t.size, 1)))
    p = mpc.predict(ref)
    aug = np.zeros((4, 4))
    aug[:2, :2], aug[:2, 2:3], aug[:2, 3] = Ac, Bc, c
    E = expm(aug * 0.4)
    for j in range(5):  # RK4 truncation with h = 0.05 s, |eig| = 2 rad/s: ~1e-6
        np.testing.assert_allclose(p.phi[j], E[:2, :2], atol=2e-6)
        np.testing.assert_allclose(p.gamma[j], E[:2, 2:3], atol=2e-6)
        np.testing.assert_allclose(p.drift[j], E[:2, 3], atol=2e-6)
    # fourth order: twice the substeps, ~16x smaller error
    fine = LtvMpc(lti, 2, 1, 5, 0.4, np.eye(2), u_min=[-1], u_max=[1], substeps=16)
    tf = fine.nodes(0.0)
    pf = fine.predict(ReferenceSamples(tf, np.zeros((tf.size, 2)), np.zeros((tf.size, 2)),
                                       np.zeros((tf.size, 1))))
    e8 = np.abs(p.phi[0] - E[:2, :2]).max()
    e16 = np.abs(pf.phi[0] - E[:2, :2]).max()
    assert 10.0 < e8 / e16 < 24.0
    # condensed blocks: F_j = Φ^j, G[j, i] = Φ^{j-i} Γ, D_j = Σ Φ^i d
    Phi, Gam, d = pf.phi[0], pf.gamma[0], pf.drift[0]
    np.testing.assert_allclose(pf.F[6:8], np.linalg.matrix_power(Phi, 4), atol=1e-12)
    np.testing.assert_allclose(pf.G[6:8, 1:2], np.linalg.matrix_power(Phi, 2) @ Gam,
                               atol=1e-12)
    np.testing.assert_allclose(pf.D[8:10], sum(np.linalg.matrix_power(Phi, i) @ d
                                               for i in range(5)), atol=1e-12)
    np.testing.assert_allclose(pf.F[6:8], np.linalg.matrix_power(E[:2, :2], 4), atol=1e-6)


def _nonlinear_errors(mpc, ref, dx0, du, rate=None):
    """Truth (SciPy) Δx at the interval ends from x̆(t0) + dx0 under ŭ + du."""
    dt = mpc.dt

    def u_of_t(t):
        return du[min(int(t // dt), mpc.N - 1)]
    t_end = ref.t[0] + dt * np.arange(1, mpc.N + 1)
    y = np.array(ref.x[0] + dx0)
    out = []
    t0 = ref.t[0]
    for j, te in enumerate(t_end):
        sol = solve_ivp(lambda t, y, j=j: kepler_rhs(lambda _: du[j])(t, y), (t0, te), y,
                        method="DOP853", rtol=1e-12, atol=1e-13)
        y = sol.y[:, -1]
        t0 = te
        out.append(y - circular_ref(np.array([te]), rate=rate)[0][0])
    return np.array(out)


def test_prediction_is_first_order_accurate_against_nonlinear_truth():
    mpc = make_mpc(N=12, dt=0.25)
    ref = ref_samples(mpc, 0.3)
    p = mpc.predict(ref)
    rng = np.random.default_rng(2)
    dx0 = rng.normal(size=6) * 1e-3
    du = rng.normal(size=(mpc.N, 3)) * 1e-3
    errs = []
    for scale in (1.0, 0.5):
        lin = (p.F @ (scale * dx0) + p.G @ (scale * du).reshape(-1) + p.D).reshape(mpc.N, 6)
        true = _nonlinear_errors(mpc, ref, scale * dx0, scale * du)
        errs.append(np.abs(lin - true).max())
        assert np.abs(lin - true).max() < 3e-2 * np.abs(true).max()
    # the remainder is second order in the perturbation: halving it quarters the error
    assert 3.0 < errs[0] / errs[1] < 5.0
    assert np.abs(p.D).max() < 1e-9  # the circular reference is consistent: no drift


def test_drift_of_an_inconsistent_reference_matches_nonlinear_truth():
    mpc = make_mpc(N=10, dt=0.2)
    rate = 1.002  # reference 0.2% faster than the circular Kepler rate
    ref = ref_samples(mpc, 0.0, rate=rate)
    p = mpc.predict(ref)
    true = _nonlinear_errors(mpc, ref, np.zeros(6), np.zeros((mpc.N, 3)), rate=rate)
    D = p.D.reshape(mpc.N, 6)
    assert np.abs(true).max() > 1e-4  # the drift is not negligible
    np.testing.assert_allclose(D, true, atol=2e-2 * np.abs(true).max())


@pytest.mark.parametrize(("solver", "scale"), [("daqp", None), ("osqp", None), ("daqp", 0.01)])
def test_condensed_qp_matches_cvxpy_on_the_uncondensed_problem(solver, scale):
    cp = pytest.importorskip("cvxpy")
    mpc = make_mpc(N=8, dt=0.3, umax=0.02, solver=solver, input_scale=scale)
    ref = ref_samples(mpc, 0.0)
    dx0 = np.array([0.01, -0.005, 0.002, 0.0, 0.003, 0.0])
    st = mpc.step(ref.x[0] + dx0, ref)
    assert st.ok
    p = mpc.predict(ref)
    X = cp.Variable((mpc.N + 1, 6))
    U = cp.Variable((mpc.N, 3))
    cons = [X[0] == dx0, cp.abs(U) <= 0.02]
    cost = 0
    for j in range(mpc.N):
        cons.append(X[j + 1] == p.phi[j] @ X[j] + p.gamma[j] @ U[j] + p.drift[j])
        cost += cp.quad_form(X[j + 1], mpc.Q) + cp.sum_squares(U[j])
    cp.Problem(cp.Minimize(cost), cons).solve(solver="CLARABEL")
    assert np.abs(U.value).max() > 0.0199  # the box is active: a real constrained case
    np.testing.assert_allclose(st.du, U.value, atol=2e-6)
    np.testing.assert_allclose(st.dx_pred, X.value[1:], atol=1e-6)
    assert np.all(np.abs(st.u) <= 0.02 + 1e-12)


def test_fixed_input_is_never_commanded_and_the_rest_still_optimal():
    mpc = make_mpc(N=8, dt=0.3, fixed_inputs=(2,))
    ref = ref_samples(mpc, 0.0)
    st = mpc.step(ref.x[0] + np.array([0.01, 0, 0.01, 0, 0, 0]), ref)
    assert st.ok
    assert np.all(st.du[:, 2] == 0.0) and st.u[2] == 0.0
    assert np.abs(st.du[:, :2]).max() > 1e-4


def test_closed_loop_tracking_on_the_nonlinear_orbit_respects_the_box():
    mpc = make_mpc(N=15, dt=0.2, umax=0.02)
    y = circular_ref(np.array([0.0]))[0][0] + np.array([0.02, 0, -0.01, 0, 0.01, 0])
    t = 0.0
    err = []
    for _ in range(60):
        ref = ref_samples(mpc, t)
        st = mpc.step(y, ref)
        assert st.ok and np.all(np.abs(st.u) <= 0.02 + 1e-12)
        sol = solve_ivp(kepler_rhs(lambda _t, u=st.u: u), (t, t + mpc.dt), y,
                        method="DOP853", rtol=1e-11, atol=1e-12)
        y, t = sol.y[:, -1], t + mpc.dt
        err.append(np.linalg.norm(y[:3] - circular_ref(np.array([t]))[0][0, :3]))
    assert err[0] > 0.01
    assert err[-1] < 1e-2 * err[0]  # converged onto the reference


def test_qp_failure_returns_the_clipped_feedforward_and_is_recorded():
    mpc = make_mpc(N=5, dt=0.2, umax=0.01)
    ref = ref_samples(mpc, 0.0)
    ref = ReferenceSamples(ref.t, ref.x, ref.xdot, np.full_like(ref.u, 0.03))

    class Broken:
        def solve(self, H, f, lb, ub):
            return BackendResult(None, False, "forced failure", 0, 0.0)
    mpc._qp = Broken()
    st = mpc.step(ref.x[0] + 0.01, ref)
    assert not st.ok and st.status == "forced failure"
    np.testing.assert_allclose(st.u, 0.01)  # ŭ = 0.03 clipped to the box
    assert np.all(st.du == 0.0)


def test_bad_input_is_rejected_before_any_work():
    Q = np.eye(6)
    with pytest.raises(InputError, match="Q"):
        LtvMpc(kepler, 6, 3, 5, 0.1, -Q, u_min=-np.ones(3), u_max=np.ones(3))
    with pytest.raises(InputError, match="u_min"):
        LtvMpc(kepler, 6, 3, 5, 0.1, Q, u_min=np.ones(3), u_max=np.ones(3))
    with pytest.raises(InputError, match="fixed_inputs"):
        LtvMpc(kepler, 6, 3, 5, 0.1, Q, u_min=-np.ones(3), u_max=np.ones(3),
               fixed_inputs=(0, 1, 2))
    with pytest.raises(InputError, match="solver"):
        LtvMpc(kepler, 6, 3, 5, 0.1, Q, u_min=-np.ones(3), u_max=np.ones(3), solver="piqp")
    mpc = make_mpc(N=5)
    ref = ref_samples(mpc, 0.0)
    with pytest.raises(InputError, match=r"reference\.x"):
        mpc.step(np.zeros(6), ReferenceSamples(ref.t, ref.x[:-1], ref.xdot, ref.u))
