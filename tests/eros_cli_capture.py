"""Test helper: the NavigationConfig a ``proxops run eros-navigation`` command line gives.

Three CLI tests (star noise, orbit process, orbit degree) check that a flag reaches the run's
configuration; they share this instead of each defining the same stand-in for the run.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest


def navigation_config_of(monkeypatch: pytest.MonkeyPatch) -> Callable[[list[str]], object]:
    """A function ``argv -> NavigationConfig``: runs ``proxops.cli.main(argv)`` with
    ``run_eros_navigation`` replaced by a stand-in that keeps the config it is given and stops
    (nothing is run)."""
    from proxops.cli import main
    from proxops.scenarios import eros as eros_pkg

    seen = {}

    def fake_run(cfg, out, quiet=False):
        seen["cfg"] = cfg
        raise SystemExit(0)

    monkeypatch.setattr(eros_pkg, "run_eros_navigation", fake_run)

    def config_of(argv: list[str]):
        seen.clear()
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 0 and "cfg" in seen, argv
        return seen["cfg"]

    return config_of
