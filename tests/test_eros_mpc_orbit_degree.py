"""``run eros`` with an orbit filter of estimated degree n (``ErosRunConfig.orbit_filter_degree``,
``--orbit-filter-degree``): the degree reaches the loop's orbit UKF, the learning guidance and
orbit MPC fly the estimate to that degree, and bad values are refused before any work."""

from __future__ import annotations

import numpy as np
import pytest

from proxops.astro.gravity_sh import load_near15a
from proxops.scenarios.eros.mission_config import ErosRunConfig
from proxops.validation import InputError


def _states(n: int) -> int:
    """MEE + C_nm (m = 0..n) + S_nm (m = 1..n) for degrees 2..n: 6 + sum (2 n + 1)."""
    return 6 + sum(2 * k + 1 for k in range(2, n + 1))


def test_degree_reaches_the_loop_filter_guidance_and_mpc(tmp_path):
    from proxops.scenarios.eros.mission import build_loop
    from proxops.scenarios.eros.scenario_file import load_eros_run

    f = tmp_path / "deg6.toml"
    f.write_text('[run]\nnavigation = "ukf"\ndays = 0.01\norbit_actuator_lag = 0.1\n'
                 'orbit_filter_degree = 6\n\n[filters]\norbit_process = "rk4"\n')
    _, cfg = load_eros_run(f)
    loop, y0 = build_loop(cfg)
    orb = loop.nav.orb
    assert orb.n_max == 6 and orb.n == _states(6) == 51
    assert loop.nav.cfg.orbit_actuator_lag == 0.1
    assert loop.nav.cfg.tuning.orbit_process == "rk4"
    # NEAR15A's degree 5-6 values put into the filter's means by name: the guidance and the
    # orbit MPC of the next orbit period must fly exactly them
    field = load_near15a()
    names = loop.nav.coefficient_names
    for i, name in enumerate(names):
        n, m = int(name[1]), int(name[2])
        if n >= 5:
            orb.ukf.x[6 + i] = (field.C if name[0] == "C" else field.S)[n, m]
    loop.orbit_period(0.0, y0)
    for model in (loop.og, loop.om):
        assert model.n_max == 6
        np.testing.assert_array_equal(model.C[5:7, :7], field.C[5:7, :7])
        np.testing.assert_array_equal(model.S[5:7, :7], field.S[5:7, :7])
    assert loop.log.orbit_qp_fail == 0
    # the default since session 13 is this filter; the thesis's 27-state one is a setting
    loop6, _ = build_loop(ErosRunConfig(days=0.01, navigation="ukf"))
    assert loop6.nav.orb.n_max == 6 and loop6.nav.orb.n == 51
    loop4, _ = build_loop(ErosRunConfig(days=0.01, navigation="ukf", orbit_filter_degree=4))
    assert loop4.nav.orb.n_max == 4 and loop4.nav.orb.n == _states(4) == 27


def test_cli_flag_reaches_the_config(tmp_path, monkeypatch):
    import proxops.scenarios.eros.mission as mission
    from proxops.cli import main

    class Stop(BaseException):
        pass

    seen = []

    def fake_run(cfg, out, quiet=False):
        seen.append(cfg)
        raise Stop  # before any work

    monkeypatch.setattr(mission, "run_eros", fake_run)
    with pytest.raises(Stop):
        main(["run", "eros", "--navigation", "ukf", "--orbit-filter-degree", "6", "--days",
              "0.01", "--quiet", "--out", str(tmp_path / "run")])
    assert seen[0].orbit_filter_degree == 6 and seen[0].navigation == "ukf"


def test_bad_degree_is_refused_before_any_work(tmp_path, capsys):
    from proxops.cli import main

    with pytest.raises(InputError, match=r"orbit_filter_degree = 16: must be an integer in "
                       r"\[2, 15\]"):
        ErosRunConfig(navigation="ukf", orbit_filter_degree=16)
    with pytest.raises(InputError, match=r"orbit_filter_degree = 5: needs navigation = 'ukf'"):
        ErosRunConfig(orbit_filter_degree=5)
    with pytest.raises(InputError, match="orbit_filter_degree"):
        ErosRunConfig(navigation="ukf", orbit_filter_degree=6.0)
    for value, text in (("16", "--orbit-filter-degree = 16: must be an integer <= 15"),
                        ("1", "--orbit-filter-degree = 1: must be an integer >= 2"),
                        ("six", "--orbit-filter-degree = 'six': must be an integer")):
        with pytest.raises(SystemExit) as exc:  # argparse, before the folder is claimed
            main(["run", "eros", "--navigation", "ukf", "--orbit-filter-degree", value,
                  "--quiet", "--out", str(tmp_path / "bad")])
        assert exc.value.code == 2
        assert text in capsys.readouterr().err
    # perfect navigation with a degree: the config's error, exit 2, no folder
    assert main(["run", "eros", "--orbit-filter-degree", "5", "--quiet", "--out",
                 str(tmp_path / "bad")]) == 2
    assert "--orbit-filter-degree = 5: needs navigation = 'ukf'" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_sweep_takes_the_degree_from_a_file_and_checks_it_first(tmp_path):
    from proxops.scenarios.eros.scenario_file import load_eros_sweep_base
    from proxops.scenarios.eros.sweep import run_eros_sweep, shared_settings

    f = tmp_path / "deg6.toml"
    f.write_text("[run]\norbit_filter_degree = 5\n")
    base = load_eros_sweep_base(f)
    assert shared_settings(base, "ukf")["orbit_filter_degree"] == 5
    with pytest.raises(InputError, match=r"run.orbit_filter_degree = 5: needs navigation"):
        run_eros_sweep("eros-inclination", tmp_path / "sweep", base=base, navigation="perfect")
    assert not (tmp_path / "sweep").exists()
    # at its default the field is written into the cases (since session 13: a case states its
    # orbit filter; one that leaves it out is of before the flip and means degree 4)
    f.write_text("[run]\nseed = 3\n")
    shared = shared_settings(load_eros_sweep_base(f), "ukf")
    assert shared["seed"] == 3 and shared["orbit_filter_degree"] == 6
