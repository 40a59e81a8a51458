"""Commands of the NRHO rendezvous system (thesis ch. 4).

``proxops orbit nrho``, ``proxops run nrho``, ``proxops sweep nrho-mc|nrho-location`` and
``proxops bench nrho``.
"""

from __future__ import annotations

import argparse
import json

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
)
from proxops.validation import InputError

__all__ = ["register"]

NRHO_PRESETS = ("impulsive", "continuous")


def register(verbs) -> None:
    p = verbs.command("orbit", "periodic orbits of the CRTBP")
    sub = p.add_subparsers(dest="family", required=True)
    q = sub.add_parser("nrho", help="Earth-Moon L2 southern NRHO (thesis Table 4.1, App. B)")
    g = q.add_mutually_exclusive_group()
    g.add_argument("--period-days", type=number("--period-days", gt=0.0), default=None,
                   help="period [d] (6-11)")
    g.add_argument("--resonance", default=None, help="M:N with the 29.5 d month (default 4:1)")
    q.add_argument("--json", action="store_true", help="print JSON (always on)")
    q.set_defaults(func=_orbit)

    p = verbs.add("run", "nrho", "NRHO rendezvous, chance-constrained MPC (thesis ch. 4)")
    add_scenario_options(p, NRHO_PRESETS, default="the --actuation")
    p.add_argument("--actuation", default="impulsive", choices=NRHO_PRESETS,
                   help="impulsive (default) | continuous")
    p.add_argument("--controller", default="robust", choices=("robust", "nominal"),
                   help="robust (default) | nominal")
    p.add_argument("--seed", type=count("--seed", 0), default=None, help="random seed")
    add_output_options(p, default_out="results/nrho-<scenario>-<controller>")
    p.set_defaults(func=_run)

    p = verbs.add("sweep", "nrho-mc", "thesis Figs. 4.10 / 4.16: Monte Carlo, both controllers")
    add_scenario_options(p, NRHO_PRESETS, default="the --actuation")
    p.add_argument("--actuation", default="impulsive", choices=NRHO_PRESETS,
                   help="impulsive (default) | continuous")
    p.add_argument("--runs", type=count("--runs"), default=100,
                   help="realizations (default 100)")
    add_output_options(p, campaign=True, default_out="results/nrho-mc-<scenario>")
    p.set_defaults(func=_mc)

    p = verbs.add("sweep", "nrho-location", "thesis Figs. 4.3-4.4: dV along the orbit")
    add_scenario_options(p, ("impulsive",), default="impulsive")
    p.add_argument("--cases", type=count("--cases"), default=24,
                   help="initial locations (default 24)")
    add_output_options(p, campaign=True, default_out="results/nrho-location")
    p.set_defaults(func=_location)

    p = verbs.add("bench", "nrho", "STM precomputation and the per-step QP vs cvxpy")
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.set_defaults(func=_bench)


def _preset(args: argparse.Namespace) -> str:
    """The preset: ``--preset`` if given, else the one named by ``--actuation``."""
    a = args.actuation
    if a not in ("impulsive", "continuous"):
        raise InputError("--actuation", a, "must be impulsive or continuous")
    if args.preset is not None and args.preset != a:
        raise InputError("--preset", args.preset, f"conflicts with --actuation {a}")
    return a


def _orbit(args: argparse.Namespace) -> int:
    from proxops.astro.crtbp import nrho

    o = nrho(args.resonance or "4:1", args.period_days)
    print(json.dumps(o.summary(), indent=2))
    return 0


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.nrho import load_scenario
    from proxops.scenarios.nrho.run import run_nrho

    preset = _preset(args)
    if args.controller not in ("robust", "nominal"):
        raise InputError("--controller", args.controller, "must be robust or nominal")
    sc = load_scenario(args.config, preset)
    # the lock and the run-folder rule, before any work (one writer per folder)
    out = claim_folder(args.out or f"results/nrho-{sc.name}-{args.controller}",
                       overwrite=args.overwrite)
    folder, summary = run_nrho(sc, out, args.controller, args.seed, quiet=args.quiet)
    keys = ("los_satisfied", "los_violations", "dv_l1_m_s", "control_effort_um2_s4",
            "terminal_position_error_m", "qp_infeasible", "qp_solve_median_s", "stm_s")
    print_summary(summary, keys, 28)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0


def _mc(args: argparse.Namespace) -> int:
    from proxops.scenarios.nrho import load_scenario
    from proxops.scenarios.nrho.sweep import run_mc

    sc = load_scenario(args.config, _preset(args))
    check_scheduler(args.scheduler)  # before the folder is claimed (or emptied)
    out, resume = campaign_folder(args, f"results/nrho-mc-{sc.name}")
    _records, summary = run_mc(sc, out, args.runs, workers=args.workers,
                              scheduler=args.scheduler, progress=not args.quiet,
                              resume=resume)
    print(json.dumps({k: summary[k] for k in ("runs", "failed", "robust", "nominal")
                      if k in summary}, indent=2))
    print(f"results: {out}")
    from proxops.cli.study_reports import print_study_report

    print_study_report('nrho-mc', out, actuation=sc.actuation)
    return 0 if summary["failed"] == 0 else 1


def _location(args: argparse.Namespace) -> int:
    from proxops.scenarios.nrho import load_scenario
    from proxops.scenarios.nrho.sweep import run_location_study

    sc = load_scenario(args.config, args.preset,
                       {"simulation": {"linear_truth": True}, "mishaps": {"enabled": False}})
    check_scheduler(args.scheduler)  # before the folder is claimed (or emptied)
    out, resume = campaign_folder(args, "results/nrho-location")
    _records, summary = run_location_study(sc, out, args.cases, workers=args.workers,
                                          scheduler=args.scheduler, progress=not args.quiet,
                                          resume=resume)
    print(json.dumps(summary, indent=2))
    print(f"results: {out}")
    from proxops.cli.study_reports import print_study_report

    print_study_report('nrho-location', out)
    return 0 if summary.get("solved") == args.cases else 1


def _bench(args: argparse.Namespace) -> int:
    from proxops.bench.nrho import run

    check_output_file(args.output)
    return print_bench(run(), args.output)
