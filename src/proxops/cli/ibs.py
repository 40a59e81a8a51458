"""Commands of the Ion Beam Shepherd system (IBS paper).

``proxops run ibs-deorbit``, ``proxops sweep ibs-roa``, ``proxops design ibs-deorbit``,
``proxops bench beam|qp|mission``, ``proxops beam`` and ``proxops demo``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from proxops.cli.common import add_output_options, add_scenario_options, print_bench

__all__ = ["register"]


def register(verbs) -> None:
    p = verbs.add("run", "ibs-deorbit", "the IBS deorbit of a Zenit-2 stage (paper), closed loop")
    add_scenario_options(p, presets="zenit2 (default), quick, zenit2-paper, zenit2-detumble")
    p.add_argument("--days", type=float, default=None, help="simulated-time limit [days]")
    p.add_argument("--seed", type=int, default=None, help="random seed")
    p.add_argument("--resume", default=None, metavar="DIR", help="continue the run in DIR")
    add_output_options(p)
    p.set_defaults(func=_run)

    p = verbs.add("sweep", "ibs-roa", "region of attraction of the robust MPC (paper Fig. 16)")
    add_scenario_options(p, presets="zenit2 (default), quick, zenit2-paper, zenit2-detumble")
    p.add_argument("--points", type=int, default=12, help="points per circle")
    p.add_argument("--orbits", type=float, default=1.0, help="simulated orbits per case")
    add_output_options(p, campaign=True)
    p.set_defaults(func=_sweep_roa)

    p = verbs.add("design", "ibs-deorbit", "synthesize the IBS controller and print its "
                  "disturbance set")
    add_scenario_options(p, presets="zenit2 (default), quick, zenit2-paper, zenit2-detumble")
    p.add_argument("--altitude", type=float, default=None, help="tuning mean altitude [km]")
    p.add_argument("--mass", type=float, default=None, help="chaser mass at tuning [kg]")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--certificate", default=None, metavar="FILE",
                   help="also write the tuning's robustness certificate (JSON) to FILE")
    p.add_argument("--check", default=None, metavar="FILE",
                   help="re-verify a saved certificate.json (no synthesis) and exit")
    p.set_defaults(func=_design)

    p = verbs.add("bench", "beam", "beam force/torque kernels against a numpy baseline")
    p.add_argument("--repeats", type=int, default=0, help="timing repeats (0: default)")
    _bench_common(p)
    p.set_defaults(func=_bench_beam)
    p = verbs.add("bench", "qp", "the robust MPC's QP on DAQP, OSQP and Clarabel")
    p.add_argument("--n-states", type=int, default=10000, help="states sampled")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    _bench_common(p)
    p.set_defaults(func=_bench_qp)
    p = verbs.add("bench", "mission", "the IBS closed loop, compiled truth against SciPy")
    p.add_argument("--days", type=float, default=2.0, help="simulated days timed")
    p.add_argument("--target-rate", type=float, default=None, metavar="DEG_S",
                   help="initial target tumbling rate [deg/s] (default: the paper's)")
    _bench_common(p)
    p.set_defaults(func=_bench_mission)

    p = verbs.command("beam", "ion-beam force and torque on the paper's Zenit-2 target")
    p.add_argument("--position", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="cylinder centre in CLVLH [m] (nominal: 0 -12 0)")
    p.add_argument("--dcm", nargs=9, type=float, required=True, metavar="R",
                   help="CLVLH-to-body DCM, row-major (v_body = R v_clvlh)")
    p.add_argument("--n-alpha", type=int, default=100)
    p.add_argument("--n-beta", type=int, default=20)
    p.add_argument("--method", default="exact", choices=["exact", "raymarch", "accurate"])
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_beam)

    p = verbs.command("demo", "the beam-model demonstration")
    p.add_argument("--out", default="results/demo", help="results folder")
    p.set_defaults(func=_demo)
    _register_mc(verbs)


def _register_mc(verbs) -> None:
    """``sweep ibs-mc``: Monte Carlo of whole deorbits (issue 10)."""
    p = verbs.add("sweep", "ibs-mc", "Monte Carlo of whole IBS deorbits (resumable cases)")
    add_scenario_options(p, presets="zenit2 (default), quick, zenit2-paper, zenit2-detumble")
    p.add_argument("--runs", type=int, default=20, help="number of missions")
    p.add_argument("--seed", type=int, default=1, help="base random seed")
    p.add_argument("--days", type=float, default=None, help="simulated-time limit per case")
    add_output_options(p, campaign=True)
    p.set_defaults(func=_sweep_mc)


def _sweep_mc(args: argparse.Namespace) -> int:
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.montecarlo import run_mc_sweep
    from proxops.validation import InputError

    if isinstance(args.runs, bool) or args.runs < 1:
        raise InputError("runs", args.runs, "must be an integer >= 1")
    if args.days is not None and not args.days > 0:
        raise InputError("days", args.days, "must be > 0")
    scenario = load_scenario(args.config, args.preset)
    out = args.out or f"results/ibs-mc-{scenario.name}"
    _, dist = run_mc_sweep(scenario, out, runs=args.runs, seed=args.seed,
                           max_days=args.days, workers=args.workers,
                           scheduler=args.scheduler, progress=not args.quiet)
    print(json.dumps(dist, indent=1))
    print(f"results: {out}")
    return 0 if dist["failed"] == 0 and dist["constraint_violations_total"] == 0 else 1


def _bench_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")


def _bench_beam(args: argparse.Namespace) -> int:
    from proxops.bench.beam import run

    return print_bench(run(repeats=args.repeats) if args.repeats else run(), args.output)


def _bench_qp(args: argparse.Namespace) -> int:
    from proxops.bench.qp import run

    return print_bench(run(n_states=args.n_states, seed=args.seed), args.output)


def _bench_mission(args: argparse.Namespace) -> int:
    from proxops.bench.mission import run

    return print_bench(run(days=args.days, target_rate_deg_s=args.target_rate), args.output)


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.run import resume_mission, run_mission

    if args.resume:
        folder, summary = resume_mission(args.resume, quiet=args.quiet, max_days=args.days)
    else:
        sim: dict[str, object] = {}
        if args.days is not None:
            sim["max_days"] = float(args.days)
        if args.seed is not None:
            sim["seed"] = int(args.seed)
        scenario = load_scenario(args.config, args.preset, {"simulation": sim} if sim else None)
        out = args.out or f"results/ibs-deorbit-{scenario.name}"
        folder, summary = run_mission(scenario, out, quiet=args.quiet)
    _print_summary(summary)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0 if summary["status"] in ("deorbited", "time-limit") else 1


def _print_summary(summary: dict) -> None:
    fuel = summary["fuel_kg"]
    days = summary["deorbit_days"]
    print(f"status: {summary['status']}"
          + (f" ({summary['error']})" if summary.get("error") else ""))
    print(f"simulated {summary['simulated_days']:.2f} days, mean altitude "
          f"{summary['final_altitude_km']:.1f} km"
          + (f", deorbited in {days:.2f} days" if days is not None else ""))
    print(f"fuel {fuel['total']:.3f} kg (ion {fuel['ion']:.3f}, radial CGT "
          f"{fuel['cg_radial']:.3f}, out-of-plane CGT {fuel['cg_out_of_plane']:.3f}); "
          f"control instants {summary['control_instants']}, outside X "
          f"{summary['control_instants_outside_X']}, QP fallbacks {summary['qp_fallbacks']}; "
          f"wall {summary['wall_s']:.1f} s")


def _sweep_roa(args: argparse.Namespace) -> int:
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.sweep import run_roa_sweep

    scenario = load_scenario(args.config, args.preset)
    out = args.out or "results/ibs-roa"
    records, fig = run_roa_sweep(scenario, out, n_points=args.points, orbits=args.orbits,
                                 workers=args.workers, scheduler=args.scheduler,
                                 progress=not args.quiet)
    ok = [r for r in records if r["result"] is not None]
    conv = sum(r["result"]["converged"] for r in ok)
    feas = sum(r["result"]["converged"] and r["result"]["feasible_from_start"] for r in ok)
    print(f"{len(records)} cases: {conv} converged ({feas} with every QP feasible), "
          f"{len(records) - len(ok)} failed")
    print(f"figure: {fig}")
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

    p = load_scenario(args.config, args.preset).parameters
    altitude = p.initial_altitude_km if args.altitude is None else args.altitude
    m_c = p.m_c0 if args.mass is None else args.mass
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
    if args.certificate:
        from proxops.scenarios.ibs_deorbit.certificate import (
            build_certificate,
            write_certificate,
        )

        write_certificate(args.certificate, [build_certificate(tuning)])
        out["certificate"] = str(args.certificate)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(format_disturbance_table(disturbance_table(tuning.disturbances)))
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

    path = run_beam_demo(args.out)
    print(f"demo written to {path}")
    return 0
