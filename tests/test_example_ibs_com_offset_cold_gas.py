"""examples/ibs_com_offset_cold_gas.py (issue 10, session 6): with the target's COM off its
centre the beam torque F x d turns with the target and the detumbling reference follows it."""

import numpy as np

from example_module import load_example
from proxops.ibs import full_impact_force
from proxops.scenarios.ibs_deorbit.parameters import IBSDeorbitParameters

com = load_example("ibs_com_offset_cold_gas")


def test_com_torque_moves_the_detumbling_reference():
    # session 6's loop, the one measured here (the truth's attitude, the inertial rate frame)
    inertial = {"detumble_rate_frame": "inertial", "target_attitude_source": "truth"}
    base = com.variant(120, [0.0, 0.0, 0.0], inertial)
    off = com.variant(120, [0.0, 0.0, 1.0], inertial)
    assert base["fxd_rms_N_m"] == [0.0, 0.0, 0.0]
    # |F x d| <= |F| |d| with F the full-impact beam force (independent of the example)
    f = full_impact_force(IBSDeorbitParameters().beam_parameters())
    mag = float(np.linalg.norm(off["fxd_rms_N_m"]))
    assert 0.2 * f < mag <= 1.01 * f
    assert off["fxd_rms_N_m"][1] < 1e-9 * mag  # F along -y: no torque about y from d
    # the reference moves several times more with the offset (the measured cause)
    ratio = np.array(off["x_r_step_change_rms_m"]) / base["x_r_step_change_rms_m"]
    assert ratio[0] > 10.0 and ratio[1] > 2.0  # 21 x / 2.3 x measured over these 4 hours
    for r in (base, off):
        assert r["outside_x"] == 0 and r["qp_fallbacks"] == 0
        assert sum(r["cold_gas_kg"]) > 0.0
