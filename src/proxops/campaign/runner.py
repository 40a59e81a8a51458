"""Run one task over many cases: inline, in local processes, or on a Dask cluster.

``run_campaign(task, cases)`` calls ``task(case)`` for every case dict and returns one record per
case, in case order::

    {"case_index": i, "params": case, "result": {...task's dict...}, "error": None,
     "traceback": None, "wall_s": 1.23}

A case whose task raises gets ``result = {}``, ``error = "ValueError: message"`` and the
traceback text; the other cases run on. A worker process that dies (segfault, ``os._exit``, out
of memory) is handled too: the cases that were in flight are re-run one by one, each in a fresh
process, and the one that kills its process again is reported with a ``BrokenProcessPool`` error.

Where the cases run:

* ``workers=1``: inline, in this process, one after the other (debugging, tests).
* default: a ``concurrent.futures.ProcessPoolExecutor`` with ``workers`` processes (default: the
  CPUs available to this process) started with the ``"spawn"`` method (or ``"forkserver"``),
  which is safe with numba and threads. Worker processes ignore SIGINT.
* ``scheduler="tcp://host:8786"``: a ``distributed.Client`` connected to that scheduler (or an
  existing ``Client`` object) maps the cases; results are gathered as they complete.

``task`` must be a module-level function (picklable by reference) and the cases picklable; the
task's returned dict must be picklable too. Ctrl-C stops submitting new cases (those get an
``error`` starting with ``Cancelled``) and waits for the running ones; a second Ctrl-C aborts.

With ``out_dir``, ``campaign.json`` (every record, plus totals) and ``campaign.parquet`` (one row
per case: ``case_index``, ``error``, ``wall_s``, then ``param.<key>`` and ``result.<key>`` for
every scalar, nested dicts flattened with dots; non-scalar results are only in the JSON) are
written there.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import pickle
import signal
import time
import traceback
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from proxops.sim.progress import Progress
from proxops.sim.results import atomic_write_bytes, atomic_write_text, to_jsonable
from proxops.validation import InputError, require_choice

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = ["campaign_table", "default_workers", "run_campaign", "write_campaign"]

Task = Callable[[dict[str, Any]], Mapping[str, Any]]
_Outcome = tuple[dict[str, Any], str | None, str | None, float]  # result, error, traceback, wall
_CANCELLED = "Cancelled: the campaign was stopped before this case ran"


def default_workers() -> int:
    """The number of CPUs this process may use (``os.cpu_count()`` where affinity is unknown)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # macOS, Windows
        return max(1, os.cpu_count() or 1)


def _execute(task: Task, case: dict[str, Any]) -> _Outcome:
    """Run one case; never raises an ``Exception`` (module level: runs in worker processes)."""
    t0 = time.perf_counter()
    try:
        out = task(dict(case))
        if not isinstance(out, Mapping):
            raise TypeError(f"task returned {type(out).__name__}, expected a dict")
        return dict(out), None, None, time.perf_counter() - t0
    except Exception as exc:
        return {}, f"{type(exc).__name__}: {exc}", traceback.format_exc(), time.perf_counter() - t0


def _failure(exc: BaseException, what: str = "") -> _Outcome:
    tb = "".join(traceback.format_exception(exc))
    return {}, f"{type(exc).__name__}: {what}{exc}", tb, float("nan")


def _ignore_sigint() -> None:  # worker initializer: Ctrl-C is handled by the parent only
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from proxops.numerics.compile_notice import install_from_environment

    install_from_environment()  # a first use compiles in the workers too: say so


# ---------------------------------------------------------------------------------------------
# back ends: each calls done(i, outcome) as cases finish and returns when all are done/stopped


def _run_inline(task, cases, done, stop) -> None:
    for i, case in enumerate(cases):
        if stop():
            return
        done(i, _execute(task, case))


