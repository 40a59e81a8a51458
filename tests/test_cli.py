"""Every subcommand through ``proxops.cli.main``: bad input, reruns, resume chains, errors.

Bad input must fail before any work with one ``field = value: rule`` line (exit 2) and no
traceback; a run folder is never silently reused; a resumed run continues where it stopped.
The IBS controller is synthesized once for the module (the synthesis is deterministic for
the parameters, and every run here uses the paper's): the runs reuse it through the
``tuning=`` argument the sweep also uses.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import stat
from pathlib import Path

import pytest

from proxops.cli import main

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _run(argv, capsys):
    """(exit code, stdout, stderr) of ``proxops ARGV`` (argparse errors included)."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse: usage errors exit 2
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# --- bad input: one line naming the field, exit 2, before any work ---------------------------

BAD = [
    (["design", "ibs-deorbit", "--altitude", "-100"], "--altitude = -100"),
    (["design", "ibs-deorbit", "--altitude", "50"], "--altitude = 50"),
    (["design", "ibs-deorbit", "--altitude", "100000"], "--altitude = 100000"),
    (["design", "ibs-deorbit", "--mass", "0"], "--mass = 0"),
    (["design", "ibs-deorbit", "--mass", "nan"], "--mass = nan"),
    (["design", "ibs-deorbit", "--mass", "600"], "--mass = 600.0: must be <= parameters.m_c0"),
    (["sweep", "ibs-roa", "--points", "0"], "--points = 0"),
    (["sweep", "ibs-roa", "--orbits", "-1"], "--orbits = -1"),
    (["sweep", "ibs-roa", "--workers", "0"], "--workers = 0"),
    (["sweep", "hovering-eccentricity", "--points", "3"], "unrecognized arguments: --points"),
    (["sweep", "hovering-min-impulse", "--orbits", "1"], "unrecognized arguments: --orbits"),
    (["sweep", "hovering-saturation", "--cases", "0"], "--cases = 0"),
    (["run", "hovering", "--e0", "0.95"], "--e0 = 0.95"),
    (["run", "hovering", "--e0", "inf"], "--e0 = inf"),
    (["run", "hovering", "--controller", "pid"], "invalid choice: 'pid'"),
    (["run", "ibs-deorbit", "--days", "-1"], "--days = -1"),
    (["run", "ibs-deorbit", "--days", "nan"], "--days = nan"),
    (["run", "ibs-deorbit", "--seed", "-3"], "--seed = -3"),
    (["run", "ibs-deorbit", "--preset", "nope"], "invalid choice: 'nope'"),
    (["bench", "mission", "--days", "-1"], "--days = -1"),
    (["bench", "qp", "--n-states", "0"], "--n-states = 0"),
    (["bench", "beam", "--repeats", "-1"], "--repeats = -1"),
    (["bench", "beam", "--repeats", "0"], "--repeats = 0: must be an integer >= 1"),
    (["beam", "--position", "0", "nan", "0", "--dcm", *"100010001"], "--position = nan"),
    (["beam", "--position", "1e200", "-12", "0", "--dcm", *"100010001"],
     "--position = 1e200: must be <= 1e+06"),
    (["beam", "--position", "0", "-12", "0", "--dcm", *"100010001", "--n-alpha", "0"],
     "--n-alpha = 0"),
    (["beam", "--position", "0", "-12", "0", "--dcm", *"100010001", "--n-beta", "100000000"],
     "--n-beta = 100000000: must be an integer <= 5000"),
    (["sweep", "ibs-roa", "--scheduler", "notaurl", "--out", "{tmp}/roa"],
     "--scheduler = 'notaurl'"),
    (["run", "ibs-deorbit", "--out", "/proc/proxops-test"], "--out = '/proc/proxops-test'"),
    (["sweep", "hovering-eccentricity", "--out", "/proc/proxops-test"], "--out"),
    (["bench", "qp", "--output", "/proc/proxops-test/x.json"], "--output"),
    (["run", "ibs-deorbit", "--resume", "{tmp}/none"], "resume = "),
    (["run", "ibs-deorbit", "--resume", "{tmp}", "--seed", "2"], "--seed = 2"),
    (["run", "ibs-deorbit", "--config", "{tmp}/missing.toml"], "config = "),
]


