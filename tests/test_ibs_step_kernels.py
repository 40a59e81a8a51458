"""The compiled step of the IBS mission (issue 10, performance) against the numpy code it
replaced: the same trajectory to the last bit.

The reference step below is the previous implementation of ``IbsMission.step`` (plain numpy:
``measured_state``, one ``IbsTruth.propagate_vector`` per piece, ``np.linalg.solve``), kept
here as the oracle. Both run from the same checkpoint; every state, counter and recorded
value must be identical. The kernels are also checked one by one against their formulas.
"""

import itertools
import math

import numpy as np
import pytest

from proxops.astro.constants import DAY, G0, R_EARTH
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.scenarios.ibs_deorbit.step_kernels import (
    mismatch,
    navigate,
    sense,
    target_squared_norms,
)
from proxops.sim.truth.ibs import input_vector, interval_pieces, propagate_interval_reference

_TU = 60.0
_MIN_PIECE_S = 1e-6


def _reference_step(self: IbsMission) -> None:
    """The numpy step of IbsMission before the compiled kernels (main 4fbae10), verbatim in
    its arithmetic."""
    p, c, tun = self.params, self.counters, self.tuning
    t_c = p.t_c
    x_true, x_meas = self.measured_state()
    in_x = bool(np.all(self._x_rows @ x_true <= self._x_rhs))  # X.contains(x, tol=1e-9)
    c.outside_x += not in_x
    nav = tun.disturbances.navigation
    if nav is None:
        x_ctrl = x_meas
    else:
        x_ctrl = (x_meas.copy() if self._x_prior is None
                  else self._x_prior + nav.L @ (x_meas - self._x_prior))
        err = np.abs(x_ctrl - x_true)
        c.nav_error_max = np.maximum(c.nav_error_max, err)
        c.nav_error_usage_max = np.maximum(c.nav_error_usage_max, err / nav.e_sup)
    if self._prev is not None:
        xc0, xt0, u0, A, B, W, W_proc = self._prev
        w_hat = x_ctrl - (A @ xc0 + B @ u0)
        w_true = x_true - (A @ xt0 + B @ u0)
        c.w_usage_max = np.maximum(c.w_usage_max, np.abs(w_hat) / W)
        g = p.drag_feedforward_gain
        if g > 0.0:
            d_res = np.linalg.solve(B[3:6], w_hat[3:6])
            self._d_hat = float(np.clip(self._d_hat + g * d_res[1], -self._drag_lim,
                                        self._drag_lim))
        c.w_truth_usage_max = np.maximum(c.w_truth_usage_max, np.abs(w_true) / W_proc)
    if p.detumble_gain > 0.0:  # (the rate frame of session 7 added: the preset's "lvlh")
        h = self.target_momentum_clvlh(relative=p.detumble_rate_frame == "lvlh")
        lim = p.detumble_max_offset
        x_r = np.zeros(6)
        x_r[0] = np.clip(p.detumble_gain * h[2], -lim, lim)
        x_r[2] = np.clip(-p.detumble_gain * h[0], -lim, lim)
        tun.mpc.set_reference(x_r)
    u_model, info = tun.mpc.step(x_ctrl)
    c.qp_fallbacks += bool(info.fallback)
    u = u_model / _TU**2
    if p.drag_feedforward_gain > 0.0:
        u = u.copy()
        u[1] -= self._d_hat / _TU**2
    m_minus = float(self.y[19])
    f_ict = p.f_itt * (1.0 + m_minus / p.m_t) - m_minus * u[1]
    if not 0.0 <= f_ict <= p.f_ict_max:
        c.ict_saturations += 1
        f_ict = min(max(f_ict, 0.0), p.f_ict_max)
    noise = self.rng.uniform(-p.beam_noise_fraction, p.beam_noise_fraction)
    beam_scale = 1.0 + noise if p.beam_noise_on in ("target", "both") else 1.0
    f_ict_actual = f_ict + (noise * p.f_itt if p.beam_noise_on in ("chaser", "both") else 0.0)
    u_max = p.f_cg / m_minus
    pulses = []
    u_applied = np.zeros(3)
    u_applied[1] = (p.f_itt * (1.0 + m_minus / p.m_t) - f_ict) / m_minus
    thresholds = [max(tun.no_fire_s, t) for t in tun.disturbances.thruster_on_times_s]
    for axis, k in ((0, 0), (2, 1)):
        u_k = u[axis]
        ratio = min(abs(u_k) / u_max, 1.0)
        width = t_c * ratio
        if width >= thresholds[k] and width > 0.0:
            t_on, t_off = 0.5 * (t_c - width), 0.5 * (t_c + width)
            if t_on < _MIN_PIECE_S:
                t_on, t_off = 0.0, t_c
            pulses.append((axis, t_on, t_off, np.sign(u_k) * p.f_cg))
            c.firings[k] += 1
            c.fuel_cg_kg[k] += p.f_cg * width / (G0 * p.isp_cg)
            u_applied[axis] = np.sign(u_k) * ratio * u_max
    mdot_ion = (p.f_itt + f_ict_actual) / (G0 * p.isp_ib)
    c.fuel_ion_kg += mdot_ion * t_c
    cuts = [0.0]
    for pt in sorted({t_c, *[pt for pl in pulses for pt in pl[1:3]]}):
        if pt - cuts[-1] >= _MIN_PIECE_S:
            cuts.append(pt)
        elif pt == t_c:
            cuts[-1] = t_c
    for a, b in itertools.pairwise(cuts):
        if b - a <= 0.0:
            continue
        mid = 0.5 * (a + b)
        thrust = np.array([0.0, p.f_itt - f_ict_actual, 0.0])
        mdot = mdot_ion
        for axis, t_on, t_off, level in pulses:
            if t_on <= mid <= t_off:
                thrust[axis] += level
                mdot += p.f_cg / (G0 * p.isp_cg)
        self.y = self.truth.propagate_vector(self.t + a, self.y, self.t + b,
                                             input_vector(thrust, mdot, beam_scale))
    w = self.y[16:19]
    rate = math.degrees(math.sqrt(float(w @ w)))
    c.max_rate_deg_s = max(c.max_rate_deg_s, rate)
    f_b, _ = self.truth.beam_force_torque(self.y)
    self.recorder.append(
        t_days=self.t / DAY, mean_altitude_km=self.mean_altitude_km,
        altitude_km=(float(np.linalg.norm(self.y[6:9])) - R_EARTH) / 1e3,
        x=x_true, x_meas=x_meas, x_ctrl=x_ctrl, u=u_model, u_applied=u_applied.copy(),
        f_ict=f_ict_actual,
        on_time_x=next((pl[2] - pl[1] for pl in pulses if pl[0] == 0), 0.0),
        on_time_z=next((pl[2] - pl[1] for pl in pulses if pl[0] == 2), 0.0),
        in_x=in_x, qp_s=info.solve_time, fallback=bool(info.fallback),
        cost=info.cost, beam_force=float(np.linalg.norm(f_b)), target_rate_deg_s=rate,
        chaser_mass=float(self.y[19]), tuning=tun.index, beam_scale=beam_scale,
        fuel_ion_kg=c.fuel_ion_kg, fuel_cg_radial_kg=float(c.fuel_cg_kg[0]),
        fuel_cg_out_of_plane_kg=float(c.fuel_cg_kg[1]),
    )
    model = tun.design.model
    if nav is not None:
        u_filter = u_applied * _TU**2
        if p.drag_feedforward_gain > 0.0 and p.drag_feedforward_in_navigation:
            u_filter[1] += self._d_hat
        self._x_prior = model.A @ x_ctrl + model.B @ u_filter
    self._prev = (x_ctrl, x_true, u_model, model.A, model.B, tun.disturbances.W.radius,
                  self._w_proc)
    self.t += t_c
    c.steps += 1
    self.mean_altitude_km = self._update_mean_altitude()


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """Two missions at the same checkpoint after 30 steps (the zenit2 preset, with the
    truth's target attitude: the numpy oracle above predates the attitude EKF, whose own
    tests are tests/test_ibs_target_attitude_estimate.py)."""
    sc = load_scenario(preset="zenit2",
                       overrides={"parameters": {"target_attitude_source": "truth"}})
    m = IbsMission(sc)
    for _ in range(30):
        m.step()
    path = tmp_path_factory.mktemp("kern") / "m.ckpt"
    m.save(path)
    return sc, m, IbsMission.load(path, sc)


