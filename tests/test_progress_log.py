"""Progress in a log (stderr not a terminal): plain periodic lines (QA round 4, focus 2).

A fake clock drives the time; the lines are read from a captured stream. The rule: a line
once 30 s *and* 5 % of the total have passed since the last one (or 10 min without one), a
last line at the end of a run that wrote any or lasted 30 s; ``quiet`` writes nothing.
"""

from __future__ import annotations

import io
import itertools
import re

import pytest
from rich.console import Console

from proxops.sim.progress import Progress


class Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def _progress(total: float, stream: io.StringIO, clock: Clock, **kw) -> Progress:
    console = Console(file=stream, force_terminal=False)
    return Progress(total, console=console, clock=clock, handle_sigint=False, **kw)


def test_a_campaign_log_gets_a_line_per_30_s_and_5_percent() -> None:
    buf, clock = io.StringIO(), Clock()
    with _progress(40, buf, clock, description="nrho-mc", unit="cases", scale=1.0,
                   fields={"failed": "failed {}"}) as p:
        assert p.logging and not p.enabled
        p.update(0, failed=0)  # the start (the rate counts from the first update)
        for k in range(1, 41):  # one case every 10 s: 400 s in all
            clock.t += 10.0
            p.update(k, failed=0)
    lines = buf.getvalue().splitlines()
    # 30 s pass every 3 cases (7.5 % > 5 %): lines at 3, 6, ..., 39 cases, then the last one
    assert len(lines) == 13 + 1
    assert lines[0] == ("nrho-mc: 3/40 cases (8 %), failed 0, 6 cases/min, elapsed 0:00:30, "
                        "eta 0:06:10")
    assert lines[-1] == ("nrho-mc: 40/40 cases (100 %), failed 0, 6 cases/min, "
                         "elapsed 0:06:40 (done)")
    times = [int(m.group(1)) * 60 + int(m.group(2))
             for m in (re.search(r"elapsed 0:(\d\d):(\d\d)", ln) for ln in lines[:-1])]
    assert all(b - a >= 30 for a, b in itertools.pairwise(times))


def test_the_5_percent_rule_holds_back_fast_small_steps() -> None:
    # a simulated-time run updated every 1 s wall by 0.1 % of the total: 30 s bring only 3 %,
    # so a line comes every 50 s (5 %), not every 30 s
    buf, clock = io.StringIO(), Clock()
    with _progress(1000.0, buf, clock, description="ibs-deorbit", unit="days",
                   scale=1.0 / 86400.0) as p:
        p.update(0.0)
        for k in range(1, 201):
            clock.t += 1.0
            p.update(k * 1.0)
    lines = buf.getvalue().splitlines()
    assert len(lines) == 4 + 1  # at 50, 100, 150, 200 s; then the last line ("stopped")
    assert "elapsed 0:00:50" in lines[0] and lines[-1].endswith("(stopped)")
    assert lines[0].startswith("ibs-deorbit: 0.00/0.01 days (5 %)")


def test_a_heartbeat_when_nothing_finishes_for_10_minutes() -> None:
    buf, clock = io.StringIO(), Clock()
    with _progress(3, buf, clock, description="eros-inclination", unit="cases",
                   scale=1.0) as p:
        clock.t += 650.0
        p.update(0)  # no case finished yet, but the job is alive
        clock.t += 60.0
        p.update(1)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "eros-inclination: 0/3 cases (0 %), elapsed 0:10:50, eta ?"
    # 60 s later a case (33 %) ends: a line; then the last line, 1 of 3: "stopped"
    assert lines[1] == ("eros-inclination: 1/3 cases (33 %), 0.0845 cases/min, "
                        "elapsed 0:11:50, eta 0:23:40")
    assert len(lines) == 3 and lines[2] == lines[1] + " (stopped)"


def test_a_short_run_and_quiet_write_nothing() -> None:
    for quiet, seconds in ((False, 20.0), (True, 400.0)):
        buf, clock = io.StringIO(), Clock()
        with _progress(4, buf, clock, unit="cases", scale=1.0, quiet=quiet) as p:
            for k in range(1, 5):
                clock.t += seconds / 4
                p.update(k)
        assert buf.getvalue() == ""


def test_an_exception_ends_the_log_with_its_name() -> None:
    buf, clock = io.StringIO(), Clock()
    with pytest.raises(KeyboardInterrupt), _progress(10, buf, clock, unit="cases",
                                                     scale=1.0, description="c") as p:
        clock.t += 40.0
        p.update(2)
        raise KeyboardInterrupt
    lines = buf.getvalue().splitlines()
    assert lines[-1].endswith("(ended by KeyboardInterrupt)") and len(lines) == 2


def test_the_campaign_runner_logs_to_stderr_when_it_is_not_a_terminal(capsys,
                                                                     monkeypatch) -> None:
    """run_campaign's progress under a captured stderr (as in a batch job), with the clock
    advanced 40 s per case; --quiet (progress=False) silences it."""
    import proxops.sim.progress as progress_module
    from proxops.campaign import run_campaign

    clock = Clock()

    def tick() -> float:
        clock.t += 20.0  # every reading of the clock: two per case here
        return clock.t

    monkeypatch.setattr(progress_module.time, "monotonic", tick)
    run_campaign(_square, [{"x": i} for i in range(4)], workers=1, description="probe")
    err = capsys.readouterr().err
    assert re.search(r"^probe: [1-3]/4 cases \(\d+ %\), failed 0, .*, eta ", err, re.M), err
    assert re.search(r"^probe: 4/4 cases \(100 %\), .*\(done\)$", err, re.M), err
    assert len(re.findall(r"^probe: 4/4 ", err, re.M)) == 1  # the end is said once
    run_campaign(_square, [{"x": i} for i in range(4)], workers=1, description="probe",
                 progress=False)
    assert capsys.readouterr().err == ""


def _square(case: dict) -> dict:
    return {"y": case["x"] ** 2}


def test_the_end_is_said_once() -> None:
    buf, clock = io.StringIO(), Clock()
    with _progress(2, buf, clock, description="d", unit="cases", scale=1.0) as p:
        p.update(0)
        for k in (1, 2):
            clock.t += 40.0
            p.update(k)
    lines = buf.getvalue().splitlines()
    assert lines == ["d: 1/2 cases (50 %), 1.5 cases/min, elapsed 0:00:40, eta 0:00:40",
                     "d: 2/2 cases (100 %), 1.5 cases/min, elapsed 0:01:20 (done)"]


def test_finish_ends_a_run_early_by_design_as_done() -> None:
    """An approach that reaches its set at 1.2 of at most 4 orbits: ``finish()`` makes the
    last line 1.20/1.20 (done); without it the run is said to have stopped."""
    for finish, end in ((True, "1.20/1.20 orbits (100 %)"), (False, "1.20/4.00 orbits (30 %)")):
        buf, clock = io.StringIO(), Clock()
        with _progress(4.0, buf, clock, description="hovering approach", unit="orbits",
                       scale=1.0, whole=False) as p:
            p.update(0.0)
            clock.t += 40.0
            p.update(1.2)
            if finish:
                p.finish()
        last = buf.getvalue().splitlines()[-1]
        assert last.startswith(f"hovering approach: {end}")
        assert last.endswith(" (done)" if finish else " (stopped)")