# the entry points of real work: none may be called before the input is checked
_WORK = {
    "proxops/control/mpc_tracking.py": {"synthesize_tracking"},
    "proxops/scenarios/ibs_deorbit/controller.py": {"tune"},
    "proxops/scenarios/ibs_deorbit/mission.py": {"__init__"},
    "proxops/scenarios/hovering/mission.py": {"approach", "hover", "build_truth"},
    "proxops/campaign/runner.py": {"run_campaign"},
    "proxops/bench/beam.py": {"run"},
    "proxops/bench/qp.py": {"run"},
    "proxops/bench/mission.py": {"run"},
    "proxops/bench/hovering.py": {"run"},
    "proxops/ibs/model.py": {"beam_force_torque"},
    "proxops/scenarios/beam_demo.py": {"run_beam_demo"},
}


def _run_watching_work(argv, capsys):
    """:func:`_run`, plus the list of work entry points (``_WORK``) that were called."""
    import sys

    called: list[str] = []

    def profile(frame, event, arg):
        if event == "call":
            code = frame.f_code
            path = code.co_filename.replace("\\", "/")
            for suffix, names in _WORK.items():
                if path.endswith(suffix) and code.co_name in names:
                    called.append(f"{suffix}:{code.co_name}")

    sys.setprofile(profile)
    try:
        result = _run(argv, capsys)
    finally:
        sys.setprofile(None)
    return (*result, called)


@pytest.mark.parametrize("argv, expected", BAD, ids=[" ".join(a[:4]) for a, _ in BAD])
def test_bad_input_is_one_clear_line(argv, expected, tmp_path, capsys):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, out, err, work = _run_watching_work(argv, capsys)
    assert code == 2, (out, err)
    assert expected.replace("{tmp}", str(tmp_path)) in err
    assert "Traceback" not in err + out
    assert work == []  # refused before any work started
    assert not (tmp_path / "roa").exists()  # no folder left by a refused sweep


def test_work_watch_sees_work(capsys):
    """The watch of the test above is not blind: a valid command is seen to work."""
    code, _, _, work = _run_watching_work(
        ["beam", "--position", "1", "-12", "0", "--dcm", *"100010001", "--json"], capsys)
    assert code == 0 and work == ["proxops/ibs/model.py:beam_force_torque"]


