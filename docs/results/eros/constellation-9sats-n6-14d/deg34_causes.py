"""Why do C31 / S31 / C40 of the constellations stay above 20 %?  Three causes, measured.

1. **Fusion** (thesis (6.56)-(6.57)): from a run's ``fusion_inputs.parquet`` (every
   orbit-MPC period, each member's pre-fusion mean and 1-sigma), the exact decomposition of
   the fused error's change into the members' weighted one-period updates ("push",
   ``examples/eros_fusion_bias.py``), summed over windows: if one heavily weighted member's
   push makes the fused error while the others pull back (S22 of 6 satellites at 4 d), the
   fusion passes on that member's bias; if every member pushes the same sign, the cause is
   common to all filters. Also each member's mean update over the window (unweighted: where
   its own filter wants the coefficient), its error / own sigma at the end, the largest weight.
2. **Aliasing** of degrees 5-15 into 3-4: along each member's circular orbit (a0, i0; Omega
   = omega = nu = 0, the runs' initial orbits; Keplerian, rotating frame A) sampled every
   ``--dt`` s over ``--days``, the least-squares fit of the normalized degree 2..n
   coefficients to NEAR15A's degree 2..15 acceleration (point mass removed; an independent
   computation, not the UKF): per member, and stacked over all members (the field a perfect
   fusion of noise-free members would learn). A degree-n fit of the degree-n truth alone is
   exact (asserted). The error of the fitted coefficient [% of |NEAR15A|] is the aliasing a
   perfect estimator of the filter's model would make on these tracks.
3. **Observability** on the same tracks: from the stacked degree-n normal matrix, each
   coefficient's formal 1-sigma for a unit acceleration noise, relative to |coefficient| (a
   ratio between coefficients, not an absolute sigma), and its largest |correlation| with
   another coefficient; beside, the run's own fused 1-sigma (the filters' view).

    python deg34_causes.py RUN [RUN ...] [--coefs C31,S31,C40] [--at-days 4]
        [--degrees 4,6] [--days 14] [--dt 120] --json out.json
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from proxops.astro.gravity_sh import sh_acceleration, sh_acceleration_partials
from proxops.astro.mee import rv_from_mee
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation.eros_filters import coefficient_layout
from proxops.scenarios.eros.constellation import CONSTELLATIONS

sys.path.insert(0, str(Path(__file__).resolve().parents[4] / "examples"))
from eros_fusion_bias import load

EROS = ErosModel()
F = EROS.gravity


def true_coef(name: str) -> float:
    return float((F.C if name[0] == "C" else F.S)[int(name[1]), int(name[2])])


def fusion_part(folder: Path, coefs: list[str], at_days: float) -> dict:
    """Section 1 of the docstring for one run folder."""
    out = {}
    for c in coefs:
        d = load(folder, c)
        t, e, sig = d["t_s"] / 86400.0, d["e"], d["sigma"]
        w = sig**-2.0 / (sig**-2.0).sum(axis=1, keepdims=True)  # (6.57)
        fused = (w * e).sum(axis=1)  # (6.56)
        upd = e[1:] - fused[:-1, None]  # d_k+1 = m_k+1 - F_k
        wpush = w[1:] * upd  # F_k+1 - F_k = sum_i w_i,k+1 d_i,k+1 (exact)
        k0 = int(np.argmin(np.abs(t - at_days)))
        rows = []
        for j, (a0, inc) in enumerate(d["orbits"]):
            rows.append({"a0_km": a0, "inclination_deg": inc,
                         "push_0_to_at_pp": float(wpush[:k0, j].sum()),
                         "push_at_to_end_pp": float(wpush[k0:, j].sum()),
                         "mean_update_at_to_end_pp": float(upd[k0:, j].mean()),
                         "weight_mean_at_to_end": float(w[k0 + 1:, j].mean()),
                         "error_end_pct": float(e[-1, j]), "sigma_end_pct": float(sig[-1, j]),
                         "error_over_sigma_end": float(e[-1, j] / sig[-1, j])})
        late = np.array([r["push_at_to_end_pp"] for r in rows])
        top = int(np.argmax(np.abs(late)))
        out[c] = {"t_end_days": float(t[-1]), "at_days": float(t[k0]),
                  "fused_at_pct": float(fused[k0]), "fused_end_pct": float(fused[-1]),
                  "fused_mean_at_to_end_pct": float(fused[k0:].mean()),
                  "ivw_sigma_end_pct": float((sig[-1] ** -2.0).sum() ** -0.5),
                  "push_at_to_end_sum_pp": float(late.sum()),
                  "largest_push_member": top,
                  "largest_push_share_of_abs": float(abs(late[top]) / np.abs(late).sum()),
                  "members_pushing_same_sign_as_sum": int((np.sign(late) == np.sign(late.sum()))
                                                          .sum()),
                  "members_mean_update_same_sign": int((np.sign([r["mean_update_at_to_end_pp"]
                                                                 for r in rows])
                                                        == np.sign(late.sum())).sum()),
                  "members": rows}
    return out


def track(a_km: float, inc_deg: float, days: float, dt: float) -> np.ndarray:
    """Positions in frame A along the circular Keplerian orbit (a, i0, Omega = omega = nu = 0)."""
    n = np.sqrt(F.mu / (a_km * 1e3) ** 3)
    mee0 = np.array([a_km * 1e3, 0.0, 0.0, np.tan(np.radians(inc_deg) / 2), 0.0, 0.0])
    out = []
    for tk in np.arange(dt, days * 86400 + 1e-6, dt):
        m = mee0.copy()
        m[5] = n * tk  # circular: true longitude L = n t
        r, _ = rv_from_mee(m, F.mu)
        out.append(asteroid_dcm(tk, EROS.omega, EROS.phase) @ r)
    return np.array(out)


def design(rA: np.ndarray, nmax: int) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Names, the partials d a / d coef (3k x p) and NEAR15A's degree 2..15 acceleration."""
    cidx, sidx = coefficient_layout(nmax)
    names = [f"C{i}{j}" for i, j in cidx] + [f"S{i}{j}" for i, j in sidx]
    B = np.vstack([sh_acceleration_partials(r, F.mu, F.radius, cidx, sidx) for r in rA])
    a15 = np.concatenate([sh_acceleration(r, F.mu, F.radius, F.C, F.S, 2, 15) for r in rA])
    an = np.concatenate([sh_acceleration(r, F.mu, F.radius, F.C, F.S, 2, nmax) for r in rA])
    return names, B, np.stack([a15, an], axis=1)


