"""One writer per results folder: the lock file ``<folder>/.proxops.lock``.

Every ``proxops run`` and ``proxops sweep`` (and a resume of either) holds the lock of its
results folder for as long as it writes there (taken by ``proxops.cli.common.claim_folder``
and ``campaign_folder``), so that a second process (a second ``--resume DIR``, or a new run or
sweep into the same folder, with or without ``--overwrite``) is refused before it does any
work instead of running the same cases again, mixing its files with the first one's, or
emptying the folder under it.

The file holds the holder's process id, host name, start time and command (JSON), and the
holder keeps an exclusive ``flock`` on it while it runs. A lock is live when

* the ``flock`` is held (on this host the kernel releases it when the process dies, however
  it dies, so a ``kill -9`` leaves a stale file, never a stuck lock), or
* it names another host: that host's process cannot be checked from here, so it is refused
  with the way out (delete the file once that process has ended).

A stale lock (a file whose ``flock`` is free, written by a process of this host that is gone)
is taken over, and that is said on stderr. A process may take the lock of a folder it already
holds again (the CLI holds it around the campaign runner, which takes it too); it is released
when the last holder lets go.
"""

from __future__ import annotations

import atexit
import datetime as _dt
import errno
import json
import os
import socket
import sys
from pathlib import Path
from typing import Any

from proxops.validation import InputError

__all__ = ["LOCK_NAME", "acquire", "held", "in_use_error", "release", "release_all", "set_command"]

LOCK_NAME = ".proxops.lock"
"""The lock file's name inside the results folder."""

# resolved folder -> [fd, count, created_folder]
_HELD: dict[Path, list[Any]] = {}
_COMMAND: str | None = None

try:  # POSIX; elsewhere the lock falls back to the process-id check alone
    import fcntl
except ImportError:  # pragma: no cover - not on Linux/macOS
    fcntl = None  # type: ignore[assignment]


def set_command(command: str | None) -> None:
    """The command written into this process's lock files (quoted by a refused second one)."""
    global _COMMAND
    _COMMAND = command


def _host() -> str:
    return socket.gethostname()


def _pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (signal 0 probes without sending)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _read(fd: int) -> dict[str, Any]:
    """The holder's record in an open lock file ({} when empty or unreadable)."""
    os.lseek(fd, 0, os.SEEK_SET)
    raw = b""
    while chunk := os.read(fd, 65536):
        raw += chunk
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return {}
    return doc if isinstance(doc, dict) else {}


def _describe(info: dict[str, Any]) -> str:
    pid, host = info.get("pid", "?"), info.get("host", "?")
    since = info.get("started_utc", "an unknown time")
    cmd = info.get("command") or "command not recorded"
    return f"process {pid} on host {host} (since {since}: {cmd})"


def _try_flock(fd: int) -> bool | None:
    """Take the exclusive flock without waiting: True taken, False held by another process,
    None when the file system does not support it."""
    if fcntl is None:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL, errno.EBADF):
            # no flock here (EBADF: NFS emulates it with a write lock on a read-only fd)
            return None
        raise
    return True


def held(folder: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The record of a live lock on ``folder`` held by another process, else None (no lock,
    a stale one, or one this process holds)."""
    folder = Path(folder)
    path = folder / LOCK_NAME
    if folder.resolve() in _HELD or not path.is_file():
        return None
    try:  # read-write: on NFS an exclusive flock needs a writable descriptor
        fd = os.open(path, os.O_RDWR)
    except PermissionError:
        fd = os.open(path, os.O_RDONLY)
    try:
        info = _read(fd)
        got = _try_flock(fd)
        if got is False:
            return info or {"pid": "?", "host": _host()}
        if info.get("host") not in (None, _host()):
            return info
        if got is None and isinstance(info.get("pid"), int) and _pid_alive(info["pid"]) \
                and info["pid"] != os.getpid():
            return info
        return None
    finally:
        os.close(fd)  # closing drops a flock taken only to probe


def in_use_error(field: str, folder: Path, info: dict[str, Any]) -> InputError:
    """The refusal of a folder whose lock ``info`` another process holds (or may hold)."""
    path = folder / LOCK_NAME
    if info.get("host") not in (None, _host()):
        return InputError(field, str(folder), f"is in use by {_describe(info)}: two processes "
                          "must not write one results folder; that host's process cannot be "
                          f"checked from {_host()}: if it has ended, delete {path} and run again")
    pid = info.get("pid", "?")
    return InputError(field, str(folder), f"is in use by {_describe(info)}: two processes must "
                      "not write one results folder; wait for it to end (or stop it: kill "
                      f"{pid}), then run again")


def acquire(folder: str | os.PathLike[str], field: str = "out") -> Path:
    """Take the lock of ``folder`` (created if missing) for this process.

    Refused with :class:`InputError` (``field = folder: is in use by process PID on host
    HOST ...``) when another process holds it; a stale lock is taken over (said on stderr).
    Returns the lock file's path. Re-entrant: each :func:`acquire` needs one :func:`release`.
    """
    folder = Path(folder)
    key = folder.resolve()
    if key in _HELD:
        _HELD[key][1] += 1
        return folder / LOCK_NAME
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_NAME
    for _attempt in range(5):
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            got = _try_flock(fd)
            info = _read(fd)
            if got is False:
                raise in_use_error(field, folder, info or {"pid": "?", "host": _host()})
            if info.get("host") not in (None, _host()):
                raise in_use_error(field, folder, info)
            pid = info.get("pid")
            if got is None and isinstance(pid, int) and pid != os.getpid() and _pid_alive(pid):
                raise in_use_error(field, folder, info)
            try:  # a holder that released (unlinked) it between our open and flock: again
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
        except BaseException:
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
            if created and folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()
            raise
        if isinstance(pid, int) and pid != os.getpid():
            why = ("which no longer holds it (its pid now names another process)"
                   if _pid_alive(pid) else "which is no longer running")
            print(f"proxops: {folder}: took over the lock of {_describe(info)}, {why}",
                  file=sys.stderr, flush=True)
        record = {"pid": os.getpid(), "host": _host(),
                  "started_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
                  "command": _COMMAND or " ".join(sys.argv)}
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, (json.dumps(record) + "\n").encode("utf-8"))
        os.fsync(fd)
        _HELD[key] = [fd, 1, created]
        return path
    raise InputError(field, str(folder), f"its lock file {path} keeps being replaced by "
                     "another process: run again")


def release(folder: str | os.PathLike[str]) -> None:
    """Let go of one :func:`acquire` of ``folder``; the last one deletes the lock file (and
    the folder, if :func:`acquire` created it and nothing else was written into it)."""
    folder = Path(folder)
    key = folder.resolve()
    entry = _HELD.get(key)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] > 0:
        return
    del _HELD[key]
    fd, _, created = entry
    try:  # unlinked while still flocked: a waiting process sees the inode change and retries
        (folder / LOCK_NAME).unlink(missing_ok=True)
    finally:
        os.close(fd)
    if created and folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()


def release_all() -> None:
    """Let go of every lock this process holds (the end of a CLI command, or exit)."""
    for key in list(_HELD):
        _HELD[key][1] = 1
        release(key)


atexit.register(release_all)
