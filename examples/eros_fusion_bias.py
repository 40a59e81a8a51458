"""Where does a constellation's fused gravity bias come from? (thesis (6.56)-(6.57))

What it shows: for one coefficient (default S22) of a constellation run
(``proxops run eros --navigation ukf --satellites N``, which writes
``fusion_inputs.parquet``), how each satellite's own estimate, its 1-sigma and its
inverse-variance weight make the fused error, and which satellites moved it.

Every orbit-MPC period k the fusion (6.56)-(6.57) gives F_k = Σ_ι w_ι,k m_ι,k with
w_ι,k = σ_ι,k^-2 / Σ σ^-2, and writes F_k back into every filter, so satellite ι's next
pre-fusion mean is m_ι,k+1 = F_k + d_ι,k+1: the common fused prior plus its own one-period
update d. Hence, exactly,

    F_k+1 - F_k = Σ_ι w_ι,k+1 d_ι,k+1,

and the change of the fused error over a window is the sum over satellites of their
weighted updates ("push", in percent of |C|). Printed per satellite at each ``--at-days``:
the signed pre-fusion error (m - C) / |C| [%], its 1-sigma [%], its weight, w·e (the
contributions that add up to the fused error), e / σ; the fused error beside the 1-sigma
(Σ σ^-2)^-1/2 that inverse-variance weighting implies if the satellites' errors were
independent; per window between consecutive ``--at-days``, each satellite's push and the
correlation of the satellites' updates d (independent errors: ~0); and, fitted over the
window, each satellite's update as d = α + β F_prev (its filter pulls the fused value towards
its own attractor -α/β at the rate -β per period; r2 the share of the update's variance the
fit explains), with the fixed point
Σ w α / -Σ w β that those pulls predict for the fused error, beside the fused error's mean,
standard deviation and range over the window.

    python examples/eros_fusion_bias.py RUN_FOLDER [--coef S22] [--at-days 1.5,4,6]
        [--figure fusion_S22.png] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def load(folder: Path, coef: str) -> dict:
    """Pre-fusion means / 1-sigma of ``coef`` as (n_fusions, n_sat) arrays, in percent of
    |C| relative to the truth, the fusion times [s] and the satellites' orbits."""
    import pyarrow.parquet as pq

    from proxops.astro.smallbody.eros import ErosModel

    tab = pq.read_table(folder / "fusion_inputs.parquet").to_pydict()
    if coef not in tab:
        raise SystemExit(f"coef = {coef}: not a column of fusion_inputs.parquet")
    sat = np.asarray(tab["satellite"])
    n_sat = int(sat.max()) + 1
    n_f = sat.size // n_sat
    f = ErosModel().gravity
    c_true = (f.C if coef[0] == "C" else f.S)[int(coef[1]), int(coef[2])]
    m = np.asarray(tab[coef]).reshape(n_f, n_sat)
    s = np.asarray(tab[f"{coef}_sigma"]).reshape(n_f, n_sat)
    summ = json.loads((folder / "summary.json").read_text())
    orbits = [(p["a0_km"], p["inclination_deg"]) for p in summ.get("satellites", [])]
    return {"t_s": np.asarray(tab["t_s"])[::n_sat], "e": 100 * (m - c_true) / abs(c_true),
            "sigma": 100 * s / abs(c_true), "orbits": orbits or [(None, None)] * n_sat}