def _run_pool(task, cases, workers, ctx, done, stop) -> None:
    pending = deque(range(len(cases)))
    suspects: list[int] = []  # in flight when a worker died: re-run alone
    while pending or suspects:
        if stop():
            return
        if suspects:
            i = suspects.pop(0)
            with ProcessPoolExecutor(1, mp_context=ctx, initializer=_ignore_sigint) as ex:
                try:
                    outcome = ex.submit(_execute, task, cases[i]).result()
                except BrokenProcessPool as exc:
                    outcome = _failure(exc, "the worker process died running this case: ")
                except Exception as exc:
                    outcome = _failure(exc)
            done(i, outcome)
            continue
        ex = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_ignore_sigint)
        inflight: dict[Any, int] = {}
        clean = False
        try:
            while pending or inflight:
                while pending and len(inflight) < 2 * workers and not stop():
                    i = pending.popleft()
                    inflight[ex.submit(_execute, task, cases[i])] = i
                if not inflight:
                    break
                finished, _ = wait(inflight, timeout=0.5, return_when=FIRST_COMPLETED)
                broken = False
                for fut in finished:
                    i = inflight.pop(fut)
                    try:
                        done(i, fut.result())
                    except BrokenProcessPool:
                        broken = True
                        suspects.append(i)
                    except Exception as exc:  # e.g. the result could not be pickled
                        done(i, _failure(exc))
                if broken:
                    suspects.extend(inflight.values())
                    inflight.clear()
                    break
            clean = True
        finally:
            if not clean:  # KeyboardInterrupt or a bug: do not leave workers running
                for proc in list(getattr(ex, "_processes", {}).values()):
                    proc.terminate()
            ex.shutdown(wait=clean, cancel_futures=True)
        suspects.sort()


def _run_dask(task, cases, scheduler, done, stop) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dask is a test dependency
        raise InputError("scheduler", scheduler, "needs dask[distributed] (pip install "
                         "'proxops[dask]')") from exc
    own = isinstance(scheduler, str)
    client = Client(scheduler) if own else scheduler
    try:
        futures = client.map(_execute, [task] * len(cases), cases, pure=False)
        index = {fut.key: i for i, fut in enumerate(futures)}
        for fut in as_completed(futures):
            i = index[fut.key]
            try:
                outcome = fut.result()
            except Exception as exc:  # KilledWorker, deserialisation errors, ...
                outcome = _failure(exc)
            done(i, outcome)
            if stop():
                client.cancel([f for f in futures if not f.done()])
                return
    finally:
        if own:
            client.close()


# ---------------------------------------------------------------------------------------------
# the entry point


def run_campaign(
    task: Task,
    cases: Sequence[Mapping[str, Any]],
    *,
    workers: int | None = None,
    scheduler: Any = None,
    out_dir: str | os.PathLike[str] | None = None,
    progress: bool = True,
    mp_context: str = "spawn",
    description: str = "campaign",
) -> list[dict[str, Any]]:
    """Run ``task(case)`` for every case; return one record per case in case order.

    See the module docstring for the record layout, the back ends and the output files.
    ``scheduler`` is a Dask scheduler address (``"tcp://127.0.0.1:8786"``) or a
    ``distributed.Client``; ``workers`` is ignored then.
    """
    if not callable(task):
        raise InputError("task", task, "must be a callable taking a dict and returning a dict")
    if isinstance(cases, Mapping) or not isinstance(cases, Sequence):
        raise InputError("cases", type(cases).__name__, "must be a list of dicts")
    for i, case in enumerate(cases):
        if not isinstance(case, Mapping):
            raise InputError(f"cases[{i}]", case, "must be a dict of parameters")
    case_list = [dict(c) for c in cases]
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int | np.integer) or workers < 1
    ):
        raise InputError("workers", workers, "must be an integer >= 1 or None")
    require_choice("mp_context", mp_context, ("spawn", "forkserver"))
    n_workers = int(workers) if workers is not None else default_workers()
    mode = "dask" if scheduler is not None else ("inline" if n_workers == 1 else "processes")
    if mode != "inline":
        _check_picklable(task, case_list)

    outcomes: dict[int, _Outcome] = {}
    t0 = time.perf_counter()
    n_failed = 0
    with Progress(max(len(case_list), 1), description=description, unit="cases", scale=1.0,
                  fields={"failed": "failed {}"}, quiet=not progress) as prog:

        def done(i: int, outcome: _Outcome) -> None:
            nonlocal n_failed
            outcomes[i] = outcome
            n_failed += outcome[1] is not None
            prog.update(len(outcomes), failed=n_failed)

        def stop() -> bool:
            return prog.stop_requested

        if not case_list:
            pass
        elif mode == "inline":
            _run_inline(task, case_list, done, stop)
        elif mode == "processes":
            ctx = multiprocessing.get_context(mp_context)
            _run_pool(task, case_list, min(n_workers, len(case_list)), ctx, done, stop)
        else:
            _run_dask(task, case_list, scheduler, done, stop)
    wall = time.perf_counter() - t0

    records = []
    for i, case in enumerate(case_list):
        result, error, tb, wall_s = outcomes.get(i, ({}, _CANCELLED, None, float("nan")))
        records.append({"case_index": i, "params": case, "result": result, "error": error,
                        "traceback": tb, "wall_s": wall_s})
    if out_dir is not None:
        info = {"mode": mode, "workers": None if mode == "dask" else n_workers,
                "scheduler": scheduler if isinstance(scheduler, str) else None, "wall_s": wall}
        write_campaign(out_dir, records, info)
    return records


