"""Scenario file of the hovering phase (thesis Sec. 5.6): a validated model loadable from TOML.

A scenario file has three tables (all values of thesis Sec. 5.6.1, notes 9.2, by default)::

    [parameters]            # physics, leader orbit, initial state, box, thruster limits
    e0 = 0.004
    dv_min_m_s = 1e-3

    [controller]            # hovering controller and its tuning
    kind = "event"          # event | event-reactive | global | global-30
    tau_i_deg = 5.0         # tau_I of the periodic global controller "global"

    [simulation]            # run control
    hover_orbits = 10.0

Every value is checked before anything runs; a bad one raises
:class:`~proxops.validation.InputError` naming the field (``parameters.e0``), the value and the
rule. Presets live in ``presets/*.toml``: ``thesis`` (the default: Sec. 5.6.1, 10 hovering
orbits) and ``quick`` (the same for 2 hovering orbits).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from proxops.astro.atmosphere.registry import ATMOSPHERE_NAMES
from proxops.scenarios.scenario_file import build_table, layered_config, merge_tables
from proxops.validation import InputError, require_choice

__all__ = [
    "CONTROLLERS",
    "PRESETS",
    "ControllerSettings",
    "HoverParameters",
    "HoverScenario",
    "HoverSimulation",
    "load_scenario",
    "scenario_from_dict",
]

PRESET_DIR = Path(__file__).with_name("presets")
PRESETS = tuple(sorted(p.stem for p in PRESET_DIR.glob("*.toml")))
CONTROLLERS = ("event", "event-reactive", "global", "global-30")
"""Hovering controllers of thesis Sec. 5.6.2: event-based nominal and highly reactive, the
periodic global stable controller with ``tau_I`` = ``controller.tau_i_deg`` (5 deg) or 30 deg."""
ATMOSPHERES = ATMOSPHERE_NAMES
"""The atmosphere models (the registry's names, as IBS takes them)."""
ANOMALIES = ("auto", "osculating", "latitude")
APPROACH_PLANS = ("limits", "thesis")


def _num(field: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(field, v, "must be a finite number")
    return float(v)


def _pos(field: str, v: Any) -> float:
    x = _num(field, v)
    if not x > 0.0:
        raise InputError(field, v, "must be > 0")
    return x


def _int(field: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise InputError(field, v, f"must be an integer >= {lo}")
    return v


def _vec(field: str, v: Any, n: int) -> tuple[float, ...]:
    if not isinstance(v, list | tuple) or len(v) != n:
        raise InputError(field, v, f"must be a list of {n} numbers")
    return tuple(_num(field, x) for x in v)


@dataclass(frozen=True)
class HoverParameters:
    """Physical parameters (thesis Sec. 5.6.1, notes 9.2).

    mu_km3_s2, j2, r_earth_km: gravity (J2 only); ballistic_leader_kg_m2 / _follower: ``B =
    m / (S C_D)`` (leader = target ``B_t``); atmosphere: density model (the thesis does not
    say); perigee_altitude_km, e0, inclination_deg, raan_deg, argp_deg, nu0_deg: initial leader
    elements (the perigee altitude is kept when e0 varies, ``a = (R + h_p) / (1 - e0)``);
    rho0_m, rho_dot0_m_s: follower's initial thesis-LVLH state; box_m: ``[x_lo, x_hi, y_lo,
    y_hi, z_lo, z_hi]``; dv_min_m_s / dv_max_m_s: minimum impulse bit and saturation (L2).
    """

    mu_km3_s2: float = 398600.4
    j2: float = 1.08264e-3
    r_earth_km: float = 6378.14
    ballistic_leader_kg_m2: float = 139.80
    ballistic_follower_kg_m2: float = 175.90
    atmosphere: str = "us76"
    use_j2: bool = True
    use_drag: bool = True
    perigee_altitude_km: float = 650.0
    e0: float = 0.004
    inclination_deg: float = 98.0
    raan_deg: float = 0.0
    argp_deg: float = 0.0
    nu0_deg: float = 0.0
    rho0_m: tuple[float, float, float] = (400.0, 300.0, -40.0)
    rho_dot0_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    box_m: tuple[float, float, float, float, float, float] = (50.0, 150.0, -25.0, 25.0,
                                                              -25.0, 25.0)
    dv_min_m_s: float = 1e-3
    dv_max_m_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("mu_km3_s2", "r_earth_km", "ballistic_leader_kg_m2",
                     "ballistic_follower_kg_m2", "perigee_altitude_km", "dv_max_m_s"):
            _pos(name, getattr(self, name))
        for name in ("j2", "inclination_deg", "raan_deg", "argp_deg", "nu0_deg"):
            _num(name, getattr(self, name))
        if self.j2 < 0.0:
            raise InputError("j2", self.j2, "must be >= 0 (an oblate Earth; disable J2 with "
                             "use_j2 = false)")
        if not 0.0 <= self.inclination_deg <= 180.0:
            raise InputError("inclination_deg", self.inclination_deg, "must lie in [0, 180] deg")
        for name in ("use_j2", "use_drag"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(name, getattr(self, name), "must be true or false")
        require_choice("atmosphere", self.atmosphere, ATMOSPHERES)
        e0 = _num("e0", self.e0)
        if not 0.0 <= e0 <= 0.9:
            raise InputError("e0", self.e0, "must lie in [0, 0.9]")
        if not 100.0 <= self.perigee_altitude_km:
            raise InputError("perigee_altitude_km", self.perigee_altitude_km,
                             "must be >= 100 km (drag model range)")
        object.__setattr__(self, "rho0_m", _vec("rho0_m", self.rho0_m, 3))
        object.__setattr__(self, "rho_dot0_m_s", _vec("rho_dot0_m_s", self.rho_dot0_m_s, 3))
        b = _vec("box_m", self.box_m, 6)
        object.__setattr__(self, "box_m", b)
        for k, ax in enumerate("xyz"):
            if not b[2 * k] < b[2 * k + 1]:
                raise InputError("box_m", list(b), f"{ax}_lo must be < {ax}_hi")
        if not (b[2] < 0.0 < b[3] and b[4] < 0.0 < b[5]):
            raise InputError("box_m", list(b), "y and z bounds must straddle 0 (no periodic "
                             "relative orbit fits otherwise, thesis eqs. 5.8-5.11)")
        lo = _num("dv_min_m_s", self.dv_min_m_s)
        if lo < 0.0:
            raise InputError("dv_min_m_s", lo, "must be >= 0")
        if lo > self.dv_max_m_s:
            raise InputError("dv_min_m_s", lo, f"must be <= dv_max_m_s = {self.dv_max_m_s}")


@dataclass(frozen=True)
class ControllerSettings:
    """Hovering controller (thesis Sec. 5.6.1-5.6.2).

    kind: event | event-reactive | global | global-30; dnu_deg: trigger / controller sampling
    in leader true anomaly (1 deg); n_nu: region-of-attraction samples (100); tau_i_deg: the
    ``tau_I`` of ``kind = "global"`` (5 deg; ``global-30`` always uses 30 deg); tau_p_deg,
    n_impulses: Algorithm 7 (5 deg, N = 3); approach_tau_i_deg: ``tau_I`` of the approach and
    of the event-based fallback (30 deg, the nominal Algorithm 7); delta_xz, delta_y: event-based
    thresholds [m^2] overriding the kind's (0 = keep; see ``EventBasedConfig``);
    approach_plan: SDP of the approach and of the event-based fallback, ``"limits"`` (default:
    the plan respects the saturation and the minimum impulse bit and nulls the residual d0,
    needed to acquire S_D on the J2 + drag truth, see ``GlobalStableController``) or
    ``"thesis"`` (the printed Algorithm 7: unconstrained SDP, impulses clipped afterwards). The
    periodic global controllers of the hovering phase use the printed algorithm unless
    global_d0_in_plan: their first planned impulse also nulls the residual d0 (the Delta V^0 of
    eq. D.2; not in the thesis: without it a d0 below the minimum bit is never removed, see
    ``GlobalStableController``).
    """

    kind: str = "event"
    dnu_deg: float = 1.0
    n_nu: int = 100
    tau_i_deg: float = 5.0
    tau_p_deg: float = 5.0
    n_impulses: int = 3
    approach_tau_i_deg: float = 30.0
    delta_xz: float = 0.0
    delta_y: float = 0.0
    approach_plan: str = "limits"
    global_d0_in_plan: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.global_d0_in_plan, bool):
            raise InputError("global_d0_in_plan", self.global_d0_in_plan, "must be true or false")
        if self.approach_plan not in APPROACH_PLANS:
            raise InputError("approach_plan", self.approach_plan,
                             f"must be one of {', '.join(APPROACH_PLANS)}")
        if self.kind not in CONTROLLERS:
            raise InputError("kind", self.kind, f"must be one of {', '.join(CONTROLLERS)}")
        d = _pos("dnu_deg", self.dnu_deg)
        if d > 30.0:
            raise InputError("dnu_deg", d, "must be <= 30 deg")
        _int("n_nu", self.n_nu, 1)
        _int("n_impulses", self.n_impulses, 3)
        for name in ("tau_i_deg", "approach_tau_i_deg"):
            t = _pos(name, getattr(self, name))
            if abs(math.sin(math.radians(t))) < 1e-6:
                raise InputError(name, t, "must not be a multiple of 180 deg (App. D)")
        _pos("tau_p_deg", self.tau_p_deg)
        for name in ("delta_xz", "delta_y"):
            if _num(name, getattr(self, name)) > 0.0:
                raise InputError(name, getattr(self, name), "must be < 0 (or 0 = default)")

    @property
    def global_tau_i_deg(self) -> float:
        """``tau_I`` of the periodic global controller for this kind."""
        return 30.0 if self.kind == "global-30" else self.tau_i_deg


@dataclass(frozen=True)
class HoverSimulation:
    """Run control.

    hover_orbits: length of the hovering phase in leader orbits (10); approach_max_orbits:
    time limit of the approach by the global controller; n_sub: box checks per sample;
    truth_rtol: DOP853 tolerance of the truth; anomaly: auto | osculating | latitude (see
    :func:`~proxops.control.impulsive.simulate_truth`).
    """

    hover_orbits: float = 10.0
    approach_max_orbits: float = 4.0
    n_sub: int = 2
    truth_rtol: float = 1e-12
    anomaly: str = "auto"

    def __post_init__(self) -> None:
        _pos("hover_orbits", self.hover_orbits)
        _pos("approach_max_orbits", self.approach_max_orbits)
        _int("n_sub", self.n_sub, 1)
        r = _pos("truth_rtol", self.truth_rtol)
        if r > 1e-6:
            raise InputError("truth_rtol", r, "must be <= 1e-6")
        if self.anomaly not in ANOMALIES:
            raise InputError("anomaly", self.anomaly, f"must be one of {ANOMALIES}")


_TABLES: dict[str, type] = {"parameters": HoverParameters, "controller": ControllerSettings,
                            "simulation": HoverSimulation}


@dataclass(frozen=True)
class HoverScenario:
    """A resolved hovering scenario."""

    parameters: HoverParameters
    controller: ControllerSettings
    simulation: HoverSimulation
    name: str = "custom"

    def to_dict(self) -> dict[str, Any]:
        """Plain data (what ``config.toml`` of a run holds; reload with scenario_from_dict)."""
        out: dict[str, Any] = {"name": self.name}
        for key in _TABLES:
            out[key] = {k: (list(v) if isinstance(v, tuple) else v)
                        for k, v in asdict(getattr(self, key)).items()}
        return out

    def with_changes(self, **tables: dict[str, Any]) -> HoverScenario:
        """Copy with fields replaced, e.g. ``with_changes(parameters={"e0": 0.2})``."""
        return scenario_from_dict(merge_tables(self.to_dict(), tables), self.name)

    def with_controller(self, kind: str) -> HoverScenario:
        return replace(self, controller=_table("controller", {**asdict(self.controller),
                                                              "kind": kind}))


def _table(key: str, data: dict[str, Any]) -> Any:
    return build_table(_TABLES[key], data, key)


def scenario_from_dict(data: dict[str, Any], name: str = "custom") -> HoverScenario:
    """Build and validate a scenario from plain data (tables parameters/controller/simulation)."""
    unknown = sorted(set(data) - {*_TABLES, "name"})
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "is not a table of a hovering scenario "
                         "file (parameters, controller, simulation)")
    for key in _TABLES:
        if not isinstance(data.get(key, {}), dict):
            raise InputError(key, data[key], "must be a table")
    return HoverScenario(*(_table(k, dict(data.get(k, {}))) for k in _TABLES),
                         name=str(data.get("name", name)))


def load_scenario(config: str | Path | None = None, preset: str | None = None,
                  overrides: dict[str, Any] | None = None, *, controller: str | None = None,
                  e0: float | None = None) -> HoverScenario:
    """Resolve a scenario: a preset (default ``thesis``), then a TOML file, then overrides,
    then the ``controller`` kind and leader eccentricity ``e0`` (the CLI options)."""
    name = preset or "thesis"
    data = layered_config(PRESET_DIR, PRESETS, name, config, overrides)
    if controller is not None:
        data = merge_tables(data, {"controller": {"kind": controller}})
    if e0 is not None:
        data = merge_tables(data, {"parameters": {"e0": e0}})
    return scenario_from_dict(data, name)
