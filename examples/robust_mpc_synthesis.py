"""Robust MPC for tracking, on its own (IBS paper Secs. 4.2-4.5), from the Python API.

What it shows: the controller layer without any scenario. A paper-like problem (modified HCW
at 840 km, the full-impact cone X, the actuator box U, a disturbance box W; metres and
minutes, see ``proxops.control.tracking_example``) is handed to ``RobustMpcTracking``, which
synthesizes the tube (the RPI set, the tightened sets, the invariant set for tracking Omega_a)
and condenses the QP once. The closed loop then runs on the nominal model with disturbances
drawn from W: every state stays in X, every input in U (the robust guarantee), and the state
converges to a neighbourhood of the station.

Run: ``python examples/robust_mpc_synthesis.py [steps]``.
"""

from __future__ import annotations

import sys

import numpy as np

from proxops.control.mpc_tracking import RobustMpcTracking
from proxops.control.tracking_example import ibs_like_case


def main(steps: int = 40, seed: int = 0) -> dict[str, float]:
    case = ibs_like_case()  # model, X, U, W and the Sec. 4.5.3 tuning
    mpc = RobustMpcTracking(case.A, case.B, case.X, case.U, case.W, case.N, case.Q, case.R,
                            case.T, lambda_t=case.lambda_t)
    d = mpc.design
    print(f"synthesis {mpc.synthesis_s:.2f} s: n_theta = {d.n_theta}, Omega_a has "
          f"{d.omega_a.A.shape[0]} rows, QP with {mpc.qp.n_z} variables")
    rng = np.random.default_rng(seed)
    x = np.array([0.3, -0.5, 0.2, 0.0, 0.0, 0.0])  # virtual state [m, m/min], inside X
    w_half = case.W.radius
    in_x = in_u = 0
    for _ in range(steps):
        u, _ = mpc.step(x)
        in_x += bool(case.X.contains(x))
        in_u += bool(case.U.contains(u))
        x = case.A @ x + case.B @ u + rng.uniform(-w_half, w_half)
    out = {"steps": steps, "in_X": in_x, "in_U": in_u, "fallbacks": mpc.fallback_count,
           "final_position_error_m": float(np.linalg.norm(x[:3]))}
    print(f"{steps} steps: state in X {in_x}/{steps}, input in U {in_u}/{steps}, "
          f"fallbacks {mpc.fallback_count}, final |r| = {out['final_position_error_m']:.3f} m")
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
