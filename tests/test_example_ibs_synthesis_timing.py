"""examples/ibs_synthesis_timing.py: both redundancy-removal paths keep the same rows."""

from __future__ import annotations

from example_module import load_example


def test_synthesis_timing_example(capsys):
    out = load_example("ibs_synthesis_timing").main([])
    rows = out["remove_redundant"]
    assert len(rows) >= 3  # the tightened sets, Omega_a's iterations, the joint set
    for r in rows:
        assert r["identical"] and r["kept_warm"] == r["kept_cold"] <= r["rows"]
    assert any(r["kept_warm"] < r["rows"] for r in rows)
    assert '"synthesis_cpu_s"' in capsys.readouterr().out
