"""The detumbling loop fed the target-attitude EKF (``target_attitude_source``, issue 10 s8).

``"estimated"`` replaces the truth's attitude and rate in the loop by the estimate of
:class:`proxops.estimation.RigidBodyAttitudeFilter` fed noisy attitude samples; checked here
against the truth state of the closed loop: the estimate's errors are within a few of the
filter's own standard deviations, it finds the target's COM offset, the loop's reference is
that of the truth's momentum to within the estimate's error, ``"truth"`` leaves the mission
unchanged, a checkpoint resumes bit for bit, and bad values are refused before any work.
"""

import math

import numpy as np
import pytest

from proxops import InputError
from proxops.estimation.attitude import attitude_error
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission

D_TRUE = (0.5, 0.2, 0.8)  # m, body axes


@pytest.fixture(scope="module")
def tuning():
    """One synthesis for every mission here: the option does not change the controller."""
    return IbsMission(load_scenario(preset="zenit2")).tuning


def _mission(tuning, **params) -> IbsMission:
    sc = load_scenario(preset="zenit2", overrides={"parameters": params})
    return IbsMission(sc, tuning=tuning)


@pytest.fixture(scope="module")
def closed_loop(tuning):
    """Three hours of the estimated loop with an off-centre COM; the normalised errors."""
    m = _mission(tuning, target_attitude_source="estimated", target_com_offset=D_TRUE)
    z = []
    for k in range(90):
        m.step()
        flt = m._att_filter
        if k >= 30:  # after the start-up: error over the filter's own standard deviation
            e = np.concatenate([attitude_error(flt.q, m.y[12:16]), m.y[16:19] - flt.omega,
                                np.array(D_TRUE) - flt.d])
            z.append(e / np.sqrt(np.diag(flt.P)))
    return m, np.array(z)


def test_estimate_errors_match_the_filter_covariance(closed_loop):
    m, z = closed_loop
    rms = np.sqrt(np.mean(z**2, axis=0))
    # a consistent filter has rms 1 per component; the truth's +-5 % beam noise and the
    # chaser's navigation error are inside the torque PSD, so no component may exceed 2
    assert np.all(rms < 2.0), rms
    s = m.summary(0.0)
    assert s["target_attitude_source"] == "estimated"
    assert s["target_attitude_error_deg"]["rms"] < math.sqrt(3.0)  # better than one sample
    np.testing.assert_allclose(s["target_com_offset_estimate_m"], D_TRUE, atol=0.02)


def test_the_loop_reference_follows_the_truth_within_the_estimate_error(closed_loop):
    m, _ = closed_loop
    x_est = m.detumble_reference()
    h_true = m.target_momentum_clvlh(relative=True)  # the truth's attitude and rate
    k, lim = m.params.detumble_gain, m.params.detumble_max_offset
    x_true = np.clip([k * h_true[2], -k * h_true[0]], -lim, lim)
    # the reference's error is k I times the rate error (plus the attitude's rotation of H)
    flt = m._att_filter
    rate_sigma = float(np.sqrt(np.max(np.diag(flt.P)[3:6])))
    h_sigma = m.truth._phys[10] * rate_sigma + np.linalg.norm(h_true) * math.radians(3.0)
    np.testing.assert_allclose(x_est[[0, 2]], x_true, atol=4.0 * k * h_sigma)
    assert np.any(np.abs(x_true) > 4.0 * k * h_sigma)  # the test is not vacuous


def test_truth_source_is_the_previous_loop(tuning):
    assert load_scenario(preset="zenit2").parameters.target_attitude_source == "estimated"
    a = _mission(tuning, target_attitude_source="truth")
    b = _mission(tuning, target_attitude_source="truth", target_attitude_noise_deg=5.0,
                 target_attitude_com_sigma_m=0.0, target_attitude_torque_psd=1.0)
    for _ in range(5):
        a.step()
        b.step()
    np.testing.assert_array_equal(a.y, b.y)
    assert b._att_filter is None
    assert "target_attitude_error_deg" not in b.summary(0.0)


def test_checkpoint_resumes_the_estimate_bit_for_bit(tuning, tmp_path):
    sc = load_scenario(preset="zenit2", overrides={"parameters": {
        "target_attitude_source": "estimated", "target_com_offset": D_TRUE}})
    a = IbsMission(sc, tuning=tuning)
    for _ in range(6):
        a.step()
    path = a.save(tmp_path / "ck.pkl")
    b = IbsMission.load(path, sc)
    for _ in range(6):
        a.step()
        b.step()
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a._att_filter.P, b._att_filter.P)
    assert a.summary(0.0)["target_attitude_error_deg"] == b.summary(0.0)[
        "target_attitude_error_deg"]


def test_a_lost_filter_is_restarted_from_two_new_samples(tuning):
    """A rate estimate 0.5 deg/s off (the target 60 deg from the prediction at the next
    sample) fails the innovation gate on 3 samples in a row, and the filter starts again from
    two new samples (measured: the updates alone do not absorb it); a filter whose covariance
    is lost (NaN) is restarted at once."""
    m = _mission(tuning, target_attitude_source="estimated")
    for _ in range(10):
        m.step()
    assert m._att_filter.healthy() and m.summary(0.0)["target_attitude_restarts"] == 0
    m._att_filter.omega = m._att_filter.omega + np.radians([0.5, 0.0, 0.0])  # the prior
    m.step()  # of this step's update was predicted before: it predicts the next one
    m.step()
    assert m._att_filter.last_nis > 50.0  # the gate sees it
    for _ in range(8):
        m.step()
    flt = m._att_filter
    assert flt.healthy() and m.summary(0.0)["target_attitude_restarts"] == 1
    assert math.degrees(np.linalg.norm(attitude_error(flt.q, m.y[12:16]))) < 3.0
    m._att_filter.P[:] = np.nan
    m.step()
    assert m._att_filter is None and m.summary(0.0)["target_attitude_restarts"] == 2
    for _ in range(10):
        m.step()
    flt = m._att_filter
    assert flt is not None and flt.healthy()
    assert math.degrees(np.linalg.norm(attitude_error(flt.q, m.y[12:16]))) < 3.0


@pytest.mark.parametrize("field, value", [
    ("target_attitude_source", "lidar"),
    ("target_attitude_noise_deg", 0.0),
    ("target_attitude_noise_deg", True),
    ("target_attitude_torque_psd", -1e-3),
    ("target_attitude_com_sigma_m", float("inf")),
    ("target_attitude_rate_sigma0_deg_s", 0.0),
])
def test_bad_values_are_refused(field, value):
    with pytest.raises(InputError) as exc:
        load_scenario(preset="zenit2", overrides={"parameters": {field: value}})
    assert field in str(exc.value)
