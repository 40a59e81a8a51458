"""Robustness certificate of an IBS tuning: written, re-verified, and caught when wrong."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from proxops.cli import main
from proxops.scenarios.ibs_deorbit.certificate import (
    build_certificate,
    check_certificate,
    write_certificate,
)
from proxops.scenarios.ibs_deorbit.controller import tune
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters
from proxops.validation import InputError


@pytest.fixture(scope="module")
def certificate():
    return build_certificate(tune(IBSDeorbitParameters(), 840.0, 500.0))


def _check(tmp_path, cert, name="c.json"):
    path = write_certificate(tmp_path / name, [cert])
    return check_certificate(path)


def test_certificate_content_and_check(certificate, tmp_path):
    c = certificate
    assert c["omega_a"]["invariant"] and c["omega_a"]["invariance_violation"] <= 1e-7
    assert c["tightened_sets"]["min_margin"] > 0
    assert c["tightened_sets"]["lp_status"] == ["optimal"]
    assert 0 < c["K_c"]["tightening_score_worst"] < 1
    w = np.array(c["W"]["half_widths"])
    total = sum(np.array(s["contribution"]) for s in c["W"]["sources"])
    np.testing.assert_allclose(total, w)
    assert c["navigation"] is not None and c["tuning"]["navigation"] == "kalman"
    assert c["no_fire"]["on_time_flown_s"] == pytest.approx(
        min(c["no_fire"]["on_time_derived_s"].values()))
    ok, lines = _check(tmp_path, c)
    assert ok, "\n".join(lines)
    assert main(["design", "ibs-deorbit", "--check", str(tmp_path / "c.json")]) == 0


@pytest.mark.parametrize("corrupt", ["omega", "contribution", "W", "nav"])
def test_check_fails_on_a_wrong_certificate(certificate, tmp_path, corrupt):
    c = copy.deepcopy(certificate)
    if corrupt == "omega":  # cut a face of Omega_a inwards: no longer invariant
        b = np.array(c["matrices"]["omega_b"])
        j = int(np.argmax(b))
        b[j] *= 0.5
        c["matrices"]["omega_b"] = b.tolist()
    elif corrupt == "contribution":  # a source's contribution halved: W is not their sum
        c["W"]["sources"][2]["contribution"] = (
            0.5 * np.array(c["W"]["sources"][2]["contribution"])).tolist()
    elif corrupt == "W":  # W grown: the tightened sets of the saved gain become empty
        c["W"]["half_widths"] = (3.0 * np.array(c["W"]["half_widths"])).tolist()
    else:  # navigation error bound halved: the series summed again disagrees
        c["navigation"]["e_inf"] = (0.5 * np.array(c["navigation"]["e_inf"])).tolist()
    ok, lines = _check(tmp_path, c)
    assert not ok, "\n".join(lines)
    assert any("FAIL" in line for line in lines)
    path = tmp_path / "c.json"
    assert main(["design", "ibs-deorbit", "--check", str(path)]) == 1


def test_check_bad_file(tmp_path):
    with pytest.raises(InputError, match="check"):
        check_certificate(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"nothing": 1}))
    with pytest.raises(InputError, match="not a certificate"):
        check_certificate(bad)


def test_warm_lps_give_the_fresh_lps_figures():
    """The certificate's warm-started models (one per family of LPs) against one fresh SciPy
    LP per question, written out here: every Chebyshev radius of X ⊖ H(i), U ⊖ K_c H(i) and
    the invariance violation of Omega_a agree to LP round-off."""
    from scipy.optimize import linprog

    tuning = tune(IBSDeorbitParameters(), 740.0, 480.0)
    c = build_certificate(tuning)
    d = tuning.mpc.design

    def radius(P):
        A = P.A
        res = linprog(np.r_[np.zeros(A.shape[1]), -1.0],
                      A_ub=np.hstack([A, np.linalg.norm(A, axis=1)[:, None]]), b_ub=P.b,
                      bounds=(None, None), method="highs")
        assert res.status == 0
        return -res.fun

    ts = c["tightened_sets"]
    np.testing.assert_allclose(ts["chebyshev_radius_states"], [radius(P) for P in d.state_sets],
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ts["chebyshev_radius_inputs"], [radius(P) for P in d.input_sets],
                               rtol=1e-9, atol=1e-12)
    Om, A_a, n = d.omega_a, d.A_lifted, d.n
    G = np.linalg.matrix_power(d.A_Kc, d.N - 1)
    la = np.abs(Om.A[:, :n] @ G) @ np.asarray(d.W.radius)  # h_{L_a}(a_j), W a box
    viol = -np.inf
    for j in range(Om.n_constraints):
        res = linprog(-(A_a.T @ Om.A[j]), A_ub=Om.A, b_ub=Om.b, bounds=(None, None),
                      method="highs")
        assert res.status == 0
        viol = max(viol, -res.fun + la[j] - Om.b[j])
    assert abs(c["omega_a"]["invariance_violation"] - viol) <= 1e-9
    assert c["omega_a"]["lp_status"] == ["optimal"]
