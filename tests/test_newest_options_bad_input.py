"""Bad input on the newest options, as a newcomer types it (QA round 6, focus 3).

The options added in the last sessions -- IBS ``target_attitude_source`` and the target
attitude filter's parameters, Eros ``orbit_actuator_lag`` / ``orbit_process``, rendezvous
``los_intersample_margin`` / ``los_backoff_sigmas``, NRHO ``infeasible_action`` /
``horizon_end`` -- with a wrong type, out of range or an unknown value, in a scenario file, a
``--set`` or a flag, for a run and a sweep: each is one ``proxops: error: field = value: rule``
line, exit 2, before any work starts (the results folder is not even created).
"""

from __future__ import annotations

from pathlib import Path

import pytest

IBS = ["run", "ibs-deorbit", "--days", "0.001"]
NRHO = ["run", "nrho"]
RDV = ["run", "rendezvous", "--vehicle", "lightweight"]
NAV = ["run", "eros-navigation", "--days", "0.001"]
EROS = ["run", "eros", "--days", "0.001"]

# (command, scenario file or None, extra arguments, the error line after "proxops: error: ")
CASES = [
    # IBS: the target attitude source and its filter
    (IBS, '[parameters]\ntarget_attitude_source = "estimate"\n', [],
     "parameters.target_attitude_source = 'estimate': must be one of truth, estimated"),
    (IBS, "[parameters]\ntarget_attitude_source = 1\n", [],
     "parameters.target_attitude_source = 1: must be a string"),
    (IBS, "[parameters]\ntarget_attitude_noise_deg = -1.0\n", [],
     "parameters.target_attitude_noise_deg = -1.0: must be a noise in (0, 30] deg per axis"),
    (IBS, '[parameters]\ntarget_attitude_noise_deg = "1"\n', [],
     "parameters.target_attitude_noise_deg = '1': must be a number, not a string"),
    (IBS, "[parameters]\ntarget_attitude_noise_deg = nan\n", [],
     "parameters.target_attitude_noise_deg = nan: must be finite"),
    (IBS, "[parameters]\ntarget_attitude_torque_psd = 1e9\n", [],
     "parameters.target_attitude_torque_psd = 1000000000.0: must be a PSD in [0, 1e3]"),
    (IBS, "[parameters]\ntarget_attitude_com_sigma_m = true\n", [],
     "parameters.target_attitude_com_sigma_m = True: must be a number, not a boolean"),
    (IBS, "[parameters]\ntarget_attitude_rate_sigma0_deg_s = 0\n", [],
     "parameters.target_attitude_rate_sigma0_deg_s = 0.0: must be a standard deviation in "
     "(0, 10] deg/s"),
    (["sweep", "ibs-mc", "--runs", "2"], '[parameters]\ntarget_attitude_source = "ekf"\n', [],
     "parameters.target_attitude_source = 'ekf': must be one of truth, estimated"),
    # NRHO: what an infeasible QP does, and the horizon's end
    (NRHO, '[controller]\ninfeasible_action = "skip"\n', [],
     "controller.infeasible_action = 'skip': must be one of previous-plan, zero, "
     "least-violation"),
    (NRHO, "[controller]\ninfeasible_action = 3\n", [],
     "controller.infeasible_action = 3: must be a string"),
    (NRHO, '[controller]\ninfeasible_action = "least-violation"\n', [],
     "controller.infeasible_action = 'least-violation': is available with actuation = "
     "continuous only"),
    (NRHO, '[controller]\nhorizon_end = "fixed"\n', [],
     "controller.horizon_end = 'fixed': must be sliding or t_f"),
    (NRHO, "[controller]\nhorizon_end = true\n", [],
     "controller.horizon_end = True: must be a string, not a boolean"),
    (["sweep", "nrho-location", "--cases", "2"], '[controller]\nhorizon_end = "end"\n', [],
     "controller.horizon_end = 'end': must be sliding or t_f"),
    # rendezvous: the LOS margins of the MPC
    (RDV, '[mpc]\nlos_intersample_margin = "yes"\n', [],
     "mpc.los_intersample_margin = 'yes': must be true or false"),
    (RDV, "[mpc]\nlos_intersample_margin = 1\n", [],
     "mpc.los_intersample_margin = 1: must be true or false"),
    (RDV, "[mpc]\nlos_backoff_sigmas = 7\n", [],
     "mpc.los_backoff_sigmas = 7.0: must lie in [0, 6]"),
    (RDV, "[mpc]\nlos_backoff_sigmas = inf\n", [],
     "mpc.los_backoff_sigmas = inf: must be finite"),
    (RDV, None, ["--set", "mpc.los_backoff_sigmas=-2"],
     "mpc.los_backoff_sigmas = -2.0: must lie in [0, 6]"),
    (RDV, None, ["--set", "mpc.los_backoff_sigmas=abc"],
     "mpc.los_backoff_sigmas = 'abc': must be a number, not a string"),
    (["sweep", "rendezvous-mc", "--vehicle", "lightweight", "--runs", "2"],
     '[mpc]\nlos_backoff_sigmas = "3"\n', [],
     "mpc.los_backoff_sigmas = '3': must be a number, not a string"),
    # Eros: the orbit filter's thrust transient and process integration
    (NAV, "[navigation]\norbit_actuator_lag = -0.1\n", [],
     "navigation.orbit_actuator_lag = -0.1: must lie in [0, 10] 1/s"),
    (NAV, '[navigation]\norbit_actuator_lag = "0.1"\n', [],
     "navigation.orbit_actuator_lag = '0.1': must be a number, not a string"),
    (NAV, "[navigation]\norbit_actuator_lag = nan\n", [],
     "navigation.orbit_actuator_lag = nan: must be finite"),
    (NAV, '[filters]\norbit_process = "rk45"\n', [],
     "filters.orbit_process = 'rk45': must be one of euler, rk4"),
    (NAV, "[filters]\norbit_process = 4\n", [],
     "filters.orbit_process = 4: must be a string"),
    (EROS, "[run]\norbit_actuator_lag = -1.0\n", [],
     "run.orbit_actuator_lag = -1.0: must lie in [0, 10] 1/s"),
    (EROS, '[run]\norbit_actuator_lag = 0.2\nnavigation = "perfect"\n', [],
     "run.orbit_actuator_lag = 0.2: needs navigation = 'ukf'"),
    (EROS, '[run]\nnavigation = "perfect"\n[filters]\norbit_process = "rk4"\n', [],
     "filters = {'orbit_process': 'rk4'}: filter settings need navigation = 'ukf'"),
    (EROS, '[filters]\norbit_process = "RK4"\n', [],
     "filters.orbit_process = 'RK4': must be one of euler, rk4"),
    (["sweep", "eros-insertion"], '[filters]\norbit_process = "rk2"\n', [],
     "filters.orbit_process = 'rk2': must be one of euler, rk4"),
    # QA round 8: the options of sessions 9-10, as a newcomer mistypes them
    # rendezvous [mpc] terminal_attitude (cost | pinned | at_rest)
    (RDV, '[mpc]\nterminal_attitude = "Pinned"\n', [],
     "mpc.terminal_attitude = 'Pinned': must be 'cost', 'pinned' or 'at_rest'"),
    (RDV, "[mpc]\nterminal_attitude = 1\n", [],
     "mpc.terminal_attitude = 1: must be a string, not an integer"),
    (RDV, "[mpc]\nterminal_attitude = true\n", [],
     "mpc.terminal_attitude = True: must be a string, not a boolean"),
    (RDV, '[mpc]\nterminal_atitude = "pinned"\n', [],
     "mpc.terminal_atitude = 'pinned': is not a known mpc option (known: "),
    (RDV, None, ["--set", "mpc.terminal_attitude=at-rest"],
     "mpc.terminal_attitude = 'at-rest': must be 'cost', 'pinned' or 'at_rest'"),
    (RDV, None, ["--set", "mpc.terminal_attitude=[1]"],
     "mpc.terminal_attitude = [1]: must be a string, not a list"),
    (["sweep", "rendezvous-mc", "--vehicle", "cargo", "--runs", "2"],
     '[mpc]\nterminal_attitude = "held"\n', [],
     "mpc.terminal_attitude = 'held': must be 'cost', 'pinned' or 'at_rest'"),
    # Eros: the orbit filter's degree and the attitude filter's torque degree in a file
    (NAV, "[navigation]\nn_orbit_filter = 16\n", [],
     "navigation.n_orbit_filter = 16: must be an integer in [2, 15]"),
    (NAV, "[navigation]\nn_orbit_filter = 5.0\n", [],
     "navigation.n_orbit_filter = 5.0: must be an integer"),
    (NAV, '[navigation]\nn_orbit_filter = "5"\n', [],
     "navigation.n_orbit_filter = '5': must be an integer"),
    (NAV, "[navigation]\norbit_filter_degree = 5\n", [],  # the flag's name as a file key
     "navigation.orbit_filter_degree = 5: is not a navigation setting (known: "),
    (NAV, "[navigation]\nattitude_torque_degree = 1\n", [],
     "navigation.attitude_torque_degree = 1: must be an integer in [2, 15] (used up to "
     "n_orbit_filter)"),
    (NAV, "[navigation]\nattitude_torque_degree = false\n", [],
     "navigation.attitude_torque_degree = False: must be an integer"),
    (EROS, "[run]\nn_orbit_filter = 5\n", [],  # a setting of run eros-navigation only
     "run.n_orbit_filter = 5: is not a run setting (known: "),
    # IBS target_attitude_source, spelled otherwise or in the wrong table
    (IBS, '[parameters]\ntarget_attitude_source = "Estimated"\n', [],
     "parameters.target_attitude_source = 'Estimated': must be one of truth, estimated"),
    (IBS, '[parameters]\ntarget_attitude_source = ""\n', [],
     "parameters.target_attitude_source = '': must be one of truth, estimated"),
    (IBS, '[parameters]\ntarget_attitude_source = ["truth"]\n', [],
     "parameters.target_attitude_source = ['truth']: must be a string, not a list"),
    (IBS, '[parameters]\ntarget_attitude_sources = "truth"\n', [],
     "parameters.target_attitude_sources = 'truth': is not a parameters setting (known: "),
    (IBS, '[simulation]\ntarget_attitude_source = "estimated"\n', [],
     "simulation.target_attitude_source = 'estimated': is not a simulation setting (known: "),
    (["sweep", "ibs-roa", "--points", "1", "--orbits", "0.1"],
     '[parameters]\ntarget_attitude_source = "EKF"\n', [],
     "parameters.target_attitude_source = 'EKF': must be one of truth, estimated"),
    # NRHO infeasible_action, spelled otherwise or mistyped
    (NRHO, '[controller]\ninfeasible_action = "Zero"\n', [],
     "controller.infeasible_action = 'Zero': must be one of previous-plan, zero, "
     "least-violation"),
    (NRHO, '[controller]\ninfeasible_action = "least_violation"\n', [],
     "controller.infeasible_action = 'least_violation': must be one of previous-plan, zero, "
     "least-violation"),
    (NRHO, '[controller]\ninfeasible_action = ["zero"]\n', [],
     "controller.infeasible_action = ['zero']: must be a string, not a list"),
    (NRHO, '[controller]\ninfeasible_actions = "zero"\n', [],
     "controller.infeasible_actions = 'zero': is not a controller setting (known: "),
    (["sweep", "nrho-mc", "--actuation", "continuous", "--runs", "2"],
     '[controller]\ninfeasible_action = "retry"\n', [],
     "controller.infeasible_action = 'retry': must be one of previous-plan, zero, "
     "least-violation"),
]