def test_compiled_step_repeats_the_numpy_step_bit_for_bit(pair):
    """120 steps (4 h, ~300 pulses' worth of pieces) of each path from one checkpoint."""
    _, fast, ref = pair
    assert fast.params.navigation == "kalman" and fast.params.drag_feedforward_gain > 0.0
    assert fast.params.detumble_gain > 0.0
    for _ in range(120):
        fast.step()
        _reference_step(ref)
        assert np.array_equal(fast.y, ref.y)
    cf, cr = fast.counters, ref.counters
    assert cf.firings.sum() > 50  # the pulses (and their pieces) were exercised
    for name in ("outside_x", "qp_fallbacks", "ict_saturations", "fuel_ion_kg",
                 "max_rate_deg_s", "steps"):
        assert getattr(cf, name) == getattr(cr, name), name
    for name in ("firings", "fuel_cg_kg", "w_usage_max", "w_truth_usage_max",
                 "nav_error_max", "nav_error_usage_max"):
        assert np.array_equal(getattr(cf, name), getattr(cr, name)), name
    assert fast._d_hat == ref._d_hat and fast._d_hat != 0.0
    assert np.array_equal(fast._x_prior, ref._x_prior)
    assert fast.truth.n_rhs == ref.truth.n_rhs and fast.truth.h_next == ref.truth.h_next
    a, b = fast.recorder.as_dict(), ref.recorder.as_dict()
    for key in a:
        if key != "qp_s":  # the solver's wall time
            assert np.array_equal(a[key], b[key]), key


