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

Checkpoints and resume (``checkpoint_dir``): each finished case's outcome is written, as soon
as it arrives in this process, to ``<checkpoint_dir>/checkpoints/`` (:data:`CHECKPOINTS`)::

    campaign-inputs.json     the campaign's description and every case's parameters (JSON)
    ckpt-000000000007.json   case 7's result, error, traceback and wall time
    ckpt-000000000007.npz    (the :mod:`proxops.sim.checkpoint` format: exact floats, arrays,
                              tuples; the record's ``config_hash`` is the case's hash)

A campaign that dies midway (a kill, a crash, Ctrl-C, a lost client under Dask) thus keeps
every case it finished; a new campaign over the folder replaces them. ``resume=True`` runs
the same campaign again over that folder: it first compares the description and every case
with ``campaign-inputs.json`` and refuses a difference with an
:class:`~proxops.validation.InputError` naming the first differing field
(``cases[3].scenario.controller.dt_s = 60.0: ...``) before any case runs; then the finished
cases are read back instead of run, and the others (never started, cancelled, or failed: an
error may be transient, e.g. a killed worker) run. The records returned are those of an
uninterrupted run (a read-back case keeps the wall time it was measured with).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import pickle
import signal
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from proxops.sim.checkpoint import config_hash, load_checkpoint, save_checkpoint
from proxops.sim.lock import acquire as acquire_lock
from proxops.sim.lock import release as release_lock
from proxops.sim.progress import Progress
from proxops.sim.results import atomic_write_bytes, atomic_write_text, to_jsonable
from proxops.validation import InputError, require_choice

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = ["CHECKPOINTS", "MANIFEST", "campaign_table", "check_resumable", "default_workers",
           "resume_refusal", "run_campaign", "set_command", "write_campaign"]

CHECKPOINTS = "checkpoints"
"""Sub-folder of ``checkpoint_dir`` holding the finished cases' records."""
MANIFEST = "campaign-inputs.json"
"""The file (in :data:`CHECKPOINTS`) naming the campaign and every case's parameters."""
_MANIFEST_FORMAT = "proxops.campaign-inputs"
_MANIFEST_VERSION = 1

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


_WORKER_TIMER: Any = None  # a Dask worker process's CompileTimer (installed by its first case)
COMPILE_REPORT_S = 1.0
"""A Dask worker's compilation during one case is reported on the client from this long."""


def _execute_on_worker(task: Task, case: dict[str, Any]) -> tuple[_Outcome, float, str]:
    """:func:`_execute` on a Dask worker, with the seconds numba spent compiling during the
    case and the worker's name (its own output goes to its log, not to the client)."""
    global _WORKER_TIMER
    if _WORKER_TIMER is None:
        from proxops.numerics.compile_notice import CompileTimer

        _WORKER_TIMER = CompileTimer().install()
    _WORKER_TIMER.take()
    outcome = _execute(task, case)
    try:
        from distributed import get_worker

        name = str(get_worker().address)
    except (ImportError, ValueError):
        name = f"pid {os.getpid()}"
    return outcome, _WORKER_TIMER.take(), name


def _say(text: str) -> None:
    print(f"proxops: {text}", file=sys.stderr, flush=True)


_FINGERPRINT: dict[str, str] | None = None


