"""The ``report.html`` of a sweep or Monte Carlo campaign folder.

A campaign folder written by ``proxops sweep ...`` holds ``study_summary.json``, usually
``campaign.json`` (one record per case, :mod:`proxops.campaign.runner`) and figures (in
``figures/`` or beside the summary). :func:`build_study_report` turns that folder into the same
self-contained report as a single run (:func:`proxops.report.html.build_report`):

* a "run vs seed" table when the study summary holds a ``measured`` and a ``thesis`` mapping
  with the same keys (the rendezvous Monte Carlo), or the rows a caller passes in
  ``comparison`` (studies whose thesis values are laid out differently, e.g. Eros);
* the study summary, flattened, with units inferred from the key suffixes;
* a case table: the case index, the parameters that vary between cases, the error and the
  wall time of each case, then the scalar results (the full rows are in ``campaign.parquet``);
* every figure of the folder, with its file name;
* the provenance: the ``proxops sweep ...`` command and, when the command named a
  ``--config`` file, that file embedded verbatim (a campaign folder has no ``config.toml``).

The report reads only the files of the folder, so it can be rebuilt later from an archived
folder (``proxops.report.study.build_study_report(folder, title)``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from proxops.report.html import (
    _flat_unit,
    _flatten,
    _is_number,
    _resolve_figures,
    config_from_command,
    render_report,
)
from proxops.validation import InputError

__all__ = ["MAX_CASE_COLUMNS", "build_study_report", "case_rows", "config_from_command",
           "seed_comparison", "split_statistics"]

MAX_CASE_COLUMNS = 14
"""Widest case table (columns); the others are named in a note (all are in the parquet file)."""

_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".svg")


def _load_json(path: Path) -> Any:
    # Python's json writes NaN / Infinity tokens, which json.loads reads back
    return json.loads(path.read_text(encoding="utf-8"))


def seed_comparison(summary: Mapping[str, Any],
                    units: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """Rows ``quantity | run | seed | unit`` for every key of ``summary["thesis"]`` whose
    counterpart in ``summary["measured"]`` exists (same nested key path).

    Returns an empty list when the summary has no such pair of mappings.
    """
    measured, thesis = summary.get("measured"), summary.get("thesis")
    if not isinstance(measured, Mapping) or not isinstance(thesis, Mapping):
        return []
    run = _flatten(measured)
    rows = []
    for key, seed in _flatten(thesis).items():
        if key in run:
            rows.append({"quantity": key, "run": run[key], "seed (thesis)": seed,
                         "unit": _flat_unit(key, units)})
    return rows


_STAT_KEYS = ("mean", "std", "min", "max", "median")


def split_statistics(summary: Mapping[str, Any], units: Mapping[str, str] | None = None
                     ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Split a study summary into its other entries and one row per statistics block.

    A statistics block is a nested mapping whose keys are all among ``mean``, ``std``,
    ``min``, ``max``, ``median`` (e.g. ``controllers.event.fuel_m_s``); it becomes the row
    ``quantity | mean | std | min | max | median | unit`` instead of four or five summary lines.
    Returns ``(rest, rows)``; ``rest`` keeps the nesting of the other entries.
    """
    rows: list[dict[str, Any]] = []

    def walk(d: Mapping[str, Any], prefix: str) -> dict[str, Any]:
        rest: dict[str, Any] = {}
        for k, v in d.items():
            key = f"{prefix}{k}"
            if (isinstance(v, Mapping) and v and all(s in _STAT_KEYS for s in v)
                    and all(_is_number(x) or x is None for x in v.values())):
                row: dict[str, Any] = {"quantity": key}
                row.update({s: v[s] for s in _STAT_KEYS if s in v})
                row["unit"] = _flat_unit(key, units)
                rows.append(row)
            elif isinstance(v, Mapping):
                sub = walk(v, key + ".")
                if sub:
                    rest[k] = sub
            else:
                rest[k] = v
        return rest

    rest = walk(summary, "")
    present = [s for s in _STAT_KEYS if any(s in r for r in rows)]
    rows = [{"quantity": r["quantity"], **{s: r.get(s) for s in present}, "unit": r["unit"]}
            for r in rows]
    return rest, rows


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, str | bool) or _is_number(v)


def _scalar_keys(maps: list[dict]) -> list[str]:
    """The keys holding a scalar value in any of ``maps``, in first-seen order."""
    keys: list[str] = []
    for m in maps:
        for k, v in m.items():
            if k not in keys and _scalar(v):
                keys.append(k)
    return keys


def case_rows(records: Sequence[Mapping[str, Any]]) -> tuple[list[dict[str, Any]], list[str]]:
    """The case table of a campaign's records and the names of the columns left out.

    Columns: ``case``, the scalar parameters whose value differs between cases (all scalar
    parameters when there is one case), ``error``, ``wall_s``, then the scalar results (nested
    result mappings flattened with dots), at most :data:`MAX_CASE_COLUMNS` in all.
    """
    params = [_flatten(r.get("params") or {}) for r in records]
    pkeys = _scalar_keys(params)
    if len(records) > 1:
        pkeys = [k for k in pkeys if len({json.dumps(p.get(k), default=str)
                                          for p in params}) > 1]
    results = [_flatten(r.get("result") or {}) for r in records]
    rkeys = _scalar_keys(results)
    fixed = ["case", *pkeys, "error", "wall_s"]
    room = max(MAX_CASE_COLUMNS - len(fixed), 0)
    shown, left_out = rkeys[:room], rkeys[room:]
    rows = []
    for i, (r, p, res) in enumerate(zip(records, params, results, strict=True)):
        row: dict[str, Any] = {"case": r.get("case_index", i)}
        row.update({k: p.get(k) for k in pkeys})
        row["error"] = r.get("error") or ""
        wall = r.get("wall_s")
        row["wall_s"] = wall if isinstance(wall, int | float) and math.isfinite(wall) else None
        row.update({k: res.get(k) for k in shown})
        rows.append(row)
    return rows, left_out


