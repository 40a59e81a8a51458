"""Options, checks and output helpers shared by the command modules.

Every numeric option is checked by argparse itself, before any work, with the same kind of
rule as the scenario files (:func:`number` / :func:`count`): finite numbers only, bounds
stated, a bad value reported as ``--days = -1.0: must be > 0`` (exit 2). Output folders and
Dask schedulers are checked up front too (:func:`check_output_dir`, :func:`check_scheduler`).
A new system's command module uses these helpers and gets the same behaviour.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from proxops.sim.results import atomic_write_text, check_writable_dir
from proxops.validation import InputError

__all__ = [
    "add_output_options",
    "add_scenario_options",
    "campaign_folder",
    "check_output_dir",
    "check_scheduler",
    "claim_folder",
    "count",
    "number",
    "print_bench",
    "print_summary",
    "status_line",
]

SCHEDULER_CONNECT_TIMEOUT_S = 3.0
"""How long ``--scheduler`` waits for a TCP connection before saying what to start."""


def number(option: str, *, gt: float | None = None, ge: float | None = None,
           le: float | None = None, lt: float | None = None,
           unit: str | None = None) -> Callable[[str], float]:
    """An argparse ``type`` for a finite float with optional bounds (``gt``: > , ``ge``: >=,
    ``le``: <=, ``lt``: <); its error reads ``--option = value: rule``, the bound followed by
    ``unit`` when given (``--radius = 5: must be >= 20000 m``)."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} = {text!r}: must be a number") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{option} = {text}: must be finite (no NaN or inf)")
        for bound, ok, word in ((gt, lambda b: x > b, ">"), (ge, lambda b: x >= b, ">="),
                                (le, lambda b: x <= b, "<="), (lt, lambda b: x < b, "<")):
            if bound is not None and not ok(bound):
                raise argparse.ArgumentTypeError(f"{option} = {text}: must be {word} {bound:g}"
                                                 + (f" {unit}" if unit else ""))
        return x

    parse.__name__ = "number"
    return parse


def count(option: str, minimum: int = 1, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse ``type`` for an integer >= ``minimum`` (and <= ``maximum`` if given)."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} = {text!r}: must be an integer") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"{option} = {n}: must be an integer >= {minimum}")
        if maximum is not None and n > maximum:
            raise argparse.ArgumentTypeError(f"{option} = {n}: must be an integer <= {maximum}")
        return n

    parse.__name__ = "count"
    return parse


def add_scenario_options(p: argparse.ArgumentParser, presets: tuple[str, ...] | list[str],
                         default: str) -> None:
    """``--config FILE`` and ``--preset NAME`` (the scenario file layers on the preset)."""
    p.add_argument("--config", default=None, help="scenario TOML file (on top of the preset)")
    p.add_argument("--preset", default=None, choices=list(presets),
                   help=f"scenario preset (default: {default})")


def add_output_options(p: argparse.ArgumentParser, campaign: bool = False,
                       default_out: str | None = None, resume_help: str | None = None) -> None:
    """``--out DIR``, ``--overwrite`` and ``--quiet``; with ``campaign``, ``--workers``,
    ``--scheduler`` and ``--resume DIR`` (read by :func:`campaign_folder`)."""
    where = f" (default: {default_out})" if default_out else ""
    p.add_argument("--out", default=None, help=f"results folder{where}; refused if it already "
                   "holds results, unless --overwrite")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the results already in --out")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (on a terminal) or progress lines (in a log)")
    if campaign:
        p.add_argument("--resume", default=None, metavar="DIR", help=resume_help or (
            "continue the campaign in DIR (instead of --out): its finished cases are read "
            "back, the others run; give the options it was started with (a difference is "
            "refused)"))
        p.add_argument("--workers", type=count("--workers"), default=None,
                       help="local worker processes (default: the CPUs available)")
        p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")


def check_output_dir(path: str | Path, field: str = "--out") -> Path:
    """Fail before any work unless ``path`` is (or can be created as) a writable folder."""
    return check_writable_dir(field, path)


def campaign_folder(args: argparse.Namespace, default_out: str) -> tuple[Path, bool]:
    """A sweep's folder and whether it is resumed, checked before any work.

    ``--resume DIR``: DIR must hold a campaign's checkpoints (``checkpoints/``, see
    :mod:`proxops.campaign.runner`) and excludes ``--out`` / ``--overwrite``. Otherwise
    ``--out`` (or ``default_out``) under the run-folder rule: a folder holding files is
    refused, naming ``--resume`` and ``--overwrite``, or emptied with ``--overwrite``.
    The folder's lock (:mod:`proxops.sim.lock`) is taken for the rest of the command: a
    folder another process writes is refused (``--resume = 'DIR': is in use by process ...``).
    """
    from proxops.campaign.runner import check_resumable
    from proxops.sim.lock import acquire

    if args.resume is not None:
        if args.out is not None or args.overwrite:
            raise InputError("--resume", args.resume, "continues a campaign in its own "
                             "folder: drop --out/--overwrite")
        out = check_output_dir(args.resume, "--resume")
        check_resumable(out, "--resume")
        acquire(out, "--resume")  # one writer: a second resume of DIR is refused
        return out, True
    return claim_folder(args.out or default_out, overwrite=args.overwrite, resume=True), False


