"""`run hovering`, `run nrho` (QA round 5, focus 2) and `run rendezvous` (round 6) report
progress through the shared display: on a stderr that is not a terminal (a log) they write
plain progress lines, the last one ``(done)`` at 100 %; ``--quiet`` silences them; stdout
never gets them.

The lines are rate-limited (30 s and 5 % apart); these runs last seconds, so the tests build
the runs' display with a short interval (``log_interval_s``, ``log_fraction``): what is under
test is that the runs feed it, phase by phase, with their simulated progress.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest

from proxops.sim.progress import Progress

LINE = re.compile(r"^(?P<what>[a-z ]+): (?P<done>[\d.]+)/(?P<total>[\d.]+) (?P<unit>\w+) "
                  r"\((?P<pct>\d+) %\).*elapsed \d+:\d\d:\d\d(?:, eta [\d:?]+)?"
                  r"(?P<end>( \(.*\))?)$")


def _often(monkeypatch, module, fraction: float = 0.2) -> None:
    """The run's Progress, with a line after every ``fraction`` instead of 30 s and 5 %."""
    monkeypatch.setattr(module, "Progress", functools.partial(
        Progress, log_interval_s=1e-9, log_fraction=fraction))


def _lines(err: str, what: str) -> list[re.Match]:
    found = [LINE.match(s) for s in err.splitlines()]
    return [m for m in found if m is not None and m["what"] == what]


def _check_phase(lines: list[re.Match], unit: str, total: str | None = None) -> None:
    assert len(lines) >= 2, lines  # at least one line on the way and the last one
    assert all(m["unit"] == unit for m in lines)
    done = [float(m["done"]) for m in lines]
    assert done == sorted(done)  # the simulated progress only moves forward
    assert any(int(m["pct"]) < 100 and m["end"] == "" for m in lines[:-1])  # on the way
    last = lines[-1]
    assert last["end"] == " (done)" and last["pct"] == "100" and last["done"] == last["total"]
    assert sum(m["end"] != "" for m in lines) == 1  # the end is said once
    if total is not None:
        assert last["total"] == total


def test_run_hovering_writes_progress_lines_to_a_log_and_quiet_silences_them(
        tmp_path: Path, monkeypatch, capsys) -> None:
    import proxops.scenarios.hovering.run as run
    from proxops.cli import main

    _often(monkeypatch, run)
    cfg = tmp_path / "short.toml"
    cfg.write_text("[simulation]\nhover_orbits = 0.3\n")
    argv = ["run", "hovering", "--preset", "quick", "--config", str(cfg)]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    cap = capsys.readouterr()
    _check_phase(_lines(cap.err, "hovering approach"), "orbits")
    _check_phase(_lines(cap.err, "hovering"), "orbits", total="0.30")
    assert not _lines(cap.out, "hovering") and not _lines(cap.out, "hovering approach")
    # the approach line ends where the run says the approach ended
    said = re.search(r"after (\d+\.\d\d) orbits", cap.out)
    assert said and _lines(cap.err, "hovering approach")[-1]["done"] == said[1]
    assert main([*argv, "--out", str(tmp_path / "b"), "--quiet"]) == 0
    cap = capsys.readouterr()
    assert not _lines(cap.err, "hovering") and not _lines(cap.err, "hovering approach")


