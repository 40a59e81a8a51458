"""Summarize the diagnostic records of run.py (one line per record and per 6-h window).

    python docs/results/eros-mpc-adapt-orbit-diag/analyse.py A.npz B.npz [--json OUT]
"""
from __future__ import annotations

import json
import sys

import numpy as np


def summary(path: str) -> dict:
    d = np.load(path)
    t = d["t"] / 3600.0
    dR = np.abs(d["dR"])
    pos = d["pos"]
    est = d["rad_est_err"]  # |r_hat| - a_ref: what the MPC steers
    q = np.sqrt(d["q"])  # 1-sigma per step of the adapted MEE process noise
    p = np.sqrt(d["p"])
    da4, da15 = d["da4"], d["da15"]
    tc = d["truth_coef"]
    names = list(d["names"])
    coef_err = 100 * np.abs(d["coef"] - tc) / np.abs(tc)
    win = [(0, 6), (6, 12), (12, 24), (24, 36), (36, 48)]
    out = {"file": path, "windows_h": win, "per_window": []}
    for a, b in win:
        m = (t > a) & (t <= b)
        if not m.any():
            continue
        out["per_window"].append({
            "dR_mean_m": float(dR[m].mean()),
            "est_radius_err_mean_abs_m": float(np.abs(est[m]).mean()),
            "nav_radial_err_mean_abs_m": float(np.abs(pos[m, 0]).mean()),
            "nav_pos_err_mean_m": float(np.linalg.norm(pos[m], axis=1).mean()),
            "q_p_sd_m": float(np.median(q[m, 0])), "q_fg_sd": float(np.median(q[m, 1:3])),
            "q_L_sd": float(np.median(q[m, 5])),
            "P_p_sd_m": float(np.median(p[m, 0])),
            "nu_pix_rms": float(np.nanmean(d["nu_pix"][m] ** 2) ** 0.5),
            "nu_rng_rms": float(np.nanmean(d["nu_rng"][m] ** 2) ** 0.5),
            "da15_radial_rms": float(np.sqrt(np.mean(da15[m, 0] ** 2))),
            "da15_tangential_rms": float(np.sqrt(np.mean(da15[m, 1] ** 2))),
            "da4_radial_rms": float(np.sqrt(np.mean(da4[m, 0] ** 2))),
            "da4_tangential_rms": float(np.sqrt(np.mean(da4[m, 1] ** 2))),
            "da15_radial_mean": float(np.mean(da15[m, 0])),
            "u_rms": float(np.sqrt(np.mean(np.sum(d["u"][m] ** 2, axis=1)))),
            "coef_err_pct_end": {n: float(coef_err[m][-1, i]) for i, n in enumerate(names)
                                 if n in ("C20", "C22", "S22", "C31", "C33", "S31", "S33")},
        })
    # correlation of the truth radius error with the estimate's radius error and with the
    # radial field error (over the whole run after the first 6 h)
    m = t > 6
    out["corr_dR_vs_est_radius_err"] = float(np.corrcoef(d["dR"][m], est[m])[0, 1])
    out["corr_dR_vs_da15_radial"] = float(np.corrcoef(d["dR"][m], da15[m, 0])[0, 1])
    out["dR_minus_est_err_rms_m"] = float(np.sqrt(np.mean((d["dR"][m] - est[m]) ** 2)))
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    dest = None
    if "--json" in args:
        i = args.index("--json")
        dest = args[i + 1]
        del args[i:i + 2]
    res = [summary(p) for p in args]
    txt = json.dumps(res, indent=1)
    print(txt)
    if dest:
        open(dest, "w").write(txt + "\n")
