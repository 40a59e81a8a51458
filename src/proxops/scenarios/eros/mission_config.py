"""Configuration of ``proxops run eros`` (thesis Sec. 6.5.1, Table 6.3), validated up front."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any

from proxops.control.ltv_mpc import SOLVERS
from proxops.scenarios.eros.config import (
    LEGACY_NAVIGATION,
    ORBIT_ACTUATOR_LAG,
    ORBIT_FILTER_DEGREE,
    require_inclination,
    require_orbit_filter_degree,
    require_orbit_radius,
    require_seed,
    require_transient_rate,
)
from proxops.scenarios.eros.control import OUT_OF_PLANE
from proxops.scenarios.eros.scheduler import ATTITUDE_FRAMES
from proxops.scenarios.scenario_file import check_field_type
from proxops.validation import InputError, require_choice, require_in_range, require_positive

__all__ = ["CONTROLLERS", "NAVIGATIONS", "RUN_DAYS", "ErosRunConfig", "require_run_days",
           "require_ukf_navigation"]

CONTROLLERS = ("learning", "keplerian")
"""The learning controller (gravity estimate in guidance and models) and the thesis's
non-learning baseline (Keplerian models, notes 3.7)."""
NAVIGATIONS = ("perfect", "ukf")
"""Navigation of a run: the truth state, or the thesis's two adaptive UKFs."""

RUN_DAYS = (1e-3, 60.0)
"""Simulated days of one closed-loop run (``run eros`` and every case of ``sweep eros-*``)."""


