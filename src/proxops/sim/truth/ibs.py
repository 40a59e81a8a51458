"""Truth plant of the Ion Beam Shepherd: chaser and target translation, target attitude and
chaser mass, propagated together by a compiled DOP853 (IBS paper Sec. 2); a
:class:`~proxops.sim.truth.base.TruthPlant`.

State ``y`` (20 entries, SI units, ECI unless named):

====== ===========================================================
0:3    chaser position r_C
3:6    chaser velocity v_C
6:9    target position r_T
9:12   target velocity v_T
12:16  target attitude quaternion q_I^B (scalar first)
16:19  target angular velocity omega_T^B (body axes)
19     chaser mass m_C
====== ===========================================================

Forces: two-body gravity, J2 (eq. 8), drag with a co-rotating atmosphere (eqs. 5-7, the
target's frontal area following its attitude), the ion-beam force and torque on the target
(eqs. 3, 26-27, evaluated by the exact ray/cylinder kernel at every right-hand-side call, the
beam pointing along -y of CLVLH from the vertex at [0, -d_V, 0]; the kernel tests the outer ring
of rays first and skips the ray loop when the impact is full), and the chaser's thrust.

Inputs held constant over one call of :meth:`IbsTruth.propagate` (a control interval or a
piece of it between on-off switching instants):

* ``thrust_clvlh`` [N]: total thrust on the chaser in its own LVLH frame (ITT, ICT and cold
  gas), divided by the current mass inside the right-hand side;
* ``mass_flow`` [kg/s]: the propellant consumption of those thrusters (paper eq. 15);
* ``beam_scale``: multiplies the beam force and torque (the +-5% beam noise of Sec. 2.4);
* ``beam``: "kernel" (computed from the geometry), "given" (``beam_force_clvlh`` and
  ``beam_torque_body`` held constant) or "off".

Target centre of mass (``IbsTruthParameters.com_offset``, body axes, issue 10): the paper
assumes it at the cylinder's centre and estimates a real offset of up to ~2 m (Sec. 5). With
an offset ``d`` the kernel's torque about the centre becomes ``M_C + F x d`` (the torque about
the COM, which drives the attitude), while the force, the geometry (the translational state is
the cylinder's centre) and the inertia (the uniform cylinder's, about its axes) are unchanged:
the centre's motion about the COM (``omega x d``, 7 mm/s at 0.2 deg/s and 2 m) and the
inertia's shift are left out.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from types import MappingProxyType

import numba as nb
import numpy as np

from proxops.astro.atmosphere import AtmosphereModel, density_table, get_atmosphere
from proxops.astro.attitude import cylinder_inertia, euler_rate_into, quat_rate_into
from proxops.astro.constants import J2_EARTH, MU_EARTH, OMEGA_EARTH, R_EARTH
from proxops.astro.drag import air_relative_velocity_xyz, cylinder_frontal_area_xyz, drag_factor
from proxops.astro.frames import lvlh_dcm_into, lvlh_dcm_nb
from proxops.astro.gravity import accel_j2_xyz
from proxops.astro.rotations import (
    dcm_from_quat,
    dcm_from_quat_into,
    mat3_mat3t,
    mat3_mat3t_into,
    mat3_vec,
    mat3_vec_xyz,
    mat3t_vec_xyz,
)
from proxops.ibs.kernels import force_torque_exact_hull, force_torque_exact_hull_xyz
from proxops.numerics.integrators import TABLEAU, specialize
from proxops.sim.truth.base import TruthPlant, TruthPropagationError
from proxops.validation import InputError, require_choice, require_positive, require_shape

__all__ = [
    "IbsTruth",
    "IbsTruthParameters",
    "TruthInputs",
    "input_vector",
    "interval_pieces",
    "pack_state",
    "propagate_interval_reference",
    "relative_state_clvlh",
    "unpack_state",
]

# indices into the parameter vector
(_MU, _J2, _RE, _WE, _MT, _CDC, _AC, _CDT, _RC, _HC, _IXX, _IYY, _IZZ, _DV, _J2ON,
 _DRAGON, _COMX, _COMY, _COMZ) = range(19)
_NPHYS = 19
# indices into the input vector
_FX, _FY, _FZ, _MDOT, _BMODE, _BSCALE = range(6)
_FB = 6  # 6:9 given beam force (CLVLH)
_MB = 9  # 9:12 given beam torque (body)
_NIN = 12
_BEAM_MODES = {"off": 0.0, "kernel": 1.0, "given": 2.0}


@nb.njit(cache=True)
def _frames(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(R_eci_to_clvlh, r_ocyl_clvlh, R_body_to_eci, R_clvlh_to_body)`` (paper eq. 23)."""
    R_ic = lvlh_dcm_nb(y[0:3], y[3:6])
    r_ocyl = mat3_vec(R_ic, y[6:9] - y[0:3])
    R_ib = dcm_from_quat(y[12:16])  # body -> ECI
    R_cb = mat3_mat3t(R_ib.T, R_ic)  # CLVLH -> ECI -> body: R_ib^T R_ic^T
    return R_ic, r_ocyl, R_ib, R_cb


