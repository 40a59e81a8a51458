"""Scenario file of the NRHO rendezvous (thesis Sec. 4.5): a validated model loadable from TOML.

Tables ``[orbit]``, ``[truth]``, ``[controller]``, ``[mishaps]``, ``[simulation]`` (see the
preset ``presets/impulsive.toml`` for every key, its thesis source and the [AMB] choices of
notes 9.7). Every value is checked before anything runs: a bad one raises
:class:`~proxops.validation.InputError` naming the field (``controller.p``), the value and the
rule; an unknown key is an error too.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from proxops.control.chance.continuous import ContinuousMpcSettings
from proxops.control.chance.impulsive import ImpulsiveMpcSettings
from proxops.scenarios.scenario_file import build_table, layered_config
from proxops.sets.los_cone import LosCone
from proxops.validation import InputError, require_choice

__all__ = ["PRESETS", "NrhoScenario", "load_scenario", "scenario_from_dict"]

PRESET_DIR = Path(__file__).with_name("presets")
PRESETS = tuple(sorted(p.stem for p in PRESET_DIR.glob("*.toml")))


def _num(field: str, v: Any, lo: float = -math.inf, hi: float = math.inf,
         open_lo: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(field, v, "must be a finite number")
    if v < lo or v > hi or (open_lo and v == lo):
        lo_b = "(" if open_lo else "["
        raise InputError(field, v, f"must lie in {lo_b}{lo}, {hi}]")
    return float(v)


def _vec(field: str, v: Any, n: int = 3) -> tuple[float, ...]:
    if not isinstance(v, list | tuple) or len(v) != n:
        raise InputError(field, v, f"must be a list of {n} numbers")
    return tuple(_num(field, x) for x in v)


def _int(field: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise InputError(field, v, f"must be an integer >= {lo}")
    return v


def _bool(field: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise InputError(field, v, "must be true or false")
    return v


def _choice(field: str, v: Any, options: tuple[str, ...]) -> str:
    if v not in options:
        raise InputError(field, v, f"must be one of {', '.join(options)}")
    return v


def _len(field: str, v: tuple[float, ...], n: int = 3) -> None:
    if len(v) != n:
        raise InputError(field, list(v), f"must be a list of {n} numbers")


def _nonneg(sec: Any, names: tuple[str, ...]) -> None:
    for name in names:
        if _num(name, getattr(sec, name)) < 0.0:
            raise InputError(name, getattr(sec, name), "must be >= 0")


@dataclass(frozen=True)
class OrbitSection:
    resonance: str = "4:1"
    period_days: float | None = None
    start: str = "perilune"
    """"perilune", "apolune" or an orbit fraction "0.25" (0 = apolune, 0.5 = perilune)."""
    lvlh_j_axis: str = "anti-momentum"
    """[AMB] LVLH ``j_L``: thesis (2.52) as printed ("anti-momentum") or its prose, "parallel
    to the target kinetic momentum" ("momentum": the axes turned 180 deg about ``k_L``)."""

    def __post_init__(self) -> None:
        from proxops.astro.crtbp.lvlh import J_AXES

        _choice("orbit.lvlh_j_axis", self.lvlh_j_axis, J_AXES)
        self.start_fraction()
        from proxops.astro.crtbp.periodic import require_family_period, resonant_period_days

        try:  # the resonance names the family even when period_days overrides the period
            period = resonant_period_days(self.resonance)
        except InputError as exc:
            raise InputError("orbit.resonance", exc.value, exc.rule) from None
        # the family's period span (thesis App. B), at load: before any folder or orbit work
        if self.period_days is not None:
            _num("period_days", self.period_days, 0.0, open_lo=True)
            require_family_period(self.period_days)
        else:
            require_family_period(period, "resonance", self.resonance)

    def start_fraction(self) -> float:
        if self.start == "perilune":
            return 0.5
        if self.start == "apolune":
            return 0.0
        try:
            f = float(self.start)
        except ValueError as exc:
            raise InputError("orbit.start", self.start,
                             "must be perilune, apolune or a fraction in [0, 1)") from exc
        f = _num("orbit.start", f, 0.0, 1.0)
        if f == 1.0:
            raise InputError("orbit.start", self.start, "a fraction must lie in [0, 1)")
        return f


@dataclass(frozen=True)
class TruthSection:
    elliptic: bool = False
    moon_true_anomaly_deg: float = 0.0
    eccentricity: float = 0.0554006

    def __post_init__(self) -> None:
        _num("moon_true_anomaly_deg", self.moon_true_anomaly_deg)
        e = _num("eccentricity", self.eccentricity)
        if not 0.0 <= e < 1.0:
            raise InputError("eccentricity", e, "must lie in [0, 1) (the Moon's orbit)")


_I, _C = ImpulsiveMpcSettings, ContinuousMpcSettings  # the defaults' one source


