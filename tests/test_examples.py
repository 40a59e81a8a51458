"""The example scripts of ``examples/`` run (short horizons) and show what their header says."""

from __future__ import annotations

import numpy as np
import pytest

from example_module import EXAMPLES
from example_module import load_example as _load


def test_every_script_has_a_header_and_a_main():
    scripts = sorted(EXAMPLES.glob("*.py"))
    assert {p.stem for p in scripts} >= {"ibs_mission", "beam_model", "robust_mpc_synthesis",
                                         "hovering"}
    for p in scripts:
        text = p.read_text()
        assert text.startswith('"""') and "What it shows" in text and "def main(" in text, p


def test_beam_model_example(capsys):
    rows = _load("beam_model").main(n_alpha=60, n_beta=12)
    by = {(r["case"], r["method"]): np.array(r["force_clvlh_N"]) for r in rows}
    full = by[("nominal, axis along x", "exact")]
    # full impact: the whole thrust F_ITT = 0.1648 N (paper Table 6) pushes along -y
    assert full[1] == pytest.approx(-0.1648, rel=2e-3) and abs(full[0]) < 1e-9
    off = by[("1 m radial offset", "exact")]
    assert by[("1 m radial offset", "accurate")] == pytest.approx(off, rel=1e-2, abs=1e-5)
    assert abs(by[("3 m radial offset (partial)", "exact")][1]) < 0.1 * abs(full[1])
    assert "F_y [mN]" in capsys.readouterr().out


def test_robust_mpc_synthesis_example():
    out = _load("robust_mpc_synthesis").main(steps=12)
    assert out["in_X"] == out["in_U"] == 12  # robust constraint satisfaction with w in W
    assert out["fallbacks"] == 0


def test_hovering_example():
    out = _load("hovering").main(orbits=0.5, e0=0.1)
    assert out["approach_acquired"]
    assert out["time_in_box_pct"] >= 99.0


def test_ibs_mission_example():
    s = _load("ibs_mission").main(days=0.005)
    assert s["control_instants"] >= 3 and s["control_instants_outside_X"] == 0
    assert s["fuel_kg"]["total"] > 0.0
    assert 830.0 < s["final_altitude_km"] < 850.0
