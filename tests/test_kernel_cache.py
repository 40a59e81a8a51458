"""One compiled-kernel cache per source version (proxops.numerics.kernel_cache).

numba stamps a cached kernel with its own module's file only: a caller whose callee changed in
another module is loaded stale from a warm cache (the end-to-end test shows it with numba's
own default locations, then that the versioned folder compiles the new code).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from proxops.numerics import kernel_cache
from proxops.numerics.kernel_cache import MARK, configure, source_digest


def _tree(root: Path) -> Path:
    pkg = root / "kcprobe"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("import numba as nb\n\n@nb.njit(cache=True)\ndef g():\n"
                              "    return 1.0\n")
    (pkg / "b.py").write_text("import numba as nb\nfrom kcprobe.a import g\n\n"
                              "@nb.njit(cache=True)\ndef f():\n    return g() + 0.5\n")
    return pkg


def test_the_digest_follows_every_source_file(tmp_path: Path) -> None:
    pkg = _tree(tmp_path)
    d0 = source_digest(pkg)
    assert source_digest(pkg) == d0 and len(d0) == 16
    (pkg / "a.py").write_text((pkg / "a.py").read_text().replace("1.0", "2.0"))
    d1 = source_digest(pkg)
    assert d1 != d0
    (pkg / "b.py").rename(pkg / "c.py")  # the same bytes under another name
    assert source_digest(pkg) not in (d0, d1)
    (pkg / "notes.txt").write_text("not source")
    assert source_digest(pkg) == source_digest(pkg)


def test_configure_points_numba_at_the_version_folder(tmp_path: Path, monkeypatch) -> None:
    pkg = _tree(tmp_path)
    monkeypatch.setenv("PROXOPS_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv(MARK, raising=False)
    import numba.core.config as numba_config

    monkeypatch.setattr(numba_config, "CACHE_DIR", numba_config.CACHE_DIR)
    folder = configure(root=pkg)
    assert folder == tmp_path / "cache" / f"src-{source_digest(pkg)}" and folder.is_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == os.environ[MARK] == str(folder)
    assert numba_config.CACHE_DIR == str(folder)  # numba was imported first: its config too
    # an inherited folder that proxops set for another source version is replaced
    (pkg / "a.py").write_text("x = 1\n")
    again = configure(root=pkg)
    assert again != folder and os.environ["NUMBA_CACHE_DIR"] == str(again)
    # a folder the user chose is left alone
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert configure(root=pkg) is None
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")


def test_only_the_most_recently_used_versions_are_kept(tmp_path: Path, monkeypatch) -> None:
    pkg = _tree(tmp_path)
    root = tmp_path / "cache"
    monkeypatch.setenv("PROXOPS_CACHE_DIR", str(root))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    now = time.time()
    for k in range(5):
        old = root / f"src-old{k}"
        old.mkdir(parents=True)
        os.utime(old, (now - 1000 * (k + 1),) * 2)
    (root / "not-a-version").mkdir()
    import numba.core.config as numba_config

    monkeypatch.setattr(numba_config, "CACHE_DIR", numba_config.CACHE_DIR)
    current = configure(root=pkg, keep=3)
    left = sorted(p.name for p in root.iterdir())
    assert left == sorted([current.name, "src-old0", "src-old1", "not-a-version"])


def _run(code: str, env: dict) -> str:
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return out.stdout.strip()


@pytest.mark.parametrize("versioned", [False, True])
def test_a_changed_callee_in_another_module_is_recompiled(tmp_path: Path,
                                                          versioned: bool) -> None:
    pkg = _tree(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "PROXOPS_CACHE_DIR": str(tmp_path / "c")}
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop(MARK, None)
    setup = (f"from proxops.numerics.kernel_cache import configure; import pathlib; "
             f"configure(root=pathlib.Path({str(pkg)!r})); " if versioned else
             "import os; os.environ.pop('NUMBA_CACHE_DIR', None); ")
    code = setup + "from kcprobe.b import f; print(f())"
    assert _run(code, env) == "1.5"
    (pkg / "a.py").write_text((pkg / "a.py").read_text().replace("1.0", "2.0"))  # b.py as is
    if versioned:
        assert _run(code, env) == "2.5"
    else:  # numba's own default: b's kernel comes back from the cache compiled against old g
        assert _run(code, env) == "1.5", "numba now tracks callees: the versioned folder " \
            "may no longer be needed"
    assert kernel_cache.KEEP >= 2
