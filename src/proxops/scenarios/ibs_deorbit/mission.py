"""The IBS deorbit mission in closed loop (IBS paper Sec. 5).

Every control instant (T_c = 120 s):

1. the sensors measure the target's position and velocity relative to the chaser in CLVLH
   with bounded uniform noise (Sec. 2.4); the virtual state is ``x = (r_ref - r_T^C, -v_T^C)``
   in metres and minutes (Sec. 4.2); with ``navigation = "kalman"`` the steady-state Kalman
   filter of the tuning updates its estimate with the measurement (its prediction used the
   commands applied over the previous interval, plus the along-track disturbance that the
   drag feed-forward estimates and cancels), otherwise the measurement itself is used;
2. the robust MPC for tracking returns the acceleration command u (Sec. 4.5) for that state,
   or its recursive-feasibility candidate if a QP fails (counted);
3. the ICT thrust follows eq. (14) with the mass at the sampling instant, clipped to
   [0, F_ICT,max]; the radial and out-of-plane cold-gas thrusters fire the centred equal-area
   pulse of eq. (29), skipped below the no-fire threshold (Sec. 4.4.1), or below the
   thruster's dead band (``radial_dead_band_s``, ``out_of_plane_dead_band_s``) if larger;
   with ``pulse_modulation = "sigma-delta"`` a skipped command is carried to the next
   interval and the pulse delivers the accumulated command (no impulse is lost);
4. the truth plant (:class:`proxops.sim.truth.IbsTruth`: J2, drag, beam force and torque
   from the exact kernel, chaser mass) is integrated piece by piece between the thrusters'
   switching instants, so that the on-off instants are integrated exactly; the beam force on
   the target carries a uniform +-5 % noise held over the interval (Sec. 2.4);
5. fuel is booked per actuator group (eq. 15); the controller is re-tuned when the mean
   altitude crosses 740/640/540/440 km, with the current mean motion and mass (Sec. 4.5.3);
   the mission ends at a mean altitude of 340 km.

W is checked on the truth at every step (issue 10): the one-step mismatch the controller sees,
``w_hat = x_c+ - (A x_c + B u)`` with ``x_c`` the state fed to the MPC, is divided by W's
half-widths (``w_usage_max``, per component; <= 1 means inside W), the truth's own
``x+ - (A x + B u)`` by the process part of W (every source but the sensors,
``w_truth_usage_max``), and the Kalman error ``x_hat - x`` by its guaranteed bound
(``nav_error_usage_max``).

With ``target_attitude_source = "estimated"`` the detumbling loop reads the target's attitude
and rate from a multiplicative EKF (:mod:`proxops.estimation.attitude`) fed one noisy attitude
sample per control instant, with the chaser's beam model (force and torque about the target's
centre at the estimated relative position and attitude) as its input; the summary reports the
estimate's error against the truth (``target_attitude_error_deg``, ``target_rate_error_deg_s``).

The "mean altitude" is that of the circular orbit with the same semi-major axis (Sec. 4.5.3);
the osculating semi-major axis oscillates by ~+-10 km over an orbit because of J2, so it is
averaged over the last orbital period (a moving mean over the control instants).
"""

from __future__ import annotations

import math
import pickle
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from proxops.astro.constants import DAY, G0, MU_EARTH, R_EARTH
from proxops.astro.frames import lvlh_to_eci
from proxops.estimation.attitude import (
    RigidBodyAttitudeFilter,
    attitude_error_angle,
    rotate_body,
)
from proxops.ibs import BeamGrid
from proxops.scenarios.ibs_deorbit.config import IbsScenario
from proxops.scenarios.ibs_deorbit.controller import Tuning, tune
from proxops.scenarios.ibs_deorbit.step_kernels import (
    attitude_step_inputs,
    beam_force_norm,
    estimated_momentum_clvlh,
    mismatch,
    navigate,
    navigation_prior,
    sense,
    target_squared_norms,
)
from proxops.sim.recorder import Recorder
from proxops.sim.truth.ibs import (
    IbsTruth,
    IbsTruthParameters,
    beam_geometry,
    pack_state,
    relative_state_clvlh,
)

__all__ = ["CHECKPOINT_VERSION", "IbsMission", "MissionCounters"]

CHECKPOINT_VERSION = 2  # 2: navigation filter state, W check, certificates (issue 10)
_TU = 60.0  # controller time unit [s]: metres and minutes inside the controller
_MIN_PIECE_S = 1e-6  # shortest integration piece between switching instants [s]


