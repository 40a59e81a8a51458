"""The run folder: one directory per run holding everything it produced.

Layout (``RunFolder(path)`` creates the directory, ``figures/`` and ``checkpoints/``)::

    <run>/
      config.toml          resolved configuration (tomli-w; ``None`` values are omitted)
      summary.json         headline metrics (numpy types converted, NaN/inf -> null)
      timeseries.parquet   per-step records (see :mod:`proxops.sim.recorder`)
      figures/*.png        figures
      report.html          self-contained report (written by :mod:`proxops.report.html`)
      checkpoints/         checkpoints of long runs (see :mod:`proxops.sim.checkpoint`)

Every writer writes to a temporary file in the same directory and renames it into place, so a
reader never sees a half-written file; files get the mode ``0666 & ~umask`` like any file the
user creates (not ``mkstemp``'s 0600). :func:`to_jsonable` is the one conversion of numpy
values to JSON-ready Python values used by the summary, the checkpoints and the campaign tables.

The run-folder rule, one for every run and sweep (use :meth:`RunFolder.new` for a run and
:func:`output_dir` for a sweep; the CLI's ``--out`` / ``--overwrite`` / ``--resume`` map onto
them):

* a new run refuses a folder that already holds files, with a message naming ``--resume``
  (where the command has it) and ``--overwrite``; ``overwrite=True`` empties it first;
* outputs appear atomically and ``summary.json`` is written **last**
  (:meth:`RunFolder.write_outputs` defers a first Ctrl-C until they are all written), so a
  summary never describes figures or a report that are missing;
* a sweep that fails before writing anything leaves no (empty) folder behind.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import signal
import tempfile
import threading
import tomllib
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from proxops.validation import InputError

__all__ = [
    "RunFolder",
    "RunInterrupted",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_writable_dir",
    "claim_output_dir",
    "deferred_sigint",
    "file_mode",
    "output_dir",
    "to_jsonable",
    "to_tomlable",
]


# ---------------------------------------------------------------------------------------------
# conversions


def to_jsonable(obj: Any, *, nan: Any = None) -> Any:
    """Return ``obj`` with numpy types, tuples, sets and paths turned into plain JSON values.

    Non-finite floats (NaN, +-inf) become ``nan`` (default ``None`` -> JSON ``null``). Mapping
    keys are turned into strings. Unknown objects fail with :class:`InputError`.
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        x = float(obj)
        return x if math.isfinite(x) else nan
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(obj.real, nan=nan), to_jsonable(obj.imag, nan=nan)]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "OUSV":
            return [to_jsonable(x, nan=nan) for x in obj.tolist()]
        return to_jsonable(obj.tolist(), nan=nan)
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v, nan=nan) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        items = sorted(obj, key=repr) if isinstance(obj, set | frozenset) else obj
        return [to_jsonable(x, nan=nan) for x in items]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, np.datetime64 | np.timedelta64):
        return str(obj)
    raise InputError("value", obj, f"cannot be converted to JSON (type {type(obj).__name__})")


def to_tomlable(obj: Any) -> Any:
    """Return ``obj`` as values tomli-w accepts: like :func:`to_jsonable`, ``None`` dropped.

    TOML has no null: keys whose value is ``None`` are omitted, ``None`` inside a list fails.
    Non-finite floats are kept (TOML has ``nan`` and ``inf``).
    """
    if obj is None:
        raise InputError("config", obj, "TOML has no null: None is only allowed as a table value")
    if isinstance(obj, float | np.floating):
        return float(obj)
    if isinstance(obj, Mapping):
        return {str(k): to_tomlable(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, np.ndarray):
        return [to_tomlable(x) for x in obj.tolist()]
    if isinstance(obj, list | tuple):
        return [to_tomlable(x) for x in obj]
    return to_jsonable(obj)


# ---------------------------------------------------------------------------------------------
# atomic writes


_UMASK_LOCK = threading.Lock()


def file_mode() -> int:
    """``0o666 & ~umask``: the mode an ordinary new file gets (read back without changing it)."""
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes | Callable[[Path], None]) -> Path:
    """Write ``data`` (bytes, or a function writing to a given path) to ``path`` atomically.

    The data goes to a temporary file in the destination directory, is flushed to disk, then
    replaces ``path`` with ``os.replace``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        if callable(data):
            os.close(fd)
            data(tmp)
        else:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        with open(tmp, "rb+") as fh:  # make the content durable before the rename
            os.fsync(fh.fileno())
        os.chmod(tmp, file_mode())  # mkstemp makes 0600: respect the umask instead
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


# ---------------------------------------------------------------------------------------------
# the run-folder rule


class RunInterrupted(Exception):
    """Raised after a run was stopped by Ctrl-C and kept what it computed (the CLI exits 130).

    ``path`` is the run folder, ``resume`` the command that continues it (or ``None``)."""

    def __init__(self, path: str | os.PathLike[str], resume: str | None = None) -> None:
        self.path = Path(path)
        self.resume = resume
        super().__init__(f"interrupted; what was computed is in {self.path}")


def check_writable_dir(field: str, path: str | os.PathLike[str]) -> Path:
    """Fail (naming ``field``) unless ``path`` is a directory that exists and is writable, or
    can be created (its nearest existing ancestor is a writable directory)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(field, str(p), "must be a directory, found a file")
    probe = p
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(field, str(p), f"cannot be created: {probe} is not a directory")
    try:  # a real write: os.access says yes to root everywhere (even on /proc)
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        what = ("is not writable" if probe == p
                else f"cannot be created ({probe} is not writable)")
        raise InputError(field, str(p), f"{what}: {exc.strerror or exc}") from None
    return p


