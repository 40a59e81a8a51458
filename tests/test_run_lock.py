"""One writer per results folder for the single runs too (QA round 6, focus 1).

Every ``proxops run ... --out DIR`` (and ``run ibs-deorbit --resume DIR``, and ``demo``)
takes the lock the sweeps take (``proxops.cli.common.claim_folder``), so a second process
into the same folder is refused before any work, with or without ``--overwrite``, naming the
folder and the holder. The holder here is a real second process running the real command
(``proxops.cli.main``) whose scenario function is replaced by one that waits on its stdin:
what is under test is that the command takes the lock before it starts its work.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from proxops.sim import lock

# a real `proxops ARGS` in another process, its scenario function MODULE:NAME blocked
HOLDER = (
    "import importlib, os, sys\n"
    "mod, name = sys.argv[1].split(':')\n"
    "def block(*args, **kwargs):\n"
    "    print('held', flush=True)\n"
    "    sys.stdin.read()\n"
    "    os._exit(0)\n"
    "setattr(importlib.import_module(mod), name, block)\n"
    "from proxops.cli import main\n"
    "raise SystemExit(main(sys.argv[2:]))\n"
)

# (command, the scenario function it hands the folder to, the option naming the folder)
RUNS = [
    (["run", "nrho"], "proxops.scenarios.nrho.run:run_nrho", "--out"),
    (["run", "hovering", "--preset", "quick"], "proxops.scenarios.hovering:run_hovering", "--out"),
    (["run", "rendezvous", "--vehicle", "lightweight"],
     "proxops.scenarios.rendezvous:run_rendezvous", "--out"),
    (["run", "eros-navigation", "--days", "0.01"],
     "proxops.scenarios.eros:run_eros_navigation", "--out"),
    (["run", "eros", "--days", "0.01"], "proxops.scenarios.eros.mission:run_eros", "--out"),
    (["run", "ibs-deorbit", "--preset", "quick"], "proxops.scenarios.ibs_deorbit.run:run_mission",
     "--out"),
    (["run", "ibs-deorbit"], "proxops.scenarios.ibs_deorbit.run:resume_mission", "--resume"),
    (["demo"], "proxops.scenarios.beam_demo:run_beam_demo", "--out"),
]


def _patch(monkeypatch, target: str) -> None:
    """Here, the scenario function fails the test if the command ever reaches it."""
    import importlib

    mod, name = target.split(":")

    def ran(*args, **kwargs):
        raise AssertionError(f"{name} ran in a folder another process holds")

    monkeypatch.setattr(importlib.import_module(mod), name, ran)


@pytest.mark.parametrize(("argv", "target", "option"), RUNS,
                         ids=[" ".join(r[0][:2]) + (" --resume" if r[2] == "--resume" else "")
                              for r in RUNS])
def test_a_second_run_into_a_folder_a_running_one_holds_is_refused_before_any_work(
        tmp_path: Path, monkeypatch, capsys, argv: list[str], target: str, option: str) -> None:
    from proxops.cli import main

    folder = tmp_path / "run"
    folder.mkdir()  # an empty folder: the run-folder rule alone lets both runs in
    if option == "--resume":  # a deorbit run folder to continue (its content is not read)
        (folder / "config.toml").write_text("# a run\n")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    first = [*argv, option, str(folder)]
    p = subprocess.Popen([sys.executable, "-c", HOLDER, target, *first], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         cwd=tmp_path)
    try:
        line = p.stdout.readline()
        assert line.strip().endswith("held"), (line, p.stderr.read() if p.poll() else "")
        before = sorted(f.name for f in folder.iterdir())
        assert lock.LOCK_NAME in before, "the first run started its work without the lock"
        record = (folder / lock.LOCK_NAME).read_text()
        _patch(monkeypatch, target)
        tries = [first] if option == "--resume" else [first, [*first, "--overwrite"]]
        for second in tries:
            assert main(second) == 2, second
            err = capsys.readouterr().err
            # the folder and the holder: its pid, host and command
            assert f"{option} = '{folder}': is in use by process {p.pid} on host " \
                   f"{socket.gethostname()}" in err, err
            assert "proxops " + " ".join(first) in err and f"kill {p.pid}" in err
            assert "Traceback" not in err and len(err.strip().splitlines()) == 1
            # nothing emptied, nothing added, the holder's lock untouched
            assert sorted(f.name for f in folder.iterdir()) == before
            assert (folder / lock.LOCK_NAME).read_text() == record
        assert p.poll() is None  # the first one still runs
    finally:
        if p.poll() is None:
            p.stdin.close()
            p.wait(timeout=60)
        p.stdout.close()
        p.stderr.close()


def test_a_run_holds_the_lock_only_while_it_runs(tmp_path: Path, monkeypatch) -> None:
    """The lock is taken before the scenario starts and let go when the command ends, so the
    same folder can then be run again (with --overwrite)."""
    import proxops.scenarios.beam_demo as demo
    from proxops.cli import main

    folder = tmp_path / "d"
    seen: list[dict | None] = []

    def fake(out: Path) -> Path:
        seen.append(dict(lock._HELD) and {"held": folder.resolve() in lock._HELD,
                                          "file": (folder / lock.LOCK_NAME).is_file()})
        (out / "demo.txt").write_text("x")
        return out / "demo.txt"

    monkeypatch.setattr(demo, "run_beam_demo", fake)
    assert main(["demo", "--out", str(folder)]) == 0
    assert main(["demo", "--out", str(folder), "--overwrite"]) == 0
    assert seen == [{"held": True, "file": True}] * 2
    assert not (folder / lock.LOCK_NAME).exists() and lock._HELD == {}
    assert sorted(f.name for f in folder.iterdir()) == ["demo.txt"]