def analyse(d: dict, at_days: list[float]) -> dict:
    """The tables of the module docstring from :func:`load`'s arrays."""
    t_d, e, sig = d["t_s"] / 86400.0, d["e"], d["sigma"]
    w = sig**-2.0 / (sig**-2.0).sum(axis=1, keepdims=True)  # (6.57)
    fused = (w * e).sum(axis=1)  # (6.56), in percent: the fused error
    upd = e[1:] - fused[:-1, None]  # d_ι,k+1 = m_ι,k+1 - F_k
    idx = [int(np.argmin(np.abs(t_d - a))) for a in at_days]
    out: dict = {"at": [], "windows": []}
    for k in idx:
        out["at"].append({
            "t_days": float(t_d[k]), "fused_error_pct": float(fused[k]),
            "ivw_independent_sigma_pct": float((sig[k] ** -2.0).sum() ** -0.5),
            "satellites": [{"a0_km": a, "inclination_deg": i, "error_pct": float(e[k, j]),
                            "sigma_pct": float(sig[k, j]), "weight": float(w[k, j]),
                            "contribution_pp": float(w[k, j] * e[k, j]),
                            "error_over_sigma": float(e[k, j] / sig[k, j])}
                           for j, (a, i) in enumerate(d["orbits"])]})
    for k0, k1 in zip([0, *idx[:-1]], idx):
        if k1 <= k0:
            continue
        sl = slice(k0, k1)  # updates k0+1 .. k1 (upd row r is fusion r+1)
        push = (w[k0 + 1:k1 + 1] * upd[sl]).sum(axis=0)
        cor = np.corrcoef(upd[sl].T)
        off = cor[~np.eye(cor.shape[0], dtype=bool)]
        fits = []
        for j in range(e.shape[1]):
            beta, alpha = np.polyfit(fused[k0:k1], upd[sl, j], 1)
            res = upd[sl, j] - (alpha + beta * fused[k0:k1])
            r2 = 1.0 - res.var() / upd[sl, j].var() if upd[sl, j].var() > 0 else 1.0
            fits.append({"alpha_pp": float(alpha), "beta": float(beta), "r2": float(r2),
                         "attractor_pct": float(-alpha / beta) if beta < 0 else None})
        wm = w[k0 + 1:k1 + 1].mean(axis=0)
        a_ = np.array([f["alpha_pp"] for f in fits])
        b_ = np.array([f["beta"] for f in fits])
        out["windows"].append({
            "from_days": float(t_d[k0]), "to_days": float(t_d[k1]),
            "fused_change_pp": float(fused[k1] - fused[k0]),
            "push_pp": push.tolist(), "push_sum_pp": float(push.sum()),
            "update_correlation_mean": float(off.mean()),
            "update_correlation_min_max": [float(off.min()), float(off.max())],
            "pull_fits": fits,
            "predicted_fixed_point_pct": (float(-(wm @ a_) / (wm @ b_)) if wm @ b_ < 0
                                          else None),
            "fused_mean_pct": float(fused[k0:k1 + 1].mean()),
            "fused_sd_pp": float(fused[k0:k1 + 1].std()),
            "fused_min_max_pct": [float(fused[k0:k1 + 1].min()), float(fused[k0:k1 + 1].max())]})
    out["fused_series"] = {"t_days": t_d, "fused": fused, "e": e, "w": w}
    return out


def figure(d: dict, res: dict, coef: str, path: Path) -> None:
    """Per-satellite pre-fusion errors and the fused one, the weights, the cumulative push."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = res["fused_series"]
    t, e, w, fused = s["t_days"], s["e"], s["w"], s["fused"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    labels = [f"{a:g} km, {i:g} deg" if a is not None else f"sat {j}"
              for j, (a, i) in enumerate(d["orbits"])]
    cum = np.vstack([np.zeros(e.shape[1]),
                     np.cumsum(w[1:] * (e[1:] - fused[:-1, None]), axis=0)])
    for j, lab in enumerate(labels):
        ax[0].plot(t, e[:, j], lw=0.6, label=lab)
        ax[1].plot(t, w[:, j], lw=0.8, label=lab)
        ax[2].plot(t, cum[:, j], lw=0.8, label=lab)
    ax[0].plot(t, fused, "k", lw=1.4, label="fused (6.56)")
    ax[0].set_ylim(-15, 15)
    ax[0].axhline(0.0, color="0.5", lw=0.5)
    ax[0].set_ylabel(f"{coef}: (m - C) / |C| [%]")
    ax[1].set_ylabel("weight (6.57)")
    ax[2].set_ylabel("cumulative push Σ w d [pp]")
    ax[2].set_xlabel("time [days]")
    ax[0].legend(fontsize=7, ncol=4)
    ax[0].set_title(f"{coef} before each fusion, per satellite, and the fused estimate")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path)
    p.add_argument("--coef", default="S22")
    p.add_argument("--at-days", default="1.5,4")
    p.add_argument("--figure", type=Path, default=None)
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args(argv)
    try:
        at = sorted(float(v) for v in a.at_days.split(","))
    except ValueError:
        raise SystemExit(f"--at-days = {a.at_days}: must be comma-separated days") from None
    if not (a.folder / "fusion_inputs.parquet").exists():
        raise SystemExit(f"folder = {a.folder}: no fusion_inputs.parquet (a constellation run "
                         "of proxops run eros --satellites 3|6|9 writes one)")
    d = load(a.folder, a.coef)
    res = analyse(d, at)
    if a.figure:
        figure(d, res, a.coef, a.figure)
    res.pop("fused_series")
    text = json.dumps(res, indent=1)
    if a.json:
        a.json.write_text(text + "\n")
    print(text)
    return res


if __name__ == "__main__":
    main(sys.argv[1:])