@pytest.mark.parametrize("toml, field", [
    ("[parameters]\nm_t = true\n", "parameters.m_t = True: must be a number, not a boolean"),
    ("[parameters]\nm_c_initial = 400.0\n", "parameters.m_c_initial"),
    ("[parameters]\nperigee_alt_km = 600.0\n", "parameters.perigee_alt_km = 600.0: is no "
     "longer a parameter: it was never read"),
    ("[parameters]\ninitial_altitude_km = 50\n", "parameters.initial_altitude_km = 50"),
    ("[parameters]\ninitial_altitude_km = 700.0\n", "parameters.initial_altitude_km = 700"),
    ("[parameters]\nmission_end_altitude_km = 450.0\n", "parameters.mission_end_altitude_km"),
    ("[parameters]\nhorizon = 10.5\n", "parameters.horizon = 10.5: must be an integer"),
    ("[simulation]\nmax_days = nan\n", "simulation.max_days = nan"),
    ("[simulation]\nseed = true\n", "simulation.seed = True"),
    # valid on its own, but no controller exists: the error names the tuning, not matrices
    ("[parameters]\nm_c0 = 1e12\n", "no robust MPC for tracking exists for this altitude"),
])
def test_scenario_file_errors_name_the_field(toml, field, tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(toml)
    code, _, err = _run(["design", "ibs-deorbit", "--config", cfg], capsys)
    assert code == 2 and field in err, err
    assert "Traceback" not in err


def test_scheduler_with_nothing_listening_says_what_to_start(tmp_path, capsys):
    code, _, err = _run(["sweep", "hovering-eccentricity", "--cases", "1", "--scheduler",
                         f"tcp://127.0.0.1:{_free_port()}", "--out", tmp_path / "s"], capsys)
    assert code == 2 and "nothing is listening" in err and "dask scheduler" in err
    assert not (tmp_path / "s").exists()


def test_scheduler_connect_is_bounded_by_a_short_timeout(monkeypatch, tmp_path, capsys):
    """A host that never answers: one connect attempt with a timeout of a few seconds (not
    Dask's 30 s), then the clear error."""
    import proxops.cli.common as common

    seen: list[float | None] = []

    def silent_host(address, timeout=None):
        seen.append(timeout)
        raise TimeoutError("timed out")

    monkeypatch.setattr(common.socket, "create_connection", silent_host)
    code, _, err = _run(["sweep", "ibs-roa", "--scheduler", "tcp://10.255.255.1:8786",
                         "--out", tmp_path / "s"], capsys)
    assert code == 2 and "nothing is listening" in err and "dask worker" in err
    assert len(seen) == 1 and seen[0] is not None and 0 < seen[0] <= 5.0
    assert not (tmp_path / "s").exists()


def test_internal_error_is_one_line_and_a_log(monkeypatch, tmp_path, capsys):
    import proxops.cli.ibs as ibs

    def boom(args):
        raise RuntimeError("a bug")

    monkeypatch.setenv("PROXOPS_LOG_DIR", str(tmp_path))
    monkeypatch.setattr(ibs, "_bench_beam", boom)
    code, _, err = _run(["bench", "beam"], capsys)
    assert code == 1
    assert "internal error: RuntimeError: a bug" in err and "Traceback" not in err
    logs = list(tmp_path.glob("proxops-*.log"))
    assert len(logs) == 1 and str(logs[0]) in err and "report" in err
    text = logs[0].read_text()
    assert "Traceback" in text and "a bug" in text and "bench beam" in text


def test_ctrl_c_outside_a_run_exits_130(monkeypatch, capsys):
    import proxops.cli.ibs as ibs

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(ibs, "_bench_beam", interrupted)
    code, _, err = _run(["bench", "beam"], capsys)
    assert code == 130 and "interrupted" in err


def test_existing_folder_is_refused_naming_resume_and_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    code, _, err = _run(["run", "ibs-deorbit", "--preset", "quick", "--out", out], capsys)
    assert code == 2 and "--resume" in err and "--overwrite" in err
    code, _, err = _run(["run", "hovering", "--preset", "quick", "--out", out], capsys)
    assert code == 2 and "--overwrite" in err and "--resume" not in err
    code, _, err = _run(["sweep", "ibs-roa", "--out", out], capsys)
    assert code == 2 and "--overwrite" in err
    assert (out / "summary.json").read_text() == "{}"  # untouched


# --- IBS runs: success, rerun, resume chains, Ctrl-C ------------------------------------------


@pytest.fixture(scope="module")
def ibs_tuning():
    from proxops.scenarios.ibs_deorbit.config import load_scenario
    from proxops.scenarios.ibs_deorbit.mission import IbsMission

    return IbsMission(load_scenario(preset="quick")).tuning


@pytest.fixture()
def cached_mission(monkeypatch, ibs_tuning):
    """Runs through the CLI reuse the module's synthesis (same parameters)."""
    import proxops.scenarios.ibs_deorbit.run as run_mod
    from proxops.scenarios.ibs_deorbit.mission import IbsMission

    class Cached(IbsMission):
        def __init__(self, scenario, tuning=None):
            super().__init__(scenario, tuning=tuning or ibs_tuning)

    monkeypatch.setattr(run_mod, "IbsMission", Cached)
    return Cached


def _short_config(tmp_path: Path, days: float = 0.02, ckpt: float = 0.01) -> Path:
    cfg = tmp_path / "short.toml"
    cfg.write_text(f"[simulation]\nmax_days = {days}\ncheckpoint_days = {ckpt}\n")
    return cfg


def test_ibs_run_rerun_and_resume_chain(cached_mission, tmp_path, capsys):
    out = tmp_path / "r"
    cfg = _short_config(tmp_path)
    code, stdout, err = _run(["run", "ibs-deorbit", "--config", cfg, "--out", out, "--quiet"],
                             capsys)
    assert code == 0, err
    assert "status: time-limit" in stdout and "final mean altitude" in stdout
    assert "ibs-deorbit:" not in err  # --quiet: no progress lines
    first = json.loads((out / "summary.json").read_text())
    assert first["simulated_days"] == pytest.approx(0.02, abs=0.0015)
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figures) == 5 and (out / "report.html").exists()
    # every output respects the umask (0o022 under pytest here: rw-r--r--)
    mask = os.umask(0o022)
    os.umask(mask)
    for p in [out / "summary.json", out / "timeseries.parquet", out / "report.html",
              out / "config.toml", out / "figures" / figures[0]]:
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask, p
    # the same command again: refused, the run kept
    code, _, err = _run(["run", "ibs-deorbit", "--config", cfg, "--out", out, "--quiet"], capsys)
    assert code == 2 and "--resume" in err and "--overwrite" in err
    assert json.loads((out / "summary.json").read_text()) == first
    # the resume chain of issue 9: 0.02 -> 0.03 -> 0.04 days (the second resume used to fail
    # with "written for a different scenario configuration")
    walls = [first["wall_s"]]
    for days in (0.03, 0.04):
        code, stdout, err = _run(["run", "ibs-deorbit", "--resume", out, "--days", days,
                                  "--quiet"], capsys)
        assert code == 0, err
        s = json.loads((out / "summary.json").read_text())
        assert s["simulated_days"] == pytest.approx(days, abs=0.0015)
        assert s["control_instants"] > first["control_instants"]
        walls.append(s["wall_s"])
    assert walls[0] < walls[1] < walls[2]  # accumulated over the parts
    assert "max_days = 0.04" in (out / "config.toml").read_text()
    # --overwrite replaces the run (not quiet: the stages around the bar are announced)
    code, _, err = _run(["run", "ibs-deorbit", "--config", cfg, "--out", out, "--overwrite"],
                        capsys)
    assert code == 0, err
    assert "ibs-deorbit: synthesizing the controller" in err
    assert "ibs-deorbit: writing the time series, figures and report" in err
    assert json.loads((out / "summary.json").read_text())["simulated_days"] == pytest.approx(
        0.02, abs=0.0015)