def code_fingerprint() -> dict[str, str]:
    """What the results depend on besides the inputs: the proxops version and the SHA-256 of
    its ``*.py`` and ``*.toml`` files, and the numba, numpy and Python versions (computed once
    per process; module level: Dask runs it on every worker)."""
    global _FINGERPRINT
    if _FINGERPRINT is None:
        import hashlib
        import platform

        import numba

        import proxops

        root = Path(proxops.__file__).resolve().parent
        digest = hashlib.sha256()
        for path in sorted(p for ext in ("*.py", "*.toml") for p in root.rglob(ext)):
            digest.update(path.relative_to(root).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
        _FINGERPRINT = {"proxops": proxops.__version__, "sources": digest.hexdigest()[:16],
                        "numba": numba.__version__, "numpy": np.__version__,
                        "python": platform.python_version()}
    return _FINGERPRINT


def _dask_client(scheduler: Any) -> tuple[Any, bool]:
    """A connected ``distributed.Client`` and whether this call opened it."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is a test dependency
        raise InputError("scheduler", scheduler, "needs dask[distributed] (pip install "
                         "'proxops[dask]')") from exc
    own = isinstance(scheduler, str)
    return (Client(scheduler) if own else scheduler), own


def _check_workers(client: Any, scheduler: Any) -> None:
    """Refuse a cluster whose workers run other code than this process (a worker with another
    proxops runs other code silently): every connected worker's :func:`code_fingerprint`
    must equal ours. Workers that join later are not checked."""
    mine = code_fingerprint()
    theirs = client.run(code_fingerprint)
    for worker, fp in sorted(theirs.items()):
        if fp != mine:
            diff = ", ".join(f"{k} {fp.get(k)} (here {v})" for k, v in mine.items()
                             if fp.get(k) != v)
            where = scheduler if isinstance(scheduler, str) else str(scheduler)
            raise InputError("scheduler", where, f"worker {worker} runs other software: "
                             f"{diff}; install the same proxops, numba, numpy and Python on "
                             "every worker (docs/CLUSTER.md, step 1)")


def _run_dask(task, cases, client, done, stop) -> None:
    from distributed import as_completed

    from proxops.numerics.compile_notice import ENV

    notice = os.environ.get(ENV) == "1"  # set by the CLI unless --quiet
    reported: set[str] = set()
    futures = client.map(_execute_on_worker, [task] * len(cases), cases, pure=False)
    if notice:
        n = len(client.scheduler_info().get("workers", {}))
        _say(f"{len(cases)} cases sent to the Dask scheduler ({n} workers now); a worker "
             "whose numba cache is cold compiles the numerical kernels in its first case "
             "(a minute or more, said in the worker's log, not here: warm each worker "
             "first, docs/CLUSTER.md step 2); the compilation each worker reports back is "
             "printed here")
    index = {fut.key: i for i, fut in enumerate(futures)}
    for fut in as_completed(futures):
        i = index[fut.key]
        try:
            outcome, compile_s, worker = fut.result()
        except Exception as exc:  # KilledWorker, deserialisation errors, ...
            outcome, compile_s, worker = _failure(exc), 0.0, ""
        if notice and compile_s >= COMPILE_REPORT_S and worker not in reported:
            reported.add(worker)
            _say(f"Dask worker {worker} spent {compile_s:.0f} s of a case compiling "
                 "numerical kernels (a cold numba cache there; its next cases load them "
                 "from it)")
        done(i, outcome)
        if stop():
            client.cancel([f for f in futures if not f.done()])
            return


# ---------------------------------------------------------------------------------------------
# checkpoints of finished cases (see the module docstring)


def _short(value: Any, width: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def _first_difference(new: Any, old: Any, where: str) -> tuple[str, Any, Any] | None:
    """The first path at which two JSON trees differ, with both values (``None``: equal)."""
    if isinstance(new, dict) and isinstance(old, dict):
        for k in list(new) + [k for k in old if k not in new]:
            if k not in old or k not in new:
                return f"{where}.{k}", new.get(k, "<absent>"), old.get(k, "<absent>")
            d = _first_difference(new[k], old[k], f"{where}.{k}")
            if d is not None:
                return d
        return None
    if isinstance(new, list) and isinstance(old, list) and len(new) == len(old):
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            d = _first_difference(a, b, f"{where}[{i}]")
            if d is not None:
                return d
        return None
    return None if new == old else (where, new, old)


def check_resumable(folder: str | os.PathLike[str], field: str = "resume") -> Path:
    """Fail (``field = folder: rule``) unless ``folder`` holds a campaign's checkpoints."""
    path = Path(folder) / CHECKPOINTS / MANIFEST
    if not path.is_file():
        raise InputError(field, str(folder), f"holds no campaign to resume (no {CHECKPOINTS}/"
                         f"{MANIFEST}: not a proxops sweep folder, or one written before "
                         "campaigns kept checkpoints); start it again with --out")
    return path


_COMMAND: list[str] | None = None

# resolved checkpoint folder -> cases read back by the last run_campaign over it (this
# process); write_campaign into that folder records it as "resumed_cases"
_READ_BACK: dict[Path, int] = {}


def set_command(argv: Sequence[str] | None) -> None:
    """Record the ``proxops`` arguments that started this process's campaigns (set by
    ``proxops.cli.main``; a resume refused for other inputs quotes them)."""
    global _COMMAND
    _COMMAND = None if argv is None else [str(a) for a in argv]


def _command_line() -> str:
    """The command that started the campaign: ``proxops ...`` as recorded by
    :func:`set_command`, else this process's command line (the program by its name)."""
    import shlex

    if _COMMAND is not None:
        return shlex.join(["proxops", *_COMMAND])
    argv = [Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python", *sys.argv[1:]]
    return shlex.join(argv)


# options that do not make the campaign (where and how it runs): never a resume's difference
_RUN_OPTIONS = frozenset({"--out", "--resume", "--overwrite", "--workers", "--scheduler",
                          "--quiet"})


def _options(argv: Sequence[str]) -> tuple[list[str], dict[str, str | None]]:
    """The words before the first option (``sweep nrho-mc``) and the options of a ``proxops``
    command (``--cases 4`` / ``--cases=4`` -> ``{"--cases": "4"}``, a switch -> None)."""
    words: list[str] = []
    opts: dict[str, str | None] = {}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("--"):
            name, eq, value = a.partition("=")
            if eq:
                opts[name] = value
            elif i + 1 < len(argv) and not argv[i + 1].startswith("--"):
                opts[name] = argv[i + 1]
                i += 1
            else:
                opts[name] = None
        elif not opts:
            words.append(a)
        i += 1
    return words, opts


def _flag_difference(started: str) -> tuple[str, str | None, str | None] | None:
    """The first option by which this ``proxops`` command (:func:`set_command`) differs from
    the one that ``started`` the campaign (``(flag, here, there)``, None for a missing
    option or a switch), ignoring where and how the cases run (:data:`_RUN_OPTIONS`);
    None when not run from the command line, or when the options are the same."""
    import shlex

    if _COMMAND is None:
        return None
    try:
        old = shlex.split(started)
    except ValueError:
        return None
    if not old or Path(old[0]).name != "proxops":
        return None
    w_old, o_old = _options(old[1:])
    w_new, o_new = _options(_COMMAND)
    if w_old != w_new:
        return None
    for flag in [*o_new, *(f for f in o_old if f not in o_new)]:
        if flag in _RUN_OPTIONS:
            continue
        here, there = o_new.get(flag, "<absent>"), o_old.get(flag, "<absent>")
        if here != there:
            return flag, here, there
    return None


def resume_refusal(field: str, value: Any, rule: str, campaign: Path, started: str) -> InputError:
    """A resume's refusal: from the command line, naming the first option that differs from
    the command that started the campaign (``--cases = '4': ...``) with the runner's own
    difference in brackets; else (or when the options are the same, e.g. a scenario file
    edited since) the runner's field (``cases[0].scenario.controller.dt_s = 600.0: ...``)."""
    again = f"resume with the options the campaign was started with ({started})"
    diff = _flag_difference(started)
    if diff is None:
        return InputError(field, value, f"{rule}: {again}")
    flag, here, there = diff
    was = (f"started without {flag}" if there == "<absent>" else
           f"started with {flag}" + ("" if there is None else f" {there}"))
    inner = f"{field} = {_short(value)}: {rule}"
    if here == "<absent>":
        return InputError("--resume", str(campaign), f"this command has no {flag}, the "
                          f"campaign in it was {was} ({inner}): {again}")
    return InputError(flag, True if here is None else here,
                      f"differs from the campaign in {campaign}, {was} ({inner}): {again}")


class _CaseStore:
    """The finished cases of one campaign on disk: the manifest, then one record per case."""

    def __init__(self, folder: Path, description: str, cases: list[dict[str, Any]]) -> None:
        self.folder = folder / CHECKPOINTS
        self.campaign = folder
        self.description = description
        self.inputs = []
        for i, case in enumerate(cases):
            try:
                self.inputs.append(to_jsonable(case, nan="NaN"))
            except InputError as exc:
                raise InputError(f"cases[{i}]", _short(case), "must be JSON-able to be "
                                 f"checkpointed ({exc.rule})") from None
        self.hashes = [config_hash(c) for c in cases]
        self.warned = False

    def start(self) -> None:
        """A new campaign: write the manifest (the checkpoints of an earlier campaign in the
        folder are removed first, as its other outputs are replaced; the CLI refuses such
        a folder before, unless --overwrite)."""
        manifest = self.folder / MANIFEST
        manifest.unlink(missing_ok=True)  # first: old records without it are never read
        for old in self.folder.glob("ckpt-*.*"):
            old.unlink()
        self.folder.mkdir(parents=True, exist_ok=True)
        doc = {"format": _MANIFEST_FORMAT, "version": _MANIFEST_VERSION,
               "description": self.description, "n_cases": len(self.inputs),
               "command": _command_line(), "case_hashes": self.hashes, "cases": self.inputs}
        atomic_write_text(manifest, json.dumps(doc, indent=1, allow_nan=False) + "\n")

    def verify(self) -> None:
        """A resume: the description and every case must equal the manifest's (before any
        case runs); the first difference is named."""
        path = check_resumable(self.campaign, "resume")
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("format") != _MANIFEST_FORMAT or doc.get("version") != _MANIFEST_VERSION:
            raise InputError("resume", str(self.campaign), f"{path.name} is not a version-"
                             f"{_MANIFEST_VERSION} {_MANIFEST_FORMAT} file")
        started = doc.get("command") or "not recorded"
        if not isinstance(self.description, str):
            raise InputError("description", self.description, "must be a string")
        if doc["description"] != self.description:
            if _COMMAND is not None:  # from the command line: the folder is the --resume
                raise InputError("--resume", str(self.campaign), f"holds a "
                                 f"{doc['description']!r} campaign, not "
                                 f"{self.description!r}: resume it with the command that "
                                 f"started it ({started})")
            raise InputError("campaign", self.description, f"the campaign in {self.campaign} "
                             f"is {doc['description']!r}: resume with the options the "
                             f"campaign was started with ({started})")
        if doc["n_cases"] != len(self.inputs):
            raise resume_refusal("cases", len(self.inputs), f"the campaign in {self.campaign} has "
                           f"{doc['n_cases']} cases", self.campaign, started)
        for i, (new, old) in enumerate(zip(self.hashes, doc["case_hashes"], strict=True)):
            if new != old:
                diff = _first_difference(self.inputs[i], doc["cases"][i], f"cases[{i}]")
                where, a, b = diff if diff is not None else (f"cases[{i}]", "?", "?")
                raise resume_refusal(where, a, f"differs from the campaign in {self.campaign} "
                               f"({_short(b)})", self.campaign, started)

    def finished(self) -> dict[int, _Outcome]:
        """The outcomes of the cases that ended without an error (read back, exact)."""
        out: dict[int, _Outcome] = {}
        for i, h in enumerate(self.hashes):
            path = self.folder / f"ckpt-{i:012d}.json"
            if not path.exists():
                continue
            st = load_checkpoint(path, config_hash=h).state
            if st["error"] is None:
                out[i] = (st["result"], None, st["traceback"], float(st["wall_s"]))
        return out

    def save(self, i: int, outcome: _Outcome) -> None:
        """Write case ``i``'s outcome (a result that cannot be stored is said once, not
        fatal: the case is then run again by a resume)."""
        result, error, tb, wall = outcome
        try:
            save_checkpoint(self.folder, {"result": result, "error": error, "traceback": tb,
                                          "wall_s": float(wall)},
                            step=i, config_hash=self.hashes[i], keep=0,
                            meta={"description": self.description})
        except (InputError, TypeError, ValueError, OSError) as exc:
            if not self.warned:
                self.warned = True
                print(f"proxops: case {i} of {self.description} could not be checkpointed "
                      f"({exc}); a resume runs it again", file=sys.stderr, flush=True)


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
    checkpoint_dir: str | os.PathLike[str] | None = None,
    resume: bool = False,
) -> list[dict[str, Any]]:
    """Run ``task(case)`` for every case; return one record per case in case order.

    See the module docstring for the record layout, the back ends, the output files and the
    checkpoints. ``scheduler`` is a Dask scheduler address (``"tcp://127.0.0.1:8786"``) or a
    ``distributed.Client``; ``workers`` is ignored then. ``checkpoint_dir`` (the campaign
    folder) keeps each finished case in its ``checkpoints/``; ``resume`` continues the
    campaign found there (the same ``description`` and cases, else :class:`InputError`).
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
    if not isinstance(resume, bool):
        raise InputError("resume", resume, "must be True or False")
    store = None
    if checkpoint_dir is not None:
        store = _CaseStore(Path(checkpoint_dir), description, case_list)
    elif resume:
        raise InputError("resume", resume, "needs checkpoint_dir (the campaign's folder)")

    client, own_client = None, False
    if mode == "dask":  # the cluster is checked before anything is written
        client, own_client = _dask_client(scheduler)
    locked = False
    try:
        if client is not None:
            _check_workers(client, scheduler)
        if checkpoint_dir is not None:  # one writer per campaign folder (sim.lock)
            acquire_lock(checkpoint_dir, "checkpoint_dir")
            locked = True
        outcomes, wall, read_back = _run_cases(task, case_list, store, resume, progress,
                                               description, checkpoint_dir, mode, n_workers,
                                               mp_context, client)
        if checkpoint_dir is not None:  # for the campaign.json a sweep writes itself
            _READ_BACK[Path(checkpoint_dir).resolve()] = read_back
    finally:
        if locked:
            release_lock(checkpoint_dir)
        if own_client:
            client.close()

    records = []
    for i, case in enumerate(case_list):
        result, error, tb, wall_s = outcomes.get(i, ({}, _CANCELLED, None, float("nan")))
        records.append({"case_index": i, "params": case, "result": result, "error": error,
                        "traceback": tb, "wall_s": wall_s})
    if out_dir is not None:
        info = {"mode": mode, "workers": None if mode == "dask" else n_workers,
                "scheduler": scheduler if isinstance(scheduler, str) else None, "wall_s": wall,
                "resumed_cases": read_back}
        write_campaign(out_dir, records, info)
    return records


def _run_cases(task, case_list, store, resume, progress, description, checkpoint_dir, mode,
               n_workers, mp_context, client) -> tuple[dict[int, _Outcome], float, int]:
    """The body of :func:`run_campaign`: read back (resume), run the rest, keep each case;
    returns the outcomes, the wall time and the number of cases read back."""
    outcomes: dict[int, _Outcome] = {}
    if store is not None and resume:
        store.verify()  # before any case runs: a different campaign is refused
        outcomes.update(store.finished())
        if progress:
            print(f"proxops: resuming {description} in {checkpoint_dir}: {len(outcomes)} of "
                  f"{len(case_list)} cases read back, {len(case_list) - len(outcomes)} to run",
                  file=sys.stderr, flush=True)
    elif store is not None:
        store.start()
    todo = [i for i in range(len(case_list)) if i not in outcomes]
    t0 = time.perf_counter()
    n_failed = 0

    def kept() -> str:
        return (f"{len(outcomes)} of {len(case_list)} cases are kept in {store.folder}: "
                f"continue with --resume {checkpoint_dir} (the same options)")

    try:
        with Progress(max(len(case_list), 1), description=description, unit="cases", scale=1.0,
                      fields={"failed": "failed {}"}, quiet=not progress) as prog:
            # the first update sets the start of the rate and ETA: the cases run now
            prog.update(len(outcomes), failed=0)

            def done(j: int, outcome: _Outcome) -> None:  # j: index into todo
                nonlocal n_failed
                i = todo[j]
                outcomes[i] = outcome
                n_failed += outcome[1] is not None
                if store is not None:
                    store.save(i, outcome)  # kept at once: a later crash does not lose it
                prog.update(len(outcomes), failed=n_failed)

            def stop() -> bool:
                return prog.stop_requested

            run_cases = [case_list[i] for i in todo]
            if not run_cases:
                pass
            elif mode == "inline":
                _run_inline(task, run_cases, done, stop)
            elif mode == "processes":
                ctx = multiprocessing.get_context(mp_context)
                _run_pool(task, run_cases, min(n_workers, len(run_cases)), ctx, done, stop)
            else:
                _run_dask(task, run_cases, client, done, stop)
    except KeyboardInterrupt:  # a second Ctrl-C: the finished cases are on disk
        if store is not None:
            print(f"proxops: {description} interrupted; {kept()}", file=sys.stderr, flush=True)
        raise
    wall = time.perf_counter() - t0
    missing = len(case_list) - len(outcomes)
    if store is not None and missing:
        print(f"proxops: {description} stopped with {missing} cases not run; {kept()}",
              file=sys.stderr, flush=True)
    return outcomes, wall, len(case_list) - len(todo)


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
    """Write ``campaign.json`` and ``campaign.parquet`` into ``out_dir``; return both paths.

    When ``out_dir`` is the ``checkpoint_dir`` of a :func:`run_campaign` of this process (every
    sweep's folder), ``campaign.json`` also says how many of its cases that run read back
    (``resumed_cases``: 0 for a new campaign), unless ``info`` gives it.
    """
    import pyarrow.parquet as pq

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    read_back = _READ_BACK.get(out.resolve())
    doc = {
        **({} if read_back is None else {"resumed_cases": read_back}),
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