@dataclass
class MissionCounters:
    """Running totals of the mission (the summary is built from them)."""

    steps: int = 0
    outside_x: int = 0
    qp_fallbacks: int = 0
    qp_time_s: float = 0.0
    qp_time_max_s: float = 0.0
    firings: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=np.int64))
    ict_saturations: int = 0
    fuel_ion_kg: float = 0.0
    fuel_cg_kg: np.ndarray = field(default_factory=lambda: np.zeros(2))
    max_rate_deg_s: float = 0.0
    wall_propagation_s: float = 0.0
    wall_controller_s: float = 0.0
    wall_navigation_s: float = 0.0
    wall_attitude_s: float = 0.0  # the target-attitude EKF and its beam model (in the above)
    retunes: list = field(default_factory=list)
    wall_s: float = 0.0  # wall time of the run so far, set at each checkpoint (resume adds)
    w_usage_max: np.ndarray = field(default_factory=lambda: np.zeros(6))
    w_truth_usage_max: np.ndarray = field(default_factory=lambda: np.zeros(6))
    nav_error_usage_max: np.ndarray = field(default_factory=lambda: np.zeros(6))
    nav_error_max: np.ndarray = field(default_factory=lambda: np.zeros(6))


def _norm(v: np.ndarray) -> float:
    """``np.linalg.norm`` of a real vector (its own formula, sqrt(v.v)), without the dispatch."""
    return math.sqrt(float(v.dot(v)))


def _new_attitude_stats() -> dict[str, float]:
    """Running error statistics of the target-attitude estimate (rms and max)."""
    return {"n": 0, "att_sq": 0.0, "att_max": 0.0, "rate_sq": 0.0, "rate_max": 0.0,
            "restarts": 0}


def _trajectory_config(config: dict[str, Any]) -> dict[str, Any]:
    """The configuration without ``simulation.max_days``: the time limit is run control that
    does not change the trajectory, so a checkpoint continues under another limit."""
    sim = {k: v for k, v in config.get("simulation", {}).items() if k != "max_days"}
    return {**config, "simulation": sim}


