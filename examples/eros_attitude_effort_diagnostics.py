"""Where the attitude torque effort T_U of the Eros closed loop comes from (issue 14 focus).

What it shows: one closed-loop run of Algorithm 5 with both UKFs (``proxops run eros
--navigation ukf``, default i0 = 90 deg, learning) for a short horizon, with the navigation
and control options that decide T_U (thesis (6.62)) switched one at a time, and the
diagnostics that explain it, each against the truth state:

* ``T_U`` and the mean |T| per body axis (x_B is the minor axis, J_xx = 2000 kg m^2);
* the orbital-frame error of the orbit filter (the rotation between the RTN frame of the
  estimated and of the true position/velocity) and the orbit filter's velocity error (RTN):
  a normal-velocity error dv_n tilts the frame by dv_n / v about the radial axis = x_B;
* the attitude filter's rate error, the square root of its adapted rate process noise and
  its gyro-bias error (issue 13's figure) over the last quarter of the run.

Options: ``--attitude-frame estimate|reference`` and ``--attitude-mpc-lag on|off``
(``ErosRunConfig``), ``--adapt dynamics|all`` (``FilterTuning.adapt_attitude``),
``--truth-tau`` (the truth's actuator rate, 0.1 1/s; 100 = practically no lag, a diagnostic
only: the truth integrator gets stiff and slow), ``--lag-nav`` (a diagnostic: the attitude
filter's process model gets the commanded torque through the same 0.1 1/s transient,
averaged over each 3.6-s step, instead of the command).

    python examples/eros_attitude_effort_diagnostics.py [--days 0.5] [--attitude-frame ...]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.smallbody import PointMassSpacecraft
from proxops.astro.smallbody.eros import ErosModel
from proxops.estimation.eros_filters import FilterTuning
from proxops.scenarios.eros.config import NavigationConfig
from proxops.scenarios.eros.mission import build_loop
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.eros.ukf_navigation import UkfNavigation
from proxops.sim.truth.eros import ErosTruth

DEG_H = 180.0 / np.pi * 3600.0


def _angle(R: np.ndarray) -> np.ndarray:
    # small-angle rotation vector of R (R ~ I - [phi x])
    return 0.5 * np.array([R[1, 2] - R[2, 1], R[2, 0] - R[0, 2], R[0, 1] - R[1, 0]])


def main(days: float = 0.5, inclination: float = 90.0, controller: str = "learning",
         attitude_frame: str = "reference", attitude_mpc_lag: bool = True,
         adapt: str = "dynamics", truth_tau: float | None = None,
         lag_nav: bool = False) -> dict:
    """Run the loop for ``days`` and return the diagnostics (also printed as JSON)."""
    cfg = ErosRunConfig(inclination_deg=inclination, days=days, navigation="ukf",
                        controller=controller, attitude_frame=attitude_frame,
                        attitude_mpc_lag=attitude_mpc_lag)
    loop, y0 = build_loop(cfg)
    if truth_tau is not None:
        loop.truth = ErosTruth(ErosModel(), tau=truth_tau)
    nav = UkfNavigation(ErosModel(), PointMassSpacecraft(), y0,
                        NavigationConfig(seed=cfg.seed,
                                         tuning=FilterTuning(adapt_attitude=adapt)))
    loop.nav = nav
    rec: dict[str, list] = {k: [] for k in ("t", "w", "b", "q", "frame", "dv")}
    update = nav.update
    T_act = np.zeros(3)

    def recorded_update(t, y, u, T, orbit):
        nonlocal T_act
        if lag_nav:  # mean of T_cmd + (T_act - T_cmd) exp(-tau s) over the step, (2.63)
            e = np.exp(-0.1 * nav.attitude_period)
            T_mean = T + (T_act - T) * (1.0 - e) / (0.1 * nav.attitude_period)
            T_act = T + (T_act - T) * e
            T = T_mean
        update(t, y, u, T, orbit)
        x = nav.att.x
        rec["t"].append(t)
        rec["w"].append(np.array(x[3:6]) - y[9:12])
        rec["b"].append(np.array(x[11:14]) - nav.gyro.bias)
        rec["q"].append(np.diag(nav.att.ukf.Q)[3:6].copy())
        if orbit:
            r, v = rv_from_mee(nav.mee(), nav.mu)
            R_true = rtn_dcm(y[0:3], y[3:6])
            rec["frame"].append(_angle(rtn_dcm(r, v) @ R_true.T))
            rec["dv"].append(R_true @ (v - y[3:6]))

    nav.update = recorded_update
    c0 = time.process_time()
    t, y = 0.0, y0
    for _ in range(int(np.ceil(days * 86400.0 / 360.0))):
        y = loop.orbit_period(t, y)
        t += 360.0
    T = np.asarray(loop.log.torque)
    tt = np.asarray(rec["t"])
    last = tt > tt[-1] - 0.25 * days * 86400.0

    def rms(a, sel=slice(None)):
        return np.sqrt((np.asarray(a)[sel] ** 2).mean(axis=0))

    out = {
        "options": {"days": days, "inclination_deg": inclination, "controller": controller,
                    "attitude_frame": attitude_frame, "attitude_mpc_lag": attitude_mpc_lag,
                    "adapt_attitude": adapt, "truth_tau": truth_tau, "lag_nav": lag_nav},
        "T_U_mNm": float(1e3 * np.linalg.norm(T, axis=1).mean()),
        "mean_abs_torque_mNm_xyz": (1e3 * np.abs(T).mean(axis=0)).tolist(),
        "frame_error_rms_deg_xyz": np.degrees(rms(rec["frame"])).tolist(),
        "velocity_error_rms_mm_s_rtn": (1e3 * rms(rec["dv"])).tolist(),
        "rate_error_rms_last_quarter_deg_h": (DEG_H * rms(rec["w"], last)).tolist(),
        "rate_process_noise_sqrt_mean_deg_h": (DEG_H * np.sqrt(np.mean(rec["q"], axis=0))
                                               ).tolist(),
        "gyro_bias_error_last_quarter_deg_h": float(
            DEG_H * np.linalg.norm(np.asarray(rec["b"])[last], axis=1).mean()),
        "dR_mean_m": float(np.abs(np.asarray(loop.log.radius) - cfg.a_ref_km * 1e3).mean()),
        "attitude_qp_failures": int(loop.log.attitude_qp_fail),
        "cpu_s": time.process_time() - c0,
    }
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=float, default=0.5)
    ap.add_argument("--inclination", type=float, default=90.0)
    ap.add_argument("--controller", default="learning", choices=("learning", "keplerian"))
    ap.add_argument("--attitude-frame", default="reference", choices=("estimate", "reference"))
    ap.add_argument("--attitude-mpc-lag", default="on", choices=("on", "off"))
    ap.add_argument("--adapt", default="dynamics", choices=("dynamics", "all"))
    ap.add_argument("--truth-tau", type=float, default=None)
    ap.add_argument("--lag-nav", action="store_true")
    a = ap.parse_args()
    main(a.days, a.inclination, a.controller, a.attitude_frame, a.attitude_mpc_lag == "on",
         a.adapt, a.truth_tau, a.lag_nav)
