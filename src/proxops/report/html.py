"""A self-contained HTML report of one run or campaign.

:func:`build_report` writes ``report.html``: title, a summary table (with units inferred from
key suffixes such as ``_s``, ``_km``, ``_m_s``, ``_pct``; see :data:`UNIT_SUFFIXES`), text
sections, tables and the figures. PNG/JPEG/SVG figures are embedded as base64 ``data:`` URIs and
the CSS is inline: the file has no external assets and no JavaScript, so it can be mailed,
archived or opened offline.

Section text is HTML when it starts with ``<``; otherwise it is "markdown-ish": blank lines
separate paragraphs, ``#``/``##`` lines are headings, ``-``/``*`` lines make a list, fenced
code blocks are preformatted, and ``**bold**`` and ```code``` work inline. Everything else is
escaped.
"""

from __future__ import annotations

import base64
import html
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from proxops.validation import InputError

__all__ = ["UNIT_SUFFIXES", "build_report", "config_from_command", "format_value", "invocation",
           "render_report", "set_invocation", "unit_for_key"]

#: the command line of this process's ``proxops`` command (set by :func:`proxops.cli.main`)
_INVOCATION: list[str] | None = None

#: largest resolved configuration embedded verbatim in a report [characters]
CONFIG_EMBED_MAX_CHARS = 200_000

#: key suffix -> unit shown in the summary table (the longest matching suffix wins)
UNIT_SUFFIXES: dict[str, str] = {
    "_s": "s", "_ms": "ms", "_us": "µs", "_min": "min", "_h": "h", "_hours": "h",
    "_days": "days", "_day": "days", "_yr": "yr",
    "_m": "m", "_mm": "mm", "_km": "km", "_m2": "m²", "_m3": "m³",
    "_kg": "kg", "_g": "g", "_kg_s": "kg/s", "_kg_m3": "kg/m³",
    "_m_s": "m/s", "_mm_s": "mm/s", "_km_s": "km/s", "_m_s2": "m/s²",
    "_rad": "rad", "_deg": "deg", "_rad_s": "rad/s", "_deg_s": "deg/s",
    "_N": "N", "_mN": "mN", "_mNm": "mN·m", "_uN": "µN", "_Nm": "N·m", "_N_m": "N·m", "_Ns": "N·s",
    "_W": "W", "_kW": "kW", "_J": "J", "_V": "V", "_A": "A", "_K": "K", "_Hz": "Hz",
    "_pct": "%", "_mib": "MiB", "_gib": "GiB", "_kib": "KiB", "_mb": "MB", "_bytes": "bytes",
    # rates and compound units the summaries use (without these the shorter suffix would
    # win: ``_deg_h`` read as hours, ``_s_per_day`` as days)
    "_deg_h": "deg/h", "_s_per_day": "s/day", "_m_per_min": "m/min", "_m_per_s2": "m/s²",
    "_nm": "N·m", "_nms": "N·m·s", "_Nms": "N·m·s", "_um2_s4": "µm²/s⁴", "_m2_s4": "m²/s⁴",
    "_kg_total": "kg",
}
_SUFFIXES_LONGEST_FIRST = sorted(UNIT_SUFFIXES, key=len, reverse=True)
#: whole keys that name their unit (``days = 0.05``)
_UNIT_WORDS = {"days": "days", "hours": "h", "seconds": "s"}
_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml"}

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;
 margin:2rem auto;max-width:72rem;padding:0 1rem;color:#1d2330;line-height:1.45}
