"""``Polytope.remove_redundant`` with its warm-started HiGHS row LPs (issue 10, synthesis speed).

The reduced polytope must be the one the previous code gave: here an independent reference
(one ``scipy.optimize.linprog`` per row, written out below) decides every row, and the kept
rows must be identical, on random 6-D and 12-D polytopes, on a box with weakly redundant
rows through its vertices, and through the fallback without ``highspy``.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.optimize import linprog

from proxops.sets import Polytope


def _reference(A: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Kept rows of the normalized, deduplicated ``A x <= b``: one fresh LP per row."""
    keep = np.ones(len(b), dtype=bool)
    for i in range(len(b)):
        keep[i] = False
        res = linprog(-A[i], A_ub=np.vstack([A[keep], A[i]]), b_ub=np.r_[b[keep], b[i] + 1.0],
                      bounds=(None, None), method="highs")
        keep[i] = not (res.status == 0 and -res.fun <= b[i] + tol)
    return np.c_[A[keep], b[keep]]


def _random(m: int, n: int, seed: int) -> Polytope:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((m, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    return Polytope(A, 1.0 + rng.exponential(0.5, m))


def _rows(P: Polytope) -> np.ndarray:
    return np.c_[P.A, P.b]


@pytest.mark.parametrize(("m", "n", "seed"), [(200, 6, 1), (120, 12, 2), (40, 3, 3)])
def test_same_rows_as_one_lp_per_row(m, n, seed):
    P = _random(m, n, seed)
    red = P.remove_redundant()
    N = P.normalize()  # unit rows, already free of duplicates for random normals
    ref = _reference(N.A, N.b)
    kept = red.A.shape[0]
    assert 0 < kept < m  # both kinds of rows occur
    np.testing.assert_array_equal(np.sort(_rows(red), axis=0), np.sort(ref, axis=0))


def test_weakly_redundant_rows_through_vertices_are_dropped():
    """A unit box in 4-D plus rows touching it only at a vertex or an edge (weakly redundant)
    and rows cutting it (facets): exactly the box's faces and the cuts remain."""
    n = 4
    box = np.vstack([np.eye(n), -np.eye(n)])
    touch = np.array([[1, 1, 1, 1], [1, -1, 1, 0], [0, 0, 1, 1]], float)
    touch_b = np.abs(touch).sum(axis=1)  # max over the box: tangent at a vertex / edge
    cut = np.array([[1, 1, 0, 0], [-1, 0, 0, 1]], float)
    A = np.vstack([box, touch, cut])
    b = np.r_[np.ones(2 * n), touch_b, 1.5, 1.2]
    red = Polytope(A, b).remove_redundant()
    N = Polytope(A, b).normalize()
    np.testing.assert_array_equal(np.sort(_rows(red), axis=0),
                                  np.sort(_reference(N.A, N.b), axis=0))
    assert red.A.shape[0] == 2 * n + 2


def test_fallback_without_highspy(monkeypatch):
    """Without highspy every row goes through lp_max: the same rows."""
    P = _random(80, 6, 5)
    warm = P.remove_redundant()
    monkeypatch.setitem(sys.modules, "highspy", None)  # import raises ImportError
    cold = P.remove_redundant()
    np.testing.assert_array_equal(_rows(warm), _rows(cold))