def _check_picklable(task: Task, cases: list[dict[str, Any]]) -> None:
    try:
        pickle.dumps(task)
    except Exception as exc:
        raise InputError("task", getattr(task, "__qualname__", task), "must be a module-level "
                         "function (picklable by reference) to run in worker processes; use "
                         "workers=1 for lambdas and local functions") from exc
    for i, case in enumerate(cases):
        try:
            pickle.dumps(case)
        except Exception as exc:
            raise InputError(f"cases[{i}]", case, f"must be picklable ({exc})") from exc


# ---------------------------------------------------------------------------------------------
# output files


def _flatten(d: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        elif v is None or isinstance(v, bool | int | float | str | np.generic):
            out[key] = v.item() if isinstance(v, np.generic) else v
        elif isinstance(v, np.ndarray) and v.ndim == 0:
            out[key] = v.item()
    return out


def campaign_table(records: Sequence[Mapping[str, Any]]) -> pa.Table:
    """One row per case: ``case_index``, ``error``, ``wall_s``, ``param.*``, ``result.*``."""
    import pyarrow as pa

    rows = []
    for r in records:
        row = {"case_index": r["case_index"], "error": r["error"], "wall_s": r["wall_s"]}
        row.update(_flatten(r["params"], "param."))
        row.update(_flatten(r["result"], "result."))
        rows.append(row)
    names: list[str] = []
    for row in rows:
        names.extend(k for k in row if k not in names)
    columns = {}
    for name in names:
        values = [row.get(name) for row in rows]
        try:
            columns[name] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: keep them readable
            columns[name] = pa.array([None if v is None else str(v) for v in values])
    return pa.table(columns) if columns else pa.table({"case_index": pa.array([], pa.int64())})


def write_campaign(
    out_dir: str | os.PathLike[str],
    records: Sequence[Mapping[str, Any]],
    info: Mapping[str, Any] | None = None,
) -> tuple[Path, Path]:
    """Write ``campaign.json`` and ``campaign.parquet`` into ``out_dir``; return both paths."""
    import pyarrow.parquet as pq

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        **dict(info or {}),
        "n_cases": len(records),
        "n_failed": sum(r["error"] is not None for r in records),
        "records": list(records),
    }
    json_path = atomic_write_text(out / "campaign.json",
                                  json.dumps(to_jsonable(doc), indent=1, allow_nan=False) + "\n")
    table = campaign_table(records)
    pq_path = atomic_write_bytes(out / "campaign.parquet", lambda p: pq.write_table(table, p))
    return json_path, pq_path
