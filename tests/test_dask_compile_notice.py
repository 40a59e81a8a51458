"""Dask workers compile on first use: the client says so (QA round 4, focus 3).

A Dask worker's stderr goes to its own log. The runner therefore says once, on the client,
that workers may compile on their first case, and prints the compilation time each worker
measured (numerics.compile_notice.CompileTimer) and sent back with its case.
"""

from __future__ import annotations

import pytest

from proxops.campaign import run_campaign
from proxops.numerics.compile_notice import ENV, CompileTimer

distributed = pytest.importorskip("distributed")

_COMPILED: dict = {}


def _probe():
    """A numba function of a module named ``proxops_...`` (the timer counts proxops kernels
    only), compiled on its first call in each process."""
    import numba as nb

    if "f" not in _COMPILED:
        ns: dict = {"__name__": "proxops_probe_dask"}
        exec("def f(x):\n    return 2.0 * x + 1.0\n", ns)
        _COMPILED["f"] = nb.njit(ns["f"])
    return _COMPILED["f"]


def compiling_task(case: dict) -> dict:
    return {"y": float(_probe()(float(case["x"])))}


def test_the_timer_counts_the_compilation_of_proxops_kernels_only() -> None:
    import numba as nb

    timer = CompileTimer().install()
    try:
        ns: dict = {"__name__": "proxops_probe_timer"}
        exec("def g(x):\n    return x - 3.0\n", ns)
        assert nb.njit(ns["g"])(4.0) == 1.0
        first = timer.take()
        assert first > 0.0 and timer.take() == 0.0  # take() resets
        other = nb.njit(lambda x: x * 5.0)  # a function of this test module: not counted
        assert other(1.0) == 5.0
        assert timer.take() == 0.0
    finally:
        timer.uninstall()


def test_the_client_reports_a_workers_first_use_compilation(monkeypatch, capsys) -> None:
    import proxops.campaign.runner as runner

    monkeypatch.setenv(ENV, "1")  # what the CLI sets without --quiet
    monkeypatch.setattr(runner, "COMPILE_REPORT_S", 1e-6)  # the probe compiles in well < 1 s
    monkeypatch.setattr(runner, "_WORKER_TIMER", None)
    _COMPILED.clear()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        records = run_campaign(compiling_task, [{"x": i} for i in range(3)],
                               scheduler=cluster.scheduler_address, progress=False)
        err = capsys.readouterr().err
        # the worker is warm now: a second campaign compiles nothing, and nothing is said
        run_campaign(compiling_task, [{"x": 5}], scheduler=cluster.scheduler_address,
                     progress=False)
        warm = capsys.readouterr().err
    assert [r["result"]["y"] for r in records] == [1.0, 3.0, 5.0]
    assert "3 cases sent to the Dask scheduler (1 workers now)" in err
    assert "warm each worker first, docs/CLUSTER.md" in err
    reports = [ln for ln in err.splitlines() if "s of a case compiling numerical kernels" in ln]
    assert len(reports) == 1 and reports[0].startswith("proxops: Dask worker ")  # once
    assert "1 cases sent" in warm and "compiling numerical kernels" not in warm
    # --quiet (no ENV): nothing on the client
    monkeypatch.delenv(ENV)
    _COMPILED.clear()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        run_campaign(compiling_task, [{"x": 1}], scheduler=cluster.scheduler_address,
                     progress=False)
    assert capsys.readouterr().err == ""
    runner._WORKER_TIMER.uninstall()


def other_code_on_workers() -> dict:
    """``code_fingerprint`` as a worker with another proxops would answer (the in-process
    workers of the test cluster run on the event loop's thread, not the main one)."""
    import threading

    import proxops.campaign.runner as runner

    fp = dict(runner._FINGERPRINT or {}) or dict(_REAL_FINGERPRINT())
    if threading.current_thread() is not threading.main_thread():
        fp["sources"] = "0123456789abcdef"
    return fp


def _REAL_FINGERPRINT() -> dict:
    import proxops.campaign.runner as runner

    runner._FINGERPRINT = None
    return runner.code_fingerprint()


def test_a_cluster_running_other_code_is_refused_before_anything_is_written(
        monkeypatch, tmp_path) -> None:
    import proxops.campaign.runner as runner
    from proxops.validation import InputError

    fp = runner.code_fingerprint()
    assert set(fp) == {"proxops", "sources", "numba", "numpy", "python"}
    assert len(fp["sources"]) == 16
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        # the same code: accepted
        records = run_campaign(compiling_task, [{"x": 1}], scheduler=cluster.scheduler_address,
                               progress=False)
        assert records[0]["result"] == {"y": 3.0}
        monkeypatch.setattr(runner, "code_fingerprint", other_code_on_workers)
        with pytest.raises(InputError) as err:
            run_campaign(compiling_task, [{"x": 1}], scheduler=cluster.scheduler_address,
                         progress=False, checkpoint_dir=tmp_path / "c")
    assert err.value.field == "scheduler"
    assert f"sources 0123456789abcdef (here {fp['sources']})" in str(err.value)
    assert "docs/CLUSTER.md, step 1" in str(err.value)
    assert not (tmp_path / "c").exists()  # refused before the campaign wrote anything