def _claim(path: Path, field: str, overwrite: bool, resume: bool) -> None:
    """The refusal of an existing, non-empty output folder (or its emptying with overwrite)."""
    from proxops.sim.lock import LOCK_NAME, held, in_use_error

    check_writable_dir(field, path)
    holder = held(path) if path.is_dir() else None
    if holder is not None:  # another process writes there: neither refill nor empty it
        raise in_use_error(field, path, holder)
    if path.is_dir() and any(c.name != LOCK_NAME for c in path.iterdir()):
        if not overwrite:
            hint = ("continue it with --resume, " if resume else "")
            raise InputError(field, str(path), f"already holds results: {hint}replace them "
                             "with --overwrite, or choose another folder")
        for child in path.iterdir():
            if child.name == LOCK_NAME:  # ours, or a stale one taken over by acquire
                continue
            if child.is_dir() and not child.is_symlink():
                shutil.rmtree(child)
            else:
                child.unlink()


def claim_output_dir(path: str | os.PathLike[str], *, overwrite: bool = False,
                     resume: bool = False, field: str = "--out") -> Path:
    """The run-folder rule without creating anything: refuse a folder that already holds
    files (naming ``--resume`` when the command has it, and ``--overwrite``), or empty it
    with ``overwrite``. For commands that hand the folder to a scenario writing it later."""
    p = Path(path)
    _claim(p, field, overwrite, resume)
    return p


@contextlib.contextmanager
def output_dir(path: str | os.PathLike[str], *, overwrite: bool = False,
               field: str = "out", resume: bool = False) -> Iterator[Path]:
    """The output folder of a sweep: refused if it holds files (unless ``overwrite``, or
    ``resume``: the folder of a campaign being continued, kept as it is), created on entry,
    and removed again if the body fails before anything was written into it."""
    p = Path(path)
    if not resume:
        _claim(p, field, overwrite, resume=False)
    existed = p.exists()
    p.mkdir(parents=True, exist_ok=True)
    try:
        yield p
    except BaseException:
        if not existed and p.is_dir() and not any(p.iterdir()):
            p.rmdir()
        raise


@contextlib.contextmanager
def deferred_sigint(message: str = "writing the outputs; Ctrl-C again to abort") -> Iterator[
        dict[str, bool]]:
    """Hold a first Ctrl-C until the block ends (main thread only); a second one aborts.

    Yields a dict whose ``"interrupted"`` entry tells whether a Ctrl-C arrived; the caller
    decides what to do after the block (the outputs are complete by then).
    """
    state = {"interrupted": False}
    if threading.current_thread() is not threading.main_thread():
        yield state
        return

    def handler(signum: int, frame: Any) -> None:
        if state["interrupted"]:
            raise KeyboardInterrupt
        state["interrupted"] = True
        import sys

        print(f"proxops: {message}", file=sys.stderr, flush=True)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield state
    finally:
        signal.signal(signal.SIGINT, previous)


# ---------------------------------------------------------------------------------------------
# the run folder


