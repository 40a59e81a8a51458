"""`sweep rendezvous-mc` keeps the plan it started with, and `--resume` reuses it (QA round 7).

Before, a resume solved the NLP again: the plan is part of every case, so a plan that came
out different (another BLAS, another IPOPT build) had the resume refused. Now the campaign
stores its plan in ``DIR/plan/`` before any case runs, and a resume reads it back.

The "other machine" is played by a ``plan_mission`` that returns a plan one part in 1e12
away from the stored one: a resume that solves the NLP again gets it and is refused (the
control below shows that it is), a resume that reuses the stored plan never calls it.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

# the closed-loop tests' short horizon (6 nodes, 300 s): an NLP and a loop of a few seconds
SHORT = ("[boundary]\nduration_s = 300.0\nposition0_m = [120.0, 40.0, 40.0]\n"
         "velocity0_m_s = [-0.2, 0.0, 0.0]\n[planner]\nn_intervals = 6\nn_rw = 4\n")
TIMINGS = {"qp_solve_median_s", "qp_solve_max_s", "qp_times_s"}


def _kill_after_first_case(d: Path) -> None:
    """The folder as a campaign killed after its first case leaves it: case 0's checkpoint,
    the manifest and the stored plan; no case 1, no campaign files."""
    for f in (d / "checkpoints").glob("ckpt-000000000001.*"):
        f.unlink()
    for name in ("campaign.json", "campaign.parquet", "study_summary.json", "report.html"):
        (d / name).unlink(missing_ok=True)


def test_resume_reuses_the_stored_plan_and_is_not_refused_when_the_nlp_would_differ(
        tmp_path: Path, monkeypatch, capsys) -> None:
    import proxops.scenarios.rendezvous.run as rdv
    import proxops.scenarios.rendezvous.sweep as sweep
    from proxops.campaign.runner import CHECKPOINTS, MANIFEST
    from proxops.cli import main
    from proxops.control.flatness.warm_start import Plan

    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT)
    d = tmp_path / "mc"
    stored = d / "plan" / "plan_nlp.npz"
    argv = ["sweep", "rendezvous-mc", "--vehicle", "lightweight", "--config", str(cfg),
            "--runs", "2", "--workers", "1", "--quiet"]

    # 1. a new campaign: the plan is on disk before its first case runs
    seen: list[bool] = []
    real_task = sweep.rendezvous_mc_task

    def task(case):  # inline (--workers 1): the runner calls this module attribute
        seen.append(stored.exists())
        return real_task(case)

    monkeypatch.setattr(sweep, "rendezvous_mc_task", task)
    assert main([*argv, "--out", str(d)]) == 0
    assert seen == [True, True]
    full = json.loads((d / "campaign.json").read_text())
    study0 = json.loads((d / "study_summary.json").read_text())
    manifest = json.loads((d / CHECKPOINTS / MANIFEST).read_text())
    z = np.load(stored)  # the stored plan is the one every case ran with, exactly
    for case in manifest["cases"]:
        assert np.array_equal(z["dv"], np.asarray(case["plan_dv"], float))
        assert np.array_equal(z["c"], np.asarray(case["plan_c"], float))
    capsys.readouterr()

    # 2. "another machine": its NLP gives a plan 1e-12 away from the stored one
    calls: list[int] = []
    saved = tmp_path / "this-machine.npz"
    saved.write_bytes(stored.read_bytes())

    def other_blas(scenario, quiet=True):
        calls.append(1)
        mp = rdv.plan_from_file(scenario, saved)
        nlp = dataclasses.replace(mp.nlp, plan=Plan(mp.nlp.plan.dv * (1.0 + 1e-12),
                                                     mp.nlp.plan.c))
        return dataclasses.replace(mp, nlp=nlp)

    monkeypatch.setattr(rdv, "plan_mission", other_blas)
    _kill_after_first_case(d)
    assert main([*argv, "--resume", str(d)]) == 0, capsys.readouterr().err
    assert calls == []  # the NLP was not solved again
    again = json.loads((d / "campaign.json").read_text())
    assert again["resumed_cases"] == 1
    for a, b in zip(full["records"], again["records"], strict=True):
        assert a["error"] is None and b["error"] is None
        assert {k: v for k, v in a["result"].items() if k not in TIMINGS} == {
            k: v for k, v in b["result"].items() if k not in TIMINGS}
    # the plan's numbers in the study are those the campaign started with (NLP time included)
    study1 = json.loads((d / "study_summary.json").read_text())
    for key in ("dv_lp_m_s", "dv_nlp_m_s", "nlp_solve_s", "rw_peak_momentum_nms"):
        assert study1["measured"][key] == study0["measured"][key], key
    assert again["plan"]["nlp_status"] == full["plan"]["nlp_status"]
    capsys.readouterr()

    # 3. the control: a folder without the stored plan (an earlier version's) solves the NLP
    # again, gets the other machine's plan, and is refused, naming the plan's field
    (d / "plan" / "summary.json").unlink()
    stored.unlink()
    _kill_after_first_case(d)
    assert main([*argv, "--resume", str(d)]) == 2
    err = capsys.readouterr().err
    assert calls == [1]
    assert "plan_dv" in err and "differs from the campaign in" in err, err
    assert not (d / "campaign.json").exists()  # refused before any case ran


def test_a_stored_plan_that_does_not_fit_the_command_is_refused_naming_resume(
        tmp_path: Path, monkeypatch, capsys) -> None:
    """A resume with another grid: the stored plan does not fit; refused before any NLP,
    naming ``--resume`` and quoting the command the campaign was started with."""
    import proxops.scenarios.rendezvous.run as rdv
    from proxops.cli import main
    from proxops.control.flatness.warm_start import Plan

    d = tmp_path / "mc"
    (d / "plan").mkdir(parents=True)
    (d / "checkpoints").mkdir()
    (d / "checkpoints" / "campaign-inputs.json").write_text(json.dumps(
        {"command": "proxops sweep rendezvous-mc --vehicle lightweight --runs 2"}))
    np.savez(d / "plan" / "plan_nlp.npz", dv=np.zeros((2, 4)), c=np.zeros((3, 3)))
    (d / "plan" / "summary.json").write_text("{}")
    called: list[int] = []
    monkeypatch.setattr(rdv, "plan_mission", lambda *a, **k: called.append(1) or Plan(
        np.zeros(1), np.zeros(1)))
    assert main(["sweep", "rendezvous-mc", "--vehicle", "lightweight", "--runs", "2",
                 "--resume", str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"proxops: error: --resume = '{d}': its "
                                               "stored plan"), err
    assert "does not match the scenario's vehicle and grid" in err[0]
    assert "(proxops sweep rendezvous-mc --vehicle lightweight --runs 2)" in err[0]
    assert called == []


def test_a_resume_with_another_vehicle_is_refused_naming_the_vehicle(
        tmp_path: Path, monkeypatch, capsys) -> None:
    """A real lightweight campaign (short grid), resumed with ``--vehicle cargo``: the stored
    plan (2 thrusters) does not fit the cargo's 10; refused before any NLP or case, one line
    naming ``--vehicle`` (as every resume refusal names the option that differs) and the
    plan's reason (QA round 8; before, it named only ``--resume``)."""
    import proxops.scenarios.rendezvous.run as rdv
    from proxops.cli import main

    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT)
    d = tmp_path / "mc"
    common = ["--config", str(cfg), "--runs", "1", "--workers", "1", "--quiet"]
    assert main(["sweep", "rendezvous-mc", "--vehicle", "lightweight", *common,
                 "--out", str(d)]) == 0
    _kill_after_first_case(d)  # one case: its record stays, the campaign files go
    capsys.readouterr()
    called: list[int] = []
    monkeypatch.setattr(rdv, "plan_mission", lambda *a, **k: called.append(1))
    assert main(["sweep", "rendezvous-mc", "--vehicle", "cargo", *common,
                 "--resume", str(d)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"proxops: error: --vehicle = 'cargo': differs from the campaign "
                             f"in {d}, started with --vehicle lightweight (--resume = "), err
    assert "its stored plan" in err[0] and "does not match the scenario's vehicle" in err[0]
    assert called == [] and not (d / "campaign.json").exists()  # no NLP, no case
