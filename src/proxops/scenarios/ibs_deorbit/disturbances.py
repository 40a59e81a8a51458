"""Disturbance set W of the IBS station keeping, computed from its sources (paper Sec. 4.4).

Every source is a symmetric box: position half-widths ``dr`` [m] and velocity half-widths
``dv`` [m/s] per CLVLH axis (x, y, z); :meth:`DisturbanceSource.box` gives it in the
controller's metre-minute units. W is their Minkowski sum, i.e. the box with the summed
half-widths (:class:`DisturbanceSet`). A source given by a constant acceleration bound ``a``
over one control interval contributes ``dr = a T_c^2 / 2`` and ``dv = a T_c`` (paper Secs.
4.4.2-4.4.6).

Sources and the choices made
----------------------------
(a) ``filter`` -- on-off filter mismatch, eqs. (49)-(55), by :mod:`proxops.control.onoff` on
    the design's model (with its beam-gradient term) and ``u_max = F_CG / m_C`` of the tuning
    mass; per component. The no-fire limit of eq. (56) comes with it.
(b) ``j2`` -- differential J2 acceleration ``grad a_J2(r_T) Delta r`` (eqs. 57-58) at the
    paper's worst case ``r_T = R_E [1,1,1]/sqrt(3)``, ``Delta r = [20,20,20]`` m, with the
    analytic gradient :func:`j2_gradient` (the paper's eqs. 59-60 are checked against it in the
    tests). Its norm bounds every LVLH axis (Delta a is computed in ECI and the rotation to
    LVLH is unknown in a worst case). Added (issue 10, ``DisturbanceSettings.j2_frame``): the
    J2 turn of the chaser's LVLH frame about its radial axis, which eqs. 57-58 leave out and
    which is most of J2's effect on z measured on the truth (:func:`j2_source`).
(c) ``drag`` -- differential drag (eq. 5) at ``drag_altitude_km`` (340 km: the end of the
    mission, the densest point) with the co-rotating air, (A/m)_T = 1.4e-3 and
    (A/m)_C = 11e-3 m^2/kg, c_D = 2.2, the chaser offset [20, 20, 20] m in ECI and the same
    velocity; maximised over the argument of latitude of a circular orbit of the scenario's
    inclination (latitude changes the air velocity). Density from the parameters' atmosphere
    (US76). The norm bounds every axis, as for J2.
(d) ``sensors`` -- the bounds of the selected ``sensor_model`` on every axis (the ones the
    simulation must use).
(e) ``linearization`` -- restricted two-body propagation of chaser and target over T_c
    (Kepler, exact) against the HCW model with c = 0 and the "worst" mean motion: the truth at
    mean altitudes ``h`` and ``h - lin_model_offset_km`` while the model keeps ``n(h)`` of the
    tuning altitude ``h`` (re-tuning every 100 km, Sec. 4.4.5). Both orbits with e = 0.01,
    ``lin_anomalies`` chaser true anomalies, relative states at the vertices of X plus random
    states of X (the target at ``r_ref - x`` with relative velocity ``-v``, in the chaser LVLH).
    Maximum absolute difference per component. The beam-gradient term is left out here and
    bounded by (g), so that each effect is counted once.
(f) ``beam_noise`` -- +-5 % of the beam force (Sec. 2.4, 4.4.6): ``beam_noise_on = "target"``
    (default: the beam force on the target, ``0.05 F_ITT / m_T``; this reproduces the paper's
    eq. 62, ~1e-6 m/s^2 -> 6e-3 m, 1e-4 m/s, although its text speaks of the ICT, and it is what
    the closed-loop simulation perturbs), ``"chaser"`` (the ICT: ``a = 0.05 F_ITT / m_C``) or
    ``"both"`` (sum). The force acts along the beam
    axis, so only the y axis gets it.
(g) ``gradient_mismatch`` -- not in the paper. Inside X the beam fully hits the target, so the
    truth force is the constant F_ITT along -y (Sec. 3.5) and the true beam gradient is zero;
    the controller's ``diag(c, c_axial, c)`` is then a model error
    ``w = (A_0 - A) x + (B_0 - B) u`` with ``(A_0, B_0)`` the model with c = 0. Bounded exactly
    per component by support functions of X and U. Zero when the gradient model is "none".

Navigation (``navigation = "kalman"``, issue 10)
-----------------------------------------------
The MPC is then fed the estimate ``x_hat`` of a steady-state Kalman filter (gain ``L``, full
state measured, ``C = I``) whose inputs are the commands actually applied. Its one-step
mismatch ``w_hat = x_hat+ - A x_hat - B u`` is ``B (u_applied - u) + L (A e + w + v+)``
(:mod:`proxops.estimation.error_bound`, ``e`` the estimation error, bounded for every step
by ``E`` computed from the boxes of w and v). So in W each source (a)-(c), (e)-(g) counts
as ``|L| h_s`` (``contributions``), the skipped-pulse part of (a) directly (so (a) counts as
``max(h_a, |L| h_a)``), and the sensing source (d) becomes ``|L A| E + |L| h_v`` with ``h_v``
the simulated sensor bounds. ``sources`` keep the physical (unfiltered) bounds.
With the raw measurement (``navigation = "raw"``) W is the paper's sum of the sources, or,
with ``w_raw_sensor_term = "difference"``, that sum with the sensing term ``h_v + |A| h_v``
(the bound of ``v+ - A v`` in the controller-visible mismatch ``w + v+ - A v``).

Measured with the defaults (initial tuning at 840 km, m_C = 500 kg; dr [m], dv [m/s], paper in
brackets): filter 5.7e-3 / 1.8e-6 (-), J2 2.3e-3 / 3.9e-5 (2e-3 / 4e-5; z with the frame
term 4.9e-3 / 4.2e-5), drag 3.7e-2 /
6.2e-4 (2e-2 / 4e-4), sensors 0.05 / 1e-3 (same), linearisation 1.3e-2 / 2.4e-4 (9e-3 / 3e-5;
3.2e-5 m/s at x = 0 alone: the paper's value is the nominal state's, the growth with |x| over X
is real), beam noise 0.119 / 2.0e-3 (6e-3 / 1e-4; the paper's value is the ``"target"``
reading, 6.6e-3 / 1.1e-4), gradient mismatch 0.155 / 2.9e-3 (not in the paper; 0.021 /
4.5e-4 with the derived (c, 0, c) structure, 0 with "none").
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.atmosphere import get_atmosphere
from proxops.astro.constants import J2_EARTH, MU_EARTH, OMEGA_EARTH, R_EARTH
from proxops.astro.drag import accel_drag, air_relative_velocity
from proxops.astro.gravity import accel_j2
from proxops.control.hcw import DiscreteModel, discretize
from proxops.control.onoff import FilterBound, NoFireLimit, mismatch_bound, no_fire_limit
from proxops.estimation import (
    ErrorBound,
    estimation_error_bound,
    steady_state_gain,
    uniform_covariance,
)
from proxops.scenarios.ibs_deorbit.design import (
    IBSDesign,
    build_design,
    mean_motion,
    octagon_vertices,
)
from proxops.scenarios.ibs_deorbit.parameters import DisturbanceSettings, IBSDeorbitParameters
from proxops.sets import Box
from proxops.validation import InputError, require_finite, require_positive, require_shape

__all__ = [
    "PAPER_VALUES",
    "SOURCE_NAMES",
    "DisturbanceSet",
    "DisturbanceSource",
    "beam_noise_source",
    "disturbance_set",
    "disturbance_table",
    "drag_source",
    "filter_source",
    "format_disturbance_table",
    "gradient_mismatch_source",
    "j2_gradient",
    "j2_gradient_paper",
    "j2_source",
    "kepler_propagate",
    "linearization_source",
    "sensor_source",
]

SOURCE_NAMES = ("filter", "j2", "drag", "sensors", "linearization", "beam_noise",
                "gradient_mismatch")

PAPER_VALUES: dict[str, tuple[float | None, float | None]] = {
    "filter": (None, None),  # Sec. 4.4.1 gives no number (only the 0.15 s no-fire on-time)
    "j2": (2e-3, 4e-5),  # Sec. 4.4.2
    "drag": (2e-2, 4e-4),  # Sec. 4.4.3
    "sensors": (0.05, 0.06 / 60.0),  # Sec. 4.4.4: 0.05 m, 0.06 m/min
    "linearization": (9e-3, 3e-5),  # eq. (61)
    "beam_noise": (6e-3, 1e-4),  # eq. (62)
    "gradient_mismatch": (None, None),  # not bounded in the paper
}
"""The paper's (dr [m], dv [m/s]) per source, for comparison only."""