def test_ibs_ctrl_c_checkpoints_exits_130_and_resumes(cached_mission, monkeypatch, tmp_path,
                                                      capsys):
    """A real SIGINT in the middle of the mission loop: checkpoint, complete outputs with
    status "interrupted", exit 130 with the --resume command; the resume then finishes."""
    out = tmp_path / "r"
    cfg = _short_config(tmp_path, days=0.02, ckpt=0.0)
    calls = {"n": 0}
    step = cached_mission.step

    def step_then_interrupt(self):
        step(self)
        calls["n"] += 1
        if calls["n"] == 4:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(cached_mission, "step", step_then_interrupt)
    code, _, err = _run(["run", "ibs-deorbit", "--config", cfg, "--out", out, "--quiet"], capsys)
    assert code == 130
    assert f"proxops run ibs-deorbit --resume {out}" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and s["control_instants"] == 4
    assert (out / "checkpoints" / "mission.ckpt").exists()
    assert len(list((out / "figures").glob("*.png"))) == 5 and (out / "report.html").exists()
    monkeypatch.setattr(cached_mission, "step", step)
    code, _, err = _run(["run", "ibs-deorbit", "--resume", out, "--quiet"], capsys)
    assert code == 0, err
    s2 = json.loads((out / "summary.json").read_text())
    assert s2["status"] == "time-limit" and s2["control_instants"] > 4
    assert s2["wall_s"] > s["wall_s"]


