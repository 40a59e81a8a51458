"""Algorithm 5 of the thesis: the learning-based GNC loop at Eros (notes ch. 6 Sec. 3.6).

Per orbit-MPC period (360 s): [constellation fusion (6.56)-(6.57)], orbit guidance (6.29)-
(6.31) from the current estimate, orbit QP (6.53), then ten attitude periods (36 s) of
attitude guidance (6.34) + attitude QP (6.55), each with the truth propagated under the held
commands and the navigation updated (attitude filter every 3.6 s, orbit filter every 36 s,
the degree-2 synchronization of step 10 inside the navigation object).

The navigation is an object with the :class:`Navigation` interface, so the same loop runs
with the thesis's two UKFs or with :class:`PerfectNavigation` (truth state, fixed gravity
knowledge): the latter is the limit of a fully converged learning filter (learning) or the
Keplerian baseline (non-learning), and it is what runs until the filters are wired in.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from proxops.astro.mee import mee_from_rv, rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_from_dcm
from proxops.scenarios.eros.control import AttitudeMpc, OrbitMpc
from proxops.scenarios.eros.guidance import AttitudeGuidance, OrbitGuidance
from proxops.validation import require_choice

__all__ = ["ATTITUDE_FRAMES", "GncLoop", "LoopLog", "Navigation", "PerfectNavigation",
           "euler_angles_deg", "one_blas_thread"]

_POOLS = None


def one_blas_thread():
    """Context limiting the loaded BLAS libraries to one thread (threadpoolctl).

    The loop's matrices are small (at most 240 x 80): OpenBLAS's second thread only adds
    synchronization, which on a loaded machine costs more CPU than it saves (measured: the
    orbit MPC step 13.8 -> 3.3 ms CPU, the navigation 36 -> 25 ms per orbit-MPC period,
    docs/BENCHMARKS.md), and the results are the same bit for bit
    (tests/test_eros_loop_speed.py)."""
    global _POOLS
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # pragma: no cover - a declared dependency
        return contextlib.nullcontext()
    if _POOLS is None:
        _POOLS = ThreadpoolController()
    return _POOLS.limit(limits=1, user_api="blas")


class Navigation(Protocol):
    """What the loop needs from navigation (one satellite)."""

    attitude_period: float  # s between attitude updates (thesis 3.6; perfect: 36)

    def update(self, t: float, y_truth: np.ndarray, u_O: np.ndarray, T_B: np.ndarray,
               orbit: bool) -> None: ...

    def mee(self) -> np.ndarray: ...

    def attitude_state(self) -> np.ndarray: ...

    def orbit_gravity(self) -> tuple[np.ndarray, np.ndarray, int]: ...

    def attitude_gravity(self) -> tuple[np.ndarray, np.ndarray, int]: ...


class PerfectNavigation:
    """The truth state as the estimate, with a fixed gravity knowledge.

    ``orbit_degree`` / ``attitude_degree`` of the truth field are known (learning limit: 4 and
    2; Keplerian baseline: 0)."""

    attitude_period = 36.0

    def __init__(self, mu: float, C: np.ndarray, S: np.ndarray, orbit_degree: int,
                 attitude_degree: int) -> None:
        self.mu = mu
        self._C, self._S = np.ascontiguousarray(C), np.ascontiguousarray(S)
        self._no, self._na = int(orbit_degree), int(attitude_degree)
        self._mee = None
        self._att = None

    def update(self, t, y_truth, u_O, T_B, orbit) -> None:
        r, v = y_truth[0:3], y_truth[3:6]
        m = mee_from_rv(r, v, self.mu)
        if self._mee is not None:  # keep L continuous (notes P35)
            m[5] = self._mee[5] + np.angle(np.exp(1j * (m[5] - self._mee[5])))
        self._mee = m
        R_OB = dcm_from_mrp(y_truth[6:9]) @ rtn_dcm(r, v).T
        self._att = np.concatenate([mrp_from_dcm(R_OB), y_truth[9:12]])

    def mee(self) -> np.ndarray:
        return self._mee.copy()

    def attitude_state(self) -> np.ndarray:
        return self._att.copy()

    def orbit_gravity(self):
        return self._C, self._S, self._no

    def attitude_gravity(self):
        return self._C, self._S, self._na


def euler_angles_deg(sigma_BO: np.ndarray) -> np.ndarray:
    """[pitch θ1, roll θ2, yaw θ3] [deg] of B relative to O, R_O^B = R_z(θ2) R_y(θ1) R_x(θ3)
    (passive elementary rotations; the literal reading of the thesis's sequence, notes P28):
    pitch about the in-track axis, roll about the orbit normal, yaw about the radial axis."""
    # closed form of the intrinsic x-y-z sequence: the active M = R^T = Rx(yaw) Ry(pitch)
    # Rz(roll) has M[0,2] = sin(pitch), M[1,2] = -sin(yaw) cos(pitch), M[2,2] = cos(yaw)
    # cos(pitch), M[0,1] = -cos(pitch) sin(roll), M[0,0] = cos(pitch) cos(roll)
    M = dcm_from_mrp(np.asarray(sigma_BO, float)).T
    pitch = np.arcsin(min(1.0, max(-1.0, M[0, 2])))
    yaw = np.arctan2(-M[1, 2], M[2, 2])
    roll = np.arctan2(-M[0, 1], M[0, 0])
    return np.degrees([pitch, roll, yaw])


@dataclass
class LoopLog:
    """Samples every attitude period (36 s) and per-step diagnostics."""

    t: list = field(default_factory=list)
    radius: list = field(default_factory=list)
    mee: list = field(default_factory=list)
    u: list = field(default_factory=list)
    torque: list = field(default_factory=list)
    euler: list = field(default_factory=list)
    orbit_qp_fail: int = 0
    attitude_qp_fail: int = 0
    orbit_qp_status: list = field(default_factory=list)
    orbit_step_s: list = field(default_factory=list)
    attitude_step_s: list = field(default_factory=list)
    attitude_model_s: list = field(default_factory=list)  # per period, reuse_attitude_model
    truth_s: float = 0.0


ATTITUDE_FRAMES = ("estimate", "reference")
"""Orbital frame O of the attitude state given to the attitude MPC (:class:`GncLoop`)."""


class GncLoop:
    """One satellite's Algorithm 5 (without the constellation step, done by the caller).

    ``attitude_frame`` is the orbital frame O in which the attitude MPC gets σ_B/O:
    ``estimate`` (the frame of the orbit filter's current position and velocity) or
    ``reference`` (the frame of the orbit guidance's reference at t_k, the frame the MPC's
    model (6.55) propagates, nodes ``R_IO``). The orbit filter's velocity noise (a few
    mm/s) tilts the estimated frame by ~0.05 deg about the radial (minor) axis at every
    orbit update, which the dead-beat attitude QP chases (docs/RESULTS.md); the reference
    frame moves smoothly and is re-anchored to the estimate only at each orbit-MPC step.

    ``reuse_attitude_model`` (default True): within one orbit-MPC period the attitude
    reference (from that period's orbit reference) and the attitude model's gravity are
    fixed, and the ten attitude horizons (intervals i .. i + 9, i = 0..9) overlap in 19
    distinct intervals; the attitude guidance, linearization and Φ/Γ/drift integration are
    then done once per period over those 19 intervals (:meth:`AttitudeMpc.prepare`) instead
    of ten times over ten (100 interval integrations, 810 node linearizations instead of 19
    and 153). The node times are sums of multiples of 4.5 s and so exact in binary: each step
    sees bit for bit the samples and matrices it would compute alone (checked per period;
    any mismatch falls back to the per-step path, False), so the closed loop is unchanged
    (tests/test_eros_loop_speed.py).
    """

    def __init__(self, truth, nav: Navigation, orbit_guidance: OrbitGuidance,
                 attitude_guidance: AttitudeGuidance, orbit_mpc: OrbitMpc,
                 attitude_mpc: AttitudeMpc, learning: bool,
                 attitude_frame: str = "estimate", reuse_attitude_model: bool = True) -> None:
        self.attitude_frame = require_choice("attitude_frame", attitude_frame,
                                             ATTITUDE_FRAMES)
        self.reuse_attitude_model = bool(reuse_attitude_model)
        self.blas_one_thread = True
        self.truth, self.nav = truth, nav
        self.og, self.ag = orbit_guidance, attitude_guidance
        self.om, self.am = orbit_mpc, attitude_mpc
        self.learning = learning
        self.log = LoopLog()
        self.u = np.zeros(3)
        self.T = np.zeros(3)

    def orbit_period(self, t: float, y: np.ndarray) -> np.ndarray:
        """One orbit-MPC period from (t, y); returns the truth state at t + 360 s (BLAS
        limited to one thread, :func:`one_blas_thread`, unless ``blas_one_thread`` is
        False)."""
        if not self.blas_one_thread:
            return self._orbit_period(t, y)
        with one_blas_thread():
            return self._orbit_period(t, y)

    def _orbit_period(self, t: float, y: np.ndarray) -> np.ndarray:
        nav, log = self.nav, self.log
        if self.learning:  # steps 15-16: guidance and model with the current estimate
            C, S, n = nav.orbit_gravity()
            self.og.set_gravity(C, S, n)
            self.om.set_gravity(C, S, n)
            Ca, Sa, na = nav.attitude_gravity()
            self.am.set_gravity(Ca, Sa, na)
        w0 = time.perf_counter()
        mee = nav.mee()
        ref = self.og.reference(self.om.mpc.nodes(t), mee)
        st = self.om.mpc.step(mee, ref)
        log.orbit_step_s.append(time.perf_counter() - w0)
        if not st.ok:  # the feed-forward is applied (st.u) and the failure recorded
            log.orbit_qp_fail += 1
            log.orbit_qp_status.append((t, st.status))
        self.u = st.u
        self.ag.set_orbit_reference(ref)
        am = self.am.mpc
        dt_att = am.dt
        n_att = round(self.om.mpc.dt / dt_att)
        n_sub = max(1, round(dt_att / nav.attitude_period))
        shared = self._attitude_model(t, n_att) if self.reuse_attitude_model else None
        for i in range(n_att):
            ta = t + i * dt_att
            w0 = time.perf_counter()
            if shared is None:
                aref, nodes = self.ag.reference(am.nodes(ta))
                self.am.set_nodes(nodes)
                sa = self.am.step(self._attitude_state(nodes.R_IO[0]), aref)
            else:  # step i on intervals i .. i + N - 1 of the period's model
                sa = self.am.step_in(self._attitude_state(shared.R_IO[2 * am.M * i]), i)
            log.attitude_step_s.append(time.perf_counter() - w0)
            log.attitude_qp_fail += not sa.ok
            self.T = sa.u
            w0 = time.perf_counter()
            for j in range(n_sub):  # attitude filter period
                t0 = ta + j * dt_att / n_sub
                y = self.truth.step(t0, y, t0 + dt_att / n_sub, self.u, self.T)
                nav.update(t0 + dt_att / n_sub, y, self.u, self.T, orbit=(j == n_sub - 1))
            log.truth_s += time.perf_counter() - w0
            self._record(ta + dt_att, y)
        return y

    def _attitude_model(self, t: float, n_att: int):
        """Attitude guidance and model over the ``n_att`` attitude horizons of the period from
        t (one :meth:`AttitudeMpc.prepare`); returns the nodes, or None (per-step path) if
        a step's nodes are not exactly a slice of the shared ones."""
        w0 = time.perf_counter()
        am = self.am.mpc
        t_all = am.nodes(t, n_att - 1 + am.N)
        K, s = am.nodes(t).size, 2 * am.M
        if not all(np.array_equal(t_all[s * i:s * i + K], am.nodes(t + i * am.dt))
                   for i in range(n_att)):
            return None
        aref, nodes = self.ag.reference(t_all)
        self.am.set_nodes(nodes)
        self.am.prepare(aref)
        self.log.attitude_model_s.append(time.perf_counter() - w0)
        return nodes

    def _attitude_state(self, R_IO_ref: np.ndarray) -> np.ndarray:
        """[σ_B/O, ω_B/I] for the attitude MPC, O as ``attitude_frame`` says."""
        x = self.nav.attitude_state()
        if self.attitude_frame == "estimate":
            return x
        r, v = rv_from_mee(self.nav.mee(), self.og.asteroid.mu)
        # R_B^I = R_B^O(estimate) R_O^I(estimate); σ_B/Ō from R_B^I R_I^Ō (reference frame)
        R_BI = dcm_from_mrp(x[:3]) @ rtn_dcm(r, v)
        x[:3] = mrp_from_dcm(R_BI @ R_IO_ref.T)
        return x

    def _record(self, t, y):
        log = self.log
        r = np.linalg.norm(y[0:3])
        log.t.append(t)
        log.radius.append(r)
        log.mee.append(self.nav.mee())
        log.u.append(self.u.copy())
        log.torque.append(self.T.copy())
        R_OB = dcm_from_mrp(y[6:9]) @ rtn_dcm(y[0:3], y[3:6]).T
        log.euler.append(euler_angles_deg(mrp_from_dcm(R_OB)))