@dataclass(frozen=True)
class ErosRunConfig:
    """One closed-loop station-keeping run.

    inclination_deg, a0_km : initial circular orbit (Ω = ω = ν = 0), thesis 30..150 deg, 34 km
    a_ref_km : reference radius ă (34 km)
    controller : "learning" (guidance and models with the gravity estimate) | "keplerian"
    out_of_plane : "nullified" (6.53) | "free"
    days : simulated time
    navigation : "perfect" (truth state; learning = converged 4x4 / 2x2 gravity) or "ukf" (the
        thesis's two adaptive UKFs of issue 13, gravity initially unknown)
    satellites : 1, or the thesis's constellations 3 | 6 | 9 (notes 4.9 radii and
        inclinations, overriding inclination_deg / a0_km / a_ref_km; navigation "ukf")
    torque_unit : attitude-QP torque unit [N m] (notes P21; default 1 = SI, see control.py)
    solver : "daqp" | "osqp"
    seed : random seed (the perfect-navigation run is deterministic; kept for the filters)
    attitude_frame : orbital frame of the attitude MPC's state σ_B/O: "reference" (default:
        the orbit guidance's, which the MPC model propagates) or "estimate" (the orbit
        filter's, the previous default); see :class:`proxops.scenarios.eros.scheduler.GncLoop`
    attitude_mpc_lag : model the truth's first-order torque transient (thesis (2.63),
        tau = 0.1 1/s) in the attitude MPC (default True; False: the thesis's model, the
        torque acts at once). The two defaults cut the 14-day T_U at i0 = 90 deg from 0.921
        to 0.275 mN m, fuel and dR unchanged (docs/RESULTS.md)
    attitude_filter_lag : give the attitude UKF's process model the commanded torque through
        the same transient (``NavigationConfig.actuator_lag``; False: the command, the thesis)
    orbit_actuator_lag : rate [1/s] of the first-order thrust transient (thesis (2.63)) that
        the orbit UKF's process model puts between the commanded and the applied thrust
        (``NavigationConfig.orbit_actuator_lag``; default 0.1 = the truth's since session 13;
        0 = the command, the thesis); navigation "ukf" only
    orbit_filter_degree : degree of the orbit UKF's estimated field
        (``NavigationConfig.n_orbit_filter``, 2..15; default 6 = 51 states since session 13,
        4 = the thesis's 27 states); the orbit guidance and MPC of the learning controller
        then use the estimate to that degree. Navigation "ukf" only (perfect navigation knows
        degree 4). With ``filters.orbit_process`` (default "rk4") the UKF default is degree 6
        + lag + RK4; ``examples/eros_thesis_navigation_mpc.toml`` is the thesis's degree 4, no lag,
        Euler
    mpc : overrides of :class:`proxops.scenarios.eros.control.MpcTuning` (a scenario file's
        ``[mpc]`` table: horizons, steps, weights, bounds, units, substeps; the fields this
        config sets itself, out_of_plane / torque_unit / solver / actuator_lag, are refused)
    filters : overrides of :class:`proxops.estimation.eros_filters.FilterTuning` for the two
        UKFs (a scenario file's ``[filters]`` table; navigation "ukf" only)
    """

    inclination_deg: float = 90.0
    a0_km: float = 34.0
    a_ref_km: float = 34.0
    controller: str = "learning"
    out_of_plane: str = "nullified"
    days: float = 14.0
    navigation: str = "perfect"
    satellites: int = 1
    torque_unit: float = 1.0
    solver: str = "daqp"
    seed: int = 0
    attitude_frame: str = "reference"
    attitude_mpc_lag: bool = True
    attitude_filter_lag: bool = False
    orbit_actuator_lag: float = ORBIT_ACTUATOR_LAG
    orbit_filter_degree: int = ORBIT_FILTER_DEGREE
    mpc: dict[str, Any] = field(default_factory=dict)
    filters: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # strict types first (a boolean or a string is not a number, satellites takes no
        # float, NaN/inf refused), then the rules; every error names the field
        for f in fields(self):
            if f.name in ("mpc", "filters"):
                if not isinstance(getattr(self, f.name), Mapping):
                    raise InputError(f.name, getattr(self, f.name), "must be a table")
                object.__setattr__(self, f.name, dict(getattr(self, f.name)))
                continue
            object.__setattr__(self, f.name,
                               check_field_type(f.name, getattr(self, f.name), f.default))
        require_inclination("inclination_deg", self.inclination_deg)
        require_orbit_radius("a0_km", self.a0_km)
        require_orbit_radius("a_ref_km", self.a_ref_km)
        require_choice("controller", self.controller, CONTROLLERS)
        require_choice("out_of_plane", self.out_of_plane, OUT_OF_PLANE)
        require_run_days("days", self.days)
        require_choice("navigation", self.navigation, NAVIGATIONS)
        require_choice("satellites", self.satellites, (1, 3, 6, 9))
        if self.satellites != 1 and self.navigation != "ukf":
            raise InputError("satellites", self.satellites,
                             "3, 6 and 9 need navigation = 'ukf' (the fusion (6.56)-(6.57) "
                             "weights the orbit filters' estimates by their covariances)")
        require_positive("torque_unit", self.torque_unit)
        require_choice("solver", self.solver, SOLVERS)  # the orbit and attitude QPs' solvers
        require_choice("attitude_frame", self.attitude_frame, ATTITUDE_FRAMES)  # GncLoop's
        require_seed("seed", self.seed)
        require_transient_rate("orbit_actuator_lag", self.orbit_actuator_lag)
        require_orbit_filter_degree("orbit_filter_degree", self.orbit_filter_degree)
        self.mpc_tuning()  # the [mpc] and [filters] tables checked up front, fields named
        self.filter_tuning()
        require_ukf_navigation(self.to_dict(), self.navigation)

    def mpc_tuning(self, actuator_lag: float | None = None) -> Any:
        """The :class:`MpcTuning` of this run (``mpc`` on top of the thesis's Table 6.3)."""
        from proxops.scenarios.eros.control import MpcTuning
        from proxops.scenarios.scenario_file import build_table

        own = {"out_of_plane": self.out_of_plane, "torque_unit": self.torque_unit,
               "solver": self.solver, "actuator_lag": actuator_lag}
        taken = sorted(set(self.mpc) & set(own))
        if taken:
            raise InputError(f"mpc.{taken[0]}", self.mpc[taken[0]],
                             "is a run setting here (out_of_plane, torque_unit, solver, "
                             "attitude_mpc_lag), not an [mpc] one")
        return build_table(MpcTuning, {**self.mpc, **{k: v for k, v in own.items()
                                                      if v is not None}}, "mpc")

    def filter_tuning(self) -> Any:
        """The :class:`FilterTuning` of the two UKFs (``filters`` on the defaults)."""
        from proxops.estimation.eros_filters import FilterTuning
        from proxops.scenarios.scenario_file import build_table

        return build_table(FilterTuning, self.filters, "filters")

    def to_dict(self) -> dict:
        return asdict(self)

    def to_record(self) -> dict:
        """:meth:`to_dict` with, for UKF navigation, the orbit filter's process integration
        written into ``filters`` (``orbit_process``, beside the lag and the degree): what a run
        folder records (``config.toml``, ``summary.json``), so that it does not depend on the
        defaults (the navigation default changed in session 13)."""
        d = self.to_dict()
        if self.navigation == "ukf":
            d["filters"] = {**d["filters"], "orbit_process": self.filter_tuning().orbit_process}
        return d


