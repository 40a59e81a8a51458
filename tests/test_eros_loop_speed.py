"""The exact shortcuts of the Eros closed loop (issue 14 §4) against the plain per-step path.

Each shortcut must leave the closed loop unchanged, so each is compared with the path it
replaces, which stays in the code as the reference:

* :meth:`LtvMpc.discretize` + :meth:`LtvMpc.step_in` (one linearization and integration over
  the union of several steps' horizons) against :meth:`LtvMpc.step` on each horizon alone, on
  the two-body test system of tests/test_ltv_mpc.py with a reference that varies in time;
* the scheduler's shared attitude model (``GncLoop.reuse_attitude_model``) and its
  one-thread BLAS (``GncLoop.blas_one_thread``) against the per-step attitude guidance and
  MPC with the default BLAS threads, over whole orbit-MPC periods with both UKFs: truth
  state, commands, torques and angles equal bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from proxops.control.ltv_mpc import LtvMpc, ReferenceSamples
from proxops.scenarios.eros.mission import build_loop
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.validation import InputError


def kepler(t, x, u):
    """Two-body dynamics with an acceleration input (mu = 1), vectorized."""
    r = x[:, :3]
    rn3 = (r[:, 0] ** 2 + r[:, 1] ** 2 + r[:, 2] ** 2) ** 1.5
    return np.concatenate([x[:, 3:], -r / rn3[:, None] + u], axis=1)


def make_mpc(N=6, dt=0.25, umax=0.05, substeps=2):
    Q = 1000.0 * np.diag([1.0, 1, 1, 0, 0, 0])
    return LtvMpc(kepler, 6, 3, N, dt, Q, u_min=-umax * np.ones(3), u_max=umax * np.ones(3),
                  substeps=substeps)


def _ref(t: np.ndarray) -> ReferenceSamples:
    # an inclined circular orbit of radius 1.1 off its Keplerian rate, with a varying ŭ
    w, ci, si = 1.1 ** -1.5 * 1.02, np.cos(0.4), np.sin(0.4)
    c, s = np.cos(w * t), np.sin(w * t)
    x = 1.1 * np.stack([c, s * ci, s * si, -w * s, w * c * ci, w * c * si], axis=1)
    xd = 1.1 * np.stack([-w * s, w * c * ci, w * c * si, -w * w * c, -w * w * s * ci,
                         -w * w * s * si], axis=1)
    u = 0.01 * np.stack([np.sin(t), np.cos(2 * t), 0.5 * np.sin(3 * t)], axis=1)
    return ReferenceSamples(t, x, xd, u)


def test_step_in_a_shared_discretization_equals_the_step_on_its_own_horizon():
    # two controllers: each QP solver warm-starts from its own previous working set
    mpc, other = make_mpc(), make_mpc()
    steps = 5
    t_all = mpc.nodes(0.0, mpc.N + steps - 1)
    model = other.discretize(_ref(t_all))
    assert model.intervals == mpc.N + steps - 1
    rng = np.random.default_rng(3)
    s = 2 * mpc.M
    for i in range(steps):
        t_i = mpc.nodes(i * mpc.dt)
        np.testing.assert_array_equal(t_all[s * i:s * i + t_i.size], t_i)
        ref_i = _ref(t_i)
        x0 = ref_i.x[0] + rng.normal(0, 0.01, 6)
        alone = mpc.step(x0, ref_i)
        shared = other.step_in(x0, model, i)
        assert alone.ok and shared.ok
        assert np.abs(alone.du).max() > 1e-4  # the QP is active
        for a, b in ((alone.u, shared.u), (alone.du, shared.du), (alone.u_ff, shared.u_ff),
                     (alone.dx_pred, shared.dx_pred)):
            np.testing.assert_array_equal(a, b)
        # the shared Φ of interval i + j is the step's own (independent prediction)
        pred = mpc.predict(ref_i)
        np.testing.assert_array_equal(model.phi[i:i + mpc.N], pred.phi)
        np.testing.assert_array_equal(model.gamma[i:i + mpc.N], pred.gamma)
        np.testing.assert_array_equal(model.drift[i:i + mpc.N], pred.drift)


def test_shared_discretization_refuses_bad_spans_before_any_work():
    mpc = make_mpc(N=6, dt=0.25, substeps=2)
    with pytest.raises(InputError, match="intervals"):
        mpc.nodes(0.0, 5)
    with pytest.raises(InputError, match="intervals"):
        mpc.nodes(0.0, 7.5)
    with pytest.raises(InputError, match=r"reference\.t"):
        mpc.discretize(_ref(mpc.nodes(0.0)[:-2]))
    model = mpc.discretize(_ref(mpc.nodes(0.0, 8)))
    with pytest.raises(InputError, match="first"):
        mpc.step_in(np.zeros(6), model, 3)  # intervals 3..8 of 0..7
    with pytest.raises(InputError, match="first"):
        mpc.step_in(np.zeros(6), model, -1)


@pytest.mark.parametrize("controller", ["learning", "keplerian"])
def test_shared_attitude_model_leaves_the_closed_loop_unchanged(controller):
    logs = {}
    for reuse in (False, True):
        cfg = ErosRunConfig(inclination_deg=60.0, days=0.01, navigation="ukf",
                            controller=controller)
        loop, y = build_loop(cfg)
        loop.reuse_attitude_model = loop.blas_one_thread = reuse
        t = 0.0
        for _ in range(2):
            y = loop.orbit_period(t, y)
            t += loop.om.mpc.dt
        lg = loop.log
        assert len(lg.attitude_model_s) == (2 if reuse else 0)  # the shared path ran
        logs[reuse] = (y, np.array(lg.u), np.array(lg.torque), np.array(lg.euler),
                       loop.am.T_act.copy())
    assert np.abs(logs[False][2]).max() > 1e-5  # the attitude loop is active
    for a, b in zip(logs[False], logs[True]):
        np.testing.assert_array_equal(a, b)


def test_loop_profile_example_accounts_for_disjoint_parts():
    from example_module import load_example

    res = load_example("eros_loop_profile").profile(days=0.004)
    parts = ("truth", "navigation (all)", "attitude MPC model (per period)",
             "attitude MPC (shared model)", "attitude guidance", "orbit MPC", "orbit guidance",
             "logging")
    assert set(parts) <= set(res)  # the shared attitude path is the one that ran
    assert "attitude MPC (per step)" not in res
    inner = sum(res[k] for k in ("attitude UKF", "orbit UKF", "landmarks", "star tracker",
                                 "gyro"))
    assert 0 < inner <= res["navigation (all)"]
    assert 0 < sum(res[k] for k in parts) <= res["total"]
