"""The target-attitude MEKF (:mod:`proxops.estimation.attitude`, issue 10 session 8).

Checked against independent computations:

* torque-free axisymmetric body: the prediction against the closed-form solution
  ``R(t) = Rot(h_I, |H| t / I_1) R_0 Rot(e_3, (1 - I_3/I_1) omega_3 t)``;
* a constant inertial torque on a sphere-like (isotropic) body: ``omega`` grows linearly;
* Monte Carlo: the error of the filter against its own covariance (mean NEES within the
  chi-square interval) on a truth integrated here (vectorised RK4 at 1 s, white torque noise,
  force with an unknown COM offset), and the offset converges (the body turns, so every
  body component of it comes across the force in turn).
"""

import math

import numba as nb
import numpy as np
import pytest
from scipy.stats import chi2

from proxops import InputError
from proxops.estimation import attitude as att
from proxops.estimation.attitude import (
    RigidBodyAttitudeFilter,
    attitude_error,
    quat_exp,
    rotate_body,
)

I_ZENIT = np.array([1.2e5, 1.2e5, 1.5e4])  # Zenit-2-like cylinder [kg m^2]


def _axis_angle_dcm(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula (independent of the module's quaternions)."""
    u = axis / np.linalg.norm(axis)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _dcm(q: np.ndarray) -> np.ndarray:
    """Body -> inertial of ``q_I^B`` (Hamilton, scalar first); a batch on the first axes."""
    w, x, y, z = np.moveaxis(np.asarray(q), -1, 0)
    return np.moveaxis(np.array([
        [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]]), (0, 1),
        (-2, -1))


@pytest.mark.parametrize("max_step_s, tol", [(5.0, 2e-5), (1.0, 1e-7)])
def test_torque_free_axisymmetric_prediction_matches_the_closed_form(max_step_s, tol):
    """RK4 converges to the closed form at 4th order (5 s -> 1 s: 625 x smaller error)."""
    q0 = np.array([0.5, 0.5, 0.5, 0.5])
    w0 = np.radians([0.15, -0.05, 0.8])  # nutating: omega not along a principal axis
    f = RigidBodyAttitudeFilter(I_ZENIT, q0, w0, attitude_sigma=0.01, rate_sigma0=0.01,
                                com_sigma0=0.0, torque_psd=0.0, max_step_s=max_step_s)
    R0 = _dcm(q0)
    H_i = R0 @ (I_ZENIT * w0)
    w_p = np.linalg.norm(H_i) / I_ZENIT[0]
    w_r = (1.0 - I_ZENIT[2] / I_ZENIT[0]) * w0[2]
    t = 0.0
    for _ in range(30):
        f.predict(120.0)
        t += 120.0
        R = _axis_angle_dcm(H_i, w_p * t) @ R0 @ _axis_angle_dcm(np.array([0, 0, 1.0]), w_r * t)
        np.testing.assert_allclose(_dcm(f.q), R, atol=tol)
        np.testing.assert_allclose(R @ (I_ZENIT * f.omega), H_i, atol=tol * np.linalg.norm(H_i))


def test_constant_torque_on_an_isotropic_body_spins_it_up_linearly():
    inertia = np.full(3, 2.0e4)
    f = RigidBodyAttitudeFilter(inertia, [1, 0, 0, 0], [0, 0, 0], 0.01, 0.01, 0.0, 0.0)
    m_i = np.array([0.0, 0.0, 0.3])
    f.predict(600.0, torque_inertial=m_i)
    # about a fixed axis: omega = M t / I (body z stays along inertial z)
    np.testing.assert_allclose(f.omega, m_i * 600.0 / inertia, rtol=1e-12, atol=1e-15)
    angle = 0.5 * 0.3 / 2.0e4 * 600.0**2
    np.testing.assert_allclose(_dcm(f.q), _axis_angle_dcm(m_i, angle), atol=1e-10)


def _truth_rhs(q, w, inertia, f_i, d, tau_w):
    """Rigid body under F_I applied at the offset COM (written here, batch of runs)."""
    R = _dcm(q)
    f_b = np.einsum("nji,j->ni", R, f_i)
    tau = np.cross(f_b, d) + tau_w
    qd = 0.5 * np.stack([
        -q[:, 1] * w[:, 0] - q[:, 2] * w[:, 1] - q[:, 3] * w[:, 2],
        q[:, 0] * w[:, 0] + q[:, 2] * w[:, 2] - q[:, 3] * w[:, 1],
        q[:, 0] * w[:, 1] - q[:, 1] * w[:, 2] + q[:, 3] * w[:, 0],
        q[:, 0] * w[:, 2] + q[:, 1] * w[:, 1] - q[:, 2] * w[:, 0]], axis=1)
    wd = (tau - np.cross(w, inertia * w)) / inertia
    return qd, wd


def _monte_carlo(n_runs=40, n_steps=40, t_c=120.0, torque_psd=1e-3):
    rng = np.random.default_rng(7)
    inertia = I_ZENIT
    sigma, s_w, s_d = math.radians(1.0), math.radians(0.3), 0.5
    f_i = np.array([0.0, -0.03, 0.0])  # the beam: 30 mN along -y (held)
    q = np.stack([quat_exp(rng.normal(0.0, 2.0, 3)) for _ in range(n_runs)])
    w = rng.normal(0.0, s_w, (n_runs, 3))
    d = rng.normal(0.0, s_d, (n_runs, 3))
    filters = [None] * n_runs
    q_first = None
    nees = np.zeros((n_steps, n_runs))
    h = 1.0
    for step in range(-1, n_steps):
        q_m = [rotate_body(q[k], rng.normal(0.0, sigma, 3)) for k in range(n_runs)]
        for k in range(n_runs):
            if step == 0:  # started from the first two samples
                filters[k] = RigidBodyAttitudeFilter.from_two_measurements(
                    inertia, q_first[k], q_m[k], t_c, sigma, 1e-4, s_d, torque_psd)
            elif step > 0:
                filters[k].update(q_m[k])
            if step >= 0:
                flt = filters[k]
                e = np.concatenate([attitude_error(flt.q, q[k]), w[k] - flt.omega,
                                    d[k] - flt.d])
                nees[step, k] = e @ np.linalg.solve(flt.P, e)
                flt.predict(t_c, force_inertial=f_i)
        q_first = q_m
        for _ in range(int(t_c / h)):  # truth: RK4 at 1 s, white torque noise held per step
            tau_w = rng.normal(0.0, math.sqrt(torque_psd / h), (n_runs, 3))
            k1 = _truth_rhs(q, w, inertia, f_i, d, tau_w)
            k2 = _truth_rhs(q + 0.5 * h * k1[0], w + 0.5 * h * k1[1], inertia, f_i, d, tau_w)
            k3 = _truth_rhs(q + 0.5 * h * k2[0], w + 0.5 * h * k2[1], inertia, f_i, d, tau_w)
            k4 = _truth_rhs(q + h * k3[0], w + h * k3[1], inertia, f_i, d, tau_w)
            q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            w = w + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            q /= np.linalg.norm(q, axis=1, keepdims=True)
    return nees, filters, d, f_i


@pytest.fixture(scope="module")
def mc():
    return _monte_carlo()


def test_error_is_consistent_with_the_covariance(mc):
    nees, _, _, _ = mc
    n_runs = nees.shape[1]
    lo, hi = chi2.ppf([0.0025, 0.9975], 9 * n_runs) / n_runs
    mean = nees.mean(axis=1)
    inside = (mean >= lo) & (mean <= hi)
    assert inside.mean() >= 0.9, (mean, lo, hi)
    # and over all instants together (a biased filter fails this even if each instant is close)
    lo_all, hi_all = chi2.ppf([0.0025, 0.9975], 9 * nees.size) / nees.size
    assert lo_all * 0.97 <= nees.mean() <= hi_all * 1.03, nees.mean()


def test_the_com_offset_is_estimated(mc):
    _, filters, d, _ = mc
    # after 80 min the rate and offset errors are well below their priors
    s_d = np.array([math.sqrt(f.P[6:9, 6:9].trace() / 3) for f in filters])
    assert np.median(s_d) < 0.5
    err = np.array([np.linalg.norm(f.d - dk) for f, dk in zip(filters, d, strict=True)])
    assert np.median(err) < 0.6 * np.median(np.linalg.norm(d, axis=1))


@pytest.mark.parametrize("kwargs, field", [
    ({"inertia": [1.0, -1.0, 1.0]}, "inertia"),
    ({"q0": [1.0, 0.1, 0.0, 0.0]}, "q0"),
    ({"attitude_sigma": 0.0}, "attitude_sigma"),
    ({"rate_sigma0": float("nan")}, "rate_sigma0"),
    ({"com_sigma0": -1.0}, "com_sigma0"),
    ({"torque_psd": -1.0}, "torque_psd"),
    ({"com_psd": 1e-9}, "com_psd"),
    ({"max_step_s": 0.0}, "max_step_s"),
])
def test_bad_input_names_the_field(kwargs, field):
    args = {"inertia": I_ZENIT, "q0": [1, 0, 0, 0], "omega0": [0, 0, 0],
            "attitude_sigma": 0.01, "rate_sigma0": 0.01, "com_sigma0": 0.0, "torque_psd": 0.0}
    args.update(kwargs)
    with pytest.raises(InputError) as exc:
        RigidBodyAttitudeFilter(**args)
    assert exc.value.field == field


# --------------------------------------------------------------------------- bit-for-bit
_deriv, _jacobian, _turn = att._deriv, att._jacobian, att._turn  # the model's kernels


@nb.njit(cache=True)
def _predict_first_form(q, w, d, P, inertia, f_i0, m_i0, dt, max_step, q_torque, q_com,
                        omega_f, cov_step):
    """The filter's prediction as first written (session 8: array expressions on
    ``_deriv`` and ``_turn``, six turns per RK4 sub-step), the reference of the compiled
    allocation-free form's bit-for-bit test."""
    rate = math.sqrt(omega_f[0] ** 2 + omega_f[1] ** 2 + omega_f[2] ** 2)
    axis = omega_f / rate if rate > 0.0 else omega_f
    # sub-steps no longer than max_step, nor than 0.1 rad of rotation (RK4); covariance steps
    # no longer than cov_step, nor than 0.3 rad (the truncated transition's accuracy)
    w_n = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
    n_sub = max(1, int(math.ceil(dt / max_step - 1e-12)),  # noqa: RUF046 (numba)
                int(math.ceil(dt * w_n / 0.1 - 1e-12)))  # noqa: RUF046
    h = dt / n_sub
    per_cov = max(1, min(int(cov_step / h + 1e-9),
                         int(0.3 / (w_n * h)) if w_n > 0.0 else n_sub))
    eye = np.eye(9)
    j = 0
    F0 = _jacobian(q, w, d, inertia, f_i0, m_i0)
    while j < n_sub:
        m = min(per_cov, n_sub - j)
        hc = m * h
        for _ in range(m):  # RK4 on (q, omega), eqs. of the module docstring
            t0 = j * h
            f_i = _turn(f_i0, axis, rate, t0)
            m_i = _turn(m_i0, axis, rate, t0)
            f_m = _turn(f_i0, axis, rate, t0 + 0.5 * h)
            m_m = _turn(m_i0, axis, rate, t0 + 0.5 * h)
            f_e = _turn(f_i0, axis, rate, t0 + h)
            m_e = _turn(m_i0, axis, rate, t0 + h)
            k1q, k1w = _deriv(q, w, d, inertia, f_i, m_i)
            k2q, k2w = _deriv(q + 0.5 * h * k1q, w + 0.5 * h * k1w, d, inertia, f_m, m_m)
            k3q, k3w = _deriv(q + 0.5 * h * k2q, w + 0.5 * h * k2w, d, inertia, f_m, m_m)
            k4q, k4w = _deriv(q + h * k3q, w + h * k3w, d, inertia, f_e, m_e)
            q = q + h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
            w = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
            q = q / math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
            j += 1
        # covariance: Phi = I + A + A^2 / 2 + A^3 / 6 with A = (F_0 + F_1) hc / 2, the mean
        # of the Jacobians at the step's ends (the body turns under the force meanwhile)
        F1 = _jacobian(q, w, d, inertia, _turn(f_i0, axis, rate, j * h),
                       _turn(m_i0, axis, rate, j * h))
        Fh = (0.5 * hc) * (F0 + F1)
        F2 = Fh @ Fh
        Phi = eye + Fh + 0.5 * F2 + (F2 @ Fh) / 6.0
        P = Phi @ P @ Phi.T
        for i in range(3):  # + G Q_c G^T hc
            P[3 + i, 3 + i] += q_torque / (inertia[i] * inertia[i]) * hc
            P[6 + i, 6 + i] += q_com * hc
        F0 = F1
    return q, w, 0.5 * (P + P.T)




@pytest.mark.parametrize("rate_deg_s", [0.0, 0.3, 3.0])
@pytest.mark.parametrize("frame_rate", [(0.0, 0.0, 0.0), (0.0, 3e-4, 1.0e-3)])
def test_prediction_is_bit_for_bit_the_first_form(rate_deg_s, frame_rate):
    """The allocation-free RK4 (one sine / cosine per instant, preallocated stages) gives the
    first form's state and covariance to the last bit: at rest, at the mission's rate and
    ten times it (more sub-steps), with the inputs held inertially and in a turning frame."""
    rng = np.random.default_rng(3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w = np.radians(rate_deg_s) * np.array([0.9, 0.3, 0.3])
    d = np.array([0.4, -0.2, 0.7])
    A = rng.normal(size=(9, 9)) * 1e-3
    P = A @ A.T + 1e-6 * np.eye(9)
    f, m = np.array([0.1, 0.05, -0.02]), np.array([0.01, 0.03, 0.02])
    args = (q, w, d, P, I_ZENIT, f, m, 120.0, 10.0, 1e-3, 1e-9, np.array(frame_rate), 30.0)
    new, ref = att._predict(*args), _predict_first_form(*args)
    for a, b in zip(new, ref, strict=True):
        assert np.array_equal(a, b)
    assert not np.array_equal(new[0], q)  # it did move