# The settings of the two UKFs that perfect navigation has no use for: (field, the rule broken
# when it leaves its default); stated once for ErosRunConfig and the sweeps' shared settings.
# The orbit filter's two [run] settings also pass at the value every config written before
# session 13 records (LEGACY_NAVIGATION: the thesis's, then the default), so that those
# configs still load with navigation = "perfect".
_UKF_ONLY = (
    ("orbit_actuator_lag", "needs navigation = 'ukf' (a setting of the orbit filter; with "
                           "perfect navigation only its default {default!r} or the thesis's "
                           "{legacy!r})"),
    ("orbit_filter_degree", "needs navigation = 'ukf' (a setting of the orbit filter; perfect "
                            "navigation knows the degree-4 field: only the default "
                            "{default!r} or the thesis's {legacy!r})"),
    ("filters", "filter settings need navigation = 'ukf'"),
)


def require_ukf_navigation(settings: Mapping[str, Any], navigation: str,
                           table: str | None = None) -> None:
    """Refuse a UKF setting away from its ErosRunConfig default unless ``navigation`` is "ukf"
    (``orbit_actuator_lag`` / ``orbit_filter_degree`` also at their thesis value,
    :data:`proxops.scenarios.eros.config.LEGACY_NAVIGATION`).

    Parameters
    ----------
    settings : mapping
        ErosRunConfig fields (all or some; a field left out is at its default).
    navigation : str
        The navigation the settings are used with ("perfect" or "ukf").
    table : str, optional
        Scenario-file table of the [run] fields, prefixed to the field named in the error
        (``run.orbit_actuator_lag``); ``filters`` is its own table and keeps its name.

    Raises
    ------
    InputError
        Naming the first such field, its value and the rule.
    """
    if navigation == "ukf":
        return
    defaults = {f.name: f.default if f.default is not MISSING else f.default_factory()
                for f in fields(ErosRunConfig)}
    for key, rule in _UKF_ONLY:
        value = settings.get(key, defaults[key])
        legacy = LEGACY_NAVIGATION.get(key, defaults[key])
        if value not in (defaults[key], legacy):
            named = key if key == "filters" or table is None else f"{table}.{key}"
            raise InputError(named, dict(value) if key == "filters" else value,
                             rule.format(default=defaults[key], legacy=legacy))


def require_run_days(field: str, value: float) -> float:
    """The simulated days of one closed-loop run: in :data:`RUN_DAYS` ([0.001, 60] days)."""
    require_in_range(field, value, *RUN_DAYS, units="days")
    return value
