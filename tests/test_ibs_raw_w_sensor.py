"""Raw navigation's W (issue 10, session 6): the controller-visible mismatch of a loop fed the
raw lidar sample is ``w + v+ - A v``; the paper's sensing term ``h_v`` does not cover it, the
derived ``h_v + |A| h_v`` (``w_raw_sensor_term = "difference"``) does."""

import numpy as np
import pytest

from example_module import load_example
from proxops import InputError
from proxops.scenarios.ibs_deorbit.design import build_design
from proxops.scenarios.ibs_deorbit.disturbances import disturbance_set
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters

raw = load_example("ibs_raw_w_usage")


def test_difference_term_is_h_v_plus_abs_A_h_v():
    p = IBSDeorbitParameters(navigation="raw")
    d_pap = disturbance_set(design=build_design(p))
    d_dif = disturbance_set(design=build_design(p.replace(w_raw_sensor_term="difference")))
    tu = p.time_unit
    h_v = d_pap.source("sensors").half_widths(tu)
    A = d_pap.design.model.A
    np.testing.assert_allclose(d_pap.contributions["sensors"], h_v, rtol=0, atol=0)
    np.testing.assert_allclose(d_dif.contributions["sensors"], h_v + np.abs(A) @ h_v, rtol=1e-15)
    # W is the sum of the contributions; the physical sources are unchanged
    np.testing.assert_allclose(d_dif.W.radius, sum(d_dif.contributions.values()), rtol=1e-14)
    np.testing.assert_allclose(d_dif.W.radius - d_pap.W.radius, np.abs(A) @ h_v, rtol=1e-12)
    np.testing.assert_array_equal(d_dif.process_half_widths, d_pap.process_half_widths)
    # the Kalman loop does not use the term (its sensing term comes from the filter)
    k = IBSDeorbitParameters(w_raw_sensor_term="difference")
    np.testing.assert_array_equal(disturbance_set(design=build_design(k)).W.radius,
                                  disturbance_set(design=build_design(
                                      k.replace(w_raw_sensor_term="paper"))).W.radius)


def test_bad_choice_is_an_input_error():
    with pytest.raises(InputError, match="w_raw_sensor_term"):
        IBSDeorbitParameters(w_raw_sensor_term="twice")


def test_raw_loop_mismatch_leaves_the_paper_W_and_stays_in_the_derived_one():
    pap = raw.usage(40, {})
    dif = raw.usage(40, {"w_raw_sensor_term": "difference"})
    for r in (pap, dif):
        assert r["split_check_max"] < 1e-12  # w_hat = w + (v+ - A v), recomputed here
        # the mission's own W check agrees with the recomputation from the recorded states
        np.testing.assert_allclose(r["mission_w_usage_max"], r["w_hat_over_W_max"], rtol=1e-9)
        assert max(r["w_truth_over_W_process_max"]) < 0.5  # the truth's own part is small
        assert r["outside_x"] == 0
    assert max(pap["w_hat_over_W_max"]) > 1.3  # the paper's sensing term: out of W
    assert max(pap["sensing_over_h_v_max"]) > 1.5  # v+ - A v exceeds h_v itself
    assert max(dif["w_hat_over_W_max"]) < 1.0  # the derived term: inside W


def test_certificate_rechecks_the_raw_sensing_term(tmp_path):
    import copy

    from proxops.scenarios.ibs_deorbit.certificate import (
        build_certificate,
        check_certificate,
        write_certificate,
    )
    from proxops.scenarios.ibs_deorbit.controller import tune

    p = IBSDeorbitParameters(navigation="raw", w_raw_sensor_term="difference")
    c = build_certificate(tune(p, 840.0, 500.0))
    ok, lines = check_certificate(write_certificate(tmp_path / "a.json", [c]))
    line = [s for s in lines if "V + |A| V" in s]
    assert ok and len(line) == 1 and "FAIL" not in line[0], "\n".join(lines)
    bad = copy.deepcopy(c)  # the sensing term back to h_v once (W kept): the line fails
    sens = next(s for s in bad["W"]["sources"] if s["name"] == "sensors")
    sens["contribution"] = sens["physical_half_widths"]
    ok, lines = check_certificate(write_certificate(tmp_path / "b.json", [bad]))
    line = [s for s in lines if "V + |A| V" in s]
    assert not ok and "FAIL" in line[0], "\n".join(lines)
