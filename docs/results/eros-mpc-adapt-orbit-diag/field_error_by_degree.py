"""Split the radial / tangential acceleration error of the orbit filter's field (run.py's
``coef`` records) by degree, on the nominal circular orbit (34 km, i0 from the record's run,
Keplerian phase n t; the real orbit is held within ~60 m of it), in RTN.

    python docs/results/eros-mpc-adapt-orbit-diag/field_error_by_degree.py A.npz [B.npz]
        [--inclination 90] [--json OUT]
"""
from __future__ import annotations

import json
import sys

import numpy as np

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.smallbody import ErosModel, asteroid_dcm

args = sys.argv[1:]
dest = None
inc = 90.0
if "--json" in args:
    i = args.index("--json")
    dest = args[i + 1]
    del args[i:i + 2]
if "--inclination" in args:
    i = args.index("--inclination")
    inc = float(args[i + 1])
    del args[i:i + 2]
eros = ErosModel()
f = eros.gravity
mu, Re = f.mu, f.radius
a = 34e3
n = np.sqrt(mu / a**3)
res = []
for path in args:
    d = np.load(path)
    names = list(d["names"])
    t = d["t"]
    coef = d["coef"]
    sel = np.arange(0, t.size, 10)  # every 6 min
    out = {}
    for deg in (2, 3, 4):
        ar, at = [], []
        for k in sel:
            C, S = np.zeros((5, 5)), np.zeros((5, 5))
            for i, nm in enumerate(names):
                nn, mm = int(nm[1]), int(nm[2])
                if nn != deg:
                    continue
                err = coef[k, i] - d["truth_coef"][i]
                if nm[0] == "C":
                    C[nn, mm] = err
                else:
                    S[nn, mm] = err
            mee = np.array([a, 0, 0, np.tan(np.radians(inc) / 2), 0, n * t[k]])
            r, v = rv_from_mee(mee, mu)
            R_IA = asteroid_dcm(t[k], eros.omega, eros.phase)
            da = rtn_dcm(r, v) @ (R_IA.T @ sh_acceleration(R_IA @ r, mu, Re, C, S, deg, deg))
            ar.append(da[0])
            at.append(da[1])
        ar, at = np.array(ar), np.array(at)
        th = t[sel] / 3600.0
        for lo, hi in ((0, 24), (24, 48)):
            m = (th > lo) & (th <= hi)
            out[f"deg{deg}_h{lo}-{hi}"] = {"radial_rms": float(np.sqrt(np.mean(ar[m] ** 2))),
                                         "radial_mean": float(ar[m].mean()),
                                         "tangential_rms": float(np.sqrt(np.mean(at[m] ** 2)))}
    res.append({"file": path, "by_degree": out})
txt = json.dumps(res, indent=1)
print(txt)
if dest:
    open(dest, "w").write(txt + "\n")
