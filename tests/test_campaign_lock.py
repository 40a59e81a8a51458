"""One writer per results folder (QA round 5, focus 1): ``proxops.sim.lock``.

A second run or resume of a folder another process is writing is refused before any work,
naming the holder's pid, host and command; a lock left by a process that died (``kill -9``)
is taken over; a lock naming another host is refused with the way out. The holder here is a
real second process.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from proxops.campaign import run_campaign
from proxops.sim import lock
from proxops.validation import InputError

RAN: list[int] = []

HOLDER = (
    "import sys\n"
    "from proxops.sim.lock import acquire, set_command\n"
    "set_command('proxops sweep nrho-location --resume ' + sys.argv[1])\n"
    "acquire(sys.argv[1], '--resume')\n"
    "print('held', flush=True)\n"
    "sys.stdin.read()\n"
)


def _task(case: dict) -> dict:
    RAN.append(case["k"])
    return {"square": case["k"] ** 2}


def _campaign(folder: Path) -> list[dict]:
    """A finished two-case campaign with checkpoints in ``folder``."""
    return run_campaign(_task, [{"k": 2}, {"k": 3}], workers=1, progress=False,
                        description="lock-test", checkpoint_dir=folder)


@pytest.fixture
def holder(tmp_path: Path):
    """A second process that holds the lock of ``tmp_path/c`` until its stdin closes."""
    folder = tmp_path / "c"
    _campaign(folder)
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    p = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert p.stdout.readline().strip() == "held"
        yield folder, p
    finally:
        if p.poll() is None:
            p.stdin.close()
            p.wait(timeout=60)


def _files(folder: Path) -> dict[str, bytes]:
    return {str(f.relative_to(folder)): f.read_bytes() for f in sorted(folder.rglob("*"))
            if f.is_file() and f.name != lock.LOCK_NAME}


def test_a_second_resume_of_a_folder_in_use_is_refused_before_any_work(holder, capsys):
    from proxops.cli import main

    folder, p = holder
    before = _files(folder)
    assert main(["sweep", "nrho-location", "--resume", str(folder)]) == 2
    err = capsys.readouterr().err
    assert f"--resume = '{folder}': is in use by process {p.pid} on host " \
           f"{socket.gethostname()}" in err
    assert f"proxops sweep nrho-location --resume {folder}" in err  # the holder's command
    assert f"kill {p.pid}" in err and "Traceback" not in err
    # a new run with --overwrite neither empties nor refills it
    assert main(["sweep", "nrho-location", "--out", str(folder), "--overwrite"]) == 2
    assert f"--out = '{folder}': is in use by process {p.pid}" in capsys.readouterr().err
    # nor does the library's runner
    RAN.clear()
    with pytest.raises(InputError, match=f"checkpoint_dir = .*in use by process {p.pid}"):
        run_campaign(_task, [{"k": 2}, {"k": 3}], workers=1, progress=False,
                     description="lock-test", checkpoint_dir=folder, resume=True)
    assert RAN == []
    assert _files(folder) == before
    # once the holder ends, the folder is free
    p.stdin.close()
    p.wait(timeout=60)
    assert not (folder / lock.LOCK_NAME).exists()
    records = run_campaign(_task, [{"k": 2}, {"k": 3}], workers=1, progress=False,
                           description="lock-test", checkpoint_dir=folder, resume=True)
    assert [r["result"]["square"] for r in records] == [4, 9] and RAN == []


def test_a_lock_left_by_a_killed_process_is_taken_over(holder, capsys):
    folder, p = holder
    p.kill()  # SIGKILL: no clean-up runs, the file stays
    p.wait(timeout=60)
    left = json.loads((folder / lock.LOCK_NAME).read_text())
    assert left["pid"] == p.pid and left["host"] == socket.gethostname()
    RAN.clear()
    records = run_campaign(_task, [{"k": 2}, {"k": 3}], workers=1, progress=False,
                           description="lock-test", checkpoint_dir=folder, resume=True)
    assert [r["result"]["square"] for r in records] == [4, 9] and RAN == []
    err = capsys.readouterr().err
    assert f"took over the lock of process {p.pid} on host" in err and "no longer running" in err
    assert not (folder / lock.LOCK_NAME).exists()


def test_a_lock_held_on_another_host_is_refused_with_the_way_out(tmp_path: Path, capsys):
    from proxops.cli import main

    folder = tmp_path / "c"
    _campaign(folder)
    path = folder / lock.LOCK_NAME
    path.write_text(json.dumps({"pid": os.getpid(), "host": "node17.cluster.example",
                                "started_utc": "2026-12-21T06:00:00Z",
                                "command": "proxops sweep ibs-mc --resume c"}))
    assert main(["sweep", "ibs-mc", "--resume", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "is in use by process" in err and "on host node17.cluster.example" in err
    assert f"if it has ended, delete {path}" in err and "Traceback" not in err
    with pytest.raises(InputError, match=r"node17\.cluster\.example"):
        lock.acquire(folder, "checkpoint_dir")
    assert path.is_file()  # never removed from here: that host may still be writing
    path.unlink()  # the way out, as said
    lock.acquire(folder)
    lock.release(folder)
    assert not path.exists()


def test_the_lock_is_reentrant_in_one_process_and_leaves_no_trace(tmp_path: Path):
    folder = tmp_path / "new" / "run"
    path = lock.acquire(folder)
    record = json.loads(path.read_text())
    assert record["pid"] == os.getpid() and record["host"] == socket.gethostname()
    assert lock.held(folder) is None  # our own lock is not "in use by another process"
    lock.acquire(folder)  # the CLI around the runner
    lock.release(folder)
    assert path.is_file()  # still held by the outer one
    lock.release(folder)
    assert not path.exists() and not folder.exists()  # created by acquire, left empty


def test_a_new_run_into_a_folder_holding_only_a_stale_lock_is_not_refused(tmp_path: Path):
    """A stale lock file alone is not "results": the run-folder rule ignores it."""
    from proxops.sim.results import claim_output_dir

    folder = tmp_path / "c"
    folder.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    (folder / lock.LOCK_NAME).write_text(json.dumps({"pid": int(dead.stdout),
                                                     "host": socket.gethostname()}))
    claim_output_dir(folder)  # no InputError: the folder holds no results
    (folder / "x.json").write_text("{}")
    with pytest.raises(InputError, match="already holds results"):
        claim_output_dir(folder)