class IbsMission:
    """Closed-loop IBS deorbit simulation (module docstring). ``run`` advances it."""

    def __init__(self, scenario: IbsScenario, tuning: Tuning | None = None) -> None:
        """``tuning``: reuse a controller synthesized for the same parameters at the initial
        state (a sweep tunes once per process); by default one is synthesized."""
        self._build_plant(scenario)
        p = self.params
        sim = scenario.simulation
        r_t, v_t = np.array(p.r_t0_eci), np.array(p.v_t0_eci)
        r_c, v_c = lvlh_to_eci(np.array(p.r_c0_tlvlh), np.array(p.v_c0_tlvlh), r_t, v_t)
        self.y = pack_state(r_c, v_c, r_t, v_t, np.array(p.q_ib0),
                            np.radians(np.array(p.omega_t0_deg)), p.m_c0)
        self.t = 0.0
        self.rng = np.random.default_rng(sim.seed)
        self.counters = MissionCounters()
        self.recorder = Recorder(capacity=4096)
        self._sma: deque[float] = deque()
        self._orbit_samples = 1
        self.mean_altitude_km = self._update_mean_altitude()
        self.deorbit_days: float | None = None
        self.status = "running"
        self.tuning: Tuning | None = None
        self._next_retune = 0
        self._x_prior: np.ndarray | None = None  # navigation filter's prediction
        self._d_hat = 0.0  # along-track disturbance estimate [m/min^2] (drag feed-forward)
        self._d_hat_x = 0.0  # radial disturbance estimate [m/min^2] (radial feed-forward)
        self._sd_acc = [0.0, 0.0]  # sigma-delta: undelivered impulse, radial / z [m/s]
        self._detumble_hist: deque[tuple[float, float]] = deque()  # detumble_filter_steps
        # target attitude knowledge (target_attitude_source = "estimated"): its own stream
        self._att_rng = np.random.default_rng([sim.seed, 10])
        self._att_filter: RigidBodyAttitudeFilter | None = None
        self._att_first: tuple | None = None  # (q_m0, F_I, M_I) until the filter starts
        self._att_stats = _new_attitude_stats()
        self._att_bad = 0  # consecutive unhealthy updates (3: restart the filter)
        self._prev: tuple | None = None  # (x_c, x_true, u, A, B, W, W_proc) of the last step
        self.certificates: list[dict[str, Any]] = []  # one per synthesis (certificate.json)
        if tuning is None:
            self._tune(self.mean_altitude_km)
        else:  # a controller synthesized elsewhere for the same parameters (sweeps)
            tuning.mpc.reset()
            self._use_tuning(tuning, synthesis_s=0.0, certify=False)
            self.restart_solver()

    # ------------------------------------------------------------------ helpers
    def _build_plant(self, scenario: IbsScenario) -> None:
        """Beam grid, truth propagator and sensor bounds of a scenario."""
        self.scenario = scenario
        p = self.params = scenario.parameters
        sim = scenario.simulation
        grid_maker = BeamGrid.paper if sim.beam_grid == "paper" else BeamGrid.accurate
        self.grid = grid_maker(p.n_alpha, p.n_beta, p.beam_parameters())
        self.truth = IbsTruth(
            IbsTruthParameters(target_mass=p.m_t, target_radius=p.r_c, target_height=p.h_c,
                               target_cd=p.cd_t, chaser_area=p.area_c, chaser_cd=p.cd_c,
                               vertex_offset=p.d_v, atmosphere=p.atmosphere,
                               use_j2=p.truth_j2, use_drag=p.truth_drag,
                               com_offset=p.target_com_offset),
            self.grid, rtol=sim.truth_rtol)
        self.sensor_r, sensor_v = p.sensor_bounds
        self.sensor_v = sensor_v / _TU  # m/min -> m/s

    def _update_mean_altitude(self, norms: tuple[float, float, float] | None = None) -> float:
        """Append the osculating semi-major axis to the window (vis-viva, eq. 1's two-body
        energy) and return the window's mean altitude [km]; ``norms``: the target's
        :func:`target_squared_norms` when the step has them."""
        r2, v2, _ = target_squared_norms(self.y) if norms is None else norms
        energy = 0.5 * v2 - MU_EARTH / math.sqrt(r2)
        a = -MU_EARTH / (2.0 * energy)
        period = 2.0 * math.pi * math.sqrt(a**3 / MU_EARTH)
        self._orbit_samples = max(1, round(period / self.params.t_c))
        self._sma.append(a)
        while len(self._sma) > self._orbit_samples:
            self._sma.popleft()
        # fsum: correctly rounded, so a resumed run (which rebuilds the window) agrees exactly
        return (math.fsum(self._sma) / len(self._sma) - R_EARTH) / 1e3

    def _tune(self, altitude_km: float) -> None:
        index = 0 if self.tuning is None else self.tuning.index + 1
        self._use_tuning(tune(self.params, altitude_km, float(self.y[19]), index=index,
                              backend=self.scenario.simulation.qp_backend))

    def _use_tuning(self, tuning: Tuning, synthesis_s: float | None = None,
                    certify: bool = True) -> None:
        """Switch to a tuning; record it (with its certificate when this mission synthesized
        it); skip the re-tune altitudes already passed."""
        from proxops.scenarios.ibs_deorbit.certificate import build_certificate

        self.tuning = tuning
        self._set_fast_paths()
        if certify:
            self.certificates.append(build_certificate(tuning))
        self.counters.retunes.append({
            "index": tuning.index, "t_days": self.t / DAY,
            "mean_altitude_km": tuning.altitude_km, "chaser_mass_kg": tuning.m_c,
            "synthesis_s": tuning.synthesis_s if synthesis_s is None else synthesis_s,
            "no_fire_on_time_s": tuning.no_fire_s,
            "thruster_on_times_s": [max(tuning.no_fire_s, t)
                                    for t in tuning.disturbances.thruster_on_times_s],
            "omega_a_rows": int(tuning.mpc.design.omega_a.A.shape[0]),
            "w_half_widths": tuning.disturbances.W.radius.tolist(),
            "navigation": self.params.navigation,
            "nav_error_bound": (None if tuning.disturbances.navigation is None
                                else tuning.disturbances.navigation.e_sup.tolist()),
        })
        alts = self.params.retune_altitudes_km
        while (self._next_retune < len(alts)
               and self.mean_altitude_km <= alts[self._next_retune]):
            self._next_retune += 1

    def _set_fast_paths(self) -> None:
        """Per-tuning constants of the step (X's rows with the 1e-9 membership tolerance of
        ``Polytope.contains``, the process part of W)."""
        X = self.tuning.design.X
        self._x_rows = X.A
        self._x_rhs = X.b + 1e-9 * np.linalg.norm(X.A, axis=1)
        self._w_proc = self.tuning.disturbances.process_half_widths
        self._w_radius = self.tuning.disturbances.W.radius  # W's half-widths
        # each thruster may have a dead band above the no-fire threshold (both bounded in W's
        # filter source); max(): checkpoints older than the option
        self._thresholds = [max(self.tuning.no_fire_s, t)
                            for t in self.tuning.disturbances.thruster_on_times_s]
        drag = self.tuning.disturbances.source("drag").details
        a_y = np.asarray(drag.get("da_lvlh_bound", [0.0, float(np.linalg.norm(drag["da"])), 0.0]))
        self._drag_lim = float(a_y[1]) * _TU**2  # W's along-track drag bound [m/min^2]
        # the radial feed-forward's bound: the acceleration that fills the process part of
        # W's radial velocity half-width in one step (B_v's radial diagonal) [m/min^2]
        self._radial_lim = float(self._w_proc[3] / abs(self.tuning.design.model.B[3, 0]))
        p = self.params
        self._mdot_cg = p.f_cg / (G0 * p.isp_cg)  # one firing cold-gas thruster [kg/s]
        self._r_ref = np.ascontiguousarray(p.r_ref, dtype=float)
        # contiguous copies of the model (views into the discretization) for the kernels
        model = self.tuning.design.model
        self._A = np.ascontiguousarray(model.A)
        self._B = np.ascontiguousarray(model.B)

    def measured_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(true, measured) virtual state in metres and m/min (paper Sec. 4.2)."""
        rho, vel = relative_state_clvlh(self.y)
        x = np.empty(6)
        x[:3] = self.params.r_ref - rho
        x[3:] = -vel
        noise = np.empty(6)
        noise[:3] = self.rng.uniform(-self.sensor_r, self.sensor_r, 3)
        noise[3:] = self.rng.uniform(-self.sensor_v, self.sensor_v, 3)
        xm = x + noise
        x[3:] *= _TU
        xm[3:] *= _TU
        return x, xm

    def target_momentum_clvlh(self, relative: bool = False,
                              estimate: tuple[np.ndarray, np.ndarray] | None = None
                              ) -> np.ndarray:
        """Angular momentum of the target about its centre, in CLVLH [N m s].

        ``relative``: of its rotation relative to the chaser's LVLH frame, ``I (omega -
        omega_LVLH)`` with ``omega_LVLH = (0, 0, |r x v| / |r|^2)`` in CLVLH (the frame's
        Keplerian rate, as in :func:`~proxops.sim.truth.ibs.relative_state_clvlh`).
        ``estimate``: ``(q_I^B, omega)`` to use instead of the truth's attitude and rate.
        """
        if estimate is not None:  # compiled (step_kernels)
            return estimated_momentum_clvlh(self.y, estimate[0], estimate[1],
                                            self.truth._phys[10:13], relative)
        _, _, R_cb = beam_geometry(self.y)
        w = self.y[16:19]
        if relative:
            r, v = self.y[0:3], self.y[3:6]
            n_z = _norm(np.cross(r, v)) / float(r.dot(r))
            w = w - n_z * R_cb[:, 2]  # omega_LVLH in body axes: R_cb (0, 0, n_z)
        h_body = self.truth._phys[10:13] * w  # I omega (principal axes)
        return R_cb.T @ h_body

    def detumble_reference(self) -> np.ndarray:
        """Equilibrium target of the beam-torque detumbling loop (see the parameters)."""
        p = self.params
        x_r = np.zeros(6)
        estimate = None
        if p.target_attitude_source == "estimated":
            if self._att_filter is None:  # no estimate before the second sample
                return x_r
            estimate = (self._att_filter.q, self._att_filter.omega)
        h = self.target_momentum_clvlh(relative=p.detumble_rate_frame == "lvlh",
                                       estimate=estimate)
        lim = p.detumble_max_offset
        # min/max: np.clip's value for a scalar, without its dispatch
        x_r[0] = min(max(p.detumble_gain * h[2], -lim), lim)  # dH_z/dt = -F x_x
        x_r[2] = min(max(-p.detumble_gain * h[0], -lim), lim)  # dH_x/dt = +F x_z
        n = p.detumble_filter_steps
        if n > 1:  # mean of the last n references (the oscillation at the rotation period out)
            hist = self._detumble_hist
            hist.append((float(x_r[0]), float(x_r[2])))
            while len(hist) > n:
                hist.popleft()
            x_r[0] = math.fsum(v[0] for v in hist) / len(hist)
            x_r[2] = math.fsum(v[1] for v in hist) / len(hist)
        return x_r

    def _attitude_update(self, x_ctrl: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sample the target's attitude, update (or start) the EKF, and return the beam's
        force and torque about the target's centre (inertial) to hold in the chaser's LVLH
        frame over the interval, and that frame's rate (inertial)."""
        p = self.params
        sigma = math.radians(p.target_attitude_noise_deg)
        q_m = rotate_body(self.y[12:16], self._att_rng.normal(0.0, sigma, 3))
        flt = self._att_filter
        if flt is None and self._att_first is None:
            q_att = q_m
        elif flt is None:  # the second sample: start the filter by shooting
            q0, f_i, m_i, w_f = self._att_first
            flt = self._att_filter = RigidBodyAttitudeFilter.from_two_measurements(
                self.truth._phys[10:13], q0, q_m, p.t_c, sigma,
                math.radians(p.target_attitude_rate_sigma0_deg_s),
                p.target_attitude_com_sigma_m, p.target_attitude_torque_psd,
                force_inertial=f_i, torque_inertial=m_i, frame_rate=w_f)
            q_att = flt.q
        else:
            try:
                flt.update(q_m)
                ok = flt.healthy()
            except np.linalg.LinAlgError:
                ok = False
            self._att_bad = 0 if ok else self._att_bad + 1
            # (a healthy filter has a finite covariance: the second test only when not ok)
            if self._att_bad >= 3 or (not ok and not flt.covariance_finite()):
                # lost: start again from this sample and the next (re-acquisition); the
                # loop holds a zero reference over that interval
                self._att_filter, self._att_first, self._att_bad = None, None, 0
                self._att_stats["restarts"] = self._att_stats.get("restarts", 0) + 1
                flt = None
            q_att = q_m if flt is None else flt.q
        if flt is not None:  # the estimate's error against the truth (summary)
            st = self._att_stats
            e_att = math.degrees(attitude_error_angle(flt.q, self.y[12:16]))
            dw = self.y[16:19] - flt.omega
            e_rate = math.degrees(_norm(dw))
            st["n"] += 1
            st["att_sq"] += e_att * e_att
            st["rate_sq"] += e_rate * e_rate
            st["att_max"] = max(st["att_max"], e_att)
            st["rate_max"] = max(st["rate_max"], e_rate)
        # the chaser's beam model at its estimates (nominal scale), held in LVLH
        f_i, m_i, w_f = attitude_step_inputs(self.y, q_att, x_ctrl, self._r_ref, p.d_v, p.r_c,
                                             p.h_c, self.grid.dirs, self.grid.weights,
                                             self.truth._hull, self.truth._f_full)
        if self._att_first is None:
            self._att_first = (q_m, f_i, m_i, w_f)
        return f_i, m_i, w_f

    # ------------------------------------------------------------------ one control interval
    def step(self) -> None:
        """Advance one control interval T_c."""
        p, c, tun = self.params, self.counters, self.tuning
        t_c = p.t_c
        # the six sensor draws, as measured_state's two uniform(-s, s, 3) calls take them, and
        # the beam noise's (uniform(-b, b) below, from the seventh): one call, the same stream
        draws = self.rng.random(7)
        x_true, x_meas, in_x = sense(self.y, self._r_ref, self.sensor_r, self.sensor_v,
                                     draws[:6], _TU, self._x_rows, self._x_rhs)
        c.outside_x += not in_x
        w0 = time.perf_counter()
        nav = tun.disturbances.navigation
        if nav is None:
            x_ctrl = x_meas
        elif self._x_prior is None:
            x_ctrl = x_meas.copy()
            navigate(x_meas, x_true, x_meas, nav.L, nav.e_sup, c.nav_error_max,
                     c.nav_error_usage_max)  # the error maxima (x_prior = x_meas: x_hat = y)
        else:  # Kalman measurement update (C = I)
            x_ctrl = navigate(x_meas, x_true, self._x_prior, nav.L, nav.e_sup,
                              c.nav_error_max, c.nav_error_usage_max)
        if self._prev is not None:
            self._book_mismatch(x_ctrl, x_true)
        att_inputs = None
        if p.target_attitude_source == "estimated":
            w1 = time.perf_counter()
            att_inputs = self._attitude_update(x_ctrl)
            c.wall_attitude_s += time.perf_counter() - w1
        c.wall_navigation_s += time.perf_counter() - w0
        if p.detumble_gain > 0.0:
            tun.mpc.set_reference(self.detumble_reference())
        w0 = time.perf_counter()
        u_model, info = tun.mpc.step(x_ctrl)
        c.wall_controller_s += time.perf_counter() - w0
        c.qp_time_s += info.solve_time
        c.qp_time_max_s = max(c.qp_time_max_s, info.solve_time)
        c.qp_fallbacks += bool(info.fallback)
        u = (u_model / _TU**2).tolist()  # m/min^2 -> m/s^2 (Python floats: the same values)
        if p.drag_feedforward_gain > 0.0:  # cancel the estimated along-track disturbance
            u[1] -= self._d_hat / _TU**2
        if p.radial_feedforward_gain > 0.0:  # and the radial one (an option)
            u[0] -= self._d_hat_x / _TU**2
        m_minus = float(self.y[19])

        # ICT, paper eq. (14), within its range [0, F_ICT,max]
        f_ict = p.f_itt * (1.0 + m_minus / p.m_t) - m_minus * u[1]
        if not 0.0 <= f_ict <= p.f_ict_max:
            c.ict_saturations += 1
            f_ict = min(max(f_ict, 0.0), p.f_ict_max)
        b = p.beam_noise_fraction  # Generator.uniform(-b, b): low + (high - low) U
        noise = -b + (b - -b) * float(draws[6])
        beam_scale = 1.0 + noise if p.beam_noise_on in ("target", "both") else 1.0
        f_ict_actual = f_ict + (noise * p.f_itt if p.beam_noise_on in ("chaser", "both") else 0.0)

        # cold gas, centred equal-area pulses of eq. (29) with the no-fire threshold
        u_max = p.f_cg / m_minus
        pulses = []
        on_time = [0.0, 0.0]  # of the radial / out-of-plane pulse (the record)
        u_applied = np.zeros(3)  # mean acceleration delivered over the interval [m/s^2]
        u_applied[1] = (p.f_itt * (1.0 + m_minus / p.m_t) - f_ict) / m_minus  # eq. (14) inverted
        thresholds = self._thresholds  # no-fire threshold or dead band (_set_fast_paths)
        sigma_delta = p.pulse_modulation == "sigma-delta"
        for axis, k in ((0, 0), (2, 1)):
            u_k = u[axis]
            if sigma_delta:  # the command plus the impulse not yet delivered [m/s^2]; the
                i_th = u_max * thresholds[k]  # carry stays within this tuning's threshold
                self._sd_acc[k] = min(max(self._sd_acc[k], -i_th), i_th)
                u_k += self._sd_acc[k] / t_c
            ratio = min(abs(u_k) / u_max, 1.0)
            width = t_c * ratio
            fired = width >= thresholds[k] and width > 0.0
            if fired:
                t_on, t_off = 0.5 * (t_c - width), 0.5 * (t_c + width)
                if t_on < _MIN_PIECE_S:  # a saturated pulse: no sub-microsecond piece, which
                    t_on, t_off = 0.0, t_c  # the truth integrator cannot step (MC case 2)
                on_time[k] = t_off - t_on
                sign = math.copysign(1.0, u_k)  # np.sign(u_k): u_k != 0 when it fires
                pulses.append((axis, t_on, t_off, sign * p.f_cg))
                c.firings[k] += 1
                c.fuel_cg_kg[k] += p.f_cg * width / (G0 * p.isp_cg)
                u_applied[axis] = sign * ratio * u_max
            if sigma_delta:  # carry the undelivered impulse (onoff.sigma_delta_command)
                self._sd_acc[k] = min(max((u_k - u_applied[axis]) * t_c, -i_th), i_th)
        mdot_ion = (p.f_itt + f_ict_actual) / (G0 * p.isp_ib)  # eq. (15), ion part
        c.fuel_ion_kg += mdot_ion * t_c

        # integrate piecewise between the switching instants (one compiled call)
        w0 = time.perf_counter()
        self.y = self.truth.propagate_interval(
            self.t, self.y, t_c, p.f_itt - f_ict_actual, mdot_ion,
            np.array(pulses, dtype=float).reshape(len(pulses), 4), self._mdot_cg, beam_scale)
        c.wall_propagation_s += time.perf_counter() - w0

        # bookkeeping at the sampling instant that started this interval
        norms = target_squared_norms(self.y)  # (r_T.r_T, v_T.v_T, omega.omega): np.dot each
        rate = math.degrees(math.sqrt(norms[2]))
        c.max_rate_deg_s = max(c.max_rate_deg_s, rate)
        if c.steps % self.scenario.simulation.record_every == 0:
            beam_force = beam_force_norm(self.y, p.d_v, p.r_c, p.h_c, self.grid.dirs,
                                         self.grid.weights, self.truth._hull,
                                         self.truth._f_full)  # |beam_force_torque(y)[0]|
            row = {  # the recorder copies the arrays into its columns
                "t_days": self.t / DAY, "mean_altitude_km": self.mean_altitude_km,
                "altitude_km": (math.sqrt(norms[0]) - R_EARTH) / 1e3,  # _norm(r_T)
                "x": x_true, "x_meas": x_meas, "x_ctrl": x_ctrl, "u": u_model,
                "u_applied": u_applied, "f_ict": f_ict_actual,
                "on_time_x": on_time[0], "on_time_z": on_time[1],
                "in_x": in_x, "qp_s": info.solve_time, "fallback": bool(info.fallback),
                "cost": info.cost, "beam_force": beam_force, "target_rate_deg_s": rate,
                "chaser_mass": float(self.y[19]), "tuning": tun.index, "beam_scale": beam_scale,
                "fuel_ion_kg": c.fuel_ion_kg, "fuel_cg_radial_kg": float(c.fuel_cg_kg[0]),
                "fuel_cg_out_of_plane_kg": float(c.fuel_cg_kg[1]),
            }
            if len(self.recorder):  # the first row fixes (and checks) the schema
                self.recorder.append_unchecked(row)
            else:
                self.recorder.append(row)
        if att_inputs is not None and self._att_filter is not None:
            w0 = time.perf_counter()  # attitude EKF time update with the beam's force, torque
            self._att_filter.advance(t_c, *att_inputs)  # predict(), inputs known good
            dw = time.perf_counter() - w0
            c.wall_navigation_s += dw
            c.wall_attitude_s += dw
        if nav is not None:  # Kalman time update with the applied commands [m/min^2], plus
            ff = p.drag_feedforward_in_navigation  # the disturbances the feed-forwards cancel
            self._x_prior = navigation_prior(
                self._A, x_ctrl, self._B, u_applied, _TU**2,
                self._d_hat if ff and p.drag_feedforward_gain > 0.0 else 0.0,
                self._d_hat_x if ff and p.radial_feedforward_gain > 0.0 else 0.0)
        self._prev = (x_ctrl, x_true, u_model, self._A, self._B, self._w_radius, self._w_proc)
        self.t += t_c
        c.steps += 1
        self.mean_altitude_km = self._update_mean_altitude(norms)
        if self.mean_altitude_km <= p.mission_end_altitude_km:
            self.deorbit_days = self.t / DAY
            self.status = "deorbited"
        elif (self._next_retune < len(p.retune_altitudes_km)
              and self.mean_altitude_km <= p.retune_altitudes_km[self._next_retune]):
            self._tune(self.mean_altitude_km)

    def _book_mismatch(self, x_ctrl: np.ndarray, x_true: np.ndarray) -> None:
        """One-step mismatch of the last interval against W (module docstring)."""
        xc0, xt0, u0, A, B, W, W_proc = self._prev
        c = self.counters
        A, B = np.ascontiguousarray(A), np.ascontiguousarray(B)  # no copy of this run's own
        p = self.params
        self._d_hat, self._d_hat_x = mismatch(
            x_ctrl, x_true, xc0, xt0, u0, A, B, W, W_proc, c.w_usage_max, c.w_truth_usage_max,
            p.drag_feedforward_gain, self._d_hat, self._drag_lim,
            p.radial_feedforward_gain, self._d_hat_x, self._radial_lim)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue the run bit for bit (the QP backend is rebuilt)."""
        mpc = self.tuning.mpc
        return {
            "version": CHECKPOINT_VERSION, "config": self.scenario.to_dict(), "t": self.t,
            "y": self.y.copy(), "rng": self.rng.bit_generator.state, "counters": self.counters,
            "recorder": self.recorder.state_dict(), "sma": list(self._sma),
            "mean_altitude_km": self.mean_altitude_km, "deorbit_days": self.deorbit_days,
            "status": self.status, "next_retune": self._next_retune,
            "x_prior": self._x_prior, "prev": self._prev, "certificates": self.certificates,
            "d_hat": self._d_hat, "d_hat_x": self._d_hat_x, "sd_acc": list(self._sd_acc),
            "detumble_hist": list(self._detumble_hist),
            "attitude": {"rng": self._att_rng.bit_generator.state, "first": self._att_first,
                         "bad": self._att_bad,
                         "stats": dict(self._att_stats),
                         "filter": (None if self._att_filter is None
                                    else self._att_filter.state_dict())},
            "h_next": self.truth.h_next, "n_rhs": self.truth.n_rhs,
            "tuning": {"index": self.tuning.index, "altitude_km": self.tuning.altitude_km,
                       "m_c": self.tuning.m_c, "design": self.tuning.design,
                       "disturbances": self.tuning.disturbances,
                       "tracking": mpc.design, "qp": mpc.qp, "no_fire_s": self.tuning.no_fire_s,
                       "synthesis_s": self.tuning.synthesis_s},
            "mpc_state": {"plan": mpc._plan, "plan_x": mpc._plan_x, "n_steps": mpc.n_steps,
                          "fallback_count": mpc.fallback_count,
                          "fallback_events": list(mpc.fallback_events)},
        }

    def restart_solver(self) -> None:
        """Drop the QP solver's warm start (done at every checkpoint, so that a resumed run
        repeats the uninterrupted one exactly)."""
        backend = self.tuning.mpc.backend
        if hasattr(backend, "_setup"):
            backend._setup(np.zeros(self.tuning.mpc.qp.n_z))

    def save(self, path: str | Path) -> Path:
        """Write a checkpoint atomically (pickle, versioned)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(self.state_dict(), fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)
        self.restart_solver()
        return path

    @classmethod
    def load(cls, path: str | Path, scenario: IbsScenario) -> IbsMission:
        """Resume from a checkpoint written by :meth:`save` for the same scenario."""
        from proxops.control.mpc_tracking import RobustMpcTracking
        from proxops.validation import InputError

        with open(path, "rb") as fh:
            st = pickle.load(fh)
        if st.get("version") != CHECKPOINT_VERSION:
            raise InputError("checkpoint", str(path),
                             f"has version {st.get('version')}, expected {CHECKPOINT_VERSION}")
        if _trajectory_config(st["config"]) != _trajectory_config(scenario.to_dict()):
            raise InputError("checkpoint", str(path),
                             "was written for a different scenario configuration")
        self = cls.__new__(cls)
        self._build_plant(scenario)
        sim = scenario.simulation
        self.truth.h_next, self.truth.n_rhs = st["h_next"], st["n_rhs"]
        self.t, self.y = st["t"], st["y"]
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = st["rng"]
        self.counters = st["counters"]
        self.recorder = Recorder.from_state_dict(st["recorder"])
        self._sma = deque(st["sma"])
        self._orbit_samples = len(self._sma)
        self.mean_altitude_km = st["mean_altitude_km"]
        self.deorbit_days, self.status = st["deorbit_days"], st["status"]
        self._next_retune = st["next_retune"]
        self._x_prior, self._prev = st["x_prior"], st["prev"]
        self._d_hat = st.get("d_hat", 0.0)
        self._d_hat_x = st.get("d_hat_x", 0.0)
        self._sd_acc = list(st.get("sd_acc", [0.0, 0.0]))
        self._detumble_hist = deque(st.get("detumble_hist", []))
        self._att_rng = np.random.default_rng([sim.seed, 10])
        self._att_filter, self._att_first = None, None
        self._att_stats = _new_attitude_stats()
        self._att_bad = 0
        att = st.get("attitude")
        if att is not None:
            self._att_bad = att.get("bad", 0)
            self._att_rng.bit_generator.state = att["rng"]
            self._att_first, self._att_stats = att["first"], dict(att["stats"])
            if att["filter"] is not None:
                fs = att["filter"]
                p = scenario.parameters
                self._att_filter = RigidBodyAttitudeFilter(
                    self.truth._phys[10:13], fs["q"], fs["omega"],
                    math.radians(p.target_attitude_noise_deg),
                    math.radians(p.target_attitude_rate_sigma0_deg_s),
                    p.target_attitude_com_sigma_m, p.target_attitude_torque_psd)
                self._att_filter.load_state_dict(fs)
                self._att_filter.last_nis = fs.get("last_nis", 0.0)
        self.certificates = st["certificates"]
        tu = st["tuning"]
        mpc = RobustMpcTracking.from_design(tu["tracking"], backend=sim.qp_backend, qp=tu["qp"])
        ms = st["mpc_state"]
        mpc._plan, mpc._plan_x, mpc.n_steps = ms["plan"], ms["plan_x"], ms["n_steps"]
        mpc.fallback_count, mpc.fallback_events = ms["fallback_count"], ms["fallback_events"]
        self.tuning = Tuning(tu["index"], tu["altitude_km"], tu["m_c"], tu["design"],
                             tu["disturbances"], mpc, tu["no_fire_s"], tu["synthesis_s"])
        self._set_fast_paths()
        return self

    # ------------------------------------------------------------------ results
    def summary(self, wall_s: float) -> dict[str, Any]:
        """Headline metrics (the keys of ``summary.json``)."""
        c = self.counters
        fuel_cg = c.fuel_cg_kg
        total = c.fuel_ion_kg + float(fuel_cg.sum())
        n = max(c.steps, 1)
        return {
            "status": self.status,
            "deorbit_days": self.deorbit_days,
            "simulated_days": self.t / DAY,
            "final_altitude_km": self.mean_altitude_km,
            "fuel_kg": {"ion": c.fuel_ion_kg, "cg_radial": float(fuel_cg[0]),
                        "cg_out_of_plane": float(fuel_cg[1]), "total": total},
            "cold_gas_share_pct": 100.0 * float(fuel_cg.sum()) / total if total > 0 else 0.0,
            "chaser_mass_kg": float(self.y[19]),
            "mass_balance_kg": float(self.params.m_c0 - self.y[19]) - total,
            "control_instants": c.steps,
            "control_instants_outside_X": c.outside_x,
            "qp_fallbacks": c.qp_fallbacks,
            "qp_solve_mean_s": c.qp_time_s / n,
            "qp_solve_max_s": c.qp_time_max_s,
            "ict_saturations": c.ict_saturations,
            "cg_firings": {"radial": int(c.firings[0]), "out_of_plane": int(c.firings[1])},
            "max_target_rate_deg_s": c.max_rate_deg_s,
            "retunes": c.retunes,
            "truth_rhs_evaluations": int(self.truth.n_rhs),
            "wall_s": wall_s,
            "wall_propagation_s": c.wall_propagation_s,
            "wall_controller_s": c.wall_controller_s,
            "wall_navigation_s": c.wall_navigation_s,
            "wall_attitude_filter_s": c.wall_attitude_s,
            "navigation": self.params.navigation,
            "no_fire_threshold": self.params.no_fire_threshold,
            "pulse_modulation": self.params.pulse_modulation,
            "drag_feedforward_m_per_s2": self._d_hat / _TU**2,
            "w_usage_max": c.w_usage_max.tolist(),
            "w_margin_min": float(1.0 - np.max(c.w_usage_max)),
            "w_truth_usage_max": c.w_truth_usage_max.tolist(),
            "nav_error_max_m_m_per_min": c.nav_error_max.tolist(),
            "nav_error_usage_max": c.nav_error_usage_max.tolist(),
            **self._attitude_summary(),
            **({"radial_feedforward_m_per_s2": self._d_hat_x / _TU**2}
               if self.params.radial_feedforward_gain > 0.0 else {}),
        }

    def _attitude_summary(self) -> dict[str, Any]:
        """The target-attitude estimate's errors against the truth (``"estimated"`` only)."""
        out: dict[str, Any] = {"target_attitude_source": self.params.target_attitude_source}
        st = self._att_stats
        if self.params.target_attitude_source == "estimated" and st["n"] > 0:
            n = st["n"]
            out["target_attitude_error_deg"] = {"rms": math.sqrt(st["att_sq"] / n),
                                                "max": st["att_max"]}
            out["target_rate_error_deg_s"] = {"rms": math.sqrt(st["rate_sq"] / n),
                                              "max": st["rate_max"]}
            flt = self._att_filter
            out["target_attitude_restarts"] = int(st.get("restarts", 0))
            if flt is not None:
                out["target_com_offset_estimate_m"] = flt.d.tolist()
                out["target_com_offset_sigma_m"] = np.sqrt(np.diag(flt.P)[6:9]).tolist()
        return out

    def done(self) -> bool:
        return self.status != "running" or self.t >= self.scenario.simulation.max_days * DAY
