"""Where could the thesis's -1.5 deg pitch offset (Tables 6.6-6.7) come from? Three loops.

The thesis reports, in every Eros run (five inclinations, both controllers), a pitch error of
1.52-1.68 deg mean |.|, 2.53-2.54 deg max, "a persistent offset of about -1.5 deg", with
roll / yaw at 0.01-0.02 / 0.03-0.05 deg mean (0.09-0.16 / 0.27-0.42 max) and T_U 0.50-1.05
mN m. Our loop holds all three within 0.05 deg. This script flies the thesis's attitude loop
(perfect navigation, learning, i0 = 90 deg; the estimate frame and no lag model, i.e. the
thesis's MPC) and two modified loops that the text leaves room for:

``baseline``
    Algorithm 5 as implemented (``ErosRunConfig(attitude_frame="estimate",
    attitude_mpc_lag=False)``).
``held``
    a lagged reference: the attitude reference x̆_att and the orbital frame of σ_B/O are
    evaluated at the orbit-MPC sample t_k_orb (x̆_orb(k_orb) in (6.34)) and held for the ten
    36-s attitude steps of the period, as a literal reading of "update x̆_att(k_att) from
    x̆_orb(k_orb)" would do. Kinematics predict an error about the orbit normal growing by
    n * 360 s = 2.2 deg per period.
``rate-only``
    the MPC weights the rate error (Q_x = γ blkdiag(0, I3) on ω_B/I, γ = 1000) instead of σ_B/O,
    so the attitude angles are left to the gravity gradient (the "gravity-gradient torque
    with a rate-only reference" reading).
``no-gg-model``
    the attitude MPC's model without any gravity-gradient torque (the five masses of (2.93)
    set to zero in the model only; J, the truth and the navigation unchanged): every
    gravity torque is then a disturbance the MPC does not predict, the largest omission any
    reading of "the model omits the gravity gradient" can make.

``--static-gain`` measures instead the sharp bound behind these loops: the torque the MPC
commands (first QP move, unconstrained range) for a small σ_B/O offset about each axis, i.e.
its static gain K [mN m/deg]. A constant unmodelled torque d leaves a steady offset
θ = d / (K + k_gg) (k_gg: the gravity-gradient stiffness), so a -1.5 deg offset needs a
persistent unmodelled torque of about 1.5 K, to be compared with the whole inhomogeneous
gravity torque (0.027-0.039 mN m mean, 0.068 mN m max, ``eros_torque_budget.py``) and the
10 mN m torque bound.

What it shows: for each loop it prints T_U, the signed mean, mean |.| and max |.| of the three
angles with their axes (pitch about the in-track axis y, roll about the orbit normal z, yaw
about the radial axis x; notes P28), and the same numbers with the labels any other sequence
would use: for small angles every Euler sequence gives the rotation-vector components to first
order, so no sign or axis convention can turn an angle of a few millidegrees into 1.5 deg.

    python examples/eros_pitch_offset_hypotheses.py [--days D] [--loops baseline,held,...]
        [--torque-unit NM] [--controller learning|keplerian] [--static-gain]
        [--disturbance-mNm TX,TY,TZ]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from proxops.scenarios.eros.control import MpcTuning
from proxops.scenarios.eros.mission import build_loop
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.eros.scheduler import GncLoop

LOOPS = ("baseline", "held", "rate-only", "no-gg-model")
THESIS_90 = {"T_U_mNm": 0.5005, "mean_abs_deg": {"pitch": 1.57, "roll": 0.02, "yaw": 0.05},
             "max_abs_deg": {"pitch": 2.54, "roll": 0.13, "yaw": 0.42},
             "signed_pitch_deg": -1.5}
AXES = ("pitch (about y_O, in-track)", "roll (about z_O, normal)", "yaw (about x_O, radial)")


class HeldReferenceLoop(GncLoop):
    """Algorithm 5 with x̆_att and the O frame of σ_B/O taken at the orbit-MPC sample t_k_orb
    for the whole 360-s period (the ``held`` hypothesis of the module docstring)."""

    def orbit_period(self, t: float, y: np.ndarray) -> np.ndarray:
        nav = self.nav
        if self.learning:
            C, S, n = nav.orbit_gravity()
            self.og.set_gravity(C, S, n)
            self.om.set_gravity(C, S, n)
            Ca, Sa, na = nav.attitude_gravity()
            self.am.set_gravity(Ca, Sa, na)
        mee = nav.mee()
        ref = self.og.reference(self.om.mpc.nodes(t), mee)
        st = self.om.mpc.step(mee, ref)
        self.log.orbit_qp_fail += not st.ok
        self.u = st.u
        self.ag.set_orbit_reference(ref)
        dt_att = self.am.mpc.dt
        n_sub = max(1, round(dt_att / nav.attitude_period))
        aref, nodes = self.ag.reference(self.am.mpc.nodes(t))  # held: x̆_att(k_orb)
        self.am.set_nodes(nodes)
        for i in range(round(self.om.mpc.dt / dt_att)):
            ta = t + i * dt_att
            sa = self.am.step(self._attitude_state(nodes.R_IO[0]), aref)
            self.log.attitude_qp_fail += not sa.ok
            self.T = sa.u
            for j in range(n_sub):
                t0 = ta + j * dt_att / n_sub
                y = self.truth.step(t0, y, t0 + dt_att / n_sub, self.u, self.T)
                nav.update(t0 + dt_att / n_sub, y, self.u, self.T, orbit=(j == n_sub - 1))
            self._record(ta + dt_att, y)
        return y


def fly(loop_name: str, days: float, torque_unit: float = 1.0, controller: str = "learning",
        disturbance_mNm: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict:
    """One perfect-navigation run at i0 = 90 deg with the named loop (attitude-cost torque
    unit ``torque_unit`` [N m], notes P21; ``controller`` learning or keplerian), plus a
    constant torque ``disturbance_mNm`` in B added to the truth's commanded torque (unknown
    to the MPC and the navigation; the test of :func:`static_gain`'s θ = d / (K + k_gg))."""
    frame = "reference" if loop_name == "held" else "estimate"
    cfg = ErosRunConfig(inclination_deg=90.0, controller=controller, days=days,
                        navigation="perfect", attitude_frame=frame, attitude_mpc_lag=False,
                        torque_unit=torque_unit)
    loop, y = build_loop(cfg)
    if loop_name == "held":
        loop.__class__ = HeldReferenceLoop
    elif loop_name == "rate-only":
        mpc = loop.am.mpc  # Q_x = γ on ω_B/I instead of σ_B/O: Q = Lᵀ L with these rows
        mpc._L = np.sqrt(MpcTuning().attitude_gamma) * np.eye(6)[3:]
    elif loop_name == "no-gg-model":
        loop.am.masses = np.zeros_like(loop.am.masses)  # T_grav = 0 in (6.55)'s model only
    d = 1e-3 * np.asarray(disturbance_mNm, float)
    if d.any():
        step = loop.truth.step
        loop.truth.step = lambda t0, y0, t1, u, T: step(t0, y0, t1, u, np.asarray(T) + d)
    c0 = time.process_time()
    t = 0.0
    while t < days * 86400.0 - 1.0:
        y = loop.orbit_period(t, y)
        t += loop.om.mpc.dt
    eul = np.asarray(loop.log.euler)
    T = np.asarray(loop.log.torque)
    tt = np.asarray(loop.log.t)
    late = tt > 0.5 * tt[-1]  # second half, after the start-up transient
    row = {"loop": loop_name, "controller": controller, "days": days,
           "torque_unit_Nm": torque_unit, "disturbance_mNm": list(map(float, d * 1e3)),
           "cpu_s": round(time.process_time() - c0, 1),
           "T_U_mNm": round(1e3 * float(np.linalg.norm(T, axis=1).mean()), 4),
           "mean_abs_T_xyz_mNm": np.round(1e3 * np.abs(T).mean(axis=0), 4).tolist(),
           "attitude_qp_failures": int(loop.log.attitude_qp_fail)}
    for k, ax in enumerate(AXES):
        e = eul[:, k]
        row[ax] = {"signed_mean_deg": round(float(e.mean()), 4),
                   "mean_abs_deg": round(float(np.abs(e).mean()), 4),
                   "max_abs_deg": round(float(np.abs(e).max()), 4),
                   "second_half_signed_mean_deg": round(float(e[late].mean()), 4)}
    print(json.dumps(row), flush=True)
    return row


