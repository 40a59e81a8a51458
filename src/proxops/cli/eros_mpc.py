"""Commands of the Eros learning-based MPC system (thesis ch. 6, control half).

``proxops run eros``, ``proxops sweep eros-inclination|eros-insertion`` (Tables 6.4-6.8),
``proxops sweep eros-constellation`` (Tables 6.14-6.16) and ``proxops bench eros-mpc``.
"""

from __future__ import annotations

import argparse

from proxops.cli.common import (
    add_output_options,
    campaign_folder,
    check_output_file,
    check_scheduler,
    claim_folder,
    count,
    number,
    print_bench,
    print_summary,
)

__all__ = ["register"]


def register(verbs) -> None:
    p = verbs.add("run", "eros", "Eros station keeping, orbit + attitude LTV MPC (thesis ch. 6)")
    # flags default to None ("not given") so that they override a --config file's [run]
    p.add_argument("--config", default=None,
                   help="scenario TOML: [run], [mpc], [filters] tables (see "
                   "proxops.scenarios.eros.scenario_file); flags given override it; "
                   "examples/eros_thesis_navigation_mpc.toml is the thesis's orbit UKF "
                   "(with --navigation ukf)")
    # a flag of an ErosRunConfig field is only parsed as a number here: its bounds are the
    # field's one rule (proxops.scenarios.eros.config), reported under the flag by cli.main
    p.add_argument("--inclination", type=number("--inclination"),
                   default=None, help="i0 [deg] in [0, 180) (default 90)")
    p.add_argument("--a0-km", type=number("--a0-km"), default=None,
                   help="initial radius [km] in [20, 200] (34)")
    p.add_argument("--controller", default=None, choices=("learning", "keplerian"),
                   help="learning (default) | keplerian")
    p.add_argument("--out-of-plane", default=None, choices=("nullified", "free"),
                   help="nullified (default) | free")
    p.add_argument("--days", type=number("--days"), default=None,
                   help="simulated days in [0.001, 60] (14)")
    p.add_argument("--satellites", type=int, default=None, choices=(1, 3, 6, 9),
                   help="1 | 3 | 6 | 9 (constellations of notes 4.9; need --navigation ukf)")
    p.add_argument("--navigation", default=None, choices=("perfect", "ukf"),
                   help="perfect (default) | ukf (the thesis's two UKFs; the orbit UKF of "
                   "degree 6 with the 0.1 1/s thrust lag and RK4 by default, the thesis's "
                   "degree 4 / no lag / Euler with --config "
                   "examples/eros_thesis_navigation_mpc.toml)")
    p.add_argument("--torque-unit", type=number("--torque-unit"), default=None,
                   help="attitude QP torque unit [N m] (notes P21; default 1 = SI)")
    p.add_argument("--solver", default=None, choices=("daqp", "osqp"),
                   help="daqp (default) | osqp")
    p.add_argument("--seed", type=count("--seed", 0), default=None, help="random seed (0)")
    p.add_argument("--attitude-frame", default=None, choices=("estimate", "reference"),
                   help="orbital frame of the attitude MPC's state: the orbit filter's or the "
                   "orbit guidance's reference (default: ErosRunConfig's)")
    p.add_argument("--attitude-mpc-lag", default=None, choices=("on", "off"),
                   help="model the 0.1 1/s torque transient in the attitude MPC (default: "
                   "ErosRunConfig's)")
    p.add_argument("--attitude-filter-lag", default=None, choices=("on", "off"),
                   help="give the attitude UKF the commanded torque through the same "
                   "transient (default: ErosRunConfig's)")
    p.add_argument("--orbit-filter-degree", type=count("--orbit-filter-degree", 2, 15),
                   default=None,
                   help="degree n of the orbit UKF's estimated field with --navigation ukf "
                   "(default 6: 51 states; 4: the thesis's 27 states), which the learning "
                   "guidance and orbit MPC then use; docs/RESULTS.md, issue 13")
    add_output_options(p, default_out="results/eros-<controller>-i<deg>-a<km>-<out-of-plane>")
    p.set_defaults(func=_run)

    for study, text in (("eros-inclination", "thesis Tables 6.4-6.7: 5 inclinations x "
                         "learning / keplerian / u_n free"),
                        ("eros-insertion", "thesis Table 6.8: a0 in 33..35 km x 5 "
                         "inclinations x learning / keplerian"),
                        ("eros-constellation", "thesis Tables 6.14-6.16: single satellites "
                         "at 5 inclinations beside 3, 6, 9 satellites (UKF navigation)")):
        p = verbs.add("sweep", study, text)
        p.add_argument("--config", default=None,
                       help="scenario TOML whose [mpc], [filters] and non-study [run] settings "
                       "(seed, torque_unit, solver, attitude_*, orbit_*) every run uses; with "
                       "--navigation ukf the orbit UKF is degree 6 + lag 0.1 + RK4 unless it "
                       "says otherwise (examples/eros_thesis_navigation_mpc.toml: the "
                       "thesis's)")
        p.add_argument("--days", type=number("--days"), default=14.0,
                       help="simulated days per run in [0.001, 60] (14)")
        p.add_argument("--inclinations", default=None,
                       help="comma-separated subset of 30,60,90,120,150 [deg]")
        p.add_argument("--navigation", default="ukf" if study == "eros-constellation"
                       else "perfect", choices=("perfect", "ukf"), help="perfect | ukf")
        if study == "eros-constellation":
            p.add_argument("--satellites", default="3,6,9",
                           help="comma-separated subset of 3,6,9")
        else:
            if study == "eros-insertion":
                p.add_argument("--a0-km", default=None, dest="a0_km",
                               help="comma-separated subset of 33,33.5,34,34.5,35 [km] "
                               "(default all)")
            p.add_argument("--variants", default=None,
                           help="comma-separated subset of the study's variants (default all: "
                           + ", ".join(("learning", "keplerian", "free")
                                       if study == "eros-inclination"
                                       else ("learning", "keplerian")) + ")")
        add_output_options(p, campaign=True, default_out=f"results/{study}")
        p.set_defaults(func=_sweep, study=study)

    p = verbs.add("bench", "eros-mpc", "orbit and attitude MPC steps vs the cvxpy baseline")
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--steps", type=count("--steps"), default=30, help="MPC steps timed (30)")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.set_defaults(func=_bench)


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.eros.mission import SUMMARY_UNITS, run_eros
    from proxops.scenarios.eros.scenario_file import load_eros_run

    name, cfg = load_eros_run(args.config, inclination_deg=args.inclination,
                              a0_km=args.a0_km, controller=args.controller,
                              out_of_plane=args.out_of_plane, days=args.days,
                              satellites=args.satellites, navigation=args.navigation,
                              torque_unit=args.torque_unit, solver=args.solver,
                              seed=args.seed, orbit_filter_degree=args.orbit_filter_degree,
                              **_attitude_options(args))
    # the lock and the run-folder rule, before any work (one writer per folder)
    out = claim_folder(args.out or (f"results/eros-{name}" if name else
                                        f"results/eros-{cfg.controller}-i"
                                        f"{cfg.inclination_deg:g}-a{cfg.a0_km:g}-"
                                        f"{cfg.out_of_plane}"), overwrite=args.overwrite)
    folder, summary = run_eros(cfg, out, quiet=args.quiet)
    keys = ("fuel_kg", "dR_mean_m", "dR_max_m", "torque_mean_mNm", "attitude_error_mean_deg",
            "attitude_error_max_deg", "orbit_qp_failures", "attitude_qp_failures", "wall_s",
            "error")
    print_summary(summary, keys, 26, SUMMARY_UNITS)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0 if summary.get("error") is None else 1