def claim_folder(path: str | Path, *, overwrite: bool = False, field: str = "--out",
                 resume: bool = False) -> Path:
    """The results folder of a command (a ``run`` or a new sweep), checked before any work.

    The one helper every ``run`` and ``sweep`` command claims its ``--out`` folder with:
    the folder must be writable (:func:`check_output_dir`); its lock
    (:mod:`proxops.sim.lock`) is taken for the rest of the command, so a folder another
    process writes is refused, with or without ``--overwrite``
    (``--out = 'DIR': is in use by process PID on host HOST (since ...: COMMAND) ...``);
    then the run-folder rule (:func:`proxops.sim.results.claim_output_dir`): a folder holding
    results is refused, naming ``--overwrite`` (and ``--resume`` when ``resume``), or emptied
    with ``overwrite``. :func:`proxops.cli.main` releases the lock when the command ends.

    Parameters
    ----------
    path:
        The folder (created if missing; removed again at the end if nothing was written).
    overwrite:
        Empty a folder that holds results instead of refusing it.
    field:
        The option named by a refusal.
    resume:
        Whether the command has ``--resume`` (named by the refusal of a folder in use).

    Returns
    -------
    Path
        The folder.
    """
    from proxops.sim.lock import acquire, release
    from proxops.sim.results import claim_output_dir

    out = check_output_dir(path, field)
    acquire(out, field)  # first the lock: from here on no other process empties or fills it
    try:
        claim_output_dir(out, overwrite=overwrite, resume=resume, field=field)
    except BaseException:
        release(out)
        raise
    return out


def check_scheduler(address: str | None, timeout_s: float = SCHEDULER_CONNECT_TIMEOUT_S
                    ) -> str | None:
    """Check a ``--scheduler`` address: a ``tcp://HOST:PORT`` URL with something listening.

    Fails with :class:`InputError` (field ``--scheduler``) on a malformed address or when no
    TCP connection is accepted within ``timeout_s``, saying what to start.
    """
    if address is None:
        return None
    url = urlparse(address if "://" in address else f"tcp://{address}")
    try:
        port = url.port
    except ValueError:
        port = None
    if url.scheme not in ("tcp", "tls") or not url.hostname or port is None:
        raise InputError("--scheduler", address, "must be a Dask scheduler address like "
                         "tcp://127.0.0.1:8786")
    start = "start one with `dask scheduler` and at least one `dask worker " \
            f"{url.scheme}://{url.hostname}:{port}`"
    try:
        with socket.create_connection((url.hostname, port), timeout=timeout_s):
            pass
    except OSError as exc:
        why = exc.strerror or str(exc) or type(exc).__name__
        raise InputError("--scheduler", address, f"nothing is listening there ({why}, "
                         f"waited at most {timeout_s:g} s): {start}") from None
    return address


def status_line(message: str) -> Callable[[str], None]:
    """A one-line progress note on stderr for commands without a bar (e.g. benchmarks)."""
    import sys

    t0 = time.perf_counter()

    def note(step: str) -> None:
        print(f"{message}: {step} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr,
              flush=True)

    return note


def print_summary(summary: dict[str, Any], keys: tuple[str, ...] | list[str],
                  width: int = 28, units: dict[str, str] | None = None) -> None:
    """Print ``key value unit`` lines for the ``keys`` present in ``summary``.

    The value is formatted and the unit inferred from the key's suffix exactly as in the
    report's summary table (:func:`proxops.report.html.format_value`, ``unit_for_key``), so
    the console and the report agree (``dv_l1_m_s  0.479029 m/s``); ``units`` overrides
    the inferred unit of a key, as the report's ``units``. An ``error`` key is printed only
    when it holds an error (not ``error n/a`` after a successful run).
    """
    from proxops.report.html import format_value, unit_for_key

    for k in keys:
        if k == "error" and summary.get(k) is None:  # a run that did not fail: no line
            continue
        if k in summary:
            print(f"{k:{width}s} {format_value(summary[k])} {unit_for_key(k, units)}".rstrip())


def print_bench(result: dict[str, Any], output: str | None) -> int:
    """Print a benchmark's JSON (and write it to ``output`` when given)."""
    text = json.dumps(result, indent=2)
    if output:
        atomic_write_text(output, text + "\n")
    print(text)
    return 0


def check_output_file(path: str | None, field: str = "--output") -> str | None:
    """Fail before any work unless the file ``path`` can be written (its folder is writable)."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise InputError(field, path, "must be a file name, found a folder")
    try:
        check_writable_dir(field, p.parent if str(p.parent) else Path("."))
    except InputError as exc:
        raise InputError(field, path, f"cannot be written: {exc.rule}") from None
    return path

