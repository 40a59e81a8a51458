"""Commands of the event-based impulsive hovering system (thesis ch. 5).

``proxops run hovering``, ``proxops sweep hovering-eccentricity|hovering-min-impulse|
hovering-saturation`` and ``proxops bench hovering``.
"""

from __future__ import annotations

import argparse

from proxops.cli.common import add_output_options, add_scenario_options, print_bench

__all__ = ["register"]

_STUDIES = {
    "hovering-eccentricity": "thesis Sec. 5.6.2: the controllers over leader eccentricities",
    "hovering-min-impulse": "thesis Sec. 5.6.3: the minimum impulse bit",
    "hovering-saturation": "thesis Sec. 5.6.4: the impulse saturation",
}


def register(verbs) -> None:
    p = verbs.add("run", "hovering", "event-based impulsive hovering (thesis ch. 5)")
    add_scenario_options(p, presets="thesis (default), quick")
    p.add_argument("--controller", default=None,
                   help="event | event-reactive | global | global-30")
    p.add_argument("--e0", type=float, default=None, help="leader eccentricity")
    p.add_argument("--seed", type=int, default=None, help="random seed")
    add_output_options(p)
    p.set_defaults(func=_run)

    for study, text in _STUDIES.items():
        p = verbs.add("sweep", study, text)
        add_scenario_options(p, presets="thesis (default), quick")
        p.add_argument("--cases", type=int, default=None, help="cases (default 50)")
        add_output_options(p, campaign=True)
        p.set_defaults(func=_sweep, study=study)

    p = verbs.add("bench", "hovering", "event trigger and SDP of the hovering controllers")
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.set_defaults(func=_bench)


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.hovering import load_scenario, run_hovering

    sim: dict[str, object] = {}
    if args.seed is not None:
        sim["seed"] = int(args.seed)
    scenario = load_scenario(args.config, args.preset, {"simulation": sim} if sim else None,
                             controller=args.controller, e0=args.e0)
    out = args.out or f"results/hovering-{scenario.name}"
    folder, summary = run_hovering(scenario, out, quiet=args.quiet)
    keys = ("time_in_box_pct", "impulses_executed", "impulses_computed", "fuel_m_s",
            "global_calls", "controller_cpu_s")
    for k in keys:
        print(f"{k:22s} {summary.get(k)}")
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from proxops.scenarios.hovering import load_scenario, run_hovering_sweep

    scenario = load_scenario(args.config, args.preset)
    out = args.out or f"results/{args.study}"
    records, _ = run_hovering_sweep(args.study, scenario, out, workers=args.workers,
                                    scheduler=args.scheduler, cases=args.cases,
                                    progress=not args.quiet)
    failed = sum(r["error"] is not None for r in records)
    print(f"{len(records)} cases, {failed} failed; figures in {out}")
    return 0 if failed == 0 else 1


def _bench(args: argparse.Namespace) -> int:
    from proxops.bench.hovering import run

    return print_bench(run(), args.output)