@pytest.mark.parametrize(("pulses", "n_pieces"), [
    ([], 1),
    ([(0, 59.9, 60.1, 0.5)], 3),
    ([(0, 59.9, 60.1, -0.5), (2, 59.95, 60.05, 0.5)], 5),
    ([(0, 0.0, 120.0, 0.5), (2, 59.0, 61.0, -0.5)], 3),  # saturated: no zero-length piece
    ([(0, 59.9, 60.1, 0.5), (2, 59.9 + 2e-7, 60.1 - 2e-7, 0.5)], 3),  # edges < 1 us merged
    ([(0, 59.9, 60.1, 0.5), (2, 59.9, 60.1, -0.5)], 3),  # the same edges: once
])
def test_interval_equals_the_piecewise_reference(pair, pulses, n_pieces):
    """The compiled interval = the Python loop of propagate_vector calls, bit for bit (state,
    next step size, right-hand-side count), and the piece count of the 1-us merge rule."""
    m = pair[1]
    truth, y0 = m.truth, m.y.copy()
    arr = np.array(pulses, dtype=float).reshape(len(pulses), 4)
    args = (1.0e6, y0, 120.0, 0.0123, 1.1e-6, arr, 3.3e-4, 1.02)
    h0, n0 = truth.h_next, truth.n_rhs
    y_fast = truth.propagate_interval(*args)
    h_fast, n_fast = truth.h_next, truth.n_rhs - n0
    truth.h_next = h0
    n1 = truth.n_rhs
    y_ref = propagate_interval_reference(truth, *args)
    assert np.array_equal(y_fast, y_ref)
    assert n_fast > 12 * n_pieces  # at least one 12-stage step per piece
    assert truth.h_next == h_fast and truth.n_rhs - n1 == n_fast
    truth.h_next = h0
    assert np.array_equal(y0, m.y)  # the input state is not modified
    cuts = interval_pieces(120.0, arr)
    assert len(cuts) - 1 == n_pieces and cuts[0] == 0.0 and cuts[-1] == 120.0
    assert abs(np.linalg.norm(y_fast[12:16]) - 1.0) < 1e-15


