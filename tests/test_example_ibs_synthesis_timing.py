"""examples/ibs_synthesis_timing.py: both redundancy-removal paths keep the same rows."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "ibs_synthesis_timing.py"


def test_synthesis_timing_example(capsys):
    spec = importlib.util.spec_from_file_location("example_ibs_synthesis_timing", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main([])
    rows = out["remove_redundant"]
    assert len(rows) >= 3  # the tightened sets, Omega_a's iterations, the joint set
    for r in rows:
        assert r["identical"] and r["kept_warm"] == r["kept_cold"] <= r["rows"]
    assert any(r["kept_warm"] < r["rows"] for r in rows)
    assert '"synthesis_cpu_s"' in capsys.readouterr().out
