"""Rebuild the ``report.html`` of the archived campaign folders in ``docs/results/``.

What it shows: how a campaign's report is assembled from the files a sweep leaves (study
summary, campaign records, figures), so an archive can be re-reported without re-running.

The archived Monte Carlo and sweep folders predate the sweep reports; this writes one into each
from its own files (study summary, campaign records, figures), naming the command that produced
the folder (as recorded in docs/RESULTS.md). Nothing is re-run::

    python examples/rebuild_campaign_reports.py            # all folders below
    python examples/rebuild_campaign_reports.py nrho-mc-impulsive
"""

from __future__ import annotations

import sys
from pathlib import Path

from proxops.cli.study_reports import write_study_report

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"

#: folder -> (study, command that produced it, options); commands from docs/RESULTS.md
ARCHIVES: dict[str, tuple[str, str, dict[str, str]]] = {
    "nrho-mc-impulsive": ("nrho-mc", "proxops sweep nrho-mc --actuation impulsive --runs 100 "
                          "--workers 2", {"actuation": "impulsive"}),
    "nrho-mc-continuous": ("nrho-mc", "proxops sweep nrho-mc --actuation continuous --runs 100 "
                           "--workers 1", {"actuation": "continuous"}),
    "rendezvous-mc-cargo-std100": (
        "rendezvous-mc", "proxops sweep rendezvous-mc --vehicle cargo --config "
        "examples/rendezvous_cargo_std.toml --runs 100 --workers 1 --plan "
        "results/rendezvous-cargo/plan_nlp.npz --out results/rendezvous-mc-cargo-std100-v6k", {}),
    "rendezvous-mc-lightweight-std100": (
        "rendezvous-mc", "proxops sweep rendezvous-mc --vehicle lightweight --config "
        "examples/rendezvous_lightweight_std.toml --runs 100 --workers 1 --plan "
        "results/rendezvous-lightweight/plan_nlp.npz --out "
        "results/rendezvous-mc-lightweight-std100-v6k", {}),
    "hovering-eccentricity": ("hovering-eccentricity", "proxops sweep hovering-eccentricity "
                              "--cases 50 --workers 2 --quiet --out /tmp/hov/ecc", {}),
    "eros/sweep-inclination-14d-full-study": (
        "eros-inclination", "proxops sweep eros-inclination --days 14 --navigation ukf "
        "--workers 2 --quiet --out /tmp/lead/study-full", {}),
}


def main(names: list[str]) -> int:
    """Rebuild the reports of ``names`` (default: every folder of :data:`ARCHIVES`)."""
    for name in names or list(ARCHIVES):
        study, command, options = ARCHIVES[name]
        path = write_study_report(
            study, RESULTS / name, command=command,
            rebuilt=f"Rebuilt from the archived folder docs/results/{name} by "
                    f"`python examples/rebuild_campaign_reports.py {name}`.", **options)
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