_LABELS = {
    "filter": "on-off filter mismatch (4.4.1)",
    "j2": "J2 differential (4.4.2)",
    "drag": "differential drag (4.4.3)",
    "sensors": "sensors (4.4.4)",
    "linearization": "linearisation + mean motion (4.4.5)",
    "beam_noise": "beam noise (4.4.6)",
    "gradient_mismatch": "beam-gradient model mismatch (new)",
}


# ---------------------------------------------------------------------------------------------
# containers
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DisturbanceSource:
    """One source of W: half-widths ``dr`` [m] and ``dv`` [m/s] per axis (x, y, z).

    ``accel`` [m/s^2] is the acceleration bound behind it when there is one, ``details`` any
    extra numbers of the computation (worst-case inputs, alternatives) and ``note`` the model.
    """

    name: str
    dr: np.ndarray
    dv: np.ndarray
    accel: float | None = None
    note: str = ""
    details: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return _LABELS.get(self.name, self.name)

    @property
    def dr_max(self) -> float:
        return float(np.max(self.dr))

    @property
    def dv_max(self) -> float:
        return float(np.max(self.dv))

    @property
    def paper(self) -> tuple[float | None, float | None]:
        return PAPER_VALUES.get(self.name, (None, None))

    def half_widths(self, time_unit: float = 60.0) -> np.ndarray:
        """(6,) half-widths in (m, m/time_unit): positions then velocities."""
        return np.concatenate([self.dr, self.dv * time_unit])

    def box(self, time_unit: float = 60.0) -> Box:
        """The source as a 6-D symmetric box in metre-minute units (default)."""
        return Box.symmetric(self.half_widths(time_unit))


def _source(name: str, dr: ArrayLike, dv: ArrayLike, **kw: object) -> DisturbanceSource:
    dr = np.abs(np.broadcast_to(np.asarray(dr, float), (3,))).copy()
    dv = np.abs(np.broadcast_to(np.asarray(dv, float), (3,))).copy()
    return DisturbanceSource(name=name, dr=dr, dv=dv, **kw)


def _from_accel(name: str, a: ArrayLike, t_c: float, **kw: object) -> DisturbanceSource:
    a = np.abs(np.broadcast_to(np.asarray(a, float), (3,)))
    return _source(name, a * t_c**2 / 2.0, a * t_c, accel=float(np.max(a)), **kw)


