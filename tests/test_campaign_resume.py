"""Checkpoints and resume of the shared campaign runner (QA round 4, focus 1).

A campaign that dies midway keeps every finished case (``<out>/checkpoints/``); a resume reads
them back, runs the others, and gives the records of an uninterrupted run; a resume whose
inputs differ is refused, naming the field. Every sweep's CLI exposes ``--resume DIR``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from proxops.campaign import run_campaign
from proxops.campaign.runner import CHECKPOINTS, MANIFEST
from proxops.sim.results import to_jsonable
from proxops.validation import InputError

CALLS: list[int] = []  # the cases the inline runner really ran (tests of the skip logic)


def _task(case: dict) -> dict:
    """An exact, cheap computation with the value types results carry (arrays, tuples,
    numpy scalars, NaN, nested dicts)."""
    CALLS.append(case["k"])
    if "log" in case:  # seen from worker processes too
        Path(case["log"], f"ran-{case['k']}").touch()
    if case.get("fail"):
        raise ValueError(f"case {case['k']} fails")
    rng = np.random.default_rng(case["k"])
    x = rng.standard_normal(5) * case["gain"]
    return {"x": x, "sum": float(x.sum()), "n": np.int64(case["k"]), "pair": (1, "a"),
            "nested": {"nan": float("nan"), "list": [np.float32(0.5), 2]}}


def _cases(n: int = 4, gain: float = 2.0) -> list[dict]:
    return [{"k": k, "gain": gain, "sub": {"dt_s": 30.0}} for k in range(n)]


def _comparable(records: list[dict]) -> list:
    """Records as JSON (NaN kept), the timings dropped."""
    return [to_jsonable({k: v for k, v in r.items() if k != "wall_s"}, nan="NaN")
            for r in records]


def test_a_fresh_campaign_writes_each_finished_case(tmp_path: Path) -> None:
    records = run_campaign(_task, _cases(3), workers=1, progress=False, checkpoint_dir=tmp_path,
                           description="probe")
    folder = tmp_path / CHECKPOINTS
    doc = json.loads((folder / MANIFEST).read_text())
    assert doc["description"] == "probe" and doc["n_cases"] == 3
    assert doc["cases"][2] == {"k": 2, "gain": 2.0, "sub": {"dt_s": 30.0}}
    assert sorted(p.name for p in folder.glob("ckpt-*.json")) == [
        f"ckpt-{i:012d}.json" for i in range(3)]
    assert all(r["error"] is None for r in records)


def test_resume_reads_back_the_finished_cases_and_runs_only_the_others(tmp_path: Path) -> None:
    full = run_campaign(_task, _cases(), workers=1, progress=False)
    # a campaign that finished cases 0 and 2, not 1 and 3 (their records removed, as if the
    # process had died before they ended)
    run_campaign(_task, _cases(), workers=1, progress=False, checkpoint_dir=tmp_path)
    for i in (1, 3):
        (tmp_path / CHECKPOINTS / f"ckpt-{i:012d}.json").unlink()
    CALLS.clear()
    resumed = run_campaign(_task, _cases(), workers=1, progress=False, checkpoint_dir=tmp_path,
                           resume=True)
    assert CALLS == [1, 3]  # the skip logic: cases 0 and 2 are not run again
    assert _comparable(resumed) == _comparable(full)
    # the types survive the round trip, not only the values
    assert isinstance(resumed[0]["result"]["x"], np.ndarray)
    assert isinstance(resumed[0]["result"]["pair"], tuple)
    assert isinstance(resumed[0]["result"]["n"], np.int64)
    assert np.isnan(resumed[0]["result"]["nested"]["nan"])
    # a resume of the complete campaign runs nothing
    CALLS.clear()
    again = run_campaign(_task, _cases(), workers=1, progress=False, checkpoint_dir=tmp_path,
                         resume=True)
    assert CALLS == [] and _comparable(again) == _comparable(full)


def test_a_failed_case_is_run_again_by_a_resume(tmp_path: Path) -> None:
    cases = _cases(2)
    cases[1]["fail"] = True
    first = run_campaign(_task, cases, workers=1, progress=False, checkpoint_dir=tmp_path)
    assert first[1]["error"] == "ValueError: case 1 fails"
    CALLS.clear()
    second = run_campaign(_task, cases, workers=1, progress=False, checkpoint_dir=tmp_path,
                          resume=True)
    assert CALLS == [1] and second[1]["error"] == first[1]["error"]


def test_resume_on_a_process_pool(tmp_path: Path) -> None:
    log = tmp_path / "log"
    log.mkdir()
    cases = [{**c, "log": str(log)} for c in _cases(3)]
    full = run_campaign(_task, cases, workers=1, progress=False)
    run_campaign(_task, cases, workers=1, progress=False, checkpoint_dir=tmp_path / "c")
    (tmp_path / "c" / CHECKPOINTS / f"ckpt-{1:012d}.json").unlink()
    for p in log.iterdir():
        p.unlink()
    resumed = run_campaign(_task, cases, workers=2, progress=False,
                           checkpoint_dir=tmp_path / "c", resume=True)
    assert sorted(p.name for p in log.iterdir()) == ["ran-1"]  # only case 1 ran again
    assert _comparable(resumed) == _comparable(full)


@pytest.mark.parametrize("change, field", [
    (lambda cs: cs[2]["sub"].update(dt_s=60.0), "cases[2].sub.dt_s"),
    (lambda cs: cs[0].update(extra=1), "cases[0].extra"),
    (lambda cs: cs.pop(), "cases"),
])
def test_a_resume_with_other_inputs_is_refused_naming_the_field(tmp_path: Path, change,
                                                                field) -> None:
    run_campaign(_task, _cases(), workers=1, progress=False, checkpoint_dir=tmp_path)
    other = _cases()
    change(other)
    CALLS.clear()
    with pytest.raises(InputError) as err:
        run_campaign(_task, other, workers=1, progress=False, checkpoint_dir=tmp_path,
                     resume=True)
    assert err.value.field == field
    assert str(err.value).startswith(f"{field} = ")
    assert "resume with the options the campaign was started with" in str(err.value)
    assert CALLS == []  # refused before any case ran


def test_another_study_and_a_folder_without_checkpoints_are_refused(tmp_path: Path) -> None:
    run_campaign(_task, _cases(2), workers=1, progress=False, checkpoint_dir=tmp_path,
                 description="nrho-mc")
    with pytest.raises(InputError, match=r"^campaign = 'nrho-location': .* is 'nrho-mc'"):
        run_campaign(_task, _cases(2), workers=1, progress=False, checkpoint_dir=tmp_path,
                     resume=True, description="nrho-location")
    # a new campaign over the folder replaces the old checkpoints (the CLI refuses the folder
    # before, unless --overwrite): nothing of the old one is read back by a later resume
    run_campaign(_task, _cases(1, gain=5.0), workers=1, progress=False, checkpoint_dir=tmp_path)
    assert [p.name for p in (tmp_path / CHECKPOINTS).glob("ckpt-*.json")] == [
        f"ckpt-{0:012d}.json"]
    CALLS.clear()
    run_campaign(_task, _cases(1, gain=5.0), workers=1, progress=False,
                 checkpoint_dir=tmp_path, resume=True)
    assert CALLS == []
    with pytest.raises(InputError, match="holds no campaign to resume"):
        run_campaign(_task, _cases(2), workers=1, progress=False,
                     checkpoint_dir=tmp_path / "empty", resume=True)
    with pytest.raises(InputError, match="needs checkpoint_dir"):
        run_campaign(_task, _cases(2), workers=1, progress=False, resume=True)


_KILLED_CAMPAIGN = """
import os, signal, sys
import numpy as np
from proxops.campaign import run_campaign

