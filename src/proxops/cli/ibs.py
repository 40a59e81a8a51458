"""Commands of the Ion Beam Shepherd system (IBS paper).

``proxops run ibs-deorbit``, ``proxops sweep ibs-roa``, ``proxops design ibs-deorbit``,
``proxops bench beam|qp|mission``, ``proxops beam`` and ``proxops demo``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from proxops.cli.common import (
    add_output_options,
    add_scenario_options,
    campaign_folder,
    check_output_dir,
    check_output_file,
    check_scheduler,
    claim_folder,
    count,
    number,
    print_bench,
    status_line,
)
from proxops.sim.results import RunInterrupted, output_dir, to_jsonable
from proxops.validation import InputError

__all__ = ["register"]


IBS_PRESETS = ("zenit2", "quick", "zenit2-paper", "zenit2-detumble")


def register(verbs) -> None:
    p = verbs.add("run", "ibs-deorbit", "the IBS deorbit of a Zenit-2 stage (paper), closed loop")
    add_scenario_options(p, IBS_PRESETS, default="zenit2")
    p.add_argument("--days", type=number("--days", gt=0.0), default=None,
                   help="simulated-time limit [days]")
    p.add_argument("--seed", type=count("--seed", 0), default=None, help="random seed")
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the run in DIR (optionally with a new --days)")
    add_output_options(p, default_out="results/ibs-deorbit-<scenario>")
    p.set_defaults(func=_run)

    p = verbs.add("sweep", "ibs-roa", "region of attraction of the robust MPC (paper Fig. 16)")
    add_scenario_options(p, IBS_PRESETS, default="zenit2")
    p.add_argument("--points", type=count("--points"), default=12,
                   help="points per circle (default 12)")
    p.add_argument("--orbits", type=number("--orbits", gt=0.0), default=1.0,
                   help="simulated orbits per case (default 1)")
    add_output_options(p, campaign=True, default_out="results/ibs-roa")
    p.set_defaults(func=_sweep_roa)

    p = verbs.add("design", "ibs-deorbit", "synthesize the IBS controller and print its "
                  "disturbance set")
    add_scenario_options(p, IBS_PRESETS, default="zenit2")
    p.add_argument("--altitude", type=number("--altitude"), default=None,
                   help="tuning mean altitude [km] (default: initial_altitude_km)")
    p.add_argument("--mass", type=number("--mass", gt=0.0), default=None,
                   help="chaser mass at tuning [kg], in (0, m_c0] (default: m_c0)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--certificate", default=None, metavar="FILE",
                   help="also write the tuning's robustness certificate (JSON) to FILE")
    p.add_argument("--check", default=None, metavar="FILE",
                   help="re-verify a saved certificate.json (no synthesis) and exit")
    p.set_defaults(func=_design)

    p = verbs.add("bench", "beam", "beam force/torque kernels against a numpy baseline")
    p.add_argument("--repeats", type=count("--repeats"), default=None,
                   help="timed repetitions (default: the benchmark's, 300)")
    _bench_common(p)
    p.set_defaults(func=_bench_beam)
    p = verbs.add("bench", "qp", "the robust MPC's QP on DAQP, OSQP and Clarabel")
    p.add_argument("--n-states", type=count("--n-states"), default=10000, help="states sampled")
    p.add_argument("--seed", type=count("--seed", 0), default=0, help="random seed")
    _bench_common(p)
    p.set_defaults(func=_bench_qp)
    p = verbs.add("bench", "mission", "the IBS closed loop, compiled truth against SciPy")
    p.add_argument("--days", type=number("--days", gt=0.0), default=2.0,
                   help="simulated days timed")
    p.add_argument("--target-rate", type=number("--target-rate"), default=None,
                   metavar="DEG_S",
                   help="initial target tumbling rate [deg/s] (default: the paper's)")
    _bench_common(p)
    p.set_defaults(func=_bench_mission)

    p = verbs.command("beam", "ion-beam force and torque on the paper's Zenit-2 target")
    # beyond 1000 km the force is exactly 0 in double precision, and past ~1e154 m the kernel's
    # squared distances overflow (it then returned the full-impact force)
    p.add_argument("--position", nargs=3, type=number("--position", ge=-1e6, le=1e6),
                   required=True, metavar=("X", "Y", "Z"),
                   help="cylinder centre in CLVLH [m], each within +-1e6 (nominal: 0 -12 0)")
    p.add_argument("--dcm", nargs=9, type=number("--dcm"), required=True, metavar="R",
                   help="CLVLH-to-body DCM, row-major (v_body = R v_clvlh)")
    # the scenario file's bound on the beam grid (rays per evaluation)
    p.add_argument("--n-alpha", type=count("--n-alpha", 1, 5000), default=100)
    p.add_argument("--n-beta", type=count("--n-beta", 1, 5000), default=20)
    p.add_argument("--method", default="exact", choices=["exact", "raymarch", "accurate"])
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_beam)

    p = verbs.command("demo", "the beam-model demonstration")
    p.add_argument("--out", default="results/demo", help="results folder (default: "
                   "results/demo); refused if it already holds results, unless --overwrite")
    p.add_argument("--overwrite", action="store_true", help="replace the results in --out")
    p.set_defaults(func=_demo)
    _register_mc(verbs)


def _register_mc(verbs) -> None:
    """``sweep ibs-mc``: Monte Carlo of whole deorbits (issue 10)."""
    p = verbs.add("sweep", "ibs-mc", "Monte Carlo of whole IBS deorbits (resumable cases)")
    add_scenario_options(p, IBS_PRESETS, default="zenit2")
    p.add_argument("--runs", type=count("--runs"), default=20,
                   help="number of missions (default 20)")
    p.add_argument("--seed", type=count("--seed", 0), default=1,
                   help="base random seed (default 1)")
    p.add_argument("--days", type=number("--days", gt=0.0), default=None,
                   help="simulated-time limit per case [days]")
    p.add_argument("--com-scale", type=number("--com-scale", ge=0.0, le=1.9), default=1.0,
                   help="scale of the sampled target COM offset (1: the paper's ~2-m bound, "
                        "0: none; default 1)")
    add_output_options(p, campaign=True, default_out="results/ibs-mc-<scenario>",
                       resume_help="continue the campaign in DIR (instead of --out): finished "
                       "cases are read back, unfinished ones continue from their mission "
                       "checkpoints; give the options it was started with")
    p.set_defaults(func=_sweep_mc)


def _sweep_mc(args: argparse.Namespace) -> int:
    from proxops.campaign.runner import CHECKPOINTS, MANIFEST
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.montecarlo import run_mc_sweep

    scenario = load_scenario(args.config, args.preset)
    check_scheduler(args.scheduler)
    resume = False
    legacy = (args.resume is not None and not args.out and not args.overwrite
              and (Path(args.resume) / "cases").is_dir()
              and not (Path(args.resume) / CHECKPOINTS / MANIFEST).exists())
    if legacy:  # a campaign of an earlier version (no checkpoints/): its case folders resume
        from proxops.sim.lock import acquire

        out = check_output_dir(args.resume, "--resume")
        acquire(out, "--resume")  # one writer, as campaign_folder: before any work
    else:
        out, resume = campaign_folder(args, f"results/ibs-mc-{scenario.name}")
    # the cases name their folders cases/case-NNNN: absolute, so that Dask workers (in their
    # own folders) write them there and a resume from another folder has the same cases
    out = out.absolute()
    _, dist = run_mc_sweep(scenario, out, runs=args.runs, seed=args.seed,
                           max_days=args.days, workers=args.workers,
                           scheduler=args.scheduler, progress=not args.quiet,
                           com_scale=args.com_scale, resume=resume)
    print(json.dumps(dist, indent=1))
    print(f"results: {out}")
    return 0 if dist["failed"] == 0 and dist["constraint_violations_total"] == 0 else 1


def _bench_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.add_argument("--quiet", action="store_true", help="no progress notes on stderr")


def _bench_beam(args: argparse.Namespace) -> int:
    from proxops.bench.beam import run

    check_output_file(args.output)
    note = status_line("bench beam")
    note("timing the kernels and the numpy baseline (~10-30 s)")
    kw = {"repeats": args.repeats} if args.repeats is not None else {}
    return print_bench(run(**kw, note=None if args.quiet else note), args.output)


def _bench_qp(args: argparse.Namespace) -> int:
    from proxops.bench.qp import run

    check_output_file(args.output)
    note = status_line("bench qp")
    note(f"synthesizing the controller, then {args.n_states} solves on DAQP and subsets on "
         "OSQP, Clarabel and cvxpy (~30 s)")
    return print_bench(run(n_states=args.n_states, seed=args.seed,
                           note=None if args.quiet else note), args.output)


def _bench_mission(args: argparse.Namespace) -> int:
    from proxops.bench.mission import run

    check_output_file(args.output)
    note = status_line("bench mission")
    note(f"{args.days:g} simulated days on the compiled truth, then the SciPy baseline")
    return print_bench(run(days=args.days, target_rate_deg_s=args.target_rate,
                           note=None if args.quiet else note), args.output)


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.run import resume_mission, run_mission

    if args.resume:
        unused = [f"--{k}" for k in ("config", "preset", "seed", "out")
                  if getattr(args, k) is not None] + (["--overwrite"] if args.overwrite else [])
        if unused:
            raise InputError(unused[0], getattr(args, unused[0][2:]), "is not used with --resume "
                             "(the run continues with the configuration in its folder; only "
                             "--days may change)")
        if Path(args.resume).is_dir():  # one writer: a second resume of it is refused
            from proxops.sim.lock import acquire

            acquire(args.resume, "--resume")
        folder, summary = resume_mission(args.resume, quiet=args.quiet, max_days=args.days)
    else:
        sim: dict[str, object] = {}
        if args.days is not None:
            sim["max_days"] = float(args.days)
        if args.seed is not None:
            sim["seed"] = int(args.seed)
        scenario = load_scenario(args.config, args.preset, {"simulation": sim} if sim else None)
        # the lock and the run-folder rule, before any work (one writer per folder)
        out = claim_folder(args.out or f"results/ibs-deorbit-{scenario.name}",
                           overwrite=args.overwrite, resume=True)
        folder, summary = run_mission(scenario, out, quiet=args.quiet, overwrite=args.overwrite)
    _print_summary(summary)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    if summary["status"] == "interrupted":
        raise RunInterrupted(folder.path, f"proxops run ibs-deorbit --resume {folder.path}")
    if summary["status"] == "failed":
        print(f"the run failed; details in {folder.path / 'error.txt'}; what was computed is "
              f"kept: continue with `proxops run ibs-deorbit --resume {folder.path}`")
    return 0 if summary["status"] in ("deorbited", "time-limit") else 1


def _print_summary(summary: dict) -> None:
    fuel = summary["fuel_kg"]
    days = summary["deorbit_days"]
    print(f"status: {summary['status']}"
          + (f" ({summary['error']})" if summary.get("error") else ""))
    print(f"simulated {summary['simulated_days']:.2f} days, final mean altitude "
          f"{summary['final_altitude_km']:.1f} km"
          + (f", deorbited in {days:.2f} days" if days is not None else ""))
    print(f"fuel {fuel['total']:.4g} kg (ion {fuel['ion']:.4g}, radial CGT "
          f"{fuel['cg_radial']:.4g}, out-of-plane CGT {fuel['cg_out_of_plane']:.4g}); "
          f"control instants {summary['control_instants']}, outside X "
          f"{summary['control_instants_outside_X']}, QP fallbacks {summary['qp_fallbacks']}; "
          f"wall {summary['wall_s']:.1f} s")


def _sweep_roa(args: argparse.Namespace) -> int:
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.sweep import run_roa_sweep

    scenario = load_scenario(args.config, args.preset)
    check_scheduler(args.scheduler)  # before the folder is claimed (or emptied)
    out, resume = campaign_folder(args, "results/ibs-roa")  # --overwrite empties it
    records, fig = run_roa_sweep(scenario, out, n_points=args.points, orbits=args.orbits,
                                 workers=args.workers, scheduler=args.scheduler,
                                 progress=not args.quiet, resume=resume)
    ok = [r for r in records if r["error"] is None]
    conv = sum(r["result"]["converged"] for r in ok)
    feas = sum(r["result"]["converged"] and r["result"]["feasible_from_start"] for r in ok)
    print(f"{len(records)} cases: {conv} converged ({feas} with every QP feasible), "
          f"{len(records) - len(ok)} failed")
    print(f"figure: {fig}")
    from proxops.cli.study_reports import print_study_report

    print_study_report("ibs-roa", out, summary={
        "cases": len(records), "converged": conv, "converged_every_qp_feasible": feas,
        "failed": len(records) - len(ok), "points": args.points, "orbits": args.orbits})
    return 0 if len(ok) == len(records) else 1


def _check_certificate(path: str) -> int:
    from proxops.scenarios.ibs_deorbit.certificate import check_certificate

    ok, lines = check_certificate(path)
    print("\n".join(lines))
    print("certificate verified" if ok else "certificate FAILED")
    return 0 if ok else 1


def _design(args: argparse.Namespace) -> int:
    if args.check:
        return _check_certificate(args.check)
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.controller import tune
    from proxops.scenarios.ibs_deorbit.disturbances import (
        disturbance_table,
        format_disturbance_table,
    )

    check_output_file(args.certificate, "--certificate")
    p = load_scenario(args.config, args.preset).parameters
    # the same rule as the scenario file's tuning altitudes (the atmosphere model's range)
    altitude = (p.initial_altitude_km if args.altitude is None
                else p.check_altitude_km("--altitude", args.altitude))
    m_c = p.m_c0 if args.mass is None else args.mass
    if m_c > p.m_c0:  # the chaser only loses mass (propellant) after launch
        raise InputError("--mass", args.mass, f"must be <= parameters.m_c0 = {p.m_c0:g} kg, the "
                         "chaser's initial mass (set m_c0 in a scenario file for a heavier one)")
    tuning = tune(p, altitude, m_c)
    d = tuning.mpc.design
    out = {
        "altitude_km": altitude, "chaser_mass_kg": m_c,
        "mean_motion_rad_s": tuning.design.model.n / p.time_unit,
        "beam_gradient_c_s2": tuning.design.gradient.c,
        "W_half_widths_m_m_per_min": tuning.disturbances.W.radius.tolist(),
        "n_theta": d.n_theta, "omega_a_rows": int(d.omega_a.A.shape[0]),
        "qp_variables": int(tuning.mpc.qp.n_z), "no_fire_on_time_s": tuning.no_fire_s,
        "synthesis_s": tuning.synthesis_s,
    }
    table = disturbance_table(tuning.disturbances)
    if args.certificate:
        from proxops.scenarios.ibs_deorbit.certificate import (
            build_certificate,
            write_certificate,
        )

        write_certificate(args.certificate, [build_certificate(tuning)])
        out["certificate"] = str(args.certificate)
    if args.json:
        out["disturbance_table"] = [
            {"source": r[0], "dr_max_m": r[1], "dv_max_m_s": r[2], "paper_dr_m": r[3],
             "paper_dv_m_s": r[4]} for r in table]
        out = to_jsonable(out)
        print(json.dumps(out, indent=2))
        return 0
    print(format_disturbance_table(table))
    print()
    for k, v in out.items():
        print(f"{k:28s} {v}")
    return 0


def _beam(args: argparse.Namespace) -> int:
    from proxops.ibs import beam_force_torque

    R = np.asarray(args.dcm, dtype=float).reshape(3, 3)
    force, torque = beam_force_torque(np.asarray(args.position, dtype=float), R,
                                      n_alpha=args.n_alpha, n_beta=args.n_beta,
                                      method=args.method)
    out = {"force_clvlh": [float(x) for x in force], "torque_body": [float(x) for x in torque]}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"force  (CLVLH) [N]  : {out['force_clvlh']}")
        print(f"torque (body) [N m] : {out['torque_body']}")
    return 0


def _demo(args: argparse.Namespace) -> int:
    from proxops.scenarios.beam_demo import run_beam_demo

    claim_folder(args.out, overwrite=args.overwrite)  # the lock and the run-folder rule
    with output_dir(args.out, overwrite=args.overwrite) as out:
        path = run_beam_demo(out)
    print(f"demo written to {path}")
    return 0
