"""``proxops sweep eros-constellation --config FILE`` gives every constellation member the
orbit-filter options of issue 13 (``[run] orbit_actuator_lag``, ``[filters] orbit_process``).

Independent references: the closed-form mean of the first-order thrust transient (2.63) over
one 36-s orbit step, 1 - (1 - e^(-0.1 * 36)) / (0.1 * 36) of a thrust jump, and the RK4 / Euler
choice read back from each member's orbit filter (not from the configs the sweep built).
"""

from __future__ import annotations

import numpy as np
import pytest

import proxops.scenarios.eros.mission as mission
import proxops.scenarios.eros.sweep as sweep
from proxops.cli import main
from proxops.scenarios.eros.mission import build_loop, satellite_configs


class _Stop(Exception):
    """Raised by the fake run_eros once it has seen a case's config (no simulation)."""


def _sweep_configs(tmp_path, monkeypatch, text: str | None, satellites: str) -> list:
    """The ErosRunConfig each case of the CLI's constellation sweep hands to run_eros."""
    seen: list = []

    def fake_run_eros(cfg, out_dir, quiet=False):
        seen.append(cfg)
        raise _Stop

    def fake_campaign(task, cases, **kw):
        kw["out_dir"].mkdir(parents=True, exist_ok=True)
        for c in cases:  # the real task, up to the run itself
            with pytest.raises(_Stop):
                task(c)
        return []

    monkeypatch.setattr(mission, "run_eros", fake_run_eros)
    monkeypatch.setattr(sweep, "run_campaign", fake_campaign)
    argv = ["sweep", "eros-constellation", "--days", "0.01", "--inclinations", "90",
            "--satellites", satellites, "--quiet", "--out", str(tmp_path / "out")]
    if text is not None:
        f = tmp_path / "opts.toml"
        f.write_text(text)
        argv += ["--config", str(f)]
    try:
        main(argv)
    except SystemExit:
        pass
    return seen


def _filter_thrust(cfg) -> tuple[np.ndarray, str, object]:
    """Build the member's loop, give its navigation a thrust step for one 36-s orbit step and
    return (the thrust its orbit UKF was given, its process mode, the navigation)."""
    loop, y0 = build_loop(cfg)
    nav = loop.nav
    got: list[np.ndarray] = []
    step = nav.orb.step
    nav.orb.step = lambda t, dt, u, *a, _s=step: (got.append(np.array(u)), _s(t, dt, u, *a))[1]
    u = np.array([1e-5, -2e-5, 4e-6])
    for k in range(1, 11):  # ten 3.6-s attitude steps, the tenth with the orbit update
        nav.update(3.6 * k, y0, u, np.zeros(3), k == 10)
    return got[0] / u, nav.orb.tuning.orbit_process, nav


OPTIONS = '[run]\norbit_actuator_lag = 0.1\n\n[filters]\norbit_process = "rk4"\n'


def test_every_constellation_member_carries_the_orbit_filter_options(tmp_path, monkeypatch):
    cfgs = _sweep_configs(tmp_path, monkeypatch, OPTIONS, "3,6,9")
    assert [c.satellites for c in cfgs] == [1, 3, 6, 9]  # the single, then the constellations
    members = [m for c in cfgs for m in satellite_configs(c)]
    assert len(members) == 1 + 3 + 6 + 9
    for m in members:
        assert m.orbit_actuator_lag == 0.1 and m.filters["orbit_process"] == "rk4"
    # the filters the three members of the 3-satellite constellation run: lag and RK4
    lag_mean = 1 - (1 - np.exp(-3.6)) / 3.6  # (2.63) averaged over the 36-s step
    three = satellite_configs(cfgs[1])
    assert len({m.inclination_deg for m in three}) == 3
    for m in three:
        ratio, process, nav = _filter_thrust(m)
        np.testing.assert_allclose(ratio, lag_mean, rtol=1e-12)
        assert process == "rk4" and nav.cfg.orbit_actuator_lag == 0.1


def test_without_a_file_the_members_fly_the_navigation_default(tmp_path, monkeypatch):
    # since session 13 of issue 13: degree 6 + lag + RK4 in every member
    cfgs = _sweep_configs(tmp_path, monkeypatch, None, "3")
    assert [c.satellites for c in cfgs] == [1, 3]
    lag_mean = 1 - (1 - np.exp(-3.6)) / 3.6  # (2.63) averaged over the 36-s step
    for m in [cfgs[0], *satellite_configs(cfgs[1])]:
        ratio, process, nav = _filter_thrust(m)
        np.testing.assert_allclose(ratio, lag_mean, rtol=1e-12)
        assert process == "rk4" and nav.orb.n == 51  # 6 MEE + (7^2 - 4) coefficients


def test_the_thesis_file_keeps_the_members_on_the_thesis_filter(tmp_path, monkeypatch):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "examples"
            / "eros_thesis_navigation_mpc.toml").read_text()
    cfgs = _sweep_configs(tmp_path, monkeypatch, text, "3")
    m = satellite_configs(cfgs[1])[0]
    ratio, process, nav = _filter_thrust(m)
    np.testing.assert_array_equal(ratio, np.ones(3))  # the command itself, forward Euler
    assert process == "euler" and nav.orb.n == 27


def test_a_bad_option_in_the_file_fails_before_any_run(tmp_path, monkeypatch, capsys):
    cfgs = _sweep_configs(tmp_path, monkeypatch, '[filters]\norbit_process = "rk5"\n', "3")
    assert cfgs == []
    err = capsys.readouterr().err
    assert "orbit_process" in err and "rk5" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # refused before the output folder is claimed
