"""Progress: display only on a terminal, Ctrl-C as a stop flag, handler restored."""

from __future__ import annotations

import io
import os
import signal

import pytest
from rich.console import Console

from proxops.sim.progress import Progress
from proxops.validation import InputError


def _console(terminal: bool) -> tuple[Console, io.StringIO]:
    buf = io.StringIO()
    return Console(file=buf, force_terminal=terminal, width=160), buf


def test_draws_fields_on_a_terminal() -> None:
    console, buf = _console(True)
    with Progress(10 * 86400.0, fields={"altitude_km": "alt {:.1f} km"}, console=console,
                  refresh_s=0.0) as p:
        assert p.enabled
        for day in range(11):
            p.update(day * 86400.0, altitude_km=500.0 - day)
    out = buf.getvalue()
    assert "alt 490.0 km" in out and "10.00/10.00 days" in out and "days/s" in out


def test_silent_when_not_a_terminal_or_quiet() -> None:
    for console, buf, quiet in [(*_console(False), False), (*_console(True), True)]:
        with Progress(100.0, console=console, quiet=quiet) as p:
            p.update(50.0)
            assert not p.enabled
        assert buf.getvalue() == ""


def test_sigint_sets_stop_flag_and_handler_is_restored() -> None:
    before = signal.getsignal(signal.SIGINT)
    with Progress(100.0, quiet=True) as p:
        assert signal.getsignal(signal.SIGINT) != before
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # the handler runs at the next bytecode boundary
            if p.stop_requested:
                break
        assert p.stop_requested
        with pytest.raises(KeyboardInterrupt):  # a second Ctrl-C aborts
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):
                pass
    assert signal.getsignal(signal.SIGINT) is before


def test_handler_restored_after_exception() -> None:
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(RuntimeError), Progress(1.0, quiet=True):
        raise RuntimeError("boom")
    assert signal.getsignal(signal.SIGINT) is before


def test_counter_mode_and_validation() -> None:
    console, buf = _console(True)
    with Progress(4, unit="cases", scale=1.0, console=console, refresh_s=0.0,
                  handle_sigint=False) as p:
        for _ in range(4):
            p.advance()
    assert p.completed == 4 and "4/4 cases" in buf.getvalue()  # whole counts (issue 9)
    with pytest.raises(InputError):
        Progress(0.0)
    with pytest.raises(InputError):
        Progress(1.0, fields={"a": "no placeholder"})