@dataclass(frozen=True)
class DisturbanceSet:
    """W as the Minkowski sum of the included sources (a box), with every source kept.

    ``W`` is a :class:`proxops.sets.Box` in metre-minute units (time_unit of the design);
    ``filter_bound`` and ``no_fire`` the on-off filter results of source (a).
    """

    sources: tuple[DisturbanceSource, ...]
    included: tuple[str, ...]
    W: Box
    time_unit: float
    design: IBSDesign
    filter_bound: FilterBound
    no_fire: NoFireLimit
    no_fire_s: float = 0.0
    thruster_on_times_s: tuple[float, float] = (0.0, 0.0)
    contributions: dict = field(default_factory=dict)
    navigation: ErrorBound | None = None

    def source(self, name: str) -> DisturbanceSource:
        for s in self.sources:
            if s.name == name:
                return s
        raise InputError("name", name, f"must be one of {', '.join(s.name for s in self.sources)}")

    @property
    def half_widths(self) -> np.ndarray:
        """(6,) half-widths of W (m, m/min)."""
        return self.W.radius

    @property
    def process_half_widths(self) -> np.ndarray:
        """(6,) physical (unfiltered) half-widths of every included source but the sensors:
        the bound of the truth's own one-step mismatch ``x+ - (A x + B u)`` (m, m/min)."""
        hw = np.zeros(6)
        for s in self.sources:
            if s.name in self.included and s.name != "sensors":
                hw += s.half_widths(self.time_unit)
        return hw


# ---------------------------------------------------------------------------------------------
# (a) on-off filter
# ---------------------------------------------------------------------------------------------
def no_fire_on_time(params: IBSDeorbitParameters, nf: NoFireLimit) -> float:
    """The no-fire threshold flown [s]: eq. (56) (``"derived"``) or the paper's 0.15 s
    (``"paper"``), never below the thrusters' minimum pulse ``cg_min_on_time``."""
    chosen = (params.no_fire_paper_s if params.no_fire_threshold == "paper"
              else float(nf.min_on_time_s))
    return max(chosen, float(params.cg_min_on_time))


def thruster_on_times(params: IBSDeorbitParameters, on_time_s: float) -> tuple[float, float]:
    """(radial, out-of-plane) thresholds [s]: the larger of the no-fire threshold flown
    ``on_time_s`` and the thruster's dead band (``radial_dead_band_s``,
    ``out_of_plane_dead_band_s``)."""
    return (max(float(on_time_s), float(params.radial_dead_band_s)),
            max(float(on_time_s), float(params.out_of_plane_dead_band_s)))


def skipped_pulse_bound(design: IBSDesign, on_time_s: float,
                        on_times: tuple[float, float] | None = None) -> np.ndarray:
    """(6,) largest ``|Gamma(T_c) e_i u|`` of a command skipped below its threshold (eq. 56),
    ``u < u_max on_time / T_c``: the x thruster on the in-plane states, the z thruster on the
    out-of-plane ones; ``on_times`` (radial, out-of-plane) default to
    :func:`thruster_on_times` of ``on_time_s``."""
    m = design.model
    t_c = design.params.t_c
    t_x, t_z = thruster_on_times(design.params, on_time_s) if on_times is None else on_times
    u_skip_x = design.u_max_cg * min(t_x / t_c, 1.0)
    u_skip_z = design.u_max_cg * min(t_z / t_c, 1.0)
    # skipped command enters as Gamma(T_c) u = B u (the model's input matrix)
    return np.abs(m.B[:, 0]) * u_skip_x + np.abs(m.B[:, 2]) * u_skip_z


def filter_source(design: IBSDesign, n_grid: int = 401, on_time_s: float | None = None
                  ) -> tuple[DisturbanceSource, FilterBound, NoFireLimit]:
    """Source (a): ``Delta x_fil,max`` (eq. 55) and the no-fire limit (eq. 56).

    ``on_time_s``: the no-fire threshold flown (default: the parameters' choice); the source
    is ``max(Delta x_fil,max, skipped-pulse error)``, which is ``Delta x_fil,max`` for the
    derived threshold (eq. 56 makes them equal on the binding state) and larger for the
    paper's 0.15 s.
    """
    u_max = design.u_max_cg
    fb = mismatch_bound(design.model, u_max, n_grid)
    nf = no_fire_limit(design.model, u_max, fb.dx_max)
    t_nf = no_fire_on_time(design.params, nf) if on_time_s is None else float(on_time_s)
    skip = skipped_pulse_bound(design, t_nf)
    sigma_delta = design.params.pulse_modulation == "sigma-delta"
    # threshold: a command is fired (error dx_fil) or skipped (error B u, |u| < u_th);
    # sigma-delta: fired, dx_fil + B acc with |acc| <= u_th T_c, or skipped, |u| < 2 u_th
    hw = skip + np.maximum(fb.dx_max, skip) if sigma_delta else np.maximum(fb.dx_max, skip)
    tu = design.model.time_unit
    src = _source("filter", hw[:3], hw[3:] / tu,
                  note="centred pulse vs ZOH over T_c, max over u in [0, u_max] per component,"
                       f" and skipped pulses below {t_nf:.3g} s (radial, out of plane: "
                       f"{thruster_on_times(design.params, t_nf)} s"
                       + (", accumulated: sigma-delta)" if sigma_delta else ")"),
                  details={"u_max_m_per_min2": u_max, "u_lim": nf.u_lim,
                           "on_time_s": nf.on_time_s, "binding_state": nf.binding,
                           "no_fire_flown_s": t_nf,
                           "thruster_on_times_s": thruster_on_times(design.params, t_nf),
                           "dx_fil_max": fb.dx_max,
                           "pulse_modulation": design.params.pulse_modulation,
                           "skipped_pulse": skip})
    return src, fb, nf


