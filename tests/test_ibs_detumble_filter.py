"""The detumbling loop's reference filter (``detumble_filter_steps``, issue 10 session 6): the
reference is the mean of the last n clipped references k (H_z, -H_x), computed here from the
target's momentum; a checkpoint carries the history; bad values are input errors."""

import numpy as np
import pytest

from proxops import InputError
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission


def test_reference_is_the_mean_of_the_last_n_raw_references(tmp_path):
    n = 4
    sc = load_scenario(preset="zenit2", overrides={"parameters": {  # the truth's attitude:
        "detumble_filter_steps": n, "target_com_offset": [0.0, 0.0, 1.0],  # h computed here
        "target_attitude_source": "truth"}})
    m = IbsMission(sc)
    p = m.params
    raw, seen = [], []
    real = m.tuning.mpc.set_reference

    def capture(x_r):
        seen.append(np.array(x_r))
        return real(x_r)

    m.tuning.mpc.set_reference = capture
    for _ in range(12):
        # before the step: the state the step's reference uses (the preset's rate frame)
        h = m.target_momentum_clvlh(relative=p.detumble_rate_frame == "lvlh")
        lim = p.detumble_max_offset
        raw.append((np.clip(p.detumble_gain * h[2], -lim, lim),
                    np.clip(-p.detumble_gain * h[0], -lim, lim)))
        m.step()
    raw = np.array(raw)
    for k, x_r in enumerate(seen):
        want = raw[max(0, k - n + 1): k + 1].mean(axis=0)
        np.testing.assert_allclose(x_r[[0, 2]], want, rtol=1e-12, atol=1e-15)
        assert x_r[1] == 0.0 and np.all(x_r[3:] == 0.0)
    assert np.ptp(raw[:, 0]) > 1e-4  # the raw reference moves (the COM torque turns)
    # a checkpoint carries the history: the resumed mission computes the same next reference
    m.save(tmp_path / "m.ckpt")
    r = IbsMission.load(tmp_path / "m.ckpt", sc)
    np.testing.assert_array_equal(r.detumble_reference(), m.detumble_reference())


def test_one_step_is_the_unfiltered_loop():
    sc = load_scenario(preset="zenit2",
                       overrides={"parameters": {"target_attitude_source": "truth"}})
    assert sc.parameters.detumble_filter_steps == 1
    m = IbsMission(sc)
    for _ in range(3):
        m.step()
    h = m.target_momentum_clvlh(relative=m.params.detumble_rate_frame == "lvlh")
    lim, k = m.params.detumble_max_offset, m.params.detumble_gain
    x_r = m.detumble_reference()
    assert x_r[0] == np.clip(k * h[2], -lim, lim) and x_r[2] == np.clip(-k * h[0], -lim, lim)
    assert len(m._detumble_hist) == 0


@pytest.mark.parametrize("value", [0, -3, 2.5, True])
def test_bad_filter_length(value):
    with pytest.raises(InputError, match="detumble_filter_steps"):
        load_scenario(preset="zenit2", overrides={"parameters": {"detumble_filter_steps": value}})
