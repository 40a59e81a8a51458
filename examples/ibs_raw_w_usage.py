"""Raw navigation's W (issue 10): which component of the one-step mismatch exceeds W, when, and
why.

What it shows. With ``navigation = "raw"`` the MPC is fed the lidar sample itself,
``x_c = x + v`` (``v`` the sensor error, bounded by ``h_v``), so the mismatch it sees is
``w_hat = x_c+ - (A x_c + B u) = w + v+ - A v``, with ``w = x+ - (A x + B u)`` the truth's own
mismatch. The paper's W (Sec. 4.4.4, the ``sensors`` source) counts the sensor bound once,
``h_v``, but ``v+ - A v`` reaches ``h_v + |A| h_v`` (two independent samples; ``|A| ~ I`` plus
the HCW coupling of velocity into position over T_c). The script runs ``steps`` control steps
of the ``zenit2`` preset with the raw measurement (and the given parameter overrides), then from
the recorded true / measured / fed states and the commands it splits every step's ``w_hat``
into ``w`` and ``v+ - A v`` and prints one JSON line: per component the largest
``|w_hat| / W``, ``|w| / W_process``, ``|v+ - A v| / h_v``, the fraction of steps with
``|w_hat| > W``, the first such step, and the largest ``|w_hat|`` over the corrected bound
``W + |A| h_v`` (the sensing term derived for a raw measurement).

Run: ``python examples/ibs_raw_w_usage.py 720 '{}'`` (the default per-axis drag bound) and
``... 720 '{"w_drag_axes": "norm"}'`` (~6 s of CPU each).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission


def usage(steps: int, overrides: dict) -> dict:
    """Run the raw loop for ``steps`` steps and decompose its one-step mismatch (module doc)."""
    t0 = time.process_time()
    m = IbsMission(load_scenario(preset="zenit2", overrides={
        "parameters": {"navigation": "raw", **overrides},
        "simulation": {"record_every": 1}}))
    for _ in range(steps):
        m.step()
    d = m.recorder.as_dict(copy=False)
    x, xm, xc, u = (np.asarray(d[k]) for k in ("x", "x_meas", "x_ctrl", "u"))
    ds = m.tuning.disturbances
    A, B = m.tuning.design.model.A, m.tuning.design.model.B
    W, W_proc = ds.W.radius, ds.process_half_widths
    h_v = ds.source("sensors").half_widths(m.params.time_unit)
    v = xm - x
    w_hat = xc[1:] - (xc[:-1] @ A.T + u[:-1] @ B.T)
    w = x[1:] - (x[:-1] @ A.T + u[:-1] @ B.T)
    s = v[1:] - v[:-1] @ A.T
    W_fix = W + np.abs(A) @ h_v
    over = np.abs(w_hat) > W
    first = [int(np.argmax(over[:, i])) + 1 if over[:, i].any() else None for i in range(6)]
    return {
        "overrides": overrides, "steps": steps, "navigation": m.params.navigation,
        "w_drag_axes": m.params.w_drag_axes,
        "W": W.tolist(), "W_process": W_proc.tolist(), "h_v": h_v.tolist(),
        "w_hat_over_W_max": (np.abs(w_hat) / W).max(axis=0).tolist(),
        "w_truth_over_W_process_max": (np.abs(w) / W_proc).max(axis=0).tolist(),
        "sensing_over_h_v_max": (np.abs(s) / h_v).max(axis=0).tolist(),
        "sensing_bound_over_h_v": ((h_v + np.abs(A) @ h_v) / h_v).tolist(),
        "fraction_of_steps_over_W": over.mean(axis=0).tolist(),
        "first_step_over_W": first,
        "w_hat_over_W_plus_absA_h_v_max": (np.abs(w_hat) / W_fix).max(axis=0).tolist(),
        "split_check_max": float(np.max(np.abs(w_hat - (w + s)))),  # w_hat = w + v+ - A v
        "mission_w_usage_max": m.counters.w_usage_max.tolist(),
        "outside_x": m.counters.outside_x, "cpu_s": time.process_time() - t0,
    }


def main(argv: list[str]) -> list[dict]:
    steps = int(argv[0]) if argv else 720
    rows = []
    for text in argv[1:] or ["{}"]:
        rows.append(usage(steps, json.loads(text)))
        print(json.dumps(rows[-1]), flush=True)
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