def test_sense_uses_the_generator_uniform_formula(pair):
    """sense() with six draws of rng.random = measured_state's two rng.uniform(-s, s, 3)."""
    m = pair[1]
    rng_a, rng_b = np.random.default_rng(7), np.random.default_rng(7)
    m.rng = rng_a
    x_ref, xm_ref = m.measured_state()
    x, xm, in_x = sense(m.y, np.asarray(m.params.r_ref, float), m.sensor_r, m.sensor_v,
                        rng_b.random(6), _TU, m._x_rows, m._x_rhs)
    assert np.array_equal(x, x_ref) and np.array_equal(xm, xm_ref)
    assert rng_a.random() == rng_b.random()  # the same number of draws
    assert in_x == m.tuning.design.X.contains(x_ref, tol=1e-9)
    far = m.y.copy()
    far[6:9] += 50.0 * far[0:3] / np.linalg.norm(far[0:3])  # 50 m radially: outside X
    assert not sense(far, np.asarray(m.params.r_ref, float), m.sensor_r, m.sensor_v,
                     rng_b.random(6), _TU, m._x_rows, m._x_rhs)[2]


def test_navigate_and_mismatch_against_their_formulas():
    rng = np.random.default_rng(3)
    L = np.asfortranarray(rng.uniform(0, 0.5, (6, 6)))
    A = rng.normal(size=(6, 6))
    B = rng.normal(size=(6, 3))
    ym, xt, xp = rng.normal(size=(3, 6))
    e_sup = rng.uniform(0.5, 2.0, 6)
    err_max, usage = np.full(6, 0.3), np.zeros(6)
    x_hat = navigate(ym, xt, xp, L, e_sup, err_max, usage)
    np.testing.assert_allclose(x_hat, xp + L @ (ym - xp), rtol=0, atol=1e-14)
    np.testing.assert_allclose(err_max, np.maximum(0.3, np.abs(x_hat - xt)), rtol=0, atol=0)
    np.testing.assert_allclose(usage, np.abs(x_hat - xt) / e_sup, rtol=0, atol=0)
    xc0, xt0 = rng.normal(size=(2, 6))
    u0 = rng.normal(size=3)
    W, Wp = rng.uniform(1, 2, 6), rng.uniform(0.5, 1, 6)
    wu, wt = np.zeros(6), np.zeros(6)
    d, _ = mismatch(x_hat, xt, xc0, xt0, u0, A, B, W, Wp, wu, wt, 0.25, 0.01, 10.0)
    w_hat = x_hat - A @ xc0 - B @ u0
    np.testing.assert_allclose(wu, np.abs(w_hat) / W, rtol=1e-12)
    np.testing.assert_allclose(wt, np.abs(xt - A @ xt0 - B @ u0) / Wp, rtol=1e-12)
    # B_v d = w_hat_v: the along-track component of the least-squares (here exact) solution
    d_res = np.linalg.lstsq(B[3:6], w_hat[3:6], rcond=None)[0]
    assert d == pytest.approx(0.01 + 0.25 * d_res[1], rel=1e-10)
    assert mismatch(x_hat, xt, xc0, xt0, u0, A, B, W, Wp, wu, wt, 0.25, 0.01, 1e-3)[0] in (
        1e-3, -1e-3)  # clipped to the drag bound
    assert mismatch(x_hat, xt, xc0, xt0, u0, A, B, W, Wp, wu, wt, 0.0, 0.01, 10.0)[0] == 0.01


def test_target_squared_norms_are_numpys_dot_products():
    """The three squared norms of the step (session 12) equal numpy's ``v @ v`` of the
    target's position, velocity and rate, bit for bit, over magnitudes 1e-4 to 1e7."""
    rng = np.random.default_rng(11)
    for _ in range(20000):
        y = rng.normal(size=20) * 10.0 ** rng.uniform(-4.0, 7.0, 20)
        r, v, w = y[6:9], y[9:12], y[16:19]
        assert target_squared_norms(y) == (float(r @ r), float(v @ v), float(w @ w))