@pytest.mark.parametrize("controller", ["nominal"])
def test_run_nrho_writes_progress_lines_to_a_log_and_quiet_silences_them(
        tmp_path: Path, monkeypatch, capsys, controller: str) -> None:
    import proxops.scenarios.nrho.run as run
    from proxops.cli import main

    _often(monkeypatch, run, fraction=1e-9)  # a line at every node that moved it on
    cfg = tmp_path / "short.toml"
    cfg.write_text("[controller]\nn_intervals = 6\n")
    argv = ["run", "nrho", "--config", str(cfg), "--controller", controller, "--seed", "2"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    cap = capsys.readouterr()
    lines = _lines(cap.err, f"nrho {controller}")
    _check_phase(lines, "nodes", total="6")
    assert [m["done"] for m in lines[:-1]] == ["1", "2", "3", "4", "5"]  # each node
    assert not _lines(cap.out, f"nrho {controller}")
    assert main([*argv, "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert not _lines(capsys.readouterr().err, f"nrho {controller}")


def test_run_rendezvous_writes_progress_lines_to_a_log_not_a_carriage_return_line_on_stdout(
        tmp_path: Path, monkeypatch, capsys) -> None:
    """QA round 6, focus 2: the closed loop's ``\\r  closed loop: node k/n`` on stdout is
    replaced by the shared display on stderr, node by node; ``--quiet`` silences it."""
    import proxops.scenarios.rendezvous.run as run
    from proxops.cli import main
    from proxops.sim.lock import LOCK_NAME

    _often(monkeypatch, run, fraction=1e-9)  # a line at every node that moved it on
    cfg = tmp_path / "short.toml"  # the closed-loop tests' short horizon (6 nodes, 300 s)
    cfg.write_text("[boundary]\nduration_s = 300.0\nposition0_m = [120.0, 40.0, 40.0]\n"
                   "velocity0_m_s = [-0.2, 0.0, 0.0]\n[planner]\nn_intervals = 6\nn_rw = 4\n")
    argv = ["run", "rendezvous", "--vehicle", "lightweight", "--config", str(cfg)]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    cap = capsys.readouterr()
    lines = _lines(cap.err, "rendezvous closed loop")
    _check_phase(lines, "nodes", total="6")
    assert [m["done"] for m in lines[:-1]] == ["1", "2", "3", "4", "5"]  # each node
    assert "closed loop" not in cap.out and "\r" not in cap.out  # stdout: the status only
    assert "dv_mpc_m_s" in cap.out  # (the run's summary is still there)
    assert not (tmp_path / "a" / LOCK_NAME).exists()  # the folder's lock is let go
    assert main([*argv, "--out", str(tmp_path / "b"), "--quiet"]) == 0
    cap = capsys.readouterr()
    assert not _lines(cap.err, "rendezvous closed loop") and "closed loop" not in cap.out
    # on a terminal: the bar (drawn by rich on the console), not the lines
    import io

    from rich.console import Console

    screen = io.StringIO()
    monkeypatch.setattr(run, "Progress", functools.partial(
        Progress, console=Console(file=screen, force_terminal=True, width=160), refresh_s=0.0))
    assert main([*argv, "--out", str(tmp_path / "c")]) == 0
    cap = capsys.readouterr()
    drawn = screen.getvalue()
    assert "rendezvous closed loop" in drawn and "6/6 nodes" in drawn and "\x1b[" in drawn
    assert not _lines(cap.err, "rendezvous closed loop") and "closed loop" not in cap.out


@pytest.mark.parametrize("actuation", ["impulsive", "continuous"])
def test_run_nrho_robust_feeds_the_progress_node_by_node_in_both_loops(
        tmp_path: Path, monkeypatch, capsys, actuation: str) -> None:
    """QA round 6: the robust controller, in the impulsive and the continuous loop (each
    feeds the display from its own line), a line at every control node."""
    import proxops.scenarios.nrho.run as run
    from proxops.cli import main

    _often(monkeypatch, run, fraction=1e-9)
    cfg = tmp_path / "short.toml"
    cfg.write_text("[controller]\nn_intervals = 4\n")
    assert main(["run", "nrho", "--actuation", actuation, "--config", str(cfg), "--controller",
                 "robust", "--seed", "1", "--out", str(tmp_path / "a")]) == 0
    cap = capsys.readouterr()
    lines = _lines(cap.err, "nrho robust")
    _check_phase(lines, "nodes", total="4")
    assert [m["done"] for m in lines[:-1]] == ["1", "2", "3"]
    assert not _lines(cap.out, "nrho robust")
