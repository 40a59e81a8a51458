"""Robustness certificate of a tuning of the IBS controller (``certificate.json``, issue 10).

A certificate holds, for every synthesis of a run (initial tuning and re-tunes):

* W: half-widths, each source's physical bound and its contribution to W (through the
  navigation filter when ``navigation = "kalman"``), the filter gain and the guaranteed
  estimation-error bound;
* the non-emptiness margins of the tightened sets X ⊖ H(i), U ⊖ K_c H(i) (i = 0..N) and of the
  terminal set: the Chebyshev radius of each (an LP; > 0 means non-empty with interior);
* the LP proof that Omega_a is robust invariant for the lifted system (eq. 76): the largest
  violation ``max_j h_Omega(A_a^T a_j) + h_{L_a}(a_j) - b_j`` over its rows (<= 0: invariant);
* the no-fire limit (derived and flown) and the K_c design's figure of merit (the exact worst
  fraction of a constraint consumed by the tightening, :func:`tightening_score`);
* the solver status of every LP;
* the matrices needed to re-verify all of it.

The certificate's LPs share warm-started HiGHS models (:class:`~proxops.sets._lp.SupportLp`:
one for the Chebyshev radii of X ⊖ H(i), one for U ⊖ K_c H(i), one for Omega_a's rows).
:func:`check_certificate` re-verifies a saved file from its matrices alone, with one fresh
SciPy HiGHS LP per question and plain numpy (none of the project's set code): ``proxops design
ibs-deorbit --check FILE``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import linprog

from proxops.control.lmi_gain import tightening_score
from proxops.scenarios.ibs_deorbit.controller import Tuning
from proxops.sets._lp import SupportLp
from proxops.sim.results import atomic_write_text
from proxops.validation import InputError

__all__ = ["CERTIFICATE_NAME", "build_certificate", "check_certificate", "write_certificate"]

CERTIFICATE_NAME = "certificate.json"
CERTIFICATE_VERSION = 1
_TOL = 1e-7


def _chebyshev(A: np.ndarray, b: np.ndarray) -> tuple[float, str]:
    """Chebyshev radius of {x : A x <= b} by an LP (HiGHS); (-inf, status) if empty."""
    norms = np.linalg.norm(A, axis=1)
    n = A.shape[1]
    res = linprog(np.r_[np.zeros(n), -1.0], A_ub=np.hstack([A, norms[:, None]]), b_ub=b,
                  bounds=[(None, None)] * n + [(None, None)], method="highs")
    if res.status != 0:
        return -np.inf, res.message
    return float(-res.fun), "optimal"


def _support_lp(A: np.ndarray, b: np.ndarray, d: np.ndarray) -> tuple[float, str]:
    res = linprog(-d, A_ub=A, b_ub=b, bounds=[(None, None)] * A.shape[1], method="highs")
    if res.status != 0:
        return np.inf, res.message
    return float(-res.fun), "optimal"


def _reach_support(rows: np.ndarray, A_K: np.ndarray, w: np.ndarray, i: int) -> np.ndarray:
    """h_{H(i)}(a) = sum_{j<i} w^T |(A_K^j)^T a| for every row a (W the box of radius w)."""
    out = np.zeros(rows.shape[0])
    M = rows.copy()
    for _ in range(i):
        out += np.abs(M) @ w
        M = M @ A_K
    return out


def _invariance_violation(omega_A: np.ndarray, omega_b: np.ndarray, A_a: np.ndarray,
                          La_rows_support: np.ndarray, *, warm: bool = False
                          ) -> tuple[float, list[str]]:
    """``max_j h_Omega(A_a^T a_j) + h_{L_a}(a_j) - b_j`` and the LP statuses: one fresh SciPy
    LP per row, or (``warm``) one warm-started model of Omega_a for all of them
    (:class:`~proxops.sets._lp.SupportLp`; a row it cannot settle gets the fresh LP)."""
    lp = SupportLp.create(omega_A, omega_b) if warm else None
    worst, statuses = -np.inf, []
    for j in range(omega_A.shape[0]):
        d = A_a.T @ omega_A[j]
        h = None if lp is None else lp.support(d)
        if h is None:
            h, st = _support_lp(omega_A, omega_b, d)
        else:
            st = "optimal"
        statuses.append(st)
        worst = max(worst, h + La_rows_support[j] - omega_b[j])
    return float(worst), sorted(set(statuses))


def _chebyshev_radii(sets: list[Any]) -> list[tuple[float, str]]:
    """:func:`_chebyshev` of every polytope of ``sets``; those with the first one's rows
    (X ⊖ H(i) share X's rows, U ⊖ K_c H(i) U's) on one warm-started model of
    ``[A, ||a||] (x, r) <= b`` whose right-hand sides change, the others (and any set the
    model cannot settle: empty, or not optimal) by the fresh LP."""
    A = sets[0].A
    Aa = np.hstack([A, np.linalg.norm(A, axis=1)[:, None]])
    lp = SupportLp.create(Aa, sets[0].b)
    e_r = np.zeros(Aa.shape[1])
    e_r[-1] = 1.0
    out = []
    for P in sets:
        r = None
        if lp is not None and np.array_equal(P.A, A):
            lp.set_all_rhs(P.b)
            r = lp.support(e_r)
        out.append(_chebyshev(P.A, P.b) if r is None else (r, "optimal"))
    return out


def _La_support(omega_A: np.ndarray, n: int, A_Kc: np.ndarray, N: int, w: np.ndarray
                ) -> np.ndarray:
    # L_a = [I; 0] A_Kc^(N-1) W: h(a) = w^T |(A_Kc^(N-1))^T a_x|
    G = np.linalg.matrix_power(A_Kc, N - 1)
    return np.abs(omega_A[:, :n] @ G) @ w


def build_certificate(tuning: Tuning) -> dict[str, Any]:
    """The certificate of one tuning (module docstring), as plain JSON-ready data."""
    d = tuning.mpc.design
    ds = tuning.disturbances
    tu = ds.time_unit
    w = np.asarray(ds.W.radius, float)
    n = d.n
    sources = []
    for s in ds.sources:
        sources.append({"name": s.name, "label": s.label, "included": s.name in ds.included,
                        "physical_half_widths": s.half_widths(tu).tolist(),
                        "contribution": np.asarray(ds.contributions[s.name]).tolist(),
                        "paper_dr_dv": list(s.paper)})
    margins = {"states": [], "inputs": []}
    statuses: set[str] = set()
    for key, sets in (("states", d.state_sets), ("inputs", d.input_sets)):
        for r, st in _chebyshev_radii(sets):
            margins[key].append(r)
            statuses.add(st)
    r_term, st = _chebyshev(d.terminal.A, d.terminal.b)
    statuses.add(st)
    A_a = d.A_lifted
    la = _La_support(d.omega_a.A, n, d.A_Kc, d.N, w)
    viol, st_inv = _invariance_violation(d.omega_a.A, d.omega_a.b, A_a, la, warm=True)
    score, mean = tightening_score(d.K_c, d.A, d.B, d.X, d.U, d.W, d.N)
    nav = ds.navigation
    return {
        "version": CERTIFICATE_VERSION,
        "tuning": {"index": tuning.index, "altitude_km": tuning.altitude_km,
                   "chaser_mass_kg": tuning.m_c, "horizon": d.N,
                   "navigation": ds.design.params.navigation,
                   "w_raw_sensor_term": ds.design.params.w_raw_sensor_term,
                   "units": f"metres and minutes (time_unit = {tu:g} s)"},
        "W": {"half_widths": w.tolist(), "sources": sources, "included": list(ds.included)},
        "navigation": None if nav is None else {
            "L": nav.L.tolist(), "e_sup": nav.e_sup.tolist(), "e_inf": nav.e_inf.tolist(),
            "h_w": nav.h_w.tolist(), "h_v": nav.h_v.tolist(),
            "spectral_radius": nav.spectral_radius},
        "tightened_sets": {"chebyshev_radius_states": margins["states"],
                           "chebyshev_radius_inputs": margins["inputs"],
                           "chebyshev_radius_terminal": r_term,
                           "min_margin": float(min(min(margins["states"]),
                                                   min(margins["inputs"]), r_term)),
                           "lp_status": sorted(statuses)},
        "omega_a": {"rows": int(d.omega_a.A.shape[0]), "invariance_violation": viol,
                    "invariant": bool(viol <= _TOL), "lp_status": st_inv,
                    "steps": d.omega_steps},
        "no_fire": {"on_time_derived_s": ds.no_fire.on_time_s,
                    "u_lim_m_per_min2": ds.no_fire.u_lim, "on_time_flown_s": tuning.no_fire_s,
                    "threshold": ds.design.params.no_fire_threshold,
                    "thruster_on_times_s": [max(tuning.no_fire_s, t)
                                            for t in ds.thruster_on_times_s]},
        "K_c": {"tightening_score_worst": score, "tightening_score_mean": mean,
                "spectral_radius": float(np.max(np.abs(np.linalg.eigvals(d.A_Kc))))},
        "matrices": {"A": d.A.tolist(), "B": d.B.tolist(), "K_c": d.K_c.tolist(),
                     "K_t": d.K_t.tolist(), "A_lifted": A_a.tolist(),
                     "X_A": d.X.A.tolist(), "X_b": d.X.b.tolist(),
                     "U_A": d.U.A.tolist(), "U_b": d.U.b.tolist(),
                     "omega_A": d.omega_a.A.tolist(), "omega_b": d.omega_a.b.tolist()},
    }


def write_certificate(folder: str | Path, certificates: list[dict[str, Any]]) -> Path:
    """Write ``certificate.json`` (one entry per synthesis) into ``folder`` (or to ``folder``
    itself when it names a ``.json`` file)."""
    path = Path(folder)
    path = path if path.suffix == ".json" else path / CERTIFICATE_NAME
    return atomic_write_text(path, json.dumps({"version": CERTIFICATE_VERSION,
                                               "tunings": certificates}, indent=1))


def _check_one(c: dict[str, Any]) -> list[tuple[str, bool, str]]:
    out = []
    m = {k: np.asarray(v, float) for k, v in c["matrices"].items()}
    w = np.asarray(c["W"]["half_widths"], float)
    N = int(c["tuning"]["horizon"])
    n = m["A"].shape[0]
    # W is the sum of the included contributions
    total = sum(np.asarray(s["contribution"]) for s in c["W"]["sources"] if s["included"])
    out.append(("W = sum of the included contributions",
                bool(np.allclose(total, w, rtol=1e-12, atol=1e-15)), f"W = {w.round(5)}"))
    nav = c.get("navigation")
    if nav is not None:  # the error series, summed again (numpy only)
        L = np.asarray(nav["L"])
        Mx = (np.eye(n) - L) @ m["A"]
        h_w, h_v = np.asarray(nav["h_w"]), np.asarray(nav["h_v"])
        s, Mk = np.zeros(n), np.eye(n)
        for _ in range(2000):
            s += np.abs(Mk @ (np.eye(n) - L)) @ h_w + np.abs(Mk @ L) @ h_v
            Mk = Mx @ Mk
        ok = bool(np.all(s <= np.asarray(nav["e_inf"]) * (1 + 1e-9) + 1e-15)
                  and np.all(s >= np.asarray(nav["e_inf"]) * (1 - 1e-6)))
        out.append(("estimation-error bound (series summed again)", ok, f"e_inf = {s.round(5)}"))
        sens = next(x for x in c["W"]["sources"] if x["name"] == "sensors")
        e_sup = np.asarray(nav["e_sup"])
        ok = bool(np.all(np.abs(L @ m["A"]) @ e_sup + np.abs(L) @ h_v
                         <= np.asarray(sens["contribution"]) * (1 + 1e-9)))
        out.append(("sensing term |L A| E + |L| V in W", ok, ""))
    elif c["tuning"].get("w_raw_sensor_term") == "difference":  # raw sample: v+ - A v
        sens = next(x for x in c["W"]["sources"] if x["name"] == "sensors")
        h_v = np.asarray(sens["physical_half_widths"])
        ok = bool(np.all(h_v + np.abs(m["A"]) @ h_v
                         <= np.asarray(sens["contribution"]) * (1 + 1e-9)))
        out.append(("sensing term V + |A| V in W (raw measurement)", ok, ""))
    A_Kc = m["A"] + m["B"] @ m["K_c"]
    rho = float(np.max(np.abs(np.linalg.eigvals(A_Kc))))
    rho_t = float(np.max(np.abs(np.linalg.eigvals(m["A"] + m["B"] @ m["K_t"]))))
    out.append(("A + B K_c and A + B K_t Schur stable", rho < 1 and rho_t < 1,
                f"rho = {rho:.6f}, {rho_t:.6f}"))
    # tightened sets rebuilt from X, U, W, K_c: X ⊖ H(i), U ⊖ K_c H(i)
    radii = []
    for i in range(N + 1):
        bx = m["X_b"] - _reach_support(m["X_A"], A_Kc, w, i)
        bu = m["U_b"] - _reach_support(m["U_A"] @ m["K_c"], A_Kc, w, i)
        radii += [_chebyshev(m["X_A"], bx)[0], _chebyshev(m["U_A"], bu)[0]]
    saved = c["tightened_sets"]
    ref = saved["chebyshev_radius_states"] + saved["chebyshev_radius_inputs"]
    ok = bool(min(radii) > 0 and np.isclose(min(radii), min(ref), rtol=1e-6, atol=1e-9))
    out.append(("tightened sets non-empty (rebuilt)", ok,
                f"min Chebyshev radius {min(radii):.4g} (saved {min(ref):.4g})"))
    r_term = float(saved["chebyshev_radius_terminal"])
    out.append(("terminal set non-empty (saved)", r_term > 0, f"radius {r_term:.4g}"))
    la = _La_support(m["omega_A"], n, A_Kc, N, w)
    viol, st = _invariance_violation(m["omega_A"], m["omega_b"], m["A_lifted"], la)
    out.append(("Omega_a robust invariant (LP)", viol <= _TOL and st == ["optimal"],
                f"largest violation {viol:.3g} (saved {c['omega_a']['invariance_violation']:.3g})"
                f", LP status {st}"))
    return out


def check_certificate(path: str | Path) -> tuple[bool, list[str]]:
    """Re-verify a saved ``certificate.json``; returns (all passed, report lines)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("check", str(path), "must be an existing certificate.json")
    try:
        data = json.loads(path.read_text())
        tunings = data["tunings"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise InputError("check", str(path), f"is not a certificate file: {exc}") from None
    lines, ok_all = [], True
    for c in tunings:
        t = c["tuning"]
        lines.append(f"tuning {t['index']} at {t['altitude_km']:.1f} km, "
                     f"m_C = {t['chaser_mass_kg']:.2f} kg, navigation {t['navigation']}")
        for name, ok, detail in _check_one(c):
            ok_all &= ok
            lines.append(f"  [{'ok' if ok else 'FAIL'}] {name}" + (f": {detail}" if detail else ""))
    return ok_all, lines