def static_gain(torque_unit: float = 1.0, controller: str = "learning",
                theta_deg: float = 1e-3) -> dict:
    """The attitude MPC's static gain about each axis at t = 0 (perfect navigation, i0 = 90
    deg, the thesis's MPC as in :func:`fly`): the first QP move for a σ_B/O offset of
    ``theta_deg`` about x_O, y_O, z_O minus the move at the estimate itself, per degree.

    Returns the 3x3 gain [mN m/deg] (column k: offset about axis k), the torque that would
    hold a -1.5 deg offset about the in-track axis y (``K_yy`` x 1.5 deg, linear range), the
    first move at 1.5 deg itself (the QP, with its 10 mN m bound) and k_gg."""
    cfg = ErosRunConfig(inclination_deg=90.0, controller=controller, days=0.01,
                        navigation="perfect", attitude_frame="estimate",
                        attitude_mpc_lag=False, torque_unit=torque_unit)
    loop, _ = build_loop(cfg)
    mee = loop.nav.mee()
    loop.ag.set_orbit_reference(loop.og.reference(loop.om.mpc.nodes(0.0), mee))
    nodes = loop._attitude_model(0.0, round(loop.om.mpc.dt / loop.am.mpc.dt))
    x0 = loop._attitude_state(nodes.R_IO[0])
    u0 = loop.am.step_in(x0, 0).u

    def move(axis: int, deg: float) -> np.ndarray:
        x = x0.copy()
        x[axis] += np.tan(np.radians(deg) / 4.0)  # MRP of a rotation by deg about the axis
        return loop.am.step_in(x, 0).u - u0

    # order of σ_B/O's components: x_O radial (yaw), y_O in-track (pitch), z_O normal (roll)
    K = np.column_stack([move(k, theta_deg) / theta_deg for k in range(3)]) * 1e3
    J = loop.am.J
    n = np.sqrt(loop.og.asteroid.mu / (cfg.a_ref_km * 1e3) ** 3)
    k_gg = 3.0 * n**2 * (J[2, 2] - J[0, 0]) * 1e3 * np.pi / 180.0  # y: 3 n^2 (Jz - Jx)
    row = {"controller": controller, "torque_unit_Nm": torque_unit,
           "gain_mNm_per_deg": np.round(K, 6).tolist(),
           "K_yy_mNm_per_deg": float(K[1, 1]),
           "torque_to_hold_-1.5deg_pitch_mNm (linear)": float(abs(K[1, 1]) * 1.5),
           "first_move_at_-1.5deg_pitch_mNm": np.round(1e3 * move(1, -1.5), 4).tolist(),
           "k_gg_y_mNm_per_deg": float(k_gg)}
    print(json.dumps(row), flush=True)
    return row


