"""examples/ibs_step_profile.py and examples/ibs_step_ab.py: the step's CPU split adds up,
and the in-process A/B finds two copies of the same code identical and a changed bit."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from example_module import load_example


def test_step_profile_parts_add_up():
    out = load_example("ibs_step_profile").profile(steps=6, warmup=3)
    parts = out["parts_cpu_us"]
    assert set(parts) >= {"truth", "mpc", "attitude_update", "attitude_predict", "recorder",
                          "rest"}
    assert all(parts[k] > 0.0 for k in ("truth", "mpc", "attitude_predict", "recorder"))
    assert sum(parts.values()) == pytest.approx(out["step_cpu_us"], rel=1e-9)
    assert out["truth_rhs_per_step"] > 10


@pytest.fixture
def proxops_modules_restored():
    """The A/B example swaps the ``proxops`` modules in ``sys.modules``; put the test
    process's own back afterwards, or later tests on this worker would meet classes of
    another module object (``isinstance`` false for a ``Polytope``)."""
    def own():
        return {k: v for k, v in sys.modules.items() if k == "proxops" or k.startswith("proxops.")}

    saved = own()
    yield
    for name in own():
        del sys.modules[name]
    sys.modules.update(saved)


def test_step_ab_same_code_is_identical(capsys, proxops_modules_restored):
    ab = load_example("ibs_step_ab")
    src = str(Path(__file__).resolve().parents[1] / "src")
    out = ab.main([src, "4", "2"])  # this checkout against itself
    assert out["identical"] and out["differences"] == [] and out["recorded_rows"] == 24
    assert '"ratio_B_over_A"' in capsys.readouterr().out
    mods = ab._load(None)  # the comparison sees one changed bit of the state
    a, b = ab._build(mods, 3), ab._build(mods, 3)
    assert ab._differences(a, b) == []
    b.y = b.y.copy()
    b.y[0] = float(b.y[0]) * (1.0 + 2.0**-52)
    assert ab._differences(a, b) == ["y"]
