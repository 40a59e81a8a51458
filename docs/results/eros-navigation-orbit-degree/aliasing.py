"""Least-squares aliasing of the unmodelled degrees into a degree-n field along the orbit.

What it computes (an independent prediction, not the UKF): along the circular 34-km orbit of
inclination i0 (Keplerian, Omega = omega = nu = 0, the initial orbit of `proxops run
eros-navigation`), sampled every 36 s over D days in the rotating asteroid frame A, the
least-squares fit of the normalized degree 2..n coefficients to NEAR15A's degree 2..15
acceleration (point mass removed):

    min_c sum_k | a_15(r_k) - sum_j c_j b_j(r_k) |^2,   b_j = acceleration of coefficient j = 1

(`sh_acceleration` with one unit coefficient, linear in the coefficients). With the truth's
degree 2..n alone the fit returns NEAR15A's coefficients exactly (checked below); the error
of the fitted C20 / C22 / S22 in % of |NEAR15A| is then the aliasing of degrees n+1..15 that
a perfect, noise-free estimator of the filter's model would make on this track. The UKF sees
the field through the integrated motion and weights it by its process noise, so its error is
not this number; the script answers whether a degree-5 or -6 filter removes the aliasing
at all, and what degree would.

    python aliasing.py [--days 1,14] [--inclinations 30,90,150] [--degrees 4,5,6,8,10,15]
    python aliasing.py --daily 14 [--inclinations 90] [--degrees 4,5,6]   # days 0-1, ..., 13-14
"""
import argparse

import numpy as np

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import rv_from_mee
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation.eros_filters import coefficient_layout

ap = argparse.ArgumentParser()
ap.add_argument("--days", default="1,14")
ap.add_argument("--inclinations", default="30,90,150")
ap.add_argument("--degrees", default="4,5,6,8,10,15")
ap.add_argument("--daily", type=float, default=0.0,
                help="instead: fit every 1-day arc of a track of this many days and print "
                "the mean and range of the daily errors per degree")
a = ap.parse_args()
eros = ErosModel()
F = eros.gravity
mu, Re, wA, ph = F.mu, F.radius, eros.omega, eros.phase
TRUE = {("C", 2, 0): F.C[2, 0], ("C", 2, 2): F.C[2, 2], ("S", 2, 2): F.S[2, 2]}


def track(inc, days):
    n = np.sqrt(mu / 34e3 ** 3)
    t = np.arange(36.0, days * 86400 + 1e-6, 36.0)
    mee0 = np.array([34e3, 0.0, 0.0, np.tan(np.radians(inc) / 2), 0.0, 0.0])
    out = []
    for tk in t:
        m = mee0.copy()
        m[5] = n * tk  # circular Keplerian: true longitude L = n t
        r, _ = rv_from_mee(m, mu)
        out.append(asteroid_dcm(tk, wA, ph) @ r)
    return np.array(out)


def basis(rA, nmax):
    cidx, sidx = coefficient_layout(nmax)
    names = [("C", int(i), int(j)) for i, j in cidx] + [("S", int(i), int(j)) for i, j in sidx]
    B = np.empty((3 * len(rA), len(names)))
    for q, (cs, i, j) in enumerate(names):
        C, S = np.zeros((nmax + 1, nmax + 1)), np.zeros((nmax + 1, nmax + 1))
        (C if cs == "C" else S)[i, j] = 1.0
        B[:, q] = np.concatenate([sh_acceleration(r, mu, Re, C, S, 2, nmax) for r in rA])
    return names, B


def truth_acc(rA, nmax):
    return np.concatenate([sh_acceleration(r, mu, Re, F.C, F.S, 2, nmax) for r in rA])


if a.daily:
    per_day = round(86400 / 36.0)
    for inc in (float(x) for x in a.inclinations.split(",")):
        rA = track(inc, a.daily)
        a15 = truth_acc(rA, 15)
        for nmax in (int(x) for x in a.degrees.split(",")):
            names, B = basis(rA, nmax)
            rows = []
            for d in range(int(a.daily)):
                sl = slice(3 * d * per_day, 3 * (d + 1) * per_day)
                c, *_ = np.linalg.lstsq(B[sl], a15[sl], rcond=None)
                rows.append([100 * (c[names.index(k)] - v) / abs(v) for k, v in TRUE.items()])
            e = np.array(rows)
            print(f"i0 {inc:5.1f} deg, 1-day arcs 0-1..{int(a.daily) - 1}-{int(a.daily)}, degree "
                  f"{nmax:2d}: " + ", ".join(
                      f"{k[0]}{k[1]}{k[2]} mean {e[:, q].mean():+.2f} |mean| "
                      f"{np.abs(e[:, q]).mean():.2f} range {e[:, q].min():+.2f}..{e[:, q].max():+.2f} %"
                      for q, k in enumerate(TRUE)))
    raise SystemExit(0)

for inc in (float(x) for x in a.inclinations.split(",")):
    for days in (float(x) for x in a.days.split(",")):
        rA = track(inc, days)
        a15 = truth_acc(rA, 15)
        for nmax in (int(x) for x in a.degrees.split(",")):
            names, B = basis(rA, nmax)
            c, *_ = np.linalg.lstsq(B, a15, rcond=None)
            # the check: the degree-n truth alone is fitted exactly
            c_n, *_ = np.linalg.lstsq(B, truth_acc(rA, nmax), rcond=None)
            exact = max(abs(c_n[names.index(k)] - v) / abs(v) for k, v in TRUE.items())
            assert exact < 1e-8, exact
            err = {f"{k[0]}{k[1]}{k[2]}": 100 * (c[names.index(k)] - v) / abs(v)
                   for k, v in TRUE.items()}
            print(f"i0 {inc:5.1f} deg, {days:4.1f} d, degree {nmax:2d}: " + ", ".join(
                f"{k} {v:+.3f} %" for k, v in err.items()) + f"  (exact check {exact:.1e})")
