"""Nonlinear relative-motion truth of the NRHO rendezvous (thesis Sec. 4.5.1, notes 2.3, 9.2).

Target and chaser move under the gravity of Earth and Moon in the (barycentric) synodic frame S.
Following notes 2.3 the LVLH form (2.50), which needs the frame's angular acceleration and
hence the jerk, is not integrated; instead the state (13, SI) is

    y = [r_t (3), v_t (3), dr (3), dv (3), f]       (S components, S-frame derivatives)

with the target's absolute state, the chaser-minus-target state ``dr = r_c - r_t`` (integrated
directly, with the gravity difference ``-mu_i [(r_it + dr)/|.|^3 - r_it/|r_it|^3]``, so that a
500 m offset is not lost against 4e8 m coordinates) and ``f`` the true anomaly of the Moon's
orbit about the Earth.

* ``elliptic = False``: the CRTBP (2.20): constant distance ``D`` and rate ``w``.
* ``elliptic = True``: the RTBP with elliptic primaries (2.19), ``d = a (1 - e^2)/(1 + e cos f)``,
  ``w = f' = sqrt((mu1 + mu2) a (1 - e^2))/d^2``, ``w' = -2 d' w / d``, primaries at
  ``-beta d`` and ``(1 - beta) d`` on the x axis; thesis Sec. 4.5.1: ``d`` in [363104, 405696] km,
  i.e. ``a = 384400 km``, ``e = 0.0554``; the Moon's initial true anomaly is a parameter (notes
  9.7 [AMB]). The equations gain the ``w'`` terms: ``x'' = w^2 x + w' y + 2 w y' - ...``,
  ``y'' = w^2 y - w' x - 2 w x' - ...``.

Inputs, held constant per call: the chaser's thrust acceleration in the target's LVLH frame
(``u_L``, rotated to S inside the right-hand side with the instantaneous LVLH frame, so the
thrust direction is fixed in L over a call). Impulses are velocity jumps given in L
(:meth:`NrhoTruth.apply_impulse`). Mishaps (thesis (2.66)-(2.67)) are applied by
:func:`apply_mishap` before an impulse or an acceleration reaches the truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numba as nb
import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from proxops.astro.crtbp.system import EARTH_MOON, CrtbpSystem
from proxops.numerics.integrators import specialize
from proxops.sim.truth.base import TruthPlant
from proxops.validation import InputError, require_in_range, require_shape

__all__ = ["NrhoTruth", "NrhoTruthParameters", "apply_mishap", "nrho_rhs"]

_MU1, _MU2, _A, _E, _BETA, _ELL, _JS = range(7)


@nb.njit(cache=True)
def _primaries(p, f):
    """Distance, its rate, frame rate and its derivative for the Moon's true anomaly ``f``."""
    mu = p[_MU1] + p[_MU2]
    a, e = p[_A], p[_E]
    if p[_ELL] == 0.0:
        return a, 0.0, np.sqrt(mu / a**3), 0.0
    slr = a * (1.0 - e * e)
    d = slr / (1.0 + e * np.cos(f))
    w = np.sqrt(mu * slr) / (d * d)
    dd = np.sqrt(mu / slr) * e * np.sin(f)
    return d, dd, w, -2.0 * dd * w / d


@nb.njit(cache=True)
def _lvlh_c(r2t, v2t, js=1.0):
    """Rows ``i_L, j_L, k_L`` of the RTBP LVLH frame (thesis (2.52)) in S; ``js = -1`` turns
    the axes 180 deg about ``k_L`` (``j_L = +h/|h|``, the prose's reading,
    :func:`proxops.astro.crtbp.lvlh.lvlh_frame`)."""
    rn = np.sqrt(r2t[0] ** 2 + r2t[1] ** 2 + r2t[2] ** 2)
    k = -r2t / rn
    h = np.cross(r2t, v2t)
    j = -h / np.sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2)
    i = np.cross(j, k)
    C = np.empty((3, 3))
    C[0], C[1], C[2] = js * i, js * j, k
    return C


