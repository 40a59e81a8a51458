"""The thesis's navigation behind the :class:`.scheduler.Navigation` interface.

An adapter over issue 13's estimators and sensors (it adds no filtering of its own): the
orbit UKF (51 states by default, degree 6 + lag + RK4; the thesis's 27 with
``examples/eros_thesis_navigation_mpc.toml``; camera + LIDAR landmarks, every 36 s) and the
attitude UKF (14 states, star tracker + gyro, every 3.6 s) of
:mod:`proxops.estimation.eros_filters`, the sensors of :mod:`proxops.estimation.sensors` and
the gravity exchange of Algorithm 5 step 10
(:func:`sync_gravity`, mode as in :class:`NavigationConfig`), the position carried to each
attitude step and the orbit filter's degree 3-4 torque field (:func:`share_torque_field`), as
issue 13 measured them. Set up exactly like
:func:`proxops.scenarios.eros.navigation.simulate_navigation` (seeded streams, initial errors,
landmarks).
"""

from __future__ import annotations

import numpy as np

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_compose, mrp_from_dcm
from proxops.astro.smallbody import asteroid_dcm
from proxops.estimation.eros_filters import (
    AttitudeFilter,
    OrbitFilter,
    share_torque_field,
    sync_gravity,
)
from proxops.estimation.sensors import Gyro, LandmarkSensors, StarTracker, sensor_streams
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.navigation import small_angles, transient_mean

__all__ = ["UkfNavigation"]


