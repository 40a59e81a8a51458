"""Write the orbit UKF's settings into every archived Eros config that leaves them out.

Session 13 of issue 13 made degree 6 + ``orbit_actuator_lag = 0.1`` + ``orbit_process =
"rk4"`` the navigation default. The archived ``config.toml`` of ``run eros`` / ``run
eros-navigation`` (docs/results/) were written when the default (and before sessions 8-11
the only possibility) was the thesis's: degree 4, no lag, Euler; a file that leaves a key out
meant that value, and would now mean the new default. This adds each missing key with its
old value (``proxops.scenarios.eros.config.LEGACY_NAVIGATION``) under a comment, touching
nothing else; files in the older flat layout (no tables; not loadable by today's loader
before or after the flip) and perfect-navigation [run] files (the settings are unused) are
left alone. Idempotent::

    .venv/bin/python docs/results/eros-navigation-default-flip/migrate_configs.py
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

from proxops.scenarios.eros.config import LEGACY_NAVIGATION

RESULTS = Path(__file__).resolve().parents[1]
NOTE = "# written out in session 13 (the navigation default then flipped): this run's value"
# the orbit filter's keys of each layout: (table, key, value)
KEYS = {"run": (("run", "orbit_actuator_lag", LEGACY_NAVIGATION["orbit_actuator_lag"]),
                ("run", "orbit_filter_degree", LEGACY_NAVIGATION["orbit_filter_degree"]),
                ("filters", "orbit_process", LEGACY_NAVIGATION["orbit_process"])),
        "navigation": (("navigation", "orbit_actuator_lag",
                        LEGACY_NAVIGATION["orbit_actuator_lag"]),
                       ("navigation", "n_orbit_filter", LEGACY_NAVIGATION["orbit_filter_degree"]),
                       ("filters", "orbit_process", LEGACY_NAVIGATION["orbit_process"]))}


def _toml(value: object) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


def _insert(lines: list[str], table: str, entry: str) -> list[str]:
    """``lines`` with ``entry`` appended to ``[table]`` (a new table at the end if none)."""
    head = f"[{table}]"
    if head not in (ln.strip() for ln in lines):
        return [*lines, "", head, NOTE, entry]
    start = next(i for i, ln in enumerate(lines) if ln.strip() == head)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")),
               len(lines))
    while end > start + 1 and not lines[end - 1].strip():  # before the blank lines
        end -= 1
    return [*lines[:end], NOTE, entry, *lines[end:]]


def migrate(path: Path) -> list[str]:
    """Add the missing keys to ``path``; returns the ``table.key`` added."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    layout = ("run" if isinstance(data.get("run"), dict) else
              "navigation" if isinstance(data.get("navigation"), dict) else None)
    if layout is None or (layout == "run" and data["run"].get("navigation") != "ukf"):
        return []
    lines = path.read_text(encoding="utf-8").splitlines()
    added = []
    for table, key, value in KEYS[layout]:
        if key not in data.get(table, {}):
            lines = _insert(lines, table, f"{key} = {_toml(value)}")
            added.append(f"{table}.{key}")
    if added:
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        tomllib.loads(path.read_text(encoding="utf-8"))  # still TOML
    return added


def main() -> int:
    for path in sorted(RESULTS.rglob("config.toml")):
        added = migrate(path)
        if added:
            print(f"{path.relative_to(RESULTS)}: {', '.join(added)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
