"""Commands of the event-based impulsive hovering system (thesis ch. 5).

``proxops run hovering``, ``proxops sweep hovering-eccentricity|hovering-min-impulse|
hovering-saturation`` and ``proxops bench hovering``.
"""

from __future__ import annotations

import argparse

from proxops.cli.common import (
    add_output_options,
    add_scenario_options,
    campaign_folder,
    check_output_file,
    check_scheduler,
    claim_folder,
    count,
    number,
    print_bench,
    print_summary,
    status_line,
)

__all__ = ["register"]

_STUDIES = {
    "hovering-eccentricity": "thesis Sec. 5.6.2: the controllers over leader eccentricities",
    "hovering-min-impulse": "thesis Sec. 5.6.3: the minimum impulse bit",
    "hovering-saturation": "thesis Sec. 5.6.4: the impulse saturation",
}


def register(verbs) -> None:
    from proxops.scenarios.hovering.config import CONTROLLERS, PRESETS

    p = verbs.add("run", "hovering", "event-based impulsive hovering (thesis ch. 5)")
    add_scenario_options(p, PRESETS, default="thesis")
    p.add_argument("--controller", default=None, choices=list(CONTROLLERS),
                   help="hovering controller (default: the scenario's, event)")
    p.add_argument("--e0", type=number("--e0", ge=0.0, le=0.9), default=None,
                   help="leader eccentricity, in [0, 0.9]")
    add_output_options(p, default_out="results/hovering-<scenario>")
    p.set_defaults(func=_run)

    for study, text in _STUDIES.items():
        p = verbs.add("sweep", study, text)
        add_scenario_options(p, PRESETS, default="thesis")
        p.add_argument("--cases", type=count("--cases"), default=None, help="cases (default 50)")
        add_output_options(p, campaign=True, default_out=f"results/{study}")
        p.set_defaults(func=_sweep, study=study)

    p = verbs.add("bench", "hovering", "event trigger and SDP of the hovering controllers")
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.add_argument("--quiet", action="store_true", help="no progress notes on stderr")
    p.set_defaults(func=_bench)


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.hovering import load_scenario, run_hovering

    scenario = load_scenario(args.config, args.preset, controller=args.controller, e0=args.e0)
    # the lock and the run-folder rule, before any work (one writer per folder)
    out = claim_folder(args.out or f"results/hovering-{scenario.name}",
                       overwrite=args.overwrite)
    folder, summary = run_hovering(scenario, out, quiet=args.quiet, overwrite=args.overwrite)
    keys = ("time_in_box_pct", "impulses_executed", "impulses_computed", "fuel_m_s",
            "global_calls", "controller_cpu_s")
    print_summary(summary, keys, 22)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from proxops.scenarios.hovering import load_scenario, run_hovering_sweep

    scenario = load_scenario(args.config, args.preset)
    check_scheduler(args.scheduler)  # before the folder is claimed (or emptied)
    out, resume = campaign_folder(args, f"results/{args.study}")  # --overwrite empties it
    records, _ = run_hovering_sweep(args.study, scenario, out, workers=args.workers,
                                    scheduler=args.scheduler, cases=args.cases,
                                    progress=not args.quiet, resume=resume)
    failed = sum(r["error"] is not None for r in records)
    print(f"{len(records)} cases, {failed} failed; figures in {out}")
    from proxops.cli.study_reports import print_study_report

    print_study_report(args.study, out)
    return 0 if failed == 0 else 1


def _bench(args: argparse.Namespace) -> int:
    from proxops.bench.hovering import run

    check_output_file(args.output)
    note = status_line("bench hovering")
    note("two closed loops (e0 = 0.004, 0.6) with the event-based and global controllers "
         "(~1 min)")
    return print_bench(run(note=None if args.quiet else note), args.output)