class UkfNavigation:
    """Both adaptive UKFs fed by the sensors of the truth state (one satellite).

    Parameters
    ----------
    eros : ErosModel
        Asteroid (gravity, rotation, shape for the landmarks).
    spacecraft : PointMassSpacecraft
        Inertia and five-mass layout the attitude filter models.
    y0 : ndarray (n_truth,)
        Initial truth state (the filters start at it plus seeded errors).
    cfg : NavigationConfig
        Seed, rates, tuning, initial errors and the degree-2 sync mode.
    t0 : float
        Initial time [s].
    """

    def __init__(self, eros, spacecraft, y0: np.ndarray, cfg: NavigationConfig,
                 t0: float = 0.0) -> None:
        from proxops.astro.mee import mee_from_rv

        self.cfg = cfg
        self.attitude_period = cfg.dt_attitude
        f = eros.gravity
        self.mu, self.Re, self.wA, self.ph = f.mu, f.radius, eros.omega, eros.phase
        streams = sensor_streams(cfg.seed, 6)
        pts, plates = eros.shape.landmarks(cfg.landmarks, seed=cfg.seed)
        self.lms = LandmarkSensors(eros.shape, pts, plates, max_landmarks=cfg.max_landmarks,
                                   rng_camera=streams[0], rng_lidar=streams[1])
        self.star = StarTracker(rng=streams[2])
        self.gyro = Gyro(rng=streams[3])
        init = streams[4]
        dr = init.standard_normal(3) * cfg.initial_position_error_m
        dv = init.standard_normal(3) * cfg.initial_position_error_m * 1e-4
        mee = mee_from_rv(y0[0:3] + dr, y0[3:6] + dv, self.mu)
        self.orb = OrbitFilter(mee, self.mu, self.Re, self.wA, self.ph, cfg.tuning,
                               n_max=cfg.n_orbit_filter)
        e = init.standard_normal(3)
        e /= np.linalg.norm(e)
        ds = e * np.tan(np.radians(cfg.initial_attitude_error_deg) / 4)
        self.att = AttitudeFilter(mrp_compose(y0[6:9], ds),
                                  y0[9:12] + 1e-6 * init.standard_normal(3),
                                  spacecraft.inertia, spacecraft.offsets_B, spacecraft.masses,
                                  self.mu, self.Re, self.wA, self.ph, cfg.tuning)
        self._t_orb = t0
        self._r_block, self._v_block = rv_from_mee(self.orb.x[:6], self.mu)
        self.n_landmarks: list[int] = []
        # orbit-filter coefficient means / 1-sigma after every orbit update (notes 4.2 indexes)
        nc = len(self.orb.cidx)
        self.coefficient_names = ([f"C{n}{m}" for n, m in self.orb.cidx]
                                  + [f"S{n}{m}" for n, m in self.orb.sidx])
        self.truth_coefficients = np.array([f.C[n, m] for n, m in self.orb.cidx]
                                           + [f.S[n, m] for n, m in self.orb.sidx])
        self._nc = nc
        self.history_t: list[float] = [t0]
        self.history_coef: list[np.ndarray] = [self.coefficients()[0]]
        # attitude-filter gyro-bias error [rad/s] after every orbit update (a diagnostic: the
        # simulated gyro's bias is known here, as the truth coefficients are)
        self.history_bias_error: list[np.ndarray] = []
        # orbit-filter position error r_hat - r [m] in the truth's RTN frame after every orbit
        # update (a diagnostic, as simulate_navigation's pos_err_rtn: thesis Table 6.9)
        self.history_pos_err_rtn: list[np.ndarray] = []
        # attitude-filter error [rad] after every orbit update: the rotation vector of
        # R_hat R_true^T in B axes [x_B yaw, y_B pitch, z_B roll], as simulate_navigation's
        # att_err (thesis Table 6.10; the loop's own euler angles are the pointing error)
        self.history_att_err: list[np.ndarray] = []
        self._T_act = np.zeros(3)  # the commanded torque through (2.63), cfg.actuator_lag
        self._u_act = np.zeros(3)  # the commanded thrust through (2.63), cfg.orbit_actuator_lag

    def update(self, t: float, y_truth: np.ndarray, u_O: np.ndarray, T_B: np.ndarray,
               orbit: bool) -> None:
        """Attitude UKF for the period ending at t; with ``orbit``, the sync and orbit UKF."""
        dta = self.attitude_period
        # the orbit filter's position at the block start carried to this attitude step (as
        # simulate_navigation: a position held for the 36 s block biases the gyro bias)
        r_att = (self._r_block + self._v_block * (t - dta - self._t_orb)
                 if self.cfg.position_extrapolation else self._r_block)
        self.att.step(t - dta, dta, r_att, self._filter_torque(T_B, dta),
                      self.star.measure(y_truth[6:9]), self.gyro.measure(y_truth[9:12]))
        if orbit:
            sync_gravity(self.orb, self.att, self.cfg.sync)
            obs = self.lms.measure(y_truth[0:3], y_truth[6:9],
                                   asteroid_dcm(t, self.wA, self.ph))
            nl = len(obs.index)
            # the period as the scheduler's nominal multiple of 3.6 s (the sum of ten float
            # increments is off by ~1e-14 s, which the theta = 1e-3 UT amplifies to ~1e-6
            # relative in the coefficients over a few steps)
            dt = round(t - self._t_orb, 9)
            u_f, self._u_act = transient_mean(u_O, self._u_act, self.cfg.orbit_actuator_lag, dt)
            self.orb.step(self._t_orb, dt, u_f, obs.vector if nl else None,
                          obs.position_A, self.att.x[0:3])
            share_torque_field(self.orb, self.att, self.cfg.attitude_torque_degree)
            self._t_orb = t
            self._r_block, self._v_block = rv_from_mee(self.orb.x[:6], self.mu)
            self.n_landmarks.append(nl)
            self.history_t.append(float(t))
            self.history_coef.append(self.coefficients()[0])
            self.history_bias_error.append(np.array(self.att.x[11:14]) - self.gyro.bias)
            self.history_pos_err_rtn.append(rtn_dcm(y_truth[0:3], y_truth[3:6])
                                            @ (self.orb.position() - y_truth[0:3]))
            self.history_att_err.append(small_angles(dcm_from_mrp(np.array(self.att.x[0:3])),
                                                     dcm_from_mrp(y_truth[6:9])))

    def _filter_torque(self, T_cmd: np.ndarray, dt: float) -> np.ndarray:
        """The torque of the attitude filter's process step: the command, or with
        ``cfg.actuator_lag = tau`` its mean over the step through (2.63),
        T_cmd + (T_act - T_cmd) (1 - e^(-tau dt)) / (tau dt), T_act advanced exactly."""
        tau = self.cfg.actuator_lag
        T_cmd = np.asarray(T_cmd, float)
        if tau <= 0.0:
            return T_cmd
        e = np.exp(-tau * dt)
        T_mean = T_cmd + (self._T_act - T_cmd) * (1.0 - e) / (tau * dt)
        self._T_act = T_cmd + (self._T_act - T_cmd) * e
        return T_mean

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Orbit-filter coefficient means and 1-sigma (order of ``coefficient_names``)."""
        x = np.array(self.orb.x[6:])
        return x, np.sqrt(np.diag(self.orb.P)[6:])

    def set_coefficients(self, values: np.ndarray) -> None:
        """Overwrite the orbit-filter coefficient means (constellation step 14; the
        covariance is left untouched, thesis Sec. 6.4.2)."""
        self.orb.ukf.x[6:] = np.asarray(values, float)

    def mee(self) -> np.ndarray:
        """Orbit-filter MEE estimate."""
        return np.array(self.orb.x[:6])

    def attitude_state(self) -> np.ndarray:
        """[sigma_B/O, omega_B] from the attitude filter and the orbit filter's RTN frame."""
        r, v = rv_from_mee(self.mee(), self.mu)
        R_OB = dcm_from_mrp(np.array(self.att.x[0:3])) @ rtn_dcm(r, v).T
        return np.concatenate([mrp_from_dcm(R_OB), self.att.x[3:6]])

    def orbit_gravity(self) -> tuple[np.ndarray, np.ndarray, int]:
        """(C, S, degree) of the orbit filter's estimate (the orbit guidance and MPC)."""
        C, S = self.orb.field()
        return C, S, self.orb.n_max

    def attitude_gravity(self) -> tuple[np.ndarray, np.ndarray, int]:
        """(C, S, 2) of the attitude filter's degree-2 estimate (the attitude MPC)."""
        x = self.att.x
        C, S = np.zeros((3, 3)), np.zeros((3, 3))
        C[2, 0], C[2, 1], C[2, 2], S[2, 1], S[2, 2] = x[6], x[7], x[8], x[9], x[10]
        return C, S, 2