def test_ibs_failure_keeps_an_error_file_and_a_checkpoint(cached_mission, monkeypatch,
                                                          tmp_path, capsys):
    out = tmp_path / "r"
    calls = {"n": 0}
    step = cached_mission.step

    def failing(self):
        calls["n"] += 1
        if calls["n"] == 3:
            raise FloatingPointError("truth diverged")
        step(self)

    monkeypatch.setattr(cached_mission, "step", failing)
    code, stdout, _ = _run(["run", "ibs-deorbit", "--config", _short_config(tmp_path),
                            "--out", out, "--quiet"], capsys)
    assert code == 1
    assert "status: failed (FloatingPointError: truth diverged)" in stdout
    assert "--resume" in stdout
    assert "truth diverged" in (out / "error.txt").read_text()
    assert json.loads((out / "summary.json").read_text())["control_instants"] == 2
    assert (out / "checkpoints" / "mission.ckpt").exists()


def test_design_json_has_the_disturbance_table(cached_mission, monkeypatch, ibs_tuning,
                                               capsys):
    import proxops.scenarios.ibs_deorbit.controller as controller

    monkeypatch.setattr(controller, "tune", lambda p, altitude, m_c: ibs_tuning)
    code, out, err = _run(["design", "ibs-deorbit", "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    rows = doc["disturbance_table"]
    assert rows[-1]["source"].startswith("W")
    assert all({"dr_max_m", "dv_max_m_s", "paper_dr_m", "paper_dv_m_s"} <= set(r) for r in rows)
    # W's half-widths (metres / minutes) bound every source (metres, m/s)
    w = doc["W_half_widths_m_m_per_min"]
    assert rows[-1]["dr_max_m"] == pytest.approx(max(w[:3]))


def test_roa_sweep_fig16_all_converge(tmp_path, capsys):
    """Paper Fig. 16 through the CLI, with the paper's controller (preset zenit2-paper: raw
    navigation, the paper's W): from 1.5 m offsets, 8 points per circle, one orbit, every case
    converges; the five farthest from X (XY at 0, 45, 180 deg; YZ at 90, 270 deg) need the
    fallback after an infeasible first QP (docs/RESULTS.md)."""
    out = tmp_path / "roa"
    code, stdout, err = _run(["sweep", "ibs-roa", "--preset", "zenit2-paper", "--points", "8",
                              "--workers", "1", "--out", out, "--quiet"], capsys)
    assert code == 0, err
    assert "16 cases: 16 converged (11 with every QP feasible), 0 failed" in stdout
    doc = json.loads((out / "campaign.json").read_text())
    fallback = sorted((r["params"]["plane"], round(r["params"]["angle_deg"]))
                      for r in doc["records"] if not r["result"]["feasible_from_start"])
    assert fallback == [("XY", 0), ("XY", 45), ("XY", 180), ("YZ", 90), ("YZ", 270)]
    assert (out / "fig16_roa.png").exists()
    code, _, err = _run(["sweep", "ibs-roa", "--points", "8", "--out", out], capsys)
    assert code == 2 and "--overwrite" in err


# --- hovering -----------------------------------------------------------------------------------


def test_hovering_run_rerun_overwrite(tmp_path, capsys):
    out = tmp_path / "h"
    argv = ["run", "hovering", "--preset", "quick", "--controller", "event-reactive",
            "--out", out, "--quiet"]
    code, _, err = _run(argv, capsys)
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["time_in_box_pct"] > 99.0 and s["impulses_executed"] >= 1
    assert len(list((out / "figures").glob("*.png"))) == 3 and (out / "report.html").exists()
    # another --e0 into the same folder: refused (it used to overwrite silently)
    code, _, err = _run([*argv, "--e0", "0.1"], capsys)
    assert code == 2 and "--overwrite" in err
    assert json.loads((out / "summary.json").read_text()) == s
    code, _, err = _run([*argv, "--e0", "0.1", "--overwrite"], capsys)
    assert code == 0, err
    assert json.loads((out / "summary.json").read_text())["e0"] == 0.1


def test_help_is_clean(capsys):
    for argv in (["--help"], ["sweep", "hovering-eccentricity", "--help"],
                 ["run", "ibs-deorbit", "--help"], ["design", "ibs-deorbit", "--help"]):
        code, out, _ = _run(argv, capsys)
        assert code == 0 and "``" not in out
    _, out, _ = _run(["sweep", "hovering-saturation", "--help"], capsys)
    assert "zenit2" not in out and "default: thesis" in out and "--overwrite" in out
