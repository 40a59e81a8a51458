"""Scenario file of the 6-DOF rendezvous (thesis ch. 3): presets ``cargo`` and ``lightweight``.

Tables (see ``presets/*.toml``)::

    [orbit]      eccentricity, perigee_altitude_m, true_anomaly_deg, mu_m3_s2, earth_radius_m
    [vehicle]    thruster_directions (body unit vectors), dv_max_m_s, inertia_kg_m2,
                 wheel_momentum_max_nms, wheel_torque_max_nm
    [boundary]   duration_s, position0_m, velocity0_m_s, positionf_m, sigma0, sigmaf
    [planner]    n_intervals, n_los, n_rw, nlp_tol, nlp_max_iter, nlp_mu_strategy
                 (IPOPT's barrier update: "monotone", its default, or "adaptive"),
                 nlp_intersample_margin (true: the NLP's cone rows also tightened by the
                 curvature of the plan's arcs beside each sample; not in the thesis)
    [mpc]        gamma_rho, gamma_rho_dot, gamma_sigma, gamma_sigma_dot, dc_max,
                 xi_max_fraction, backend, reference_start, los_margin_m, warm_start
                 (true: DAQP starts from a guessed working set), terminal_state
                 ("post_impulse" | "pre_impulse": the state the terminal cost sees at a
                 sample on a node), daqp_form ("ldp" | "daqp": who factorizes H),
                 fix_idle_thrusters (true: idle thrusters fixed first, KKT-checked),
                 los_samples_qp (LOS samples per interval of the QP's cone rows; 0: n_los),
                 infeasible_recovery ("soft_los" | "none": an infeasible QP re-solved with
                 the cone rows softened, then the wheel rows too, or the shifted plan
                 flown), los_slack_weight,
                 free_per_round (int >= 0: variables freed per reduction round, 0: all),
                 ldp_update (true: each round extends the previous round's factor),
                 los_backoff_sigmas (k in [0, 6]; 0: off): each interval's cone rows made
                 robust to the execution error of that interval's impulse within the
                 mishap model's k-sigma bounds (:func:`execution_error_bounds`; the NLP
                 then plans with the same back-off), los_backoff_scope ("all_intervals" |
                 "first_interval": only the QP's first interval), heaviside_zero (h(0) in
                 [0, 1]: the terminal costs' weight at exactly t_N), jit_wheels (true:
                 the wheel map compiled to C, exact, ~2 ms less per cargo step),
                 los_intersample_margin (true: every cone row also tightened by the
                 curvature of the plan's arcs beside its sample, (h^2/8) max(0, -a' rho''),
                 in every QP; not in the thesis), terminal_cost_at
                 ("los_samples" | "nodes": where the terminal state cost is summed),
                 terminal_attitude ("cost" | "pinned" | "at_rest": the final attitude by
                 the thesis's terminal cost only, or also held at sigma_f (and at rest) at
                 t_N in every QP; not in the thesis), refit_end_slope ("free" | "clamped":
                 the shifted reference's slope at t_N as the thesis's refit gives it, or
                 kept at rest as the NLP's end; not in the thesis)
    [mishaps]    misalignment_bias_deg, misalignment_std_deg, level_bias, level_variance
                 (the value of Tables 3.3 / 3.9's "covariance" column), level_spread_is
                 ("std" | "variance": how that value is read, notes 11.3 [AMBIG]; "std", the
                 default and both presets', by measurement: :mod:`.mission`),
                 misalignment_draw ("per_impulse" | "per_run")
    [simulation] seed, truth_rtol

Every value is checked before any work; a bad one raises
:class:`~proxops.validation.InputError` naming the field. ``R_E = 6378 km`` and
``mu = 398600.4 km^3/s^2`` (notes ch. 3 Sec. 1.1: the radius that reproduces the quoted
``H_tot``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from proxops.astro.reaction_wheels import ReactionWheelArray
from proxops.astro.relative.orbit import LeaderOrbit
from proxops.astro.thrusters import ThrusterArray
from proxops.control.flatness.mpc import MpcSettings
from proxops.control.flatness.problem import RendezvousProblem, Vehicle
from proxops.scenarios.rendezvous.mission import Mishaps
from proxops.scenarios.scenario_file import check_field_type, layered_config
from proxops.sets.los_cone import LosCone
from proxops.validation import InputError

__all__ = ["PRESETS", "RendezvousScenario", "execution_error_bounds", "load_scenario",
           "scenario_from_dict"]

PRESET_DIR = Path(__file__).with_name("presets")
PRESETS = tuple(sorted(p.stem for p in PRESET_DIR.glob("*.toml")))

_DEFAULTS: dict[str, dict[str, Any]] = {
    "orbit": {"mu_m3_s2": 398600.4e9, "earth_radius_m": 6378e3},
    "boundary": {"duration_s": 900.0},
    "planner": {"n_intervals": 20, "n_los": 2, "n_rw": 12, "nlp_tol": 1e-8,
                "nlp_max_iter": 3000, "nlp_mu_strategy": "monotone", "los_slope": 1.0,
                "los_half_width_m": 2.5, "nlp_intersample_margin": False},
    "mpc": {"gamma_rho": 10.0, "gamma_rho_dot": 5.0, "gamma_sigma": 2.0,
            "gamma_sigma_dot": 1.0, "dc_max": 0.1, "xi_max_fraction": 1.0,
            "backend": "daqp", "reference_start": "measured", "los_margin_m": 0.0,
            "warm_start": True, "terminal_state": "post_impulse", "daqp_form": "ldp",
            "fix_idle_thrusters": True, "los_samples_qp": 0, "infeasible_recovery": "soft_los",
            "los_slack_weight": 1e3, "free_per_round": 15, "ldp_update": True,
            "los_backoff_sigmas": 0.0, "los_backoff_scope": "all_intervals",
            "heaviside_zero": 1.0, "jit_wheels": False, "los_intersample_margin": False,
            "terminal_cost_at": "los_samples", "terminal_attitude": "cost",
            "refit_end_slope": "free"},
    "mishaps": {"misalignment_bias_deg": [0, 0, 0], "misalignment_std_deg": [0, 0, 0],
                "level_bias": 0.0, "level_variance": 0.0, "level_spread_is": "std",
                "misalignment_draw": "per_impulse"},
    "simulation": {"seed": 1, "truth_rtol": 1e-10},
}
_KNOWN = {"orbit": {"eccentricity", "perigee_altitude_m", "true_anomaly_deg", "mu_m3_s2",
                    "earth_radius_m"},
          "vehicle": {"thruster_directions", "dv_max_m_s", "inertia_kg_m2",
                      "wheel_momentum_max_nms", "wheel_torque_max_nm"},
          "boundary": {"duration_s", "position0_m", "velocity0_m_s", "positionf_m", "sigma0",
                       "sigmaf"}}


# the TOML type of every field (strict: a boolean or a string is not a number; a matrix is a
# list of rows of numbers); anything not listed is a float
_VECTORS = {"vehicle.dv_max_m_s", "boundary.position0_m", "boundary.velocity0_m_s",
            "boundary.positionf_m", "boundary.sigma0", "boundary.sigmaf",
            "mishaps.misalignment_bias_deg", "mishaps.misalignment_std_deg"}
_MATRICES = {"vehicle.thruster_directions", "vehicle.inertia_kg_m2"}
_INTS = {"planner.n_intervals", "planner.n_los", "planner.n_rw", "planner.nlp_max_iter",
         "simulation.seed", "mpc.los_samples_qp", "mpc.free_per_round"}
_STRINGS = {"planner.nlp_mu_strategy", "mpc.backend", "mpc.reference_start",
            "mpc.terminal_state", "mpc.daqp_form", "mpc.infeasible_recovery",
            "mpc.los_backoff_scope", "mpc.terminal_cost_at", "mpc.terminal_attitude",
            "mpc.refit_end_slope",
            "mishaps.level_spread_is", "mishaps.misalignment_draw"}
_BOOLS = {"mpc.warm_start", "mpc.fix_idle_thrusters", "mpc.ldp_update", "mpc.jit_wheels",
          "mpc.los_intersample_margin", "planner.nlp_intersample_margin"}
_R_MAX_M = 1e9
"""Bound of the leader's perigee radius (the Earth's sphere of influence is 0.93e9 m)."""


def _typed(field: str, v: Any) -> Any:
    """``v`` checked against the TOML type of ``field`` (lists stay lists: plain data)."""
    if field in _MATRICES:
        if not isinstance(v, list | tuple) or not v:
            raise InputError(field, v, "must be a list of rows (lists of numbers)")
        return [list(check_field_type(field, row, (0.0,))) for row in v]
    if field in _VECTORS:
        return list(check_field_type(field, v, (0.0,)))
    if field in _INTS:
        return check_field_type(field, v, 0)
    if field in _STRINGS:
        return check_field_type(field, v, "")
    if field in _BOOLS:
        return check_field_type(field, v, True)
    return check_field_type(field, v, 0.0)


def _rename(exc: InputError, names: dict[str, str], also: str = "") -> InputError:
    """``exc`` with a model class's field name replaced by the scenario file's."""
    head, _, idx = exc.field.partition("[")
    name = names.get(head, exc.field)
    return InputError(name + (f"[{idx}" if idx else ""), exc.value, exc.rule + also)


_VEHICLE_FIELDS = {"thrusters.directions": "vehicle.thruster_directions",
                   "thrusters.dv_max": "vehicle.dv_max_m_s",
                   "h_max": "vehicle.wheel_momentum_max_nms",
                   "hdot_max": "vehicle.wheel_torque_max_nm",
                   "vehicle.inertia": "vehicle.inertia_kg_m2"}


def _num(field: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InputError(field, v, "must be a finite number")
    return float(v)


def _arr(field: str, v: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field, v, "must be numbers") from None
    if shape is not None and a.shape != shape:
        raise InputError(field, v, f"must have shape {shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(field, v, "must be finite")
    return a


def _int(field: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise InputError(field, v, f"must be an integer >= {lo}")
    return v


def execution_error_bounds(mishaps: Mishaps, k: float) -> tuple[float, float]:
    """The k-sigma bounds ``(eps_max, theta_max_deg)`` of the mishap model's execution error
    (the back-off ``[mpc] los_backoff_sigmas = k``).

    Level error ``eps ~ N(b, s^2)`` (notes 11.3): ``eps_max = |b| + k s``, the two-sided
    k-sigma interval (99.73% for k = 3). Misalignment ``dtheta ~ N(b_theta, diag(s_theta^2))``
    [deg]: its rotation angle ``|dtheta| <= |b_theta| + s_max sqrt(chi2_3(p_k))`` with ``p_k
    = erf(k / sqrt 2)`` the same probability (the chi-square ellipsoid of the 3-D Gaussian,
    enclosed by the sphere of the largest std; 3.76 s_max for k = 3). Per-run misalignment
    draws (``misalignment_draw = "per_run"``) have the same marginal bound.
    """
    from scipy.special import erf
    from scipy.stats import chi2

    if not k > 0.0:
        return 0.0, 0.0
    eps = abs(mishaps.level_bias) + k * mishaps.level_std
    p_k = float(erf(k / math.sqrt(2.0)))
    r = float(np.sqrt(chi2.ppf(p_k, df=3))) * float(max(mishaps.misalignment_std_deg))
    th = float(np.linalg.norm(mishaps.misalignment_bias_deg)) + r
    return float(eps), th


def _check_attitude_reachable(problem: RendezvousProblem) -> None:
    """Fail before any solve if the wheels cannot turn the body from ``sigma0`` to
    ``sigmaf`` within the manoeuvre, by a necessary condition.

    The body rate obeys ``J omega_B/I = H_tot - h_rw`` (thesis (2.97), body axes), so
    ``|omega_B/I| <= (|H_tot| + |H_max|) / lambda_min(J)`` with the per-axis wheel box; the
    LVLH frame turns by ``Delta nu`` about the orbit normal over the manoeuvre. The rotation
    angle is a metric on SO(3), so the angle of ``R(sigmaf) R(sigma0)^T`` cannot exceed
    ``duration * max |omega_B/I| + Delta nu``.
    """
    from proxops.astro.mrp import dcm_from_mrp

    R = dcm_from_mrp(problem.sigmaf) @ dcm_from_mrp(problem.sigma0).T
    phi = math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0))))  # rotation angle of R
    veh, orb = problem.vehicle, problem.orbit
    lam = float(np.linalg.eigvalsh(veh.inertia).min())
    w_bi = (float(np.linalg.norm(problem.h_tot))
            + float(np.linalg.norm(veh.wheels.h_max))) / lam
    d_nu = (orb.nu_after(problem.nu0, problem.duration) - problem.nu0) % (2.0 * math.pi)
    reach = problem.duration * w_bi + d_nu
    if phi > reach:
        raise InputError("boundary.sigmaf", problem.sigmaf.tolist(),
                         f"unreachable: a {math.degrees(phi):.1f} deg rotation from sigma0 "
                         f"needs more than the {math.degrees(reach):.2f} deg the wheels can "
                         f"turn in {problem.duration:g} s (boundary.duration_s, "
                         "vehicle.wheel_momentum_max_nms, vehicle.inertia_kg_m2)")


@dataclass(frozen=True, eq=False)
class RendezvousScenario:
    """A validated rendezvous scenario: the planning problem, the MPC tuning, the mishaps and
    the run settings; ``data`` is the resolved plain configuration (written as config.toml)."""

    name: str
    problem: RendezvousProblem
    mpc: MpcSettings
    mishaps: Mishaps
    seed: int
    truth_rtol: float
    nlp_tol: float
    nlp_max_iter: int
    data: dict
    nlp_mu_strategy: str = "monotone"
    nlp_intersample_margin: bool = False

    def to_dict(self) -> dict:
        return self.data

    def __eq__(self, other: object) -> bool:
        """Equal scenarios have equal resolved configurations (the rest derives from it;
        the generated ``==`` would compare numpy arrays, which raises)."""
        if not isinstance(other, RendezvousScenario):
            return NotImplemented
        return self.data == other.data

    __hash__ = None  # type: ignore[assignment]


def scenario_from_dict(data: dict[str, Any]) -> RendezvousScenario:
    """Validate the plain configuration and build the scenario (module docstring)."""
    tables = {*_DEFAULTS, *_KNOWN}
    for k, v in data.items():
        if k == "name":
            continue
        if k not in tables:
            raise InputError(k, v, f"is not a table of a rendezvous scenario file (known: "
                             f"name, {', '.join(sorted(tables))})")
        if not isinstance(v, dict):
            raise InputError(k, v, "must be a table")
    d = {k: dict(v) for k, v in _DEFAULTS.items()}
    for k, v in data.items():
        if isinstance(v, dict):
            d[k] = {**d.get(k, {}), **v}
        else:
            d[k] = v
    for table, keys in _KNOWN.items():
        missing = keys - set(d.get(table, {}))
        if missing:
            raise InputError(f"{table}.{sorted(missing)[0]}", None, "is required")
    for table in d:
        if isinstance(d[table], dict):
            allowed = _KNOWN.get(table, set(_DEFAULTS.get(table, {})))
            extra = set(d[table]) - allowed
            if extra:
                raise InputError(f"{table}.{sorted(extra)[0]}", d[table][sorted(extra)[0]],
                                 f"is not a known {table} option (known: "
                                 f"{', '.join(sorted(allowed))})")
            d[table] = {k: _typed(f"{table}.{k}", val) for k, val in d[table].items()}
    o, v, b, pl, m, mi, s = (d[k] for k in ("orbit", "vehicle", "boundary", "planner", "mpc",
                                              "mishaps", "simulation"))
    e = _num("orbit.eccentricity", o["eccentricity"])
    if not 0.0 <= e < 1.0:
        raise InputError("orbit.eccentricity", e, "must lie in [0, 1)")
    hp = _num("orbit.perigee_altitude_m", o["perigee_altitude_m"])
    if hp <= 0:
        raise InputError("orbit.perigee_altitude_m", hp, "must be > 0")
    r_e = _num("orbit.earth_radius_m", o["earth_radius_m"])
    if r_e <= 0:
        raise InputError("orbit.earth_radius_m", r_e, "must be > 0")
    if r_e + hp > _R_MAX_M:
        raise InputError("orbit.perigee_altitude_m", hp, f"perigee radius (earth_radius_m + "
                         f"perigee_altitude_m) must be <= {_R_MAX_M:g} m (Earth's sphere of "
                         "influence)")
    mu = _num("orbit.mu_m3_s2", o["mu_m3_s2"])
    if mu <= 0:
        raise InputError("orbit.mu_m3_s2", mu, "must be > 0")
    orbit = LeaderOrbit.from_perigee_altitude(hp, e, r_e=r_e, mu=mu)
    W = _arr("vehicle.thruster_directions", v["thruster_directions"])
    if W.ndim != 2 or W.shape[1] != 3:
        raise InputError("vehicle.thruster_directions", v["thruster_directions"],
                         "must be rows of 3 numbers (one body unit vector per thruster)")
    try:  # the model classes name their own fields: report the scenario file's names
        thr = ThrusterArray(W, _arr("vehicle.dv_max_m_s", v["dv_max_m_s"], (len(W),)))
        wheels = ReactionWheelArray(np.full(3, _num("vehicle.wheel_momentum_max_nms",
                                                    v["wheel_momentum_max_nms"])),
                                    np.full(3, _num("vehicle.wheel_torque_max_nm",
                                                    v["wheel_torque_max_nm"])))
        veh = Vehicle(thr, _arr("vehicle.inertia_kg_m2", v["inertia_kg_m2"], (3, 3)), wheels)
    except InputError as exc:
        raise _rename(exc, _VEHICLE_FIELDS) from None
    x0 = np.concatenate([_arr("boundary.position0_m", b["position0_m"], (3,)),
                         _arr("boundary.velocity0_m_s", b["velocity0_m_s"], (3,))])
    xf = np.concatenate([_arr("boundary.positionf_m", b["positionf_m"], (3,)), np.zeros(3)])
    sig0 = _arr("boundary.sigma0", b["sigma0"], (3,))
    sigf = _arr("boundary.sigmaf", b["sigmaf"], (3,))
    for name, sg in (("boundary.sigma0", sig0), ("boundary.sigmaf", sigf)):
        if np.max(np.abs(sg)) > 1.0 or sg @ sg > 1.0:  # the first keeps sg @ sg finite
            raise InputError(name, sg.tolist(), "must be a short-rotation MRP (|sigma| <= 1); "
                             "use its shadow set -sigma/|sigma|^2")
    slope, half = (_num(f"planner.{k}", pl[k]) for k in ("los_slope", "los_half_width_m"))
    for k, val in (("los_slope", slope), ("los_half_width_m", half)):
        if not val > 0:
            raise InputError(f"planner.{k}", val, "must be > 0")
    los = LosCone(slope, slope, half, half)
    try:
        problem = RendezvousProblem(
            veh, orbit, math.radians(_num("orbit.true_anomaly_deg", o["true_anomaly_deg"])),
            x0, xf, sig0, sigf, los, duration=_num("boundary.duration_s", b["duration_s"]),
            n_intervals=_int("planner.n_intervals", pl["n_intervals"], 2),
            n_los=_int("planner.n_los", pl["n_los"], 1), n_rw=_int("planner.n_rw", pl["n_rw"], 1))
    except InputError as exc:
        cone = " (planner.los_slope, planner.los_half_width_m)" if "cone" in exc.rule else ""
        raise _rename(exc, {"x0": "boundary.position0_m", "xf": "boundary.positionf_m",
                            "duration": "boundary.duration_s"}, cone) from None
    _check_attitude_reachable(problem)
    for k in ("misalignment_std_deg", "level_variance"):
        if np.min(_arr(f"mishaps.{k}", mi[k], (3,) if k.endswith("deg") else ())) < 0:
            raise InputError(f"mishaps.{k}", mi[k], "must be >= 0 (a spread)")
    mish = Mishaps(tuple(_arr("mishaps.misalignment_bias_deg", mi["misalignment_bias_deg"],
                              (3,))),
                   tuple(_arr("mishaps.misalignment_std_deg", mi["misalignment_std_deg"],
                              (3,))),
                   _num("mishaps.level_bias", mi["level_bias"]),
                   _num("mishaps.level_variance", mi["level_variance"]),
                   str(mi["level_spread_is"]), str(mi["misalignment_draw"]))
    m = dict(m)
    k_sig = _num("mpc.los_backoff_sigmas", m.pop("los_backoff_sigmas"))
    if not 0.0 <= k_sig <= 6.0:
        raise InputError("mpc.los_backoff_sigmas", k_sig,
                         "must lie in [0, 6] (sigmas of the mishap model; 0: no back-off)")
    eps_max, th_max = execution_error_bounds(mish, k_sig)
    if eps_max >= 1.0 or th_max >= 90.0:
        raise InputError("mpc.los_backoff_sigmas", k_sig,
                         f"gives a level-error bound {eps_max:g} (mishaps.level_bias + k "
                         f"times the spread of mishaps.level_variance; must be < 1) or a "
                         f"misalignment bound {th_max:g} deg (from mishaps.misalignment_bias_deg"
                         f" and mishaps.misalignment_std_deg; must be < 90)")
    m.update(los_backoff_level=eps_max, los_backoff_misalignment_deg=th_max)
    try:
        mpc = MpcSettings(**{k: (str(val) if f"mpc.{k}" in _STRINGS
                                 else bool(val) if f"mpc.{k}" in _BOOLS
                                 else _int(f"mpc.{k}", val, 0) if f"mpc.{k}" in _INTS
                                 else _num(f"mpc.{k}", val))
                             for k, val in m.items()})
    except InputError as exc:
        raise _rename(exc, {k: f"mpc.{k}" for k in m}) from None
    side = float(problem.los.margins(problem.xf[:3])[0, :4].min())
    if mpc.los_margin_m >= side:
        raise InputError("mpc.los_margin_m", mpc.los_margin_m,
                         f"must be < {side:g} m, the final position's distance to the cone's "
                         "side planes")
    from proxops.control.qp_backends import BACKENDS

    if mpc.backend not in BACKENDS:
        raise InputError("mpc.backend", mpc.backend, f"must be one of {', '.join(BACKENDS)}")
    mu = pl["nlp_mu_strategy"]
    if mu not in ("monotone", "adaptive"):
        raise InputError("planner.nlp_mu_strategy", mu, "must be 'monotone' or 'adaptive'")
    rtol = _num("simulation.truth_rtol", s["truth_rtol"])
    if not 0.0 < rtol <= 1e-6:
        raise InputError("simulation.truth_rtol", rtol, "must lie in (0, 1e-6] (the truth "
                         "integrator's relative tolerance)")
    if not _num("planner.nlp_tol", pl["nlp_tol"]) > 0.0:
        raise InputError("planner.nlp_tol", pl["nlp_tol"], "must be > 0 (IPOPT's tolerance)")
    return RendezvousScenario(str(d.get("name", "rendezvous")), problem, mpc, mish,
                              _int("simulation.seed", s["seed"], 0),
                              _num("simulation.truth_rtol", s["truth_rtol"]),
                              _num("planner.nlp_tol", pl["nlp_tol"]),
                              _int("planner.nlp_max_iter", pl["nlp_max_iter"], 1), d,
                              mu, bool(pl["nlp_intersample_margin"]))


def load_scenario(config: str | Path | None = None, preset: str = "cargo",
                  overrides: dict[str, Any] | None = None) -> RendezvousScenario:
    """Preset -> TOML file -> overrides (``proxops.scenarios.scenario_file``), validated."""
    return scenario_from_dict(layered_config(PRESET_DIR, PRESETS, preset, config, overrides))