# ---------------------------------------------------------------------------------------------
# (b) J2
# ---------------------------------------------------------------------------------------------
def j2_gradient(r: ArrayLike, mu: float = MU_EARTH, j2: float = J2_EARTH,
                r_e: float = R_EARTH) -> np.ndarray:
    """Jacobian ``d a_J2 / d r`` [1/s^2] (3, 3) of :func:`proxops.astro.gravity.accel_j2`.

    With ``a_i = -k r_i (c_i - s)``, ``k = 3/2 mu J2 R_E^2 / r^5``, ``s = 5 z^2 / r^2`` and
    ``c = (1, 1, 3)``:
    ``da_i/dr_j = -k [delta_ij (c_i - s) - 5 r_i r_j (c_i - s) / r^2 - r_i ds/dr_j]`` with
    ``ds/dr_j = 10 z delta_jz / r^2 - 10 z^2 r_j / r^4``. Symmetric (a Hessian of the
    potential).
    """
    r = require_shape("r", r, (3,))
    r2 = float(r @ r)
    k = 1.5 * mu * j2 * r_e**2 / r2**2.5
    z = r[2]
    s = 5.0 * z * z / r2
    cvec = np.array([1.0, 1.0, 3.0]) - s
    ds = -10.0 * z * z * r / r2**2
    ds[2] += 10.0 * z / r2
    return -k * (np.diag(cvec) - 5.0 * np.outer(r * cvec, r) / r2 - np.outer(r, ds))


def j2_gradient_paper(r: ArrayLike, mu: float = MU_EARTH, j2: float = J2_EARTH,
                      r_e: float = R_EARTH) -> np.ndarray:
    """The paper's ``3/2 mu J2 R_E^2 (5 M1(r) - M2(r))`` of eqs. (59)-(60), as printed."""
    r = require_shape("r", r, (3,))
    x, y, z = r
    rn2 = float(r @ r)
    rn = math.sqrt(rn2)
    M1 = np.array([
        [z * z * (rn2 - 7 * x * x), -7 * x * y * z * z, x * z * (2 * rn2 - 7 * z * z)],
        [-7 * x * y * z * z, z * z * (rn2 - 7 * y * y), y * z * (2 * rn2 - 7 * z * z)],
        [-7 * x * z**3, -7 * y * z**3, z * z * (3 * rn2 - 7 * z * z)],
    ]) / rn**9
    M2 = np.array([
        [rn2 - 5 * x * x, -5 * x * y, -5 * x * z],
        [-5 * x * y, rn2 - 5 * y * y, -5 * y * z],
        [-15 * x * z, -15 * y * z, 3 * rn2 - 15 * z * z],
    ]) / rn**7
    return 1.5 * mu * j2 * r_e**2 * (5.0 * M1 - M2)


def j2_source(params: IBSDeorbitParameters, settings: DisturbanceSettings) -> DisturbanceSource:
    """Source (b): ``|grad a_J2(r_T) Delta r|`` (eqs. 57-58) plus the J2 turn of the LVLH frame.

    The paper's term is the differential J2 acceleration at its worst case ``r_T = R_E
    [1,1,1]/sqrt(3)``, ``Delta r = [20,20,20]`` m, on every axis. It leaves out that J2 also
    turns the chaser's LVLH frame about its radial axis: the osculating frame rotates at
    ``omega_x = (r / h) a_h`` (a_h the out-of-plane perturbing acceleration), with
    ``|a_h| <= 3/2 J2 mu R_E^2 / r^4 |sin 2i|`` for J2, so over T_c the apparent relative state
    turns by ``-omega_x e_x x rho T_c`` (position) and ``-omega_x e_x x (v + n e_z x rho) T_c``
    (velocity), ``rho = r_ref - x`` over X. This frame term is added per axis when
    ``settings.j2_frame`` (default); measured on the truth it is most of J2's effect on z
    (1.49e-3 of 1.69e-3 m at 340 km, ``tests/test_ibs_w_sources.py``).
    """
    r_t = settings.j2_radius_factor * R_EARTH * np.ones(3) / math.sqrt(3.0)
    dr = np.asarray(settings.j2_offset, float)
    G = j2_gradient(r_t)
    da_lin = G @ dr  # eq. (58)
    da_direct = accel_j2(r_t + dr) - accel_j2(r_t)
    a = float(np.linalg.norm(da_lin))
    worst_dir = float(np.linalg.norm(G, 2) * np.linalg.norm(dr))
    t_c = params.t_c
    paper_dr, paper_dv = a * t_c**2 / 2.0, a * t_c  # _from_accel of the paper's term
    dr_frame, dv_frame, omega_x = np.zeros(3), np.zeros(3), 0.0
    if settings.j2_frame:
        r = settings.j2_radius_factor * R_EARTH  # the paper's worst radius (largest rates)
        n = math.sqrt(MU_EARTH / r**3)
        # omega_x = (r/h) |a_h|, h = sqrt(mu r): 3/2 J2 (R_E/r)^2 n |sin 2i| (circular orbit)
        omega_x = 1.5 * J2_EARTH * (R_EARTH / r) ** 2 * n * abs(
            math.sin(2.0 * math.radians(params.inclination_deg)))
        rho = np.abs(params.r_ref) + np.max(np.abs(octagon_vertices(params)), axis=0)
        v = params.v_max_m_per_min / 60.0
        dr_frame = omega_x * t_c * np.array([0.0, rho[2], rho[1]])  # |e_x x rho| per axis
        dv_frame = omega_x * t_c * np.array([0.0, v, v + n * rho[0]])
    return _source("j2", paper_dr + dr_frame, paper_dv + dv_frame, accel=a,
                   note="|grad a_J2 . Delta r| at r_T = R_E [1,1,1]/sqrt(3), on every axis"
                        + (", plus the J2 turn of the LVLH frame" if settings.j2_frame else ""),
                   details={"da_linear": da_lin, "da_direct": da_direct,
                            "da_worst_direction": worst_dir, "paper_dr": paper_dr,
                            "paper_dv": paper_dv, "omega_x": omega_x,
                            "frame_dr": dr_frame, "frame_dv": dv_frame})


