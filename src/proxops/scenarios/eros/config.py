"""Configuration of the Eros navigation scenario (thesis Sec. 6.5, notes ch. 6 Sec. 4.1)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

import numpy as np

from proxops.estimation.eros_filters import SYNC_MODES, FilterTuning
from proxops.scenarios.scenario_file import check_field_type
from proxops.validation import InputError, require_choice, require_positive

_PLATES = 1708
"""Plates of the shipped Eros shape model (one landmark per plate at most)."""
_MAX_ORBIT_STEPS = 1e7
"""Orbit-filter steps of one run at most (14 days at 36 s are 33600)."""

__all__ = ["LEGACY_NAVIGATION", "ORBIT_ACTUATOR_LAG", "ORBIT_FILTER_DEGREE", "NavigationConfig",
           "require_inclination", "require_orbit_filter_degree", "require_orbit_radius",
           "require_seed", "require_transient_rate"]

# The orbit UKF's navigation default (issue 13, session 13; docs/RESULTS.md "Thesis ch. 6:
# Eros navigation"), the one statement of it for run eros-navigation (NavigationConfig), run
# eros and the sweeps (ErosRunConfig); the process integration is FilterTuning.orbit_process
# ("rk4"). Degree 6 + lag + RK4 met "degree-2 within ~0.5 %" at 30, 60, 90 and 120 deg.
ORBIT_FILTER_DEGREE = 6
"""Default degree of the orbit filter's estimated field (51 states; the thesis's is 4)."""
ORBIT_ACTUATOR_LAG = 0.1
"""Default rate [1/s] of the thrust transient (2.63) the orbit filter models: the truth's
(the thesis's filter takes the command itself, 0)."""
LEGACY_NAVIGATION = {"orbit_filter_degree": 4, "orbit_actuator_lag": 0.0,
                     "orbit_process": "euler"}
"""The orbit filter the thesis flies, and the default of every run and campaign made before
session 13: what a setting left out of an archived config or campaign case meant
(``examples/eros_thesis_navigation.toml`` / ``eros_thesis_navigation_mpc.toml`` write it
out)."""

# The rules of the fields that ``run eros`` ([run], ErosRunConfig), ``run eros-navigation``
# ([navigation], NavigationConfig) and their flags share: stated once here, so that one
# quantity takes the same values (and gives the same message) in every command.
ORBIT_RADIUS_KM = (20.0, 200.0)
"""Initial / reference orbit radius [km]: outside the Brillouin sphere of NEAR15A and the body
(longest semi-axis ~17.7 km), at most 200 km."""
TRANSIENT_RATE_MAX = 10.0
"""Largest rate tau [1/s] of a first-order actuator transient (thesis (2.63)) a filter may
model: 10 1/s is a 0.1-s lag, nothing within a 3.6-s or 36-s step (the truth's is 0.1)."""


def require_inclination(field: str, value: float) -> float:
    """An Eros orbit's initial inclination [deg]: in [0, 180) (MEE are singular at 180)."""
    if not 0.0 <= value < 180.0:
        raise InputError(field, value, "must lie in [0, 180) deg (MEE are singular at 180)")
    return value


def require_orbit_radius(field: str, value: float, unit: str = "km") -> float:
    """An Eros orbit radius in ``unit`` (``"km"`` or ``"m"``): in :data:`ORBIT_RADIUS_KM`."""
    scale = {"km": 1.0, "m": 1e3}[unit]
    lo, hi = (scale * b for b in ORBIT_RADIUS_KM)
    if not lo <= value <= hi:
        raise InputError(field, value, f"must lie in [{lo:g}, {hi:g}] {unit} (outside the "
                         "Brillouin sphere of NEAR15A and the body, whose longest semi-axis "
                         "is ~17.7 km)")
    return value


def require_orbit_filter_degree(field: str, value: int) -> int:
    """The degree of the orbit filter's estimated field: an integer in [2, 15] (NEAR15A is
    15x15)."""
    if not 2 <= value <= 15:
        raise InputError(field, value, "must be an integer in [2, 15] (NEAR15A is 15x15)")
    return value


def require_seed(field: str, value: int) -> int:
    """A random seed: an integer >= 0 (numpy's generators refuse a negative one)."""
    if value < 0:
        raise InputError(field, value, "must be an integer >= 0")
    return value


def require_transient_rate(field: str, value: float) -> float:
    """The rate tau [1/s] of an actuator transient (2.63) a filter models: in [0, 10] 1/s
    (0: the command itself)."""
    if not 0.0 <= value <= TRANSIENT_RATE_MAX:
        raise InputError(field, value, f"must lie in [0, {TRANSIENT_RATE_MAX:g}] 1/s (0: the "
                         "command itself; the truth's rate is 0.1)")
    return value


@dataclass(frozen=True)
class NavigationConfig:
    """Everything one ``proxops run eros-navigation`` needs (SI units, degrees where named).

    Defaults are the thesis's i0 = 90 deg case (Sec. 6.5.1-6.5.3): circular 34 km orbit,
    Omega = omega = nu = 0, 14 days, orbit UKF every 36 s, attitude UKF every 3.6 s (2x2
    field), 15x15 truth with Sun and SRP. The orbit UKF's default since session 13 is not the
    thesis's 4x4 field with forward Euler and the command itself: it estimates the field to
    degree 6 (51 states), integrates by RK4 (``tuning.orbit_process``) and models the
    truth's 0.1 1/s thrust lag (``examples/eros_thesis_navigation.toml`` is the thesis's).
    The thesis's MPC is not part of this scenario (issue #14); the attitude is held on the
    orbital frame by a simple PD law on the filter estimates (``attitude_control = "pd"``)
    and the orbit by the thesis's feed-forward guidance (6.29) on the estimated field plus a
    PD hold of the radius and angular momentum on the orbit filter's estimate
    (``orbit_control = "hold"``, default;
    :func:`proxops.scenarios.eros.navigation.orbit_hold_feedback`; truth-free).
    ``"feedforward"`` is the feed-forward alone (the default until 2026-12-21: the orbit then
    sinks through the unmodelled degrees 5-15, docs/RESULTS.md), ``"none"`` flies open loop.
    """

    inclination_deg: float = 90.0
    radius_m: float = 34e3
    days: float = 14.0
    seed: int = 1
    dt_attitude: float = 3.6
    attitude_steps_per_orbit_step: int = 10
    n_orbit_filter: int = ORBIT_FILTER_DEGREE
    """Degree of the orbit filter's estimated field (2..15): 6 (default since session 13, 51
    states, :class:`proxops.estimation.eros_filters.OrbitFilter`) takes the truth's degrees
    5-6 out of what aliases into degree 2 (docs/RESULTS.md, S22 at i0 = 90 deg); 4 is the
    thesis's 27-state filter (``examples/eros_thesis_navigation.toml``)."""
    truth_degree: int = 15
    landmarks: int = 500
    max_landmarks: int = 3
    sync: str = "orb_to_att_cov"
    attitude_control: str = "pd"
    orbit_control: str = "hold"
    thrust_limit: float = 0.01
    orbit_hold_period_s: float = 7200.0
    """Period [s] of the radial loop of ``orbit_control = "hold"`` (the angular-momentum loop
    has time constant period / 2 pi); at least 20 orbit-filter periods."""
    orbit_hold_damping: float = 0.9
    """Damping ratio of the radial loop of ``orbit_control = "hold"``."""
    pd_period_s: float = 600.0
    pd_damping: float = 0.9
    torque_limit: float = 10e-3
    initial_position_error_m: float = 20.0
    initial_attitude_error_deg: float = 0.01
    truth_rtol: float = 1e-10
    truth_sun_srp: bool = True
    """The truth's Sun third-body attraction and SRP (notes 1.6); False: the truth's orbit
    forces are the gravity field and the thrust only, the orbit filter's own model (with
    ``truth_degree = n_orbit_filter``): an isolating run, not the thesis's experiment."""
    position_extrapolation: bool = True
    """Give the attitude filter the orbit filter's position carried to each 3.6 s step
    (``r + v dt``) instead of holding it for the 36 s block (docs/RESULTS.md: the held
    position is a one-signed torque error that biases the gyro-bias estimate)."""
    attitude_torque_degree: int = 4
    """Degree of the attitude filter's gravity-gradient torque model: 2 is the thesis's
    (6.26) (point mass + the estimated degree 2); 3..n_orbit_filter (default 4) adds the
    orbit filter's degree 3..min(d, n_orbit_filter) means as known coefficients
    (docs/RESULTS.md: the unmodelled
    degree 3-15 torque is what biases the gyro-bias estimate)."""
    actuator_lag: float = 0.0
    """Rate tau [1/s] of the torque transient (2.63) through which the attitude filter's
    process model takes the commanded torque (its mean over each 3.6-s step, from the
    filter's own record of the commands); 0 (default): the command itself, as the thesis's
    (6.26). The truth's rate is 0.1 1/s (docs/RESULTS.md, attitude torque effort)."""
    orbit_actuator_lag: float = ORBIT_ACTUATOR_LAG
    """Rate tau [1/s] of the thrust transient (2.63) through which the orbit filter's process
    model takes the commanded thrust: its mean over each 36-s step, from the filter's own
    record of the commands (:func:`proxops.scenarios.eros.navigation.transient_mean`);
    0.1 (default since session 13): the truth's rate, a ~10-s lag of the thrust that cancels
    the sectoral gravity (docs/RESULTS.md, S22); 0: the command itself, the thesis's GVE
    model."""
    tuning: FilterTuning = field(default_factory=FilterTuning)

    # sync default "orb_to_att_cov": the orbit filter's degree-2 means and covariance block
    # replace the attitude filter's every 36 s (docs/RESULTS.md, 14 days at i0 = 90 deg).
    # The thesis's Algorithm 5 step 10 copies the attitude filter's degree-2 means into
    # the orbit filter ("att_to_orb"). Measured (docs/RESULTS.md, 12 h at i0 = 90 deg): the
    # attitude filter's degree-2 estimates stay 35-50 % off (the gravity-gradient torque
    # observes them weakly), and copying them holds the orbit filter's at 12-43 % instead of
    # the 0.7-1.0 % it reaches alone.

    def __post_init__(self) -> None:
        # strict types first (a boolean or a string is not a number, an int field takes no
        # float, NaN/inf refused), then the rules; every error names the field
        for f in fields(self):
            if f.name == "tuning":
                if not isinstance(self.tuning, FilterTuning):
                    raise InputError("tuning", self.tuning, "must be a FilterTuning")
                continue
            object.__setattr__(self, f.name,
                               check_field_type(f.name, getattr(self, f.name), f.default))
        require_inclination("inclination_deg", self.inclination_deg)
        require_orbit_radius("radius_m", self.radius_m, "m")
        require_positive("days", self.days)
        require_positive("dt_attitude", self.dt_attitude)
        if self.attitude_steps_per_orbit_step < 1:
            raise InputError("attitude_steps_per_orbit_step",
                             self.attitude_steps_per_orbit_step, "must be an integer >= 1")
        steps = self.days * 86400.0 / self.dt_orbit
        if not 1.0 <= steps <= _MAX_ORBIT_STEPS:
            raise InputError("days", self.days,
                             f"days * 86400 / dt_orbit (dt_attitude * "
                             f"attitude_steps_per_orbit_step = {self.dt_orbit:g} s) must give "
                             f"1 to {_MAX_ORBIT_STEPS:g} orbit steps, not {steps:g}")
        require_orbit_filter_degree("n_orbit_filter", self.n_orbit_filter)
        if not 0 <= self.truth_degree <= 15:
            raise InputError("truth_degree", self.truth_degree,
                             "must be an integer in [0, 15] (NEAR15A is 15x15)")
        if not 1 <= self.landmarks <= _PLATES:
            raise InputError("landmarks", self.landmarks,
                             f"must be an integer in [1, {_PLATES}] (plates of the Eros model)")
        if not 1 <= self.max_landmarks <= self.landmarks:
            raise InputError("max_landmarks", self.max_landmarks,
                             f"must be an integer in [1, landmarks = {self.landmarks}]")
        if not 2 <= self.attitude_torque_degree <= 15:
            raise InputError("attitude_torque_degree", self.attitude_torque_degree,
                             "must be an integer in [2, 15] (used up to n_orbit_filter)")
        require_choice("sync", self.sync, SYNC_MODES)
        require_choice("attitude_control", self.attitude_control, ("pd", "none"))
        require_choice("orbit_control", self.orbit_control, ("feedforward", "hold", "none"))
        for name in ("pd_period_s", "torque_limit", "thrust_limit", "orbit_hold_period_s"):
            require_positive(name, getattr(self, name))
        if self.orbit_control == "hold" and self.orbit_hold_period_s < 20.0 * self.dt_orbit:
            raise InputError("orbit_hold_period_s", self.orbit_hold_period_s,
                             f"must be >= 20 x dt_orbit = {20.0 * self.dt_orbit:g} s with "
                             "orbit_control = hold (dt_orbit = dt_attitude x "
                             "attitude_steps_per_orbit_step; the hold is sampled every "
                             "orbit-filter step and held: 2 pi dt / period <= 0.31 keeps the "
                             "sampled loop near its design)")
        for name in ("pd_damping", "orbit_hold_damping", "initial_position_error_m",
                     "initial_attitude_error_deg"):
            if getattr(self, name) < 0.0:
                raise InputError(name, getattr(self, name), "must be >= 0")
        for name in ("actuator_lag", "orbit_actuator_lag"):
            require_transient_rate(name, getattr(self, name))
        if not 0.0 < self.truth_rtol <= 1e-6:
            raise InputError("truth_rtol", self.truth_rtol, "must lie in (0, 1e-6]")
        require_seed("seed", self.seed)

    @property
    def dt_orbit(self) -> float:
        return self.dt_attitude * self.attitude_steps_per_orbit_step

    @property
    def mee0(self) -> np.ndarray:
        """Initial MEE of the circular orbit ``[a, 0, 0, tan(i/2), 0, 0]``."""
        return np.array([self.radius_m, 0.0, 0.0, np.tan(np.radians(self.inclination_deg) / 2),
                         0.0, 0.0])

    def to_dict(self) -> dict:
        d = asdict(self)
        return d