def task(case):
    if case["k"] == int(os.environ.get("KILL_AT", "-1")):
        os.kill(os.getpid(), signal.SIGKILL)  # the process dies as under kill -9
    return {"y": np.arange(3.0) * case["k"], "k": case["k"]}

if __name__ == "__main__":
    cases = [{"k": k} for k in range(5)]
    resume = sys.argv[2] == "resume"
    records = run_campaign(task, cases, workers=1, progress=True, checkpoint_dir=sys.argv[1],
                           resume=resume, out_dir=sys.argv[1], description="killed")
    print(sum(r["error"] is None for r in records))
"""


def test_a_killed_campaign_resumes_to_the_uninterrupted_records(tmp_path: Path) -> None:
    script = tmp_path / "killed_campaign.py"
    script.write_text(textwrap.dedent(_KILLED_CAMPAIGN))

    def run(folder: Path, mode: str, kill_at: int = -1) -> subprocess.CompletedProcess:
        env = {**os.environ, "KILL_AT": str(kill_at)}
        return subprocess.run([sys.executable, str(script), str(folder), mode], env=env,
                              capture_output=True, text=True, timeout=300)

    full = run(tmp_path / "full", "new")
    assert full.returncode == 0, full.stderr
    killed = run(tmp_path / "killed", "new", kill_at=3)
    assert killed.returncode == -signal.SIGKILL
    kept = sorted(p.name for p in (tmp_path / "killed" / CHECKPOINTS).glob("ckpt-*.json"))
    assert kept == [f"ckpt-{i:012d}.json" for i in range(3)]  # cases 0-2 survived the kill
    resumed = run(tmp_path / "killed", "resume")
    assert resumed.returncode == 0, resumed.stderr
    assert "3 of 5 cases read back, 2 to run" in resumed.stderr
    docs = [json.loads((tmp_path / f / "campaign.json").read_text()) for f in ("full", "killed")]
    assert _comparable(docs[0]["records"]) == _comparable(docs[1]["records"])
    assert docs[1]["resumed_cases"] == 3 and docs[0]["resumed_cases"] == 0


# --- every sweep through the CLI ---------------------------------------------------------------

SWEEPS = ["ibs-mc", "ibs-roa", "hovering-eccentricity", "hovering-min-impulse",
          "hovering-saturation", "nrho-mc", "nrho-location", "rendezvous-mc",
          "eros-inclination", "eros-insertion", "eros-constellation"]


def test_every_sweep_has_resume() -> None:
    from proxops.cli import build_parser

    parser = build_parser()
    sweeps = next(a for a in parser._subparsers._group_actions[0].choices["sweep"]
                  ._subparsers._group_actions if hasattr(a, "choices")).choices
    assert sorted(sweeps) == sorted(SWEEPS)  # a new sweep must be listed here (and resume)
    for name in SWEEPS:
        args = parser.parse_args(["sweep", name, "--resume", "DIR"])
        assert args.resume == "DIR", name


@pytest.mark.parametrize("sweep", SWEEPS)
def test_resume_of_a_folder_without_a_campaign_is_refused_before_any_work(
        sweep: str, tmp_path: Path, capsys) -> None:
    from proxops.cli import main

    (tmp_path / "x.txt").write_text("not a campaign")
    assert main(["sweep", sweep, "--resume", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"--resume = {str(tmp_path)!r}: holds no campaign to resume" in err
    assert main(["sweep", sweep, "--resume", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "drop --out/--overwrite" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.txt"]  # untouched


def test_an_existing_sweep_folder_is_refused_naming_resume(tmp_path: Path, capsys) -> None:
    from proxops.cli import main

    (tmp_path / "campaign.json").write_text("{}")
    assert main(["sweep", "nrho-location", "--cases", "2", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "continue it with --resume" in err and "--overwrite" in err


def test_a_killed_sweep_resumes_to_the_uninterrupted_campaign(tmp_path: Path, monkeypatch,
                                                              capsys) -> None:
    """`proxops sweep nrho-location`: stopped hard in its third case (an exception no case
    catches: the process would die there), then `--resume`: only the third case runs, and
    the records and the study summary equal those of an uninterrupted run."""
    import proxops.scenarios.nrho.sweep as sweep
    from proxops.cli import main

    real = sweep.location_task
    ran: list[float] = []

    def dying(case):
        if case["orbit_fraction"] > 0.5:
            raise KeyboardInterrupt  # not an Exception: the campaign does not record it
        ran.append(case["orbit_fraction"])
        return real(case)

    def counting(case):
        ran.append(case["orbit_fraction"])
        return real(case)

    base = ["sweep", "nrho-location", "--cases", "3", "--workers", "1", "--quiet"]
    assert main([*base, "--out", str(tmp_path / "full")]) == 0
    monkeypatch.setattr(sweep, "location_task", dying)
    assert main([*base, "--out", str(tmp_path / "cut")]) == 130
    assert not (tmp_path / "cut" / "campaign.json").exists()
    # the folders' locks (proxops.sim.lock) end with the command, interrupted or not
    assert not (tmp_path / "full" / ".proxops.lock").exists()
    assert not (tmp_path / "cut" / ".proxops.lock").exists()
    monkeypatch.setattr(sweep, "location_task", counting)
    ran.clear()
    assert main([*base, "--resume", str(tmp_path / "cut")]) == 0
    assert ran == [2 / 3]  # cases 0 and 1 were read back, not run
    full, cut = (json.loads((tmp_path / f / "campaign.json").read_text()) for f in ("full", "cut"))
    assert _comparable(cut["records"]) == _comparable(full["records"])
    assert cut["resumed_cases"] == 2
    assert ((tmp_path / "cut" / "study_summary.json").read_text()
            == (tmp_path / "full" / "study_summary.json").read_text())
    assert (tmp_path / "cut" / "report.html").is_file()
    # another scenario file, or another number of cases, is refused naming the field
    capsys.readouterr()
    toml = tmp_path / "other.toml"
    toml.write_text('name = "impulsive"\n[controller]\ndt_s = 600.0\n')
    ran.clear()
    assert main([*base, "--config", str(toml), "--resume", str(tmp_path / "cut")]) == 2
    err = capsys.readouterr().err
    assert "cases[0].scenario.controller.dt_s = 600.0: differs from the campaign in" in err
    assert "(540.0)" in err and "--out " + str(tmp_path / "cut") in err  # how it was started
    # the refusal names the flag that differs from the command that started it (round 6)
    assert err.startswith(f"proxops: error: --config = {str(toml)!r}: differs from the "
                          f"campaign in {tmp_path / 'cut'}, started without --config (")
    assert main(["sweep", "nrho-location", "--cases", "4", "--workers", "1",
                 "--resume", str(tmp_path / "cut")]) == 2
    err = capsys.readouterr().err
    assert "cases = 4: the campaign in" in err
    assert err.startswith("proxops: error: --cases = '4': differs from the campaign in "
                          f"{tmp_path / 'cut'}, started with --cases 3 (")
    assert main(["sweep", "nrho-location", "--workers", "1", "--resume",
                 str(tmp_path / "cut")]) == 2  # --cases left out: the default 24 cases
    assert capsys.readouterr().err.startswith(
        f"proxops: error: --resume = {str(tmp_path / 'cut')!r}: this command has no --cases, "
        "the campaign in it was started with --cases 3 (cases = 24: ")
    assert main(["sweep", "nrho-mc", "--resume", str(tmp_path / "cut")]) == 2
    assert capsys.readouterr().err.startswith(
        f"proxops: error: --resume = {str(tmp_path / 'cut')!r}: holds a 'nrho-location' "
        "campaign, not 'nrho-mc': resume it with the command that started it (proxops sweep "
        "nrho-location --cases 3")
    assert ran == []


def test_resume_on_dask(tmp_path: Path) -> None:
    """The records are written by the submitting process, whatever runs the cases."""
    distributed = pytest.importorskip("distributed")
    log = tmp_path / "log"
    log.mkdir()
    cases = [{**c, "log": str(log)} for c in _cases(3)]
    full = run_campaign(_task, cases, workers=1, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        run_campaign(_task, cases, scheduler=cluster.scheduler_address, progress=False,
                     checkpoint_dir=tmp_path / "c")
        (tmp_path / "c" / CHECKPOINTS / f"ckpt-{2:012d}.json").unlink()
        for p in log.iterdir():
            p.unlink()
        resumed = run_campaign(_task, cases, scheduler=cluster.scheduler_address,
                               progress=False, checkpoint_dir=tmp_path / "c", resume=True)
    assert sorted(p.name for p in log.iterdir()) == ["ran-2"]
    assert _comparable(resumed) == _comparable(full)


@pytest.mark.parametrize("layout, resumed", [("legacy", False), ("checkpoints", True)])
def test_ibs_mc_resumes_its_earlier_folders_too(tmp_path: Path, monkeypatch, layout,
                                                resumed) -> None:
    """An ibs-mc folder of an earlier version (case folders, no checkpoints/) resumes the old
    way (its cases read back their own summaries: resume=False for the runner, folder kept);
    one with checkpoints/ resumes through the runner."""
    import proxops.scenarios.ibs_deorbit.montecarlo as mc
    from proxops.cli import main

    (tmp_path / "cases" / "case-0000").mkdir(parents=True)
    (tmp_path / "cases" / "case-0000" / "summary.json").write_text("{}")
    if layout == "checkpoints":
        (tmp_path / CHECKPOINTS).mkdir()
        (tmp_path / CHECKPOINTS / MANIFEST).write_text("{}")
    seen = {}

    def fake_sweep(scenario, out, **kw):
        from proxops.sim import lock

        seen["out"], seen["resume"] = out, kw["resume"]
        seen["locked"] = out.resolve() in lock._HELD  # one writer, either layout (round 6)
        return [], {"failed": 0, "constraint_violations_total": 0}

    monkeypatch.setattr(mc, "run_mc_sweep", fake_sweep)
    monkeypatch.chdir(tmp_path.parent)
    assert main(["sweep", "ibs-mc", "--preset", "quick", "--runs", "1", "--quiet",
                 "--resume", tmp_path.name]) == 0
    assert seen["resume"] is resumed and seen["out"] == tmp_path  # absolute
    assert seen["locked"]
    assert (tmp_path / "cases" / "case-0000" / "summary.json").read_text() == "{}"


def _ctrl_c_in_case_1(case: dict) -> dict:
    if case["k"] == 1:
        os.kill(os.getpid(), signal.SIGINT)  # a first Ctrl-C: stop after this case
    return _task(case)


def test_a_first_ctrl_c_stops_says_how_to_continue_and_resume_runs_the_rest(
        tmp_path: Path, capsys) -> None:
    full = run_campaign(_task, _cases(), workers=1, progress=False)
    stopped = run_campaign(_ctrl_c_in_case_1, _cases(), workers=1, progress=False,
                           checkpoint_dir=tmp_path)
    assert [r["error"] is None for r in stopped] == [True, True, False, False]
    assert stopped[2]["error"].startswith("Cancelled")
    err = capsys.readouterr().err
    assert "campaign stopped with 2 cases not run; 2 of 4 cases are kept in" in err
    assert f"continue with --resume {tmp_path}" in err
    CALLS.clear()
    resumed = run_campaign(_task, _cases(), workers=1, progress=False, checkpoint_dir=tmp_path,
                           resume=True)
    assert CALLS == [2, 3] and _comparable(resumed) == _comparable(full)


def test_campaign_json_says_how_many_cases_were_read_back_for_every_sweep(tmp_path: Path) -> None:
    """QA round 6, focus 4: the sweeps that write campaign.json themselves (hovering-*,
    ibs-roa, ibs-mc, rendezvous-mc: ``write_campaign(out, ...)`` after ``run_campaign(...,
    checkpoint_dir=out)``) get ``resumed_cases`` too, from the runner's last campaign over
    that folder; the sweeps that pass ``out_dir`` keep their own."""
    from proxops.campaign import write_campaign

    def written(folder: Path) -> dict:
        return json.loads((folder / "campaign.json").read_text())

    records = run_campaign(_task, _cases(4), workers=1, progress=False,
                           checkpoint_dir=tmp_path / "a")
    write_campaign(tmp_path / "a", records, info={"study": "x"})
    assert written(tmp_path / "a")["resumed_cases"] == 0
    (tmp_path / "a" / CHECKPOINTS / f"ckpt-{2:012d}.json").unlink()  # case 2 to run again
    CALLS.clear()
    records = run_campaign(_task, _cases(4), workers=1, progress=False,
                           checkpoint_dir=tmp_path / "a", resume=True)
    assert CALLS == [2]
    write_campaign(tmp_path / "a", records, info={"study": "x"})
    doc = written(tmp_path / "a")
    assert doc["resumed_cases"] == 3 and doc["study"] == "x"
    # a folder no campaign ran over says nothing; a sweep's own value is kept
    write_campaign(tmp_path / "b", records)
    assert "resumed_cases" not in written(tmp_path / "b")
    write_campaign(tmp_path / "a", records, info={"resumed_cases": 1})
    assert written(tmp_path / "a")["resumed_cases"] == 1


def test_a_library_resume_keeps_naming_the_runner_field_after_a_cli_command(
        tmp_path: Path, capsys) -> None:
    """The flag is named only for the command running now: after ``main()`` returns, a
    library call is refused with the runner's field, as before."""
    from proxops.campaign.runner import set_command
    from proxops.cli import main

    set_command(["sweep", "nrho-location", "--cases", "2"])  # a campaign a command started
    try:
        run_campaign(_task, _cases(2), workers=1, progress=False, checkpoint_dir=tmp_path)
    finally:
        set_command(None)
    assert main(["sweep", "nrho-location", "--cases", "5", "--resume",
                 str(tmp_path / "none")]) == 2  # another command, which ends
    capsys.readouterr()
    with pytest.raises(InputError) as err:
        run_campaign(_task, _cases(3), workers=1, progress=False, checkpoint_dir=tmp_path,
                     resume=True)
    assert err.value.field == "cases"
