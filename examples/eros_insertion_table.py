"""Table 6.8 (orbit-insertion errors) from window metrics, beside the thesis.

What it shows: whether learning keeps its Delta-R advantage with insertion errors, and how
its fuel compares with the Keplerian controller's, window by window.

Reads JSON lines written by ``examples/eros_window_metrics.py`` (one per run folder and window:
``run`` = ``<controller>-i<deg>-a<km>``, ``from_days``, ``fuel_kg``, ``dR_mean_m``,
``dR_max_m``) and prints, per window start and inclination, the mean over the radii present
for each controller, the Keplerian / learning ΔR ratio and the learning / Keplerian fuel ratio,
then the mean over the inclinations, with the thesis's Table 6.8 row beside it (14 days; notes
ch. 6 Sec. 4.6: each row is the mean over a0 = 33, 33.5, 34, 34.5, 35 km).

    python examples/eros_insertion_table.py METRICS.jsonl [METRICS.jsonl ...] [--json]
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict
from pathlib import Path

from proxops.scenarios.eros.sweep import INCLINATIONS, THESIS_TABLES

_RUN = re.compile(r"^(learning|keplerian)-i(\d+(?:\.\d+)?)-a(\d+(?:\.\d+)?)$")
FIELDS = ("fuel_kg", "dR_mean_m", "dR_max_m")


def read_lines(paths: list[str | Path]) -> list[dict]:
    """Window-metric records of every file; a run and window given twice is refused."""
    rows, seen = [], set()
    for path in paths:
        for n, line in enumerate(Path(path).read_text().splitlines(), 1):
            if not line.strip():
                continue
            rec = json.loads(line)
            m = _RUN.match(str(rec.get("run", "")))
            if m is None:
                raise ValueError(f"run = {rec.get('run')!r} ({path}:{n}): must be "
                                 "<learning|keplerian>-i<deg>-a<km>")
            key = (rec["run"], float(rec["from_days"]))
            if key in seen:
                raise ValueError(f"run = {rec['run']!r} ({path}:{n}): given twice for "
                                 f"from_days = {rec['from_days']}")
            seen.add(key)
            rows.append({**rec, "controller": m.group(1), "inclination_deg": float(m.group(2)),
                         "a0_km": float(m.group(3)), "from_days": float(rec["from_days"])})
    return rows


def table(rows: list[dict]) -> dict:
    """Means over the radii per (window, inclination, controller), ratios, the mean over i0.

    Returns ``{from_days: {"per_inclination": {i0: {...}}, "mean": {...}}}`` where each entry
    holds ``learning`` / ``keplerian`` means of :data:`FIELDS`, the radii averaged
    (``a0_km``), ``dR_ratio`` (Keplerian / learning) and ``fuel_ratio`` (learning /
    Keplerian). An inclination enters the mean over inclinations only with both controllers.
    """
    groups: dict = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[(r["from_days"], r["inclination_deg"])][r["controller"]].append(r)
    out: dict = {}
    for (w, inc), by in sorted(groups.items()):
        e: dict = {}
        for c, rs in by.items():
            e[c] = {f: sum(x[f] for x in rs) / len(rs) for f in FIELDS}
            e[c]["a0_km"] = sorted(x["a0_km"] for x in rs)
        if "learning" in e and "keplerian" in e:
            e["dR_ratio"] = e["keplerian"]["dR_mean_m"] / e["learning"]["dR_mean_m"]
            e["fuel_ratio"] = e["learning"]["fuel_kg"] / e["keplerian"]["fuel_kg"]
        out.setdefault(w, {"per_inclination": {}})["per_inclination"][inc] = e
    for o in out.values():
        both = [e for e in o["per_inclination"].values() if "dR_ratio" in e]
        if not both:
            continue
        mean = {c: {f: sum(e[c][f] for e in both) / len(both) for f in FIELDS}
                for c in ("learning", "keplerian")}
        mean["dR_ratio"] = mean["keplerian"]["dR_mean_m"] / mean["learning"]["dR_mean_m"]
        mean["fuel_ratio"] = mean["learning"]["fuel_kg"] / mean["keplerian"]["fuel_kg"]
        mean["inclinations_deg"] = sorted(i for i, e in o["per_inclination"].items()
                                          if "dR_ratio" in e)
        o["mean"] = mean
    return out


def thesis_row(inclination_deg: float | None) -> dict:
    """The thesis's Table 6.8 row (None: the five-inclination average)."""
    i = 5 if inclination_deg is None else INCLINATIONS.index(float(inclination_deg))
    le, ke = THESIS_TABLES["table_6_8_learning"], THESIS_TABLES["table_6_8_keplerian"]
    return {"learning": {f: le[f][i] for f in le}, "keplerian": {f: ke[f][i] for f in ke},
            "dR_ratio": ke["dR_mean_m"][i] / le["dR_mean_m"][i],
            "fuel_ratio": le["fuel_kg"][i] / ke["fuel_kg"][i]}


def markdown(tab: dict) -> str:
    """One markdown table: a row per window and inclination, the thesis beside it."""
    lines = ["| window start [d] | i0 | radii | learning m_F / ΔR / ΔR max | Keplerian m_F / ΔR "
             "/ ΔR max | ΔR ratio K/L | fuel L/K | thesis (14 d) ΔR ratio / fuel |",
             "|---|---|---|---|---|---|---|---|"]

    def fmt(m: dict) -> str:
        return f"{m['fuel_kg']:.4f} / {m['dR_mean_m']:.1f} / {m['dR_max_m']:.1f}"

    for w, o in sorted(tab.items()):
        items = sorted(o["per_inclination"].items())
        if "mean" in o:
            items.append((None, o["mean"]))
        for inc, e in items:
            if "dR_ratio" not in e:
                continue
            th = thesis_row(inc)
            radii = (",".join(f"{a:g}" for a in e["learning"]["a0_km"]) if inc is not None
                     else f"{len(e['inclinations_deg'])} i0")
            lines.append(f"| {w:g} | {'mean' if inc is None else f'{inc:g}'} | {radii} | "
                         f"{fmt(e['learning'])} | {fmt(e['keplerian'])} | "
                         f"{e['dR_ratio']:.2f}x | {e['fuel_ratio']:.3f} | "
                         f"{th['dR_ratio']:.2f}x / {th['fuel_ratio']:.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Parse the command line and print the table (markdown, or JSON with ``--json``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("metrics", nargs="+", help="JSON-lines files of eros_window_metrics.py")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    a = p.parse_args(argv)
    missing = [m for m in a.metrics if not Path(m).is_file()]
    if missing:
        p.error(f"metrics = {missing[0]}: no such file")
    try:
        tab = table(read_lines(a.metrics))
    except (ValueError, KeyError) as exc:
        p.error(str(exc))
    print(json.dumps(tab, indent=1) if a.json else markdown(tab))


if __name__ == "__main__":
    main()
