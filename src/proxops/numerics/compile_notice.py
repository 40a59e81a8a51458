"""Say on the terminal when numba starts compiling proxops kernels (first use).

The compiled kernels (``numba.njit(cache=True)``) are cached on disk, in the folder of this
version of the package's source that ``import proxops`` gives numba as ``$NUMBA_CACHE_DIR``
(:mod:`proxops.numerics.kernel_cache`), or in the user's own ``$NUMBA_CACHE_DIR``; without
either, numba's own places (the ``__pycache__`` folders beside the modules when writable,
else ``~/.cache/numba``). The first run after an install or an update compiles them
(``proxops run eros``: about a minute), which would otherwise look like a stall.

:class:`CompileNotice` prints one line per process when numba emits its first ``numba:compile``
event for a function of ``proxops`` (numba emits none when it loads a kernel from the cache).
``proxops.cli.main`` installs it and sets :data:`ENV`, so that the worker processes a local
campaign spawns install it too (:func:`install_from_environment`, called by their initializer).
A Dask worker's output goes to its own log, not to the submitting terminal: there
:class:`CompileTimer` measures the compilation time of each case instead, and the campaign
runner reports it on the client. This module imports numba only when a notice or a timer is
installed.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["ENV", "CompileNotice", "CompileTimer", "install_from_environment"]

ENV = "PROXOPS_COMPILE_NOTICE"
"""Environment variable: when "1", :func:`install_from_environment` installs a notice."""


def _is_proxops(dispatcher: Any) -> bool:
    """Whether a numba dispatcher compiles a function of ``proxops``."""
    func = getattr(dispatcher, "py_func", None)
    return str(getattr(func, "__module__", "")).startswith("proxops")


class _CompileListener:
    """Registration with numba's ``numba:compile`` events, shared by the notice and the timer:
    a subclass handles the start (with the dispatcher) and the end of each compilation."""

    _listener: Any = None

    def _on_start(self, dispatcher: Any) -> None:
        pass

    def _on_end(self) -> None:
        pass

    def install(self) -> Any:
        """Register with numba's event system (imports numba); returns ``self``."""
        from numba.core import event

        owner = self

        class _Listener(event.Listener):
            def on_start(self, ev: Any) -> None:
                owner._on_start((ev.data or {}).get("dispatcher"))

            def on_end(self, ev: Any) -> None:
                owner._on_end()

        self._listener = _Listener()
        event.register("numba:compile", self._listener)
        return self

    def uninstall(self) -> None:
        """Unregister (tests)."""
        if self._listener is not None:
            from numba.core import event

            event.unregister("numba:compile", self._listener)
            self._listener = None


class CompileNotice(_CompileListener):
    """Say on the terminal when numba starts compiling proxops kernels (not on a cache hit).

    One line per process, at numba's first ``numba:compile`` event for a function of
    ``proxops`` (where the kernels are cached and why: the module docstring). In a worker
    process of a local campaign (``worker=True``) the line says so.
    """

    def __init__(self, stream: Any = None, worker: bool = False) -> None:
        self.stream = stream
        self.worker = worker
        self.printed = False
        self._listener: Any = None

    def message(self, cache_path: str | None) -> str:
        """The line printed, naming where the compiled kernels are kept."""
        import proxops

        pkg = Path(proxops.__file__).resolve().parent
        where = "numba's cache"
        if cache_path:
            p = Path(cache_path).resolve()
            # the cache's root: $NUMBA_CACHE_DIR, or numba's user-wide folder (.../numba)
            roots = [Path(d).resolve() for d in (os.environ.get("NUMBA_CACHE_DIR"),) if d]
            roots += [q for q in p.parents if q.name == "numba"][:1]
            root = next((r for r in roots if p.is_relative_to(r)), p)
            where = (f"the __pycache__ folders of {pkg}" if p.is_relative_to(pkg)
                     else str(root))
        who = f" (worker process {os.getpid()})" if self.worker else ""
        return (f"proxops: compiling numerical kernels with numba{who} (once after an install "
                f"or an update; can take a minute or more); they are cached in {where} for the "
                "next runs")

    def __call__(self, dispatcher: Any) -> None:
        """Handle the start of one compilation (``dispatcher``: the numba dispatcher)."""
        if self.printed:
            return
        if not _is_proxops(dispatcher):
            return
        self.printed = True
        cache = getattr(dispatcher, "_cache", None)
        print(self.message(getattr(cache, "_cache_path", None)),
              file=self.stream or sys.stderr, flush=True)

    def _on_start(self, dispatcher: Any) -> None:
        self(dispatcher)


def install_from_environment() -> CompileNotice | None:
    """Install a worker's notice when :data:`ENV` is "1" (set by ``proxops.cli.main``)."""
    if os.environ.get(ENV) != "1":
        return None
    return CompileNotice(worker=True).install()


class CompileTimer(_CompileListener):
    """Wall time numba spends compiling proxops kernels in this process (cache hits: none).

    Counts the outermost ``numba:compile`` events of functions of ``proxops`` (their nested
    compilations are inside them); :meth:`take` returns the seconds since the last call.
    """

    def __init__(self, clock: Any = None) -> None:
        import time

        self._clock = clock or time.perf_counter
        self._depth = 0
        self._t0 = 0.0
        self._total = 0.0
        self._listener: Any = None

    def _on_start(self, dispatcher: Any) -> None:
        if self._depth or _is_proxops(dispatcher):
            if self._depth == 0:
                self._t0 = self._clock()
            self._depth += 1

    def _on_end(self) -> None:
        if self._depth:
            self._depth -= 1
            if self._depth == 0:
                self._total += self._clock() - self._t0

    def take(self) -> float:
        """The compilation seconds since the previous call (or the install)."""
        total, self._total = self._total, 0.0
        return total
