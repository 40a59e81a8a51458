"""How well the orbit filter's measurements can determine S22: a batch least-squares check
(issue 13, thesis ch. 6; docs/RESULTS.md, S22).

What it shows: the information matrix of a batch least-squares estimate of the orbit
filter's 27 parameters (the initial MEE and the normalized degree 2-4 coefficients) from the
filter's own measurements (pixels and ranges of up to 3 landmarks every 36 s, Table 6.2 noise
with the pixel floor's 1/12 px^2, the landmark selection of
:class:`proxops.estimation.sensors.LandmarkSensors`, the camera on the orbital frame), along
the nominal circular orbit of radius 34 km flown with the feed-forward (6.29) of the true
degree 2-4 field (a known input, the same for every perturbed trajectory):

    I = P0^-1 + sum_k H_k^T R^-1 H_k,     H_k = d z_k / d x0    (Gauss-Newton normal matrix)

with ``H_k`` by central differences of trajectories propagated with the filter's RK4
process (:func:`proxops.estimation.eros_filters.f_orb_batch_rk4`), all 55 perturbed rows at
once, and ``P0`` the filter's prior. ``inv(I)`` is the covariance (Cramer-Rao bound) of the
batch estimate with no process noise: the best any estimator can do with these measurements.
The UKF with its process noise on the MEE (adapted, Algorithm 4) and on the coefficients
remembers less and must do worse; with zero process noise it must equal this batch
(``tests/test_eros_s22_batch.py``). Measurements can be thinned (``every = 10``: one epoch
every 360 s, weighted by 10).

    python examples/eros_s22_observability.py [--arcs 0.1,0.25,1] [--every 10]
        [--inclinations 30,60,90,120,150] [--json FILE]

prints the batch 1-sigma of C20, C22 and S22 in % of |NEAR15A| per arc and inclination.
"""

from __future__ import annotations

import argparse
import json
from typing import NamedTuple

import numpy as np

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import mrp_from_dcm
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation.eros_filters import (
    FilterTuning,
    coefficient_layout,
    f_orb_batch_rk4,
    g_orb_batch,
)
from proxops.estimation.sensors import LandmarkSensors
from proxops.scenarios.eros.navigation import gravity_feedforward

N_MAX = 4
DT = 36.0


class BatchGeometry(NamedTuple):
    """What one arc's batch needs: the nominal state, the central-difference steps, the
    prior variances, the coefficient names and their NEAR15A values."""

    x0: np.ndarray
    delta: np.ndarray
    prior_var: np.ndarray
    names: list
    truth: np.ndarray


def geometry(inclination_deg: float, radius_m: float = 34e3,
             tuning: FilterTuning | None = None) -> tuple[BatchGeometry, ErosModel]:
    """Nominal 27-state ``x0`` (circular MEE, NEAR15A degree 2-4), central-difference steps
    and the orbit filter's prior variances (those of
    :class:`proxops.estimation.eros_filters.OrbitFilter`)."""
    tu = tuning if tuning is not None else FilterTuning()
    eros = ErosModel()
    f = eros.gravity
    cidx, sidx = coefficient_layout(N_MAX)
    names = [f"C{n}{m}" for n, m in cidx] + [f"S{n}{m}" for n, m in sidx]
    coef = np.array([f.C[n, m] for n, m in cidx] + [f.S[n, m] for n, m in sidx])
    mee0 = np.array([radius_m, 0.0, 0.0, np.tan(np.radians(inclination_deg) / 2), 0.0, 0.0])
    x0 = np.concatenate([mee0, coef])
    d = tu.sigma_position / radius_m
    prior = np.concatenate([[tu.sigma_position ** 2], np.full(5, d * d),
                            np.full(coef.size, tu.sigma_coefficient ** 2)])
    delta = np.concatenate([[1.0], np.full(5, 1e-5), np.full(coef.size, 1e-6)])
    return BatchGeometry(x0, delta, prior, names, coef), eros


