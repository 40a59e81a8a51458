"""Where the extra cold gas of an off-centre target COM goes (issue 10, session 6).

What it shows. With the target's centre of mass at ``d`` from the cylinder's centre the beam
puts ``M_C + F x d`` on the target; ``F`` is along -y of CLVLH (~0.165 N), so ``F x d`` is the
torque of a chaser offset of ``|d|`` metres, fixed in the body and turning with it. For each
offset given, the script runs ``steps`` control steps of the ``zenit2`` preset (seed 1) and
prints one JSON line: cold gas per thruster (kg) and share, the firings, the torque ``F x d``
and its CLVLH components, the detumbling loop's reference ``x_r`` (radial / out-of-plane:
mean, standard deviation and the rms of its step-to-step change), the rms of the commanded
radial / out-of-plane acceleration, and, per 6-hour block, the cold gas against the rms
change of ``x_r`` in the block (their correlation coefficient), the largest target rate.

Run: ``python examples/ibs_com_offset_cold_gas.py 2160 '[0,0,0]' '[0,0,1]' '[1,0,1]'``
(~5 s of CPU per 1000 steps and offset). Extra parameter overrides (JSON object) may follow
an offset after a ``+``: ``'[0,0,1]+{"detumble_gain": 0}'``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from proxops.astro.constants import G0
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission
from proxops.sim.truth.ibs import beam_geometry

_TU = 60.0
_BLOCK = 180  # control steps per 6-hour block


def variant(steps: int, offset: list[float], overrides: dict | None = None) -> dict:
    """Run ``steps`` steps with the COM at ``offset`` (body axes, m); see the module doc."""
    t0 = time.process_time()
    m = IbsMission(load_scenario(preset="zenit2", overrides={
        "parameters": {"target_com_offset": list(map(float, offset)), **(overrides or {})},
        "simulation": {"record_every": 1}}))
    refs, fxd = [], []
    real = m.tuning.mpc.set_reference

    def capture(x_r):
        refs.append(np.array(x_r, dtype=float))
        return real(x_r)

    m.tuning.mpc.set_reference = capture
    d = np.asarray(offset, dtype=float)
    for _ in range(steps):
        _, _, R_cb = beam_geometry(m.y)
        f_b, _ = m.truth.beam_force_torque(m.y)
        fxd.append(np.cross(f_b, R_cb.T @ d))  # F x d in CLVLH (the torque's COM part)
        m.step()
    rec = m.recorder.as_dict(copy=False)
    c = m.counters
    fuel = c.fuel_ion_kg + float(c.fuel_cg_kg.sum())
    u = np.asarray(rec["u"]) / _TU**2
    on = np.c_[np.asarray(rec["on_time_x"]), np.asarray(rec["on_time_z"])]
    cg_step = on * m.params.f_cg / (G0 * m.params.isp_cg)  # kg per step and thruster
    fxd = np.asarray(fxd)
    out: dict = {"offset_m": d.tolist(), "overrides": overrides or {}, "steps": steps,
                 "cold_gas_kg": c.fuel_cg_kg.tolist(),
                 "cold_gas_share_pct": 100.0 * float(c.fuel_cg_kg.sum()) / fuel,
                 "firings": c.firings.tolist(),
                 "fxd_rms_N_m": np.sqrt((fxd**2).mean(axis=0)).tolist(),
                 "fxd_mean_N_m": fxd.mean(axis=0).tolist(),
                 "u_rms_radial_z_m_s2": np.sqrt((u[:, [0, 2]] ** 2).mean(axis=0)).tolist(),
                 "max_target_rate_deg_s": c.max_rate_deg_s,
                 "outside_x": c.outside_x, "qp_fallbacks": c.qp_fallbacks}
    if refs:
        xr = np.asarray(refs)[:, [0, 2]]
        dxr = np.diff(xr, axis=0)
        out.update({"x_r_mean_m": xr.mean(axis=0).tolist(), "x_r_std_m": xr.std(axis=0).tolist(),
                    "x_r_step_change_rms_m": np.sqrt((dxr**2).mean(axis=0)).tolist()})
        nb = (len(dxr) // _BLOCK)
        if nb >= 3:
            blk_cg = cg_step[1:nb * _BLOCK + 1].reshape(nb, _BLOCK, 2).sum(axis=(1, 2))
            blk_dxr = np.sqrt((dxr[:nb * _BLOCK] ** 2).reshape(nb, _BLOCK, 2).sum(axis=2)
                              .mean(axis=1))
            out["block_cold_gas_kg"] = blk_cg.tolist()
            out["block_x_r_change_rms_m"] = blk_dxr.tolist()
            out["block_correlation"] = float(np.corrcoef(blk_cg, blk_dxr)[0, 1])
    out["cpu_s"] = time.process_time() - t0
    return out


def main(argv: list[str]) -> list[dict]:
    steps = int(argv[0]) if argv else 2160
    rows = []
    for text in argv[1:] or ["[0,0,0]", "[0,0,1]"]:
        off, _, extra = text.partition("+")
        rows.append(variant(steps, json.loads(off), json.loads(extra) if extra else None))
        print(json.dumps(rows[-1]), flush=True)
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
