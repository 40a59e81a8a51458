"""A new user's first runs: a compilation is announced instead of a silent stall, and bad
command lines are refused with a message naming the command (QA round 2)."""

from __future__ import annotations

from pathlib import Path


def test_the_compile_notice_names_proxops_kernels_once(monkeypatch) -> None:
    import io

    import numba as nb

    from proxops.numerics.compile_notice import CompileNotice

    out = io.StringIO()
    notice = CompileNotice(out).install()
    try:
        def other(x):
            return x + 1.0

        nb.njit(other)(1.0)  # not a proxops function: no note
        assert out.getvalue() == ""

        def mine(x):
            return x + 2.0

        def mine2(x):
            return x + 3.0

        mine.__module__ = mine2.__module__ = "proxops._qa_probe"
        nb.njit(mine)(1.0)
        nb.njit(mine2)(1.0)
    finally:
        notice.uninstall()
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("proxops: compiling numerical kernels")


def test_a_second_process_loads_the_cache_and_prints_nothing(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    (tmp_path / "proxops_probe.py").write_text(
        "import numba as nb\n\n@nb.njit(cache=True)\ndef f(x):\n    return 2.0 * x\n")
    code = ("from proxops.numerics.compile_notice import CompileNotice; CompileNotice().install(); "
            "import proxops_probe; assert proxops_probe.f(2.0) == 4.0")
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "PROXOPS_CACHE_DIR": str(tmp_path / "c")}
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("PROXOPS_NUMBA_CACHE_DIR", None)
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, check=True)
    second = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                            text=True, check=True)
    # the first process compiles and says where the kernels go (the folder of this version of
    # proxops's source, proxops.numerics.kernel_cache); the second loads them and stays silent
    (version,) = (tmp_path / "c").iterdir()
    assert version.name.startswith("src-")
    assert "compiling numerical kernels" in first.stderr
    assert f"cached in {version.resolve()} for the next runs" in first.stderr
    assert list(version.rglob("proxops_probe.f-*.nbi"))
    assert second.stderr == ""


def test_an_unknown_option_names_the_subcommand_that_refused_it(capsys) -> None:
    from proxops.cli import main

    # --preset is an option of other systems' run commands, not of run eros
    assert main(["run", "eros", "--preset", "thesis", "--days", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("proxops run eros: error: unrecognized arguments: --preset thesis")
    assert "proxops run eros --help" in err
    assert "Traceback" not in err


def test_an_unknown_rendezvous_option_lists_the_known_ones(tmp_path: Path, capsys) -> None:
    from proxops.cli import main

    cfg = tmp_path / "bad.toml"
    cfg.write_text("[simulation]\nsede = 3\n")  # a typo of seed
    assert main(["run", "rendezvous", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "simulation.sede = 3: is not a known simulation option (known: seed, truth_rtol)" in err
    assert not (tmp_path / "o").exists()  # refused before the folder was claimed


def test_the_compile_notice_names_the_cache_root(tmp_path: Path, monkeypatch) -> None:
    import proxops
    from proxops.numerics.compile_notice import CompileNotice

    n = CompileNotice()
    pkg = Path(proxops.__file__).resolve().parent
    assert f"the __pycache__ folders of {pkg}" in n.message(str(pkg / "astro" / "__pycache__"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    # numba puts each module's entries in a hashed sub-folder: the note names the root
    assert n.message(str(tmp_path / "astro_de77da9f")).endswith(
        f"cached in {tmp_path.resolve()} for the next runs")
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    wide = tmp_path / "home" / ".cache" / "numba" / "site-packages_abc"
    assert f"cached in {(tmp_path / 'home' / '.cache' / 'numba').resolve()} for" in n.message(
        str(wide))


def test_a_successful_run_prints_no_error_line(capsys) -> None:
    from proxops.cli.common import print_summary

    print_summary({"fuel_kg": 0.5, "error": None}, ("fuel_kg", "error"))
    print_summary({"error": "QP failed"}, ("error",))
    out = capsys.readouterr().out.splitlines()
    assert out == ["fuel_kg" + " " * 21 + " 0.5 kg", "error" + " " * 23 + " QP failed"]


def test_the_workers_of_a_local_campaign_announce_their_compilation_too(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    # a campaign with two spawned workers, each compiling a (proxops-named) kernel
    script = tmp_path / "campaign.py"
    script.write_text(
        "import numba as nb\n"
        "from proxops.campaign import run_campaign\n\n"
        "def task(case):\n"
        "    k = float(case['k'])\n"
        "    def g(x):\n        return x + k\n"
        "    g.__module__ = 'proxops._qa_probe'\n"
        "    return {'y': nb.njit(g)(1.0)}\n\n"
        "if __name__ == '__main__':\n"
        "    recs = run_campaign(task, [{'k': 1.0}, {'k': 2.0}], workers=2, progress=False)\n"
        "    assert [r['result']['y'] for r in recs] == [2.0, 3.0], recs\n")
    env = {**os.environ, "PROXOPS_COMPILE_NOTICE": "1"}  # as proxops.cli.main sets it
    run = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True,
                         check=True, cwd=tmp_path)
    notes = [ln for ln in run.stderr.splitlines() if "compiling numerical kernels" in ln]
    assert notes and all("(worker process " in ln for ln in notes), run.stderr
    env.pop("PROXOPS_COMPILE_NOTICE")  # without the variable the workers stay silent
    quiet = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                           text=True, check=True, cwd=tmp_path)
    assert "compiling" not in quiet.stderr


def test_proxops_main_passes_the_notice_on_to_workers(tmp_path: Path, monkeypatch,
                                                      capsys) -> None:
    import os

    from numba.core import event

    from proxops.cli import main, study_reports
    from proxops.numerics.compile_notice import ENV

    monkeypatch.delenv(ENV, raising=False)
    seen = {}

    def spy(*args, **kw):  # runs inside the command: what a campaign's workers inherit
        seen["env"] = os.environ.get(ENV)
        seen["listeners"] = len(event._registered.get("numba:compile", []))
        raise SystemExit(0)

    monkeypatch.setattr(study_reports, "print_study_report", spy)
    monkeypatch.setattr("proxops.scenarios.nrho.sweep.run_mc",
                        lambda *a, **k: ([], {"runs": 0, "failed": 0}))
    before = len(event._registered.get("numba:compile", []))
    try:
        main(["sweep", "nrho-mc", "--runs", "1", "--out", str(tmp_path / "o")])
    except SystemExit:
        pass
    capsys.readouterr()
    assert seen == {"env": "1", "listeners": before + 1}
    # afterwards nothing is left behind in this process
    assert ENV not in os.environ
    assert len(event._registered.get("numba:compile", [])) == before
    seen.clear()
    try:
        main(["sweep", "nrho-mc", "--quiet", "--runs", "1", "--out", str(tmp_path / "p")])
    except SystemExit:
        pass
    capsys.readouterr()
    assert seen == {"env": None, "listeners": before}  # --quiet: no notice anywhere
