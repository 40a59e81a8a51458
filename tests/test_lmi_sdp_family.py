"""The K_c SDP compiled once with lambda as a parameter (issue 10, synthesis speed) against the
same SDP built with constants for each lambda: the same gains to the last bit, and each gain
satisfies the LMIs it was designed by (an independent eigenvalue check)."""

from __future__ import annotations

import numpy as np
import pytest

from proxops.control.lmi_gain import _sdp_family, _solve_sdp, disturbance_generators
from proxops.control.tracking_example import ibs_like_case


@pytest.fixture(scope="module")
def data():
    case = ibs_like_case()
    Xn, Un = case.X.normalize(), case.U.normalize()
    G = disturbance_generators(case.W)
    return case, (case.A, case.B, G, Xn.A, Xn.b, Un.A, Un.b)


@pytest.mark.parametrize("objective", ["sum", "max"])
def test_family_equals_per_lambda_problems(data, objective):
    case, args = data
    solve = _sdp_family(*args, objective, "CLARABEL")
    for lam in (0.02, 0.2, 0.7):
        ref = _solve_sdp(*args, lam, objective, "CLARABEL")
        got = solve(lam)
        assert ref is not None and got is not None
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
        K, S = got
        A_K = case.A + case.B @ K
        # (i): A_K S A_K' <= lambda S, i.e. lambda S - A_K S A_K' is PSD (to solver accuracy)
        M = lam * S - A_K @ S @ A_K.T
        assert np.linalg.eigvalsh(0.5 * (M + M.T))[0] > -1e-6 * np.max(np.abs(S))
        # (ii): every generator of W in (1 - sqrt(lam)) E(S): g' S^-1 g summed <= (1-sqrt)^2
        G = args[2]
        sig = (1.0 - np.sqrt(lam)) ** 2
        w = G @ np.sign(np.random.default_rng(0).uniform(-1, 1, (G.shape[1], 50)))
        q = np.einsum("ij,ij->j", w, np.linalg.solve(S, w))
        assert np.all(q <= sig * (1.0 + 1e-5))