def main(days: float = 1.0, loops: tuple[str, ...] = LOOPS, torque_unit: float = 1.0,
         controller: str = "learning",
         disturbance_mNm: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> list[dict]:
    """Fly each loop for ``days`` and print one JSON row per loop (and the thesis's)."""
    print(json.dumps({"thesis_table_6_6_i90": THESIS_90}))
    return [fly(name, days, torque_unit, controller, disturbance_mNm) for name in loops]


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--days", type=float, default=1.0, help="simulated days per loop (1)")
    p.add_argument("--loops", default=",".join(LOOPS),
                   help=f"comma-separated subset of {','.join(LOOPS)}")
    p.add_argument("--torque-unit", type=float, default=1.0,
                   help="attitude-cost torque unit [N m] (notes P21; 1 = SI, the default)")
    p.add_argument("--controller", choices=("learning", "keplerian"), default="learning")
    p.add_argument("--disturbance-mNm", default="0,0,0",
                   help="constant torque Tx,Ty,Tz [mN m] in B added in the truth (0,0,0)")
    p.add_argument("--static-gain", action="store_true",
                   help="print the attitude MPC's static gain instead of flying loops")
    a = p.parse_args()
    names = tuple(s.strip() for s in a.loops.split(",") if s.strip())
    bad = [s for s in names if s not in LOOPS]
    if bad or not names:
        p.error(f"--loops = {a.loops}: each must be one of {', '.join(LOOPS)}")
    if not a.days > 0:
        p.error(f"--days = {a.days}: must be > 0")
    if not (np.isfinite(a.torque_unit) and a.torque_unit > 0):
        p.error(f"--torque-unit = {a.torque_unit}: must be a finite number > 0")
    try:
        dist = tuple(float(v) for v in a.disturbance_mNm.split(","))
    except ValueError:
        dist = ()
    if len(dist) != 3 or not np.all(np.isfinite(dist)) or max(map(abs, dist)) >= 10.0:
        p.error(f"--disturbance-mNm = {a.disturbance_mNm}: must be three finite numbers "
                "below the 10 mN m torque bound in magnitude")
    if a.static_gain:
        static_gain(a.torque_unit, a.controller)
    else:
        main(a.days, names, a.torque_unit, a.controller, dist)