def _records_from_parquet(path: Path) -> list[dict[str, Any]]:
    """Campaign records rebuilt from ``campaign.parquet`` (archives without campaign.json):
    ``param.<k>`` / ``result.<k>`` columns back into ``params`` / ``result``."""
    import pyarrow.parquet as pq

    out = []
    for i, row in enumerate(pq.read_table(path).to_pylist()):
        out.append({"case_index": row.get("case_index", i), "error": row.get("error"),
                    "wall_s": row.get("wall_s"),
                    "params": {k[6:]: v for k, v in row.items() if k.startswith("param.")},
                    "result": {k[7:]: v for k, v in row.items() if k.startswith("result.")}})
    return out


def _figures(folder: Path) -> list[tuple[Path, str]]:
    found = []
    for where in (folder, folder / "figures"):
        if where.is_dir():
            found += sorted(p for p in where.iterdir()
                            if p.is_file() and p.suffix.lower() in _IMAGE_SUFFIXES)
    return [(p, p.stem.replace("_", " ")) for p in found]


def build_study_report(
    folder: str | os.PathLike[str],
    title: str,
    *,
    summary: Mapping[str, Any] | None = None,
    comparison: Sequence[Mapping[str, Any]] | None = None,
    comparison_caption: str = "This run beside the seed (thesis)",
    sections: Sequence[tuple[str, str]] | None = None,
    figures: Sequence[tuple[str | os.PathLike[str], str]] | None = None,
    units: Mapping[str, str] | None = None,
    command: str | None = None,
    argv: Sequence[str] | None = None,
    about: str | None = None,
) -> Path:
    """Write ``report.html`` into a campaign folder (see the module docstring).

    Parameters
    ----------
    folder : path
        The campaign folder (must hold ``study_summary.json`` unless ``summary`` is given).
    title : str
        Report title, e.g. ``"NRHO Monte Carlo (thesis Fig. 4.10)"``.
    summary : mapping, optional
        The study summary (default: read from ``study_summary.json``).
    comparison : sequence of mappings, optional
        Rows of the run-vs-seed table; default :func:`seed_comparison` of the summary.
    comparison_caption : str
        Heading of that table.
    sections : sequence of (heading, text), optional
        Extra text sections (HTML or markdown-ish, as :func:`proxops.report.html.render_report`).
    figures : sequence of (path, caption), optional
        Figures with captions (default: every image in the folder and in ``figures/``).
    units : mapping, optional
        Units that override the suffix rule.
    command : str, optional
        The command line named in the report (default: the recorded ``proxops`` command).
    argv : sequence of str, optional
        That command's arguments, used to find its ``--config`` file (default: the recorded ones).
    about : str, optional
        A first section, "About this report" (e.g. that it was rebuilt from an archive).

    Returns
    -------
    Path
        The report's path.
    """
    from proxops.report import html as _html
    from proxops.sim.results import atomic_write_text

    folder = Path(os.fspath(folder))
    if summary is None:
        path = folder / "study_summary.json"
        if not path.is_file():
            raise InputError("folder", str(folder), "must hold a study_summary.json")
        summary = _load_json(path)
    if not isinstance(summary, Mapping):
        raise InputError("summary", type(summary).__name__, "must be a mapping (dict)")
    rows = list(comparison) if comparison is not None else seed_comparison(summary, units)
    preface = [("About this report", about)] if about else []
    if rows:  # first: what a reader of a seed-reproducing study looks for
        preface.append((comparison_caption, _html._table("", rows, len(rows))))
    rest, stats = split_statistics(summary, units)
    # long texts (a study's notes) would be cut to 200 characters in the summary table
    notes = [(k, v) for k, v in rest.items() if isinstance(v, str) and len(v) > 120]
    rest = {k: v for k, v in rest.items() if not (isinstance(v, str) and len(v) > 120)}
    sections = [*(sections or ()), *((f"Notes ({k})", v) for k, v in notes)]
    tables: list[tuple[str, Any]] = []
    if stats:
        tables.append(("Statistics over the cases", stats))
    camp = folder / "campaign.json"
    records = (_load_json(camp).get("records", []) if camp.is_file() else
               _records_from_parquet(folder / "campaign.parquet")
               if (folder / "campaign.parquet").is_file() else [])
    if records:
        cases, left_out = case_rows(records)
        caption = f"Cases ({len(cases)})"
        if left_out:
            caption += (f": the first {MAX_CASE_COLUMNS} columns; {len(left_out)} more "
                        "result columns in campaign.parquet / campaign.json")
        tables.append((caption, cases))
    figs = _resolve_figures(folder, figures) if figures is not None else _figures(folder)
    argv = argv if argv is not None else _html._INVOCATION
    config = config_from_command(argv)
    text = render_report(title, rest, figs, sections or None, tables, units=units,
                         command=command if command is not None else _html.invocation(),
                         config=config if config is not None else folder / "config.toml",
                         folder=folder, preface=preface)
    return atomic_write_text(folder / "report.html", text)