@pytest.mark.parametrize(("argv", "toml", "extra", "expected"), CASES,
                         ids=[f"{c[0][1]}-{i}" for i, c in enumerate(CASES)])
def test_a_bad_newest_option_is_one_error_line_before_any_work(
        tmp_path: Path, capsys, argv: list[str], toml: str | None, extra: list[str],
        expected: str) -> None:
    from proxops.cli import main

    args = [*argv, *extra, "--out", str(tmp_path / "out")]
    if toml is not None:
        (tmp_path / "bad.toml").write_text(toml)
        args += ["--config", str(tmp_path / "bad.toml")]
    assert main(args) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert lines == [f"proxops: error: {expected}"] or (
        len(lines) == 1 and lines[0].startswith(f"proxops: error: {expected}")), cap.err
    assert "Traceback" not in cap.err + cap.out
    assert not (tmp_path / "out").exists()  # no folder, no lock: nothing started


FLAGS = [
    (NAV, ["--orbit-actuator-lag", "abc"], "--orbit-actuator-lag = 'abc': must be a number"),
    (NAV, ["--orbit-actuator-lag", "nan"],
     "--orbit-actuator-lag = nan: must be finite (no NaN or inf)"),
    (NAV, ["--orbit-process", "rk45"], "invalid choice: 'rk45' (choose from 'euler', 'rk4')"),
    # QA round 8: the degrees of sessions 9-10
    (NAV, ["--orbit-filter-degree", "abc"], "--orbit-filter-degree = 'abc': must be an integer"),
    (NAV, ["--orbit-filter-degree", "4.5"], "--orbit-filter-degree = '4.5': must be an integer"),
    (NAV, ["--orbit-filter-degree", "1"], "--orbit-filter-degree = 1: must be an integer >= 2"),
    (NAV, ["--orbit-filter-degree", "16"],
     "--orbit-filter-degree = 16: must be an integer <= 15"),
    (NAV, ["--attitude-torque-degree", "x"],
     "--attitude-torque-degree = 'x': must be an integer"),
    (NAV, ["--attitude-torque-degree", "1"],
     "--attitude-torque-degree = 1: must be an integer >= 2"),
    (NAV, ["--attitude-torque-degree", "16"],
     "--attitude-torque-degree = 16: must be an integer <= 15"),
    (NAV, ["--orbit-filter-degree"], "expected one argument"),
]