@nb.njit(cache=True)
def _frames_buffer(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_frames` as views of one (10, 3) buffer (rows 0:3 ``R_eci_to_clvlh``, 3:6
    ``R_body_to_eci``, 6:9 ``R_clvlh_to_body``, 9 ``r_ocyl``): the same products through the
    core's ``*_into`` forms, one allocation instead of five per right-hand side."""
    buf = np.empty((10, 3))
    R_ic, R_ib, R_cb = buf[0:3], buf[3:6], buf[6:9]
    lvlh_dcm_into(R_ic, y[0:3], y[3:6])
    buf[9, 0], buf[9, 1], buf[9, 2] = mat3_vec_xyz(R_ic, y[6] - y[0], y[7] - y[1], y[8] - y[2])
    dcm_from_quat_into(R_ib, y[12:16])  # body -> ECI
    mat3_mat3t_into(R_cb, R_ib.T, R_ic)  # CLVLH -> ECI -> body: R_ib^T R_ic^T
    return R_ic, buf[9], R_ib, R_cb


@nb.njit(cache=True)
def beam_geometry(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(R_eci_to_clvlh, r_ocyl_clvlh, R_clvlh_to_body)`` from the truth state (paper eq. 23)."""
    R_ic, r_ocyl, _, R_cb = _frames(y)
    return R_ic, r_ocyl, R_cb


@nb.njit(cache=True)
def relative_state_clvlh(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Target position and velocity relative to the chaser in CLVLH, ``(r_T^C, v_T^C)``.

    ``v_T^C = R (v_T - v_C) - omega x r_T^C`` with the chaser LVLH angular velocity
    ``omega = [0, 0, |h|/r^2]`` (the Keplerian rate; the out-of-plane rate from perturbations,
    ~1e-9 rad/s here, is left out as the on-board estimator would).
    """
    R_ic = lvlh_dcm_nb(y[0:3], y[3:6])
    rho = R_ic @ (y[6:9] - y[0:3])
    r = y[0:3]
    v = y[3:6]
    h0 = r[1] * v[2] - r[2] * v[1]
    h1 = r[2] * v[0] - r[0] * v[2]
    h2 = r[0] * v[1] - r[1] * v[0]
    wz = np.sqrt(h0 * h0 + h1 * h1 + h2 * h2) / (r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    vel = R_ic @ (y[9:12] - y[3:6])
    vel[0] += wz * rho[1]
    vel[1] -= wz * rho[0]
    return rho, vel


@nb.njit(cache=True)
def com_torque(m_centre: np.ndarray, f_body: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Beam torque about the target's COM at ``d`` from the cylinder's centre (body axes).

    Every ray's force acts at its impact point ``r_i``, so about ``P = C + d``:
    ``M_P = sum (r_i - C - d) x f_i = M_C - d x F = M_C + F x d``.
    """
    out = np.empty(3)
    out[0], out[1], out[2] = com_torque_xyz(m_centre[0], m_centre[1], m_centre[2],
                                            f_body[0], f_body[1], f_body[2], d)
    return out


@nb.njit(cache=True)
def com_torque_xyz(mx: float, my: float, mz: float, fx: float, fy: float, fz: float,
                   d: np.ndarray) -> tuple[float, float, float]:
    """:func:`com_torque` of ``M_C = (mx, my, mz)`` and ``F = (fx, fy, fz)`` as three floats."""
    return mx + fy * d[2] - fz * d[1], my + fz * d[0] - fx * d[2], mz + fx * d[1] - fy * d[0]


@nb.njit(cache=True)
def ibs_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """Right-hand side of the IBS truth model (paper eqs. 1-3, 5-10, 15).

    The accelerations are summed in scalars (the components' helpers ``*_xyz`` and
    ``*_into``), so that an evaluation allocates only its result, the frames and the beam
    kernel's force and torque: the arithmetic of the array form (kept in
    ``tests/test_ibs_truth_rhs.py``) in the same order, bit for bit, at about half its cost.
    """
    phys, inp, dirs, weights, hull, f_full, h_nodes, log_rho = args
    mu = phys[_MU]
    m_c = y[19]
    m_t = phys[_MT]

    # two-body gravity (eq. 1): -mu / |r|^3 r
    rc_n = np.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    rt_n = np.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2)
    k_c = -mu / (rc_n**3)
    k_t = -mu / (rt_n**3)
    acx, acy, acz = k_c * y[0], k_c * y[1], k_c * y[2]
    atx, aty, atz = k_t * y[6], k_t * y[7], k_t * y[8]
    if phys[_J2ON] != 0.0:  # eq. (8)
        jx, jy, jz = accel_j2_xyz(y[0], y[1], y[2], mu, phys[_J2], phys[_RE])
        acx, acy, acz = acx + jx, acy + jy, acz + jz
        jx, jy, jz = accel_j2_xyz(y[6], y[7], y[8], mu, phys[_J2], phys[_RE])
        atx, aty, atz = atx + jx, aty + jy, atz + jz

    R_ic, r_ocyl, R_ib, R_cb = _frames_buffer(y)  # paper eq. (23)
    if phys[_DRAGON] != 0.0:  # eqs. (5)-(7), the air co-rotating: v_r = v - omega_E z x r
        w_e = phys[_WE]
        vx, vy, vz = air_relative_velocity_xyz(y[0], y[1], y[3], y[4], y[5], w_e)
        rho_c = density_table(rc_n - phys[_RE], h_nodes, log_rho)
        k = drag_factor(rho_c, vx, vy, vz, phys[_AC], m_c, phys[_CDC])
        acx, acy, acz = acx + k * vx, acy + k * vy, acz + k * vz
        vx, vy, vz = air_relative_velocity_xyz(y[6], y[7], y[9], y[10], y[11], w_e)
        rho_t = density_table(rt_n - phys[_RE], h_nodes, log_rho)
        bx, by, bz = mat3t_vec_xyz(R_ib, vx, vy, vz)  # the flow in body axes
        area_t = cylinder_frontal_area_xyz(bx, by, bz, phys[_RC], phys[_HC])
        k = drag_factor(rho_t, vx, vy, vz, area_t, m_t, phys[_CDT])
        atx, aty, atz = atx + k * vx, aty + k * vy, atz + k * vz

    # chaser thrust, given in CLVLH, over the current mass
    fx, fy, fz = mat3t_vec_xyz(R_ic, inp[_FX], inp[_FY], inp[_FZ])
    acx, acy, acz = acx + fx / m_c, acy + fy / m_c, acz + fz / m_c

    mx = my = mz = 0.0  # beam torque on the target (body)
    mode = inp[_BMODE]
    if mode != 0.0:
        if mode == 1.0:
            bx, by, bz, mx, my, mz = force_torque_exact_hull_xyz(
                r_ocyl, R_cb, phys[_DV], phys[_RC], phys[_HC], dirs, weights, hull, f_full)
        else:
            bx, by, bz = inp[_FB], inp[_FB + 1], inp[_FB + 2]
            mx, my, mz = inp[_MB], inp[_MB + 1], inp[_MB + 2]
        s = inp[_BSCALE]
        g = s / m_t
        fx, fy, fz = mat3t_vec_xyz(R_ic, bx, by, bz)
        atx, aty, atz = atx + fx * g, aty + fy * g, atz + fz * g  # paper eq. (3)
        if mode == 1.0:  # kernel torque is about the centre: M_COM = M_C + F x d (body)
            px, py, pz = mat3_vec_xyz(R_cb, bx, by, bz)
            mx, my, mz = com_torque_xyz(mx, my, mz, px, py, pz, phys[_COMX:_COMZ + 1])
        mx, my, mz = s * mx, s * my, s * mz

    dy = np.empty(20)
    dy[0], dy[1], dy[2] = y[3], y[4], y[5]
    dy[3], dy[4], dy[5] = acx, acy, acz
    dy[6], dy[7], dy[8] = y[9], y[10], y[11]
    dy[9], dy[10], dy[11] = atx, aty, atz
    quat_rate_into(dy[12:16], y[12:16], y[16:19])  # eq. (9)
    euler_rate_into(dy[16:19], y[16:19], phys[_IXX:_IZZ + 1], mx, my, mz)  # eq. (10)
    dy[19] = -inp[_MDOT]
    return dy


propagate_ibs = specialize(ibs_rhs, "dop853_ibs_truth")
"""The cached DOP853 of the IBS truth (its own cache index; see :mod:`~.integrators`)."""

_MIN_PIECE_S = 1e-6  # shortest integration piece between switching instants [s]


def interval_pieces(t_c: float, pulses: np.ndarray) -> list[float]:
    """Cut instants ``[0, ..., t_c]`` of one control interval at the pulses' edges.

    ``pulses`` is ``(k, 4)``: ``(axis, t_on, t_off, thrust)`` per pulse. No piece is shorter
    than 1 us (the truth integrator cannot step it: MC case 2); two edges that close are
    merged, the thrust then errs by < 1 us of one pulse.
    """
    cuts = [0.0]
    for pt in sorted({t_c, *[float(v) for pl in pulses for v in pl[1:3]]}):
        if pt - cuts[-1] >= _MIN_PIECE_S:
            cuts.append(pt)
        elif pt == t_c:
            cuts[-1] = t_c
    return cuts


@nb.njit(cache=True)
def _interval_cuts(t_c: float, pulses: np.ndarray) -> np.ndarray:
    """:func:`interval_pieces`, compiled: the distinct instants {t_c, edges} sorted, then the
    same 1-us merge rule."""
    k = pulses.shape[0]
    pts = np.empty(1 + 2 * k)
    pts[0] = t_c
    for i in range(k):
        pts[1 + 2 * i] = pulses[i, 1]
        pts[2 + 2 * i] = pulses[i, 2]
    pts = np.sort(pts)
    cuts = np.empty(pts.shape[0] + 1)
    cuts[0] = 0.0
    n = 1
    for i in range(pts.shape[0]):
        pt = pts[i]
        if i > 0 and pt == pts[i - 1]:  # a set: exact duplicates once
            continue
        if pt - cuts[n - 1] >= _MIN_PIECE_S:
            cuts[n] = pt
            n += 1
        elif pt == t_c:
            cuts[n - 1] = t_c
    return cuts[:n]


@nb.njit(cache=True)
def _propagate_interval(t0, y0, t_c, thrust_y, mdot_base, pulses, mdot_pulse, beam_scale,
                        phys, dirs, weights, hull, f_full, h_nodes, log_rho, rtol, atol,
                        h_init, tableau):
    """One control interval, piece by piece between the pulses' switching instants (the loop
    of :meth:`IbsTruth.propagate_interval`, compiled). Returns ``(y, h_next, n_rhs, status,
    t_a, t_b)`` with the failed piece ``[t_a, t_b]`` when ``status != 0``."""
    cuts = _interval_cuts(t_c, pulses)
    y = y0.copy()
    h = h_init
    nfev = 0
    inp = np.zeros(_NIN)
    inp[_BMODE] = 1.0  # the beam from the kernel
    inp[_BSCALE] = beam_scale
    q = np.empty(4)
    for i in range(cuts.shape[0] - 1):
        a = cuts[i]
        b = cuts[i + 1]
        if b - a <= 0.0:
            continue
        mid = 0.5 * (a + b)
        inp[_FX] = 0.0
        inp[_FY] = thrust_y
        inp[_FZ] = 0.0
        mdot = mdot_base
        for k in range(pulses.shape[0]):
            if pulses[k, 1] <= mid <= pulses[k, 2]:
                inp[_FX + int(pulses[k, 0])] += pulses[k, 3]
                mdot += mdot_pulse
        inp[_MDOT] = mdot
        args = (phys, inp, dirs, weights, hull, f_full, h_nodes, log_rho)
        y1, h1, n1, status = propagate_ibs(t0 + a, y, t0 + b, args, rtol, atol, h, np.inf,
                                           tableau)
        nfev += n1
        if status != 0:
            return y, h, nfev, status, t0 + a, t0 + b
        h = h1
        # renormalise the quaternion (np.dot: the same BLAS sum as IbsTruth.propagate_vector)
        q[:] = y1[12:16]
        y1[12:16] = q / math.sqrt(np.dot(q, q))
        y = y1
    return y, h, nfev, 0, 0.0, 0.0


@dataclass(frozen=True)
class IbsTruthParameters:
    """Physical parameters of the truth plant (defaults: IBS paper Tables 6-7)."""

    target_mass: float = 9000.0
    target_radius: float = 2.0
    target_height: float = 12.0
    target_cd: float = 2.2
    chaser_area: float = 4.0
    chaser_cd: float = 2.2
    vertex_offset: float = 1.0
    mu: float = MU_EARTH
    j2: float = J2_EARTH
    r_earth: float = R_EARTH
    omega_earth: float = OMEGA_EARTH
    use_j2: bool = True
    use_drag: bool = True
    atmosphere: str = "us76"
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("target_mass", "target_radius", "target_height", "target_cd",
                     "chaser_area", "chaser_cd", "vertex_offset", "mu", "r_earth"):
            require_positive(name, getattr(self, name))
        d = require_shape("com_offset", self.com_offset, (3,))
        if (math.hypot(d[0], d[1]) >= self.target_radius
                or abs(d[2]) >= 0.5 * self.target_height):
            raise InputError("com_offset", d.tolist(), "must lie inside the target cylinder "
                             "(|(d_x, d_y)| < target_radius, |d_z| < target_height / 2)")

    def vector(self) -> np.ndarray:
        inertia = cylinder_inertia(self.target_mass, self.target_radius, self.target_height)
        p = np.zeros(_NPHYS)
        p[_MU], p[_J2], p[_RE], p[_WE] = self.mu, self.j2, self.r_earth, self.omega_earth
        p[_MT], p[_CDC], p[_AC], p[_CDT] = (self.target_mass, self.chaser_cd, self.chaser_area,
                                            self.target_cd)
        p[_RC], p[_HC] = self.target_radius, self.target_height
        p[_IXX:_IZZ + 1] = inertia
        p[_DV] = self.vertex_offset
        p[_J2ON] = 1.0 if self.use_j2 else 0.0
        p[_DRAGON] = 1.0 if self.use_drag else 0.0
        p[_COMX:_COMZ + 1] = self.com_offset
        return p


@dataclass
class TruthInputs:
    """Inputs held constant over one propagation call (see the module docstring)."""

    thrust_clvlh: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mass_flow: float = 0.0
    beam: str = "kernel"
    beam_scale: float = 1.0
    beam_force_clvlh: np.ndarray = field(default_factory=lambda: np.zeros(3))
    beam_torque_body: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def vector(self) -> np.ndarray:
        v = np.zeros(_NIN)
        v[_FX:_FZ + 1] = require_shape("thrust_clvlh", self.thrust_clvlh, (3,))
        mdot = float(self.mass_flow)
        if not (np.isfinite(mdot) and mdot >= 0.0):
            raise InputError("mass_flow", mdot, "must be finite and >= 0")
        v[_MDOT] = mdot
        v[_BMODE] = _BEAM_MODES[require_choice("beam", self.beam, tuple(_BEAM_MODES))]
        scale = float(self.beam_scale)
        if not (np.isfinite(scale) and scale >= 0.0):
            raise InputError("beam_scale", scale, "must be finite and >= 0")
        v[_BSCALE] = scale
        v[_FB:_FB + 3] = require_shape("beam_force_clvlh", self.beam_force_clvlh, (3,))
        v[_MB:_MB + 3] = require_shape("beam_torque_body", self.beam_torque_body, (3,))
        return v


def input_vector(thrust_clvlh: np.ndarray, mass_flow: float, beam_scale: float = 1.0,
                 beam: str = "kernel") -> np.ndarray:
    """Unchecked input vector for :meth:`IbsTruth.propagate_vector` (the closed loop's fast
    path; :class:`TruthInputs` is the validated form)."""
    v = np.zeros(_NIN)
    v[_FX:_FZ + 1] = thrust_clvlh
    v[_MDOT] = mass_flow
    v[_BMODE] = _BEAM_MODES[beam]
    v[_BSCALE] = beam_scale
    return v


def pack_state(r_c, v_c, r_t, v_t, q, w, m_c) -> np.ndarray:
    """Stack the truth state (validated: finite, unit quaternion, positive mass)."""
    y = np.empty(20)
    y[0:3] = require_shape("r_chaser", r_c, (3,))
    y[3:6] = require_shape("v_chaser", v_c, (3,))
    y[6:9] = require_shape("r_target", r_t, (3,))
    y[9:12] = require_shape("v_target", v_t, (3,))
    qq = require_shape("q_target", q, (4,))
    if abs(np.linalg.norm(qq) - 1.0) > 1e-6:
        raise InputError("q_target", qq, "must be a unit quaternion (|q| = 1 within 1e-6)")
    y[12:16] = qq
    y[16:19] = require_shape("omega_target", w, (3,))
    y[19] = require_positive("chaser_mass", m_c)
    return y


def unpack_state(y: np.ndarray) -> dict[str, np.ndarray | float]:
    """Named views of a truth state vector."""
    return {"r_chaser": y[0:3], "v_chaser": y[3:6], "r_target": y[6:9], "v_target": y[9:12],
            "q_target": y[12:16], "omega_target": y[16:19], "chaser_mass": float(y[19])}


class IbsTruth(TruthPlant):
    """The compiled truth propagator of the IBS system.

    ``grid`` is an :class:`proxops.ibs.BeamGrid` (ray directions and force weights) and
    ``atmosphere`` an :class:`AtmosphereModel` or a model name.
    """

    name = "IBS truth"
    state_layout = MappingProxyType({
        "r_chaser": slice(0, 3), "v_chaser": slice(3, 6), "r_target": slice(6, 9),
        "v_target": slice(9, 12), "q_target": slice(12, 16), "omega_target": slice(16, 19),
        "chaser_mass": 19})
    _propagator = staticmethod(propagate_ibs)

    def __init__(self, params: IbsTruthParameters, grid, atmosphere: AtmosphereModel | str | None
                 = None, rtol: float = 1e-10, attitude_tol: float = 1e-8) -> None:
        self.params = params
        self.grid = grid
        if atmosphere is None:
            atmosphere = params.atmosphere
        self.atmosphere = (get_atmosphere(atmosphere) if isinstance(atmosphere, str)
                           else atmosphere)
        h_nodes, log_rho = self.atmosphere.table()
        self._phys = params.vector()
        self._h_nodes = np.ascontiguousarray(h_nodes, dtype=np.float64)
        self._log_rho = np.ascontiguousarray(log_rho, dtype=np.float64)
        rtol = require_positive("rtol", rtol)
        att = require_positive("attitude_tol", attitude_tol)
        # Translation and mass to rtol with absolute floors of 1e-6 m, 1e-9 m/s and 1e-9 kg.
        # The attitude (quaternion, body rates) to attitude_tol (relative, and absolute on the
        # quaternion; 1e-2 attitude_tol rad/s on the rates): with the beam fully on the target
        # the force and torque do not depend on the attitude, which only sets the target's
        # drag area, while a tumbling target at tens of deg/s would otherwise dominate the
        # step-size control.
        super().__init__(
            rtol=np.array([rtol] * 12 + [max(rtol, att)] * 7 + [rtol]),
            atol=np.array([1e-6] * 3 + [1e-9] * 3 + [1e-6] * 3 + [1e-9] * 3 + [att] * 4
                          + [1e-2 * att] * 3 + [1e-9]))
        self._hull = np.ascontiguousarray(grid.hull)
        self._f_full = np.ascontiguousarray(grid.full_impact())

    def args(self, inputs: TruthInputs | np.ndarray | None = None) -> tuple:
        """Argument tuple for validated :class:`TruthInputs` or an :func:`input_vector`."""
        if inputs is None:
            inputs = TruthInputs()
        vec = inputs.vector() if isinstance(inputs, TruthInputs) else inputs
        return (self._phys, vec, self.grid.dirs, self.grid.weights, self._hull, self._f_full,
                self._h_nodes, self._log_rho)

    def beam_force_torque(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nominal beam force on the target (CLVLH) [N] and torque (body) [N m] at state ``y``,
        as the right-hand side computes them (before the beam-noise scale)."""
        _, r_ocyl, R_cb = beam_geometry(y)
        p = self._phys
        f_b, m_c = force_torque_exact_hull(r_ocyl, R_cb, p[_DV], p[_RC], p[_HC], self.grid.dirs,
                                           self.grid.weights, self._hull, self._f_full)
        return f_b, com_torque(m_c, R_cb @ f_b, p[_COMX:_COMZ + 1])

    def rhs(self, t: float, y: np.ndarray, inputs: TruthInputs) -> np.ndarray:
        """Evaluate the right-hand side (for cross-checks with other integrators)."""
        return ibs_rhs(t, np.asarray(y, float), self.args(inputs))

    def propagate(self, t0: float, y0: np.ndarray, t1: float, inputs: TruthInputs,
                  max_step: float = np.inf) -> np.ndarray:
        """State at ``t1`` from ``y0`` at ``t0`` with the inputs held constant."""
        return self.propagate_vector(t0, y0, t1, inputs.vector(), max_step)

    def propagate_vector(self, t0: float, y0: np.ndarray, t1: float, inputs: np.ndarray,
                         max_step: float = np.inf) -> np.ndarray:
        """:meth:`propagate` with an input vector from :func:`input_vector`."""
        y = self.integrate(t0, y0, t1, self.args(inputs), max_step)
        # renormalise the quaternion (the integrator preserves the norm to ~rtol only)
        q = y[12:16]
        q /= math.sqrt(float(q @ q))
        return y

    def propagate_interval(self, t0: float, y0: np.ndarray, t_c: float, thrust_y: float,
                           mass_flow: float, pulses: np.ndarray, pulse_mass_flow: float,
                           beam_scale: float = 1.0) -> np.ndarray:
        """State at ``t0 + t_c`` over one control interval of on-off pulses, the beam from the
        kernel (the closed loop's fast path, one compiled call; no input checks).

        Parameters
        ----------
        t0, y0
            Start time [s] and state.
        t_c
            Interval length [s].
        thrust_y
            Along-track thrust held over the interval (ITT - ICT) [N], CLVLH.
        mass_flow
            Mass flow held over the interval (the ion engines) [kg/s].
        pulses
            ``(k, 4)`` float array, one row ``(axis, t_on, t_off, thrust)`` per cold-gas
            pulse: CLVLH axis index (0 or 2), on and off instants from ``t0`` [s], thrust [N].
        pulse_mass_flow
            Mass flow of one firing thruster [kg/s].
        beam_scale
            Beam-noise scale of the force and torque.

        Returns
        -------
        numpy.ndarray
            The state at ``t0 + t_c``. The same result as :func:`propagate_interval_reference`
            (a loop of :meth:`propagate_vector` over :func:`interval_pieces`): the same
            integrator calls with the same inputs, bit for bit.
        """
        y, h, nfev, status, t_a, t_b = _propagate_interval(
            float(t0), y0, float(t_c), float(thrust_y), float(mass_flow), pulses,
            float(pulse_mass_flow), float(beam_scale), self._phys, self.grid.dirs,
            self.grid.weights, self._hull, self._f_full, self._h_nodes, self._log_rho,
            self.rtol, self.atol, self.h_next, TABLEAU)
        self.n_rhs += nfev
        if status != 0:
            why = "step-size underflow" if status == 1 else "non-finite state"
            raise TruthPropagationError(
                f"{self.name} propagation failed in t = [{t_a}, {t_b}] s: {why}")
        self.h_next = h
        return y


def propagate_interval_reference(truth: IbsTruth, t0: float, y0: np.ndarray, t_c: float,
                                 thrust_y: float, mass_flow: float, pulses: np.ndarray,
                                 pulse_mass_flow: float, beam_scale: float = 1.0) -> np.ndarray:
    """:meth:`IbsTruth.propagate_interval` as a Python loop of
    :meth:`IbsTruth.propagate_vector` calls (the reference of its test, and the path of a
    truth without the compiled interval, e.g. the benchmark's SciPy baseline)."""
    y = y0
    for a, b in itertools.pairwise(interval_pieces(t_c, pulses)):
        if b - a <= 0.0:
            continue
        mid = 0.5 * (a + b)
        thrust = np.array([0.0, thrust_y, 0.0])
        mdot = mass_flow
        for axis, t_on, t_off, level in pulses:
            if t_on <= mid <= t_off:
                thrust[int(axis)] += level
                mdot += pulse_mass_flow
        y = truth.propagate_vector(t0 + a, y, t0 + b, input_vector(thrust, mdot, beam_scale))
    return y
