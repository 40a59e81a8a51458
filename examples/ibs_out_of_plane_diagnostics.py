"""Out-of-plane (z) channel of the IBS station keeping: where its cold-gas firings come from.

What it shows (issue 10, session 5). ``variants``: for each JSON object of parameter overrides
on the ``zenit2`` preset (seed 1, 840 km) it runs ``steps`` control steps and prints one JSON
line: firings (radial, out of plane) over the whole run and per day after the first third of
it (the filter's start-up transient from the first lidar sample excluded), cold-gas share,
the pulse widths the MPC asks for out of plane (10/50/90/99th percentiles, s) against the
no-fire threshold, the z / v_z estimation error and true spread after the first third, W's
and E's z half-widths, the largest target rate, instants outside X and QP fallbacks; per day
the out-of-plane firings and the largest |z|, and the detumbling loop's out-of-plane reference
(largest |x_r,z| and the rms of its step-to-step change; session 7).

``frame``: the truth's one-step out-of-plane mismatch ``z+ - (A x + B u)_z`` against the J2
turn of the chaser's LVLH frame, ``omega_x rho_y T_c`` with ``omega_x = |r| a_J2.h / |h|^2``
(the out-of-plane perturbing acceleration of the chaser's own orbit), fitted by least
squares: the slope, and the mismatch's rms before and after subtracting the term.

Run: ``python examples/ibs_out_of_plane_diagnostics.py variants 2160 '{}'
'{"sensor_model": "none"}' '{"no_fire_threshold": "paper"}' ...`` (~2 s of CPU per 1000
steps and variant) or ``python examples/ibs_out_of_plane_diagnostics.py frame 1440``. The
numbers of docs/RESULTS.md (issue 10, session 5) come from it.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from proxops.astro.gravity import accel_j2
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.sim.truth.ibs import relative_state_clvlh

_TU = 60.0  # controller time unit [s]


def _mission(overrides: dict) -> IbsMission:
    return IbsMission(load_scenario(preset="zenit2", overrides={
        "parameters": overrides, "simulation": {"record_every": 1}}))


def variant(steps: int, **overrides: object) -> dict:
    """One variant: ``steps`` control steps of the ``zenit2`` preset with ``overrides``."""
    t0 = time.process_time()
    m = _mission(overrides)
    refs: list[float] = []  # the detumbling loop's out-of-plane reference, per step
    real = m.detumble_reference
    m.detumble_reference = lambda: (x_r := real(), refs.append(float(x_r[2])))[0]
    for _ in range(steps):
        m.step()
    d = m.recorder.as_dict(copy=False)
    x, xc, u = np.asarray(d["x"]), np.asarray(d["x_ctrl"]), np.asarray(d["u"])
    on = np.c_[np.asarray(d["on_time_x"]), np.asarray(d["on_time_z"])]
    k0 = steps // 3
    c = m.counters
    cg = float(c.fuel_cg_kg.sum())
    width = np.abs(u[:, 2]) / _TU**2 * m.params.t_c / (m.params.f_cg / np.asarray(d["chaser_mass"]))
    nav = m.tuning.disturbances.navigation
    out = {
        "overrides": overrides, "steps": steps, "firings": c.firings.tolist(),
        "steady_firings_per_day": [float((on[k0:, i] > 0).sum()) * 720.0 / (steps - k0)
                                   for i in (0, 1)],
        "cold_gas_share_pct": 100.0 * cg / (cg + c.fuel_ion_kg),
        "no_fire_s": m.tuning.no_fire_s,
        "z_width_percentiles_s": np.percentile(width, [10, 50, 90, 99]).round(4).tolist(),
        "steady_error_std_z_vz": (xc - x)[k0:][:, [2, 5]].std(axis=0).round(5).tolist(),
        "steady_true_std_z_vz": x[k0:][:, [2, 5]].std(axis=0).round(5).tolist(),
        "W_z_vz": m.tuning.disturbances.W.radius[[2, 5]].round(5).tolist(),
        "E_z_vz": None if nav is None else nav.e_sup[[2, 5]].round(4).tolist(),
        "max_rate_deg_s": c.max_rate_deg_s, "w_usage_max": float(c.w_usage_max.max()),
        "outside_x": c.outside_x, "qp_fallbacks": c.qp_fallbacks,
        "cpu_s": time.process_time() - t0,
    }
    day = (np.arange(steps) // 720)[: len(on)]  # whole days of 720 steps
    out["z_firings_per_day"] = np.bincount(day, weights=on[:, 1] > 0).astype(int).tolist()
    out["max_abs_z_per_day_m"] = [float(np.abs(x[day == k, 2]).max()) for k in range(day[-1] + 1)]
    if refs:
        xr = np.asarray(refs)
        out["x_r_z_abs_max_m"] = float(np.abs(xr).max())
        out["x_r_z_step_change_rms_m"] = float(np.sqrt(np.mean(np.diff(xr) ** 2)))
    print(json.dumps(out), flush=True)
    return out


def frame(steps: int) -> dict:
    """The truth's out-of-plane one-step mismatch against the J2 frame term (docstring)."""
    m = _mission({"sensor_model": "none", "navigation": "raw", "detumble_gain": 0.0})
    pred = []
    for _ in range(steps):
        r, v = m.y[0:3], m.y[3:6]
        h = np.cross(r, v)
        omega_x = np.linalg.norm(r) * float(accel_j2(r) @ h) / float(h @ h)
        rho, _ = relative_state_clvlh(m.y)
        pred.append(omega_x * rho[1] * m.params.t_c)
        m.step()
    d = m.recorder.as_dict(copy=False)
    x, ua = np.asarray(d["x"]), np.asarray(d["u_applied"]) * _TU**2
    A, B = m.tuning.design.model.A, m.tuning.design.model.B
    w = (x[1:] - (x[:-1] @ A.T + ua[:-1] @ B.T))[:, 2]
    p = np.asarray(pred[:-1])
    out = {"steps": steps, "slope": float(np.polyfit(p, w, 1)[0]),
           "rms_mismatch_m": float(np.sqrt(np.mean(w**2))),
           "rms_after_frame_term_m": float(np.sqrt(np.mean((w - p) ** 2))),
           "max_frame_term_m": float(np.abs(p).max())}
    print(json.dumps(out), flush=True)
    return out


def main(argv: list[str]) -> list[dict]:
    """``variants STEPS JSON...`` or ``frame STEPS`` (module docstring)."""
    mode = argv[0] if argv else "variants"
    n = int(argv[1]) if len(argv) > 1 else 720
    if mode == "frame":
        return [frame(n)]
    return [variant(n, **json.loads(a)) for a in argv[2:] or ["{}"]]


if __name__ == "__main__":
    main(sys.argv[1:])
