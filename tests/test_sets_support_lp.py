"""``SupportLp``: many support LPs of one polyhedron on one warm-started HiGHS model (issue 10).

Every value is checked against an independent solve of the same primal LP (one fresh
``scipy.optimize.linprog`` per query, written out below), after each kind of change the model
takes (a new direction, a changed right-hand side, rows added, a row dropped); the queries it
must not settle (an unbounded or infeasible primal) return ``None``. Then the two set
computations that use it, ``Polytope.remove_redundant`` and ``max_positive_invariant``, must
give the rows of the path without ``highspy`` (one ``linprog`` per LP) exactly.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.optimize import linprog

from proxops.sets import Box, Polytope, max_positive_invariant
from proxops.sets._lp import SupportLp


def _reference(c: np.ndarray, A: np.ndarray, b: np.ndarray) -> float:
    """max c^T x s.t. A x <= b, x free: one fresh linprog (an optimum is expected)."""
    res = linprog(-c, A_ub=A, b_ub=b, bounds=(None, None), method="highs")
    assert res.status == 0
    return float(-res.fun)


def _random(m: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((m, n))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    return A, 1.0 + rng.exponential(0.5, m)


@pytest.mark.parametrize(("m", "n", "seed"), [(60, 4, 1), (200, 12, 2)])
def test_support_values_after_every_change(m, n, seed):
    A, b = _random(m, n, seed)
    rng = np.random.default_rng(seed + 10)
    lp = SupportLp.create(A[: m // 2], b[: m // 2])
    rows = list(range(m // 2))
    bb = b.copy()

    def check(k: int = 4) -> None:
        for c in rng.standard_normal((k, n)):
            ref = _reference(c, A[rows], bb[rows])
            got = lp.support(c)
            assert got is not None
            assert abs(got - ref) <= 1e-8 * max(1.0, abs(ref))

    check()
    lp.add_rows(A[m // 2:], b[m // 2:])  # rows added
    rows = list(range(m))
    check()
    for i in (0, 3, m - 1):  # right-hand sides changed (one relaxed, two tightened)
        bb[i] = b[i] + (1.0 if i == 0 else -0.3)
        lp.set_rhs(i, bb[i])
    check()
    for i in (1, 5):  # rows dropped
        lp.drop_row(i)
        rows.remove(i)
    check()
    bb = b * 1.5  # every right-hand side at once
    lp.set_all_rhs(bb)
    check()
    assert lp.feasible() is True


def test_unbounded_and_infeasible_are_left_to_the_caller():
    A = np.array([[1.0, 0.0], [0.0, 1.0]])  # x <= 1, y <= 1: unbounded below
    lp = SupportLp.create(A, np.ones(2))
    assert lp.support(np.array([1.0, 1.0])) == pytest.approx(2.0)
    assert lp.support(np.array([-1.0, 0.0])) is None  # primal unbounded
    lp.add_rows(np.array([[-1.0, 0.0]]), np.array([-2.0]))  # x >= 2 with x <= 1: empty
    assert lp.feasible() is None
    assert lp.support(np.array([1.0, 0.0])) is None  # primal infeasible


def _rows(P: Polytope) -> np.ndarray:
    return np.c_[P.A, P.b]


def test_remove_redundant_equals_the_linprog_path(monkeypatch):
    A, b = _random(150, 8, 7)
    P = Polytope(A, b)
    warm = P.remove_redundant()
    assert 0 < warm.n_constraints < 150
    monkeypatch.setitem(sys.modules, "highspy", None)  # one linprog per row
    np.testing.assert_array_equal(_rows(warm), _rows(P.remove_redundant()))


def _tracking_like_system() -> tuple[np.ndarray, Polytope, Box]:
    """A lightly damped oscillator pair under a stabilizing feedback, boxed states, box W."""
    th, r = 0.3, 0.95
    rot = r * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    A = np.block([[rot, 0.1 * np.eye(2)], [np.zeros((2, 2)), 0.8 * rot.T]])
    X = Polytope.from_box(-np.ones(4), np.ones(4))
    skew = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 1.0, -1.0, 1.0], [1.0, 0.0, 1.0, -1.0]])
    X = X.intersect(Polytope(np.vstack([skew, -skew]), np.full(6, 1.6)))
    return A, X, Box(-0.02 * np.ones(4), 0.02 * np.ones(4))


def test_max_positive_invariant_equals_the_linprog_path(monkeypatch):
    A, X, W = _tracking_like_system()
    warm, k_warm = max_positive_invariant(A, X, W, return_steps=True)
    raw, _ = max_positive_invariant(A, X, W, reduce=False, return_steps=True)
    assert k_warm >= 3 and warm.n_constraints > X.n_constraints  # the iteration added rows
    monkeypatch.setitem(sys.modules, "highspy", None)  # every LP through linprog
    cold, k_cold = max_positive_invariant(A, X, W, return_steps=True)
    raw_cold, _ = max_positive_invariant(A, X, W, reduce=False, return_steps=True)
    assert k_warm == k_cold
    np.testing.assert_array_equal(_rows(raw), _rows(raw_cold))  # the same rows added
    np.testing.assert_array_equal(_rows(warm), _rows(cold))


def test_tightening_names_the_first_empty_set():
    """X ⊖ H(i) empties at the step where the reach set's support exceeds the box: the warm
    emptiness tests name the step the plain LP of each set names."""
    from proxops.sets import EmptySetError, tightened_sets

    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    X = Polytope.from_box(-np.ones(2), np.ones(2))
    W = Box(-0.3 * np.ones(2), 0.3 * np.ones(2))
    first = next(i for i, P in enumerate(tightened_sets(X, A, W, 8, check_empty=False).states)
                 if P.is_empty())
    with pytest.raises(EmptySetError) as exc:
        tightened_sets(X, A, W, 8)
    assert exc.value.step == first == 4  # 0.3 i (1 + ...) passes 1 at i = 4 along x
