"""`sweep ibs-mc`: random whole-mission cases, resumable, at a very short horizon."""

import json

import numpy as np
import pytest

from proxops.cli import main
from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.design import state_set
from proxops.scenarios.ibs_deorbit.montecarlo import mc_cases


def test_cases_are_reproducible_and_inside_x(tmp_path):
    sc = load_scenario(preset="quick")
    a = mc_cases(sc, 5, tmp_path, seed=3)
    b = mc_cases(sc, 5, tmp_path, seed=3)
    assert a == b
    X = state_set(sc.parameters)
    for c in a:
        p = c["config"]["parameters"]
        assert abs(np.linalg.norm(p["q_ib0"]) - 1.0) < 1e-12
        assert 0.1 <= np.linalg.norm(p["omega_t0_deg"]) <= 0.3
        assert 8700.0 <= p["m_t"] <= 9300.0
        off = np.asarray(p["r_c0_tlvlh"]) - np.asarray(sc.parameters.r_c0_tlvlh)
        assert X.contains(np.r_[off, 0, 0, 0])
    assert len({c["config"]["simulation"]["seed"] for c in a}) == 5
    # COM offset (structural ball of 1 m + fuel along the axis up to 1 m): inside the bounds,
    # spread over them, and drawn last so that the other fields do not depend on it
    d = np.array([c["config"]["parameters"]["target_com_offset"] for c in
                  mc_cases(sc, 40, tmp_path, seed=3)])
    assert np.all(np.hypot(d[:, 0], d[:, 1]) <= 1.0) and np.all(np.abs(d[:, 2]) <= 2.0)
    assert np.linalg.norm(d, axis=1).max() > 1.0 and np.abs(d[:, 2]).max() > 1.2
    none = mc_cases(sc, 5, tmp_path, seed=3, com_scale=0.0)
    for x, y in zip(a, none, strict=True):
        px, py = dict(x["config"]["parameters"]), dict(y["config"]["parameters"])
        assert py.pop("target_com_offset") == [0.0, 0.0, 0.0]
        px.pop("target_com_offset")
        assert px == py
    from proxops import InputError

    with pytest.raises(InputError, match="com_scale"):
        mc_cases(sc, 1, tmp_path, com_scale=2.5)


def test_sweep_runs_and_resumes(tmp_path):
    out = tmp_path / "mc"
    args = ["sweep", "ibs-mc", "--preset", "quick", "--runs", "1", "--days", "0.004",
            "--workers", "1", "--quiet", "--out", str(out)]
    assert main(args) == 0
    doc = json.loads((out / "campaign.json").read_text())
    dist = doc["distribution"]
    assert dist["runs"] == 1 and dist["failed"] == 0 and dist["constraint_violations_total"] == 0
    assert (out / "campaign.parquet").exists() and (out / "report.html").exists()
    assert len(list((out / "figures").glob("mc_*.png"))) == 2
    first = (out / "cases" / "case-0000" / "summary.json").read_text()
    # the same folder again is refused (the run-folder rule); --resume reads the finished
    # cases back (no re-run)
    assert main(args) == 2
    assert main([*args[:-2], "--resume", str(out)]) == 0
    assert (out / "cases" / "case-0000" / "summary.json").read_text() == first
    with pytest.raises(SystemExit):  # argparse: --runs = 0: must be an integer >= 1
        main(["sweep", "ibs-mc", "--runs", "0", "--out", str(out)])


def test_a_failed_mission_stays_out_of_the_distributions():
    """A mission that stopped midway ("failed") keeps its partial summary; its values must
    not enter the distributions (issue 10: one case stopped at day 108 and its fuel and
    firings were counted as a whole deorbit's)."""
    from proxops.scenarios.ibs_deorbit.montecarlo import METRICS, distribution

    def rec(i, status, fuel, error=None):
        result = None if error else {**{k: 1.0 for k in METRICS}, "status": status,
                                     "fuel_total_kg": fuel, "outside_X": 0}
        return {"params": {"index": i}, "result": result, "error": error}

    records = [rec(0, "deorbited", 160.0), rec(1, "deorbited", 170.0),
               rec(2, "failed", 90.0), rec(3, "time-limit", 150.0), rec(4, None, 0, "boom")]
    d = distribution(records, "zenit2", 5)
    assert d["failed"] == 2
    assert [(f["case"], f["status"]) for f in d["failed_cases"]] == [(2, "failed"), (4, "error")]
    assert d["fuel_total_kg"]["min"] == 150.0 and d["fuel_total_kg"]["max"] == 170.0
    assert d["fuel_total_kg"]["mean"] == (160.0 + 170.0 + 150.0) / 3
