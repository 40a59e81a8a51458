"""Commands of the Eros navigation system (thesis ch. 6, navigation half).

``proxops run eros-navigation [--inclination DEG] [--days D] [--seed S] [--out DIR]`` and
``proxops bench eros``.
"""

from __future__ import annotations

import argparse

from proxops.cli.common import (
    add_output_options,
    check_output_file,
    claim_folder,
    count,
    number,
    print_bench,
    print_summary,
)

__all__ = ["register"]


def register(verbs) -> None:
    p = verbs.add("run", "eros-navigation",
                  "Eros truth + sensors + orbit/attitude UKFs (thesis ch. 6, Tables 6.9-6.12); "
                  "the orbit UKF's default is degree 6 + thrust lag 0.1 + RK4, the thesis's "
                  "(degree 4, no lag, Euler) is --config examples/eros_thesis_navigation.toml")
    # flags default to None ("not given") so that they override a --config file
    p.add_argument("--config", default=None,
                   help="scenario TOML: [navigation], [filters] tables (see "
                   "proxops.scenarios.eros.scenario_file); flags given override it; "
                   "examples/eros_thesis_navigation.toml is the thesis's orbit filter")
    # a flag of a NavigationConfig field is only parsed as a number here: its bounds are the
    # field's one rule (proxops.scenarios.eros.config), reported under the flag by cli.main
    p.add_argument("--inclination", type=number("--inclination"), default=None,
                   help="initial inclination i0 [deg] in [0, 180) (default 90; thesis: 30, 60, "
                   "90, 120, 150)")
    p.add_argument("--days", type=number("--days"), default=None,
                   help="simulated days (thesis 14)")
    p.add_argument("--radius", type=number("--radius"), default=None,
                   help="orbit radius [m] (thesis 34 km; 20 to 200 km, outside the body)")
    p.add_argument("--seed", type=count("--seed", 0), default=None,
                   help="random seed (sensors, landmarks, initial errors; default 1)")
    p.add_argument("--sync", default=None,
                   choices=("none", "att_to_orb", "orb_to_att", "orb_to_att_cov"),
                   help="degree-2 exchange: orb_to_att_cov (default: the orbit filter's means "
                   "and covariance to the attitude filter, see docs/RESULTS.md), att_to_orb "
                   "(thesis Algorithm 5 step 10, means), orb_to_att (means), none")
    p.add_argument("--attitude-torque-degree", type=count("--attitude-torque-degree", 2, 15),
                   default=None,
                   help="attitude filter's gravity-gradient torque degree: 2 (thesis (6.26)) "
                   "or 3-15 (default 4), adding the orbit filter's degree "
                   "3..min(d, --orbit-filter-degree) means as known")
    p.add_argument("--truth-degree", type=count("--truth-degree", 0, 15), default=None,
                   help="degree of the truth's NEAR15A field (default 15; e.g. 4 = no "
                   "unmodelled degree 5-15 for the filters)")
    p.add_argument("--adapt-orbit", default=None, choices=("all", "dynamics"),
                   help="which process noise the orbit filter's Algorithm 4 adapts: all (the "
                   "thesis) or dynamics (MEE only; coefficients constant); default: "
                   "FilterTuning's, see docs/RESULTS.md")
    p.add_argument("--star-noise", default=None, choices=("mapped", "fixed"),
                   help="attitude filter's star-tracker R: mapped (default: the noise carried "
                   "to the measured MRP, (1 + |sigma|^2)^2) or fixed (unmapped, earlier code)")
    p.add_argument("--orbit-control", default=None, choices=("feedforward", "hold", "none"),
                   help="orbit control on the estimates: hold (default: thesis (6.29) on "
                   "the estimated field plus a PD hold of the radius and angular momentum), "
                   "feedforward ((6.29) alone, the earlier default), none; docs/RESULTS.md")
    p.add_argument("--orbit-process", default=None, choices=("euler", "rk4"),
                   help="orbit filter's process integration over its 36-s step: rk4 "
                   "(default: the field rotating within the step) or euler (the thesis's "
                   "(6.13): the field at the step's start, the default before session 13); "
                   "docs/RESULTS.md, S22")
    p.add_argument("--orbit-actuator-lag", type=number("--orbit-actuator-lag"), default=None,
                   help="rate [1/s] in [0, 10] of the thrust transient (2.63) the orbit filter "
                   "models (default 0.1, the truth's; 0: the command itself, the thesis's); "
                   "docs/RESULTS.md, S22")
    p.add_argument("--orbit-filter-degree", type=count("--orbit-filter-degree", 2, 15),
                   default=None,
                   help="degree n of the orbit filter's estimated field (default 6: 51 "
                   "states, against the aliasing of the truth's degrees 5-15 into degree 2; "
                   "4: the thesis's 27 states); docs/RESULTS.md")
    add_output_options(p, default_out="results/eros-navigation-i<inclination>")
    p.set_defaults(func=_run)

    p = verbs.add("bench", "eros", "orbit/attitude UKF steps, truth step, SH acceleration")
    p.add_argument("--json", action="store_true", help="print JSON (always on)")
    p.add_argument("--repeats", type=count("--repeats"), default=200,
                   help="timed repetitions")
    p.add_argument("--output", default=None, help="also write the JSON to this file")
    p.set_defaults(func=_bench)


def _run(args: argparse.Namespace) -> int:
    from proxops.scenarios.eros import run_eros_navigation
    from proxops.scenarios.eros.scenario_file import load_eros_navigation

    name, cfg = load_eros_navigation(
        args.config, inclination_deg=args.inclination, days=args.days, radius_m=args.radius,
        seed=args.seed, sync=args.sync, attitude_torque_degree=args.attitude_torque_degree,
        truth_degree=args.truth_degree, orbit_control=args.orbit_control,
        orbit_actuator_lag=args.orbit_actuator_lag, n_orbit_filter=args.orbit_filter_degree,
        filters={"adapt_orbit": args.adapt_orbit, "star_noise": args.star_noise,
                 "orbit_process": args.orbit_process})
    # the lock and the run-folder rule, before any work (one writer per folder)
    out = claim_folder(args.out or (f"results/eros-navigation-{name}" if name else
                                    f"results/eros-navigation-i{cfg.inclination_deg:g}"),
                       overwrite=args.overwrite)
    folder, summary = run_eros_navigation(cfg, out, quiet=args.quiet)
    keys = ("position_error_mean_m", "position_error_max_m", "radial_error_mean_m",
            "attitude_error_max_deg", "gyro_bias_error_deg_h")
    print_summary(summary, keys, 26)
    print(f"results: {folder.path}")
    print(f"report:  {folder.report_path}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from proxops.bench.eros import run

    check_output_file(args.output)
    return print_bench(run(repeats=args.repeats), args.output)