class RunFolder:
    """One run's output directory (see the module docstring for the layout).

    ``RunFolder(path)`` creates ``path``, ``figures/`` and ``checkpoints/`` unless
    ``create=False`` (for reading an existing run, which must then exist).
    """

    CONFIG = "config.toml"
    SUMMARY = "summary.json"
    TIMESERIES = "timeseries.parquet"
    REPORT = "report.html"
    FIGURES = "figures"
    CHECKPOINTS = "checkpoints"

    def __init__(self, path: str | os.PathLike[str], *, create: bool = True) -> None:
        self.path = Path(path)
        if create:
            if self.path.exists() and not self.path.is_dir():
                raise InputError("path", str(self.path), "must be a directory, found a file")
            self.figures_dir.mkdir(parents=True, exist_ok=True)
            self.checkpoints_dir.mkdir(parents=True, exist_ok=True)
        elif not self.path.is_dir():
            raise InputError("path", str(self.path), "must be an existing run folder")

    @classmethod
    def new(cls, path: str | os.PathLike[str], *, overwrite: bool = False,
            resume: bool = False, field: str = "out") -> RunFolder:
        """A folder for a new run: refused when ``path`` already holds files (the message
        names ``--resume`` when the command has it, and ``--overwrite``); with ``overwrite``
        its contents are removed first. ``RunFolder(path)`` keeps the old, permissive
        behaviour for callers that manage the folder themselves."""
        _claim(Path(path), field, overwrite, resume)
        return cls(path)

    def write_outputs(self, summary: Mapping[str, Any], writers: Iterable[Callable[[], Any]],
                      *, required_keys: Iterable[str] = ()) -> bool:
        """Run every output writer, then write ``summary.json`` last.

        A first Ctrl-C during the writes is held until they are done (see
        :func:`deferred_sigint`); returns whether one arrived. An exception in a writer
        propagates before the summary is written, so ``summary.json`` never describes outputs
        that are missing. The summary's keys are checked before any writer runs.
        """
        missing = [k for k in required_keys if k not in summary]
        if missing:
            raise InputError("summary", sorted(summary), f"missing required keys: {missing}")
        with deferred_sigint() as state:
            for write in writers:
                write()
            self.write_summary(summary, required_keys=required_keys)
        return state["interrupted"]

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def __fspath__(self) -> str:
        return os.fspath(self.path)

    # paths
    @property
    def config_path(self) -> Path:
        return self.path / self.CONFIG

    @property
    def summary_path(self) -> Path:
        return self.path / self.SUMMARY

    @property
    def timeseries_path(self) -> Path:
        return self.path / self.TIMESERIES

    @property
    def report_path(self) -> Path:
        return self.path / self.REPORT

    @property
    def figures_dir(self) -> Path:
        return self.path / self.FIGURES

    @property
    def checkpoints_dir(self) -> Path:
        return self.path / self.CHECKPOINTS

    def figure_path(self, name: str) -> Path:
        """Path of figure ``name`` in ``figures/`` (``.png`` appended if no suffix is given)."""
        if not name or Path(name).name != name:
            raise InputError("name", name, "must be a plain file name (no directories)")
        p = self.figures_dir / name
        return p if p.suffix else p.with_suffix(".png")

    def figures(self) -> list[Path]:
        """The PNG figures in ``figures/``, sorted by name."""
        return sorted(self.figures_dir.glob("*.png"))

    # config
    def write_config(self, config: Mapping[str, Any]) -> Path:
        """Write the resolved config as TOML (``None`` values omitted; see :func:`to_tomlable`)."""
        import tomli_w

        if not isinstance(config, Mapping):
            raise InputError("config", config, "must be a mapping (dict)")
        return atomic_write_text(self.config_path, tomli_w.dumps(to_tomlable(config)))

    def read_config(self) -> dict[str, Any]:
        """Read ``config.toml``."""
        with open(self.config_path, "rb") as fh:
            return tomllib.load(fh)

    # summary
    def write_summary(
        self, summary: Mapping[str, Any], *, required_keys: Iterable[str] = ()
    ) -> Path:
        """Write ``summary.json``; fail with :class:`InputError` if a required key is missing."""
        if not isinstance(summary, Mapping):
            raise InputError("summary", summary, "must be a mapping (dict)")
        missing = [k for k in required_keys if k not in summary]
        if missing:
            raise InputError("summary", sorted(summary), f"missing required keys: {missing}")
        text = json.dumps(to_jsonable(summary), indent=2, allow_nan=False)
        return atomic_write_text(self.summary_path, text + "\n")

    def read_summary(self) -> dict[str, Any]:
        """Read ``summary.json`` (nulls come back as ``None``)."""
        return json.loads(self.summary_path.read_text(encoding="utf-8"))

    # time series
    def write_timeseries(self, data: Any, *, units: Mapping[str, str] | None = None) -> Path:
        """Write ``timeseries.parquet`` from a :class:`~proxops.sim.recorder.Recorder`, a
        ``pyarrow.Table`` or a mapping of equal-length arrays."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        from proxops.sim.recorder import Recorder, columns_to_table

        if isinstance(data, Recorder):
            return data.write_parquet(self.timeseries_path)
        if isinstance(data, pa.Table):
            table = data
        elif isinstance(data, Mapping):
            table = columns_to_table(data, units=units)
        else:
            raise InputError("data", type(data).__name__,
                             "must be a Recorder, a pyarrow.Table or a mapping of arrays")
        return atomic_write_bytes(self.timeseries_path,
                                  lambda p: pq.write_table(table, p, compression="zstd"))

    def read_timeseries(self) -> dict[str, np.ndarray]:
        """Read ``timeseries.parquet`` as a dict of arrays (array fields reassembled)."""
        from proxops.sim.recorder import read_parquet

        return read_parquet(self.timeseries_path)

    # report
    def write_report(self, html: str) -> Path:
        """Write ``report.html`` (normally via :func:`proxops.report.html.build_report`)."""
        return atomic_write_text(self.report_path, html)