def information(inclination_deg: float, days: float, every: int = 10, seed: int = 1,
                radius_m: float = 34e3, tuning: FilterTuning | None = None,
                epochs: list | None = None) -> tuple[np.ndarray, BatchGeometry]:
    """Batch normal matrix ``I`` (27 x 27, prior included) of one arc; see the module
    docstring. ``epochs`` (a list, optional) receives per measurement epoch ``(step, landmark
    positions in A, u_O of the step, body attitude sigma_BI, nominal state at the epoch)``
    (with ``every = 1`` one per step: what a UKF needs to process the same arc)."""
    tu = tuning if tuning is not None else FilterTuning()
    geo, eros = geometry(inclination_deg, radius_m, tu)
    f = eros.gravity
    mu, Re, wA, ph = f.mu, f.radius, eros.omega, eros.phase
    cidx, sidx = coefficient_layout(N_MAX)
    n = geo.x0.size
    X = np.repeat(geo.x0[None, :], 2 * n + 1, axis=0)
    for j in range(n):
        X[1 + j, j] += geo.delta[j]
        X[1 + n + j, j] -= geo.delta[j]
    pts, plates = eros.shape.landmarks(500, seed=seed)
    lms = LandmarkSensors(eros.shape, pts, plates, max_landmarks=3)
    r_var = tu.pixel_sigma ** 2 + tu.pixel_floor_variance
    info = np.diag(1.0 / geo.prior_var)
    C = np.zeros((N_MAX + 1, N_MAX + 1))
    S = np.zeros((N_MAX + 1, N_MAX + 1))
    for (a, b), v in zip(cidx, geo.truth[:cidx.shape[0]]):
        C[a, b] = v
    for (a, b), v in zip(sidx, geo.truth[cidx.shape[0]:]):
        S[a, b] = v
    steps = round(days * 86400.0 / DT)
    t = 0.0
    for k in range(steps):
        # the feed-forward (6.29) of the true field on the nominal row: a known input
        u = gravity_feedforward(X[0, :6], t, C, S, mu, Re, wA, ph, 1e-2)
        X = f_orb_batch_rk4(X, t, DT, u, mu, Re, wA, ph, cidx, sidx, N_MAX)
        t += DT
        if (k + 1) % every:
            continue
        r, v = rv_from_mee(X[0, :6], mu)
        sig = mrp_from_dcm(rtn_dcm(r, v))  # body = orbital frame (the PD law's reference)
        R_IA = asteroid_dcm(t, wA, ph)
        idx, _, _ = lms.visible(r, sig, R_IA)
        if epochs is not None:
            epochs.append((k, pts[idx].copy(), u.copy(), sig, X[0].copy()))
        if idx.size == 0:
            continue
        Z = g_orb_batch(X, t, np.ascontiguousarray(pts[idx]), sig, 0.3, 75.8e-6, mu, wA, ph,
                        0.5)
        H = (Z[1:1 + n] - Z[1 + n:]).T / (2.0 * geo.delta)  # (3l, 27), (6.16)-(6.22)
        w = np.concatenate([np.full(2 * idx.size, 1.0 / r_var),
                            np.full(idx.size, 1.0 / tu.range_sigma ** 2)]) * every
        info += H.T @ (w[:, None] * H)
    return info, geo


def coefficient_sd_pct(info: np.ndarray, geo: BatchGeometry,
                       names: tuple[str, ...] = ("C20", "C22", "S22")) -> dict[str, float]:
    """1-sigma of the named coefficients from ``inv(info)``, in % of |NEAR15A|.

    The normal matrix of a long arc spans ~14 decades (initial MEE against coefficients); it
    is inverted with its diagonal scaled to one (Jacobi), which leaves the inverse unchanged
    and its conditioning ~1e6 better."""
    d = 1.0 / np.sqrt(np.diag(info))
    P = np.linalg.inv(info * np.outer(d, d)) * np.outer(d, d)
    out = {}
    for nm in names:
        i = 6 + geo.names.index(nm)
        out[nm] = 100.0 * float(np.sqrt(P[i, i])) / abs(float(geo.truth[i - 6]))
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arcs", default="0.1,0.25,1", help="arc lengths [days], comma list")
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--inclinations", default="30,60,90,120,150")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    arcs = [float(s) for s in a.arcs.split(",")]
    incs = [float(s) for s in a.inclinations.split(",")]
    if not all(x > 0 for x in arcs) or a.every < 1:
        raise SystemExit("--arcs = must be > 0 days each; --every = must be >= 1")
    res: dict = {}
    print("| arc [days] | i0 [deg] | batch 1-sigma C20 / C22 / S22 [% of NEAR15A] | "
          "S22 relative to the first i0 |")
    print("|---|---|---|---|")
    for arc in arcs:
        res[arc] = {}
        for inc in incs:
            info, geo = information(inc, arc, a.every, a.seed)
            s = res[arc][inc] = coefficient_sd_pct(info, geo)
            ref = res[arc][incs[0]]["S22"]
            print(f"| {arc:g} | {inc:g} | {s['C20']:.3g} / {s['C22']:.3g} / {s['S22']:.3g} | "
                  f"{s['S22'] / ref:.2f} |")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"every": a.every, "seed": a.seed,
                       "sd_pct": {f"{arc:g}": {f"{i:g}": v for i, v in r.items()}
                                  for arc, r in res.items()}}, fh, indent=1)
    return res


if __name__ == "__main__":
    main()
