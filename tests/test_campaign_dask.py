"""Campaign runner on a Dask LocalCluster (loopback only), addressed by its scheduler string."""

from __future__ import annotations

import json

import numpy as np
import pytest

from proxops.campaign import case_rng, monte_carlo_cases, run_campaign

distributed = pytest.importorskip("distributed")


def noisy_task(case: dict) -> dict:
    if case["mc_index"] == 4:
        raise RuntimeError("case 4 fails on purpose")
    rng = case_rng(case)
    return {"draw": float(rng.normal()), "k_gain": case["k_gain"]}


def _strip(records: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in ("wall_s", "traceback")} for r in records]


def test_dask_local_cluster_matches_inline() -> None:
    cases = monte_carlo_cases(8, seed=7, sampler=lambda rng: {"k_gain": rng.uniform(0.1, 1.0)})
    inline = run_campaign(noisy_task, cases, workers=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        remote = run_campaign(noisy_task, cases, scheduler=address, progress=False)
        with distributed.Client(cluster) as client:  # an existing client is used, not closed
            again = run_campaign(noisy_task, cases[:3], scheduler=client, progress=False)
            assert client.status == "running"
    assert _strip(remote) == _strip(inline)
    assert remote[4]["error"] == "RuntimeError: case 4 fails on purpose"
    assert [r["result"] for r in again] == [r["result"] for r in inline[:3]]
    assert np.isfinite([r["result"]["draw"] for r in remote if not r["error"]]).all()


def _campaign_results(folder) -> list[dict]:
    records = json.loads((folder / "campaign.json").read_text())["records"]
    return [{"params": r["params"], "error": r["error"],
             "result": {k: v for k, v in r["result"].items() if not k.endswith("wall_s")}}
            for r in records]


def test_cli_sweep_on_a_local_cluster_matches_the_local_run(tmp_path, capsys) -> None:
    # the user's path: `proxops sweep ... --scheduler ADDR` against a running scheduler gives
    # the records of `--workers 1`, and writes the same campaign files and report
    from proxops.cli import main

    argv = ["sweep", "nrho-location", "--cases", "2", "--quiet"]
    assert main([*argv, "--workers", "1", "--out", str(tmp_path / "local")]) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        rc = main([*argv, "--scheduler", cluster.scheduler_address,
                   "--out", str(tmp_path / "dask")])
    assert rc == 0
    local, remote = _campaign_results(tmp_path / "local"), _campaign_results(tmp_path / "dask")
    assert len(remote) == 2 and all(r["error"] is None for r in remote)
    assert remote == local
    info = json.loads((tmp_path / "dask" / "campaign.json").read_text())
    assert info["mode"] == "dask" and info["scheduler"].startswith("tcp://127.0.0.1:")
    assert (tmp_path / "dask" / "report.html").is_file()
    assert "report:" in capsys.readouterr().out


def test_ibs_mc_sends_the_workers_an_absolute_folder(tmp_path, monkeypatch) -> None:
    # Dask workers run in their own working folders: a relative --out must reach the case
    # folders as an absolute path (a local pool inherits the cwd, so there it stays as given)
    import proxops.scenarios.ibs_deorbit.montecarlo as mc
    from proxops.cli import main

    seen = {}

    def fake_sweep(scenario, out, **kw):
        seen["out"], seen["scheduler"] = out, kw["scheduler"]
        return [], {"failed": 0, "constraint_violations_total": 0}

    monkeypatch.setattr(mc, "run_mc_sweep", fake_sweep)
    monkeypatch.setattr("proxops.cli.ibs.check_scheduler", lambda address: None)
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "ibs-mc", "--preset", "quick", "--runs", "2", "--quiet",
                 "--scheduler", "tcp://127.0.0.1:1", "--out", "rel/mc"]) == 0
    assert seen["out"].is_absolute() and seen["out"] == tmp_path / "rel" / "mc"


def test_eros_sweeps_send_the_workers_an_absolute_folder(tmp_path, monkeypatch) -> None:
    # each Eros study case writes its run folder under --out/runs in the worker
    import proxops.scenarios.eros.sweep as sweep
    from proxops.cli import main

    seen = {}

    def fake_sweep(study, out, **kw):
        seen["out"] = out
        return [], {}

    monkeypatch.setattr(sweep, "run_eros_sweep", fake_sweep)
    monkeypatch.setattr("proxops.cli.eros_mpc.check_scheduler", lambda address: None)
    monkeypatch.setattr("proxops.cli.study_reports.print_study_report", lambda *a, **k: None)
    monkeypatch.chdir(tmp_path)
    main(["sweep", "eros-inclination", "--days", "0.01", "--inclinations", "90", "--quiet",
          "--scheduler", "tcp://127.0.0.1:1", "--out", "rel/eros"])
    assert seen["out"].is_absolute() and seen["out"] == tmp_path / "rel" / "eros"
