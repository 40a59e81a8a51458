"""Hovering sweeps (thesis Sec. 5.6.2-5.6.3) through the campaign runner, 2 cases."""

import json

import numpy as np
import pytest

from proxops.scenarios.hovering import STUDIES, load_scenario, run_hovering_sweep, study_cases
from proxops.validation import InputError


def test_study_cases_follow_the_thesis_grids():
    sc = load_scenario()
    ecc = study_cases("hovering-eccentricity", sc, 50)
    assert len(ecc) == 50 and ecc[0]["e0"] == 0.0 and ecc[-1]["e0"] == pytest.approx(0.6)
    assert sum(c["keep_series"] for c in ecc) == 4
    mib = study_cases("hovering-min-impulse", sc, 50)
    assert mib[0]["dv_min_m_s"] == pytest.approx(1e-4) and mib[-1]["dv_min_m_s"] == 1e-2
    assert all(c["e0"] == 0.004 and c["dv_max_m_s"] == 0.1 for c in mib)
    sat = study_cases("hovering-saturation", sc, 50)
    assert sat[0]["dv_max_m_s"] == pytest.approx(1e-3) and sat[-1]["dv_max_m_s"] == 0.1
    assert np.all(np.diff([c["dv_max_m_s"] for c in sat]) > 0)
    with pytest.raises(InputError, match="study"):
        study_cases("hovering-foo", sc, 2)
    with pytest.raises(InputError, match="cases"):
        study_cases(STUDIES[0], sc, 0)


def test_two_case_sweep_returns_every_controller(tmp_path):
    sc = load_scenario(overrides={"simulation": {"hover_orbits": 1.0}})
    recs, figs = run_hovering_sweep("hovering-saturation", sc, tmp_path, workers=1, cases=2,
                                    progress=False)
    assert len(recs) == 2
    for rec in recs:
        assert rec["error"] is None, rec["traceback"]
        res = rec["result"]
        assert res["approach_acquired"]
        assert set(res["controllers"]) == {"event", "event-reactive", "global", "global-30"}
        # floors from the 50-case study (docs/RESULTS.md: minima 99.0 / 99.0 / 94.5 / 90.7 %
        # over 10 orbits), lowered for one orbit; a controller that lets the follower drift
        # out of the box fails here
        floor = {"event": 98.5, "event-reactive": 98.5, "global": 85.0, "global-30": 80.0}
        for kind, m in res["controllers"].items():
            assert floor[kind] <= m["time_in_box_pct"] <= 100.0, (kind, m)
            assert m["impulses_executed"] <= m["impulses_computed"] or kind.startswith("event")
            assert m["controller_cpu_s"] > 0.0
        assert res["controllers"]["global"]["impulses_computed"] > 0
    assert (tmp_path / "campaign.parquet").is_file()
    summ = json.loads((tmp_path / "study_summary.json").read_text())
    assert summ["cases_ok"] == 2 and "cpu_ratio_global_over_event" in summ
    assert {p.name for p in figs} == {"fig5_20_box_and_fuel.png", "fig5_21_triggers.png"}
    assert all(p.is_file() for p in figs)
