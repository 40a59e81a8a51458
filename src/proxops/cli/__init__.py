"""The ``proxops`` command line.

Each system registers its own subcommands in a module of this package (``ibs``, ``hovering``,
...): ``proxops run SCENARIO``, ``proxops sweep STUDY``, ``proxops bench TARGET`` and
``proxops design SCENARIO`` are shared verbs whose second word each system adds, with only the
options that it uses (an option a scenario does not take is an error). A new system adds one
module with a ``register(verbs)`` function and one entry in :data:`COMMAND_MODULES`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from proxops.validation import InputError

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

COMMAND_MODULES = ("proxops.cli.ibs", "proxops.cli.hovering", "proxops.cli.eros",
                   "proxops.cli.eros_mpc")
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"proxops: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("proxops: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
