"""Benchmark of the ion-beam force/torque kernels (IBS paper Sec. 3.5, Tables 2-4).

:func:`run` times one force+torque evaluation at ``(N_alpha, N_beta) = (100, 20)`` for each
compiled method (``exact``, ``exact_hull`` (the truth's full-impact shortcut), ``raymarch``,
``accurate``) and, in the same run, the plain-numpy
ray-marching baseline (:mod:`proxops.ibs.baseline`), and reports each method's relative force and
torque errors against a high-resolution reference.

Configuration: the paper's Tables 2-3 case, ``r_OCyl^C = [1, -12, 0]`` m and the YXZ Euler
angles ``(-45, -30, 0)`` deg read as ``R_C^B = rot3(t3) rot1(t2) rot2(t1)`` (intrinsic, passive:
:func:`proxops.astro.rotations.dcm_from_euler`). Under this reading the beam hits the target
*fully* there, so a partial-impact case with the same attitude and ``r_OCyl^C = [2, -12, 0]`` m
(about 89 % of the beam intercepted) is reported too, with the prefix ``partial_``.

Reference: the semi-analytic accurate mode at ``rel_tol = 1e-11``, cross-checked against the exact
kernel on a 2000 x 2000 accurate grid (``*_reference_crosscheck_rel_err``).

Keys ending ``_s`` are median seconds per call, ``_rel_err`` are fractions,
``_ratio_to_baseline`` is ``method time / baseline time`` and ``_speedup`` its inverse.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from proxops.astro.rotations import dcm_from_euler
from proxops.ibs.baseline import force_torque_raymarch_numpy
from proxops.ibs.grid import BeamGrid
from proxops.ibs.kernels import (
    ACCURATE_MAX_PANELS,
    ACCURATE_REL_TOL,
    RAYMARCH_MAX_ITER,
    RAYMARCH_TOL,
    force_torque_accurate,
    force_torque_exact,
    force_torque_exact_hull,
    force_torque_raymarch,
)
from proxops.ibs.plume import BeamParameters, full_impact_force
from proxops.validation import InputError

__all__ = ["CONFIGS", "run"]

RADIUS, HEIGHT, D_V = 2.0, 12.0, 1.0
N_ALPHA, N_BETA = 100, 20
R_TABLE = dcm_from_euler(np.radians([-45.0, -30.0, 0.0]), "YXZ")
CONFIGS = {
    "": np.array([1.0, -12.0, 0.0]),  # paper Tables 2-3
    "partial_": np.array([2.0, -12.0, 0.0]),
}


def _median_time(fn: Callable[[], Any], repeats: int) -> float:
    times = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - t0
    return float(np.median(times))


def _rel(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(x) - ref) / np.linalg.norm(ref))


def run(repeats: int = 300, *, note: Callable[[str], None] | None = None) -> dict:
    """Time the kernels and the numpy baseline; return a JSON-ready dict (see module doc).

    ``note``, if given, is called with a one-line description as each configuration starts.
    """
    note = note or (lambda _step: None)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise InputError("repeats", repeats, "must be an integer >= 1")
    beam = BeamParameters()
    k, ta0, c = beam.k, beam.tan_alpha0, beam.c
    f_full = full_impact_force(beam)
    grid = BeamGrid.accurate(N_ALPHA, N_BETA, beam)
    paper = BeamGrid.paper(N_ALPHA, N_BETA, beam)
    hires = BeamGrid.accurate(2000, 2000, beam)
    R = np.ascontiguousarray(R_TABLE)
    hull, f_grid = grid.hull, grid.full_impact()
    base_repeats = max(3, repeats // 30)
    out: dict[str, Any] = {
        "n_alpha": N_ALPHA,
        "n_beta": N_BETA,
        "repeats": repeats,
        "baseline_repeats": base_repeats,
        "euler_convention": "R_C^B = rot3(t3) rot1(t2) rot2(t1), YXZ (-45, -30, 0) deg",
        "raymarch_tol_m": RAYMARCH_TOL,
        "raymarch_max_iter": RAYMARCH_MAX_ITER,
        "accurate_rel_tol": ACCURATE_REL_TOL,
    }
    for prefix, r in CONFIGS.items():
        note(f"configuration {prefix.rstrip('_') or 'nominal'}: references, then the kernels "
             f"x {repeats} and the numpy baseline x {base_repeats}")
        methods: dict[str, Callable[[], tuple[np.ndarray, np.ndarray]]] = {
            "exact": lambda r=r: force_torque_exact(r, R, D_V, RADIUS, HEIGHT, grid.dirs,
                                                    grid.weights),
            "exact_hull": lambda r=r: force_torque_exact_hull(r, R, D_V, RADIUS, HEIGHT,
                                                              grid.dirs, grid.weights, hull,
                                                              f_grid),
            "exact_paper_grid": lambda r=r: force_torque_exact(r, R, D_V, RADIUS, HEIGHT,
                                                               paper.dirs, paper.weights),
            "raymarch": lambda r=r: force_torque_raymarch(r, R, D_V, RADIUS, HEIGHT, grid.dirs,
                                                          grid.weights, RAYMARCH_TOL,
                                                          RAYMARCH_MAX_ITER),
            "accurate": lambda r=r: force_torque_accurate(r, R, D_V, RADIUS, HEIGHT, k, ta0, c,
                                                          N_BETA, ACCURATE_REL_TOL,
                                                          ACCURATE_MAX_PANELS),
        }

        def baseline(r=r):
            return force_torque_raymarch_numpy(r, R, D_V, RADIUS, HEIGHT, grid.dirs,
                                               grid.weights)

        f_ref, m_ref = force_torque_accurate(r, R, D_V, RADIUS, HEIGHT, k, ta0, c, 64, 1e-11,
                                             20000)
        f_hr, m_hr = force_torque_exact(r, R, D_V, RADIUS, HEIGHT, hires.dirs, hires.weights)
        out[prefix + "reference_force_clvlh_N"] = [float(x) for x in f_ref]
        out[prefix + "reference_torque_body_Nm"] = [float(x) for x in m_ref]
        out[prefix + "impact_fraction"] = float(np.linalg.norm(f_ref) / f_full)
        out[prefix + "reference_crosscheck_force_rel_err"] = _rel(f_hr, f_ref)
        out[prefix + "reference_crosscheck_torque_rel_err"] = _rel(m_hr, m_ref)
        for fn in methods.values():  # JIT warm-up (compilation or cache load)
            fn()
            fn()
        baseline()
        t_base = _median_time(baseline, base_repeats)
        f_b, m_b = baseline()
        out[prefix + "baseline_numpy_s"] = t_base
        out[prefix + "baseline_numpy_force_rel_err"] = _rel(f_b, f_ref)
        out[prefix + "baseline_numpy_torque_rel_err"] = _rel(m_b, m_ref)
        for name, fn in methods.items():
            t = _median_time(fn, repeats)
            f, m = fn()
            out[f"{prefix}{name}_s"] = t
            out[f"{prefix}{name}_ratio_to_baseline"] = t / t_base
            out[f"{prefix}{name}_speedup"] = t_base / t
            out[f"{prefix}{name}_force_rel_err"] = _rel(f, f_ref)
            out[f"{prefix}{name}_torque_rel_err"] = _rel(m, m_ref)
    out["targets_met"] = {
        "exact_le_40us": out["exact_s"] <= 40e-6,
        "accurate_le_200us": max(out["accurate_s"], out["partial_accurate_s"]) <= 200e-6,
        "accurate_le_1e-4": max(out["accurate_force_rel_err"],
                                out["partial_accurate_force_rel_err"],
                                out["partial_accurate_torque_rel_err"]) <= 1e-4,
    }
    out["full_impact_force_N"] = f_full
    return out
