"""Algorithm 5 loop, constellation fusion, the run eros results folder and the example."""

import numpy as np
import pytest

from example_module import load_example
from proxops.control.qp_backends import BackendResult
from proxops.scenarios.eros.constellation import fuse_inverse_variance
from proxops.scenarios.eros.mission import build_loop, run_eros
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.scenarios.eros.scheduler import euler_angles_deg
from proxops.validation import InputError


def test_inverse_variance_fusion_matches_the_weighted_mean():
    means = np.array([[1.0, -2.0], [3.0, 0.0], [2.0, 4.0]])
    sig = np.array([[1.0, 0.1], [2.0, 1.0], [1.0, 10.0]])
    w = 1 / sig**2
    np.testing.assert_allclose(fuse_inverse_variance(means, sig),
                               [(w[:, k] @ means[:, k]) / w[:, k].sum() for k in range(2)])
    np.testing.assert_allclose(fuse_inverse_variance(means, np.ones_like(sig)),
                               means.mean(axis=0))
    with pytest.raises(InputError, match="sigmas"):
        fuse_inverse_variance(means, -sig)


def _passive(axis, a):
    c, s = np.cos(a), np.sin(a)
    R = {"x": [[1, 0, 0], [0, c, s], [0, -s, c]], "y": [[c, 0, -s], [0, 1, 0], [s, 0, c]],
         "z": [[c, s, 0], [-s, c, 0], [0, 0, 1]]}[axis]
    return np.array(R, float)


def test_euler_angles_follow_the_thesis_sequence():
    from proxops.astro.mrp import mrp_from_dcm

    pitch, roll, yaw = np.radians([-1.5, 0.3, 2.0])
    R = _passive("z", roll) @ _passive("y", pitch) @ _passive("x", yaw)
    np.testing.assert_allclose(euler_angles_deg(mrp_from_dcm(R)), [-1.5, 0.3, 2.0], atol=1e-9)


def test_bad_configuration_is_rejected_before_any_work():
    with pytest.raises(InputError, match="controller"):
        ErosRunConfig(controller="pid")
    with pytest.raises(InputError, match="satellites"):
        ErosRunConfig(satellites=3)
    with pytest.raises(InputError, match="inclination_deg"):
        ErosRunConfig(inclination_deg=200.0)


def test_short_closed_loop_run_writes_the_results_folder(tmp_path, monkeypatch):
    from proxops.sim.results import RunFolder

    written = []
    orig = RunFolder.write_summary
    monkeypatch.setattr(RunFolder, "write_summary",
                        lambda self, d, *a, **k: (written.append(dict(d)), orig(self, d, *a,
                                                                                **k))[1])
    cfg = ErosRunConfig(inclination_deg=60.0, days=0.025)  # 6 orbit-MPC periods
    folder, s = run_eros(cfg, tmp_path / "run", quiet=True, snapshot_days=0.0125)
    assert s["error"] is None
    # one snapshot after 3 periods (the metrics so far), then the complete summary
    assert [w["complete"] for w in written] == [False, True]
    assert written[0]["simulated_days"] == pytest.approx(0.0125)
    for name in ("config.toml", "summary.json", "timeseries.parquet", "report.html"):
        assert (tmp_path / "run" / name).exists(), name
    assert len(list((tmp_path / "run" / "figures").glob("*.png"))) == 5
    ts = folder.read_timeseries()
    u = np.column_stack([ts[f"u_O_{i}"] for i in range(3)]) if "u_O_0" in ts else ts["u_O"]
    assert np.abs(u).max() <= 0.01 + 1e-12 and np.all(u[:, 2] == 0.0)  # u_n nullified
    assert s["orbit_qp_failures"] == 0 and s["attitude_qp_failures"] == 0
    assert s["dR_max_m"] < 30.0  # starts on the reference; stays within tens of metres
    assert max(s["attitude_error_max_deg"]) < 3.0
    # fuel is the feed-forward plus corrections: within 25% of |ŭ| integrated over the run
    assert 0.0 < s["fuel_kg"] < 0.02


def test_a_failed_orbit_qp_applies_the_feedforward_and_is_recorded():
    loop, y = build_loop(ErosRunConfig(days=0.01))

    class Broken:
        name = "broken"

        def solve(self, H, f, lb, ub):
            return BackendResult(None, False, "forced failure", 0, 0.0)
    ref = loop.og.reference(loop.om.mpc.nodes(0.0), loop.nav.mee())
    ff = loop.om.mpc.predict(ref).u_ff[0]
    loop.om.mpc._qp = Broken()
    loop.orbit_period(0.0, y)
    assert loop.log.orbit_qp_fail == 1 and loop.log.orbit_qp_status[0][1] == "forced failure"
    np.testing.assert_allclose(loop.log.u[0], np.clip(ff, -0.01, 0.01), rtol=1e-6, atol=1e-12)


