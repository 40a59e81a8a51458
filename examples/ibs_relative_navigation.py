"""Relative navigation of the IBS chaser: Kalman filter, guaranteed error bound, and W.

What it shows, with the Python API (no CLI):

1. the controller's model at the first tuning (840 km) and the W sources of the paper;
2. the steady-state Kalman filter fed by the lidar (+-1 cm, +-5 cm/min) with the W sources
   (all but the sensors) as process noise, and its guaranteed error bound E;
3. a Monte Carlo of the filter on the linear model with worst-case (bang-bang) noises: the
   error never leaves E, and the estimate's one-step mismatch never leaves W;
4. W as the MPC sees it with raw measurements (the paper) and with the filter.

Run: ``python examples/ibs_relative_navigation.py [steps]`` (default 2000 steps).
"""

from __future__ import annotations

import sys

import numpy as np

from proxops.estimation import SteadyStateKalmanFilter, uniform_covariance
from proxops.scenarios.ibs_deorbit.design import build_design
from proxops.scenarios.ibs_deorbit.disturbances import disturbance_set
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters


def main(steps: int = 2000, seed: int = 1) -> dict[str, np.ndarray]:
    params = IBSDeorbitParameters()  # navigation = "kalman" by default
    design = build_design(params)
    dset = disturbance_set(design=design)
    raw = disturbance_set(design=build_design(params.replace(navigation="raw")))
    nav = dset.navigation
    A, B = design.model.A, design.model.B  # metres and minutes, CLVLH virtual state
    h_w, h_v = nav.h_w, nav.h_v
    kf = SteadyStateKalmanFilter(A, B, np.eye(6), uniform_covariance(h_w),
                                 uniform_covariance(h_v), L=nav.L)
    rng = np.random.default_rng(seed)
    x = np.zeros(6)
    kf.initialize(x + rng.choice([-1.0, 1.0], 6) * h_v)
    err_max, w_max = np.zeros(6), np.zeros(6)
    for _ in range(steps):
        u = rng.uniform(-0.05, 0.05, 3)
        x_hat0 = kf.x.copy()
        x = A @ x + B @ u + rng.choice([-1.0, 1.0], 6) * h_w  # worst-case process noise
        kf.predict(u)
        kf.update(x + rng.choice([-1.0, 1.0], 6) * h_v)  # worst-case lidar noise
        err_max = np.maximum(err_max, np.abs(x - kf.x))
        w_max = np.maximum(w_max, np.abs(kf.x - (A @ x_hat0 + B @ u)))
    out = {"e_bound": nav.e_sup, "e_max": err_max, "W": dset.W.radius, "w_hat_max": w_max,
           "W_raw": raw.W.radius}
    np.set_printoptions(precision=4, suppress=True)
    print("components: x y z [m], vx vy vz [m/min]")
    print(f"Kalman gain diagonal        {np.diag(nav.L)}")
    print(f"guaranteed error bound E    {nav.e_sup}")
    print(f"Monte Carlo max |e|         {err_max}   (inside E: {np.all(err_max <= nav.e_sup)})")
    print(f"W with the filter           {dset.W.radius}")
    print(f"Monte Carlo max |w_hat|     {w_max}   (inside W: {np.all(w_max <= dset.W.radius)})")
    print(f"W with raw measurements     {raw.W.radius}  (the paper's sum of the sources)")
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
