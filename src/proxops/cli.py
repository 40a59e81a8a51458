"""The ``proxops`` command line.

``proxops beam``   force and torque of the ion beam on the Zenit-2 target
``proxops bench``  benchmarks that time a baseline in the same run and print JSON
``proxops run``    run a scenario in closed loop (``ibs-deorbit``, ``hovering``)
``proxops sweep``  parallel sweeps (``ibs-roa``, ``hovering-*``)
``proxops design`` synthesize the IBS controller and print its disturbance set
``proxops demo``   the ion-beam model demonstration
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from proxops.validation import InputError

__all__ = ["main"]


def _cmd_beam(args: argparse.Namespace) -> int:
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


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.target == "beam":
        from proxops.bench.beam import run

        result = run(repeats=args.repeats) if args.repeats else run()
    elif args.target == "mission":
        from proxops.bench.mission import run

        result = run(days=args.days, target_rate_deg_s=args.target_rate)
    elif args.target == "hovering":
        from proxops.bench.hovering import run

        result = run()
    elif args.target == "qp":
        from proxops.bench.qp import run

        result = run(n_states=args.n_states, seed=args.seed)
    else:  # argparse restricts the choices
        raise AssertionError(args.target)
    text = json.dumps(result, indent=2)
    if args.output:
        with open(args.output, "w") as fh:
            fh.write(text + "\n")
    print(text)
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    if args.scenario == "hovering":
        return _run_hovering(args)
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.run import resume_mission, run_mission

    if args.controller is not None or args.e0 is not None:
        raise InputError("--controller/--e0", (args.controller, args.e0),
                         "apply to the hovering scenario only")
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


def _run_hovering(args: argparse.Namespace) -> int:
    from proxops.scenarios.hovering import load_scenario, run_hovering

    if args.resume:
        raise InputError("--resume", args.resume, "is supported by ibs-deorbit only (hovering "
                         "runs take about a minute)")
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


def _cmd_sweep(args: argparse.Namespace) -> int:
    if args.study.startswith("hovering"):
        from proxops.scenarios.hovering import load_scenario as load_hover
        from proxops.scenarios.hovering import run_hovering_sweep

        scenario = load_hover(args.config, args.preset)
        out = args.out or f"results/{args.study}"
        records, _ = run_hovering_sweep(args.study, scenario, out, workers=args.workers,
                                           scheduler=args.scheduler, cases=args.cases,
                                           progress=not args.quiet)
        failed = sum(r["error"] is not None for r in records)
        print(f"{len(records)} cases, {failed} failed; figures in {out}")
        return 0 if failed == 0 else 1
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


def _cmd_design(args: argparse.Namespace) -> int:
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
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(format_disturbance_table(disturbance_table(tuning.disturbances)))
    print()
    for k, v in out.items():
        print(f"{k:28s} {v}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from proxops.scenarios.beam_demo import run_beam_demo

    path = run_beam_demo(args.out)
    print(f"demo written to {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="proxops", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("beam", help="ion-beam force and torque on the paper's Zenit-2 target")
    p.add_argument("--position", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="cylinder centre in CLVLH [m] (nominal: 0 -12 0)")
    p.add_argument("--dcm", nargs=9, type=float, required=True, metavar="R",
                   help="CLVLH-to-body DCM, row-major (v_body = R v_clvlh)")
    p.add_argument("--n-alpha", type=int, default=100)
    p.add_argument("--n-beta", type=int, default=20)
    p.add_argument("--method", default="exact", choices=["exact", "raymarch", "accurate"])
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_beam)

    p = sub.add_parser("bench", help="benchmarks (JSON, with a baseline timed in the same run)")
    p.add_argument("target", choices=["beam", "qp", "mission", "hovering"])
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--repeats", type=int, default=0, help="timing repeats (0: default)")
    p.add_argument("--n-states", type=int, default=10000, help="qp: states sampled")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--days", type=float, default=2.0, help="mission: simulated days timed")
    p.add_argument("--target-rate", type=float, default=None, metavar="DEG_S",
                   help="mission: initial target tumbling rate [deg/s] (default: the paper's)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("run", help="run a scenario (closed loop) into a results folder")
    p.add_argument("scenario", choices=["ibs-deorbit", "hovering"])
    p.add_argument("--config", default=None, help="scenario TOML file (on top of the preset)")
    p.add_argument("--preset", default=None,
                   help="ibs-deorbit: zenit2 (default), quick, zenit2-detumble; "
                        "hovering: thesis (default), quick")
    p.add_argument("--controller", default=None,
                   help="hovering: event | event-reactive | global | global-30")
    p.add_argument("--e0", type=float, default=None, help="hovering: leader eccentricity")
    p.add_argument("--days", type=float, default=None, help="simulated-time limit [days]")
    p.add_argument("--out", default=None, help="results folder")
    p.add_argument("--seed", type=int, default=None, help="random seed")
    p.add_argument("--resume", default=None, metavar="DIR", help="continue the run in DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("sweep", help="parallel sweeps (local processes or a Dask cluster)")
    p.add_argument("study", choices=["ibs-roa", "hovering-eccentricity", "hovering-min-impulse",
                                     "hovering-saturation"])
    p.add_argument("--config", default=None, help="scenario TOML file")
    p.add_argument("--preset", default=None, help="scenario preset (default zenit2)")
    p.add_argument("--points", type=int, default=12, help="ibs-roa: points per circle")
    p.add_argument("--cases", type=int, default=None, help="hovering: cases (default 50)")
    p.add_argument("--orbits", type=float, default=1.0, help="simulated orbits per case")
    p.add_argument("--workers", type=int, default=None, help="local worker processes")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--out", default=None, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("design", help="synthesize a controller and print its disturbance set")
    p.add_argument("scenario", choices=["ibs-deorbit"])
    p.add_argument("--config", default=None, help="scenario TOML file")
    p.add_argument("--preset", default=None, help="scenario preset (default zenit2)")
    p.add_argument("--altitude", type=float, default=None, help="tuning mean altitude [km]")
    p.add_argument("--mass", type=float, default=None, help="chaser mass at tuning [kg]")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_design)

    p = sub.add_parser("demo", help="the beam-model demonstration")
    p.add_argument("--out", default="results/demo", help="results folder")
    p.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"proxops: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("proxops: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