@pytest.mark.parametrize(("argv", "extra", "expected"), FLAGS,
                         ids=[" ".join(f[1]) for f in FLAGS])
def test_a_bad_newest_flag_is_refused_by_the_parser(tmp_path: Path, capsys, argv: list[str],
                                                    extra: list[str], expected: str) -> None:
    from proxops.cli import main

    with pytest.raises(SystemExit) as exc:
        main([*argv, *extra, "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1].endswith(expected) and "Traceback" not in err
    assert not (tmp_path / "out").exists()


# a flag whose value only the scenario's own rule refuses: the error names the flag typed
FLAG_FIELDS = [
    (["run", "eros", "--days", "1e5"], None,
     "--days = 100000.0: must lie in [0.001, 60.0] days (checked as run.days = 100000.0)"),
    (["run", "eros", "--a0-km", "1"], None,
     "--a0-km = 1.0: must lie in [20, 200] km (outside the Brillouin sphere of NEAR15A and "
     "the body, whose longest semi-axis is ~17.7 km) (checked as run.a0_km = 1.0)"),
    (["run", "eros-navigation", "--days", "1e5"], None,
     "--days = 100000.0: days * 86400 / dt_orbit"),
    (["sweep", "eros-inclination", "--inclinations", "30,200"], None,
     "--inclinations = 200.0: must be among 30, 60, 90, 120, 150 (checked as inclinations = "
     "200.0)"),
    (["sweep", "eros-constellation", "--satellites", "2"], None,
     "--satellites = 2: must be among 3, 6, 9 (checked as satellites = 2)"),
    # the same value from the scenario file keeps the file's field
    (["run", "eros"], "[run]\ndays = 1e5\n", "run.days = 100000.0: must lie in [0.001, 60.0]"),
    # a flag typed, but the error is about another value: the field stays
    (["run", "eros", "--days", "2"], "[run]\na0_km = 1.0\n",
     "run.a0_km = 1.0: must lie in [20, 200] km"),
]


@pytest.mark.parametrize(("argv", "toml", "expected"), FLAG_FIELDS,
                         ids=[" ".join(f[0][1:]) for f in FLAG_FIELDS])
def test_a_bad_flag_value_refused_by_the_scenario_names_the_flag(
        tmp_path: Path, capsys, argv: list[str], toml: str | None, expected: str) -> None:
    from proxops.cli import main

    args = [*argv, "--out", str(tmp_path / "out")]
    if toml is not None:
        (tmp_path / "s.toml").write_text(toml)
        args += ["--config", str(tmp_path / "s.toml")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"proxops: error: {expected}") and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out").exists()
