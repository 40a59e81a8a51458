"""examples/ibs_out_of_plane_diagnostics.py (issue 10, session 5): the out-of-plane one-step
mismatch of the truth is the J2 turn of the LVLH frame (an independent formula)."""

from example_module import load_example

diag = load_example("ibs_out_of_plane_diagnostics")


def test_out_of_plane_mismatch_is_the_j2_frame_term():
    f = diag.frame(150)
    assert abs(f["slope"] - 1.0) < 0.02
    assert f["rms_after_frame_term_m"] < 0.02 * f["rms_mismatch_m"]
    assert 2e-4 < f["max_frame_term_m"] < 3e-3