@nb.njit(cache=True)
def nrho_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """Right-hand side of the two-spacecraft synodic truth (SI); ``args = (params, u_L)``."""
    p, u_l = args
    d, dd, w, dw = _primaries(p, y[12])
    beta = p[_BETA]
    x1 = -beta * d
    x2 = (1.0 - beta) * d
    dy = np.empty(13)
    rt = y[0:3]
    vt = y[3:6]
    dr = y[6:9]
    dv = y[9:12]
    r1t = rt.copy()
    r1t[0] -= x1
    r2t = rt.copy()
    r2t[0] -= x2
    n1 = np.sqrt(r1t @ r1t)
    n2 = np.sqrt(r2t @ r2t)
    g_t = -p[_MU1] * r1t / n1**3 - p[_MU2] * r2t / n2**3
    a_t = np.empty(3)
    a_t[0] = w * w * rt[0] + dw * rt[1] + 2.0 * w * vt[1] + g_t[0]
    a_t[1] = w * w * rt[1] - dw * rt[0] - 2.0 * w * vt[0] + g_t[1]
    a_t[2] = g_t[2]
    # relative: exact difference of the gravity terms, linear frame terms
    q1 = r1t + dr
    q2 = r2t + dr
    m1 = np.sqrt(q1 @ q1)
    m2 = np.sqrt(q2 @ q2)
    dg = (-p[_MU1] * (q1 / m1**3 - r1t / n1**3) - p[_MU2] * (q2 / m2**3 - r2t / n2**3))
    v2t = vt.copy()
    v2t[0] -= (1.0 - beta) * dd
    C = _lvlh_c(r2t, v2t, p[_JS])
    u_s = C.T @ u_l
    a_r = np.empty(3)
    a_r[0] = w * w * dr[0] + dw * dr[1] + 2.0 * w * dv[1] + dg[0] + u_s[0]
    a_r[1] = w * w * dr[1] - dw * dr[0] - 2.0 * w * dv[0] + dg[1] + u_s[1]
    a_r[2] = dg[2] + u_s[2]
    dy[0:3] = vt
    dy[3:6] = a_t
    dy[6:9] = dv
    dy[9:12] = a_r
    dy[12] = w
    return dy


# own cached DOP853 copy (proxops.numerics.integrators.specialize)
_propagate = specialize(nrho_rhs, "dop853_nrho_truth")


@dataclass(frozen=True)
class NrhoTruthParameters:
    """Physics of the truth: the Earth-Moon constants, elliptic primaries on/off, the Earth-Moon
    orbit's eccentricity, the Moon's true anomaly at ``t = 0`` [deg] and the LVLH axes
    (``j_axis``, :data:`proxops.astro.crtbp.lvlh.J_AXES`)."""

    system: CrtbpSystem = EARTH_MOON
    elliptic: bool = False
    eccentricity: float = 0.0554006
    moon_true_anomaly_deg: float = 0.0
    j_axis: str = "anti-momentum"

    def __post_init__(self) -> None:
        from proxops.astro.crtbp.lvlh import j_axis_rotation

        j_axis_rotation(self.j_axis)
        require_in_range("eccentricity", self.eccentricity, 0.0, 0.5)
        require_in_range("moon_true_anomaly_deg", self.moon_true_anomaly_deg, -360.0, 360.0)

    def vector(self) -> np.ndarray:
        s = self.system
        p = np.zeros(7)
        p[_MU1], p[_MU2], p[_A] = s.mu1_m3_s2, s.mu2_m3_s2, s.length_m
        p[_E] = self.eccentricity if self.elliptic else 0.0
        p[_BETA] = s.beta
        p[_ELL] = 1.0 if self.elliptic else 0.0
        p[_JS] = 1.0 if self.j_axis == "anti-momentum" else -1.0
        return p