def aliasing_part(n_sat: int, coefs: list[str], degrees: list[int], days: float,
                  dt: float) -> dict:
    """Sections 2 and 3 of the docstring for the n_sat constellation's orbits."""
    radii, incs = CONSTELLATIONS[n_sat]
    tracks = [track(a, i, days, dt) for a, i in zip(radii, incs)]
    out: dict = {}
    for nmax in degrees:
        per, Bs, As = [], [], []
        for (a, i), rA in zip(zip(radii, incs), tracks):
            names, B, A = design(rA, nmax)
            c, *_ = np.linalg.lstsq(B, A, rcond=None)
            exact = max(abs(c[names.index(k), 1] - true_coef(k)) / abs(true_coef(k))
                        for k in coefs)
            assert exact < 1e-7, exact  # the degree-n truth alone: fitted exactly
            per.append({"a0_km": a, "inclination_deg": i, **{
                k: float(100 * (c[names.index(k), 0] - true_coef(k)) / abs(true_coef(k)))
                for k in coefs}})
            Bs.append(B)
            As.append(A)
        B, A = np.vstack(Bs), np.vstack(As)
        c, *_ = np.linalg.lstsq(B, A, rcond=None)
        cov = np.linalg.inv(B.T @ B)  # unit acceleration noise
        sd = np.sqrt(np.diag(cov))
        cor = cov / np.outer(sd, sd)
        obs = {}
        for k in coefs:
            q = names.index(k)
            row = np.abs(cor[q]).copy()
            row[q] = 0.0
            obs[k] = {"rel_formal_sigma": float(sd[q] / abs(true_coef(k))),
                      "max_abs_correlation": float(row.max()),
                      "most_correlated_with": names[int(row.argmax())]}
        out[f"degree_{nmax}"] = {
            "per_member_pct": per,
            "stacked_pct": {k: float(100 * (c[names.index(k), 0] - true_coef(k))
                                     / abs(true_coef(k))) for k in coefs},
            "observability": obs}
    return out


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--coefs", default="C31,S31,C40")
    p.add_argument("--at-days", type=float, default=4.0)
    p.add_argument("--degrees", default="4,6")
    p.add_argument("--days", type=float, default=14.0)
    p.add_argument("--dt", type=float, default=120.0)
    p.add_argument("--json", type=Path, required=True, help="where the results are written")
    a = p.parse_args(argv)
    coefs = a.coefs.split(",")
    degrees = [int(x) for x in a.degrees.split(",")]
    res: dict = {"fusion": {}, "aliasing": {}}
    sizes = set()
    for run in a.runs:
        res["fusion"][str(run)] = fusion_part(run, coefs, a.at_days)
        sizes.add(len(json.loads((run / "summary.json").read_text())["satellites"]))
    for n in sorted(sizes | {3, 6, 9}):
        res["aliasing"][str(n)] = aliasing_part(n, coefs, degrees, a.days, a.dt)
    a.json.write_text(json.dumps(res, indent=1) + "\n")
    print(f"{a.json}: {len(a.runs)} runs, constellations {sorted(res['aliasing'])}")
    return res


if __name__ == "__main__":
    main()