# ---------------------------------------------------------------------------------------------
# (c) drag
# ---------------------------------------------------------------------------------------------
def drag_source(params: IBSDeorbitParameters, settings: DisturbanceSettings
                ) -> DisturbanceSource:
    """Source (c): maximum ``|a_D,C - a_D,T|`` over the orbit at ``drag_altitude_km``.

    ``settings.drag_per_axis`` (issue 10): the maximum of each LVLH component of the
    differential acceleration over the orbit instead of its norm on every axis. The direction
    of drag is known (along the air-relative velocity, eq. 5), so its out-of-plane component
    is only the co-rotating air's cross-track part, a few per cent of the norm, and its radial
    part that of the flight-path angle of an orbit of eccentricity ``lin_eccentricity``. The
    per-axis acceleration box is mapped through the ZOH input matrix ``|Gamma(T_c)|`` of the
    HCW model (largest of the mean motions at ``drag_altitude_km`` and at the initial
    altitude), which carries the along-track drag into radial position and velocity.
    """
    atm = get_atmosphere(params.atmosphere)
    a = R_EARTH + 1e3 * settings.drag_altitude_km
    vc = math.sqrt(MU_EARTH / a)
    inc = math.radians(params.inclination_deg)
    dr = np.asarray(settings.drag_offset, float)
    best, best_u, best_da = 0.0, 0.0, np.zeros(3)
    per_axis = np.zeros(3)  # max |da| per LVLH axis (x radial, y along-track, z orbit normal)
    for u in np.linspace(0.0, 2.0 * math.pi, settings.drag_samples, endpoint=False):
        r_t = a * np.array([math.cos(u), math.sin(u) * math.cos(inc), math.sin(u) * math.sin(inc)])
        v_t = vc * np.array([-math.sin(u), math.cos(u) * math.cos(inc),
                             math.cos(u) * math.sin(inc)])
        r_c = r_t + dr
        acc = []
        for r, am, cd in ((r_c, settings.am_chaser, params.cd_c),
                          (r_t, settings.am_target, params.cd_t)):
            rho = float(atm.density(np.linalg.norm(r) - R_EARTH))
            v_rel = air_relative_velocity(r, v_t, OMEGA_EARTH)
            acc.append(accel_drag(rho, v_rel, am, 1.0, cd))  # A/m given: area = A/m, mass = 1
        da = acc[0] - acc[1]
        R, _ = _lvlh(r_t[None, :], v_t[None, :])
        per_axis = np.maximum(per_axis, np.abs(R[0] @ da))
        if np.linalg.norm(da) > best:
            best, best_u, best_da = float(np.linalg.norm(da)), float(u), da
    if settings.drag_per_axis:
        # an orbit of eccentricity e tilts the air-relative velocity in the orbit plane by the
        # flight-path angle, tan(gamma) <= e / sqrt(1 - e^2): rotate the in-plane bounds by it
        e = settings.lin_eccentricity
        s_g = e / math.sqrt(1.0 - e * e)
        s_g = s_g / math.sqrt(1.0 + s_g * s_g)  # sin(gamma)
        acc_axes = per_axis + s_g * np.array([per_axis[1], per_axis[0], 0.0])
        # a constant LVLH acceleration a over T_c moves the relative state by Gamma(T_c) a
        # (the HCW coupling turns along-track drag into radial motion, n a_y T_c^3 / 3):
        # |B| of the ZOH model, element-wise max over the mission's mean motions
        tu = params.time_unit
        absB = np.maximum.reduce([
            np.abs(discretize(mean_motion(h), 0.0, params.t_c, time_unit=tu).B)
            for h in (settings.drag_altitude_km, params.initial_altitude_km)])
        hw = absB @ (acc_axes * tu * tu)  # m, m/min
        return _source("drag", hw[:3], hw[3:] / tu, accel=float(np.max(acc_axes)),
                       note=f"{params.atmosphere} at {settings.drag_altitude_km:g} km, "
                            "co-rotating air, per LVLH axis through Gamma(T_c)",
                       details={"argument_of_latitude": best_u, "da": best_da,
                                "da_lvlh_max": per_axis, "da_lvlh_bound": acc_axes,
                                "density": float(atm.density(1e3 * settings.drag_altitude_km))})
    return _from_accel("drag", best, params.t_c,
                       note=f"{params.atmosphere} at {settings.drag_altitude_km:g} km, "
                            "co-rotating air, on every axis",
                       details={"argument_of_latitude": best_u, "da": best_da,
                                "da_lvlh_max": per_axis,
                                "density": float(atm.density(1e3 * settings.drag_altitude_km))})


# ---------------------------------------------------------------------------------------------
# (d) sensors
# ---------------------------------------------------------------------------------------------
def sensor_source(params: IBSDeorbitParameters) -> DisturbanceSource:
    """Source (d): the sensor bound put into W (``w_sensor_model``) on every axis; it covers
    the simulated noise (checked by the parameters)."""
    dr, dv_min = params.w_sensor_bounds
    return _source("sensors", dr, dv_min / 60.0,
                   note=f"w_sensor_model = {params.w_sensor_model!r}: {dr:g} m, "
                        f"{dv_min:g} m/min (simulated: {params.sensor_model!r})")