def _sweep(args: argparse.Namespace) -> int:
    from proxops.scenarios.eros.sweep import INCLINATIONS, run_eros_sweep

    incs = INCLINATIONS
    if args.inclinations:
        try:
            incs = tuple(float(v) for v in args.inclinations.split(","))
        except ValueError:
            from proxops.validation import InputError

            raise InputError("--inclinations", args.inclinations,
                             "must be comma-separated numbers") from None
    sats = (3, 6, 9)
    if getattr(args, "satellites", None):
        try:
            sats = tuple(int(v) for v in args.satellites.split(","))
        except ValueError:
            from proxops.validation import InputError

            raise InputError("--satellites", args.satellites,
                             "must be comma-separated integers") from None
    variants = None
    if getattr(args, "variants", None):
        variants = tuple(v.strip() for v in args.variants.split(",") if v.strip())
        from proxops.scenarios.eros.sweep import STUDIES
        from proxops.validation import InputError

        bad = [v for v in variants if v not in STUDIES[args.study]["variants"]]
        if bad or not variants:  # before the output folder is claimed
            raise InputError("--variants", args.variants, "must be a comma-separated subset of "
                             + ", ".join(STUDIES[args.study]["variants"]))
    radii = None
    if getattr(args, "a0_km", None):
        from proxops.scenarios.eros.sweep import STUDIES
        from proxops.validation import InputError

        try:
            radii = tuple(float(v) for v in args.a0_km.split(",") if v.strip())
        except ValueError:
            raise InputError("--a0-km", args.a0_km,
                             "must be comma-separated numbers [km]") from None
        allowed = STUDIES[args.study]["a0"]
        if not radii or any(a not in allowed for a in radii):  # before the folder is claimed
            raise InputError("--a0-km", args.a0_km, "must be a comma-separated subset of "
                             + ",".join(f"{a:g}" for a in allowed))
    from proxops.scenarios.eros.mission_config import require_run_days
    from proxops.scenarios.eros.scenario_file import load_eros_sweep_base
    from proxops.scenarios.eros.sweep import shared_settings

    base = load_eros_sweep_base(args.config)
    # the runs' rules before the output folder is claimed
    require_run_days("days", args.days)
    shared_settings(base, args.navigation)
    check_scheduler(args.scheduler)  # before the folder is claimed (or emptied)
    out, resume = campaign_folder(args, f"results/{args.study}")
    # the cases name their run folders runs/<case>: absolute, so that Dask workers (in their
    # own folders) write them there and a resume from another folder has the same cases
    out = out.absolute()
    records, _ = run_eros_sweep(args.study, out, days=args.days, workers=args.workers,
                                scheduler=args.scheduler, inclinations=incs,
                                progress=not args.quiet, navigation=args.navigation,
                                satellites=sats, variants=variants, a0_km=radii, base=base,
                                resume=resume)
    failed = sum(r["error"] is not None for r in records)
    print(f"{len(records)} runs, {failed} failed; study_summary.json in {out}")
    from proxops.cli.study_reports import print_study_report

    print_study_report(args.study, out)
    return 0 if failed == 0 else 1


def _attitude_options(args: argparse.Namespace) -> dict:
    """ErosRunConfig fields of --attitude-frame / --attitude-*-lag (only those given)."""
    out = {}
    if args.attitude_frame is not None:
        out["attitude_frame"] = args.attitude_frame
    if args.attitude_mpc_lag is not None:
        out["attitude_mpc_lag"] = args.attitude_mpc_lag == "on"
    if args.attitude_filter_lag is not None:
        out["attitude_filter_lag"] = args.attitude_filter_lag == "on"
    return out


def _bench(args: argparse.Namespace) -> int:
    from proxops.bench.eros_mpc import run

    check_output_file(args.output)
    return print_bench(run(steps=args.steps), args.output)
