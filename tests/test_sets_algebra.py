"""Set algebra of proxops.sets checked against brute force (2-D and 3-D).

Support functions are compared with maxima over explicitly enumerated vertices; Pontryagin
differences, Minkowski sums, linear maps, containment and redundancy removal with sampled points.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from proxops.sets import (
    Box,
    ConvexSet,
    EmptySetError,
    LinearMap,
    MinkowskiSum,
    Polytope,
    UnboundedSetError,
    Zonotope,
)
from proxops.validation import InputError

SETTINGS = settings(max_examples=30, deadline=None)
unit = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
dims = st.sampled_from([2, 3])


# ----------------------------------------------------------------------------- brute force
def box_corners(B: Box) -> np.ndarray:
    return np.array([np.where(s, B.hi, B.lo) for s in itertools.product([0, 1], repeat=B.dim)])


def zonotope_points(Z: Zonotope) -> np.ndarray:
    """All points c + G s, s in {-1, 1}^p (a superset of the vertices)."""
    if Z.n_generators == 0:
        return Z.center[None, :]
    S = np.array(list(itertools.product([-1.0, 1.0], repeat=Z.n_generators)))
    return Z.center + S @ Z.generators.T


def polytope_vertices(P: Polytope, tol: float = 1e-9) -> np.ndarray:
    """Vertices by solving every n-subset of rows (small problems only)."""
    A, b, n = P.A, P.b, P.dim
    pts = []
    for idx in itertools.combinations(range(A.shape[0]), n):
        M = A[list(idx)]
        if np.linalg.matrix_rank(M, tol=1e-10) < n:
            continue
        x = np.linalg.solve(M, b[list(idx)])
        if np.all(A @ x <= b + tol * (1 + np.abs(b))):
            pts.append(x)
    return np.array(pts).reshape(-1, n)


def points_of(S) -> np.ndarray:
    """Points whose convex hull is S (Box, Zonotope or bounded Polytope)."""
    if isinstance(S, Box):
        return box_corners(S)
    if isinstance(S, Zonotope):
        return zonotope_points(S)
    return polytope_vertices(S)


def sample_hull(V: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """The points V plus k random convex combinations of them."""
    w = rng.dirichlet(np.ones(V.shape[0]), size=k)
    return np.vstack([V, w @ V])


# ----------------------------------------------------------------------------- strategies
@st.composite
def boxes(draw, n: int):
    lo = draw(hnp.arrays(float, n, elements=st.floats(-2.0, 2.0)))
    w = draw(hnp.arrays(float, n, elements=st.floats(0.0, 2.0)))
    return Box(lo, lo + w)


@st.composite
def zonotopes(draw, n: int, max_gens: int = 5, scale: float = 1.0):
    p = draw(st.integers(0, max_gens))
    c = draw(hnp.arrays(float, n, elements=unit))
    G = draw(hnp.arrays(float, (n, p), elements=unit))
    return Zonotope(scale * c, scale * G)


@st.composite
def polytopes(draw, n: int, max_rows: int = 6):
    """A bounded polytope containing the origin: random rows plus the box |x_i| <= 3."""
    m = draw(st.integers(1, max_rows))
    A = draw(hnp.arrays(float, (m, n), elements=unit))
    A = A[np.linalg.norm(A, axis=1) > 0.2]
    b = draw(hnp.arrays(float, A.shape[0], elements=st.floats(0.2, 2.0)))
    eye = np.eye(n)
    return Polytope(np.vstack([A, eye, -eye]), np.concatenate([b, 3.0 * np.ones(2 * n)]))


@st.composite
def any_set(draw, n: int):
    kind = draw(st.sampled_from(["box", "zonotope", "polytope"]))
    if kind == "box":
        return draw(boxes(n))
    if kind == "zonotope":
        return draw(zonotopes(n))
    return draw(polytopes(n))


@st.composite
def set_and_directions(draw):
    n = draw(dims)
    S = draw(any_set(n))
    D = draw(hnp.arrays(float, (6, n), elements=unit))
    return S, D


# ----------------------------------------------------------------------------- support
@SETTINGS
@given(set_and_directions())
def test_support_matches_brute_force(case):
    S, D = case
    V = points_of(S)
    expected = (D @ V.T).max(axis=1)
    got = S.support_many(D)
    np.testing.assert_allclose(got, expected, atol=1e-7)
    assert isinstance(S, ConvexSet)
    for d, h in zip(D, got):
        value, x = S.support(d)
        assert value == pytest.approx(h, abs=1e-7)
        assert d @ x == pytest.approx(value, abs=1e-7)  # the maximizer attains the value
        assert S.contains(x, tol=1e-7)


def test_support_of_unbounded_and_empty_polytopes():
    half = Polytope([[1.0, 0.0]], [1.0])
    assert half.support([1.0, 0.0])[0] == pytest.approx(1.0)
    value, x = half.support([0.0, 1.0])
    assert value == np.inf and x is None
    assert not half.is_bounded()
    with pytest.raises(UnboundedSetError):
        half.bounding_box()
    empty = Polytope([[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0])
    assert empty.is_empty()
    assert empty.support([1.0, 1.0]) == (-np.inf, None)
    with pytest.raises(EmptySetError):
        empty.chebyshev_center()
    with pytest.raises(EmptySetError):
        empty.bounding_box()
    assert Polytope.empty(3).is_empty()
    assert not Polytope.from_box([-1, -1], [1, 1]).is_empty()
    # a flat (lower-dimensional) polytope is not empty
    flat = Polytope([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], [0.0, 0.0, 1.0, 1.0])
    assert not flat.is_empty()
    assert flat.chebyshev_center()[1] == pytest.approx(0.0, abs=1e-9)
    # the whole space: no rows
    full = Polytope(np.zeros((0, 2)), np.zeros(0))
    assert not full.is_empty() and full.support([1.0, 0.0])[0] == np.inf


# ----------------------------------------------------------------------------- Pontryagin
@st.composite
def polytope_and_zonotope(draw):
    n = draw(dims)
    return draw(polytopes(n)), draw(zonotopes(n, max_gens=4, scale=0.25))


@SETTINGS
@given(polytope_and_zonotope(), st.integers(0, 2**32 - 1))
def test_pontryagin_difference(case, seed):
    P, Z = case
    rng = np.random.default_rng(seed)
    D = P.minus(Z)
    if D.is_empty():
        # then no x has x + Z inside P: the translate of Z at P's Chebyshev center sticks out
        c = P.chebyshev_center()[0] - Z.center
        assert not P.contains_set(Z.translate(c))
        return
    X = sample_hull(polytope_vertices(D), 40, rng)
    S = sample_hull(zonotope_points(Z), 20, rng)
    sums = (X[:, None, :] + S[None, :, :]).reshape(-1, P.dim)
    assert np.all(P.contains(sums, tol=1e-7))
    # just outside an active facet of P ⊖ Z, some s in Z pushes x + s out of P
    for a, bi in zip(D.A, D.b):
        value, x = D.support(a)
        if value < bi - 1e-9:
            continue  # redundant row, not a facet
        x_out = x + 1e-4 * a / np.linalg.norm(a)
        s = Z.support(a)[1]
        assert not D.contains(x_out)
        assert not P.contains(x_out + s)


def test_pontryagin_difference_of_boxes_is_exact():
    P = Polytope.from_box([-2.0, -1.0], [2.0, 1.0])
    W = Box.symmetric([0.5, 0.25])
    D = P.minus(W)
    np.testing.assert_allclose(D.b, [1.5, 0.75, 1.5, 0.75])
    # unbounded S: the difference is empty
    assert P.minus(Polytope([[1.0, 0.0]], [0.0])).is_empty()


# ----------------------------------------------------------------------------- Minkowski sum
@st.composite
def three_sets(draw):
    n = draw(dims)
    return draw(boxes(n)), draw(zonotopes(n, max_gens=3)), draw(polytopes(n, max_rows=4)), n


@SETTINGS
@given(three_sets(), st.integers(0, 2**32 - 1))
def test_minkowski_sum_support_and_outer_approximation(case, seed):
    B, Z, P, n = case
    rng = np.random.default_rng(seed)
    S = MinkowskiSum(B, Z, P)
    VB, VZ, VP = box_corners(B), zonotope_points(Z), polytope_vertices(P)
    V = (VB[:, None, None, :] + VZ[None, :, None, :] + VP[None, None, :, :]).reshape(-1, n)
    D = rng.normal(size=(8, n))
    np.testing.assert_allclose(S.support_many(D), (D @ V.T).max(axis=1), atol=1e-7)
    value, x = S.support(D[0])
    assert D[0] @ x == pytest.approx(value, abs=1e-7)
    # nested sums are flattened
    assert len(MinkowskiSum(MinkowskiSum(B, Z), P).sets) == 3
    # H-rep sum with P's normals (+ random directions) is an outer approximation
    PZ = P.minkowski_sum(Z, directions=D)
    sums = (
        sample_hull(VP, 20, rng)[:, None, :] + sample_hull(VZ, 10, rng)[None, :, :]
    ).reshape(-1, n)
    assert np.all(PZ.contains(sums, tol=1e-7))
    assert PZ.contains_set(Z, tol=1e-7)  # 0 in P, so Z ⊆ P ⊕ Z
    assert PZ.contains_set(S.sets[2], tol=1e-7) == bool(np.all(PZ.contains(VP, tol=1e-7)))


def test_minkowski_sum_of_boxes_is_exact_in_h_rep():
    B1, B2 = Box([-1.0, 0.0], [1.0, 2.0]), Box([0.0, -0.5], [0.5, 0.5])
    exact = B1.minkowski_sum(B2)
    P = B1.to_polytope().minkowski_sum(B2)
    D = np.random.default_rng(0).normal(size=(20, 2))
    np.testing.assert_allclose(P.support_many(D), exact.support_many(D), atol=1e-8)
    Z = B1.to_zonotope().minkowski_sum(B2)
    assert Z.n_generators == 4
    np.testing.assert_allclose(Z.support_many(D), exact.support_many(D), atol=1e-12)


# ----------------------------------------------------------------------------- linear maps
@st.composite
def set_and_matrix(draw):
    n = draw(dims)
    m = draw(st.sampled_from([1, 2, 3]))
    return draw(any_set(n)), draw(hnp.arrays(float, (m, n), elements=unit))


@SETTINGS
@given(set_and_matrix(), st.integers(0, 2**32 - 1))
def test_linear_map_support(case, seed):
    S, M = case
    rng = np.random.default_rng(seed)
    V = points_of(S) @ M.T
    D = rng.normal(size=(6, M.shape[0]))
    L = LinearMap(M, S)
    assert L.dim == M.shape[0]
    # a polytope's support is an LP (HiGHS, primal/dual tolerance 1e-7 relative): hypothesis found
    # a 1.2e-7 relative miss on a 7.8 support, so the bound is relative as well as absolute
    np.testing.assert_allclose(L.support_many(D), (D @ V.T).max(axis=1), rtol=1e-6, atol=1e-7)
    if isinstance(S, Box | Zonotope):  # exact zonotope image
        np.testing.assert_allclose(S.linear_map(M).support_many(D), L.support_many(D), atol=1e-9)


@SETTINGS
@given(dims.flatmap(lambda n: st.tuples(polytopes(n), st.integers(0, 2**32 - 1))))
def test_polytope_linear_map_and_preimage(case):
    P, seed = case
    rng = np.random.default_rng(seed)
    n = P.dim
    M = rng.normal(size=(n, n)) + 2.0 * np.eye(n)
    MP = P.linear_map(M)
    X = rng.uniform(-4, 4, size=(200, n))
    np.testing.assert_array_equal(MP.contains(X @ M.T), P.contains(X))
    D = rng.normal(size=(5, n))
    np.testing.assert_allclose(MP.support_many(D), P.support_many(D @ M), atol=1e-6)
    # preimage under a non-square map: {y : M2 y in P}
    M2 = rng.normal(size=(n, n + 1))
    Y = rng.uniform(-3, 3, size=(200, n + 1))
    np.testing.assert_array_equal(P.preimage(M2).contains(Y), P.contains(Y @ M2.T))
    with pytest.raises(InputError):
        P.linear_map(np.zeros((n, n)))


# ----------------------------------------------------------------------------- containment
@st.composite
def container_and_set(draw):
    n = draw(dims)
    return draw(polytopes(n)), draw(any_set(n))


@SETTINGS
@given(container_and_set())
def test_contains_set_matches_vertices(case):
    P, S = case
    V = points_of(S)
    expected = bool(np.all(P.contains(V, tol=1e-7)))
    assert P.contains_set(S, tol=1e-7) == expected
    if isinstance(S, Polytope):
        assert S.subset_of(P, tol=1e-7) == expected
    # every set contains a shrunk copy of itself (about an interior point) and is in its own box
    c = P.interior_point()
    shrunk = P.translate(-c).scale(0.5).translate(c)
    assert P.contains_set(shrunk) and shrunk.subset_of(P)
    assert P.bounding_box().to_polytope().contains_set(P, tol=1e-7)


# ----------------------------------------------------------------------------- redundancy
@SETTINGS
@given(dims.flatmap(lambda n: st.tuples(polytopes(n), st.integers(0, 2**32 - 1))))
def test_remove_redundant_preserves_set_and_drops_added_rows(case):
    P, seed = case
    rng = np.random.default_rng(seed)
    n = P.dim
    base = P.remove_redundant()
    assert base.n_constraints <= P.n_constraints
    # add rows implied by the others: positive combinations (looser rhs) and scaled copies
    k = 4
    lam = rng.uniform(0.1, 1.0, size=(k, P.n_constraints))
    extra_A = np.vstack([lam @ P.A, 3.0 * P.A[:2]])
    extra_b = np.concatenate([lam @ P.b + rng.uniform(0, 0.5, size=k), 3.0 * P.b[:2] + 0.1])
    aug = Polytope(np.vstack([P.A, extra_A]), np.concatenate([P.b, extra_b]))
    red = aug.remove_redundant()
    assert red.n_constraints == base.n_constraints
    X = rng.uniform(-3.5, 3.5, size=(500, n))
    # compare membership away from the boundary (1e-7)
    margin = np.max((X @ P.normalize().A.T - P.normalize().b), axis=1)
    far = np.abs(margin) > 1e-7
    np.testing.assert_array_equal(red.contains(X)[far], P.contains(X)[far])
    # every kept row is irredundant: dropping it enlarges the set
    for i in range(red.n_constraints):
        others = Polytope(np.delete(red.A, i, axis=0), np.delete(red.b, i))
        assert others.support(red.A[i])[0] > red.b[i] + 1e-9


def test_remove_redundant_edge_cases():
    empty = Polytope([[1.0], [-1.0]], [-1.0, -1.0])
    assert empty.remove_redundant().is_empty()
    P = Polytope([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [-1.0, 0.0]], [1.0, 2.0, 5.0, 0.0])
    R = P.remove_redundant()  # zero row and duplicate/looser row go
    assert R.n_constraints == 2
    np.testing.assert_allclose(sorted(R.b), [0.0, 1.0])
    assert repr(R) == "Polytope(dim=2, n_constraints=2)"


# ----------------------------------------------------------------------------- misc
def test_box_and_polytope_basics():
    B = Box([-1.0, -2.0], [1.0, 2.0])
    assert B.dim == 2
    np.testing.assert_allclose(B.center, [0, 0])
    np.testing.assert_allclose(B.radius, [1, 2])
    P = B.to_polytope()
    c, r = P.chebyshev_center()
    np.testing.assert_allclose(c[0], 0.0, atol=1e-9)
    assert r == pytest.approx(1.0)
    bb = P.bounding_box()
    np.testing.assert_allclose(bb.lo, B.lo)
    np.testing.assert_allclose(bb.hi, B.hi)
    assert P.contains([0.5, 1.9]) and not P.contains([0.5, 2.1])
    np.testing.assert_array_equal(P.contains([[0, 0], [3, 0]]), [True, False])
    nP = Polytope(2 * P.A, 2 * P.b).normalize()
    np.testing.assert_allclose(np.linalg.norm(nP.A, axis=1), 1.0)
    assert P.intersect(Polytope([[1.0, 1.0]], [0.0])).contains([-0.5, 0.4])
    assert Box.symmetric([1.0, 2.0]).contains(np.array([1.0, -2.0]))
    assert Box([0.0], [1.0]).translate([1.0]).contains([2.0])
    h = Polytope([[1.0, 1.0]], [1.0]).chebyshev_center()
    assert h[1] == np.inf and Polytope([[1.0, 1.0]], [1.0]).contains(h[0])


def test_zonotope_reduce_and_hull():
    rng = np.random.default_rng(3)
    Z = Zonotope(rng.normal(size=3), rng.normal(size=(3, 12)))
    assert Z.order == 4
    for order in (1, 2, 3):
        R = Z.reduce(order)
        assert R.n_generators <= order * 3
        D = rng.normal(size=(50, 3))
        assert np.all(R.support_many(D) >= Z.support_many(D) - 1e-12)  # outer approximation
    H = Z.interval_hull()
    np.testing.assert_allclose(H.support_many(np.eye(3)), Z.support_many(np.eye(3)))
    assert Z.reduce(10).n_generators == 12
    assert Z.contains(Z.center) and Z.contains(Z.support(np.ones(3))[1], tol=1e-7)
    assert not Z.contains(Z.support(np.ones(3))[1] + 1e-3 * np.ones(3))
    np.testing.assert_array_equal(
        Z.contains(np.vstack([Z.center, Z.center + 100.0])), [True, False]
    )
    assert Zonotope.from_box([0, 0], [1, 2]).interval_hull().hi.tolist() == [1.0, 2.0]
    assert Zonotope([1.0, 2.0]).support([1.0, 1.0])[0] == pytest.approx(3.0)


def test_validation_errors():
    with pytest.raises(InputError):
        Polytope([[1.0, np.nan]], [1.0])
    with pytest.raises(InputError):
        Polytope([[1.0, 0.0]], [1.0, 2.0])
    with pytest.raises(InputError):
        Polytope([1.0, 0.0], [1.0])
    with pytest.raises(InputError):
        Box([1.0, 0.0], [0.0, 1.0])
    with pytest.raises(InputError):
        Box([0.0], [1.0, 2.0])
    with pytest.raises(InputError):
        Zonotope([0.0, 0.0], np.ones((3, 2)))
    with pytest.raises(InputError):
        Polytope.from_box([0, 0], [1, 1]).support([1.0, 0.0, 0.0])
    with pytest.raises(InputError):
        Polytope.from_box([0, 0], [1, 1]).contains(np.zeros(3))
    with pytest.raises(InputError):
        MinkowskiSum(Box([0], [1]), Box([0, 0], [1, 1]))
    with pytest.raises(InputError):
        LinearMap(np.eye(3), Box([0, 0], [1, 1]))
    with pytest.raises(InputError):
        Polytope.from_box([0, 0], [1, 1]).minus(Box([0], [1]))
    with pytest.raises(InputError):
        Zonotope([0.0], [[1.0]]).reduce(0.5)
    assert issubclass(EmptySetError, InputError)
