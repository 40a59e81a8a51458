"""What the out-of-plane control can cost at Eros (thesis Table 6.4, notes ch. 6 Sec. 4.3).

Table 6.4: with Δu_n free the thesis's learning MPC spends 1.8458 / 2.4677 / 2.4366 / 1.4218 /
1.8441 kg at i0 = 30 / 60 / 90 / 120 / 150 deg against 1.7962 / 1.3505 / 1.3926 / 1.3392 /
1.7338 kg with Δu_n = 0 (+0.05 / +1.12 / +1.04 / +0.08 / +0.11 kg).

What it shows. Part 1 (always; independent of the loop): along the frozen-plane circular 34 km
orbit of notes 6.4 (4x4 NEAR15A field, 14 days), the propellant of the in-plane feed-forward
(6.29), of cancelling the whole inhomogeneous gravity [a_r, a_t, a_n], and the difference, i.e.
what an out-of-plane control that rejects the normal gravity completely would add. Fuel m0 /
(g0 Isp) ∫ ||u||_2 dt (notes P29).

Part 2 (``--runs DIR ...``): for `proxops run eros` result folders (their timeseries.parquet),
mean |u_r|, |u_t|, |u_n|, the fuel with and without the u_n component, the inclination
2 atan(sqrt(h^2 + k^2)) of the navigation estimate at the start and end, the lever of u_n
on the tracked f, g relative to u_t's (GVE (2.8): ~ e) beside the measured |u_n| / |u_t|,
and the correlation of u_n with -a_n (the 4x4 normal gravity at the logged estimate).

    python examples/eros_out_of_plane_budget.py [--runs RUN_DIR ...]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.scenarios.eros.gnc_models import Asteroid, gravity_rtn

M0, G0, ISP = 1000.0, 9.8066, 2900.0
INCLINATIONS = (30, 60, 90, 120, 150)
THESIS_6_4 = {30: (1.7962, 1.8458), 60: (1.3505, 2.4677), 90: (1.3926, 2.4366),
              120: (1.3392, 1.4218), 150: (1.7338, 1.8441)}  # (u_n nullified, u_n free) [kg]


def _fuel(u_norm: np.ndarray, step: float) -> float:
    # m_F = m0 / (g0 Isp) ∫ ||u|| dt (6.60), trapezoid
    return M0 / (G0 * ISP) * step * float(u_norm.sum() - 0.5 * (u_norm[0] + u_norm[-1]))


def gravity_budget(inclination_deg: float, days: float = 14.0, step: float = 120.0
                   ) -> dict[str, float]:
    """Feed-forward propellant [kg] along the frozen-plane reference: in-plane (6.29) and full."""
    field = load_near15a()
    ast = Asteroid(field.mu, field.radius, 2.0 * np.pi / (5.27 * 3600.0))
    f4 = field.truncated(4)
    n = np.sqrt(field.mu / 34e3**3)
    h = np.tan(np.radians(inclination_deg) / 2)
    t = np.arange(0.0, days * 86400.0 + 0.5 * step, step)
    a = np.array([gravity_rtn(ti, np.array([34e3, 0, 0, h, 0, n * ti]), field.mu, field.radius,
                              f4.C, f4.S, 4, ast.omega, 0.0) for ti in t])
    inplane = _fuel(np.hypot(a[:, 0], a[:, 1]), step)
    full = _fuel(np.linalg.norm(a, axis=1), step)
    nul, free = THESIS_6_4[int(inclination_deg)]
    return {"inclination_deg": inclination_deg, "inplane_kg": round(inplane, 4),
            "full_kg": round(full, 4), "cancel_a_n_adds_kg": round(full - inplane, 4),
            "mean_abs_a_n": float(np.abs(a[:, 2]).mean()),
            "thesis_free_minus_nullified_kg": round(free - nul, 4)}


def run_controls(run_dir: str | Path, with_lever: bool = True) -> dict[str, float]:
    """Control statistics of one `proxops run eros` folder (its timeseries.parquet); with
    ``with_lever`` also the u_n lever on (f, g) and the correlation of u_n with -a_n."""
    from proxops.sim.recorder import read_parquet

    d = read_parquet(Path(run_dir) / "timeseries.parquet")
    u, mee, t = np.asarray(d["u_O"]), np.asarray(d["mee"]), np.asarray(d["t"])
    dt = float(np.median(np.diff(t)))
    inc = np.degrees(2 * np.arctan(np.hypot(mee[:, 3], mee[:, 4])))
    # the loop log holds u every 36 s (piecewise constant): m_F = m0/(g0 Isp) Σ ||u|| Δt
    k = M0 / (G0 * ISP) * dt
    out = {"run": str(run_dir), "mean_abs_u_rtn": np.abs(u).mean(axis=0).tolist(),
           "fuel_kg": k * float(np.linalg.norm(u, axis=1).sum()),
           "fuel_without_u_n_kg": k * float(np.hypot(u[:, 0], u[:, 1]).sum()),
           "inclination_start_end_deg": [float(inc[0]), float(inc[-1])]}
    if with_lever:
        out.update(_lever(t, mee, u))
    return out


def _lever(t: np.ndarray, mee: np.ndarray, u: np.ndarray, every: int = 10) -> dict:
    # How much u_n can do for the tracked states: (6.46) weights p, f, g only, and in the GVE
    # (2.8) u_n reaches f, g only through -g q / w and f q / w (q = h sin L - k cos L), i.e. in
    # proportion to e, against ~2 for u_t. Also: does u_n follow -a_n (the 4x4 normal gravity
    # at the logged estimate)?
    from proxops.astro.mee import gve_matrix

    field = load_near15a()
    f4 = field.truncated(4)
    omega = 2.0 * np.pi / (5.27 * 3600.0)
    idx = np.arange(0, t.size, every)
    lev_n, lev_t, a_n = [], [], []
    for i in idx:
        A = gve_matrix(np.ascontiguousarray(mee[i]), field.mu)
        lev_n.append(np.hypot(A[1, 2], A[2, 2]))
        lev_t.append(np.hypot(A[1, 1], A[2, 1]))
        a_n.append(gravity_rtn(t[i], np.ascontiguousarray(mee[i]), field.mu, field.radius,
                               f4.C, f4.S, 4, omega, 0.0)[2])
    un, a_n = u[idx, 2], np.asarray(a_n)
    corr = float(np.corrcoef(un, -a_n)[0, 1]) if np.std(un) > 0 else 0.0
    return {"lever_fg_n_over_t": float(np.mean(lev_n) / np.mean(lev_t)),
            "mean_abs_u_n_over_u_t": float(np.abs(u[:, 2]).mean() / np.abs(u[:, 1]).mean()),
            "corr_u_n_minus_a_n": corr, "mean_abs_a_n": float(np.abs(a_n).mean()),
            "mean_e": float(np.hypot(mee[:, 1], mee[:, 2]).mean())}


def main(runs: tuple[str, ...] = ()) -> dict:
    """Print part 1 (five inclinations) and, for each run folder, part 2."""
    rows = [gravity_budget(i) for i in INCLINATIONS]
    for r in rows:
        print(json.dumps(r))
    out = {"gravity_budget": rows, "runs": [run_controls(r) for r in runs]}
    for r in out["runs"]:
        print(json.dumps(r))
    return out


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", nargs="*", default=[], help="proxops run eros result folders")
    a = p.parse_args()
    missing = [r for r in a.runs if not (Path(r) / "timeseries.parquet").is_file()]
    if missing:
        p.error(f"--runs = {missing[0]}: has no timeseries.parquet")
    main(tuple(a.runs))