@dataclass(frozen=True)
class ControllerSection:
    """``[controller]``: the loop's own keys (estimator, infeasible QP) and every field of
    :class:`ImpulsiveMpcSettings` / :class:`ContinuousMpcSettings` under the same name, with
    those classes' defaults (the fields both share have equal defaults, tested)."""

    n_intervals: int = _I.n_intervals
    dt_s: float = _I.dt_s
    n_los: int = _I.n_los
    dv_max_m_s: tuple[float, float, float] = _I.dv_max_m_s
    gamma_rho: float = _I.gamma_rho
    gamma_rhodot: float = _I.gamma_rhodot
    p: float = _I.p
    alpha_thesis_rounding: bool = _I.alpha_thesis_rounding
    forgetting: float = 0.25          # lambda of (4.49), thesis Sec. 4.5
    covariance_form: str = "thesis"   # (4.51) as printed; "exact" adds the mean-shift term
    prior_mean: tuple[float, ...] = (0.0,) * 6
    """[AMB] notes 7.3 / 9.7: the estimator's prior mean ``dx_0`` [m, m/s] (LVLH), given to
    the robust controller's k = 0 program (Algorithm 2: zero when unknown, the default)."""
    prior_sigma: tuple[float, ...] = (0.0,) * 6
    """[AMB] the prior's 1 sigma per component, ``Sigma_0 = diag(prior_sigma^2)`` [m, m/s]
    (zero: no tightening at k = 0, the default)."""
    prior_weight: float = 0.0
    """[AMB] ``S_0`` of the recursion (4.50)-(4.51): 0 (the thesis's) forgets the prior at
    k = 1; ``w > 0`` keeps it as a sample of weight ``w`` at k = 0 (notes 7.3)."""
    rho_f_m: tuple[float, float, float] = _I.rho_f_m
    backend: str = _I.backend
    infeasible_action: str = "previous-plan"
    hard_terminal_k0: bool = _I.hard_terminal_k0
    tightening: str = _I.tightening
    dv_cost_unit_m_s: float = _I.dv_cost_unit_m_s
    warm_start: str = _I.warm_start
    warm_start_mirror: bool = _I.warm_start_mirror
    eliminate_fixed: bool = _I.eliminate_fixed
    # continuous thrust (thesis Sec. 4.5.3)
    n_u: int = _C.n_u
    degree: int = _C.degree
    n_quad: int = _C.n_quad
    u_max_m_s2: tuple[float, float, float] = _C.u_max_m_s2
    gamma_zeta: float = _C.gamma_zeta
    tightening_end: str = _C.tightening_end
    horizon_end: str = _C.horizon_end

    def __post_init__(self) -> None:
        # the section's own rules, then the controllers' (their settings check themselves),
        # so that every rule is checked at load, before any orbit or STM work
        _choice("covariance_form", self.covariance_form, ("thesis", "exact"))
        _choice("backend", self.backend, ("daqp", "osqp", "clarabel"))
        _choice("infeasible_action", self.infeasible_action,
                ("previous-plan", "zero", "least-violation"))
        _num("forgetting", self.forgetting, 0.0)
        _len("prior_mean", self.prior_mean, 6)
        _len("prior_sigma", self.prior_sigma, 6)
        for name in ("prior_mean", "prior_sigma"):
            for v in getattr(self, name):
                _num(name, v)
        if min(self.prior_sigma) < 0.0:
            raise InputError("prior_sigma", list(self.prior_sigma), "must be >= 0 (a 1 sigma)")
        _num("prior_weight", self.prior_weight, 0.0)
        _num("dv_cost_unit_m_s", self.dv_cost_unit_m_s, 0.0, open_lo=True)
        _nonneg(self, ("gamma_rho", "gamma_rhodot"))  # named one by one (the settings pair them)
        _len("rho_f_m", self.rho_f_m)
        self.impulsive_settings()
        self.continuous_settings()

    def _settings(self, cls: type) -> Any:
        return cls(**{f.name: getattr(self, f.name) for f in fields(cls)})

    def impulsive_settings(self) -> ImpulsiveMpcSettings:
        """The impulsive controller's settings (thesis Sec. 4.5.2)."""
        return self._settings(ImpulsiveMpcSettings)

    def continuous_settings(self) -> ContinuousMpcSettings:
        """The continuous-thrust controller's settings (thesis Sec. 4.5.3)."""
        return self._settings(ContinuousMpcSettings)


MISALIGNMENT_DRAWS = ("same", "per-run", "per-impulse")
"""``[mishaps] misalignment_draw`` (``-`` and ``_`` alike, as the rendezvous file's)."""