class NrhoTruth(TruthPlant):
    """Compiled truth of target and chaser about Earth and Moon (see the module docstring)."""

    name = "NRHO truth"
    state_layout = MappingProxyType({"r_target_S": slice(0, 3), "v_target_S": slice(3, 6),
                                     "dr_S": slice(6, 9), "dv_S": slice(9, 12),
                                     "moon_true_anomaly": 12})
    _propagator = staticmethod(_propagate)

    def __init__(self, params: NrhoTruthParameters | None = None, rtol: float = 1e-12) -> None:
        self.params = params if params is not None else NrhoTruthParameters()
        self._p = self.params.vector()
        atol = np.array([1e-4] * 3 + [1e-10] * 3 + [1e-7] * 3 + [1e-12] * 3 + [1e-12])
        super().__init__(rtol=rtol, atol=atol)

    def args(self, inputs: ArrayLike | None = None) -> tuple:
        """``(params, u_L)``: ``inputs`` is the chaser's LVLH thrust acceleration [m/s^2]."""
        u = np.zeros(3) if inputs is None else np.ascontiguousarray(inputs, dtype=float)
        return (self._p, u)

    # --- state construction ------------------------------------------------------------------
    def _geometry(self, f: float) -> tuple[float, float, float, float]:
        from proxops.sim.truth.nrho import _primaries as prim

        return prim(self._p, float(f))

    def initial_state(self, target_nd: ArrayLike, rel_lvlh: ArrayLike) -> np.ndarray:
        """Truth state from the target's non-dimensional CRTBP synodic state and the chaser's
        LVLH state ``[rho, rho']`` [m, m/s].

        With elliptic primaries the target keeps its Moon-relative position and its
        Moon-relative inertial velocity of the CRTBP state (the primaries' distance at the
        chosen Moon phase differs from ``D``).
        """
        s = self.params.system
        tgt = require_shape("target_nd", target_nd, (6,))
        rel = require_shape("rel_lvlh", rel_lvlh, (6,))
        f0 = np.radians(self.params.moon_true_anomaly_deg)
        d, dd, w, _ = self._geometry(f0)
        beta = s.beta
        r2_nd = np.array([1.0 - beta, 0.0, 0.0])
        r_rel = (tgt[:3] - r2_nd) * s.length_m
        v_rot = tgt[3:6] * s.velocity_m_s
        w0 = s.omega
        v_inert_rel = v_rot + np.cross([0.0, 0.0, w0], r_rel)
        y = np.zeros(13)
        y[0:3] = r_rel + np.array([(1.0 - beta) * d, 0.0, 0.0])
        y[3:6] = (v_inert_rel - np.cross([0.0, 0.0, w], r_rel)
                  + np.array([(1.0 - beta) * dd, 0.0, 0.0]))
        y[12] = f0
        C, wls = self.frame(y)
        rho, rhod = rel[:3], rel[3:]
        y[6:9] = C.T @ rho
        y[9:12] = C.T @ (rhod + np.cross(wls, rho))
        return y

    def frame(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``C`` (S -> L) and ``omega_L/S`` in L [rad/s] at the truth state ``y``."""
        d, dd, w, _ = self._geometry(y[12])
        beta = self.params.system.beta
        r2t = y[0:3].copy()
        r2t[0] -= (1.0 - beta) * d
        v2t = y[3:6].copy()
        v2t[0] -= (1.0 - beta) * dd
        a_t = nrho_rhs(0.0, y, self.args())[3:6]
        a2t = a_t.copy()
        # second derivative of the Moon's x position: d'' = (e sin f)' sqrt(mu/slr) = ...
        p = self._p
        if p[_ELL] != 0.0:
            slr = p[_A] * (1 - p[_E] ** 2)
            ddd = np.sqrt((p[_MU1] + p[_MU2]) / slr) * p[_E] * np.cos(y[12]) * w
            a2t[0] -= (1.0 - beta) * ddd
        C = _lvlh_c(r2t, v2t)  # the default axes: (2.57) holds for them
        rn = float(np.linalg.norm(r2t))
        h = float(np.linalg.norm(np.cross(r2t, v2t)))
        wls = np.array([0.0, -float(v2t @ C[0]) / rn, rn / h * float(a2t @ C[1])])
        js = p[_JS]  # constant rotation diag(js, js, 1) of the axes
        C[0] *= js
        C[1] *= js
        wls[1] *= js
        return C, wls

    # --- propagation and outputs ---------------------------------------------------------------
    def propagate(self, t0: float, y0: np.ndarray, t1: float, u_lvlh: ArrayLike | None = None,
                  max_step: float = np.inf) -> np.ndarray:
        """Truth state at ``t1 >= t0`` with the LVLH acceleration ``u_lvlh`` held constant."""
        if not t1 >= t0:
            raise InputError("t1", t1, f"must be >= t0 = {t0}")
        return self.integrate(t0, y0, t1, self.args(u_lvlh), max_step)

    def apply_impulse(self, y: np.ndarray, dv_lvlh: ArrayLike) -> np.ndarray:
        """Copy of ``y`` with the chaser's velocity jumped by ``dv_lvlh`` [m/s] (L components)."""
        yy = np.array(y, float)
        C, _ = self.frame(yy)
        yy[9:12] += C.T @ require_shape("dv_lvlh", dv_lvlh, (3,))
        self.reset_step()
        return yy

    def relative_lvlh(self, y: np.ndarray) -> np.ndarray:
        """The chaser's LVLH state ``[rho, rho']`` [m, m/s] (L components, L-frame rate)."""
        C, wls = self.frame(y)
        rho = C @ y[6:9]
        return np.concatenate([rho, C @ y[9:12] - np.cross(wls, rho)])


def apply_mishap(command: ArrayLike, dtheta_rad: ArrayLike, eps: float, additive: ArrayLike
                 ) -> np.ndarray:
    """Thesis (2.66)-(2.67): ``R(dtheta) [(1 + eps) command + additive]``.

    The misalignment rotation is the rotation vector ``dtheta`` (notes 2.7 [AMB]: any small-angle
    rotation; the difference from an Euler sequence is second order at 2.5 deg).
    """
    R = Rotation.from_rotvec(np.asarray(dtheta_rad, float)).as_matrix()
    return R @ ((1.0 + float(eps)) * np.asarray(command, float) + np.asarray(additive, float))
