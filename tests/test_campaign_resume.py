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
    with pytest.raises(InputError, match="already holds the checkpoints of a campaign"):
        run_campaign(_task, _cases(2), workers=1, progress=False, checkpoint_dir=tmp_path)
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