@dataclass(frozen=True)
class MishapSection:
    """Mishaps (thesis Tables 4.2 / 4.3). The additive terms are in m/s for impulses and in
    m/s^2 for continuous thrust (Table 4.3's garbled "umm/s^2" read as um/s^2, notes 9.4)."""

    misalignment_bias_deg: tuple[float, float, float] = (2.5, 2.5, 2.5)
    misalignment_sigma_deg: float = 2.5
    scale_error_sigma: float = 0.0
    additive_bias_halfwidth_m_s: float = 0.17e-3
    additive_sigma_m_s: float = 0.5e-3
    per_impulse: bool = True
    misalignment_draw: str = "same"
    """[AMB] notes 9.4: ``"same"`` (the misalignment drawn as ``per_impulse`` says, with the
    additive noise), ``"per-run"`` (one misalignment for the whole run, a fixed installation
    error of the array, while the additive noise follows ``per_impulse``) or
    ``"per-impulse"``."""
    enabled: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "misalignment_draw", require_choice(  # as rendezvous takes it
            "misalignment_draw", self.misalignment_draw, MISALIGNMENT_DRAWS,
            separators_alike=True))
        _len("misalignment_bias_deg", self.misalignment_bias_deg)
        _nonneg(self, ("misalignment_sigma_deg", "scale_error_sigma",
                       "additive_bias_halfwidth_m_s", "additive_sigma_m_s"))


@dataclass(frozen=True)
class SimulationSection:
    rho0_m: tuple[float, float, float] = (400.0, 200.0, 200.0)
    rho_dot0_m_s: tuple[float, float, float] = (0.1, 0.0, 0.1)
    los_check_step_s: float = 10.0
    seed: int = 1
    linear_truth: bool = False
    """Propagate the linear model instead of the nonlinear truth (the Fig. 4.3-4.4 study)."""

    def __post_init__(self) -> None:
        _len("rho0_m", self.rho0_m)
        _len("rho_dot0_m_s", self.rho_dot0_m_s)
        if max(abs(x) for x in self.rho0_m) > 1e8:  # also keeps the cone test finite
            raise InputError("rho0_m", list(self.rho0_m), "must lie within 1e8 m of the "
                             "target per axis (relative motion; the NRHO spans ~7e7 m)")
        _num("los_check_step_s", self.los_check_step_s, 0.0, open_lo=True)
        _int("seed", self.seed, 0)


_SECTIONS = {"orbit": OrbitSection, "truth": TruthSection, "controller": ControllerSection,
             "mishaps": MishapSection, "simulation": SimulationSection}


@dataclass(frozen=True)
class NrhoScenario:
    """A resolved NRHO rendezvous scenario."""

    name: str
    actuation: str
    orbit: OrbitSection
    truth: TruthSection
    controller: ControllerSection
    mishaps: MishapSection
    simulation: SimulationSection

    @property
    def cone(self) -> LosCone:
        """Thesis ch. 4 LOS cone: c = 1/tan(30 deg), y0 = z0 = 5 m (notes 1.3)."""
        return LosCone.from_half_angle(30.0, 5.0)

    @property
    def x0(self) -> np.ndarray:
        return np.array(self.simulation.rho0_m + self.simulation.rho_dot0_m_s)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"name": self.name, "actuation": self.actuation}
        for key in _SECTIONS:
            sec = asdict(getattr(self, key))
            d[key] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in sec.items()
                      if v is not None}
        return d


def scenario_from_dict(data: dict[str, Any]) -> NrhoScenario:
    """Validate plain data (a parsed TOML) into a scenario."""
    d = dict(data)
    name = str(d.pop("name", "custom"))
    actuation = _choice("actuation", d.pop("actuation", "impulsive"), ("impulsive",
                                                                      "continuous"))
    secs = {}
    for key, cls in _SECTIONS.items():
        secs[key] = build_table(cls, d.pop(key, {}), key)
    if d:
        k = next(iter(d))
        raise InputError(k, d[k], f"unknown table (known: {', '.join(_SECTIONS)})")
    sc = NrhoScenario(name, actuation, **secs)
    if actuation == "impulsive" and sc.controller.infeasible_action == "least-violation":
        raise InputError("controller.infeasible_action", "least-violation",
                         "is available with actuation = continuous only")
    if bool(sc.cone.violations(sc.x0[None, :3])[0]):
        raise InputError("simulation.rho0_m", list(sc.simulation.rho0_m),
                         "the initial position must lie inside the LOS cone (thesis (4.4): "
                         "x >= sqrt(3)(|y| - 5), x >= sqrt(3)(|z| - 5), x >= 0)")
    return sc


def load_scenario(config: str | Path | None = None, preset: str | None = None,
                  overrides: dict[str, Any] | None = None) -> NrhoScenario:
    """Preset (``impulsive`` by default) -> TOML file -> overrides, validated."""
    data = layered_config(PRESET_DIR, PRESETS, preset or "impulsive", config, overrides)
    data.setdefault("actuation", "impulsive")
    return scenario_from_dict(data)
