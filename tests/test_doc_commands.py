"""Every ``proxops ...`` line in the README and the user guides parses with the real CLI parser.

The lines are taken from the fenced shell blocks of README.md, docs/TUTORIAL.md and
docs/CLUSTER.md, and from their inline code spans that hold a whole command (one with an
option, no ``...`` and no placeholder in capitals such as ``SYSTEM``); nothing is run.
``[--a x | --b y]`` (optional, alternatives) and ``a|b|c`` (one of) are expanded into every
variant, so each spelling a reader may copy is checked. A renamed or misspelt flag, a removed
study or a value its type refuses turns the test red.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import itertools
import re
import shlex
from pathlib import Path

import pytest

from proxops.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/TUTORIAL.md", "docs/CLUSTER.md")
_OPTIONAL = re.compile(r"\[([^\[\]]*)\]")


def doc_commands(text: str) -> list[str]:
    """The ``proxops`` lines of the fenced non-Python, non-TOML blocks of a Markdown text."""
    lines, fence = [], None
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("```"):
            fence = None if fence is not None else (line[3:].strip() or "sh")
            continue
        if fence in ("sh", "bash", "shell", "console") and (
                line.startswith("proxops ") or line.startswith("$ proxops ")):
            lines.append(line.removeprefix("$ ").split(" #")[0].strip())
    return lines


_INLINE = re.compile(r"(?<!`)`(proxops [^`]+)`(?!`)")


def inline_commands(text: str) -> list[str]:
    """The whole ``proxops`` commands in the inline code spans of a Markdown text (a span may
    wrap over lines); outlines (``proxops run SYSTEM ...``, ``proxops sweep``) are skipped."""
    outside = re.sub(r"```.*?```", "", text, flags=re.S)  # fenced blocks: doc_commands
    found = []
    for span in _INLINE.findall(outside):
        line = " ".join(span.split())
        words = line.split()[1:]
        if "..." in line or " --" not in line or any(w.isupper() for w in words):
            continue
        found.append(line)
    return found


def variants(line: str) -> list[list[str]]:
    """Every argv a documented line stands for (``[...]`` optional, ``a | b`` / ``a|b``: one)."""
    groups = _OPTIONAL.findall(line)
    skeleton = _OPTIONAL.sub("\0", line)
    out = []
    for choice in itertools.product(*[["", *[a.strip() for a in g.split(" | ")]]
                                      for g in groups]):
        text = skeleton
        for c in choice:
            text = text.replace("\0", c, 1)
        tokens = shlex.split(text)[1:]  # drop "proxops"
        alts = [t.split("|") if "|" in t and not t.startswith("-") else [t] for t in tokens]
        out.extend(list(p) for p in itertools.product(*alts))
    return out


def parse_error(argv: list[str]) -> str | None:
    """None if ``proxops ARGV`` parses completely, else argparse's message."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            _, extra = build_parser().parse_known_args(argv)
    except SystemExit:
        return err.getvalue().strip().splitlines()[-1]
    if extra:
        return f"unrecognized arguments: {' '.join(extra)}"
    known = _option_strings(argv)  # argparse takes "--case" for "--cases": a doc must not
    inexact = [a.split("=")[0] for a in argv
               if a.startswith("--") and a.split("=")[0] not in known]
    return f"not the full option name: {' '.join(inexact)}" if inexact else None


def _option_strings(argv: list[str]) -> set[str]:
    """The option strings of the (sub)parser that ``argv`` reaches."""
    parser = build_parser()
    for word in argv:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs or word not in subs[0].choices:
            break
        parser = subs[0].choices[word]
    return {s for a in parser._actions for s in a.option_strings}


def _all() -> list[tuple[str, str]]:
    return [(doc, line) for doc in DOCS if (ROOT / doc).is_file()
            for line in doc_commands((ROOT / doc).read_text(encoding="utf-8"))]


def _inline() -> list[tuple[str, str]]:
    return [(doc, line) for doc in DOCS if (ROOT / doc).is_file()
            for line in inline_commands((ROOT / doc).read_text(encoding="utf-8"))]


def test_the_docs_hold_the_commands_a_newcomer_copies() -> None:
    found = {doc for doc, _ in _all()}
    assert found == set(DOCS), f"no proxops commands found in {set(DOCS) - found}"
    tutorial = [line for doc, line in _all() if doc == "docs/TUTORIAL.md"]
    for system in ("ibs-deorbit", "hovering", "rendezvous", "nrho", "eros"):
        assert any(line.startswith(f"proxops run {system} ") for line in tutorial), system


@pytest.mark.parametrize(("doc", "line"), _all())
def test_documented_command_parses(doc: str, line: str) -> None:
    for argv in variants(line):
        assert parse_error(argv) is None, f"{doc}: `proxops {' '.join(argv)}`: " \
                                          f"{parse_error(argv)}"


@pytest.mark.parametrize(("doc", "line"), _inline())
def test_inline_command_parses(doc: str, line: str) -> None:
    for argv in variants(line):
        assert parse_error(argv) is None, f"{doc} (inline): `proxops {' '.join(argv)}`: " \
                                          f"{parse_error(argv)}"


def test_inline_commands_are_found_across_line_breaks() -> None:
    text = ("Run `proxops sweep eros-inclination\n--days 14 --workers 2` or `proxops run SYSTEM\n"
            "...`; not `proxops sweep`, nor ``code`` blocks:\n```sh\nproxops run x --y\n```\n")
    assert inline_commands(text) == ["proxops sweep eros-inclination --days 14 --workers 2"]
    assert len(_inline()) >= 5  # the guides do hold inline commands


def test_the_check_sees_a_misspelt_flag_and_expands_alternatives() -> None:
    # the checker itself: a misspelt flag, a missing value and an unknown study are refused
    assert parse_error(["run", "hovering", "--controler", "event"]) is not None
    assert parse_error(["sweep", "nrho-mc", "--runs"]) is not None
    assert parse_error(["sweep", "no-such-study"]) is not None
    assert parse_error(["sweep", "nrho-location", "--case", "24"]) is not None  # abbreviated
    assert parse_error(["run", "hovering", "--controller", "event"]) is None
    line = "proxops bench beam|qp --json [--workers 2 | --scheduler tcp://h:8786]"
    assert variants(line) == [
        ["bench", "beam", "--json"], ["bench", "qp", "--json"],
        ["bench", "beam", "--json", "--workers", "2"], ["bench", "qp", "--json", "--workers", "2"],
        ["bench", "beam", "--json", "--scheduler", "tcp://h:8786"],
        ["bench", "qp", "--json", "--scheduler", "tcp://h:8786"]]
    text = "x\n```\nproxops run nrho --seed 7   # comment\n```\n```toml\nproxops = 1\n```\n"
    assert doc_commands(text) == ["proxops run nrho --seed 7"]