# ---------------------------------------------------------------------------------------------
# (e) linearisation and mean-motion mismatch
# ---------------------------------------------------------------------------------------------
def _kepler_fg(r0: np.ndarray, v0: np.ndarray, dt: float, mu: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    rn0 = np.linalg.norm(r0, axis=1)
    vn2 = np.sum(v0 * v0, axis=1)
    a = 1.0 / (2.0 / rn0 - vn2 / mu)
    if np.any(a <= 0.0):
        raise InputError("v0", v0, "must describe elliptic orbits (negative energy)")
    sig = np.sum(r0 * v0, axis=1) / math.sqrt(mu)
    sqa = np.sqrt(a)
    M = math.sqrt(mu) * dt / a**1.5  # mean anomaly advanced
    E = M.copy()  # dE: Kepler's equation in difference form, Newton
    for _ in range(50):
        f = E - (1.0 - rn0 / a) * np.sin(E) + sig / sqa * (1.0 - np.cos(E)) - M
        fp = 1.0 - (1.0 - rn0 / a) * np.cos(E) + sig / sqa * np.sin(E)
        step = f / fp
        E -= step
        if np.max(np.abs(step)) < 1e-15:
            break
    cE, sE = np.cos(E), np.sin(E)
    f_l = 1.0 - a / rn0 * (1.0 - cE)
    g_l = dt - a**1.5 / math.sqrt(mu) * (E - sE)
    r1 = f_l[:, None] * r0 + g_l[:, None] * v0
    rn1 = np.linalg.norm(r1, axis=1)
    fd = -np.sqrt(mu * a) / (rn1 * rn0) * sE
    gd = 1.0 - a / rn1 * (1.0 - cE)
    v1 = fd[:, None] * r0 + gd[:, None] * v0
    return r1, v1


def kepler_propagate(r0: ArrayLike, v0: ArrayLike, dt: float, mu: float = MU_EARTH
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Two-body propagation over ``dt`` [s] by Lagrange f and g with the eccentric-anomaly step.

    ``r0``, ``v0`` (3,) or (k, 3) [m, m/s], elliptic orbits. Kepler's equation is solved in the
    difference form ``M = dE - (1 - r0/a) sin dE + sigma0/sqrt(a) (1 - cos dE)`` by Newton.
    """
    r0 = require_finite("r0", r0)
    v0 = require_finite("v0", v0)
    dt = float(require_finite("dt", dt))
    one = r0.ndim == 1
    r1, v1 = _kepler_fg(np.atleast_2d(r0), np.atleast_2d(v0), dt, mu)
    return (r1[0], v1[0]) if one else (r1, v1)


def _lvlh(r: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows (k, 3, 3) of the paper LVLH unit vectors in ECI and the rate |h|/r^2 (k,)."""
    h = np.cross(r, v)
    xh = r / np.linalg.norm(r, axis=1)[:, None]
    zh = h / np.linalg.norm(h, axis=1)[:, None]
    yh = np.cross(zh, xh)
    return np.stack([xh, yh, zh], axis=1), np.linalg.norm(h, axis=1) / np.sum(r * r, axis=1)


def _rel_state(r_c: np.ndarray, v_c: np.ndarray, r_t: np.ndarray, v_t: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    R, w = _lvlh(r_c, v_c)
    rho = np.einsum("kij,kj->ki", R, r_t - r_c)
    omega = np.zeros_like(rho)
    omega[:, 2] = w
    rho_dot = np.einsum("kij,kj->ki", R, v_t - v_c) - np.cross(omega, rho)
    return rho, rho_dot


def _state_samples(design: IBSDesign, n_random: int, seed: int) -> np.ndarray:
    """Vertices of X (9 positions x 8 velocity corners), the origin and random points of X."""
    p = design.params
    pos = octagon_vertices(p)
    vel = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T * p.v_max_m_per_min
    verts = np.array([np.concatenate([a, b]) for a in pos for b in vel])
    samples = [np.zeros((1, 6)), verts]
    rng = np.random.default_rng(seed)
    lo = np.concatenate([pos.min(axis=0), -np.full(3, p.v_max_m_per_min)])
    hi = np.concatenate([pos.max(axis=0), np.full(3, p.v_max_m_per_min)])
    got = 0
    while got < n_random:
        cand = rng.uniform(lo, hi, size=(4 * n_random, 6))
        cand = cand[design.X.contains(cand)][: n_random - got]
        samples.append(cand)
        got += cand.shape[0]
    return np.vstack(samples)


def linearization_source(design: IBSDesign, settings: DisturbanceSettings,
                         states: ArrayLike | None = None) -> DisturbanceSource:
    """Source (e): two-body truth vs HCW (c = 0) with the tuning's n, truth 0-100 km lower.

    ``states`` (k, 6) relative states x0 (m, m/min) to propagate; default: the vertices of X,
    the origin and ``settings.lin_random_states`` random states of X.
    """
    p = design.params
    tu = p.time_unit
    if states is None:
        x0 = _state_samples(design, settings.lin_random_states, settings.seed)
    else:
        x0 = np.atleast_2d(require_finite("states", states))
        if x0.shape[1] != 6:
            raise InputError("states", x0, "must have shape (k, 6)")
    n_model = mean_motion(design.altitude_km)
    A_lin = discretize(n_model, 0.0, p.t_c, time_unit=tu).A
    x1_lin = x0 @ A_lin.T
    e = settings.lin_eccentricity
    nus = np.linspace(0.0, 2.0 * math.pi, settings.lin_anomalies, endpoint=False)
    worst = np.zeros(6)
    worst_case: dict = {}
    for h_true in (design.altitude_km, design.altitude_km - settings.lin_model_offset_km):
        a = R_EARTH + 1e3 * h_true
        pp = a * (1.0 - e * e)
        for nu in nus:
            rn = pp / (1.0 + e * math.cos(nu))
            r_c = rn * np.array([math.cos(nu), math.sin(nu), 0.0])
            v_c = math.sqrt(MU_EARTH / pp) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])
            k = x0.shape[0]
            R, w = _lvlh(r_c[None, :], v_c[None, :])
            rho = p.r_ref[None, :] - x0[:, :3]  # target at r_ref - x (metres)
            rho_dot = -x0[:, 3:] / tu  # m/s
            omega = np.array([0.0, 0.0, w[0]])
            r_t = r_c + rho @ R[0]
            v_t = v_c + (rho_dot + np.cross(omega, rho)) @ R[0]
            rc1, vc1 = kepler_propagate(np.tile(r_c, (k, 1)), np.tile(v_c, (k, 1)), p.t_c)
            rt1, vt1 = kepler_propagate(r_t, v_t, p.t_c)
            rho1, rho_dot1 = _rel_state(rc1, vc1, rt1, vt1)
            x1 = np.hstack([p.r_ref[None, :] - rho1, -rho_dot1 * tu])
            err = np.abs(x1 - x1_lin)
            m = err.max(axis=0)
            if np.any(m > worst):
                worst = np.maximum(worst, m)
                worst_case = {"h_true_km": h_true, "nu": float(nu)}
    return _source("linearization", worst[:3], worst[3:] / tu,
                   note=f"Kepler (e = {e:g}) vs HCW with n({design.altitude_km:g} km), truth at "
                        f"{design.altitude_km:g} and "
                        f"{design.altitude_km - settings.lin_model_offset_km:g} km",
                   details={"n_model": n_model, "samples": int(x0.shape[0]), **worst_case})


# ---------------------------------------------------------------------------------------------
# (f) beam noise
# ---------------------------------------------------------------------------------------------
def beam_noise_source(params: IBSDeorbitParameters, m_c: float | None = None,
                      model: DiscreteModel | None = None) -> DisturbanceSource:
    """Source (f): +-``beam_noise_fraction`` of F_ITT, along the beam axis (y).

    With the design's ``model`` the box is the model's exact response to the held
    acceleration, ``|Gamma(T_c) e_y| a``, which also has radial components (Coriolis,
    ``~ n T_c`` of the along-track ones: measured on the truth, issue 10); without it the
    paper's ``a T_c^2 / 2``, ``a T_c`` on y only.
    """
    m_c = params.m_c0 if m_c is None else require_positive("m_c", m_c)
    df = params.beam_noise_fraction * params.f_itt
    a_ch, a_tg = df / m_c, df / params.m_t
    a = {"chaser": a_ch, "target": a_tg, "both": a_ch + a_tg}[params.beam_noise_on]
    note = f"beam_noise_on = {params.beam_noise_on!r}: {params.beam_noise_fraction:g} F_ITT along y"
    details = {"accel_chaser_ict": a_ch, "accel_target": a_tg}
    if model is None:
        return _from_accel("beam_noise", [0.0, a, 0.0], params.t_c, note=note, details=details)
    tu = model.time_unit
    hw = np.abs(model.B[:, 1]) * a * tu**2  # model units: m, m/min (B in min, a in m/min^2)
    return _source("beam_noise", hw[:3], hw[3:] / tu, accel=a, note=note + ", |Gamma e_y| a",
                   details=details)


# ---------------------------------------------------------------------------------------------
# (g) beam-gradient model mismatch
# ---------------------------------------------------------------------------------------------
def gradient_mismatch_source(design: IBSDesign) -> DisturbanceSource:
    """Source (g): ``max |(A_0 - A) x + (B_0 - B) u|`` over X and U, per component."""
    p = design.params
    m = design.model
    A0 = discretize(m.n / m.time_unit, 0.0, p.t_c, time_unit=m.time_unit)
    dA, dB = A0.A - m.A, A0.B - m.B
    hw = np.zeros(6)
    for i in range(6):
        if np.any(dA[i] != 0.0) or np.any(dB[i] != 0.0):
            # max over X x U of |dA_i x + dB_i u| = max over the sign of h_X + h_U
            hw[i] = max(design.X.support(s * dA[i])[0] + design.U.support(s * dB[i])[0]
                        for s in (1.0, -1.0))
    return _source("gradient_mismatch", hw[:3], hw[3:] / m.time_unit,
                   note=f"controller gradient {design.gradient.model}/{design.gradient.structure}"
                        " vs none (full impact inside X)",
                   details={"gradient_diag": design.gradient.diag})


# ---------------------------------------------------------------------------------------------
# W
# ---------------------------------------------------------------------------------------------
def disturbance_set(params: IBSDeorbitParameters | None = None,
                    settings: DisturbanceSettings | None = None,
                    design: IBSDesign | None = None,
                    include: Iterable[str] | None = None) -> DisturbanceSet:
    """All sources of Sec. 4.4 and W = their Minkowski sum (a box, metre-minute units).

    ``design`` defaults to :func:`~.design.build_design` of ``params`` (initial tuning);
    ``include`` the names summed into W (default: all of :data:`SOURCE_NAMES`).
    """
    if design is None:
        design = build_design(params)
    elif params is not None and params is not design.params:
        raise InputError("params", params, "must be the design's parameters (or None)")
    params = design.params
    if settings is None:  # the scenario's choice of the drag bound (w_drag_axes)
        settings = DisturbanceSettings(drag_per_axis=params.w_drag_axes == "lvlh")
    names = tuple(SOURCE_NAMES if include is None else include)
    for name in names:
        if name not in SOURCE_NAMES:
            raise InputError("include", name, f"must be among {', '.join(SOURCE_NAMES)}")
    fil, fb, nf = filter_source(design, settings.filter_grid)
    sources = (
        fil,
        j2_source(params, settings),
        drag_source(params, settings),
        sensor_source(params),
        linearization_source(design, settings),
        beam_noise_source(params, design.m_c, design.model),
        gradient_mismatch_source(design),
    )
    tu = params.time_unit
    contributions = {s.name: s.half_widths(tu) for s in sources}
    nav = None
    if params.navigation == "kalman":
        nav, contributions = _kalman_contributions(design, sources, contributions, fb.dx_max)
    elif params.w_raw_sensor_term == "difference":  # raw sample fed: w_hat = w + v+ - A v
        h_v = contributions["sensors"]
        contributions["sensors"] = h_v + np.abs(design.model.A) @ h_v
    hw = np.zeros(6)
    for name in names:
        hw += contributions[name]  # Minkowski sum of centred boxes: summed half-widths
    return DisturbanceSet(sources=sources, included=names, W=Box.symmetric(hw), time_unit=tu,
                          design=design, filter_bound=fb, no_fire=nf,
                          no_fire_s=no_fire_on_time(params, nf),
                          thruster_on_times_s=thruster_on_times(params,
                                                                no_fire_on_time(params, nf)),
                          contributions=contributions,
                          navigation=nav)


def navigation_filter(design: IBSDesign, process_half_widths: ArrayLike
                      ) -> tuple[np.ndarray, ErrorBound]:
    """Steady-state Kalman gain of the navigation filter and its guaranteed error bound.

    Model: the design's ``(A, B)`` (metre-minute units), ``C = I`` (lidar position and
    velocity). ``Q``: uniform on the process half-widths times ``navigation_q_scale``;
    ``R``: uniform on the simulated sensor bounds (floored at 1e-6 m, m/min for perfect
    sensors). The bound uses the unscaled process half-widths (the guarantee does not depend
    on the tuning) and the initial error of an estimate set from the first measurement.
    """
    p = design.params
    hw = require_finite("process_half_widths", process_half_widths)
    dr, dv = p.sensor_bounds
    hv = np.array([dr] * 3 + [dv] * 3)
    A = design.model.A
    # out-of-plane channel (z, v_z; decoupled from the in-plane one in the HCW model) may
    # have its own scale, navigation_q_scale_z (0: the in-plane one)
    q_z = p.navigation_q_scale_z or p.navigation_q_scale
    scale = np.array([p.navigation_q_scale] * 2 + [q_z] + [p.navigation_q_scale] * 2 + [q_z])
    L, _ = steady_state_gain(A, np.eye(6), uniform_covariance(hw * scale),
                             uniform_covariance(np.maximum(hv, 1e-6)))
    return L, estimation_error_bound(A, np.eye(6), L, hw, hv)


def _kalman_contributions(design: IBSDesign, sources: Sequence[DisturbanceSource],
                          raw: dict[str, np.ndarray], dx_fil: np.ndarray
                          ) -> tuple[ErrorBound, dict]:
    """W's sources through the filter. The filter's time update uses the command actually
    applied (a skipped pulse is a known zero input), so its process noise holds only the fired
    pulse's mismatch ``dx_fil`` of source (a); the skipped-pulse error enters ``w_hat``
    directly (``B (u_applied - u)``), exclusive per component with a fired pulse."""
    hw_proc = sum((raw[s.name] for s in sources if s.name not in ("sensors", "filter")),
                  np.zeros(6)) + dx_fil
    L, eb = navigation_filter(design, hw_proc)
    absL = np.abs(L)
    out = {}
    for s in sources:
        if s.name == "sensors":
            out[s.name] = np.abs(L @ design.model.A) @ eb.e_sup + absL @ eb.h_v
        elif s.name == "filter":  # skipped: B u directly; fired: its mismatch through L
            skip = np.asarray(s.details["skipped_pulse"], float)
            out[s.name] = np.maximum(skip, absL @ dx_fil)
            if s.details.get("pulse_modulation") == "sigma-delta":  # + B acc (source (a))
                out[s.name] = out[s.name] + skip
        else:
            out[s.name] = absL @ raw[s.name]
    return eb, out


def disturbance_table(dset: DisturbanceSet | None = None, **kwargs
                      ) -> list[tuple[str, float, float, float | None, float | None]]:
    """Rows ``(source, dr_max [m], dv_max [m/s], paper dr [m], paper dv [m/s])`` plus W.

    ``dset`` defaults to :func:`disturbance_set` ``(**kwargs)``. The last row is the total
    (W, the included sources), with no paper value.
    """
    dset = disturbance_set(**kwargs) if dset is None else dset
    rows: list[tuple[str, float, float, float | None, float | None]] = []
    for s in dset.sources:
        pr, pv = s.paper
        rows.append((s.label, s.dr_max, s.dv_max, pr, pv))
    hw = dset.half_widths
    rows.append(("W (sum of included)", float(np.max(hw[:3])),
                 float(np.max(hw[3:])) / dset.time_unit, None, None))
    return rows


def format_disturbance_table(rows: Sequence[tuple[str, float, float, float | None, float | None]]
                             ) -> str:
    """Plain-text table of :func:`disturbance_table` rows (with the ratio to the paper)."""

    def num(v: float | None) -> str:
        return "-" if v is None else f"{v:.3g}"

    def ratio(a: float, b: float | None) -> str:
        return "-" if b is None or b == 0 else f"{a / b:.2g}"

    head = ("source", "dr_max [m]", "dv_max [m/s]", "paper dr", "paper dv", "dr/pap", "dv/pap")
    body = [(r[0], num(r[1]), num(r[2]), num(r[3]), num(r[4]), ratio(r[1], r[3]),
             ratio(r[2], r[4])) for r in rows]
    widths = [max(len(str(line[i])) for line in (head, *body)) for i in range(len(head))]
    fmt = "  ".join([f"{{:<{widths[0]}}}"] + [f"{{:>{w}}}" for w in widths[1:]])
    lines = [fmt.format(*head), "  ".join("-" * w for w in widths)]
    lines += [fmt.format(*line) for line in body]
    return "\n".join(lines)
