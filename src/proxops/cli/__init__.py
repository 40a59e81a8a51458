"""The ``proxops`` command line.

Each system registers its own subcommands in a module of this package (``ibs``, ``hovering``,
...): ``proxops run SCENARIO``, ``proxops sweep STUDY``, ``proxops bench TARGET`` and
``proxops design SCENARIO`` are shared verbs whose second word each system adds, with only the
options that it uses (an option a scenario does not take is an error). A new system adds one
module with a ``register(verbs)`` function and one entry in :data:`COMMAND_MODULES`.

:func:`main` is the error boundary of every command: a user error (an
:class:`~proxops.validation.InputError`, a file that cannot be written) prints one line
``proxops: error: field = value: rule`` and exits 2; Ctrl-C exits 130 (and prints the
``--resume`` command of a run that can continue); any other exception is an internal error:
one line, the path of a log file holding the traceback and how to report it, exit 1. No
command prints a Python traceback.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import os
import shlex
import sys
import tempfile
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path

from proxops.sim.results import RunInterrupted
from proxops.validation import InputError

__all__ = ["COMMAND_MODULES", "ISSUES_URL", "build_parser", "log_dir", "main"]

ISSUES_URL = "the project's issue tracker"
"""Where internal errors are to be reported (printed with the log file's path)."""

COMMAND_MODULES = ("proxops.cli.ibs", "proxops.cli.hovering", "proxops.cli.rendezvous",
                   "proxops.cli.nrho", "proxops.cli.eros", "proxops.cli.eros_mpc")
"""Modules whose ``register(verbs)`` adds their subcommands (in this order to ``--help``)."""

_VERBS = {
    "run": "run a scenario (closed loop) into a results folder",
    "sweep": "sweeps and Monte Carlo campaigns (local processes or a Dask cluster)",
    "bench": "benchmarks (JSON, with a baseline timed in the same run)",
    "design": "synthesize a controller and print its certificate",
}


class Verbs:
    """The shared verbs' subparser groups, handed to every command module."""

    def __init__(self, top: argparse._SubParsersAction) -> None:
        self.top = top
        self._groups: dict[str, argparse._SubParsersAction] = {}
        for verb, text in _VERBS.items():
            p = top.add_parser(verb, help=text, description=text)
            self._groups[verb] = p.add_subparsers(dest="target", required=True,
                                                  metavar="{...}")

    def add(self, verb: str, name: str, help: str) -> argparse.ArgumentParser:
        """A parser for ``proxops VERB NAME`` (``verb`` in run, sweep, bench, design)."""
        group = self._groups[verb]
        p = group.add_parser(name, help=help, description=help)
        group.metavar = "{" + ",".join(group.choices) + "}"
        return p

    def command(self, name: str, help: str) -> argparse.ArgumentParser:
        """A parser for a top-level command ``proxops NAME``."""
        return self.top.add_parser(name, help=help, description=help)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="proxops", description="Model predictive guidance and control of spacecraft "
        "proximity operations.", formatter_class=argparse.RawDescriptionHelpFormatter)
    verbs = Verbs(parser.add_subparsers(dest="command", required=True))
    for mod in COMMAND_MODULES:
        importlib.import_module(mod).register(verbs)
    return parser


def log_dir() -> Path:
    """Folder of the internal-error logs: ``$PROXOPS_LOG_DIR``, else ``~/.cache/proxops/logs``
    (the system's temporary folder if that cannot be created)."""
    env = os.environ.get("PROXOPS_LOG_DIR")
    for cand in ([Path(env)] if env else []) + [Path.home() / ".cache" / "proxops" / "logs",
                                                 Path(tempfile.gettempdir()) / "proxops-logs"]:
        try:
            cand.mkdir(parents=True, exist_ok=True)
            if os.access(cand, os.W_OK):
                return cand
        except OSError:
            continue
    return Path(tempfile.gettempdir())


def _write_log(argv: Sequence[str], exc: BaseException) -> Path | None:
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    path = log_dir() / f"proxops-{stamp}-{os.getpid()}.log"
    try:
        import proxops

        version = getattr(proxops, "__version__", "?")
        path.write_text(f"proxops {version}, python {sys.version.split()[0]}\n"
                        f"command: proxops {' '.join(argv)}\n\n"
                        + "".join(traceback.format_exception(exc)), encoding="utf-8")
        return path
    except OSError:
        return None


