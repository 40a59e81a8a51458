"""Smoke test of the QP benchmark (proxops.bench.qp) on a small sample."""

from __future__ import annotations

import json

import numpy as np
import pytest

import proxops.bench.qp as qp_bench
from proxops.bench.qp import build_problem, run
from proxops.control.tracking_example import ibs_like_case
from proxops.validation import InputError


def test_bench_small_run(monkeypatch):
    # the paper-like test case, so that the smoke test does not depend on the scenario layer
    monkeypatch.setattr(qp_bench, "build_problem", lambda: (ibs_like_case(), "test case"))
    notes: list[str] = []
    out = run(n_states=150, seed=1, n_other=20, n_cvxpy=10, note=notes.append)
    assert out["problem_source"] == "test case"
    # progress notes (`proxops bench qp` prints them): every stage announced, in order
    assert [n.split()[0] for n in notes] == ["building", "sampling", "timing", "timing",
                                             "timing", "compiling", "cvxpy"]
    json.dumps(out)  # JSON-ready
    for key in ("daqp", "cvxpy_clarabel", "osqp", "clarabel", "daqp_closed_loop"):
        assert out[key]["median_s"] > 0 and out[key]["p99_s"] >= out[key]["median_s"]
        assert out[key]["failures"] == 0
    assert out["n_states"] == out["daqp"]["n_states"] == 150
    assert out["cvxpy_clarabel"]["n_states"] == 10
    assert out["synthesis_s"] > 0 and out["qp"]["n_theta"] == 3
    assert out["ratios"]["cvxpy_clarabel_median_over_daqp"] > 1.0
    assert out["osqp"]["max_abs_diff_vs_daqp"] < 1e-4
    assert np.isfinite(out["max_abs_diff_between_backends"])


def test_build_problem_and_bad_inputs():
    case, source = build_problem()
    assert case.A.shape == (6, 6) and isinstance(source, str)
    for kwargs in ({"n_states": 0}, {"n_states": 2.5}, {"seed": "a"}):
        with pytest.raises(InputError):
            run(**kwargs)
