"""Commands of the 6-DOF rendezvous system (thesis ch. 3).

``proxops run rendezvous``, ``proxops sweep rendezvous-mc`` and ``proxops bench rendezvous``.
"""

from __future__ import annotations

import argparse

from proxops.cli.common import (
    add_output_options,
    check_output_file,
    check_scheduler,
    claim_folder,
    count,
    print_bench,
    print_summary,
)

__all__ = ["register"]


def register(verbs) -> None:
    p = verbs.add("run", "rendezvous", "6-DOF flatness-based rendezvous: LP, NLP, one "
                  "closed-loop MPC realization (thesis ch. 3)")
    p.add_argument("--vehicle", default="cargo", help="cargo (default) | lightweight")
    p.add_argument("--config", default=None, help="scenario TOML file (on top of the vehicle)")
    p.add_argument("--seed", type=count("--seed", 0), default=None,
                   help="random seed of the mishaps")
    _add_set_option(p)
    add_output_options(p, default_out="results/rendezvous-<vehicle>")
    p.set_defaults(func=_run)

    p = verbs.add("sweep", "rendezvous-mc", "thesis Tables 3.4-3.6 / 3.10-3.12: Monte Carlo "
                  "of the closed loop (NLP solved once)")
    p.add_argument("--vehicle", default="cargo", help="cargo (default) | lightweight")
    p.add_argument("--config", default=None, help="scenario TOML file")
    p.add_argument("--runs", type=count("--runs"), default=100,
                   help="realizations (default 100)")
    p.add_argument("--seed", type=count("--seed", 0), default=None,
                   help="first seed (default: scenario's)")
    _add_set_option(p)
    p.add_argument("--plan", default=None, metavar="NPZ",
                   help="plan_nlp.npz of a run folder (skips the NLP)")
    add_output_options(p, campaign=True, default_out="results/rendezvous-mc-<vehicle>")
    p.set_defaults(func=_sweep)

    p = verbs.add("bench", "rendezvous", "QP step (build + solve) against cvxpy, and the NLP")
    p.add_argument("--vehicle", default="lightweight", help="cargo | lightweight (default)")
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.add_argument("--plan", default=None, metavar="NPZ",
                   help="plan_nlp.npz of a run folder: skip (and do not time) the NLP")
    p.add_argument("--config", default=None, metavar="FILE",
                   help="scenario TOML on top of the vehicle's preset (e.g. an opt-in QP "
                   "setting to time)")
    _add_set_option(p)
    p.set_defaults(func=_bench)


def _scenario(args: argparse.Namespace):
    from proxops.scenarios.rendezvous import PRESETS, load_scenario
    from proxops.validation import InputError

    if args.vehicle not in PRESETS:  # name the option, not the loader's "preset"
        raise InputError("--vehicle", args.vehicle, f"must be one of {', '.join(PRESETS)}")
    over: dict = {}
    for item in getattr(args, "overrides", []) or []:
        table, key, value = _parse_set(item)
        over.setdefault(table, {})[key] = value
    if args.seed is not None:
        over.setdefault("simulation", {})["seed"] = int(args.seed)
    return load_scenario(args.config, args.vehicle, over or None)


def _add_set_option(p: argparse.ArgumentParser) -> None:
    """``--set TABLE.KEY=VALUE`` (repeatable; parsed by :func:`_parse_set`)."""
    p.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   dest="overrides", help="override one scenario value (TOML syntax, e.g. "
                   "mpc.gamma_sigma=20); repeatable, applied on top of --config")


def _parse_set(item: str) -> tuple[str, str, object]:
    """``TABLE.KEY=VALUE`` of ``--set`` with VALUE in TOML syntax (a number, a quoted string,
    true / false, a list); a bare word is taken as a string."""
    import tomllib

    from proxops.validation import InputError

    name, sep, raw = item.partition("=")
    table, dot, key = name.strip().partition(".")
    if not sep or not dot or not table or not key or "." in key:
        raise InputError("--set", item, "must be TABLE.KEY=VALUE (e.g. mpc.gamma_sigma=20)")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
        if not value or any(ch in value for ch in "[]{}\"\'"):
            raise InputError("--set", item, "VALUE must be TOML (a number, a quoted string, "
                             "true / false or a list)") from None
    return table, key, value


def _planning_errors():
    from proxops.control.flatness.nlp import NlpError
    from proxops.control.flatness.warm_start import WarmStartError

    return (WarmStartError, NlpError)


