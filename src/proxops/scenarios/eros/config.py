"""Configuration of the Eros navigation scenario (thesis Sec. 6.5, notes ch. 6 Sec. 4.1)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from proxops.estimation.eros_filters import FilterTuning
from proxops.validation import InputError, require_choice, require_positive

__all__ = ["NavigationConfig"]


@dataclass(frozen=True)
class NavigationConfig:
    """Everything one ``proxops run eros-navigation`` needs (SI units, degrees where named).

    Defaults are the thesis's i0 = 90 deg case (Sec. 6.5.1-6.5.3): circular 34 km orbit,
    Omega = omega = nu = 0, 14 days, orbit UKF every 36 s (4x4 field), attitude UKF every 3.6 s
    (2x2 field), 15x15 truth with Sun and SRP. The thesis's MPC is not part of this scenario
    (issue #14); the attitude is held on the orbital frame by a simple PD law on the filter
    estimates (``attitude_control = "pd"``) and the orbit by the thesis's feed-forward
    guidance (6.29) on the estimated field (``orbit_control = "feedforward"``), no feedback.
    """

    inclination_deg: float = 90.0
    radius_m: float = 34e3
    days: float = 14.0
    seed: int = 1
    dt_attitude: float = 3.6
    attitude_steps_per_orbit_step: int = 10
    n_orbit_filter: int = 4
    truth_degree: int = 15
    landmarks: int = 500
    max_landmarks: int = 3
    sync: str = "none"
    attitude_control: str = "pd"
    orbit_control: str = "feedforward"
    thrust_limit: float = 0.01
    pd_period_s: float = 600.0
    pd_damping: float = 0.9
    torque_limit: float = 10e-3
    initial_position_error_m: float = 20.0
    initial_attitude_error_deg: float = 0.01
    truth_rtol: float = 1e-10
    tuning: FilterTuning = field(default_factory=FilterTuning)

    # sync: the thesis's Algorithm 5 step 10 copies the attitude filter's degree-2 means into
    # the orbit filter ("att_to_orb"). Measured (docs/RESULTS.md, 12 h at i0 = 90 deg): the
    # attitude filter's degree-2 estimates stay 35-50 % off (the gravity-gradient torque
    # observes them weakly), and copying them holds the orbit filter's at 12-43 % instead of
    # the 0.7-1.0 % it reaches alone; so the default is "none".

    def __post_init__(self) -> None:
        if not 0.0 <= self.inclination_deg < 180.0:
            raise InputError("inclination_deg", self.inclination_deg,
                             "must be in [0, 180) (MEE are singular at 180)")
        require_positive("radius_m", self.radius_m)
        if self.radius_m < 20e3:
            raise InputError("radius_m", self.radius_m,
                             "must be >= 20 km (outside the Brillouin sphere of NEAR15A and "
                             "the body, whose longest semi-axis is ~17.7 km)")
        require_positive("days", self.days)
        require_positive("dt_attitude", self.dt_attitude)
        if not isinstance(self.attitude_steps_per_orbit_step, int) or \
                self.attitude_steps_per_orbit_step < 1:
            raise InputError("attitude_steps_per_orbit_step",
                             self.attitude_steps_per_orbit_step, "must be an integer >= 1")
        if not isinstance(self.n_orbit_filter, int) or not 2 <= self.n_orbit_filter <= 15:
            raise InputError("n_orbit_filter", self.n_orbit_filter, "must be an integer in [2, 15]")
        if not isinstance(self.truth_degree, int) or not 0 <= self.truth_degree <= 15:
            raise InputError("truth_degree", self.truth_degree,
                             "must be an integer in [0, 15] (NEAR15A is 15x15)")
        require_choice("sync", self.sync, ("att_to_orb", "orb_to_att", "none"))
        require_choice("attitude_control", self.attitude_control, ("pd", "none"))
        require_choice("orbit_control", self.orbit_control, ("feedforward", "none"))
        require_positive("pd_period_s", self.pd_period_s)
        require_positive("torque_limit", self.torque_limit)
        if not isinstance(self.seed, int):
            raise InputError("seed", self.seed, "must be an integer")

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
