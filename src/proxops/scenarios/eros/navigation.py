"""Eros navigation: truth + sensors + the two adaptive UKFs (thesis Sec. 6.2, 6.5.3).

The objects are wired like a do-mpc / Basilisk scenario: the model (:class:`ErosModel`,
:class:`PointMassSpacecraft`), the simulator (:class:`ErosTruth`), the sensors
(:mod:`proxops.estimation.sensors`), the estimators (:class:`OrbitFilter`,
:class:`AttitudeFilter`) and nominal controllers on the *estimates* (a PD law holding
``sigma_B/O = 0``; the feed-forward (6.29) on the estimated field plus a PD hold of the orbit
radius and angular momentum, :func:`orbit_hold_feedback`; the thesis's MPC is issue #14).
Scheduling follows Algorithm 5 (notes 3.6) without the MPC: per orbit-filter period (36 s)
ten attitude periods (3.6 s) of truth propagation, star tracker + gyro and attitude UKF; then
the attitude command (PAM, held 36 s, first-order transient in the truth), the gravity sync
(step 10), the orbit command and the orbit UKF with the camera + LIDAR landmarks.

:func:`simulate_navigation` returns the time series; :func:`run_eros_navigation` writes the
results folder (config.toml, summary.json, timeseries.parquet, figures, report.html).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import mee_from_rv, orbital_frame_rate, rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_compose, mrp_from_dcm
from proxops.astro.smallbody import ErosModel, PointMassSpacecraft, asteroid_dcm
from proxops.estimation.eros_filters import (
    AttitudeFilter,
    OrbitFilter,
    share_torque_field,
    sync_gravity,
)
from proxops.estimation.sensors import (
    DEG_PER_H,
    Gyro,
    LandmarkSensors,
    StarTracker,
    sensor_streams,
)
from proxops.scenarios.eros.config import NavigationConfig
from proxops.sim.truth.eros import ErosTruth

__all__ = ["NavigationRun", "attitude_pd", "gravity_feedforward", "orbit_hold_feedback",
           "simulate_navigation", "small_angles", "transient_mean"]


def small_angles(R_est: np.ndarray, R_true: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] (B axes) of the error ``R_est R_true^T``: ``4 atan|s| s/|s|``."""
    s = mrp_from_dcm(R_est @ R_true.T)
    n = np.linalg.norm(s)
    return np.zeros(3) if n == 0 else 4.0 * np.arctan(n) * s / n


