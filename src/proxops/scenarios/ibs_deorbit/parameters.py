"""Parameters of the IBS deorbit scenario (Urrios et al. 2024, Tables 1, 6, 7 and Sec. 4).

Two frozen dataclasses, flat on purpose (one field per number, so that a TOML table maps onto
them one to one):

* :class:`IBSDeorbitParameters` -- beam (Table 1), chaser and target (Table 6), orbit (Sec. 5),
  initial state (Table 7), controller tuning (Sec. 4.5.3), uncertainties (Secs. 2.4, 4.4) and
  the design choices the paper leaves open (beam-gradient model, sensor bounds, beam noise).
* :class:`DisturbanceSettings` -- the worst-case assumptions of the disturbance bounding of
  Sec. 4.4 (J2 and drag cases, eccentricity and samples of the linearisation check).

Units are SI (m, s, kg, N) unless the field name says otherwise (``_deg``, ``_km``,
``_m_per_min``). Every check raises :class:`~proxops.validation.InputError` naming the field,
its value and the rule broken.

Choices made where the paper is ambiguous (see ``notes/paper.md``):

* ``sensor_model``: ``"paper-W"`` (default; 0.05 m, 0.06 m/min, the values put into W in
  Sec. 4.4.4), ``"lidar"`` (+-1 cm, +-5 cm/min, Sec. 2.4) or ``"none"`` (perfect
  measurements, for sensitivity studies). The disturbance set uses the bound
  of the selected model, which must be the one the simulation draws from.
* ``beam_noise_on``: where the +-5 % beam-force noise acts. ``"target"`` (default: Sec. 2.4
  says "the force exerted on the target can vary as much as +-5 % of the nominal value"; the
  relative acceleration 0.05 F_ITT / m_T reproduces the paper's 6e-3 m / 1e-4 m/s of eq. 62, and
  it is what the closed-loop simulation perturbs); ``"chaser"`` (5 % of F_ITT on the ICT,
  0.05 F_ITT / m_C, the literal reading of "in the case of the ICT"); ``"both"`` (sum).
* ``beam_gradient_model`` / ``beam_gradient_structure``: see
  :mod:`proxops.control.beam_gradient`. Default ``"none"`` (c = 0): inside X the beam fully
  hits the target, and for the paper's own force model (distance-independent, along the rays
  through the vertex) the full-impact force has exactly zero gradient there, so c = 0 is the
  exact linearisation of the truth about the station. ``"far-field"`` / ``"cannonball"`` give
  the paper's ``(c, -2c, c)`` structure with c = F_ITT / (m_T (d_CT - d_V)) = 1.665e-6 s^-2; the
  mismatch between that model and the truth is then bounded in W (source
  ``gradient_mismatch``), which more than doubles the along-track width of W.
* ``detumble_gain`` [m per N m s], ``detumble_max_offset`` [m]: an outer loop that is not
  in the paper (0 = off, the paper's controller). With the beam fully on the target the torque
  about its centre is ``M = F (x_z, 0, -x_x)`` in CLVLH (x the virtual state), so the chaser's
  mean radial and out-of-plane offsets set the secular torque. The loop sets the MPC's
  equilibrium target (eq. 63) to ``x_r = k (H_z, 0, -H_x)`` (clipped), with H the target's
  angular momentum in CLVLH, which makes ``dH/dt = -F k H`` in those axes and damps the
  tumbling instead of letting noise-driven offsets spin the target up.
* ``detumble_filter_steps`` (issue 10, session 6; default 1 = no filter): the detumbling
  reference is the mean of the last ``detumble_filter_steps`` references ``k (H_z, -H_x)``
  (each clipped). With the target's COM off its centre the beam torque ``F x d`` turns with
  the target, so H and the reference oscillate at the rotation period (26 mm rms with a
  1-m offset against 4-7 mm without) and the MPC spends cold gas following them; the
  secular part, which sets the rate, is kept by a mean over a fraction of the loop's time
  constant ``1 / (F k)`` (~5 h).
* ``detumble_rate_frame`` (issue 10, session 7): the rotation the detumbling loop damps.
  ``"inertial"`` (session 4's loop): ``H = I omega``. ``"lvlh"``: the rotation relative to
  the chaser's LVLH frame, ``H = I (omega - omega_LVLH)``, ``omega_LVLH = (0, 0, n)`` in
  CLVLH. With the target's COM at ``d`` from its centre the beam's ``F x d`` (0.165 N m per
  metre, ten times the loop's authority) makes the target a pendulum in the beam, period
  ``2 pi sqrt(I / (F |d|))`` ~ 90 min for 1 m, whose rest attitude (``d`` along the beam)
  turns with the frame once per orbit. The inertial loop fights that turning for the whole
  mission: it holds a radial reference ``k I n`` (42 mm), the pendulum hangs ~2 deg off its
  rest to cancel it, and the swing does not damp (the reference moves 4.8-6.7 mm per step
  over 3 days), which is the COM offset's extra cold gas. The LVLH loop damps the swing about
  the turning rest attitude (the target then turns at n ~ 0.06 deg/s, the rate of its rest
  attitude) and holds no mean offset; without a COM offset it spins the target up to n.
  Measured (whole missions, docs/RESULTS.md): cold gas 0.87-0.90% with the sampled COM
  offsets against 1.15-1.16% for the inertial loop; the ``zenit2`` preset flies ``"lvlh"``.
* ``target_attitude_source`` (issue 10, session 8): what the detumbling loop reads.
  ``"truth"`` (default): the target's attitude and rate from the truth plant. ``"estimated"``:
  the estimate of a multiplicative EKF (:class:`proxops.estimation.RigidBodyAttitudeFilter`)
  fed one attitude sample per control interval (a lidar point-cloud pose, noise
  ``target_attitude_noise_deg`` per axis, Gaussian, body axes, its own random stream so the
  other noises keep their draws), with the beam's force and torque about the target's centre
  as inputs (the chaser's beam model, the same kernel as the truth, evaluated at the
  estimated relative position and attitude, nominal beam scale). The filter also estimates
  the COM offset (prior ``target_attitude_com_sigma_m`` per axis; 0 = not estimated), and
  starts from the first two samples (shooting, :meth:`~proxops.estimation.
  RigidBodyAttitudeFilter.from_two_measurements`), so the loop holds a zero reference over
  the first interval. ``target_attitude_torque_psd`` [N^2 m^2 s] is the unmodelled torque
  (the +-5 % beam noise on ``F x d``, held over T_c: ~3e-4 for |d| = 1.7 m; default 1e-3);
  ``target_attitude_rate_sigma0_deg_s`` the rate's extra uncertainty at the start.
  The loop's momentum then uses ``q_hat, omega_hat``; ``detumble_rate_frame`` applies.
* ``drag_feedforward_gain`` [-]: offset-free along-track control (issue 10; 0 = off, the
  paper's controller). The constant part of the along-track disturbance (differential drag)
  is estimated by integrating the controller-visible one-step mismatch,
  ``d <- d + g (B_v^-1 w_hat_v)_y`` every step (clipped to W's along-track drag bound), and
  ``-d`` is added to the ICT command (eq. 14, continuous). Without it the MPC's proportional
  action holds the chaser off its station by the drag: measured -16 cm radial and -38 cm
  along-track in the last days of the mission, where the radial offset spins the target up.
* ``drag_feedforward_in_navigation`` (default true, issue 10 session 4): the navigation
  filter's time update adds the estimated disturbance ``B e_y d`` to the applied commands.
  Without it (false: session 3's loop) the filter's prediction has the feed-forward's ``-d``
  in its input but not the drag it cancels, so the state the MPC sees carries ``-d`` as a
  constant disturbance that the filter's small gain corrects only in part, and the MPC's
  proportional action holds the truth off station: 2.6 cm radial / 2.9 cm along-track at
  400 km against 0.2 / 0.08 cm with it (``tests/test_ibs_mission.py``); -16 cm along-track
  at the end of the deorbit, the same with a 4 x faster feed-forward (docs/RESULTS.md).
  Only with ``navigation = "kalman"``.
* ``radial_feedforward_gain`` [-] (issue 10 session 10; 0 = off, the default): offset-free
  radial control, the along-track feed-forward's construction on the radial axis. The
  constant part of the radial disturbance is estimated by integrating the controller-visible
  one-step mismatch, ``d_x <- d_x + g (B_v^-1 w_hat_v)_x`` every step, clipped to
  ``|d_x| <= w_proc,vx / B_vx`` (the radial acceleration that fills the process part of W's
  radial velocity half-width in one step), and ``-d_x`` is added to the radial cold-gas
  command before the pulse modulation (eq. 29); with ``drag_feedforward_in_navigation`` the
  navigation filter's time update adds ``B e_x d_x`` too. The tracking MPC alone answers a
  persistent radial disturbance with a station offset (issue 10 session 9: -2 cm in the
  exponential atmosphere, whose beam torque spins the target up).
* ``navigation``: what the MPC is fed. ``"kalman"`` (default: what a real chaser flies) -- a
  steady-state Kalman filter on the controller's model with the applied commands as inputs
  and the simulated sensors as measurements (:mod:`proxops.estimation`); its process noise
  is the W sources other than the sensors (uniform on their boxes, scaled by
  ``navigation_q_scale``), and W then holds the guaranteed one-step mismatch of the
  *estimate* (``disturbances``, source ``sensors``). ``"raw"``: the paper-literal loop, the
  noisy measurement itself, with ``w_sensor_model``'s bounds in W.
* ``navigation_q_scale_z`` (issue 10 session 5): the scale of the out-of-plane channel's
  (z, v_z) process noise in the navigation filter; 0 (default) = ``navigation_q_scale``.
  The z channel is decoupled from the in-plane one in the HCW model, so only its gain changes.
  The guaranteed error bound E always uses the unscaled W sources. Measured (seed 1, whole
  zenit2 mission, 0.01): 24654 out-of-plane firings against 55809, but the slow z estimate
  lags the out-of-plane disturbance below ~500 km and the target spins up to 12 deg/s
  (docs/RESULTS.md, issue 10 session 5): an option, not a default.
* ``no_fire_threshold``: ``"derived"`` (default: eq. 56 evaluated on the design's model,
  0.029 s at 840 km) or ``"paper"`` (the paper's stated 0.15 s, ``no_fire_paper_s``); in
  both cases the filter source of W covers the error of a skipped pulse.
* ``radial_dead_band_s``, ``out_of_plane_dead_band_s`` [s]: on-time below which the radial
  (x) / out-of-plane (z) cold-gas thruster does not fire (0 = the no-fire threshold above).
  A larger value is a dead band on that command: the skipped pulse is bounded in W's filter
  source (:func:`~.disturbances.skipped_pulse_bound`), so the robust guarantees still hold
  as long as the tuning is feasible (issue 10: the noise-driven firings). Default: none (0 s)
  on both; measured with 1 s out of plane: no out-of-plane firing in a day, against 646 at
  the no-fire threshold (W's z half-widths grow by 6 mm and 6 mm/min), but the target spun
  up to 35.6 deg/s in 50 days (docs/RESULTS.md).
* ``pulse_modulation``: what happens to a command below its threshold (the larger of the
  no-fire threshold and the dead band). ``"threshold"`` (default, the paper's Sec. 4.4.1): it
  is dropped. ``"sigma-delta"`` (issue 10): it is accumulated and delivered with a later
  command once the accumulated pulse reaches the threshold
  (:func:`proxops.control.onoff.sigma_delta_command`); the delivered impulse then never lags
  the commanded one by more than the threshold pulse's impulse, and W's filter source holds
  the per-step error ``B (u_applied - u)``, at most twice the skipped-pulse bound.
* ``w_drag_axes``: how W's drag source is bounded. ``"lvlh"`` (default, issue 10): each
  LVLH component of the differential drag separately (``DisturbanceSettings.drag_per_axis``;
  drag acts along the air-relative velocity, so its out-of-plane part is 6 % of the norm and
  its radial part is that of the flight-path angle); ``"norm"``: the paper's norm on every
  axis (Sec. 4.4.3). With the norm the out-of-plane process noise of the navigation filter is
  16 times the physical one and its gain passes the lidar noise to the MPC (docs/RESULTS.md).
* ``w_raw_sensor_term`` (issue 10, session 6; only with ``navigation = "raw"``): the sensing
  term of W. ``"paper"`` (default, Sec. 4.4.4): the sensor bound ``h_v`` once.
  ``"difference"``: ``h_v + |A| h_v``, the bound of ``v+ - A v``, which is what the sensor
  error puts into the one-step mismatch the MPC sees when it is fed the raw sample
  (``w_hat = w + v+ - A v``). Measured: the paper's term lets the mismatch reach 2.0 x W out
  of plane (1.25 x with the norm drag bound) from the first steps; with ``"difference"`` it
  stays inside W (``examples/ibs_raw_w_usage.py``, docs/RESULTS.md). With the norm drag bound
  no robust MPC exists for that W (the tightened sets are empty).
* ``truth_j2``, ``truth_drag``: switch J2 or drag off in the truth plant only (studies of
  the deorbit time); the controller and W are unchanged.
* ``r_c0_tlvlh``: Table 7 prints the chaser position in km; it is 12 **m** (unit slip).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from proxops.control.beam_gradient import GRADIENT_MODELS, GRADIENT_STRUCTURES
from proxops.validation import InputError, require_choice, require_finite, require_positive

if TYPE_CHECKING:
    from proxops.ibs.plume import BeamParameters

__all__ = [
    "BEAM_NOISE_TARGETS",
    "GRADIENT_MODELS",
    "GRADIENT_STRUCTURES",
    "NAVIGATION_MODES",
    "NO_FIRE_THRESHOLDS",
    "SENSOR_MODELS",
    "DisturbanceSettings",
    "IBSDeorbitParameters",
]

SENSOR_MODELS = ("paper-W", "lidar", "none")
_MIN_ORBIT_KM = 100.0  # lowest mean altitude accepted for a tuning (Karman line) [km]
BEAM_NOISE_TARGETS = ("chaser", "target", "both")
NAVIGATION_MODES = ("raw", "kalman")
NO_FIRE_THRESHOLDS = ("derived", "paper")
PULSE_MODULATIONS = ("threshold", "sigma-delta")
W_DRAG_AXES = ("lvlh", "norm")
W_RAW_SENSOR_TERMS = ("paper", "difference")
DETUMBLE_RATE_FRAMES = ("inertial", "lvlh")
TARGET_ATTITUDE_SOURCES = ("truth", "estimated")


def _positive_fields(obj: Any, names: tuple[str, ...]) -> None:
    for name in names:
        object.__setattr__(obj, name, require_positive(name, getattr(obj, name)))


def _vector_field(obj: Any, name: str, size: int) -> None:
    arr = require_finite(name, getattr(obj, name))
    if arr.shape != (size,):
        raise InputError(name, arr, f"must have {size} entries, got shape {arr.shape}")
    object.__setattr__(obj, name, tuple(float(v) for v in arr))


def _open_unit(name: str, value: Any) -> float:
    x = float(require_finite(name, value))
    if not 0.0 < x < 1.0:
        raise InputError(name, x, "must lie in the open interval (0, 1)")
    return x


def _count(name: str, value: Any, minimum: int = 1, maximum: int | None = None,
           why: str = "") -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(name, value, f"must be an integer >= {minimum}")
    if maximum is not None and value > maximum:
        raise InputError(name, value, f"must be an integer in [{minimum}, {maximum}] ({why})")
    return int(value)


@dataclass(frozen=True)
class IBSDeorbitParameters:
    """Every number of the IBS deorbit scenario (defaults: the paper's values).

    Beam, paper Table 1 (``C ~ 6``):
        beam_r0 [m], ion_mass [kg], beam_n0 [m^-3], beam_u0 [m/s], alpha0_deg [deg], beam_c [-]
    Chaser, Table 6 and Sec. 5:
        m_c0 [kg] initial mass, area_c [m^2] frontal area, cd_c [-], d_v [m] COM to ITT
        vertex, f_itt [N], ict_max_ratio [-] (F_ICT,max = ict_max_ratio F_ITT), f_cg [N],
        isp_ib [s], isp_cg [s], d_ct [m] chaser-target COM distance
    Target (Zenit-2 second stage), Table 6 and Sec. 5:
        m_t [kg], r_c [m] radius, h_c [m] height, cd_t [-], target_com_offset [m] the
        centre of mass from the cylinder's centre in body axes (truth only: the beam torque
        is taken about it; default 0, the paper's uniform cylinder; Sec. 5 estimates up to
        ~2 m, :mod:`proxops.sim.truth.ibs`)
    Orbit, Sec. 5: inclination_deg (used by the J2 term of W; the orbit itself is the Table 7
    state below, whose 839 x 849 km perigee x apogee the paper quotes)
    Initial state, Table 7 (ECI for the target, TLVLH for the chaser):
        r_t0_eci [m], v_t0_eci [m/s], r_c0_tlvlh [m], v_c0_tlvlh [m/s], q_ib0 (scalar first),
        omega_t0_deg [deg/s] (the chaser's initial mass is ``m_c0``, one parameter per
        physical quantity: the simulation starts from it and the first tuning uses it)
    Controller, Secs. 4.2-4.5.3 (sets in metres and minutes, ``time_unit = 60`` s):
        t_c [s], horizon N, q_diag, r_diag, t_diag, lambda_t, v_max_m_per_min, d_min [m],
        initial_altitude_km, retune_altitudes_km, mission_end_altitude_km, time_unit [s]
    Beam gradient c of A_c (eq. 31): beam_gradient_model, beam_gradient_structure
    Uncertainties, Secs. 2.4 and 4.4:
        sensor_model, sensor_lidar = (dr [m], dv [m/min]), sensor_paper_w = (dr, dv),
        beam_noise_fraction, beam_noise_on, cg_min_on_time [s] (cold-gas minimum pulse,
        ~10 ms, Sec. 4.4.1)
    Beam discretization (Sec. 3.5): n_alpha, n_beta
    Atmosphere model name (``proxops.astro.atmosphere.get_atmosphere``): atmosphere
    """

    # --- beam, Table 1
    beam_r0: float = 0.1894
    ion_mass: float = 2.18e-25
    beam_n0: float = 4.13e15
    beam_u0: float = 71580.0
    alpha0_deg: float = 7.0
    beam_c: float = 6.0
    # --- chaser, Table 6
    m_c0: float = 500.0
    area_c: float = 4.0
    cd_c: float = 2.2
    d_v: float = 1.0
    f_itt: float = 0.1648
    ict_max_ratio: float = 2.0
    f_cg: float = 0.050
    isp_ib: float = 3613.0
    isp_cg: float = 100.0
    d_ct: float = 12.0
    # --- target, Table 6
    m_t: float = 9000.0
    r_c: float = 2.0
    h_c: float = 12.0
    cd_t: float = 2.2
    target_com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # --- orbit, Sec. 5
    inclination_deg: float = 71.0
    # --- initial state, Table 7
    r_t0_eci: tuple[float, float, float] = (7217.14e3, 0.0, 0.0)
    v_t0_eci: tuple[float, float, float] = (0.0, 2.420e3, 7.029e3)
    r_c0_tlvlh: tuple[float, float, float] = (0.0, 12.0, 0.0)
    v_c0_tlvlh: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q_ib0: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 0.5)
    omega_t0_deg: tuple[float, float, float] = (0.0347, 0.0, 0.1970)
    # --- controller tuning, Sec. 4.5.3
    t_c: float = 120.0
    horizon: int = 10
    q_diag: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    r_diag: tuple[float, float, float] = (100.0, 10.0, 100.0)
    t_diag: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    lambda_t: float = 0.99
    v_max_m_per_min: float = 1.0
    d_min: float = 3.0
    initial_altitude_km: float = 840.0
    retune_altitudes_km: tuple[float, ...] = (740.0, 640.0, 540.0, 440.0)
    mission_end_altitude_km: float = 340.0
    time_unit: float = 60.0
    # --- beam-gradient term c of A_c, eq. (31)
    beam_gradient_model: str = "none"
    beam_gradient_structure: str = "paper"
    # --- uncertainties, Secs. 2.4 and 4.4
    sensor_model: str = "lidar"
    w_sensor_model: str = "paper-W"
    sensor_lidar: tuple[float, float] = (0.01, 0.05)
    sensor_paper_w: tuple[float, float] = (0.05, 0.06)
    beam_noise_fraction: float = 0.05
    beam_noise_on: str = "target"
    cg_min_on_time: float = 0.010
    # --- relative navigation and the no-fire threshold (issue 10)
    navigation: str = "kalman"
    navigation_q_scale: float = 0.3
    navigation_q_scale_z: float = 0.0
    no_fire_threshold: str = "derived"
    no_fire_paper_s: float = 0.15
    radial_dead_band_s: float = 0.0
    out_of_plane_dead_band_s: float = 0.0
    pulse_modulation: str = "threshold"
    w_drag_axes: str = "lvlh"
    w_raw_sensor_term: str = "paper"
    # --- truth-model switches (for studies that isolate an effect; the controller keeps W)
    truth_j2: bool = True
    truth_drag: bool = True
    # --- beam-torque detumbling (not in the paper; 0 = the paper's controller)
    detumble_gain: float = 0.0
    detumble_max_offset: float = 0.03
    detumble_filter_steps: int = 1
    detumble_rate_frame: str = "inertial"
    target_attitude_source: str = "truth"
    target_attitude_noise_deg: float = 1.0
    target_attitude_torque_psd: float = 1e-3
    target_attitude_com_sigma_m: float = 1.0
    target_attitude_rate_sigma0_deg_s: float = 0.01
    drag_feedforward_gain: float = 0.0
    drag_feedforward_in_navigation: bool = True
    radial_feedforward_gain: float = 0.0
    # --- beam discretization, Sec. 3.5
    n_alpha: int = 100
    n_beta: int = 20
    # --- atmosphere
    atmosphere: str = "us76"

    def __post_init__(self) -> None:
        _positive_fields(self, (
            "beam_r0", "ion_mass", "beam_n0", "beam_u0", "alpha0_deg", "beam_c",
            "m_c0", "area_c", "cd_c", "d_v", "f_itt", "ict_max_ratio", "f_cg", "isp_ib",
            "isp_cg", "d_ct", "m_t", "r_c", "h_c", "cd_t",
            "t_c", "v_max_m_per_min", "d_min", "initial_altitude_km",
            "mission_end_altitude_km", "time_unit", "beam_noise_fraction", "cg_min_on_time",
        ))
        if not self.alpha0_deg < 90.0:
            raise InputError("alpha0_deg", self.alpha0_deg, "must lie in (0, 90) deg")
        if self.ict_max_ratio < 1.0:
            # u_min,ICT < 0 needs F_ICT,max > F_ITT (eq. 45)
            raise InputError("ict_max_ratio", self.ict_max_ratio,
                             "must be >= 1 (F_ICT,max >= F_ITT, else no negative in-track control)")
        inc = float(require_finite("inclination_deg", self.inclination_deg))
        if not 0.0 <= inc <= 180.0:
            raise InputError("inclination_deg", inc, "must lie in [0, 180] deg")
        object.__setattr__(self, "inclination_deg", inc)
        for name, size in (("r_t0_eci", 3), ("v_t0_eci", 3), ("r_c0_tlvlh", 3),
                           ("v_c0_tlvlh", 3), ("q_ib0", 4), ("omega_t0_deg", 3),
                           ("q_diag", 6), ("r_diag", 3), ("t_diag", 6),
                           ("sensor_lidar", 2), ("sensor_paper_w", 2),
                           ("target_com_offset", 3)):
            _vector_field(self, name, size)
        d = self.target_com_offset
        if math.hypot(d[0], d[1]) >= self.r_c or abs(d[2]) >= 0.5 * self.h_c:
            raise InputError("target_com_offset", list(d),
                             "must lie inside the target cylinder (|(x, y)| < r_c, "
                             "|z| < h_c / 2, body axes, z the cylinder's axis) [m]")
        if abs(np.linalg.norm(self.q_ib0) - 1.0) > 1e-6:
            raise InputError("q_ib0", self.q_ib0, "must be a unit quaternion (|q| = 1)")
        for name in ("q_diag", "t_diag"):
            if min(getattr(self, name)) < 0.0:
                raise InputError(name, getattr(self, name), "must be >= 0 (a PSD weight)")
        if min(self.r_diag) <= 0.0:
            raise InputError("r_diag", self.r_diag, "must be > 0 (a positive definite weight)")
        for name in ("sensor_lidar", "sensor_paper_w"):
            if min(getattr(self, name)) < 0.0:
                raise InputError(name, getattr(self, name), "bounds must be >= 0")
        object.__setattr__(self, "lambda_t", _open_unit("lambda_t", self.lambda_t))
        # resource bounds: the condensed QP grows as N^2 (paper N = 10); a beam grid of
        # n_alpha x n_beta rays is evaluated at every right-hand side (paper 100 x 20; the
        # benchmark's reference grid is 2000 x 2000)
        object.__setattr__(self, "horizon", _count("horizon", self.horizon, 1, 200,
                                                   "the QP grows as N^2; the paper uses 10"))
        for name in ("n_alpha", "n_beta"):
            object.__setattr__(self, name, _count(name, getattr(self, name), 1, 5000,
                                                  "rays per right-hand side; paper 100 x 20"))
        for name in ("detumble_gain", "detumble_max_offset"):
            v = float(require_finite(name, getattr(self, name)))
            if v < 0.0:
                raise InputError(name, v, "must be >= 0")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "detumble_filter_steps", _count(
            "detumble_filter_steps", self.detumble_filter_steps, 1, 10000,
            "control steps averaged; one orbit is ~50"))
        for name in ("drag_feedforward_gain", "radial_feedforward_gain"):
            g = getattr(self, name)
            if isinstance(g, bool) or not isinstance(g, (int, float)) or not 0.0 <= g <= 1.0:
                raise InputError(name, g, "must be a number in [0, 1]")
            object.__setattr__(self, name, float(g))
        if self.beam_noise_fraction >= 1.0:
            raise InputError("beam_noise_fraction", self.beam_noise_fraction, "must be < 1")
        if not isinstance(self.atmosphere, str):
            raise InputError("atmosphere", self.atmosphere, "must be a model name")
        alts = require_finite("retune_altitudes_km", self.retune_altitudes_km)
        if alts.ndim != 1:
            raise InputError("retune_altitudes_km", alts, "must be a 1-D sequence")
        # every tuning altitude is one where the design evaluates the drag (atmosphere range)
        self.check_altitude_km("initial_altitude_km", self.initial_altitude_km)
        for a in alts:
            self.check_altitude_km("retune_altitudes_km", a)
        self.check_altitude_km("mission_end_altitude_km", self.mission_end_altitude_km)
        # the schedule decreases strictly: name the field that breaks it
        if alts.size and not alts[0] < self.initial_altitude_km:
            raise InputError("initial_altitude_km", self.initial_altitude_km,
                             f"must exceed the first re-tuning altitude {alts[0]:g} km "
                             "(retune_altitudes_km)")
        if np.any(np.diff(alts) >= 0.0):
            raise InputError("retune_altitudes_km", tuple(alts.tolist()),
                             "must decrease strictly")
        last = float(alts[-1]) if alts.size else self.initial_altitude_km
        if not self.mission_end_altitude_km < last:
            raise InputError("mission_end_altitude_km", self.mission_end_altitude_km,
                             f"must be below the last tuning altitude {last:g} km "
                             "(retune_altitudes_km, or initial_altitude_km without re-tuning)")
        object.__setattr__(self, "retune_altitudes_km", tuple(float(a) for a in alts))
        require_choice("sensor_model", self.sensor_model, SENSOR_MODELS)
        require_choice("w_sensor_model", self.w_sensor_model, SENSOR_MODELS)
        sim, cov = self._bounds(self.sensor_model), self._bounds(self.w_sensor_model)
        if sim[0] > cov[0] or sim[1] > cov[1]:
            # name every field involved: the one the user changed may be either bound table
            def bounds_of(model: str) -> str:
                return {"none": "none", "paper-W": "sensor_paper_w",
                        "lidar": "sensor_lidar"}.get(model, model)

            raise InputError("w_sensor_model", self.w_sensor_model,
                             f"its bounds ({bounds_of(self.w_sensor_model)}) {cov} must cover "
                             f"the simulated sensor noise ({bounds_of(self.sensor_model)}) {sim} "
                             f"of sensor_model = {self.sensor_model!r} (robustness needs w in W)")
        require_choice("beam_noise_on", self.beam_noise_on, BEAM_NOISE_TARGETS)
        require_choice("navigation", self.navigation, NAVIGATION_MODES)
        for name in ("truth_j2", "truth_drag", "drag_feedforward_in_navigation"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(name, getattr(self, name), "must be true or false")
        require_choice("no_fire_threshold", self.no_fire_threshold, NO_FIRE_THRESHOLDS)
        require_choice("w_drag_axes", self.w_drag_axes, W_DRAG_AXES)
        require_choice("w_raw_sensor_term", self.w_raw_sensor_term, W_RAW_SENSOR_TERMS)
        require_choice("pulse_modulation", self.pulse_modulation, PULSE_MODULATIONS)
        require_choice("detumble_rate_frame", self.detumble_rate_frame, DETUMBLE_RATE_FRAMES)
        require_choice("target_attitude_source", self.target_attitude_source,
                       TARGET_ATTITUDE_SOURCES)
        for name, strict, hi, rule in (  # strict: > 0, else >= 0
                ("target_attitude_noise_deg", True, 30.0, "a noise in (0, 30] deg per axis"),
                ("target_attitude_torque_psd", False, 1e3, "a PSD in [0, 1e3] N^2 m^2 s"),
                ("target_attitude_com_sigma_m", False, 10.0, "a standard deviation in [0, 10] m"),
                ("target_attitude_rate_sigma0_deg_s", True, 10.0,
                 "a standard deviation in (0, 10] deg/s")):
            v = getattr(self, name)
            if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                    or v < 0.0 or (strict and v == 0.0) or v > hi):
                raise InputError(name, v, f"must be {rule}")
            object.__setattr__(self, name, float(v))
        for name in ("navigation_q_scale", "no_fire_paper_s"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        qz = self.navigation_q_scale_z
        if (isinstance(qz, bool) or not isinstance(qz, (int, float)) or not math.isfinite(qz)
                or qz < 0.0):
            raise InputError("navigation_q_scale_z", qz,
                             "must be a number >= 0 (0: the same as navigation_q_scale)")
        object.__setattr__(self, "navigation_q_scale_z", float(qz))
        for name in ("radial_dead_band_s", "out_of_plane_dead_band_s"):
            db = getattr(self, name)
            if (isinstance(db, bool) or not isinstance(db, (int, float))
                    or not math.isfinite(db) or not 0.0 <= db < self.t_c):
                raise InputError(name, db, f"must be a number of seconds in [0, t_c = {self.t_c})")
            object.__setattr__(self, name, float(db))
        require_choice("beam_gradient_model", self.beam_gradient_model, GRADIENT_MODELS)
        require_choice("beam_gradient_structure", self.beam_gradient_structure,
                       GRADIENT_STRUCTURES)
        # geometry of the station keeping (paper eqs. 39-40): the origin must lie in X
        rs = math.hypot(self.r_c, 0.5 * self.h_c)  # no overflow for extreme values
        if not self.d_ct - self.d_v > rs + self.d_min:
            raise InputError("d_ct", self.d_ct,
                             f"must exceed d_v + sqrt(r_c^2 + (h_c/2)^2) + d_min = "
                             f"{self.d_v + rs + self.d_min:.4g} m (eq. 40: Delta_y_min < 0)")
        # r_c / sin(alpha0) > d_ct - d_v, multiplied out (sin(alpha0) may underflow to 0)
        if not self.r_c > (self.d_ct - self.d_v) * math.sin(math.radians(self.alpha0_deg)):
            raise InputError("d_ct", self.d_ct,
                             "must be < d_v + r_c / sin(alpha0_deg) (eq. 39: Delta_y_max > 0, "
                             "the beam must fully hit the target at the nominal station)")

    # ------------------------------------------------------------------ rules
    def check_altitude_km(self, field: str, value: Any) -> float:
        """Return the mean altitude ``value`` [km]; fail (naming ``field``) unless it is a
        finite number in [100 km, top of the atmosphere model's range], the rule every tuning
        altitude and ``proxops design --altitude`` obey (the design evaluates the drag there)."""
        from proxops.astro.atmosphere import model_range_m

        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise InputError(field, value, "must be a number of km")
        x = float(value)
        hi = model_range_m(self.atmosphere)[1] / 1e3
        if not (math.isfinite(x) and _MIN_ORBIT_KM <= x <= hi):
            raise InputError(field, value, f"must lie in [{_MIN_ORBIT_KM:g}, {hi:g}] km "
                             f"(an orbit inside the {self.atmosphere} atmosphere model's range)")
        return x

    # ------------------------------------------------------------------ derived values
    @property
    def alpha0(self) -> float:
        """Beam divergence half-angle [rad]."""
        return math.radians(self.alpha0_deg)

    @property
    def f_ict_max(self) -> float:
        """Maximum ICT force F_ICT,max = ict_max_ratio F_ITT [N] (Table 6)."""
        return self.ict_max_ratio * self.f_itt

    @property
    def r_ref(self) -> np.ndarray:
        """Reference target position in CLVLH ``[0, -d_CT, 0]`` [m] (Sec. 4.2)."""
        return np.array([0.0, -self.d_ct, 0.0])

    @property
    def vertex(self) -> np.ndarray:
        """Beam cone vertex in CLVLH ``[0, -d_V, 0]`` [m] (Sec. 3.3)."""
        return np.array([0.0, -self.d_v, 0.0])

    @property
    def beam_distance(self) -> float:
        """Nominal distance D = d_CT - d_V from the beam vertex to the target centre [m]."""
        return self.d_ct - self.d_v

    @property
    def apparent_sphere_radius(self) -> float:
        """R_as = (R_c + H_c/2)/2 [m] (Sec. 4.2), the cannonball radius of the target."""
        return 0.5 * (self.r_c + 0.5 * self.h_c)

    @property
    def tuning_altitudes_km(self) -> tuple[float, ...]:
        """Mean altitudes at which the controller is (re-)tuned: initial, then the re-tunes."""
        return (self.initial_altitude_km, *self.retune_altitudes_km)

    def _bounds(self, model: str) -> tuple[float, float]:
        if model == "none":
            return (0.0, 0.0)
        return self.sensor_paper_w if model == "paper-W" else self.sensor_lidar

    @property
    def sensor_bounds(self) -> tuple[float, float]:
        """(position [m], velocity [m/min]) bound of the simulated ``sensor_model``."""
        return self._bounds(self.sensor_model)

    @property
    def w_sensor_bounds(self) -> tuple[float, float]:
        """(position [m], velocity [m/min]) bound of ``w_sensor_model``, used in W."""
        return self._bounds(self.w_sensor_model)

    @property
    def v_max(self) -> float:
        """Velocity bound of eq. (41) in m/s."""
        return self.v_max_m_per_min / 60.0

    def beam_parameters(self) -> BeamParameters:
        """The Table 1 values as :class:`proxops.ibs.BeamParameters`."""
        from proxops.ibs.plume import BeamParameters

        return BeamParameters(r0=self.beam_r0, ion_mass=self.ion_mass, n0=self.beam_n0,
                              u0=self.beam_u0, alpha0_deg=self.alpha0_deg, c=self.beam_c)

    def replace(self, **changes: Any) -> IBSDeorbitParameters:
        """A copy with some fields changed (validated again)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise InputError("parameters", unknown, "unknown field name(s)")
        data = {f.name: getattr(self, f.name) for f in fields(self)}
        data.update(changes)
        return IBSDeorbitParameters(**data)


@dataclass(frozen=True)
class DisturbanceSettings:
    """Worst-case assumptions of the disturbance bounding (paper Sec. 4.4).

    J2 (Sec. 4.4.2): the target at ``j2_radius_factor`` R_E along [1,1,1]/sqrt(3) (the paper
    uses the Earth's radius itself as a worst case) and the chaser offset ``j2_offset`` [m];
    ``j2_frame`` adds the J2 turn of the chaser's LVLH frame, which eqs. 57-58 leave out
    (issue 10; False: the paper's term alone).
    Drag (Sec. 4.4.3): at ``drag_altitude_km``, area-to-mass ratios ``am_target`` and
    ``am_chaser`` [m^2/kg] (the most different of the ranges [1.4, 5.4]e-3 and [8, 11]e-3),
    offset ``drag_offset`` [m]; the orbit of the parameters' inclination is sampled at
    ``drag_samples`` arguments of latitude; ``drag_per_axis`` bounds each LVLH component
    separately instead of putting the norm on every axis (issue 10).
    Linearisation (Sec. 4.4.5): both orbits with eccentricity ``lin_eccentricity``,
    ``lin_anomalies`` true anomalies, ``lin_random_states`` random relative states of X on top of
    the vertices of X, random generator seed ``seed``; the model mean motion is that of
    ``lin_model_offset_km`` above the true mean altitude (the re-tuning step).
    Filter (Sec. 4.4.1): ``filter_grid`` points of u in [0, u_max] before the scalar refinement.
    """

    j2_radius_factor: float = 1.0
    j2_offset: tuple[float, float, float] = (20.0, 20.0, 20.0)
    j2_frame: bool = True
    drag_altitude_km: float = 340.0
    am_target: float = 1.4e-3
    am_chaser: float = 11e-3
    drag_offset: tuple[float, float, float] = (20.0, 20.0, 20.0)
    drag_samples: int = 72
    drag_per_axis: bool = False
    lin_eccentricity: float = 0.01
    lin_anomalies: int = 12
    lin_random_states: int = 200
    lin_model_offset_km: float = 100.0
    filter_grid: int = 401
    seed: int = 0

    def __post_init__(self) -> None:
        _positive_fields(self, ("j2_radius_factor", "drag_altitude_km", "am_target",
                                "am_chaser", "lin_model_offset_km"))
        _vector_field(self, "j2_offset", 3)
        if not isinstance(self.j2_frame, bool):
            raise InputError("j2_frame", self.j2_frame, "must be true or false")
        _vector_field(self, "drag_offset", 3)
        if not isinstance(self.drag_per_axis, bool):
            raise InputError("drag_per_axis", self.drag_per_axis, "must be true or false")
        e = float(require_finite("lin_eccentricity", self.lin_eccentricity))
        if not 0.0 <= e < 1.0:
            raise InputError("lin_eccentricity", e, "must lie in [0, 1)")
        object.__setattr__(self, "lin_eccentricity", e)
        object.__setattr__(self, "drag_samples", _count("drag_samples", self.drag_samples))
        object.__setattr__(self, "lin_anomalies", _count("lin_anomalies", self.lin_anomalies))
        object.__setattr__(self, "lin_random_states",
                           _count("lin_random_states", self.lin_random_states, 0))
        object.__setattr__(self, "filter_grid", _count("filter_grid", self.filter_grid, 3))
        object.__setattr__(self, "seed", _count("seed", self.seed, 0))