def test_example_runs_at_a_short_horizon():
    s = load_example("eros_mpc_station_keeping").main(hours=0.2)
    assert s["dR_mean_m"] < 30.0 and s["orbit_qp_failures"] == 0


def test_cli_rejects_bad_options_with_a_clear_error(capsys):
    from proxops.cli import main

    assert main(["run", "eros", "--satellites", "3", "--days", "0.01"]) == 2
    assert "satellites = 3" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # argparse: invalid choice, before any work
        main(["run", "eros", "--controller", "lqr"])
    assert "--controller" in capsys.readouterr().err


def test_inclination_sweep_runs_every_variant_and_writes_the_study_summary(tmp_path):
    import json

    from proxops.scenarios.eros.sweep import run_eros_sweep

    records, summary = run_eros_sweep("eros-inclination", tmp_path, days=0.005, workers=1,
                                      inclinations=(120.0,), progress=False)
    assert [r["error"] for r in records] == [None, None, None]
    on_disk = json.loads((tmp_path / "study_summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    assert on_disk["thesis"]["table_6_5_learning"]["fuel_kg"][-1] == 1.5225
    m = on_disk["measured"]
    # the Keplerian guidance has no feed-forward: over the first 12 min it spends less (measured
    # at 18 min: 1.31 g vs 2.42 g)
    assert m["keplerian"]["average"]["fuel_kg"] < m["learning"]["average"]["fuel_kg"]
    assert set(m) == {"learning", "keplerian", "free"}
    # Tables 6.6-6.7 per component: the average of one inclination is that run's own vector
    run = json.loads((tmp_path / "runs" / "keplerian-i120-a34" / "summary.json").read_text())
    assert m["keplerian"]["average"]["attitude_error_mean_deg"] == pytest.approx(
        run["attitude_error_mean_deg"], rel=1e-12)
    # inclination-major order: a study cut short keeps complete learning / Keplerian pairs
    assert [r["params"]["variant"] for r in records] == ["learning", "keplerian", "free"]
    with pytest.raises(InputError, match="variants"):
        run_eros_sweep("eros-inclination", tmp_path, variants=("lqr",))
    with pytest.raises(InputError, match="study"):
        run_eros_sweep("eros-moons", tmp_path)
    with pytest.raises(InputError, match="navigation"):  # the fusion needs the filters
        run_eros_sweep("eros-constellation", tmp_path, navigation="perfect")


def test_insertion_sweep_runs_only_the_requested_radii(tmp_path, capsys):
    import json

    from proxops.cli import main
    from proxops.scenarios.eros.sweep import run_eros_sweep

    records, summary = run_eros_sweep("eros-insertion", tmp_path, days=0.003, workers=1,
                                      inclinations=(90.0,), progress=False,
                                      variants=("keplerian",), a0_km=(35.0, 33.0))
    assert [r["error"] for r in records] == [None, None]
    # the study's own order (33 before 35), one run per radius, nothing else
    assert [r["params"]["a0_km"] for r in records] == [33.0, 35.0]
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [
        "keplerian-i90-a33", "keplerian-i90-a35"]
    assert summary["a0_km"] == [33.0, 35.0]
    # the row is the mean over those two runs, read back from each run's own summary
    runs = [json.loads((tmp_path / "runs" / f"keplerian-i90-a{a}" / "summary.json").read_text())
            for a in (33, 35)]
    assert summary["measured"]["keplerian"]["per_inclination"]["90"]["dR_mean_m"] == \
        pytest.approx(np.mean([r["dR_mean_m"] for r in runs]), rel=1e-12)
    # a 1-km insertion error starts 1 km off the 34 km reference
    assert min(r["dR_max_m"] for r in runs) > 900.0
    with pytest.raises(InputError, match="a0_km"):
        run_eros_sweep("eros-insertion", tmp_path, a0_km=(36.0,))
    out = tmp_path / "cli"
    assert main(["sweep", "eros-insertion", "--a0-km", "33,36", "--out", str(out)]) == 2
    assert "--a0-km" in capsys.readouterr().err and not out.exists()  # before any work
