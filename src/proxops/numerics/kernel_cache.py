"""Where numba keeps the compiled kernels: one folder per version of the package's source.

numba stamps a cached kernel with its own module's file only (mtime and size), not with the
modules whose kernels it calls. After an update that changes a callee in another module, a
warm cache hands back the caller compiled against the old callee: after the merge of issue
10's session 12 (a kernel of ``truth/ibs.py`` returning six floats instead of arrays), the
stale cache of ``scenarios/ibs/step_kernels.py`` made ``relative_state_clvlh`` fail with
``NRT_adapt_ndarray_to_python: descr is NULL`` until the cache was deleted.

:func:`configure` (called by ``import proxops``, before anything imports numba) therefore
points ``$NUMBA_CACHE_DIR`` at ``<cache root>/src-<digest>``, the digest being that of every
``.py`` file of the package, so that a changed source compiles into a fresh folder and an
unchanged one (every later process, every campaign worker) loads its kernels from disk. The
cache root is ``$PROXOPS_CACHE_DIR``, else ``$XDG_CACHE_HOME/proxops/numba``, else
``~/.cache/proxops/numba``; the :data:`KEEP` most recently used version folders are kept, older
ones deleted. A ``$NUMBA_CACHE_DIR`` the user sets is left alone (then clearing it after an
update is the user's part); one that proxops set for another version of its source (a child
process of another checkout) is replaced.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

__all__ = ["KEEP", "MARK", "cache_root", "configure", "source_digest"]

KEEP = 3
"""Version folders kept under the cache root (the most recently used)."""

MARK = "PROXOPS_NUMBA_CACHE_DIR"
"""Environment variable naming the ``$NUMBA_CACHE_DIR`` that proxops itself set."""

_PACKAGE = Path(__file__).resolve().parents[1]


def source_digest(root: Path = _PACKAGE) -> str:
    """Digest (16 hex digits) of the paths and contents of every ``.py`` file under ``root``."""
    h = hashlib.blake2b(digest_size=8)
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_root() -> Path:
    """The folder holding one sub-folder of compiled kernels per source version."""
    if os.environ.get("PROXOPS_CACHE_DIR"):
        return Path(os.environ["PROXOPS_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "proxops" / "numba"


def _prune(root: Path, keep: int, current: Path) -> None:
    """Delete all but the ``keep`` most recently used version folders (never ``current``)."""
    try:
        folders = [p for p in root.iterdir() if p.is_dir() and p.name.startswith("src-")]
        folders.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in folders[keep:]:
        if old != current:
            shutil.rmtree(old, ignore_errors=True)


def configure(root: Path = _PACKAGE, keep: int = KEEP) -> Path | None:
    """Point numba's cache at this source version's folder; returns it (None: left alone).

    Left alone when the user set ``$NUMBA_CACHE_DIR`` or when the folder cannot be created
    (a read-only home): numba then uses its own default.
    """
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user and user != os.environ.get(MARK):
        return None
    folder = cache_root() / f"src-{source_digest(root)}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)  # "most recently used", for the pruning
    except OSError:
        return None
    os.environ["NUMBA_CACHE_DIR"] = os.environ[MARK] = str(folder)
    numba_config = sys.modules.get("numba.core.config")
    if numba_config is not None:  # numba imported first: its config read the old value
        numba_config.CACHE_DIR = str(folder)
    _prune(folder.parent, keep, folder)
    return folder