def transient_mean(cmd: np.ndarray, act: np.ndarray, tau: float, dt: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Mean over a step of ``dt`` of the actuator output ``x`` of the first-order transient
    (2.63) ``dx/dt = tau (cmd - x)`` from ``x = act``, and ``x`` at the end of the step:
    ``mean = cmd + (act - cmd) (1 - e^(-tau dt)) / (tau dt)``, ``end = cmd + (act - cmd)
    e^(-tau dt)``. ``tau = 0``: no transient, ``(cmd, cmd)``.

    Parameters
    ----------
    cmd, act : ndarray
        Command held over the step; actuator output at its start.
    tau : float
        Transient rate [1/s] (>= 0).
    dt : float
        Step [s] (> 0).

    Returns
    -------
    mean, end : ndarray
    """
    cmd = np.asarray(cmd, float)
    if tau <= 0.0:
        return cmd, cmd.copy()
    e = np.exp(-tau * dt)
    d = np.asarray(act, float) - cmd
    return cmd + d * (1.0 - e) / (tau * dt), cmd + d * e


def gravity_feedforward(mee: np.ndarray, t: float, C: np.ndarray, S: np.ndarray, mu: float,
                        radius: float, omega: float, phase: float, limit: float) -> np.ndarray:
    """Thesis guidance (6.29) on the estimate: ``u = -[a_r, a_t, 0]`` of the estimated
    degree-2..n field (RTN, m/s^2), saturated per axis at ``limit``."""
    r, v = rv_from_mee(mee, mu)
    R_IA = asteroid_dcm(t, omega, phase)
    a_O = rtn_dcm(r, v) @ (R_IA.T @ sh_acceleration(R_IA @ r, mu, radius, C, S, 2,
                                                     C.shape[0] - 1))
    return np.clip(np.array([-a_O[0], -a_O[1], 0.0]), -limit, limit)


def orbit_hold_feedback(r_I: np.ndarray, v_I: np.ndarray, mu: float, radius: float,
                        period: float, damping: float) -> np.ndarray:
    """PD feedback [m/s^2] (RTN) holding a circular orbit of ``radius`` on the *estimate*.

    Parameters
    ----------
    r_I, v_I : ndarray (3,)
        Estimated inertial position [m] and velocity [m/s] (the orbit filter's, not the truth).
    mu : float
        Gravitational parameter [m^3/s^2].
    radius : float
        Reference radius a [m] of the circular orbit.
    period : float
        Period [s] of the radial loop, ``w = 2 pi / period``.
    damping : float
        Damping ratio zeta of the radial loop.

    Returns
    -------
    ndarray (3,)
        ``[u_R, u_T, 0]``: ``u_R = -(w^2 (|r| - a) + 2 zeta w rdot)`` on the radius and its
        rate (the Kepler term adds n^2 to the stiffness of r'' = h^2/r^3 - mu/r^2 + u_R), and
        ``u_T = -w (h - sqrt(mu a)) / |r|`` on the angular momentum (dh/dt = |r| u_T, so h
        relaxes to the circular value with time constant 1/w). Out of plane: no feedback.
    """
    rn = float(np.linalg.norm(r_I))
    rdot = float(r_I @ v_I) / rn
    h = float(np.linalg.norm(np.cross(r_I, v_I)))
    w = 2.0 * np.pi / period
    return np.array([-(w * w * (rn - radius) + 2.0 * damping * w * rdot),
                     -w * (h - np.sqrt(mu * radius)) / rn, 0.0])


def attitude_pd(sigma_BI: np.ndarray, omega_B: np.ndarray, r_I: np.ndarray, v_I: np.ndarray,
                J: np.ndarray, period: float, damping: float, limit: float) -> np.ndarray:
    """PD torque [N m] (B) driving ``sigma_B/O`` to 0 and ``omega_B/O`` to 0, plus the
    gyroscopic term; ``4 sigma`` ~ the rotation angle. Saturated per axis at ``limit``."""
    R_IO = rtn_dcm(r_I, v_I)
    R_IB = dcm_from_mrp(sigma_BI)
    s_bo = mrp_from_dcm(R_IB @ R_IO.T)
    w_bo = omega_B - R_IB @ R_IO.T @ orbital_frame_rate(r_I, v_I, 0.0)
    wn = 2 * np.pi / period
    T = -J @ (4.0 * wn * wn * s_bo + 2.0 * damping * wn * w_bo) + np.cross(omega_B, J @ omega_B)
    return np.clip(T, -limit, limit)


@dataclass
class NavigationRun:
    """Time series of one navigation run (one row per orbit-filter period unless named)."""

    t: np.ndarray
    pos_err_rtn: np.ndarray
    att_err: np.ndarray
    bias_err: np.ndarray
    coef_orb: np.ndarray
    coef_orb_sd: np.ndarray
    coef_att: np.ndarray
    coef_att_sd: np.ndarray
    n_landmarks: np.ndarray
    radius: np.ndarray
    torque: np.ndarray
    thrust: np.ndarray
    orb_residuals: dict[str, np.ndarray]
    att_residuals: np.ndarray
    t_att: np.ndarray
    truth_coefficients: np.ndarray
    truth_coefficients_att: np.ndarray
    coefficient_names: list[str]
    timing: dict[str, np.ndarray]
    repairs: dict[str, int]
    truth_bias: np.ndarray
    rate_err: np.ndarray | None = None
    """Attitude-filter rate error ``omega_hat - omega`` [rad/s] (B), per orbit-filter row."""
    repairs_series: np.ndarray | None = None
    """Cumulative covariance repairs ``[orbit, attitude]`` up to each row (where a filter
    lost positive definiteness)."""
    star_scale: np.ndarray | None = None
    """``1 + |sigma_hat|^2`` per attitude step (the attitude filter's MRP after the update):
    the star-tracker innovation divided by it is in the units of the noise MRP ``d`` of
    (2.86), whose per-component sd is ``sqrt(FilterTuning.star_variance)``
    (:func:`proxops.estimation.eros_filters.star_noise_scale`)."""


def simulate_navigation(cfg: NavigationConfig, progress: Any = None, snapshot: Any = None,
                        snapshot_every_s: float = 86400.0) -> NavigationRun:
    """Run the truth, sensors and both filters for ``cfg.days``; see the module docstring.

    ``progress(i, n)`` is called after every orbit-filter step; ``snapshot(run)`` every
    ``snapshot_every_s`` simulated seconds with the series so far (a long run keeps what it
    computed)."""
    eros = ErosModel()
    sc = PointMassSpacecraft()
    truth = ErosTruth(eros, sc, degree=cfg.truth_degree, rtol=cfg.truth_rtol,
                      sun=cfg.truth_sun_srp, srp=cfg.truth_sun_srp)
    field = eros.gravity
    mu, Re, wA, ph = field.mu, field.radius, eros.omega, eros.phase
    streams = sensor_streams(cfg.seed, 6)
    pts, plates = eros.shape.landmarks(cfg.landmarks, seed=cfg.seed)
    lms = LandmarkSensors(eros.shape, pts, plates, max_landmarks=cfg.max_landmarks,
                          rng_camera=streams[0], rng_lidar=streams[1])
    star = StarTracker(rng=streams[2])
    gyro = Gyro(rng=streams[3])
    init = streams[4]

    y = truth.initial_state(cfg.mee0)
    # initial estimates: truth + a random error of the stated size
    dr = init.standard_normal(3) * cfg.initial_position_error_m
    dv = init.standard_normal(3) * cfg.initial_position_error_m * 1e-4
    mee_est = mee_from_rv(y[0:3] + dr, y[3:6] + dv, mu)
    orb = OrbitFilter(mee_est, mu, Re, wA, ph, cfg.tuning, n_max=cfg.n_orbit_filter)
    e_axis = init.standard_normal(3)
    e_axis /= np.linalg.norm(e_axis)
    ds = e_axis * np.tan(np.radians(cfg.initial_attitude_error_deg) / 4)
    att = AttitudeFilter(mrp_compose(y[6:9], ds), y[9:12] + 1e-6 * init.standard_normal(3),
                         sc.inertia, sc.offsets_B, sc.masses, mu, Re, wA, ph, cfg.tuning)

    # truth values of the estimated coefficients (same layout as the filter states)
    names = [f"C{n}{m}" for n, m in orb.cidx] + [f"S{n}{m}" for n, m in orb.sidx]
    truth_c = np.array([field.C[n, m] for n, m in orb.cidx]
                       + [field.S[n, m] for n, m in orb.sidx])
    truth_ca = np.array([field.C[2, 0], field.C[2, 1], field.C[2, 2], field.S[2, 1],
                         field.S[2, 2]])
    n_orb = round(cfg.days * 86400.0 / cfg.dt_orbit)
    K = cfg.attitude_steps_per_orbit_step
    snap_every = max(1, round(snapshot_every_s / cfg.dt_orbit))
    dta = cfg.dt_attitude
    rec = {k: [] for k in ("t", "pos", "att", "bias", "co", "cos", "ca", "cas", "nl", "rad",
                           "tq", "u", "werr", "rep")}
    res_pix, res_rng, res_att, t_att, star_scale = [], [], [], [], []
    t_orb_ukf, t_att_ukf = [], []
    def collect() -> NavigationRun:
        pix = np.concatenate(res_pix) if res_pix else np.zeros((0, 2))
        rng = np.concatenate(res_rng) if res_rng else np.zeros(0)
        # time stamps of the residual rows (one per landmark measurement)
        return NavigationRun(
            t=np.array(rec["t"]), pos_err_rtn=np.array(rec["pos"]), att_err=np.array(rec["att"]),
            bias_err=np.array(rec["bias"]), coef_orb=np.array(rec["co"]),
            coef_orb_sd=np.array(rec["cos"]), coef_att=np.array(rec["ca"]),
            coef_att_sd=np.array(rec["cas"]), n_landmarks=np.array(rec["nl"]),
            radius=np.array(rec["rad"]), torque=np.array(rec["tq"]), thrust=np.array(rec["u"]),
            orb_residuals={"pixel": pix, "range": rng,
                           "t": np.repeat(np.array(rec["t"]), np.array(rec["nl"]))},
            att_residuals=np.array(res_att), t_att=np.array(t_att), truth_coefficients=truth_c,
            truth_coefficients_att=truth_ca, coefficient_names=names,
            timing={"orbit_ukf": np.array(t_orb_ukf), "attitude_ukf": np.array(t_att_ukf)},
            repairs={"orbit": orb.ukf.repairs, "attitude": att.ukf.repairs},
            truth_bias=np.asarray(gyro.bias) / DEG_PER_H,
            rate_err=np.array(rec["werr"]).reshape(-1, 3),
            repairs_series=np.array(rec["rep"], dtype=np.int64).reshape(-1, 2),
            star_scale=np.array(star_scale))

    T_cmd = np.zeros(3)
    u_cmd = np.zeros(3)
    u_hold = np.zeros(3)
    # the filters' own record of the actuator outputs through (2.63) (cfg.actuator_lag,
    # cfg.orbit_actuator_lag; with 0 the filters take the commands themselves)
    T_act = np.zeros(3)
    u_act = np.zeros(3)
    t = 0.0
    for i in range(n_orb):
        t0 = t
        # the orbit filter's estimate at t0, carried to each attitude step's start: a position
        # held for the 36 s block lags by up to 130 m (3.8 mrad of the radial direction), a
        # one-signed gravity-gradient torque error about the orbit normal that the attitude
        # filter's bias absorbs (docs/RESULTS.md); r + v dt errs by a dt^2 / 2 < 0.3 m
        r_o, v_o = rv_from_mee(orb.x[:6], mu)
        for _ in range(K):
            y = truth.step(t, y, t + dta, u_cmd, T_cmd)
            t += dta
            z_s = star.measure(y[6:9])
            z_g = gyro.measure(y[9:12])
            r_att = r_o + v_o * (t - dta - t0) if cfg.position_extrapolation else r_o
            c0 = time.perf_counter()
            T_f, T_act = transient_mean(T_cmd, T_act, cfg.actuator_lag, dta)
            att.step(t - dta, dta, r_att, T_f, z_s, z_g)
            t_att_ukf.append(time.perf_counter() - c0)
            res_att.append(att.ukf.innovation.copy())
            star_scale.append(1.0 + float(att.x[0:3] @ att.x[0:3]))
            t_att.append(t)
        if cfg.attitude_control == "pd":
            r_e, v_e = rv_from_mee(orb.x[:6], mu)
            T_cmd = attitude_pd(att.x[0:3], att.x[3:6], r_e, v_e, sc.inertia, cfg.pd_period_s,
                                cfg.pd_damping, cfg.torque_limit)
        sync_gravity(orb, att, cfg.sync)
        if cfg.orbit_control in ("feedforward", "hold"):
            Ce, Se = orb.field()
            u_cmd = gravity_feedforward(orb.x[:6], t, Ce, Se, mu, Re, wA, ph, cfg.thrust_limit)
            if cfg.orbit_control == "hold":
                # plus the PD hold of the radius and angular momentum on the orbit filter's
                # estimate (truth-free): the estimated field's feed-forward alone lets the
                # unmodelled degrees 5-15 sink the orbit (docs/RESULTS.md)
                r_e, v_e = rv_from_mee(orb.x[:6], mu)
                u_cmd = np.clip(u_cmd + orbit_hold_feedback(r_e, v_e, mu, cfg.radius_m,
                                                            cfg.orbit_hold_period_s,
                                                            cfg.orbit_hold_damping),
                                -cfg.thrust_limit, cfg.thrust_limit)
        R_IA = asteroid_dcm(t, wA, ph)
        u_prev = u_hold
        u_hold = u_cmd
        obs = lms.measure(y[0:3], y[6:9], R_IA)
        c0 = time.perf_counter()
        nl = len(obs.index)
        u_f, u_act = transient_mean(u_prev, u_act, cfg.orbit_actuator_lag, cfg.dt_orbit)
        orb.step(t0, cfg.dt_orbit, u_f, obs.vector if nl else None, obs.position_A,
                 att.x[0:3])
        t_orb_ukf.append(time.perf_counter() - c0)
        share_torque_field(orb, att, cfg.attitude_torque_degree)
        if nl:
            nu = orb.ukf.innovation
            res_pix.append(nu[:2 * nl].reshape(nl, 2))
            res_rng.append(nu[2 * nl:])
        # errors
        r_hat = orb.position()
        R_IO = rtn_dcm(y[0:3], y[3:6])
        rec["t"].append(t)
        rec["pos"].append(R_IO @ (r_hat - y[0:3]))
        rec["att"].append(small_angles(dcm_from_mrp(att.x[0:3]), dcm_from_mrp(y[6:9])))
        rec["bias"].append(att.x[11:14] - gyro.bias)
        rec["werr"].append(att.x[3:6] - y[9:12])
        rec["rep"].append((orb.ukf.repairs, att.ukf.repairs))
        # a negative variance (a filter that lost positive definiteness) is recorded as NaN
        with np.errstate(invalid="ignore"):
            sd = np.sqrt(np.diag(orb.P))
            sda = np.sqrt(np.diag(att.P))
        rec["co"].append(orb.x[6:].copy())
        rec["cos"].append(sd[6:])
        rec["ca"].append(att.x[6:11].copy())
        rec["cas"].append(sda[6:11])
        rec["nl"].append(nl)
        rec["rad"].append(np.linalg.norm(y[0:3]))
        rec["tq"].append(T_cmd.copy())
        rec["u"].append(u_cmd.copy())
        if progress is not None:
            progress(i + 1, n_orb)
        if snapshot is not None and i + 1 < n_orb and (i + 1) % snap_every == 0:
            snapshot(collect())
    return collect()