def _quiet_library_warnings() -> None:
    """Warnings meant for library authors, not for users of the commands."""
    warnings.filterwarnings("ignore", message=r".*(DPP|dpp).*")  # cvxpy: "not DPP" recompiles
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    warnings.filterwarnings("ignore", category=FutureWarning, module=r"(cvxpy|dask|distributed)")
    # worker processes (spawned) read the same filters from the environment
    quiet = ("ignore:You are solving a parameterized problem that is not DPP",
             "ignore::DeprecationWarning")
    current = os.environ.get("PYTHONWARNINGS", "")
    os.environ["PYTHONWARNINGS"] = ",".join([*filter(None, current.split(",")), *quiet])


_UNIT_SUFFIXES = ("_deg", "_km", "_m", "_s", "_days", "_m_s")


def _flag_named(exc: InputError, args: argparse.Namespace, argv: Sequence[str]) -> InputError:
    """A scenario field's error whose value came from a flag typed on this command line,
    renamed after that flag: ``run eros --days 1e5`` gives ``--days = 100000.0: must lie in
    [0.001, 60.0] days (checked as run.days = 100000.0)``, not ``run.days = ...`` alone (a
    value from the scenario file keeps its field). The flag must have been typed, and the
    value must be the flag's (or one of its comma-separated items)."""
    field = exc.field
    if not isinstance(field, str) or field.startswith("-"):
        return exc
    key = field.rsplit(".", 1)[-1].split("[", 1)[0]
    names = [key] + [key[: -len(u)] for u in _UNIT_SUFFIXES if key.endswith(u) and key != u]
    for name in names:
        flag = "--" + name.replace("_", "-")
        if not any(a == flag or a.startswith(flag + "=") for a in argv):
            continue
        given = getattr(args, name, None)
        if given is None:
            continue
        if any(_same(exc.value, g) for g in
               [given, *(given.split(",") if isinstance(given, str) else [])]):
            text = str(exc)
            checked = text[: len(text) - len(exc.rule) - 2]  # "run.days = 100000.0"
            return InputError(flag, exc.value, f"{exc.rule} (checked as {checked})")
    return exc


def _same(value: object, given: object) -> bool:
    """Whether a field's ``value`` is the flag's ``given`` (a number typed as text too)."""
    if value == given:
        return True
    try:
        return isinstance(given, str) and float(given) == float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``proxops ARGS``; return the exit status (see the module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # say which command refused them (argparse would print the top-level usage)
        prog = " ".join(["proxops", *(a for a in (getattr(args, "command", None),
                                                  getattr(args, "target", None)) if a)])
        print(f"{prog}: error: unrecognized arguments: {' '.join(extra)} (see {prog} --help "
              "for its options)", file=sys.stderr)
        return 2
    _quiet_library_warnings()
    from proxops.report.html import set_invocation

    set_invocation(argv)  # the reports written by this command name it
    from proxops.campaign.runner import set_command

    set_command(argv)  # and so do the checkpoints of its campaigns (quoted by a resume)
    from proxops.numerics.compile_notice import ENV, CompileNotice

    notice, env_before = None, os.environ.get(ENV)
    if args.command in ("run", "sweep", "bench") and not getattr(args, "quiet", False):
        notice = CompileNotice().install()  # a first run compiles for a minute: say so
        os.environ[ENV] = "1"  # and so do the worker processes of a local campaign
    from proxops.sim import lock

    lock.set_command(shlex.join(["proxops", *argv]))  # named by a refused second writer
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"proxops: error: {_flag_named(exc, args, argv)}", file=sys.stderr)
        return 2
    except RunInterrupted as exc:
        print(f"proxops: interrupted; what was computed is kept in {exc.path}", file=sys.stderr)
        if exc.resume:
            print(f"proxops: continue with: {exc.resume}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("proxops: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        sys.stderr.close()
        return 0
    except (PermissionError, IsADirectoryError, NotADirectoryError, FileExistsError) as exc:
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"proxops: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # an internal error: one line, the log file, how to report it
        log = _write_log(argv, exc)
        print(f"proxops: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        if log is not None:
            print(f"proxops: the details are in {log}; please report it to {ISSUES_URL} "
                  "with that file and the command you ran", file=sys.stderr)
        return 1
    finally:  # main() may be called again in one process (tests, scripts): leave no trace
        lock.release_all()  # the results folder is free again for another process
        lock.set_command(None)
        set_command(None)  # a library call after main() is not taken for this command
        if notice is not None:
            notice.uninstall()
            if env_before is None:
                os.environ.pop(ENV, None)
            else:
                os.environ[ENV] = env_before


if __name__ == "__main__":
    raise SystemExit(main())