def _run(args: argparse.Namespace) -> int:
    import sys

    from proxops.scenarios.rendezvous import run_rendezvous

    scenario = _scenario(args)
    # the lock and the run-folder rule, before the NLP (one writer per folder)
    out = claim_folder(args.out or f"results/rendezvous-{scenario.name}",
                       overwrite=args.overwrite)
    try:
        folder, summary = run_rendezvous(scenario, out, quiet=args.quiet)
    except _planning_errors() as exc:  # the stage is named in the message
        print(f"proxops: error: {exc}", file=sys.stderr)
        return 2
    keys = ("dv_lp_m_s", "dv_nlp_m_s", "dv_mpc_m_s", "terminal_position_error_m",
            "terminal_velocity_error_m_s", "terminal_attitude_error_deg",
            "terminal_rate_error_deg_s", "los_violations", "qp_failures", "rw_peak_momentum_nms",
            "nlp_solve_s", "qp_solve_median_s", "qp_solve_max_s")
    print_summary(summary, keys, 30)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import sys

    from proxops.cli.common import campaign_folder
    from proxops.scenarios.rendezvous.run import plan_from_file
    from proxops.scenarios.rendezvous.sweep import run_monte_carlo

    scenario = _scenario(args)
    # the run-folder rule (or the folder to resume), before the NLP
    check_scheduler(args.scheduler)  # before the folder is claimed (or emptied)
    out, resume = campaign_folder(args, f"results/rendezvous-mc-{scenario.name}")
    plan = plan_from_file(scenario, args.plan) if args.plan else None
    try:
        # the campaign keeps the plan it started with (DIR/plan/); a resume reuses it, so
        # that the NLP is not solved again (another BLAS could give another plan, and the
        # cases, which carry it, would then be refused)
        plan = _campaign_plan(scenario, out, resume, plan, quiet=args.quiet)
        records, study = run_monte_carlo(scenario, out, runs=args.runs, workers=args.workers,
                                         scheduler=args.scheduler, progress=not args.quiet,
                                         plan=plan, resume=resume)
    except _planning_errors() as exc:
        print(f"proxops: error: {exc}", file=sys.stderr)
        return 2
    failed = sum(r.get("error") is not None for r in records)
    m = study["measured"]
    print(f"{len(records)} realizations, {failed} failed; MPC dV {m['dv_mpc_m_s']['mean']:.4f}"
          f" +- {m['dv_mpc_m_s']['std']:.4f} m/s; study summary in {out}/study_summary.json")
    from proxops.cli.study_reports import print_study_report

    print_study_report('rendezvous-mc', out)
    return 0 if failed == 0 else 1


PLAN_DIR = "plan"
"""The folder of a ``rendezvous-mc`` campaign that holds the plan it started with:
``plan_nlp.npz`` (the NLP plan, the format of a run folder's, so ``--plan DIR/plan/plan_nlp.npz``
reads it too) and ``summary.json`` (the plan's summary: NLP status, iterations, time)."""


def _campaign_plan(scenario, out, resume: bool, given, quiet: bool):
    """The plan of a ``rendezvous-mc`` campaign in ``out``.

    ``given`` (``--plan``) is used as it is; otherwise a resume reads the plan the campaign
    stored in ``out/plan/`` when it started (a folder of an earlier version, without it, has
    the NLP solved again, as before); otherwise the NLP is solved. A new campaign stores its
    plan there before any case runs, so a campaign killed midway keeps it.
    """
    import dataclasses
    import json

    import proxops.scenarios.rendezvous.run as rdv
    from proxops.campaign.runner import resume_refusal
    from proxops.sim.results import atomic_write_text, to_jsonable
    from proxops.validation import InputError

    folder = out / PLAN_DIR
    stored = folder / "plan_nlp.npz"
    if given is None and resume and stored.exists():
        try:
            plan = rdv.plan_from_file(scenario, stored)
            info = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        except (InputError, OSError, ValueError) as exc:
            rule = exc.rule if isinstance(exc, InputError) else str(exc)
            # as every resume refusal: the option that differs from the starting command
            # (another --vehicle), else --resume itself
            raise resume_refusal("--resume", str(out), f"its stored plan {stored} does not "
                                 f"fit this command ({rule})", out, _started(out)) from None
        # the NLP's own status, as the campaign recorded it (not "loaded from ...")
        plan = dataclasses.replace(plan, nlp=dataclasses.replace(
            plan.nlp, status=str(info.get("nlp_status", plan.nlp.status))))
        if not quiet:
            print(f"rendezvous-mc: the plan this campaign started with, from {stored} (the "
                  f"NLP is not solved again)", flush=True)
        return plan
    if resume and given is None and not quiet:
        print(f"rendezvous-mc: {out} keeps no plan (a campaign of an earlier version): the "
              f"NLP is solved again and must give the same plan", flush=True)
    plan = given if given is not None else rdv.plan_mission(scenario, quiet=quiet)
    if not (resume and stored.exists()):  # kept before the cases run
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(folder / "summary.json", json.dumps(
            to_jsonable(plan.summary(scenario.problem)), indent=1) + "\n")
        rdv.write_plan(plan, stored)  # last: its presence means both are there
    return plan


def _started(out) -> str:
    """The command a campaign in ``out`` was started with (its checkpoints' manifest)."""
    import json

    from proxops.campaign.runner import CHECKPOINTS, MANIFEST

    try:
        doc = json.loads((out / CHECKPOINTS / MANIFEST).read_text(encoding="utf-8"))
        return str(doc.get("command") or "not recorded")
    except (OSError, ValueError):
        return "not recorded"


def _bench(args: argparse.Namespace) -> int:
    from proxops.bench.rendezvous import run
    from proxops.scenarios.rendezvous import PRESETS
    from proxops.validation import InputError

    if args.vehicle not in PRESETS:
        raise InputError("--vehicle", args.vehicle, f"must be one of {', '.join(PRESETS)}")
    check_output_file(args.output)
    over: dict = {}
    for item in args.overrides:
        table, key, value = _parse_set(item)
        over.setdefault(table, {})[key] = value
    if args.config is not None or over:  # validated before any work
        from proxops.scenarios.rendezvous import load_scenario

        load_scenario(args.config, args.vehicle, over or None)
    return print_bench(run(args.vehicle, plan_file=args.plan, config=args.config,
                           overrides=over or None), args.output)
