"""A progress display for long runs, and Ctrl-C as a clean stop request.

:class:`Progress` wraps :mod:`rich.progress`: a bar over simulated time (shown in days by
default), custom fields (``alt 512.3 km``), the rate in simulated units per wall-clock second,
elapsed time and ETA. It draws on stderr when stderr is a terminal and ``quiet`` is false.

When stderr is not a terminal (a batch job's log, ``nohup``, a pipe) and ``quiet`` is false, it
writes plain lines instead, one at a time and never more often than every ``log_interval_s``
(30 s) and ``log_fraction`` (5 %) of the total together, plus one every ``heartbeat_s``
(10 min) while nothing finishes, and a last line at the end of a run that wrote any or lasted
``log_interval_s``::

    ibs-mc: 7/20 cases (35 %), failed 0, 1.2 cases/min, elapsed 0:05:50, eta 0:10:50

A short run therefore writes nothing. Updates are cheap (the display is refreshed at most every
``refresh_s`` seconds), so calling :meth:`Progress.update` every step is fine.

Used as a context manager, it installs a SIGINT handler (main thread only) that turns the first
Ctrl-C into ``progress.stop_requested = True`` so the loop can checkpoint and exit; a second
Ctrl-C raises ``KeyboardInterrupt`` as usual. The previous handler is restored on exit::

    with Progress(t_end_s, fields={"altitude_km": "alt {:.1f} km"}) as progress:
        while t < t_end_s and not progress.stop_requested:
            ...
            progress.update(t, altitude_km=h / 1e3)
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping
from types import FrameType
from typing import Any

from proxops.validation import InputError, require_positive

__all__ = ["Progress"]


class Progress:
    """Progress bar over a quantity (simulated seconds by default) with a stop flag.

    Parameters
    ----------
    total:
        The value of ``completed`` at the end (e.g. the final simulated time in seconds).
    description:
        Label on the left.
    unit, scale:
        Displayed value = ``completed * scale`` in ``unit`` (default: seconds shown as days).
    fields:
        ``{name: format}`` of custom fields, e.g. ``{"altitude_km": "alt {:.1f} km"}``; pass
        their values as keyword arguments to :meth:`update`.
    quiet:
        Never draw anything.
    console:
        A ``rich.console.Console`` to draw on (default: stderr); drawing still requires
        ``console.is_terminal``.
    handle_sigint:
        Install the Ctrl-C stop handler while the context is active.
    refresh_s:
        Minimum wall time between display refreshes.
    whole:
        Show the progress as whole numbers (``3/8 cases``); default: when ``scale`` is 1 and
        ``total`` is an integer (counters such as finished cases).
    log_interval_s, log_fraction, heartbeat_s:
        The plain lines written when the stream is not a terminal: a line once both
        ``log_interval_s`` have passed and ``log_fraction`` of ``total`` was completed since
        the last line, or once ``heartbeat_s`` have passed.
    stream:
        Where the plain lines go (default: the console's file, else ``sys.stderr``).
    clock:
        The wall clock in seconds (default ``time.monotonic``; tests pass a fake one).

    The bar shows one rate (displayed units per wall-clock second, or per minute when below
    one per second) and an ETA.
    """

    def __init__(
        self,
        total: float,
        *,
        description: str = "simulating",
        unit: str = "days",
        scale: float = 1.0 / 86400.0,
        fields: Mapping[str, str] | None = None,
        quiet: bool = False,
        console: Any = None,
        handle_sigint: bool = True,
        refresh_s: float = 0.1,
        whole: bool | None = None,
        log_interval_s: float = 30.0,
        log_fraction: float = 0.05,
        heartbeat_s: float = 600.0,
        stream: Any = None,
        clock: Callable[[], float] | None = None,
    ) -> None:
        self.total = require_positive("total", total)
        self.scale = require_positive("scale", scale)
        self.refresh_s = float(refresh_s)
        self.whole = (self.scale == 1.0 and float(self.total).is_integer()) if whole is None \
            else bool(whole)
        self.unit = unit
        self.description = description
        self.fields = dict(fields or {})
        for name, fmt in self.fields.items():
            if not isinstance(fmt, str) or "{" not in fmt:
                raise InputError(f"fields[{name!r}]", fmt, "must be a format string like "
                                 "'alt {:.1f} km'")
        self.quiet = bool(quiet)
        self.handle_sigint = bool(handle_sigint)
        self.stop_requested = False
        self.completed = 0.0
        self._values: dict[str, Any] = {}
        self._console = console
        self._rich: Any = None
        self._task: Any = None
        self._start_wall = 0.0
        self._start_completed: float | None = None
        self._last_refresh = 0.0
        self._previous_handler: Any = None
        self._installed = False
        self.enabled = False  # the bar is drawn (a terminal)
        self.logging = False  # plain lines are written (not a terminal)
        self.log_interval_s = require_positive("log_interval_s", log_interval_s)
        self.log_fraction = require_positive("log_fraction", log_fraction)
        self.heartbeat_s = require_positive("heartbeat_s", heartbeat_s)
        self._stream = stream
        self._clock = clock or time.monotonic
        self._lines = 0
        self._last_log_t = 0.0
        self._last_log_completed = 0.0

    # context management
    def __enter__(self) -> Progress:
        self._start_wall = self._clock()
        if self.handle_sigint and threading.current_thread() is threading.main_thread():
            self._previous_handler = signal.getsignal(signal.SIGINT)
            signal.signal(signal.SIGINT, self._on_sigint)
            self._installed = True
        if not self.quiet:
            self._start_display()
        return self

    def __exit__(self, exc_type: Any, *exc: object) -> None:
        try:
            if self._rich is not None:
                self._push()
                self._rich.stop()
            if self.logging and (self._lines or self._clock() - self._start_wall
                                 >= self.log_interval_s):
                end = ("done" if self.completed >= self.total and exc_type is None else
                       f"ended by {exc_type.__name__}" if exc_type is not None else "stopped")
                self._log(f" ({end})")
        finally:
            self._rich = None
            if self._installed:
                signal.signal(signal.SIGINT, self._previous_handler)
                self._installed = False

    def _start_display(self) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        from rich.progress import Progress as RichProgress

        console = self._console if self._console is not None else Console(stderr=True)
        if not console.is_terminal:  # a log file or a pipe: plain lines, now and then
            if self._stream is None:
                self._stream = console.file if self._console is not None else sys.stderr
            self.logging = True
            self._last_log_t = self._start_wall
            return
        total = self.total * self.scale
        done_fmt = (f"{{task.completed:.0f}}/{{task.total:.0f}} {self.unit}" if self.whole
                    else f"{{task.completed:.2f}}/{{task.total:.2f}} {self.unit}")
        self._rich = RichProgress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn(done_fmt),
            TextColumn("{task.fields[rate]}"),
            TextColumn("{task.fields[extra]}"),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            console=console,
            transient=False,
            auto_refresh=True,
        )
        self._task = self._rich.add_task(self.description, total=total, rate="", extra="")
        self._rich.start()
        self.enabled = True

    # signals
    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        if self.stop_requested:  # second Ctrl-C: give up immediately
            raise KeyboardInterrupt
        self.stop_requested = True
        if self._rich is not None:
            self._rich.console.print("[yellow]stop requested: finishing the step and "
                                     "checkpointing (Ctrl-C again to abort)")
        elif self.logging:
            print(f"{self.description}: stop requested: finishing the step and checkpointing "
                  "(Ctrl-C again to abort)", file=self._stream, flush=True)

    def request_stop(self) -> None:
        """Ask the loop to stop (same as one Ctrl-C)."""
        self.stop_requested = True

    # updates
    def update(self, completed: float, **values: Any) -> None:
        """Set the progress to ``completed`` (same units as ``total``) and the custom fields."""
        self.completed = completed
        if values:
            self._values.update(values)
        if self._start_completed is None:
            self._start_completed = completed
        if self.logging:
            if completed >= self.total:  # the last line (on exit) says it
                return
            now = self._clock()
            since = now - self._last_log_t
            step = (completed - self._last_log_completed) / self.total
            if (since >= self.log_interval_s and step >= self.log_fraction) \
                    or since >= self.heartbeat_s:
                self._log()
            return
        if self._rich is None:
            return
        now = self._clock()
        if now - self._last_refresh >= self.refresh_s:
            self._last_refresh = now
            self._push()

    def finish(self) -> None:
        """End the run here by design (e.g. an approach that reached its target set before
        its longest duration): the total becomes what was completed, so the bar ends full and
        the last plain line says ``(done)``."""
        if self.completed > 0.0:
            self.total = float(self.completed)
            if self._rich is not None:
                self._rich.update(self._task, total=self.total * self.scale)

    def advance(self, amount: float = 1.0, **values: Any) -> None:
        """Add ``amount`` to the progress (for counters such as finished cases)."""
        self.update(self.completed + amount, **values)

    def rate(self) -> float:
        """Displayed units per wall-clock second since the first update."""
        elapsed = self._clock() - self._start_wall
        start = self._start_completed or 0.0
        return (self.completed - start) * self.scale / elapsed if elapsed > 0 else 0.0

    def rate_text(self) -> str:
        """The one rate shown: ``12.3 days/s``, or ``1.5 cases/min`` below one per second,
        empty before anything was completed."""
        r = self.rate()
        if not r > 0.0:
            return ""
        return f"{r:.3g} {self.unit}/s" if r >= 1.0 else f"{60.0 * r:.3g} {self.unit}/min"

    def _extra(self) -> str:
        parts = []
        for name, fmt in self.fields.items():
            if name in self._values:
                try:
                    parts.append(fmt.format(self._values[name]))
                except (TypeError, ValueError):
                    parts.append(f"{name}={self._values[name]!r}")
        return "  ".join(parts)

    def line(self) -> str:
        """The plain progress line: done / total, percent, fields, rate, elapsed, ETA."""
        total = self.total * self.scale
        done = min(self.completed, self.total) * self.scale
        count = f"{done:.0f}/{total:.0f}" if self.whole else f"{done:.2f}/{total:.2f}"
        parts = [f"{count} {self.unit} ({100.0 * done / total:.0f} %)"]
        parts += [p for p in (self._extra(), self.rate_text()) if p]
        elapsed = self._clock() - self._start_wall
        parts.append(f"elapsed {_hms(elapsed)}")
        r = self.rate()
        if done < total:
            parts.append(f"eta {_hms((total - done) / r)}" if r > 0.0 else "eta ?")
        return f"{self.description}: " + ", ".join(parts)

    def _log(self, suffix: str = "") -> None:
        print(self.line() + suffix, file=self._stream, flush=True)
        self._lines += 1
        self._last_log_t = self._clock()
        self._last_log_completed = self.completed

    def _push(self) -> None:
        self._rich.update(
            self._task,
            completed=min(self.completed, self.total) * self.scale,
            rate=self.rate_text(),
            extra=self._extra(),
        )


def _hms(seconds: float) -> str:
    """``H:MM:SS`` of a duration in seconds."""
    s = round(max(float(seconds), 0.0))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"