h1{font-size:1.6rem;margin-bottom:.2rem}h2{font-size:1.2rem;margin-top:2rem;
 border-bottom:1px solid #d8dce3;padding-bottom:.2rem}h3,h4{font-size:1rem}
.meta{color:#6a7282;font-size:.85rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.88rem;display:block;max-width:100%;
 overflow-x:auto}
th,td{padding:.25rem .7rem;border-bottom:1px solid #e6e8ec;text-align:left;vertical-align:top}
th{background:#f3f5f8;font-weight:600}td.num{text-align:right;font-variant-numeric:tabular-nums}
td.unit{color:#6a7282}tr.error td{background:#fff1f0}
figure{margin:1.2rem 0;display:inline-block;max-width:100%}
figure img{max-width:100%;height:auto;border:1px solid #eceef2}
figcaption{color:#4a5262;font-size:.85rem;text-align:center}
code,pre{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.85rem}
pre{background:#f6f8fa;padding:.6rem;overflow-x:auto}.note{color:#6a7282;font-size:.8rem}
"""


def set_invocation(argv: Sequence[str] | None) -> None:
    """Record the command line that the reports of this process name (``None`` forgets it).

    Parameters
    ----------
    argv : sequence of str or None
        The arguments after the program name, e.g. ``["run", "hovering", "--quiet"]``.
    """
    global _INVOCATION
    _INVOCATION = None if argv is None else [str(a) for a in argv]


def invocation() -> str | None:
    """The recorded command line as one shell-quoted string (``proxops ...``), or ``None``."""
    import shlex

    if _INVOCATION is None:
        return None
    return "proxops " + " ".join(shlex.quote(a) for a in _INVOCATION)


def config_from_command(argv: Sequence[str] | None) -> Path | None:
    """The ``--config FILE`` named in a command line (``None`` when there is none)."""
    if not argv:
        return None
    args = list(argv)
    for i, a in enumerate(args):
        if a == "--config" and i + 1 < len(args):
            return Path(args[i + 1])
        if a.startswith("--config="):
            return Path(a.split("=", 1)[1])
    return None


def unit_for_key(key: str, units: Mapping[str, str] | None = None) -> str:
    """The unit of summary key ``key``: from ``units`` if given there, else its suffix."""
    if units and key in units:
        return units[key]
    if key in _UNIT_WORDS:  # a key that is itself the unit's name (config "days")
        return _UNIT_WORDS[key]
    for suffix in _SUFFIXES_LONGEST_FIRST:
        if key.endswith(suffix) and len(key) > len(suffix):
            return UNIT_SUFFIXES[suffix]
    return ""


def format_value(value: Any) -> str:
    """A short human-readable rendering of a summary or table value."""
    if value is None:
        return "n/a"
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if math.isnan(x):
            return "NaN"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:.6g}"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Mapping):  # e.g. a nested summary entry printed on the console
        return ", ".join(f"{k}={format_value(v)}" for k, v in value.items())
    if isinstance(value, list | tuple):
        items = [format_value(v) for v in value[:8]]
        return "[" + ", ".join(items) + (", ..." if len(value) > 8 else "") + "]"
    text = str(value)
    return text if len(text) <= 200 else text[:197] + "..."


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


_NUM = ' class="num"'


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


# ---------------------------------------------------------------------------------------------
# pieces


def _flat_unit(key: str, units: Mapping[str, str] | None) -> str:
    """Unit of a flattened key: its own suffix, else that of the table holding it
    (``fuel_kg.ion`` -> kg)."""
    if units and key in units:
        return units[key]
    for part in reversed(key.split(".")):
        unit = unit_for_key(part, units)
        if unit:
            return unit
    return ""


def _summary_table(summary: Mapping[str, Any], units: Mapping[str, str] | None) -> str:
    rows = []
    for key, value in _flatten(summary).items():
        cls = _NUM if _is_number(value) else ""
        rows.append(
            f"<tr><td>{html.escape(key)}</td><td{cls}>{html.escape(format_value(value))}</td>"
            f'<td class="unit">{html.escape(_flat_unit(key, units))}</td>'
            "</tr>"
        )
    return ("<table><thead><tr><th>quantity</th><th>value</th><th>unit</th></tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table>")


_INLINE_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(.+?)\*\*")


def _inline(text: str) -> str:
    text = html.escape(text)
    text = _INLINE_CODE.sub(r"<code>\1</code>", text)
    return _BOLD.sub(r"<strong>\1</strong>", text)


def _markdownish(text: str) -> str:
    """A very small markdown subset (see the module docstring); everything else escaped."""
    out: list[str] = []
    lines = text.strip("\n").splitlines()
    i = 0
    para: list[str] = []

    def flush() -> None:
        if para:
            out.append(f"<p>{_inline(' '.join(para))}</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if stripped.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append(f"<pre>{html.escape(chr(10).join(lines[i + 1:j]))}</pre>")
            i = j + 1
            continue
        if not stripped:
            flush()
        elif stripped.startswith("## "):
            flush()
            out.append(f"<h4>{_inline(stripped[3:])}</h4>")
        elif stripped.startswith("# "):
            flush()
            out.append(f"<h3>{_inline(stripped[2:])}</h3>")
        elif stripped[:2] in ("- ", "* "):
            flush()
            items = []
            while i < len(lines) and lines[i].strip()[:2] in ("- ", "* "):
                items.append(f"<li>{_inline(lines[i].strip()[2:])}</li>")
                i += 1
            out.append(f"<ul>{''.join(items)}</ul>")
            continue
        else:
            para.append(stripped)
        i += 1
    flush()
    return "\n".join(out)


def _rows_of(data: Any) -> tuple[list[str], list[list[Any]]]:
    """Column names and rows of a list of dicts, a dict of columns or a pyarrow Table."""
    if hasattr(data, "to_pydict") and hasattr(data, "column_names"):  # pyarrow.Table
        data = data.to_pydict()
    if isinstance(data, Mapping):
        names = [str(k) for k in data]
        cols = [list(np.asarray(v).tolist()) if isinstance(v, np.ndarray) else list(v)
                for v in data.values()]
        n = max((len(c) for c in cols), default=0)
        return names, [[c[i] if i < len(c) else None for c in cols] for i in range(n)]
    if isinstance(data, Sequence) and all(isinstance(r, Mapping) for r in data):
        names: list[str] = []
        for r in data:
            for k in r:
                if str(k) not in names:
                    names.append(str(k))
        return names, [[_flatten_cell(r.get(k)) for k in names] for r in data]
    raise InputError("table", type(data).__name__,
                     "must be a list of dicts, a dict of columns or a pyarrow.Table")


def _flatten_cell(v: Any) -> Any:
    if isinstance(v, Mapping):
        return ", ".join(f"{k}={format_value(x)}" for k, x in v.items())
    return v


def _table(caption: str, data: Any, max_rows: int) -> str:
    names, rows = _rows_of(data)
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    body = []
    err_col = names.index("error") if "error" in names else None
    for row in rows[:max_rows]:
        cls = ' class="error"' if err_col is not None and row[err_col] else ""
        cells = "".join(
            f"<td{_NUM if _is_number(v) else ''}>{html.escape(format_value(v))}</td>" for v in row
        )
        body.append(f"<tr{cls}>{cells}</tr>")
    note = (f'<p class="note">showing {max_rows} of {len(rows)} rows</p>'
            if len(rows) > max_rows else "")
    return ((f"<h3>{html.escape(caption)}</h3>" if caption else "")
            + f"<table><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>{note}")


def _figure(path: Path, caption: str, folder: Path | None = None) -> str:
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise InputError("figure", str(path), f"must be one of {sorted(_MIME)}")
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    cap = html.escape(caption)
    # the file the image was read from (relative to the results folder when inside it), so a
    # reader can find the PNG beside the report
    try:
        name = path.resolve().relative_to(folder.resolve()).as_posix() if folder else path.name
    except ValueError:
        name = str(path)
    return (f'<figure><img src="data:{mime};base64,{data}" alt="{cap}">'
            f'<figcaption>{cap} <span class="note">(<code class="figfile">'
            f"{html.escape(name)}</code>)</span></figcaption></figure>")


def _section(heading: str, text: str) -> str:
    """A text section: ``text`` as given when it is HTML, else through :func:`_markdownish`."""
    body = text if text.lstrip().startswith("<") else _markdownish(text)
    return f"<h2>{html.escape(heading)}</h2>\n{body}"


def _provenance(command: str | None, config: Path | None, folder: Path | None = None) -> str:
    """What produced the report: the command line and the resolved configuration file (a
    file outside ``folder``, e.g. a sweep's ``--config``, is named by its path)."""
    rows = [f"<p>command: <code class=\"command\">{html.escape(command)}</code></p>"
            if command else "<p>command: not recorded (built through the Python API)</p>"]
    if config is not None and config.is_file():
        text = config.read_text(encoding="utf-8", errors="replace")
        if len(text) > CONFIG_EMBED_MAX_CHARS:
            text = text[:CONFIG_EMBED_MAX_CHARS] + "\n# ... (truncated; see the file)\n"
        inside = folder is None or config.resolve().parent == folder.resolve()
        where = (f"<code>{html.escape(config.name)}</code> in this folder" if inside else
                 f"the command's --config file <code>{html.escape(str(config))}</code>, as read "
                 "when this report was written")
        rows.append(f"<details><summary>resolved configuration ({where})</summary>"
                    f"<pre class=\"config\">"
                    f"{html.escape(text)}</pre></details>")
    return "\n".join(rows)


def _resolve_figures(
    folder: Path, figures: Iterable[Any] | None
) -> list[tuple[Path, str]]:
    if figures is None:
        return [(p, p.stem.replace("_", " ")) for p in sorted((folder / "figures").glob("*.png"))]
    out = []
    for item in figures:
        path, caption = (item if isinstance(item, tuple) else (item, None))
        p = Path(path)
        if not p.exists() and (folder / p).exists():
            p = folder / p
        if not p.is_file():
            raise InputError("figures", str(path), "must be an existing image file")
        out.append((p, caption if caption is not None else p.stem.replace("_", " ")))
    return out


# ---------------------------------------------------------------------------------------------
# entry points


def render_report(
    title: str,
    summary: Mapping[str, Any],
    figures: Sequence[tuple[Path, str]] = (),
    sections: Sequence[tuple[str, str]] | None = None,
    tables: Sequence[tuple[str, Any]] | None = None,
    *,
    units: Mapping[str, str] | None = None,
    max_table_rows: int = 200,
    command: str | None = None,
    config: Path | None = None,
    folder: Path | None = None,
    preface: Sequence[tuple[str, str]] | None = None,
) -> str:
    """The report as an HTML string (figures given as ``(path, caption)`` pairs).

    ``command`` (the command line) and ``config`` (the resolved configuration file) make the
    closing "Provenance" section; ``folder`` is the results folder figure names are given
    relative to; ``preface`` sections (as ``sections``) come before the summary table (a
    campaign report puts its run-vs-seed table there).
    """
    from proxops import __version__

    if not isinstance(summary, Mapping):
        raise InputError("summary", summary, "must be a mapping (dict)")
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f'<p class="meta">proxops {html.escape(__version__)} &middot; generated {stamp}'
        + (f' &middot; <code>{html.escape(command)}</code>' if command else "") + "</p>",
    ]
    parts.extend(_section(h, t) for h, t in preface or ())
    # a list of records in the summary (e.g. one entry per satellite) is a table of its own,
    # one row per record, not one cell of text
    flat = _flatten(summary)
    records = {k: v for k, v in flat.items() if isinstance(v, list | tuple) and v
               and all(isinstance(x, Mapping) for x in v)}
    flat = {k: v for k, v in flat.items() if k not in records}
    tables = [*((f"{k} (one row each; from the summary)", v) for k, v in records.items()),
              *(tables or ())]
    parts += ["<h2>Summary</h2>", _summary_table(flat, units)]
    parts.extend(_section(h, t) for h, t in sections or ())
    if tables:
        parts.append("<h2>Tables</h2>")
        parts.extend(_table(caption, data, max_table_rows) for caption, data in tables)
    if figures:
        parts.append("<h2>Figures</h2>")
        parts.extend(_figure(p, c, folder) for p, c in figures)
    parts.append("<h2>Provenance</h2>")
    parts.append(_provenance(command, config, folder))
    parts.append("</body></html>\n")
    return "\n".join(parts)


def build_report(
    folder: str | os.PathLike[str],
    title: str,
    summary: Mapping[str, Any],
    figures: Iterable[str | os.PathLike[str] | tuple[str | os.PathLike[str], str]] | None = None,
    sections: Sequence[tuple[str, str]] | None = None,
    tables: Sequence[tuple[str, Any]] | None = None,
    *,
    units: Mapping[str, str] | None = None,
    filename: str = "report.html",
    max_table_rows: int = 200,
    command: str | None = None,
) -> Path:
    """Write a self-contained ``report.html`` into ``folder`` (a path or a ``RunFolder``).

    ``figures``: image paths or ``(path, caption)`` pairs, relative paths also looked up in
    ``folder``; ``None`` means every PNG in ``folder/figures``. ``sections``: ``(heading,
    text)`` pairs (HTML or markdown-ish). ``tables``: ``(caption, data)`` pairs, data being a
    list of dicts, a dict of columns or a ``pyarrow.Table``. ``units`` overrides the units
    inferred from summary key suffixes. ``command``: the command line named in the report
    (default: the one recorded by :func:`set_invocation`, i.e. the running ``proxops``
    command); the folder's ``config.toml`` is embedded with it, or, when the folder has none
    (a campaign), the recorded command's ``--config`` file. Returns the report path.
    """
    from proxops.sim.results import atomic_write_text

    folder = Path(os.fspath(folder))
    folder.mkdir(parents=True, exist_ok=True)
    config = folder / "config.toml"
    if not config.is_file() and command is None:  # e.g. a campaign: the command's --config
        config = config_from_command(_INVOCATION) or config
    text = render_report(title, summary, _resolve_figures(folder, figures), sections, tables,
                         units=units, max_table_rows=max_table_rows,
                         command=command if command is not None else invocation(),
                         config=config, folder=folder)
    return atomic_write_text(folder / filename, text)
