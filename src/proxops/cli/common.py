"""Options and output helpers shared by the command modules."""

from __future__ import annotations

import argparse
import json

__all__ = ["add_output_options", "add_scenario_options", "print_bench"]


def add_scenario_options(p: argparse.ArgumentParser, presets: str) -> None:
    """``--config FILE`` and ``--preset NAME`` (the scenario file layers on the preset)."""
    p.add_argument("--config", default=None, help="scenario TOML file (on top of the preset)")
    p.add_argument("--preset", default=None, help=f"scenario preset: {presets}")


def add_output_options(p: argparse.ArgumentParser, campaign: bool = False) -> None:
    """``--out DIR`` and ``--quiet``; with ``campaign``, ``--workers`` and ``--scheduler``."""
    p.add_argument("--out", default=None, help="results folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    if campaign:
        p.add_argument("--workers", type=int, default=None, help="local worker processes")
        p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")


def print_bench(result: dict, output: str | None) -> int:
    """Print a benchmark's JSON (and write it to ``output`` when given)."""
    text = json.dumps(result, indent=2)
    if output:
        with open(output, "w") as fh:
            fh.write(text + "\n")
    print(text)
    return 0
